"""
The control path's ordering rules, without ROS.

The zero command's own path (:mod:`newton_euler_ros.node.command_watch`): it comes on time
while another thread holds the node's main lock, exactly once per stretch of commands, and no
command follows it unless allowed again. Trajectory annotation from and to bytes
(:func:`newton_euler_ros.node.trajectory.annotate_serialized`): rclpy reads the bytes as
the annotated message; the new rejections and the stop between slices.
"""

from __future__ import annotations

import threading
import time

from helpers import CONFIG_DIR
from newton_euler_ros.model import RobotModel
from newton_euler_ros.node.command_watch import CommandWatch
from newton_euler_ros.node.command_watch import Watchdog
from newton_euler_ros.node.inputs import Rejected
from newton_euler_ros.node.trajectory import annotate_serialized
from newton_euler_ros.node.trajectory import SLICE_POINTS
from newton_euler_ros.node.trajectory import trajectory_efforts
import numpy as np
import pytest

MODEL = RobotModel.from_yaml(CONFIG_DIR / 'planar_rr.yaml')
NAMES = ['joint2', 'joint1']  # not the model order


# ------------------------------------------------------------------ the zero command
def test_the_zero_command_comes_while_the_main_lock_is_held():
    """A stall of the main lock (a model rebuild, an estimate) does not hold the zero back."""
    watch, main_lock, sent = CommandWatch(), threading.Lock(), []
    last_state = [time.monotonic()]
    timeout, period = 0.05, 0.005
    assert watch.command(lambda: True, lambda: sent.append(('command', time.monotonic())))

    def check():
        watch.check(
            lambda: time.monotonic() - last_state[0] > timeout,
            'zero',
            lambda: sent.append(('zero', time.monotonic())),
        )

    dog = Watchdog(period, check)
    try:
        with main_lock:  # the control path's callbacks would wait here
            time.sleep(0.3)
    finally:
        dog.stop()
    zeros = [at for kind, at in sent if kind == 'zero']
    assert len(zeros) == 1, sent  # one per stretch of commands
    assert zeros[0] - last_state[0] >= timeout
    assert not dog.alive


def test_no_command_after_the_zero_unless_allowed_again():
    watch, sent, active = CommandWatch(), [], [True]
    watch.command(lambda: active[0], lambda: sent.append('command'))
    active[0] = False  # deactivated: expired
    assert watch.check(lambda: not active[0], 'zero', lambda: sent.append('zero'))
    assert not watch.command(lambda: active[0], lambda: sent.append('command'))
    assert not watch.check(lambda: True, 'zero', lambda: sent.append('zero'))  # once
    active[0] = True
    watch.command(lambda: active[0], lambda: sent.append('command'))
    assert not watch.check(lambda: True, 'hold', lambda: sent.append('zero'))  # hold: none
    assert sent == ['command', 'zero', 'command']


def test_a_command_racing_the_check_never_follows_its_zero():
    """Commands from one thread, checks from another: after a zero, a command only if allowed."""
    watch, log, allowed = CommandWatch(), [], [True]
    stop = threading.Event()

    def commander():
        while not stop.is_set():
            watch.command(lambda: allowed[0], lambda: log.append('command'))

    thread = threading.Thread(target=commander)
    thread.start()
    try:
        for _ in range(200):
            allowed[0] = False
            while not watch.check(lambda: True, 'zero', lambda: log.append('zero')):
                if not watch.gate.commanding:
                    break
            tail = len(log)
            time.sleep(0.0005)
            assert 'command' not in log[tail:]  # nothing after the zero while not allowed
            allowed[0] = True
            time.sleep(0.0005)
    finally:
        stop.set()
        thread.join()


# ------------------------------------------------------------------ trajectories as bytes
def _trajectory(n: int, *, decreasing_at: int | None = None, empty_every: int = 3):
    pytest.importorskip('rclpy')
    from trajectory_msgs.msg import JointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    rng = np.random.default_rng(3)
    msg = JointTrajectory()
    msg.header.frame_id = 'base'
    msg.header.stamp.sec = 12
    msg.joint_names = NAMES
    for i in range(n):
        p = JointTrajectoryPoint()
        p.positions = rng.uniform(-2, 2, 2).tolist()
        if i % empty_every:  # some points without velocities / accelerations (zeros)
            p.velocities = rng.uniform(-2, 2, 2).tolist()
        if i % (empty_every + 1):
            p.accelerations = rng.uniform(-2, 2, 2).tolist()
        t = i * 0.01 if decreasing_at != i else 0.0
        p.time_from_start.sec, p.time_from_start.nanosec = int(t), int(round(t % 1 * 1e9))
        msg.points.append(p)
    return msg


def test_annotated_bytes_are_the_annotated_message():
    """Read by rclpy, they are the message with the efforts of the object path, bit for bit."""
    pytest.importorskip('rclpy')
    from rclpy.serialization import deserialize_message
    from rclpy.serialization import serialize_message
    from trajectory_msgs.msg import JointTrajectory

    msg = _trajectory(2 * SLICE_POINTS + 7)  # three slices, the last partial
    out = annotate_serialized(MODEL, serialize_message(msg), 100_000)
    efforts = trajectory_efforts(MODEL, NAMES, msg.points)
    for point, effort in zip(msg.points, efforts.tolist()):
        point.effort = effort
    back = deserialize_message(out, JointTrajectory)
    assert back == msg  # padding bytes aside (rclpy leaves them unset), the same message
    assert back.header.frame_id == 'base' and list(back.joint_names) == NAMES


@pytest.mark.parametrize(
    'change, reason',
    [
        (lambda raw: raw, 'trajectory.too_many_points'),
        (lambda raw: raw[: len(raw) // 2], 'trajectory.malformed'),
        (lambda raw: b'\x07\x07' + raw[2:], 'trajectory.malformed'),
    ],
)
def test_serialized_trajectory_rejections(change, reason):
    from rclpy.serialization import serialize_message

    raw = serialize_message(_trajectory(20))
    with pytest.raises(Rejected) as exc:
        annotate_serialized(MODEL, change(raw), 10 if reason.endswith('points') else 100)
    assert exc.value.reason == reason
    if reason.endswith('points'):
        assert 'trajectory.max_points = 10' in exc.value.detail


def test_a_decreasing_time_from_start_is_rejected_naming_the_point():
    from rclpy.serialization import serialize_message

    raw = serialize_message(_trajectory(20, decreasing_at=7))
    with pytest.raises(Rejected) as exc:
        annotate_serialized(MODEL, raw, 100)
    assert exc.value.reason == 'trajectory.time_decreasing'
    assert 'points[7]' in exc.value.detail and 'points[6]' in exc.value.detail


def test_the_annotation_stops_between_slices():
    from rclpy.serialization import serialize_message

    raw = serialize_message(_trajectory(3 * SLICE_POINTS))
    asked = []

    def going():
        asked.append(1)
        return len(asked) < 2

    assert annotate_serialized(MODEL, raw, 100_000, going) is None
    assert len(asked) == 2  # asked before each slice, stopped before the second


# ------------------------------------------------------------------ teardown order
def test_a_joint_state_taken_before_cleanup_is_dropped_after_it():
    """
    The lifecycle race, without DDS: the control thread took a message, cleanup ran first.

    The callback then finds the node unconfigured under the lock cleanup held, and drops the
    message (before: ``AttributeError: 'NoneType' object has no attribute
    'on_joint_state'``, which ended the node).
    """
    pytest.importorskip('rclpy')
    from newton_euler_ros.node.ros.core import InverseDynamicsCore
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file
    from properties.test_reliability_properties import FakeNode
    from sensor_msgs.msg import JointState

    class Node(FakeNode):

        def destroy(self, entity):
            pass

        destroy_subscription = destroy_publisher = destroy_timer = destroy_service = destroy

    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    core = InverseDynamicsCore(Node(flat))
    assert core.configure() is None
    core.active = True
    callback = core._cb(core._on_joint_states)  # as the joint-state thread calls it
    msg = JointState(name=['joint1', 'joint2'], position=[0.1, 0.2], velocity=[0.0, 0.0])
    msg.header.stamp.sec = 5
    callback(msg)
    assert core.logic.outputs == 1
    core.cleanup()  # the main thread's transition ran before the thread took the lock
    callback(msg)
    assert core.callback_error is None and core.logic is None
    core.close()
