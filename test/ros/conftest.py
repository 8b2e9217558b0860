"""
Collection of the ROS tests: only where ``rclpy`` can be imported; the shared node's fixtures.

The test modules here import rclpy and ROS message packages at the top like any other module;
without a sourced ROS 2 installation they are not collected at all (the reason is printed).

``ros_node`` (one node per test module), ``ros`` (that node in its start state) and
``fresh_ros`` (a node of its own) are the node of :mod:`helpers.node_session`.
"""

import importlib.util
import sys

import pytest

collect_ignore_glob = []
if importlib.util.find_spec('rclpy') is None:
    collect_ignore_glob = ['test_*.py']
    print('test/ros: rclpy is not importable (ROS 2 not sourced), ROS tests not collected',
          file=sys.stderr)


@pytest.fixture(scope='module')
def ros_node():
    """Yield the node the tests of one module share."""
    from helpers.node_session import end_session
    from helpers.node_session import start_session

    s = start_session()
    try:
        s.warm_up()
        yield s
    finally:
        end_session(s)


@pytest.fixture()
def ros(ros_node):
    """
    Return the shared node in its start state.

    Earlier latched inputs expired, parameters reset.
    """
    from helpers.node_session import BASELINE
    from helpers.node_session import TIMEOUT

    ros_node.probe.spin_for(TIMEOUT + 0.1)
    res = ros_node.probe.set_parameters(ros_node.name, BASELINE)
    assert res.successful, res.reason
    return ros_node


@pytest.fixture()
def fresh_ros():
    """Yield a node of its own, that has seen no joint state yet."""
    from helpers.node_session import end_session
    from helpers.node_session import start_session

    s = start_session()
    try:
        yield s
    finally:
        end_session(s)
