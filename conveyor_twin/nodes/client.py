"""The client side of a running twin's interfaces, for the CLI and the tests.

:class:`TwinClient` works on a node the caller owns; its relative names (``drive/start``,
``sim_node``) resolve under that node's namespace, so a client node created in a twin's namespace
talks to that twin. :func:`session` makes such a node for one command and cleans up after it.
"""

from __future__ import annotations

import contextlib
import os
import time
from typing import Any, Callable, Iterator

from conveyor_twin.nodes import interface as I


class TwinUnreachable(Exception):
    """The twin (or the part of it asked) did not answer in time."""


class TwinClient:
    """Services, parameters and the setpoint of a twin, each with a timeout."""

    def __init__(self, node, executor, timeout_s: float = 5.0):
        self.node = node
        self.executor = executor
        self.timeout_s = timeout_s
        self._parameter_clients: dict[str, Any] = {}

    @property
    def namespace(self) -> str:
        return self.node.get_namespace()

    def fqn(self, node_name: str) -> str:
        """The fully qualified name of a twin node (``/ns/sim_node``)."""
        return (
            node_name
            if node_name.startswith("/")
            else I.fully_qualified(self.namespace, node_name)
        )

    def spin_until(self, condition: Callable[[], bool], timeout_s: float | None = None) -> bool:
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while not condition():
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            self.executor.spin_once(timeout_sec=min(left, 0.05))
        return True

    def _result(self, future, what: str):
        if not self.spin_until(future.done):
            raise TwinUnreachable(f"{what} did not answer within {self.timeout_s:g} s")
        return future.result()

    def trigger(self, service: str):
        """Call a std_srvs/Trigger service; the response (success, message)."""
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, service)
        name = self.node.resolve_service_name(service)
        try:
            if not self.spin_until(client.service_is_ready):
                raise TwinUnreachable(f"no {name} service within {self.timeout_s:g} s")
            return self._result(client.call_async(Trigger.Request()), name)
        finally:
            self.node.destroy_client(client)

    def _parameters(self, node_name: str):
        from rclpy.parameter_client import AsyncParameterClient

        client = self._parameter_clients.get(node_name)
        if client is None:
            client = self._parameter_clients[node_name] = AsyncParameterClient(
                self.node, node_name
            )
        if not self.spin_until(client.services_are_ready):
            raise TwinUnreachable(
                f"{self.fqn(node_name)} has no parameter services within {self.timeout_s:g} s"
            )
        return client

    def get_parameters(self, node_name: str, names: list[str]) -> dict[str, Any]:
        """Values by name; an undeclared name is None."""
        from rclpy.parameter import parameter_value_to_python

        response = self._result(
            self._parameters(node_name).get_parameters(names),
            f"{self.fqn(node_name)}/get_parameters",
        )
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}

    def list_parameters(self, node_name: str) -> list[str]:
        response = self._result(
            self._parameters(node_name).list_parameters(), f"{self.fqn(node_name)}/list_parameters"
        )
        return sorted(response.result.names)

    def describe_parameters(self, node_name: str, names: list[str]) -> list:
        """rcl_interfaces/ParameterDescriptor of each name (type 0 for an undeclared one)."""
        response = self._result(
            self._parameters(node_name).describe_parameters(names),
            f"{self.fqn(node_name)}/describe_parameters",
        )
        return list(response.descriptors)

    def set_parameter(self, node_name: str, name: str, value: Any):
        """Set one parameter; the SetParametersResult (successful, reason)."""
        from rclpy.parameter import Parameter

        response = self._result(
            self._parameters(node_name).set_parameters([Parameter(name, value=value)]),
            f"{self.fqn(node_name)}/set_parameters",
        )
        return response.results[0]

    def send_setpoint(self, frequency_hz: float) -> None:
        """Publish drive/frequency_setpoint (latched, as the drive takes it); wait for the ack."""
        from rclpy.duration import Duration
        from std_msgs.msg import Float64

        publisher = self.node.create_publisher(Float64, I.FREQUENCY_SETPOINT, I.latched_qos())
        try:
            if not self.spin_until(lambda: publisher.get_subscription_count() > 0):
                raise TwinUnreachable(
                    f"nothing subscribes {self.node.resolve_topic_name(I.FREQUENCY_SETPOINT)} "
                    f"within {self.timeout_s:g} s"
                )
            publisher.publish(Float64(data=frequency_hz))
            if not publisher.wait_for_all_acked(Duration(seconds=self.timeout_s)):
                raise TwinUnreachable(
                    f"the setpoint was not acknowledged within {self.timeout_s:g} s"
                )
        finally:
            self.node.destroy_publisher(publisher)

    def node_names(self) -> set[str]:
        """Fully qualified names of the nodes on the graph now."""
        return {
            I.fully_qualified(ns, name) for name, ns in self.node.get_node_names_and_namespaces()
        }


@contextlib.contextmanager
def session(
    namespace: str = "", timeout_s: float = 5.0, name: str = "conveyor_twin_client"
) -> Iterator[TwinClient]:
    """rclpy context + a short-lived node in ``namespace`` for one command (no signal handlers)."""
    import rclpy
    from conveyor_twin.nodes.executor import InlineExecutor
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node(
            f"{name}_{os.getpid()}", namespace=namespace or "/", context=context
        )
        executor = InlineExecutor(context=context)
        executor.add_node(node)
        try:
            yield TwinClient(node, executor, timeout_s)
        finally:
            executor.remove_node(node)
            node.destroy_node()
            executor.shutdown()
    finally:
        rclpy.try_shutdown(context=context)
