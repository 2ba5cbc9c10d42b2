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


class ClientStopped(TwinUnreachable):
    """The client's owner is stopping (``TwinClient(stopping=...)``): no answer is waited for."""


#: how long a repeatable request waits for its answer before it is sent again. rmw_fastrtps drops
#: a service's answer when the server has not matched the client's response reader within 100 ms
#: of the request ("failed to send response (timeout)" in the server's log): the request is carried
#: out but its answer is lost. That happens to a client just created, on a loaded host.
RESEND_AFTER_S = 1.0
#: how long a client waits, once it newly sees the service, before it sends a request that must
#: not be repeated (sim/step, a parameter set), so that the server's side of the match has had
#: time to follow
FIRST_REQUEST_DELAY_S = 0.5


class TwinClient:
    """Services, parameters and the setpoint of a twin, each with a timeout."""

    def __init__(
        self, node, executor, timeout_s: float = 5.0, stopping: Callable[[], bool] = lambda: False
    ):
        self.node = node
        self.executor = executor
        self.timeout_s = timeout_s
        #: true once the owner stops: every wait ends at once (ClientStopped), not at its timeout
        self.stopping = stopping
        self._parameter_clients: dict[str, Any] = {}
        self._trigger_clients: dict[str, Any] = {}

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
            if self.stopping():
                raise ClientStopped("stopped while waiting for the twin")
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            self.executor.spin_once(timeout_sec=min(left, 0.05))
        return True

    def _await_service(self, is_ready: Callable[[], bool], missing: str, repeatable: bool) -> None:
        """Wait until ``is_ready()``. A service newly seen (a new client, or its server came back:
        a new match) is given :data:`FIRST_REQUEST_DELAY_S` before a request that must not be
        repeated."""
        if is_ready():
            return
        if not self.spin_until(is_ready):
            raise TwinUnreachable(f"{missing} within {self.timeout_s:g} s")
        if not repeatable:
            self.spin_until(lambda: False, FIRST_REQUEST_DELAY_S)

    def _result(self, send: Callable[[], Any], what: str, again: Callable[[], Any] | None):
        """The answer to the request ``send()`` makes (it returns the future). While it is late,
        ``again()`` is called every :data:`RESEND_AFTER_S`: it returns one more future whose
        answer is taken if it comes first. A repeatable request, whose second copy changes
        nothing, passes ``send`` itself (it is sent again); one that can be checked passes a
        read-back whose future is done once it sees the request's effect; None waits for the
        one answer."""
        deadline = time.monotonic() + self.timeout_s
        futures = [send()]
        try:
            while True:
                left = deadline - time.monotonic()
                if self.spin_until(
                    lambda: any(f.done() for f in futures),
                    left if again is None else min(left, RESEND_AFTER_S),
                ):
                    return next(f for f in futures if f.done()).result()
                if time.monotonic() >= deadline:
                    raise TwinUnreachable(f"{what} did not answer within {self.timeout_s:g} s")
                if again is not None:
                    futures.append(again())
        finally:
            # the requests still unanswered leave their client's table of pending requests (a
            # late answer to one is then dropped)
            for f in futures:
                f.cancel()

    def _repeated(self, send: Callable[[], Any], what: str):
        """:meth:`_result` of a repeatable request: sent again while its answer is late."""
        return self._result(send, what, send)

    def trigger(self, service: str):
        """Call a std_srvs/Trigger service; the response (success, message).

        Every Trigger of the twin but those of :data:`interface.SENT_ONCE` is repeatable (a
        second drive/start changes nothing). The service's client is kept for the next call,
        which then meets no new match.
        """
        from std_srvs.srv import Trigger

        name = self.node.resolve_service_name(service)
        repeatable = not any(name.endswith("/" + once) for once in I.SENT_ONCE)
        return self.call(self._trigger_client(service), Trigger.Request(), repeatable)

    def _trigger_client(self, service: str):
        from std_srvs.srv import Trigger

        client = self._trigger_clients.get(service)
        if client is None:
            client = self._trigger_clients[service] = self.node.create_client(Trigger, service)
        return client

    def prepare_trigger(self, service: str) -> None:
        """Make the client of the Trigger ``service`` ahead of its first call. A new client waits
        for its match, and a request that is sent once :data:`FIRST_REQUEST_DELAY_S` more; one
        made early has met its server by then, and its call goes out at once."""
        self._trigger_client(service)

    def prepare_parameters(self, node_name: str) -> None:
        """:meth:`prepare_trigger` for the parameter services of ``node_name``."""
        self._parameter_client(node_name)

    def call(self, client, request, repeatable: bool = True):
        """The answer to ``request`` on ``client`` (a service client of this node), once its
        service is there; a ``repeatable`` request is sent again as :meth:`_result` says."""
        name = self.node.resolve_service_name(client.srv_name)
        self._await_service(client.service_is_ready, f"no {name} service", repeatable)

        def send():
            return client.call_async(request)

        return self._result(send, name, send if repeatable else None)

    def _parameter_client(self, node_name: str):
        from rclpy.parameter_client import AsyncParameterClient

        client = self._parameter_clients.get(node_name)
        if client is None:
            client = self._parameter_clients[node_name] = AsyncParameterClient(
                self.node, node_name
            )
        return client

    def _parameters(self, node_name: str, repeatable: bool = True):
        client = self._parameter_client(node_name)
        self._await_service(
            client.services_are_ready,
            f"{self.fqn(node_name)} has no parameter services",
            repeatable,
        )
        return client

    def get_parameters(self, node_name: str, names: list[str]) -> dict[str, Any]:
        """Values by name; an undeclared name is None."""
        from rclpy.parameter import parameter_value_to_python

        client = self._parameters(node_name)
        response = self._repeated(
            lambda: client.get_parameters(names), f"{self.fqn(node_name)}/get_parameters"
        )
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}

    def list_parameters(self, node_name: str) -> list[str]:
        client = self._parameters(node_name)
        response = self._repeated(client.list_parameters, f"{self.fqn(node_name)}/list_parameters")
        return sorted(response.result.names)

    def describe_parameters(self, node_name: str, names: list[str]) -> list:
        """rcl_interfaces/ParameterDescriptor of each name (type 0 for an undeclared one)."""
        client = self._parameters(node_name)
        response = self._repeated(
            lambda: client.describe_parameters(names), f"{self.fqn(node_name)}/describe_parameters"
        )
        return list(response.descriptors)

    def set_parameter(self, node_name: str, name: str, value: Any):
        """Set one parameter; the SetParametersResult (successful, reason).

        Sent once: the node applies every set it is sent, a changed value or not. While its answer
        is late (lost, as :data:`RESEND_AFTER_S` says), the value is read back: once the node holds
        ``value``, the set took effect, and that is the answer.
        """
        from rcl_interfaces.msg import SetParametersResult
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter, parameter_value_to_python
        from rclpy.task import Future

        client = self._parameters(node_name, repeatable=False)

        def read_back():
            # the value held, as the set's own answer would have said it; never done otherwise
            answer = Future()
            reading = client.get_parameters([name])

            def compare(done):
                result = done.result()
                if result is None or len(result.values) != 1:
                    return
                if same_parameter_value(parameter_value_to_python(result.values[0]), value):
                    ok = SetParametersResult(successful=True, reason="")
                    answer.set_result(SetParameters.Response(results=[ok]))

            reading.add_done_callback(compare)
            return answer

        response = self._result(
            lambda: client.set_parameters([Parameter(name, value=value)]),
            f"{self.fqn(node_name)}/set_parameters",
            again=read_back,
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


def same_parameter_value(held: Any, value: Any) -> bool:
    """A parameter's value read back equals the one set, in type too (an array comes back as
    a sequence of its own kind)."""
    if isinstance(value, (list, tuple)):
        return (
            not isinstance(held, (str, bytes))
            and hasattr(held, "__len__")
            and (list(held) == list(value))
        )
    return type(held) is type(value) and held == value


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
