"""
Section "first answer": process start to the first ``~/feedforward``, both install routes.

Routes: the venv (``python -m newton_euler_ros.node.ros.inverse_dynamics_node``, the
package of this checkout) and a colcon workspace built here into a temporary folder with
the venv's colcon (``install/newton_euler_ros/lib/newton_euler_ros/inverse_dynamics_node``
after sourcing ``install/setup.sh``, the installed copy). Each on the embedded Panda, with a
cold kernel cache (an empty ``NUMBA_CACHE_DIR``) and a warm one, against a bare rclpy node
(``echo_node.py``: a subscription and a publisher) started the same way in the same run. The
first answer is timed by ``benchmarks/streamer.py`` (a process of its own, started before the
node; why: its docstring), streaming at 500 Hz; one cold start per route streams on until
``/diagnostics`` says ``dynamics_backend: compiled``.
"""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import HERE
from . import ROOT
from .report import Report
from .report import table

#: the bound on the first answer: FACTOR x the bare node's + SLACK [s]
FACTOR, SLACK = 1.5, 0.5
#: the bound on the switch to compiled with a cold cache, states streaming [s]
COMPILED_LIMIT = 120.0
#: starts per case (medians)
STARTS = 3
RATE = 500.0
NODE_MODULE = 'newton_euler_ros.node.ros.inverse_dynamics_node'
EXECUTABLE = Path('newton_euler_ros') / 'lib' / 'newton_euler_ros' / 'inverse_dynamics_node'


def _ros_args(name: str) -> list[str]:
    return ['--ros-args', '-r', f'__node:={name}', '-r', f'joint_states:=/{name}/joint_states']


class Route:
    """How to start the node (and the bare node) on one install route."""

    def __init__(self, label: str, node_cmd, env: dict, cwd: str):
        self.label, self.node_cmd, self.env, self.cwd = label, node_cmd, env, cwd


def colcon_route(base: Path) -> tuple[Route | None, str]:
    """Build this checkout with colcon into ``base``; the route, and what the build took."""
    colcon = Path(sys.prefix) / 'bin' / 'colcon'
    if not colcon.exists():
        return None, 'colcon not installed in the venv (requirements-dev.txt)'
    env = dict(os.environ, VIRTUAL_ENV=sys.prefix,
               PATH=f"{Path(sys.prefix) / 'bin'}{os.pathsep}{os.environ['PATH']}")
    cmd = [str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(ROOT),
           '--build-base', str(base / 'build'), '--install-base', str(base / 'install')]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=base, env=env, capture_output=True, text=True, timeout=600)
    built = time.perf_counter() - t0
    if res.returncode != 0:
        return None, f'colcon build failed: {(res.stdout + res.stderr)[-300:]}'
    install = base / 'install'
    script = f'export AMENT_PREFIX_PATH="{sys.prefix}"; . "{install}/setup.sh" && env -0'
    out = subprocess.run(['bash', '-c', script], env=env, capture_output=True, check=True,
                         timeout=60).stdout
    sourced = dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)
    exe = str(install / EXECUTABLE)
    return Route('colcon', lambda name: [exe, *_ros_args(name)], sourced, '/'), (
        f'colcon build {built:.0f} s')


def venv_route() -> Route:
    return Route('venv', lambda name: [sys.executable, '-m', NODE_MODULE, *_ros_args(name)],
                 dict(os.environ), tempfile.gettempdir())


class Lines:
    """A process's output in a file, waited on line by line."""

    def __init__(self, cmd, env=None, cwd=None):
        self.path = Path(tempfile.mkstemp(prefix='ne_first_', suffix='.log')[1])
        with open(self.path, 'w') as log:
            self.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                         cwd=cwd, start_new_session=True)

    def wait_for(self, word: str, timeout: float) -> float | None:
        """Return the number after ``word`` on its line once printed (None: not within timeout)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for line in self.path.read_text(errors='replace').splitlines():
                if line.startswith(word):
                    rest = line[len(word):].split()
                    return float(rest[0]) if rest else 0.0
            if self.proc.poll() is not None:
                return None
            time.sleep(0.02)
        return None

    def close(self) -> None:
        from node_latency import stop

        stop(self.proc)
        self.path.unlink(missing_ok=True)


def one_start(cmd, env: dict, cwd: str, name: str, until_compiled: float = 0.0) -> dict:
    """Start ``cmd`` with a streamer waiting for it; seconds to its first answer (and more)."""
    from node_latency import JOINTS

    extra = ['--until-compiled', str(until_compiled)] if until_compiled else []
    streamer = Lines([sys.executable, str(HERE / 'streamer.py'), name, '90', '--joints',
                      ','.join(JOINTS), '--rate', str(RATE), *extra])
    node = None
    try:
        if streamer.wait_for('streaming', 60.0) is None:
            return {'error': 'the streamer did not start'}
        t0 = time.monotonic()
        node = Lines(cmd, env=env, cwd=cwd)
        first = streamer.wait_for('first', 90.0)
        if first is None:
            return {'error': 'no answer: ' + node.path.read_text(errors='replace')[-300:]}
        out = {'first': first - t0}
        if until_compiled:
            done = streamer.wait_for('compiled', until_compiled + 5.0)
            out['compiled'] = None if done is None else done - t0
        return out
    finally:
        if node is not None:
            node.close()
        streamer.close()


def _counter():
    n = [0]

    def name(prefix: str) -> str:
        n[0] += 1
        return f'{prefix}_{os.getpid()}_{n[0]}'

    return name


def measure_route(route: Route, bare_cmd, unique) -> dict:
    """Cold starts (the last one until compiled), warm starts, bare starts interleaved."""
    res = {'bare': [], 'cold': [], 'warm': [], 'compiled': None, 'errors': []}
    cache = tempfile.mkdtemp(prefix='ne_first_cache_')
    try:
        for i in range(STARTS):
            name = unique('bare')
            r = one_start(bare_cmd(name), dict(os.environ), tempfile.gettempdir(), name)
            res['bare'].append(r.get('first'))
            last = i == STARTS - 1
            empty = cache if last else tempfile.mkdtemp(prefix='ne_first_cold_')
            name = unique('idn')
            r = one_start(route.node_cmd(name), dict(route.env, NUMBA_CACHE_DIR=empty),
                          route.cwd, name, until_compiled=240.0 if last else 0.0)
            if not last:
                shutil.rmtree(empty, ignore_errors=True)
            res['cold'].append(r.get('first'))
            res['errors'] += [r['error']] if 'error' in r else []
            if last:
                res['compiled'] = r.get('compiled')
        for _ in range(STARTS):
            name = unique('idn')
            r = one_start(route.node_cmd(name), dict(route.env, NUMBA_CACHE_DIR=cache),
                          route.cwd, name)
            res['warm'].append(r.get('first'))
            res['errors'] += [r['error']] if 'error' in r else []
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return res


def _median(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(np.median(xs)) if xs else None


def _add_rows(rep: Report, label: str, res: dict, rows: list) -> None:
    bare = _median(res['bare'])
    limit = None if bare is None else FACTOR * bare + SLACK
    for case in ('cold', 'warm'):
        got = _median(res[case])
        rows.append([label, case, ' / '.join('-' if x is None else f'{x:.2f}' for x in res[case]),
                     'n/a' if got is None else f'{got:.2f}',
                     'n/a' if bare is None else f'{bare:.2f}'])
        ok = None if got is None or limit is None else got <= limit
        rep.target(
            f'first answer, {label} route, {case} cache (vs bare rclpy node)',
            'n/a' if got is None else f'{got:.2f} s (bare {bare:.2f} s)',
            'n/a' if limit is None else f'<= {FACTOR:g} x bare + {SLACK:g} s = {limit:.2f} s', ok)
    done = res['compiled']
    rep.target(f'dynamics_backend compiled, {label} route, cold cache, {RATE:g} Hz stream',
               'not within 240 s' if done is None else f'{done:.1f} s after the start',
               f'<= {COMPILED_LIMIT:g} s', None if done is None else done <= COMPILED_LIMIT)


def section_first_answer(rep: Report) -> None:
    rep.add('## First answer after the start, venv and colcon routes', '')
    unique = _counter()

    def bare_cmd(name):
        return [sys.executable, str(HERE / 'echo_node.py'), *_ros_args(name)]

    rows, notes = [], []
    base = Path(tempfile.mkdtemp(prefix='ne_first_ws_'))
    try:
        routes = [venv_route()]
        colcon, note = colcon_route(base)
        notes.append(note)
        if colcon is not None:
            routes.append(colcon)
        for route in routes:
            res = measure_route(route, bare_cmd, unique)
            _add_rows(rep, route.label, res, rows)
            if res['compiled'] is not None:
                notes.append(f"{route.label}: compiled {res['compiled']:.1f} s after the start")
            notes += [f'{route.label}: {e[:200]}' for e in res['errors']]
        if colcon is None:
            rep.target('first answer, colcon route', 'n/a', f'<= {FACTOR:g} x bare + '
                       f'{SLACK:g} s', None)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    rep.add(*table(['route', 'cache', f'first answer of {STARTS} starts [s]', 'median [s]',
                    'bare rclpy node, median [s]'], rows))
    rep.add(
        '',
        'Wall time from starting the process to the first `~/feedforward` seen by '
        f'`benchmarks/streamer.py` (joint states at {RATE:g} Hz); the bare rclpy node '
        '(`echo_node.py`) starts alternately with the node, so both see the same load. Cold: '
        'an empty `NUMBA_CACHE_DIR` (the node serves the plain path while a child compiles); '
        'the last cold start streams on until `dynamics_backend` is `compiled`, and the warm '
        'starts use the cache it filled. ' + '; '.join(notes) + '.',
        '',
    )
