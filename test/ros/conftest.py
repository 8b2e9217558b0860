"""
Collection of the ROS tests: only where ``rclpy`` can be imported.

The test modules here import rclpy and ROS message packages at the top like any other module;
without a sourced ROS 2 installation they are not collected at all (the reason is printed).
"""

import importlib.util
import sys

collect_ignore_glob = []
if importlib.util.find_spec('rclpy') is None:
    collect_ignore_glob = ['test_*.py']
    print('test/ros: rclpy is not importable (ROS 2 not sourced), ROS tests not collected',
          file=sys.stderr)
