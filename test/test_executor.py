"""InlineExecutor serves what rclpy's SingleThreadedExecutor serves, with one wait per wake-up.

In-process over real rclpy/DDS (a private domain): subscriptions, timers on the steady and the
simulation clock, services and clients with their futures, coroutine callbacks, entities
destroyed in their own callbacks, exceptions, and a context shut down from another thread.
"""

import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from conveyor_twin.nodes.executor import InlineExecutor
from ros_graph import private_env

_N = 200


@pytest.fixture
def context():
    """rclpy on a private domain of the test's own, shut down afterwards."""
    ctx = Context()
    env = private_env()
    domain = int(env["ROS_DOMAIN_ID"])
    rclpy.init(context=ctx, domain_id=domain)
    yield ctx
    ctx.try_shutdown()


def _spin_until(executor, condition, timeout_s=10.0):
    end = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < end, "timed out"
        executor.spin_once(timeout_sec=0.1)


def test_messages_reach_their_callback_in_order_with_one_wait_each(context):
    sender = rclpy.create_node("sender", context=context)
    receiver = rclpy.create_node("receiver", context=context)
    got = []
    receiver.create_subscription(Int32, "numbers", lambda m: got.append(m.data), _N)
    pub = sender.create_publisher(Int32, "numbers", _N)
    executor = InlineExecutor(context=context)
    executor.add_node(receiver)
    _spin_until(executor, lambda: pub.get_subscription_count() > 0)
    waits_before = executor.waits
    for i in range(_N):
        pub.publish(Int32(data=i))
    _spin_until(executor, lambda: len(got) == _N)
    executor.shutdown()
    assert got == list(range(_N))
    # one wait a message (rclpy's SingleThreadedExecutor takes two: its own guard condition
    # wakes it again after every callback); the 10 spare are for a wait that times out while
    # delivery lags on a busy machine
    assert executor.waits - waits_before <= _N + 10, executor.waits - waits_before


def test_a_timer_on_simulation_time_fires_as_the_clock_advances(context):
    sim = rclpy.create_node("sim_clock", context=context)
    node = rclpy.create_node(
        "timed", context=context, parameter_overrides=[Parameter("use_sim_time", value=True)]
    )
    ticks = []
    node.create_timer(0.1, lambda: ticks.append(node.get_clock().now().nanoseconds * 1e-9))
    clock = sim.create_publisher(Clock, "/clock", 10)
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    _spin_until(executor, lambda: clock.get_subscription_count() > 0)
    for step in range(1, 101):  # 1 s of simulation time in 10 ms steps
        t_ns = step * 10_000_000
        clock.publish(Clock(clock=rclpy.time.Time(nanoseconds=t_ns).to_msg()))
        _spin_until(executor, lambda: node.get_clock().now().nanoseconds >= t_ns)
        executor.spin_once(timeout_sec=0.0)
    executor.shutdown()
    # a 0.1 s timer over 1 s of simulation time: 10 calls (the last may fall just past it)
    assert len(ticks) in (9, 10), ticks
    assert all(abs(b - a - 0.1) < 0.0101 for a, b in zip(ticks, ticks[1:])), ticks


def test_a_service_answers_a_client_and_the_future_calls_back(context):
    server = rclpy.create_node("server", context=context)
    asker = rclpy.create_node("asker", context=context)
    server.create_service(Trigger, "ask", lambda req, res: _answer(res, "yes"))
    client = asker.create_client(Trigger, "ask")
    executor = InlineExecutor(context=context)
    executor.add_node(server)
    executor.add_node(asker)
    _spin_until(executor, client.service_is_ready)
    called_back = []
    future = client.call_async(Trigger.Request())
    future.add_done_callback(lambda f: called_back.append(f.result().message))
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.result().success and future.result().message == "yes"
    _spin_until(executor, lambda: called_back)
    assert called_back == ["yes"]
    executor.shutdown()


def _answer(response, message):
    response.success = True
    response.message = message
    return response


def test_a_coroutine_callback_runs_to_its_end_as_a_task(context):
    server = rclpy.create_node("server", context=context)
    node = rclpy.create_node("coroutines", context=context)
    server.create_service(Trigger, "ask", lambda req, res: _answer(res, "later"))
    client = node.create_client(Trigger, "ask")
    answers = []

    async def ask_once():
        timer.cancel()
        answers.append((await client.call_async(Trigger.Request())).message)

    executor = InlineExecutor(context=context)
    executor.add_node(server)
    executor.add_node(node)
    _spin_until(executor, client.service_is_ready)
    timer = node.create_timer(0.01, ask_once)
    _spin_until(executor, lambda: answers)
    assert answers == ["later"]
    executor.shutdown()


def test_entities_destroyed_in_their_own_callback_stop_without_harm(context):
    node = rclpy.create_node("one_shot", context=context)
    client = node.create_client(Trigger, "nobody")
    calls = []

    def once():
        calls.append(1)
        node.destroy_timer(timer)
        node.destroy_client(client)

    timer = node.create_timer(0.01, once)
    keep_going = node.create_timer(0.01, lambda: calls.append(0))
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    _spin_until(executor, lambda: calls.count(0) >= 20)
    executor.shutdown()
    assert calls.count(1) == 1
    assert list(node.timers) == [keep_going] and list(node.clients) == []


def test_an_exception_in_a_callback_reaches_the_spinning_thread(context):
    node = rclpy.create_node("failing", context=context)

    def fail():
        raise ValueError("from the callback")

    node.create_timer(0.01, fail)
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    with pytest.raises(ValueError, match="from the callback"):
        _spin_until(executor, lambda: False, timeout_s=5.0)
    executor.shutdown()


def test_spin_ends_when_the_context_shuts_down_from_another_thread(context):
    node = rclpy.create_node("spinning", context=context)
    node.create_timer(0.5, lambda: None)
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    threading.Timer(0.3, context.try_shutdown).start()
    start = time.monotonic()
    with pytest.raises(ExternalShutdownException):
        executor.spin()
    assert time.monotonic() - start < 5.0
    # the plan let go of the handles: the node can be destroyed now
    node.destroy_node()


def test_a_spin_woken_by_the_signal_guard_ends_once_the_signal_thread_shuts_the_context(context):
    # rclpy's signal thread triggers the SIGINT guard, then shuts the context down at the C level,
    # where no on-shutdown callback wakes the executor: a node without timers must not wait again
    node = rclpy.create_node("signalled", context=context)
    node.create_subscription(Int32, "nothing", lambda m: None, 1)
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    ended = threading.Event()

    def spin():
        with pytest.raises(ExternalShutdownException):
            executor.spin()
        ended.set()

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    time.sleep(0.3)  # in its wait
    executor._sigint_gc.trigger()
    time.sleep(0.05)  # woken, and found the context still up
    context.handle.shutdown()
    thread.join(timeout=3.0)
    hung = thread.is_alive()
    if hung:
        executor.wake()  # what the signal did not do; the thread then ends
        thread.join(timeout=3.0)
    assert not hung and ended.is_set()
    node.destroy_node()


def test_an_entity_destroyed_between_two_spins_is_left_out_of_the_next_wait(context):
    node = rclpy.create_node("shrinking", context=context)
    sub = node.create_subscription(Int32, "numbers", lambda m: None, 10)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(1))
    executor = InlineExecutor(context=context)
    executor.add_node(node)
    _spin_until(executor, lambda: ticks)
    node.destroy_subscription(sub)  # its QoS event handlers go with it
    _spin_until(executor, lambda: len(ticks) >= 5)
    executor.shutdown()
    assert list(node.subscriptions) == []


def test_a_subscription_destroyed_by_another_callback_of_the_same_wake_up_is_not_called(context):
    # BatchedInput drops its SPEC subscriptions in the first batch's callback: a SPEC message
    # ready in the same wake-up must not be delivered after that (it would go back in time)
    sender = rclpy.create_node("sender", context=context)
    receiver = rclpy.create_node("receiver", context=context)
    got = {"first": [], "second": []}
    subs = {}

    def on_first(msg):
        got["first"].append(msg.data)
        receiver.destroy_subscription(subs["second"])

    subs["first"] = receiver.create_subscription(Int32, "first", on_first, 10)
    subs["second"] = receiver.create_subscription(
        Int32, "second", lambda m: got["second"].append(m.data), 10
    )
    pubs = {name: sender.create_publisher(Int32, name, 10) for name in got}
    executor = InlineExecutor(context=context)
    executor.add_node(receiver)
    _spin_until(executor, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()))
    for name, pub in pubs.items():
        pub.publish(Int32(data=1))
    time.sleep(0.5)  # both delivered: ready in one wait
    waits = executor.waits
    _spin_until(executor, lambda: got["first"])
    for _ in range(5):
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    assert executor.waits - waits >= 1
    assert got == {"first": [1], "second": []}
