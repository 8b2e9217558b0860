"""
ROS 2 node ``inverse_dynamics``: JointState (+ desired accelerations) -> feed-forward torques.

A thin adapter around :class:`~newton_euler_ros.node.ros.core.InverseDynamicsCore`; topics,
parameters, units and frames: ``doc/node.md``.

Run: ``ros2 run newton_euler_ros inverse_dynamics_node --ros-args --params-file panda.yaml``
(without a params file it starts on the embedded default robot, the shipped Panda config).
"""

from __future__ import annotations

import sys

from rclpy.node import Node

from .core import InverseDynamicsCore
from .core import NODE_NAME
from .spin import run
from ...model import ModelError

__all__ = ['InverseDynamicsNode', 'main']


class InverseDynamicsNode(Node):
    """The plain (unmanaged) node: configured and active from the start."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs):
        super().__init__(
            node_name,
            allow_undeclared_parameters=True,
            automatically_declare_parameters_from_overrides=False,
            **kwargs,
        )
        self.core = InverseDynamicsCore(self)
        error = self.core.configure()
        if error is not None:
            self.core.close()
            raise ModelError('configuration', error)
        self.core.active = True
        if self.core.logic.model is None:  # robot.source urdf, the robot_description topic
            self.get_logger().info(
                'waiting for robot_description (topic): no model yet, nothing is published; '
                "'ready' follows once a valid description is in"
            )
        else:
            self.get_logger().info('ready')

    def destroy_node(self):
        self.core.close()  # the control-path thread and its auxiliary node first
        return super().destroy_node()


def main(args=None) -> int:
    return run(InverseDynamicsNode, args)


if __name__ == '__main__':
    sys.exit(main())
