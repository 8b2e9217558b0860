"""
No test leaves a process running: :mod:`helpers.processes`, tested in pytest runs of its own.

A small test file starts processes (``python -c 'sleep'``, no ROS): tests that fail on purpose
with their process in a fixture or a ``try/finally`` leave nothing behind and the run reports
only their failures; tests that pass but leak (a NodeProcess never closed, a bare ``Popen``)
make the run fail, and its report names each leaked process. Afterwards none of them runs.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

from helpers import ROOT
from helpers.processes import alive
from newton_euler_ros.node.processes import stop_process_group

INNER = textwrap.dedent(
    """
    import os
    import subprocess
    import sys

    from helpers.ros import NodeProcess
    import pytest

    SLEEP = [sys.executable, '-c', 'import time; time.sleep(120)']
    PIDS = os.environ['PIDS_FILE']
    KEPT = []


    def record(name, pid):
        with open(PIDS, 'a') as f:
            f.write(f'{name} {pid}\\n')


    @pytest.fixture
    def sleeper():
        proc = NodeProcess(SLEEP + ['in_a_fixture'])
        try:
            yield proc
        finally:
            proc.close()


    def test_fails_with_its_process_in_a_fixture(sleeper):
        record('fixture', sleeper.proc.pid)
        assert False, 'fails on purpose'


    def test_fails_with_its_process_in_try_finally():
        proc = NodeProcess(SLEEP + ['in_try_finally'])
        try:
            record('finally', proc.proc.pid)
            assert False, 'fails on purpose'
        finally:
            proc.close()


    def test_leaks_a_node_process():
        record('node_process', NodeProcess(SLEEP + ['leaked_node_process']).proc.pid)


    def test_leaks_a_bare_popen():
        KEPT.append(subprocess.Popen(SLEEP + ['leaked_popen']))
        record('popen', KEPT[-1].pid)
    """
)


def _run(tmp_path, selection: str):
    test_file = tmp_path / 'test_inner.py'
    test_file.write_text(INNER)
    (tmp_path / 'pytest.ini').write_text('[pytest]\n')
    pids_file = tmp_path / 'pids.txt'
    env = dict(
        os.environ,
        PIDS_FILE=str(pids_file),
        PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / 'test')]),
    )
    argv = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider']
    argv += ['-p', 'helpers.processes', '-k', selection, str(test_file)]
    done = subprocess.run(
        argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    pids = dict(line.split() for line in pids_file.read_text().splitlines())
    return done, {name: int(pid) for name, pid in pids.items()}


def test_failing_tests_stop_their_processes_and_the_run_names_no_leak(tmp_path):
    done, pids = _run(tmp_path, 'fails')
    out = done.stdout + done.stderr
    assert done.returncode == 1, out
    assert '2 failed' in out and 'fails on purpose' in out, out
    assert 'processes left running' not in out, out
    assert set(pids) == {'fixture', 'finally'}
    assert not [name for name, pid in pids.items() if alive(pid)], out


def test_a_run_that_leaks_fails_naming_each_process_and_stops_it(tmp_path):
    done, pids = _run(tmp_path, 'leaks')
    out = done.stdout + done.stderr
    assert '2 passed' in out, out
    assert done.returncode == 1, out  # the tests passed, the leaks fail the run
    assert 'processes left running' in out, out
    node_line = next(line for line in out.splitlines() if f"pid {pids['node_process']} " in line)
    assert 'leaked_node_process' in node_line, out
    assert 'test_inner.py::test_leaks_a_node_process' in node_line, out
    popen_line = next(line for line in out.splitlines() if f"pid {pids['popen']} " in line)
    assert 'leaked_popen' in popen_line and 'untracked child of pytest' in popen_line, out
    assert not [name for name, pid in pids.items() if alive(pid)], out


def test_stop_kills_a_process_that_ignores_sigterm_and_what_it_started():
    """SIGTERM first, SIGKILL after the timeout, to the whole process group."""
    code = textwrap.dedent(
        """
        import signal, subprocess, sys, time
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)'])
        print(child.pid, flush=True)
        time.sleep(120)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, '-c', code], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        child = int(proc.stdout.readline())
        rc, _ = stop_process_group(proc, signal.SIGTERM, timeout=0.5)
        assert rc is None  # it had to be killed
        assert proc.poll() == -signal.SIGKILL
        end = time.monotonic() + 5.0
        while alive(child) and time.monotonic() < end:
            time.sleep(0.02)
        assert not alive(child)
    finally:
        stop_process_group(proc, signal.SIGKILL, 5.0)
        proc.stdout.close()
