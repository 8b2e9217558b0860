"""
``trajectory_demo``: a smooth joint trajectory as ``joint_states`` + desired accelerations.

Every joint follows ``q_i(t) = c_i + A_i sin(w_i t + phi_i)`` around a safe centre pose (the
Panda's "ready" pose for the Panda, zeros otherwise), amplitude 0.4 rad (0.05 m for
prismatic joints), 0.15 to 0.35 Hz; q, qd go out as sensor_msgs/JointState on
``joint_states`` (stamped with the current time), qdd in model order as
std_msgs/Float64MultiArray on ``desired_accelerations`` (remap it onto the node's
``/inverse_dynamics/desired_accelerations``, the default here).

    trajectory_demo [--robot panda|<params.yaml>] [--rate 250] [--duration 0 (forever)]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

PANDA_READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


class Trajectory:

    def __init__(self, model):
        n = model.dof
        self.names = list(model.joint_names)
        prismatic = np.array([t == 'prismatic' for t in model.joint_types])
        self.center = np.array(PANDA_READY) if model.name == 'panda' and n == 7 else np.zeros(n)
        self.center = np.where(prismatic, 0.1, self.center)
        self.amp = np.where(prismatic, 0.05, 0.4)
        self.omega = 2 * math.pi * np.linspace(0.15, 0.35, n)
        self.phase = np.linspace(0.0, math.pi, n)

    def at(self, t: float):
        a = self.omega * t + self.phase
        q = self.center + self.amp * np.sin(a)
        qd = self.amp * self.omega * np.cos(a)
        qdd = -self.amp * self.omega**2 * np.sin(a)
        return q, qd, qdd


def _load_model(robot: str):
    from pathlib import Path

    from ...configs import config_path
    from ...model import RobotModel

    path = Path(robot) if robot.endswith('.yaml') else config_path(robot)
    return RobotModel.from_yaml(path)


def main(argv=None) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.utilities import remove_ros_args
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(prog='trajectory_demo', description=__doc__.split('\n\n')[0])
    parser.add_argument(
        '--robot', default='panda', help='shipped robot name or a params file (default panda)'
    )
    parser.add_argument(
        '--rate', type=float, default=250.0, help='publish rate [Hz] (default 250)'
    )
    parser.add_argument(
        '--duration',
        type=float,
        default=0.0,
        help='stop after this many seconds (0: run until ^C)',
    )
    parser.add_argument('--accel-topic', default='/inverse_dynamics/desired_accelerations')
    args = parser.parse_args(remove_ros_args(argv)[1:])
    model = _load_model(args.robot)
    traj = Trajectory(model)
    try:
        rclpy.init(args=argv)
    except KeyboardInterrupt:
        return 0
    node = Node('trajectory_demo')
    js_pub = node.create_publisher(JointState, 'joint_states', 10)
    acc_pub = node.create_publisher(Float64MultiArray, args.accel_topic, 10)
    t0 = time.monotonic()
    sent = [0]

    def tick():
        t = time.monotonic() - t0
        if args.duration and t > args.duration:
            rclpy.try_shutdown()
            return
        q, qd, qdd = traj.at(t)
        acc_pub.publish(Float64MultiArray(data=qdd.tolist()))
        msg = JointState()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.name = traj.names
        msg.position = q.tolist()
        msg.velocity = qd.tolist()
        js_pub.publish(msg)
        sent[0] += 1

    node.create_timer(1.0 / args.rate, tick)
    node.get_logger().info(
        f"publishing a {model.dof}-joint trajectory for '{model.name}' at {args.rate:g} Hz"
    )
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        elapsed = time.monotonic() - t0
        print(
            f'trajectory_demo: sent {sent[0]} joint_states in {elapsed:.1f} s '
            f'({sent[0] / max(elapsed, 1e-9):.0f} Hz)',
            flush=True,
        )
        executor.shutdown(timeout_sec=0.2)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
