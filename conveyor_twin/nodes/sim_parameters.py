"""Following a running sim_node's parameters from another node (viz_node draws with them).

The geometry is read-only on the sim, so it is asked once (``get_parameters``, as soon as the
service is there, again while no answer comes), together with the feed mass; later feed mass
changes come as parameter events.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_parameter_events

from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.client import RESEND_AFTER_S

_POLL_S = 0.5
_FEED_MASS = "feed_mass_kg"


class SimParameters:
    """Asks the sim at ``sim_fqn`` once for ``names``; ``on_values(values)`` gets them (None
    where the sim has no value), ``on_feed_mass(kg)`` the feed mass then and at every change.

    ``guard(what, fn)`` wraps every callback (viz_node drops a malformed answer with a warning).
    """

    def __init__(
        self,
        node: Node,
        sim_fqn: str,
        names: Sequence[str],
        on_values: Callable[[dict[str, Any]], None],
        on_feed_mass: Callable[[float], None],
        guard: Callable[[str, Callable], Callable],
    ):
        self._node, self._sim_fqn = node, sim_fqn
        self._names = [*names, _FEED_MASS]
        self._on_values, self._on_feed_mass, self._guard = on_values, on_feed_mass, guard
        node.create_subscription(
            ParameterEvent,
            I.PARAMETER_EVENTS,
            guard(I.PARAMETER_EVENTS, self._on_event),
            qos_profile_parameter_events,
        )
        # One client, dropped once answered: every entity makes each executor wait dearer.
        self._client = node.create_client(GetParameters, f"{sim_fqn}/get_parameters")
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._asked_at_ns: int | None = None
        self._answered = False
        self._timer = node.create_timer(_POLL_S, self._ask, clock=self._steady)

    def _on_event(self, m: ParameterEvent) -> None:
        if m.node != self._sim_fqn:
            return
        for p in (*m.new_parameters, *m.changed_parameters):
            if p.name == _FEED_MASS:
                self._on_feed_mass(float(parameter_value_to_python(p.value)))

    def _ask(self) -> None:
        """Ask, and ask again after RESEND_AFTER_S without an answer: the sim's answer to a
        client it has only just matched can be lost (nodes/client.py says why)."""
        now_ns = self._steady.now().nanoseconds
        waited = (
            self._asked_at_ns is not None and now_ns - self._asked_at_ns < RESEND_AFTER_S * 1e9
        )
        if waited or not self._client.service_is_ready():
            return
        self._asked_at_ns = now_ns
        self._client.call_async(GetParameters.Request(names=self._names)).add_done_callback(
            self._guard("sim parameters", self._take)
        )

    def _take(self, future) -> None:
        if self._answered:
            return  # the answer to an earlier copy of the question came after all
        result = future.result()
        if result is None or len(result.values) != len(self._names):
            self._asked_at_ns = None  # ask again at the next poll
            return
        self._answered = True
        values: dict[str, Any] = {
            n: parameter_value_to_python(v) for n, v in zip(self._names, result.values)
        }
        feed = values.pop(_FEED_MASS, None)
        if feed is not None:
            self._on_feed_mass(float(feed))
        self._on_values(values)
        # asked once is enough (see the module docstring)
        self._timer.cancel()
        self._node.destroy_timer(self._timer)
        self._node.destroy_client(self._client)
