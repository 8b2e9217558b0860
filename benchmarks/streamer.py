#!/usr/bin/env python3
"""
Time a node's first answer: stream joint states to it until its first ``~/feedforward``.

``streamer.py NAME TIMEOUT [--joints a,b,...] [--rate HZ] [--until-compiled S]``
publishes ``sensor_msgs/JointState`` on ``/NAME/joint_states`` at ``--rate`` (default 200
Hz) and listens on ``/NAME/feedforward``; it prints ``streaming`` once its entities exist,
then ``first <CLOCK_MONOTONIC seconds>`` of the first answer (or ``no answer`` after
``TIMEOUT`` seconds) and exits. The stamps start at 5000 s. With ``--until-compiled S`` it
streams on, up to S seconds more, until ``/diagnostics`` of node NAME says
``dynamics_backend: compiled``, and prints ``compiled <CLOCK_MONOTONIC seconds>`` (or ``not
compiled``). Start it, wait for ``streaming``, then start the node: the first answer minus
the node's start is its start-to-first-answer time as a peer sees it
(``test/ros/test_first_start.py``, ``make bench`` first-answer rows).

Why a process of its own, announcing itself every 0.1 s for 4 s (Fast DDS profile written
here, this process only): a participant that has run for a while makes itself known to a
new one only in its periodic announcements (every 3 s in Fast DDS), so a new bare rclpy
node's subscription matched a long-lived probe's publisher 1.5-2.4 s after it was created
in 6 of 8 starts (first answer 2.07-2.82 s, against 0.49-0.60 s in the other 2). A new
participant with Fast DDS's default 5 initial announcements was found late in 8 of 10
starts (3.47-3.84 s); with these, 0.77-1.22 s in 10 of 10.
"""

import argparse
import os
import tempfile
import time

#: 40 initial announcements 0.1 s apart (Fast DDS's default: 5)
ANNOUNCE_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="streamer" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <initialAnnouncements><count>40</count><period><nanosec>100000000</nanosec></period>
      </initialAnnouncements>
    </discovery_config></builtin></rtps>
  </participant>
</profiles>
"""
#: the stamp of the first message [s]; the k-th is 5000 + k / rate
FIRST_STAMP = 5000


def announce_profile() -> str:
    """Write :data:`ANNOUNCE_PROFILE` to a temporary file; return its path."""
    fd, path = tempfile.mkstemp(prefix='ne_streamer_', suffix='.xml')
    with os.fdopen(fd, 'w') as f:
        f.write(ANNOUNCE_PROFILE)
    return path


class Streamer:
    """The streaming node: joint states out, the first answer and the backend in."""

    def __init__(self, name: str, joints: list[str]):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState

        rclpy.init()
        self.rclpy, self.name = rclpy, name
        self.node = rclpy.create_node(name + '_streamer')
        self.pub = self.node.create_publisher(JointState, f'/{name}/joint_states', 10)
        self.first: list[float] = []
        self.compiled: list[float] = []
        self.node.create_subscription(
            JointState, f'/{name}/feedforward', lambda m: self.first.append(time.monotonic()),
            10,
        )
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics, 10)
        self.msg = JointState(name=joints, position=[0.3] * len(joints),
                              velocity=[0.2] * len(joints))
        self.k = 0

    def _diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith(self.name + ':') and not self.compiled:
                if any(kv.key == 'dynamics_backend' and kv.value == 'compiled'
                       for kv in status.values):
                    self.compiled.append(time.monotonic())

    def run(self, until, timeout: float, rate: float) -> None:
        """Publish at ``rate`` until ``until()`` or ``timeout`` s."""
        period = 1.0 / rate
        due = time.monotonic()
        end = due + timeout
        while not until() and time.monotonic() < end:
            stamp_ns = FIRST_STAMP * 1_000_000_000 + round(self.k * period * 1e9)
            self.msg.header.stamp.sec, self.msg.header.stamp.nanosec = divmod(
                stamp_ns, 1_000_000_000)
            self.pub.publish(self.msg)
            self.k += 1
            due = max(due + period, time.monotonic() - period)  # behind: no burst
            while not until() and (left := due - time.monotonic()) > 0:
                self.rclpy.spin_once(self.node, timeout_sec=left)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('name')
    ap.add_argument('timeout', type=float)
    ap.add_argument('--joints', default='joint1,joint2')
    ap.add_argument('--rate', type=float, default=200.0)
    ap.add_argument('--until-compiled', type=float, default=0.0)
    args = ap.parse_args()
    profile = announce_profile()
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile  # read when rclpy starts DDS
    try:
        streamer = Streamer(args.name, args.joints.split(','))
    finally:
        os.unlink(profile)
    try:
        print('streaming', flush=True)
        streamer.run(lambda: streamer.first, args.timeout, args.rate)
        first = streamer.first
        print(f'first {first[0]:.6f}' if first else 'no answer', flush=True)
        if first and args.until_compiled:
            streamer.run(lambda: streamer.compiled, args.until_compiled, args.rate)
            done = streamer.compiled
            print(f'compiled {done[0]:.6f}' if done else 'not compiled', flush=True)
    finally:
        streamer.close()


if __name__ == '__main__':
    main()
