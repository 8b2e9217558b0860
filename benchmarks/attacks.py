#!/usr/bin/env python3
"""
What the attacks of ``test/ros/test_attacks.py`` cost the node, as figures (not asserted).

* outage: one JointState / JointTrajectory with 10^5 names and one duplicate, in this process:
  deserialisation alone, and the node's callback on the deserialised message (the outage
  beyond deserialisation; ``~/reference`` is taken as bytes, so its callback is all of it) [ms];
* memory: the node's RSS before and 3 s after 64 JointStates of 10^5 different names, and
  after 10 JointTrajectories of 10^5 points [MB];
* log: bytes of log written by 20 rejected parameter sets of a 10^6-element string array;
* flood: the node's CPU 10 s after two processes flooded its joint_states for 10 s, per
  executor (``NEWTON_EULER_EXECUTOR``).

Run: ``bash scripts/ros_env.sh .venv/bin/python benchmarks/attacks.py [--no-flood]``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import statistics
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / 'test'))

from helpers.ros import cpu_seconds  # noqa: E402
from helpers.ros import joint_state  # noqa: E402
from helpers.ros import NodeProcess  # noqa: E402
from helpers.ros import Probe  # noqa: E402
from helpers.ros import PYTHON  # noqa: E402
from helpers.ros import rss  # noqa: E402
from helpers.ros import unique_name  # noqa: E402

MB = 1024 * 1024
NAMES = 100_000


def median_ms(f, repeat: int = 15, setup=lambda: None) -> float:
    """Median wall time of ``f(setup())`` [ms], ``setup`` untimed."""
    times = []
    for _ in range(repeat):
        arg = setup()
        t0 = time.perf_counter()
        f(arg)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def outage() -> list:
    """[(message, deserialise ms, callback ms)] for 10^5 names + 1 duplicate."""
    import rclpy
    from rclpy.serialization import deserialize_message
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    from newton_euler_ros.node.ros.inverse_dynamics_node import InverseDynamicsNode

    rclpy.init()
    node = InverseDynamicsNode(node_name=unique_name('attack_outage'))
    try:
        core = node.core
        wheels = [f'wheel_{k}' for k in range(NAMES)]
        names = ['panda_joint1'] + wheels + ['panda_joint1']  # a model joint twice
        others = wheels + ['wheel_7']  # no model joint, another name twice
        point = JointTrajectoryPoint(positions=[0.0] * len(names))
        rows = []
        for label, msg, handler in (
            ('JointState', JointState(name=names, position=[0.0] * len(names)), 'joint_state'),
            (
                'JointState (other joints only)',
                JointState(name=others, position=[0.0] * len(others)),
                'joint_state',
            ),
            ('JointTrajectory', JointTrajectory(joint_names=names, points=[point]), 'reference'),
        ):
            raw, kind = serialize_message(msg), type(msg)
            callback = getattr(core, f'_on_{handler}')
            alone = median_ms(lambda _: deserialize_message(raw, kind))
            if handler == 'reference':  # taken as bytes (node/reference_cdr.py)
                beyond = median_ms(callback, setup=lambda: raw)
            else:  # a fresh message each time (its names not hashed yet)
                beyond = median_ms(callback, setup=lambda: deserialize_message(raw, kind))
            rows.append((label, alone, beyond))
        return rows
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def memory_and_log() -> dict:
    """RSS growth after the memory attacks, log bytes of 20 rejected parameter sets."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    name = unique_name('attack_mem')
    js = f'/{name}/joint_states'
    node = NodeProcess.module('inverse_dynamics_node', name, '-r', f'joint_states:={js}')
    probe = None
    out = {}
    try:
        probe = Probe(unique_name('attack_mem_probe'))
        assert node.wait_for_output('ready', 60), node.output()
        probe.wait_connected(js, JointState)
        probe.wait_connected(f'/{name}/reference', JointTrajectory)
        probe.spin_for(1.0)
        pid = node.proc.pid
        before = rss(pid) / MB
        for k in range(64):
            names = [f'attack{k}_{i}' for i in range(NAMES)] + ['panda_joint1']
            probe.publish(js, joint_state(names, [0.0] * len(names)))
            probe.spin_for(0.05)
        probe.spin_for(3.0)
        out['64 JointStates of 10^5 names'] = (before, rss(pid) / MB)
        before = rss(pid) / MB
        point = JointTrajectoryPoint(positions=[0.1] * 7)
        joints = [f'panda_joint{i}' for i in range(1, 8)]
        reference = JointTrajectory(joint_names=joints, points=[point] * NAMES)
        for _ in range(10):
            probe.publish(f'/{name}/reference', reference)
            probe.spin_for(0.5)
        probe.spin_for(3.0)
        out['10 JointTrajectories of 10^5 points'] = (before, rss(pid) / MB)
        log0 = os.path.getsize(node.log.name)
        huge = Parameter('friction.viscous', value=['x'] * 1_000_000).to_parameter_msg()
        req = SetParameters.Request(parameters=[huge])
        for _ in range(20):
            probe.call(SetParameters, f'/{name}/set_parameters', req, 60)
        probe.spin_for(0.5)
        out['log'] = os.path.getsize(node.log.name) - log0
    finally:
        try:
            if probe is not None:
                probe.close()
        finally:
            node.close()
    return out


def flood_cpu(executor: str) -> tuple[int, float, float]:
    """(messages sent, CPU share 0-1 s after the flood, CPU share 10-11 s after)."""
    name = unique_name('attack_flood')
    env = dict(os.environ, NEWTON_EULER_EXECUTOR=executor)
    node = NodeProcess.module(
        'inverse_dynamics_node', name, '-r', f'joint_states:=/{name}/joint_states', env=env
    )
    try:
        assert node.wait_for_output('ready', 60), node.output()
        time.sleep(1.0)
        flood = ROOT / 'test' / 'ros' / 'test_flood.py'
        argv = [PYTHON, str(flood), '--publish', name, '--rate', '25000', '--duration', '10']
        pubs = [NodeProcess(argv) for _ in range(2)]
        try:
            for p in pubs:
                p.proc.wait(120)
            sent = sum(json.loads(p.output().strip().splitlines()[-1])['sent'] for p in pubs)
        finally:
            for p in pubs:
                p.close()
        pid = node.proc.pid

        def share(seconds: float) -> float:
            c0, t0 = cpu_seconds(pid), time.monotonic()
            time.sleep(seconds)
            return (cpu_seconds(pid) - c0) / (time.monotonic() - t0)

        first = share(1.0)
        time.sleep(9.0)
        return sent, first, share(1.0)
    finally:
        node.close()


def main() -> int:
    print('| message (10^5 names + 1 duplicate) | deserialise [ms] | callback [ms] |')
    print('|---|---|---|')
    for label, alone, beyond in outage():
        print(f'| {label} | {alone:.1f} | {beyond:.2f} |')
    res = memory_and_log()
    print('\n| attack | RSS before [MB] | RSS 3 s after [MB] |\n|---|---|---|')
    for label in ('64 JointStates of 10^5 names', '10 JointTrajectories of 10^5 points'):
        before, after = res[label]
        print(f'| {label} | {before:.0f} | {after:.0f} (+{after - before:.0f}) |')
    print(f"\n20 rejected parameter sets (10^6-element string array): {res['log']} bytes of log")
    if '--no-flood' not in sys.argv:
        print('\n| executor | messages sent | CPU 0-1 s after | CPU 10-11 s after |')
        print('|---|---|---|---|')
        for executor in ('single', 'events'):
            sent, first, later = flood_cpu(executor)
            print(f'| {executor} | {sent} | {100 * first:.0f} % | {100 * later:.0f} % |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
