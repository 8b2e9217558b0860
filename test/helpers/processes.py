"""
Every process a test starts is stopped, and a run that leaves one running fails, naming it.

A pytest plugin (``test/conftest.py`` imports its hooks; ``-p helpers.processes`` loads it in
any other run):

* :func:`track` records a started ``Popen`` with the test that started it
  (:class:`helpers.ros.NodeProcess` tracks itself).
* After each test, a process started in the test's body (not in a fixture, which may outlive
  the test) that is still running is stopped (SIGTERM to its process group, SIGKILL after
  5 s) and recorded as left running by that test.
* At the end of the session, after every fixture's teardown: every tracked process still
  running (or a member of its process group), and every running descendant of this pytest
  process (a ``Popen`` nobody tracked), is stopped and recorded. The run then fails (exit
  code 1) and the report names each process: PID, command line, the test that started it.

multiprocessing's own helpers (the forkserver of :mod:`newton_euler_ros.identification.
mapreduce`, the resource tracker) are not counted: they end with this process by design.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess

from newton_euler_ros.node.processes import stop_process_group
import pytest

#: command-line fragments of multiprocessing's helper processes, which end with their parent
_MULTIPROCESSING_HELPERS = ('multiprocessing.forkserver', 'multiprocessing.resource_tracker')


@dataclasses.dataclass
class Started:
    """A process a test started: its Popen, command line, test and phase (setup/call)."""

    proc: subprocess.Popen
    argv: str
    test: str
    phase: str
    new_session: bool


#: every process started through :func:`track` in this session
STARTED: list[Started] = []
#: what was found still running (and then stopped): one line each
LEFT_RUNNING: list[str] = []
_current = {'test': '(outside a test)', 'phase': 'session'}


def track(proc: subprocess.Popen, argv, *, new_session: bool) -> subprocess.Popen:
    """Record ``proc`` (started from ``argv``) as started by the current test."""
    line = ' '.join(str(a) for a in argv) if not isinstance(argv, str) else argv
    STARTED.append(
        Started(proc, line, _current['test'], _current['phase'], new_session)
    )
    return proc


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except OSError:
        return False
    return True


def _running(entry: Started) -> bool:
    if entry.proc.poll() is None:
        return True
    return entry.new_session and _group_alive(entry.proc.pid)


def _stop(entry: Started, where: str) -> None:
    LEFT_RUNNING.append(
        f'pid {entry.proc.pid} ({entry.argv[:300]}), started by {entry.test}, {where}'
    )
    stop_process_group(entry.proc, signal.SIGTERM, 5.0, new_session=entry.new_session)


def _stat(pid: str) -> tuple[int, str] | None:
    """(parent PID, state letter) of ``pid`` from /proc, None if it is gone."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return int(fields[1]), fields[0]


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    stat = _stat(str(pid))
    return stat is not None and stat[1] not in 'ZX'


def _cmdline(pid: int) -> str:
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            return f.read().replace(b'\0', b' ').decode(errors='replace').strip()
    except OSError:
        return '?'


def running_descendants(root: int | None = None) -> list[tuple[int, str]]:
    """``(PID, command line)`` of every live (not zombie) descendant of ``root`` (this process)."""
    root = os.getpid() if root is None else root
    parents, states = {}, {}
    for name in os.listdir('/proc'):
        if name.isdigit():
            stat = _stat(name)
            if stat is not None:
                parents[int(name)], states[int(name)] = stat
    found, frontier = [], [root]
    while frontier:
        parent = frontier.pop()
        for pid, ppid in parents.items():
            if ppid == parent:
                frontier.append(pid)
                if states[pid] not in 'ZX':
                    found.append(pid)
    return [(pid, _cmdline(pid)) for pid in found]


def _untracked_descendants() -> list[tuple[int, str]]:
    return [
        (pid, line)
        for pid, line in running_descendants()
        if not any(helper in line for helper in _MULTIPROCESSING_HELPERS)
    ]


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Name the test processes are started by; stop what its body left running."""
    _current['test'], _current['phase'] = item.nodeid, 'setup'
    first = len(STARTED)
    try:
        return (yield)
    finally:
        for entry in STARTED[first:]:
            if entry.phase == 'call' and _running(entry):
                _stop(entry, 'still running after the test')
        _current['test'], _current['phase'] = '(outside a test)', 'session'


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    """Mark what starts here as started by the test body, not by a fixture."""
    _current['phase'] = 'call'
    try:
        return (yield)
    finally:
        _current['phase'] = 'teardown'


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    """After every fixture's teardown: stop and name what is still running; fail the run."""
    for entry in STARTED:
        if _running(entry):
            _stop(entry, 'still running at the end of the session')
    for pid, line in _untracked_descendants():
        LEFT_RUNNING.append(
            f'pid {pid} ({line[:300]}), an untracked child of pytest, still running at the '
            'end of the session'
        )
        _kill(pid)
    if not LEFT_RUNNING:
        return
    reporter = session.config.pluginmanager.get_plugin('terminalreporter')
    lines = ['processes left running by the tests (now stopped):'] + LEFT_RUNNING
    if reporter is not None:
        reporter.ensure_newline()
        reporter.write_sep('=', 'processes left running', red=True)
        for line in lines:
            reporter.write_line(line)
    else:
        print('\n'.join(lines))
    if session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
