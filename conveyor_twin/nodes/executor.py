"""InlineExecutor: the twin's nodes' single-threaded executor, one wait per wake-up.

rclpy 7.1's SingleThreadedExecutor rebuilds its wait set in Python at every wake-up (every
entity filtered, entered as a context, added), wraps every callback in a Task and a coroutine,
and then triggers its own guard condition, so every message or timer costs a second full wait
that finds nothing. Profiled on the twin at the working point, that bookkeeping was about two
thirds of drive_node's CPU (docs/efficiency.md, "Live twin CPU"). This executor keeps one plan
of the nodes' entities, with their handles held, and builds it anew only when its guard fires (a
node added or removed, an entity created or destroyed, a task created), so a wake-up is the wait
itself and the callbacks it found, called in place.

What it runs: subscriptions, timers (any clock), services, clients (their futures, and the
futures' done-callbacks as tasks), guard conditions and waitables (QoS event handlers).
Callbacks and tasks run in the spinning thread, one at a time, in rclpy's order per node
(timers, subscriptions, guard conditions, clients, services). A coroutine callback is run as a
task, as rclpy does. Holding the handles defers a destruction until the next plan, so a wait
never sees a freed entity; an entity whose destruction was asked for since the plan was made
makes the plan anew before the next wait. A callback that creates or destroys an entity ends the
wake-up's serving there: the rest of what was ready is served from the new plan (still ready:
messages stay queued, timers stay due), and nothing destroyed is called.
"""

from __future__ import annotations

import inspect
import time
from contextlib import ExitStack
from dataclasses import dataclass, field

from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, TimeoutObject
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.task import Task
from rclpy.waitable import NumberOfEntities


#: how long a spin woken by the SIGINT guard waits for rclpy's signal thread to shut the context
#: down (it does so right after triggering the guard)
SIGNAL_SHUTDOWN_WAIT_S = 1.0


@dataclass
class _Plan:
    """The entities of one generation of the nodes, their handles entered and a wait set for
    them all."""

    handles: ExitStack
    wait_set: object
    subscriptions: dict = field(default_factory=dict)  # handle pointer -> Subscription
    timers: dict = field(default_factory=dict)
    clients: dict = field(default_factory=dict)
    services: dict = field(default_factory=dict)
    guards: dict = field(default_factory=dict)  # the nodes' guard conditions
    waitables: list = field(default_factory=list)
    #: (the wait set's add method, handle) of every entity but the waitables, resolved once:
    #: a wake-up then adds them without a property lookup each
    adds: list = field(default_factory=list)
    wake_pointer: int = 0  # the executor's own guard: the plan is to be made anew
    sigint_pointer: int = 0  # the SIGINT guard (rclpy's signal handling triggers it)
    #: an entity was created or destroyed since the plan was made: what is still to be served of
    #: this wake-up waits for the next plan (a destroyed subscription's message is not delivered)
    stale: bool = False


def _timeout_ns(timeout_sec) -> int:
    if isinstance(timeout_sec, TimeoutObject):
        timeout_sec = timeout_sec.timeout
    return -1 if timeout_sec is None or timeout_sec < 0 else int(timeout_sec * 1e9)


class InlineExecutor(Executor):
    def __init__(self, *, context=None) -> None:
        super().__init__(context=context)
        self._plan: _Plan | None = None
        #: completed waits, for the tests' count of waits per callback
        self.waits = 0

    # --- rclpy's Executor interface ----------------------------------------------------------
    def spin(self) -> None:
        try:
            super().spin()
        finally:
            self._drop_plan()

    def spin_once(self, timeout_sec=None) -> None:
        if self._is_shutdown:
            return
        self._run_tasks()
        plan = self._plan if self._plan is not None else self._make_plan()
        if plan is None:  # an entity went away while the plan was made: make it again
            return
        ws = plan.wait_set
        try:
            self._fill(plan, ws)
        except InvalidHandle:
            # destroyed since the plan was made (the node's lists no longer hold it): remake it
            self._drop_plan()
            return
        ws.wait(_timeout_ns(timeout_sec))
        self.waits += 1
        if self._is_shutdown:
            return
        guards = ws.get_ready_entities("guard_condition")
        if plan.sigint_pointer in guards:
            self._await_signal_shutdown()
        if not self._context.ok():
            raise ExternalShutdownException()
        # Node guard conditions fire once (rcl takes them), so they are served even when the
        # plan is remade; everything else stays ready for the next wait.
        for pointer, gc in plan.guards.items():
            if pointer in guards and gc.callback is not None:
                self._call(gc.callback)
        if plan.wake_pointer in guards:
            self._drop_plan()
            return
        try:
            self._serve(plan, ws)
        except InvalidHandle:
            self._drop_plan()

    def _await_signal_shutdown(self) -> None:
        """After a SIGINT or SIGTERM: rclpy's signal thread triggers the SIGINT guard first and
        shuts the contexts down after it, without their on-shutdown callbacks (which would wake
        this executor). Woken in between, an executor that waited again would wait for an event
        that may never come (a node without timers hangs); so the shutdown is waited for here,
        and a signal that shuts nothing down in :data:`SIGNAL_SHUTDOWN_WAIT_S` ends the spin
        anyway."""
        deadline = time.monotonic() + SIGNAL_SHUTDOWN_WAIT_S
        while self._context.ok() and time.monotonic() < deadline:
            time.sleep(0.001)
        raise ExternalShutdownException()

    def wake(self) -> None:
        if self._plan is not None:
            self._plan.stale = True
        super().wake()

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        self.spin_once(timeout_sec)

    def shutdown(self, timeout_sec=None) -> bool:
        self._drop_plan()
        return super().shutdown(timeout_sec)

    def remove_node(self, node) -> None:
        super().remove_node(node)
        self._drop_plan()

    # --- the plan ----------------------------------------------------------------------------
    @staticmethod
    def _fill(plan: _Plan, ws) -> None:
        ws.clear_entities()
        for add, handle in plan.adds:
            add(handle)
        for waitable in plan.waitables:
            waitable.add_to_wait_set(ws)

    def _make_plan(self) -> _Plan | None:
        handles = ExitStack()
        try:
            handles.enter_context(self._context.handle)
            nodes = self.get_nodes()
            kinds = {
                "subscriptions": [e for n in nodes for e in n.subscriptions],
                "timers": [e for n in nodes for e in n.timers],
                "clients": [e for n in nodes for e in n.clients],
                "services": [e for n in nodes for e in n.services],
                "guards": [e for n in nodes for e in n.guards],
            }
            waitables = [w for n in nodes for w in n.waitables]
            own = (self._guard, self._sigint_gc)
            for entity in (*(e for es in kinds.values() for e in es), *own):
                handles.enter_context(entity.handle)
            for waitable in waitables:
                handles.enter_context(waitable)
            count = NumberOfEntities(
                len(kinds["subscriptions"]),
                len(kinds["guards"]) + len(own),
                len(kinds["timers"]),
                len(kinds["clients"]),
                len(kinds["services"]),
            )
            for waitable in waitables:
                count += waitable.get_num_entities()
            wait_set = _rclpy.WaitSet(
                count.num_subscriptions,
                count.num_guard_conditions,
                count.num_timers,
                count.num_clients,
                count.num_services,
                count.num_events,
                self._context.handle,
            )
        except InvalidHandle:
            handles.close()
            return None
        plan = _Plan(handles, wait_set, waitables=waitables)
        for kind, entities in kinds.items():
            getattr(plan, kind).update((e.handle.pointer, e) for e in entities)
        add_of = {
            "subscriptions": wait_set.add_subscription,
            "timers": wait_set.add_timer,
            "clients": wait_set.add_client,
            "services": wait_set.add_service,
            "guards": wait_set.add_guard_condition,
        }
        plan.adds = [(add_of[kind], e.handle) for kind, es in kinds.items() for e in es]
        # and the executor's own guard and SIGINT guard
        plan.adds += [(wait_set.add_guard_condition, gc.handle) for gc in own]
        plan.wake_pointer = self._guard.handle.pointer
        plan.sigint_pointer = self._sigint_gc.handle.pointer
        self._plan = plan
        return plan

    def _drop_plan(self) -> None:
        if self._plan is not None:
            self._plan.handles.close()
            self._plan = None

    # --- serving what is ready ---------------------------------------------------------------
    def _serve(self, plan: _Plan, ws) -> None:
        for pointer in ws.get_ready_entities("timer"):
            if plan.stale:
                return
            timer = plan.timers.get(pointer)
            # rclpy's check: a cancelled timer can still be reported ready by rcl
            if timer is not None and timer.handle.is_timer_ready():
                timer.handle.call_timer()
                self._call(timer.callback)
        for pointer in ws.get_ready_entities("subscription"):
            if plan.stale:
                return
            sub = plan.subscriptions.get(pointer)
            if sub is None:
                continue
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                with_info = sub._callback_type is Subscription.CallbackType.WithMessageInfo
                self._call(sub.callback, *(taken if with_info else taken[:1]))
        for pointer in ws.get_ready_entities("client"):
            if plan.stale:
                return
            client = plan.clients.get(pointer)
            if client is not None:
                self._answer(client)
        for pointer in ws.get_ready_entities("service"):
            if plan.stale:
                return
            service = plan.services.get(pointer)
            if service is not None:
                self._respond(service)
        for waitable in plan.waitables:
            if plan.stale:
                return
            if waitable.is_ready(ws):
                self._start(waitable.execute, waitable.take_data())

    def _answer(self, client) -> None:
        header, response = client.handle.take_response(client.srv_type.Response)
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:  # the request was cancelled
            return
        future._set_executor(self)
        future.set_result(response)

    def _respond(self, service) -> None:
        request, header = service.handle.service_take_request(service.srv_type.Request)
        if header is None:
            return
        if inspect.iscoroutinefunction(service.callback):

            async def respond():
                response = await service.callback(request, service.srv_type.Response())
                service.send_response(response, header)

            self._start(respond)
        else:
            service.send_response(service.callback(request, service.srv_type.Response()), header)

    def _call(self, callback, *args) -> None:
        result = callback(*args)
        if inspect.iscoroutine(result):
            self._start(result)

    def _start(self, handler, *args) -> None:
        """Run a coroutine, or a coroutine function with its arguments, as a task now; one that
        waits is resumed by :meth:`_run_tasks` at later wake-ups, as rclpy does."""
        task = Task(handler, args, executor=self)
        task()
        if not task.done():
            with self._tasks_lock:
                self._tasks.append((task, None, None))
        elif task.exception() is not None:
            raise task.exception()

    def _run_tasks(self) -> None:
        if not self._tasks:  # the usual wake-up: no lock, no list (a new task wakes the guard)
            return
        with self._tasks_lock:
            tasks = [t for t, _, _ in self._tasks]
        for task in tasks:
            if not task.executing() and not task.done():
                task()
        with self._tasks_lock:
            self._tasks = [entry for entry in self._tasks if not entry[0].done()]
        for task in tasks:
            if task.done() and task.exception() is not None:
                raise task.exception()
