"""
The control-path thread of the node (node/ros/hot_path.py), in one process over real DDS.

Its wait set serves the subscription and the stale-check deadline, survives entities created
and destroyed while it waits, and stops within its timeout. The two tests that time it
(``timing``) scale their bounds to how late a plain sleep of this process is here.
"""

import threading
import time

from helpers.ros import unique_name
from helpers.timing import scaled_bound
from helpers.timing import sleep_overshoot
from newton_euler_ros.node.ros.hot_path import HotPath
from newton_euler_ros.node.ros.hot_path import THREAD_NAME
import pytest
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState


@pytest.fixture
def hot():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(unique_name('hot_path'), context=context)
    hot = HotPath(node)
    yield node, hot
    hot.close()
    node.destroy_node()
    rclpy.shutdown(context=context)


def _wait_until(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


@pytest.mark.timing
def test_messages_and_deadlines_are_served_on_the_named_thread(hot):
    node, path = hot
    # a 20 ms period: never early; late by at most 180 ms or 3x a plain 20 ms sleep's lateness
    late = scaled_bound(0.18, sleep_overshoot(0.02), 'a 20 ms sleep overshoots by')
    got, ticks = [], []
    topic = f'/{node.get_name()}/js'
    path.subscription(
        JointState, topic, lambda m: got.append((m.position[0], threading.get_native_id())),
        qos_profile_sensor_data,
    )
    deadline = path.timer(0.02, lambda: ticks.append(time.monotonic()))
    pub = node.create_publisher(JointState, topic, qos_profile_sensor_data)
    k = 0
    while not got and k < 200:
        pub.publish(JointState(name=['a'], position=[float(k)]))
        k += 1
        time.sleep(0.02)
    assert got, 'no message served'
    tid = got[0][1]
    with open(f'/proc/self/task/{tid}/comm') as comm:
        assert comm.read().strip() == THREAD_NAME
    assert _wait_until(lambda: len(ticks) >= 5, 2.0)
    gaps = [b - a for a, b in zip(ticks[-5:], ticks[-4:])]
    assert min(gaps) >= 0.015 and max(gaps) < 0.02 + late, gaps
    n = len(ticks)
    for _ in range(10):  # reset() keeps pushing the deadline out
        deadline.reset()
        time.sleep(0.01)
    assert len(ticks) <= n + 1
    path.destroy_timer(deadline)
    n = len(ticks)
    time.sleep(0.1)
    assert len(ticks) == n


def test_entities_created_and_destroyed_while_it_waits(hot):
    node, path = hot
    topic = f'/{node.get_name()}/churn'
    for _ in range(200):
        sub = path.subscription(JointState, topic, lambda m: None, qos_profile_sensor_data)
        path.destroy_subscription(sub)
    assert path._thread.is_alive()
    got = []
    path.subscription(JointState, topic, lambda m: got.append(m), qos_profile_sensor_data)
    pub = node.create_publisher(JointState, topic, qos_profile_sensor_data)
    assert _wait_until(lambda: pub.publish(JointState(name=['a'], position=[1.0])) or got, 5.0)


@pytest.mark.timing
def test_close_stops_the_thread_at_once(hot):
    node, path = hot
    bound = scaled_bound(0.5, sleep_overshoot(0.02), 'a 20 ms sleep overshoots by')
    t0 = time.monotonic()
    path.close()
    assert not path._thread.is_alive() and time.monotonic() - t0 < bound
    path.close = lambda: None  # the fixture's close
