"""The CDR reader of ``~/reference`` against rclpy's own (de)serialization."""

from hypothesis import given
from hypothesis import settings
from hypothesis import strategies as st
from newton_euler_ros.node.reference_cdr import MAX_NAMES_HERE
from newton_euler_ros.node.reference_cdr import parse_reference
import numpy as np
import pytest

serialization = pytest.importorskip('rclpy.serialization')
from trajectory_msgs.msg import JointTrajectory  # noqa: E402, I100
from trajectory_msgs.msg import JointTrajectoryPoint  # noqa: E402

FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)
NAMES = st.lists(st.text(min_size=0, max_size=12), max_size=9)


def vectors(n):
    return st.lists(FLOATS, min_size=n, max_size=n) | st.just([])


@st.composite
def trajectories(draw):
    names = draw(NAMES)
    n = draw(st.integers(0, 9))
    points = [
        JointTrajectoryPoint(
            positions=draw(vectors(n)),
            velocities=draw(vectors(n)),
            accelerations=draw(vectors(n)),
            effort=draw(vectors(n)),
        )
        for _ in range(draw(st.integers(0, 3)))
    ]
    msg = JointTrajectory(joint_names=names, points=points)
    msg.header.frame_id = draw(st.text(max_size=20))
    msg.header.stamp.sec = draw(st.integers(-(2**31), 2**31 - 1))
    return msg


def same(a, b):
    np.testing.assert_array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float))


@settings(max_examples=300, deadline=None)
@given(trajectories(), st.none() | st.integers(0, 10))
def test_names_and_first_point_equal_rclpy(msg, keep):
    raw = serialization.serialize_message(msg)
    msg = serialization.deserialize_message(raw, JointTrajectory)  # e.g. NULs cut from names
    if keep is not None and len(msg.joint_names) > keep:  # the head and the count only
        assert parse_reference(raw, keep) == (
            list(msg.joint_names)[: keep + 1], None, len(msg.joint_names)
        )
        return
    names, points, count = parse_reference(raw, keep)
    assert count == len(names)
    assert names == list(msg.joint_names)
    assert len(points) == min(1, len(msg.points))
    if points:
        for field in ('positions', 'velocities', 'accelerations'):
            same(getattr(points[0], field), getattr(msg.points[0], field))


@settings(max_examples=200, deadline=None)
@given(trajectories(), st.data())
def test_truncated_or_garbled_bytes_are_left_to_rclpy(msg, data):
    raw = serialization.serialize_message(msg)
    msg = serialization.deserialize_message(raw, JointTrajectory)
    cut = data.draw(st.integers(0, len(raw) - 1))
    parsed = parse_reference(raw[:cut])
    if parsed is not None:  # a prefix can itself be a valid message only up to points[0]
        names, points, _ = parsed
        assert names == list(msg.joint_names)[: len(names)]


def test_other_encodings_and_huge_name_lists_are_left_to_rclpy():
    msg = JointTrajectory(joint_names=[f'j{i}' for i in range(MAX_NAMES_HERE + 1)])
    raw = serialization.serialize_message(msg)
    assert parse_reference(raw) is None
    assert parse_reference(b'\x00\x07\x00\x00' + raw[4:]) is None  # not plain CDR
    assert parse_reference(b'') is None


def test_a_name_list_longer_than_the_model_is_read_only_as_far_as_needed():
    """More names than ``keep``: the first keep + 1 and the count, nothing after them."""
    names = [f'j{i}' for i in range(100_000)]
    raw = serialization.serialize_message(JointTrajectory(joint_names=names))
    head, points, total = parse_reference(raw, keep=7)
    assert head == names[:8] and points is None and total == 100_000
    short = serialization.serialize_message(JointTrajectory(joint_names=names[:7]))
    assert parse_reference(short, keep=7) == (names[:7], [], 7)  # not longer: read as before
    bogus = bytearray(raw)
    assert bogus[20:24] == (100_000).to_bytes(4, 'little')  # the name count
    bogus[20:24] = (len(raw) // 5 + 1).to_bytes(4, 'little')  # more than the bytes can hold
    assert parse_reference(bytes(bogus), keep=7) is None


def test_only_the_first_point_is_read():
    """10^5 points: the reader stops after the first (a huge reference costs its bytes only)."""
    point = JointTrajectoryPoint(positions=[1.0, 2.0], velocities=[3.0, 4.0])
    msg = JointTrajectory(joint_names=['a', 'b'], points=[point] * 100_000)
    raw = serialization.serialize_message(msg)
    names, points, _ = parse_reference(raw[: len(raw) // 1000])  # the rest cut away
    assert names == ['a', 'b'] and len(points) == 1
    same(points[0].positions, [1.0, 2.0])
    same(points[0].accelerations, [])
