"""
``make demo``: the node on the embedded default robot (Panda), fed by ``trajectory_demo``.

Starts both as subprocesses, listens to the node's outputs and prints a live table (per
joint: position, feed-forward torque, gravity torque; mass-matrix condition number) a few
times per second, then stops everything and prints rates and end-to-end latency (joint_states
header stamp -> feed-forward received here). It says what it waits for while the node starts
(seconds; a minute on the first run, which compiles the kernels), prints its first table once
every column has a value, and says when the torques arrived here slower than the source sent
its states. SIGINT (Ctrl-C) and SIGTERM stop both processes (SIGTERM, SIGKILL after 5 s).

    python -m newton_euler_ros.node.ros.demo [--duration 6] [--rate 250]
        [--robot panda] [--print-hz 3]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from ..processes import stop_process_group

#: below this share of the source's rate the summary says that the torques arrived slower
SHORTFALL = 0.9


def _start(argv, log):
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc, timeout=5.0):
    """SIGTERM to its process group, SIGKILL after ``timeout`` s; its exit code."""
    stop_process_group(proc, signal.SIGTERM, timeout, new_session=True)
    return proc.returncode


def _interrupt(signum, frame):
    raise KeyboardInterrupt  # SIGTERM as Ctrl-C: the finally block stops both processes


def _wait_for(path: Path, text: str, proc, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in path.read_text(errors='replace'):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.05)
    return False


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='newton_euler_ros.node.ros.demo', description=__doc__.split('\n\n')[0]
    )
    parser.add_argument(
        '--duration', type=float, default=6.0, help='seconds of streaming (default 6)'
    )
    parser.add_argument(
        '--rate', type=float, default=250.0, help='trajectory rate [Hz] (default 250)'
    )
    parser.add_argument(
        '--robot',
        default=None,
        help='shipped robot for node and trajectory (default: the '
        "node's embedded default robot, Panda)",
    )
    parser.add_argument(
        '--print-hz', type=float, default=3.0, help='table refreshes per second (default 3)'
    )
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(argv)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ...configs import config_path

    tmp = Path(tempfile.mkdtemp(prefix='ner_demo_'))
    node_log, traj_log = tmp / 'node.log', tmp / 'trajectory.log'
    node_argv = [
        sys.executable,
        '-m',
        'newton_euler_ros.node.ros.inverse_dynamics_node',
        '--ros-args',
        '-p',
        'diagnostics_period:=0.5',
    ]
    if args.robot:
        node_argv += ['--params-file', str(config_path(args.robot))]
    robot = args.robot or 'panda'
    print(
        'demo: starting inverse_dynamics_node '
        f"({'embedded default robot' if not args.robot else robot}) "
        f'and trajectory_demo at {args.rate:g} Hz for {args.duration:g} s',
        flush=True,
    )
    signal.signal(signal.SIGTERM, _interrupt)
    print(
        'demo: waiting for the node to load its model (a few seconds; the first run compiles '
        'the kernels first, up to a minute)',
        flush=True,
    )
    with open(node_log, 'w') as nl, open(traj_log, 'w') as tl:
        node_proc = _start(node_argv, nl)
        traj_proc = None
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        probe = rclpy.create_node(f'newton_euler_demo_{os.getpid()}')
        ex = SingleThreadedExecutor()
        ex.add_node(probe)
        data = _new_data()
        _subscribe(probe, data)
        rc = 1
        try:
            if not _wait_for(node_log, 'ready', node_proc, 60):
                print('demo: the node did not start:\n' + node_log.read_text(), file=sys.stderr)
                return 1
            print(
                'demo: node ready; starting the trajectory source, waiting for the first '
                'torques',
                flush=True,
            )
            traj_argv = [sys.executable, '-m', 'newton_euler_ros.node.ros.trajectory_demo',
                         '--robot', robot, '--rate', str(args.rate)]
            traj_proc = _start(traj_argv, tl)
            rc = _report(data, _stream(ex, data, args), args.rate, node_log)
        except KeyboardInterrupt:
            rc = 0
        finally:
            codes = {}
            if traj_proc is not None:
                codes['trajectory_demo'] = _stop(traj_proc)
            codes['inverse_dynamics_node'] = _stop(node_proc)
            ex.shutdown(timeout_sec=0.5)
            probe.destroy_node()
            rclpy.try_shutdown()
        bad = {k: v for k, v in codes.items() if v != 0}
        print('demo: stopped ' + ', '.join(f'{k} (exit {v})' for k, v in codes.items()))
        if bad:
            print(f'demo: unclean exit {bad}\n' + node_log.read_text()[-2000:], file=sys.stderr)
            rc = 1
    return rc


def _new_data() -> dict:
    """Return an empty record of what the probe receives (the table and the summary)."""
    return {
        'ff': [],
        'g': None,
        'cond': None,
        'js': 0,
        'gn': 0,
        'mm': 0,
        'lat': [],
        'diag': 0,
        'level': {},
        'backend': 'unknown',  # the node's dynamics_backend
        'switched': False,  # to compiled while the figures were taken: taken anew since
        'since': 0.0,  # monotonic time of that switch
    }


def _subscribe(probe, data: dict) -> None:
    """Subscribe ``probe`` to the node's outputs, the joint states and the diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    def on_ff(m):
        data['lat'].append(time.time() - (m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec))
        data['ff'].append(m)

    def on_g(m):
        data['g'] = m
        data['gn'] += 1

    def on_mm(m):
        n = m.layout.dim[0].size
        data['cond'] = float(np.linalg.cond(np.reshape(m.data, (n, n))))
        data['mm'] += 1

    def on_js(m):
        data['js'] += 1
        data['q'] = dict(zip(m.name, m.position))

    def on_diag(m):
        data['diag'] += 1
        for s in m.status:
            if s.name.startswith('inverse_dynamics:'):
                data['level'][s.name.split(': ', 1)[1]] = (
                    s.level[0] if isinstance(s.level, bytes) else s.level,
                    s.message,
                )
                _note_backend(data, s.values)

    probe.create_subscription(JointState, '/inverse_dynamics/feedforward', on_ff, 50)
    probe.create_subscription(JointState, '/inverse_dynamics/gravity_compensation', on_g, 50)
    probe.create_subscription(Float64MultiArray, '/inverse_dynamics/mass_matrix', on_mm, 50)
    probe.create_subscription(JointState, '/joint_states', on_js, qos_profile_sensor_data)
    probe.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)


def _stream(ex, data: dict, args) -> float | None:
    """
    Spin until ``args.duration`` seconds after the first torques, printing the table.

    Returns the monotonic time of the first torques (``None``: none came within the
    duration and a start-up allowance of 10 s); the figures are counted from then on.
    """
    t_start = None
    t_end = time.monotonic() + args.duration + 10.0  # start-up allowance
    next_print = 0.0
    tty = sys.stdout.isatty()
    lines_printed = 0
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.01)
        now = time.monotonic()
        if t_start is None and data['ff']:
            t_start = now
            t_end = now + args.duration
            data['lat'].clear()
            data['js'] = data['gn'] = data['mm'] = 0
            data['ff'] = data['ff'][-1:]
        if t_start is not None and now >= next_print and _complete(data, now - t_start):
            next_print = now + 1.0 / args.print_hz
            table = _table(data, now - t_start)
            if tty and lines_printed:
                sys.stdout.write(f'\x1b[{lines_printed}F\x1b[J')
            sys.stdout.write(table + '\n')
            sys.stdout.flush()
            lines_printed = table.count('\n') + 1
            data['ff'] = data['ff'][-1:]
    return t_start


def _report(data: dict, t_start: float | None, rate: float, node_log: Path) -> int:
    """Print the summary and the diagnostics; 0 if torques came, else 1 and the node's log."""
    elapsed = (time.monotonic() - max(t_start, data['since'])) if t_start else 0.0
    ok = t_start is not None and data['gn'] > 0
    print(_summary(data, elapsed, rate))
    for name, (lvl, msg) in sorted(data['level'].items()):
        print(
            f'  diagnostics {name:<14} '
            f"{['OK', 'WARN', 'ERROR', 'STALE'][min(int(lvl), 3)]:<5} {msg}"
        )
    if not ok:
        print('demo: no torques received\n' + node_log.read_text()[-3000:], file=sys.stderr)
    return 0 if ok else 1


def _note_backend(data, values) -> None:
    """Keep the node's ``dynamics_backend``; at its switch to compiled, measure anew."""
    for kv in values:
        if kv.key == 'dynamics_backend':
            if kv.value == 'compiled' and data['backend'] not in ('compiled', 'unknown'):
                data['lat'].clear()
                data['js'] = data['gn'] = data['mm'] = 0
                data['switched'], data['since'] = True, time.monotonic()
            data['backend'] = kv.value


def _complete(data, waited: float) -> bool:
    """
    Whether the table can be printed: every column has a value (no 'nan' in the first frame).

    The node's outputs must have arrived; the positions (joint_states seen by this process,
    best effort) are waited for 1 s at most, then shown as '-' until they come.
    """
    outputs = bool(data['ff']) and data['g'] is not None and data['cond'] is not None
    return outputs and ('q' in data or waited > 1.0)


def _cell(value, width: int, decimals: int = 4) -> str:
    """``value`` right-aligned in ``width``; '-' for one not received yet."""
    return f'{value:>{width}.{decimals}f}' if value is not None else f'{"-":>{width}}'


def _table(data, t) -> str:
    ff = data['ff'][-1]
    g = data['g']
    gmap = dict(zip(g.name, g.effort)) if g is not None else {}
    q = data.get('q', {})
    rows = [
        f"t = {t:5.2f} s    cond(M) = {_cell(data['cond'], 10, 2)}    "
        f"feed-forward messages received: {len(data['lat'])}",
        f"  {'joint':<14} {'q [rad]':>10} {'tau_ff [N·m]':>14} {'G(q) [N·m]':>12}",
    ]
    for name, tau in zip(ff.name, ff.effort):
        rows.append(
            f'  {name:<14} {_cell(q.get(name), 10)} {tau:>14.4f} {_cell(gmap.get(name), 12)}'
        )
    return '\n'.join(rows)


def _summary(data, elapsed, rate) -> str:
    lat = np.array(data['lat']) * 1e3
    e = max(elapsed, 1e-9)
    out = [
        f'summary over {elapsed:.2f} s (trajectory at {rate:g} Hz):',
        f"  joint_states seen here   {data['js'] / e:8.1f} Hz",
        f'  feedforward received     {len(lat) / e:8.1f} Hz',
        f"  gravity_compensation     {data['gn'] / e:8.1f} Hz",
        f"  mass_matrix              {data['mm'] / e:8.1f} Hz",
        f"  dynamics backend         {data['backend']}"
        + (' (the figures: since the switch from the plain path)' if data['switched'] else ''),
    ]
    if lat.size:
        out.append(
            f'  end-to-end latency (joint_states stamp -> feedforward here) [ms]: '
            f'mean {lat.mean():.2f}  p50 {np.percentile(lat, 50):.2f}  p95 '
            f'{np.percentile(lat, 95):.2f}  '
            f'p99 {np.percentile(lat, 99):.2f}  max {lat.max():.2f}  (n={lat.size})'
        )
    if len(lat) / e < SHORTFALL * rate:
        out.append(
            f'  note: the torques arrived here at {len(lat) / e:.1f} Hz, below the rate of the '
            f'source, {rate:g} Hz. On a small or loaded machine that is usually this demo itself: '
            'its Python receiver (one executor, four topics) and the trajectory source share the '
            'CPU with the node. The figures of the node alone: doc/performance.md.'
        )
    return '\n'.join(out)


if __name__ == '__main__':
    sys.exit(main())
