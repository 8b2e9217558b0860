"""
A process switches from the plain to the compiled path at run time, with the same results.

:func:`_backend.use_plain`, :func:`_backend.load_compiled`, :func:`_backend.use_compiled`
(what the node's :class:`~newton_euler_ros.node.backend_switch.BackendSwitch` does), the
cache check the node makes before it (keyed on every kernel file), and the node's switch
with no writable cache folder (a read-only install with a read-only home).
"""

import os
import subprocess
import sys
import threading

from helpers import load
from helpers import ROOT
from newton_euler_ros import _backend
from newton_euler_ros import _kernels
from newton_euler_ros import dynamics
from newton_euler_ros import warm_cache
from newton_euler_ros.node import backend_switch
import numpy as np
import pytest

TOL = 1e-12
needs_jit = pytest.mark.skipif(
    _backend.unavailable() is not None, reason=f'no compiled path: {_backend.unavailable()}'
)


@pytest.fixture
def restored_backend():
    """Put the backend state of this process back as it was after the test."""
    saved = dict(_backend._state)
    yield
    _backend._state.update(saved)


def _results(model, states):
    return [
        np.concatenate([
            dynamics.inverse_dynamics(model, q, qd, qdd),
            dynamics.gravity_torques(model, q),
            dynamics.mass_matrix(model, q).ravel(),
        ])
        for q, qd, qdd in states
    ]


@needs_jit
def test_plain_then_compiled_in_one_process_gives_the_same_results(restored_backend):
    model = load('panda').with_friction(viscous=np.full(7, 0.2), coulomb=np.full(7, 0.5))
    rng = np.random.default_rng(3)
    states = [rng.uniform(-2, 2, (3, model.dof)) for _ in range(5)]
    _backend.use_plain('test', compiling=True)
    assert _backend.compiled() is None and _backend.backend_state() == 'compiling'
    assert _backend.jit_status() == 'plain Python (test)'
    plain = _results(model, states)
    module, why = _backend.load_compiled('control')
    assert why is None and module is not None
    assert _backend.compiled() is None  # loaded, not yet in use
    _backend.use_compiled(module)
    assert _backend.compiled() is module and _backend.backend_state() == 'compiled'
    assert _backend.jit_status().startswith('compiled (numba)')
    compiled = _results(model, states)
    for a, b in zip(plain, compiled):
        assert np.max(np.abs(a - b) / (1.0 + np.abs(a))) <= TOL
    _backend.use_plain('test again')
    assert _backend.backend_state() == 'plain' and _results(model, states[:1])[0].size


@needs_jit
def test_the_cache_check_is_keyed_on_every_kernel_file(restored_backend, monkeypatch):
    """A control warmup marks the cache; another kernel file content (an upgrade) does not."""
    _backend.warmup('control')
    if _backend.cache_dir() is None:
        pytest.skip('no writable numba cache folder here')
    assert _backend.cache_ready('control')
    real = _backend.kernel_stamp()
    monkeypatch.setattr(_backend, 'kernel_stamp', lambda folder=None: bytes(32))
    assert real != bytes(32) and not _backend.cache_ready('control')
    monkeypatch.setattr(_backend, 'kernel_stamp', lambda folder=None: real)
    assert _backend.cache_ready('control')
    monkeypatch.setenv('NEWTON_EULER_JIT', '0')
    assert not _backend.cache_ready('control')


def test_cache_dir_follows_numba_cache_dir(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(ROOT))
    code = 'from newton_euler_ros import _backend; print(_backend.cache_dir())'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True, timeout=120).stdout.strip()
    if out == 'None':
        pytest.skip('no numba here')
    assert out.startswith(str(tmp_path)), out


def test_no_writable_cache_folder_the_child_compiles_nothing_and_says_why(
    monkeypatch, capsys
):
    """A read-only install and home: a compile in the child could not be shared."""
    monkeypatch.setattr(_backend, 'cache_dir', lambda: None)
    monkeypatch.setattr(warm_cache.os, 'nice', lambda n: 0)
    monkeypatch.setattr(_backend, 'warmup', lambda scope: pytest.fail('compiled'))
    assert warm_cache.main(['control']) == 1
    assert 'NUMBA_CACHE_DIR' in capsys.readouterr().err or _backend.unavailable()


def test_a_child_that_cannot_cache_keeps_the_plain_path_and_says_why(
    restored_backend, monkeypatch, tmp_path
):
    """The node's side: the child's last line in one warning, the plain path stays."""
    _backend.use_plain('as a fresh process starts')  # an earlier test may have compiled
    monkeypatch.setattr(_backend, 'cache_ready', lambda scope='control': False)
    monkeypatch.delenv('NEWTON_EULER_JIT', raising=False)
    child = tmp_path / 'child'
    child.write_text(
        '#!/bin/sh\necho "warm_cache: no writable cache folder for the compiled kernels '
        '(set NUMBA_CACHE_DIR to a writable folder)" >&2\nexit 1\n'
    )
    child.chmod(0o755)
    info, warnings = [], []
    switch = backend_switch.BackendSwitch(
        threading.Lock(), info.append, warnings.append, python=str(child)
    )
    switch.start()
    assert _backend.backend_state() == 'compiling' and _backend.compiled() is None
    switch._thread.join(30.0)
    switch.stop()
    assert len(info) == 1 and 'child process' in info[0], info
    assert len(warnings) == 1 and 'NUMBA_CACHE_DIR' in warnings[0], warnings
    assert _backend.backend_state() == 'plain' and _backend.compiled() is None
    assert 'NUMBA_CACHE_DIR' in _backend.jit_status()


def test_the_child_refuses_a_bad_scope():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run(
        [sys.executable, '-m', backend_switch.CHILD_MODULE, 'everything'],
        env=env, capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 2 and "got 'everything'" in done.stderr


def test_without_numba_the_plain_path_is_said_once_in_the_log(
    restored_backend, monkeypatch, caplog
):
    monkeypatch.setattr(_backend, 'unavailable', lambda: 'numba not installed (test)')
    monkeypatch.setitem(_backend._state, 'warned', False)
    with caplog.at_level('WARNING', logger=_backend.__name__):
        first, second = _backend._load(), _backend._load()
    assert first == second == (None, 'numba not installed (test)', None)
    lines = [r.getMessage() for r in caplog.records if r.name == _backend.__name__]
    assert lines == ['newton_euler_ros: the plain-Python path serves the dynamics '
                     '(numba not installed (test))']


@needs_jit
def test_the_node_logic_built_on_the_plain_path_switches_with_its_observer(restored_backend):
    """Built plain (the observer's compiled step not looked up), switched: the same numbers."""
    from helpers import CONFIG_DIR
    from newton_euler_ros.node import InverseDynamicsLogic
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file

    flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
    rng = np.random.default_rng(5)
    states = rng.uniform(-1.0, 1.0, (40, 3, 7))
    module, _ = _backend.load_compiled('control')

    def run(switch_at):
        _backend.use_plain('test', compiling=True)
        logic = InverseDynamicsLogic(flat)
        names, seen = list(logic.model.joint_names), []
        for k, (q, qd, e) in enumerate(states):
            if k == switch_at:
                _backend.use_compiled(module)
            t = 1.0 + 1e-3 * k
            out = logic.on_joint_state(names, q, qd, t, t, effort=e)
            seen.append(np.concatenate([out.tau, out.gravity]))
        observer = logic.effort.observer
        residual = observer._state[_kernels.OBS_R]  # the external-torque estimate r
        return np.append(seen, residual), observer.samples, observer._entry is not None

    switched, samples, stepped = run(20)
    plain, plain_samples, _ = run(len(states))
    assert stepped and samples == plain_samples > 30
    assert np.max(np.abs(switched - plain) / (1.0 + np.abs(plain))) <= TOL


def test_a_cold_cache_is_said_in_the_log_before_the_kernels_compile(tmp_path):
    """A first use after an install says that it compiles (a silence of up to a minute)."""
    code = (
        'from newton_euler_ros import _backend\n'
        'print("module", _backend.compiled() is not None)\n'
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'cache'),
               XDG_CACHE_HOME=str(tmp_path / 'xdg'), HOME=str(tmp_path))
    env.pop('NEWTON_EULER_JIT', None)
    run = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=120, cwd=str(ROOT))
    assert run.returncode == 0, run.stderr
    if 'module True' not in run.stdout:
        pytest.skip(f'no compiled path here: {run.stderr.strip()[-200:]}')
    assert 'compiling the numba kernels at their first use' in run.stderr


@needs_jit
def test_a_warm_cache_loads_on_the_thread_only_after_the_node_is_configured(
    restored_backend, monkeypatch
):
    """The node serves plain at once; the warm load waits for release(), then switches."""
    _backend.use_plain('as a fresh process starts')
    monkeypatch.setattr(_backend, 'cache_ready', lambda scope='control': True)
    monkeypatch.delenv('NEWTON_EULER_JIT', raising=False)
    loads = []
    real_load = _backend.load_compiled

    def counted_load(scope):
        loads.append(scope)
        return real_load(scope)

    monkeypatch.setattr(_backend, 'load_compiled', counted_load)
    info, warnings = [], []
    switch = backend_switch.BackendSwitch(threading.Lock(), info.append, warnings.append)
    switch.start()
    try:
        assert _backend.backend_state() == 'compiling' and _backend.compiled() is None
        switch._thread.join(0.5)
        assert switch._thread.is_alive() and loads == []  # waits for the node
        switch.release()
        switch._thread.join(60.0)
        assert loads == ['control'] and _backend.backend_state() == 'compiled'
        assert len(info) == 1 and 'compiled path in use' in info[0] and not warnings
    finally:
        switch.stop()


def test_a_node_stopped_before_it_is_configured_does_not_load(restored_backend, monkeypatch):
    """stop() ends a thread still waiting for release(): nothing loads, the plain path stays."""
    _backend.use_plain('as a fresh process starts')
    monkeypatch.setattr(_backend, 'cache_ready', lambda scope='control': True)
    monkeypatch.setattr(_backend, 'disabled', lambda: None)
    monkeypatch.setattr(_backend, 'load_compiled', lambda scope: pytest.fail('loaded'))
    switch = backend_switch.BackendSwitch(threading.Lock(), print, print)
    switch.start()
    switch.stop()
    assert not switch._thread.is_alive() and _backend.backend_state() == 'plain'
