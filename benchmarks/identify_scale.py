#!/usr/bin/env python3
"""
Time ``newton_euler identify`` on a long recording (1 h of 1 kHz 7-joint Panda data).

Generates the recording once (default in ``newton_euler_identify_scale`` in the temporary
directory, never in the repository): a Fourier motion of the shipped Panda, the effort of a
robot with armature and friction added (library inverse dynamics) plus noise σ = 0.05 N·m,
as CSV with ``qd``/``qdd`` columns and/or as a rosbag2 (mcap) of JointState messages. Then
runs the command end to end (a subprocess, as a user would) for each ``--workers`` value and
prints wall time, CPU time, samples per second and the speedup over the first value. Not
part of ``make test``; run it when the machine is quiet::

    python benchmarks/identify_scale.py --hours 1 --workers 1 2 [--format csv bag]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

BLOCK = 100_000  # samples generated and written at a time (memory ~ 25 MB)


def motion(t: np.ndarray, n: int, seed: int = 0):
    """Five harmonics of 0.05 Hz per joint (period 20 s), amplitude ~0.3 rad."""
    rng = np.random.default_rng(seed)
    w = 2.0 * np.pi * 0.05 * np.arange(1, 6)
    a, b = rng.uniform(-0.3, 0.3, (2, 5, n))
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    return s @ a + c @ b, (c * w) @ a - (s * w) @ b, -(s * w**2) @ a - (c * w**2) @ b


def blocks(samples: int, rate: float):
    """``(t, q, qd, qdd, effort)`` blocks of the recording."""
    from newton_euler_ros import dynamics
    from newton_euler_ros.configs import config_path
    from newton_euler_ros.model import RobotModel

    prior = RobotModel.from_yaml(config_path('panda'))
    n = prior.dof
    coulomb = np.full(n, 0.3)
    robot = prior.with_armature(np.full(n, 0.1)).with_friction(
        viscous=np.full(n, 0.2), coulomb=coulomb, static=coulomb
    )
    rng = np.random.default_rng(1)
    for start in range(0, samples, BLOCK):
        t = np.arange(start + 1, min(samples, start + BLOCK) + 1) / rate
        q, qd, qdd = motion(t, n)
        effort = dynamics.inverse_dynamics(robot, q, qd, qdd) + rng.normal(0.0, 0.05, q.shape)
        yield prior.joint_names, t, q, qd, qdd, effort


def write_csv(path: Path, samples: int, rate: float) -> None:
    with open(path, 'w') as fh:
        for k, (names, t, q, qd, qdd, effort) in enumerate(blocks(samples, rate)):
            if k == 0:
                header = ['t'] + [f'{kind}_{j}' for kind in ('q', 'qd', 'qdd', 'effort')
                                  for j in names]
                fh.write(','.join(header) + '\n')
            np.savetxt(fh, np.hstack([t[:, None], q, qd, qdd, effort]), fmt='%.17g', delimiter=',')


def write_bag(path: Path, samples: int, rate: float) -> None:
    """One JointState per sample (position, velocity, effort); qdd comes from the filter."""
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer

    from newton_euler_ros.identification.bag_source import typestore

    store = typestore()
    js = store.types['sensor_msgs/msg/JointState']
    header, stamp = store.types['std_msgs/msg/Header'], store.types['builtin_interfaces/msg/Time']
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/joint_states', js.__msgtype__, typestore=store)
        for names, t, q, qd, _, effort in blocks(samples, rate):
            for k in range(t.size):
                ns = int(round(t[k] * 1e9))
                msg = js(
                    header=header(stamp=stamp(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=''),
                    name=list(names),
                    position=q[k],
                    velocity=qd[k],
                    effort=effort[k],
                )
                writer.write(conn, ns, store.serialize_cdr(msg, js.__msgtype__))


def run(data: Path, workers: int, out_dir: Path, extra: list[str]) -> tuple[float, float]:
    """``(wall seconds, CPU seconds of the command and its worker processes)``."""
    argv = [sys.executable, '-m', 'newton_euler_ros.cli', 'identify', '--config', 'panda']
    argv += ['--data', str(data), '--out', str(out_dir / f'identified_{workers}.yaml')]
    argv += ['--workers', str(workers), '--quiet'] + extra
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    done = subprocess.run(argv, capture_output=True, text=True)
    seconds = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f'identify failed ({done.returncode}):\n{done.stderr}')
    (out_dir / f'identify_{data.suffix or "bag"}_{workers}.txt').write_text(done.stdout)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return seconds, cpu


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--hours', type=float, default=1.0)
    p.add_argument('--rate', type=float, default=1000.0)
    p.add_argument('--workers', type=int, nargs='+', default=[1, 2])
    p.add_argument('--format', nargs='+', choices=('csv', 'bag'), default=['csv'])
    default_dir = Path(tempfile.gettempdir(), 'newton_euler_identify_scale')
    p.add_argument('--dir', default=str(default_dir))
    p.add_argument('--cutoff', type=float, default=20.0, help='[Hz] filter for the bag (no qdd)')
    args = p.parse_args(argv)
    out_dir = Path(args.dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    samples = int(round(args.hours * 3600 * args.rate))
    for fmt in args.format:
        data = out_dir / (f'panda_{samples}.csv' if fmt == 'csv' else f'panda_{samples}_bag')
        if not data.exists():
            start = time.monotonic()
            (write_csv if fmt == 'csv' else write_bag)(data, samples, args.rate)
            print(f'generated {data} in {time.monotonic() - start:.0f} s', flush=True)
        extra = [] if fmt == 'csv' else ['--cutoff', str(args.cutoff)]
        first = None
        for w in args.workers:
            seconds, cpu = run(data, w, out_dir, extra)
            first = first or seconds
            print(
                f'{fmt}: {samples} samples, --workers {w}: {seconds:.1f} s wall, {cpu:.1f} s CPU '
                f'({samples / seconds / 1e3:.1f} k samples/s, speedup {first / seconds:.2f}x; '
                f'load average {os.getloadavg()[0]:.1f})',
                flush=True,
            )
    return 0


if __name__ == '__main__':
    sys.exit(main())
