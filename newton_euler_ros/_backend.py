"""
Choose how the kernels of the package :mod:`newton_euler_ros._kernels` run.

* ``plain``: the package itself on Python floats (always available).
* ``compiled``: a second copy of the same source files, every function they define
  ``numba.njit``-ed (numba: a runtime dependency; built by :mod:`newton_euler_ros._jit`); the
  entry points with the signatures stated beside them
  (:func:`newton_euler_ros._kernels.signature.entry`). Compiled code is cached on
  disk (``NUMBA_CACHE_DIR``, else numba's default: ``__pycache__`` beside the source, or
  ``~/.cache/numba`` for a read-only install; with no writable location at all it compiles in
  memory, in every process's ``warmup()``), and the cache is fresh only while every kernel
  file is unchanged (:func:`kernel_stamp`). Set ``NEWTON_EULER_JIT=0`` to disable.

A running process switches from the plain to the compiled path with :func:`use_plain`,
:func:`load_compiled` and :func:`use_compiled` (the node, while a child fills a cold cache:
:func:`cache_ready`, :mod:`newton_euler_ros.warm_cache`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import logging
import os
import threading

import numpy as np

from . import _kernels
from ._jit import compile_package
from ._jit import kernel_stamp
from ._jit import scipy_hidden

__all__ = [
    'backend_state',
    'cache_dir',
    'cache_ready',
    'compiled',
    'disabled',
    'jit_available',
    'unavailable',
    'load_compiled',
    'use_compiled',
    'use_plain',
    'warmup',
]

_lock = threading.Lock()
_state = {
    'loaded': False,
    'module': None,
    'error': None,
    'uncached': None,
    'compiling': False,
    'warned': False,
}


def disabled() -> str | None:
    """Return ``'disabled by NEWTON_EULER_JIT=0'`` where that is set (cheap), else None."""
    if os.environ.get('NEWTON_EULER_JIT', '1').strip().lower() in ('0', 'false', 'off', 'no'):
        return 'disabled by NEWTON_EULER_JIT=0'
    return None


def unavailable() -> str | None:
    """Return why there is no compiled path (``NEWTON_EULER_JIT=0``, no numba), else None."""
    if disabled() is not None:
        return disabled()
    try:
        import numba  # noqa: F401
    except ImportError as exc:  # not installed (a runtime dependency, yet the fallback stays)
        return f'numba not installed ({exc})'
    return None


def _load() -> tuple:
    """Build the compiled kernel module: ``(module or None, why not, why not cached)``."""
    why = unavailable()
    if why is not None:
        return (None, why, None) if why.startswith('disabled') else _fallback(why)
    import numba
    _say_if_cold()
    try:
        with scipy_hidden():
            return compile_package(numba, kernel_stamp()), None, None
    except (
        RuntimeError
    ) as exc:  # no writable cache location (read-only install and read-only HOME)
        if 'cannot cache' not in str(exc):
            raise
    uncached = (
        'not cached: no writable cache folder (__pycache__ beside the package, '
        '~/.cache/numba); set NUMBA_CACHE_DIR, else every process compiles in warmup()'
    )
    with scipy_hidden():
        return compile_package(numba, None), None, uncached


def _say_if_cold() -> None:
    """
    Say once that the kernels compile now, when no warmup has filled the disk cache yet.

    A first use after an install or an upgrade is otherwise a silence of seconds to a minute
    (``warmup('control')``: 19 s on a quiet 2-core machine, 33 s for every kernel).
    """
    if not (cache_ready('all') or cache_ready('control')):
        logging.getLogger(__name__).warning(
            'newton_euler_ros: compiling the numba kernels at their first use after an install '
            'or upgrade (seconds each, up to a minute in all on a 2-core machine; cached '
            'afterwards; NEWTON_EULER_JIT=0 runs the plain path instead)'
        )


def _fallback(reason: str) -> tuple:
    """Say once in the log that the plain path serves (numba missing): ``_load``'s result."""
    if not _state['warned']:
        _state['warned'] = True
        logging.getLogger(__name__).warning(
            'newton_euler_ros: the plain-Python path serves the dynamics (%s)', reason
        )
    return None, reason, None


def compiled():
    """
    Return the numba-compiled kernel module.

    ``None`` when the JIT is unavailable/disabled.
    """
    if not _state['loaded']:
        with _lock:
            if not _state['loaded']:
                _state['module'], _state['error'], _state['uncached'] = _load()
                _state['loaded'] = True
    return _state['module']


def jit_available() -> bool:
    return compiled() is not None


def jit_status() -> str:
    """Human-readable: which path the dynamics functions use."""
    if compiled() is None:
        return f"plain Python ({_state['error']})"
    return 'compiled (numba)' + (f", {_state['uncached']}" if _state['uncached'] else '')


def backend_state() -> str:
    """
    Return which path serves the dynamics now: ``'plain'``, ``'compiling'`` or ``'compiled'``.

    ``'compiling'``: the plain path, while the compiled kernels are being compiled or loaded to
    replace it (:func:`use_plain` with ``compiling``).
    """
    if _state['loaded'] and _state['module'] is not None:
        return 'compiled'
    return 'compiling' if _state['compiling'] else 'plain'


def use_plain(reason: str, compiling: bool = False) -> None:
    """
    Serve the plain path from now on: :func:`compiled` returns ``None``, nothing is compiled.

    ``reason`` is what :func:`jit_status` names; ``compiling``: the compiled kernels are on
    their way (:func:`backend_state`), for :func:`use_compiled` to put in place.
    """
    with _lock:
        _state.update(loaded=True, module=None, error=reason, uncached=None, compiling=compiling)


def load_compiled(scope: str = 'control') -> tuple:
    """
    Build the compiled kernel module and load ``scope``'s kernels, without using it yet.

    Returns ``(module, None)``, or ``(None, why)`` where there is no compiled path. From a
    warm cache this costs the import of numba and about 10 ms a kernel; the calls in this
    process go on meanwhile on the path they use. :func:`use_compiled` puts it in place.
    """
    _check_scope(scope)
    module, error, uncached = _load()
    if module is not None:
        module.UNCACHED = uncached
        _warm(module, scope)
    return module, error


def use_compiled(module) -> None:
    """Serve the compiled path of ``module`` (from :func:`load_compiled`) from the next call."""
    with _lock:
        _state.update(
            loaded=True, module=module, error=None, uncached=module.UNCACHED, compiling=False
        )


def cache_dir() -> str | None:
    """
    Return the folder numba caches the kernels in, or ``None`` where it has none.

    numba's choice: ``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the kernel files where
    that is writable, else the user's cache (``$XDG_CACHE_HOME/numba``, ``~/.cache/numba``).
    ``None``: numba missing, or no writable folder (the compiled kernels then live in memory
    only, in the process that compiles them).
    """
    try:
        from numba.core.caching import FunctionCache
    except ImportError:
        return None
    try:
        return FunctionCache(_kernels.output_checks).cache_path
    except RuntimeError:  # 'cannot cache ...': no writable location
        return None


def _marker(scope: str) -> str | None:
    """
    Return the file that says ``scope``'s kernels of these kernel files are cached.

    In ``NUMBA_CACHE_DIR``, else ``$XDG_CACHE_HOME/newton_euler_ros`` (``~/.cache``), named
    with the kernel folder, :func:`kernel_stamp` and numba's version: found without importing
    numba (0.5-1 s of a node start). ``None``: no numba.
    """
    try:
        version = importlib.metadata.version('numba')
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = os.environ.get('NUMBA_CACHE_DIR') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache'),
        'newton_euler_ros',
    )
    source = hashlib.sha256(os.path.dirname(_kernels.__file__).encode()).hexdigest()[:16]
    stamp = kernel_stamp().hex()[:24]
    return os.path.join(folder, f'newton_euler_ros-{scope}-{source}-{stamp}-numba{version}.ok')


def _mark_cached(scope: str) -> None:
    """Write :func:`_marker`: numba's cache folder and how many index files it has."""
    folder, marker = cache_dir(), _marker(scope)
    if folder is None or marker is None:
        return
    indexes = len([f for f in os.listdir(folder) if f.endswith('.nbi')])
    try:
        os.makedirs(os.path.dirname(marker), exist_ok=True)
        with open(marker, 'w') as f:
            f.write(f'{folder}\n{indexes}\n')
    except OSError:  # nowhere to write it: the next start takes the cache as cold
        pass


def _marked(scope: str) -> bool:
    marker = _marker(scope)
    try:
        with open(marker) as f:
            folder, indexes = f.read().split('\n')[:2]
        return len([f for f in os.listdir(folder) if f.endswith('.nbi')]) >= int(indexes)
    except (OSError, TypeError, ValueError):  # none, or numba's cache folder emptied since
        return False


def cache_ready(scope: str = 'control') -> bool:
    """
    Tell whether ``scope``'s compiled kernels are in the disk cache (loading them is quick).

    Cheap, without importing numba: the file :func:`_marker` that :func:`warmup` writes after
    it has loaded or compiled ``scope`` with a disk cache, and numba's index files still in
    the folder it names. A change of any kernel file or of numba's version: not ready.
    ``'all'`` covers ``'control'``.
    """
    _check_scope(scope)
    if disabled() is not None:
        return False
    return any(_marked(s) for s in (('all',) if scope == 'all' else ('all', scope)))


#: what :func:`warmup` loads: every kernel, or those of the node's control path
SCOPES = ('all', 'control')
#: the compiled entries the node's control path calls: per joint state (arrays and packed
#: lists, the observer's step and its checked path, the tip wrench, the payload window, the
#: output checks; a base IMU's moving base and its differentiator), per wrench of an F/T
#: sensor (the tool's load from the tool frame's motion), per trajectory (the batch inverse
#: dynamics)
CONTROL_ENTRIES = (
    'rnea_entry',
    'rnea_moving_entry',
    'base_terms_entry',
    'tool_load_entry',
    'window_slope',
    'rnea_packed_entry',
    'gravity_entry',
    'crba_entry',
    'output_checks_entry',
    'observer_terms_entry',
    'observer_window_entry',
    'wrench_entry',
    'window_entry',
)


def warmup(scope: str = 'all') -> None:
    """
    Compile (or load from cache) the compiled kernels now, never during a first call.

    ``scope``: ``'all'`` every kernel; ``'control'`` only those of the node's control path
    (:data:`CONTROL_ENTRIES`, the single-state inverse dynamics of a contact wrench, the batch
    one of trajectories): 0.05 s less than ``'all'`` on a quiet machine, 0.2-0.25 s on a
    loaded one (``make bench``: 0.49 against 0.55 s; 0.68-0.74 against 0.93 s under load,
    warm cache), and 19 s instead of 33 s to compile on a cold one. Any other kernel then
    loads at its first call (about 10 ms from the cache).
    """
    _check_scope(scope)
    mod = compiled()
    if mod is not None:
        _warm(mod, scope)


def _check_scope(scope: str) -> None:
    if scope not in SCOPES:
        raise ValueError(f"scope: expected 'all' or 'control', got {scope!r}")


def _warm(mod, scope: str) -> None:
    """Load ``scope``'s kernels of ``mod``; with a disk cache, mark them cached."""
    if scope == 'control':
        _warm_control(mod)
    else:
        _warm_all(mod)
    if mod.CACHED:
        _mark_cached(scope)


def _warm_all(mod) -> None:
    """Load every kernel (:func:`warmup` ``'all'``)."""
    k = np.zeros((3, mod.KERNEL_WIDTH))
    k[:, mod.R00] = k[:, mod.R11] = k[:, mod.R22] = 1.0
    k[1, mod.PRISMATIC] = 1.0
    z = np.zeros(2)
    ext = np.zeros(mod.EXT_WIDTH)
    p = np.zeros((3 + mod.PACK_EXTRA, mod.KERNEL_WIDTH))
    p[:3] = k
    p.setflags(write=False)
    mod.rnea_entry(p, 1, z, z, z, np.empty(2))
    mod.rnea_moving_entry(p, 1, z, z, z, np.zeros(3), np.zeros(3), np.zeros(3), np.empty(2))
    mod.tool_motion_entry(p, 1, z, z, z, np.zeros(3), np.zeros(3), np.zeros(3), np.empty(9))
    z3, sensor = np.zeros(3), np.zeros(mod.SENSOR_WIDTH)
    mod.tool_load_entry(p, 1, z, z, z, z3, z3, z3, sensor, np.empty(6))
    mod.window_slope(z, np.zeros((2, 3)), 0, 2, np.empty(3))
    mod.base_terms_entry(p, z, z, z3, z3, z3, True, np.empty(2), np.empty(2))
    b = bytes(8 * 6)  # the float64 zeros of three 2-joint lists, packed
    mod.rnea_packed_entry(p, 1, b, np.empty(2))
    mod.gravity_entry(p, z, np.empty(2))
    mod.crba_entry(p, z, np.empty((2, 2)))
    mod.velocity_entry(p, z, z, np.empty(2))
    mod.forward_dynamics_entry(p, z, z, z, np.empty(2))
    mod.jacobian_entry(p, z, z, 0, True, True, np.empty((6, 2)), np.empty((6, 2)))
    mod.coriolis_entry(p, z, z, np.empty((2, 2)))
    mod.kinetic_energy_entry(p, z, z)
    mod.velocity_packed_entry(p, b[:32], np.empty(2))
    mod.forward_dynamics_packed_entry(p, b, np.empty(2))
    mod.jacobian_packed_entry(p, b[:32], 0, True, np.empty((6, 2)), np.empty((6, 2)))
    mod.coriolis_packed_entry(p, b[:32], np.empty((2, 2)))
    mod.kinetic_energy_packed_entry(p, b[:32])
    y = np.zeros((2, 2 * (mod.LINK_PARAMETERS + mod.JOINT_PARAMETERS)))
    mod.regressor_entry(p, z, z, z, 0.01, 0.0, y)
    state = np.zeros((mod.OBS_ROWS, 2))
    mod.observer_terms_entry(p, z, z, z, 0.0, state, np.empty((2, 2)), np.empty(2))
    mod.wrench_entry(state[mod.OBS_JACOBIAN:], z, 1.0, np.empty(6))
    window = np.zeros((3, mod.window_columns(2)[-1]))
    mod.window_entry(p, np.zeros(3), window, 0.0, z, z, z, 0, 1, 1)
    mod.output_checks_entry(
        z, z, np.zeros((2, 2)), True, 1.0, z, np.zeros(2), np.zeros(2, dtype=np.int64)
    )
    mod.observer_window_entry(
        p, z, z, z, 0.0, state, np.empty((2, 2)), np.empty(2), np.empty(2), np.empty(6), 1.0,
        z, 1.0, p, np.zeros(3), window, np.zeros(mod.RING_FIELDS, dtype=np.int64), 16, False,
        0.0, 0.0, z, 1, z, z, z, np.empty(2), True, True, z, np.zeros(2),
        np.zeros(2, dtype=np.int64),
    )
    k.setflags(write=False)  # as RobotModel.kernel_data(): the types the dynamics functions pass
    mod.rnea(k, z + 1.0, z, z, z, z, ext, np.zeros(2))
    mod.crba(k, z + 1.0, z, z, np.zeros((2, 2)))
    frames = np.zeros((3, mod.FRAME_WIDTH))
    mod.forward_kinematics(k, z + 1.0, z, z, frames)
    mod.jacobian(k, z + 1.0, z, z, z, frames, 0, np.zeros((6, 2)), np.zeros((6, 2)))
    zb = np.zeros((2, 2))
    mod.rnea_batch(k, zb + 1.0, zb, zb, zb, zb, ext, np.zeros((2, 2)))
    mod.crba_batch(k, zb + 1.0, zb, zb, np.zeros((2, 2, 2)))
    mod.forward_dynamics_batch(k, zb + 1.0, zb, zb, zb, zb, ext, np.zeros((2, 2)))
    j6 = np.zeros((2, 6, 2))
    mod.jacobian_batch(k, zb + 1.0, zb, zb, zb, 0, True, j6, np.zeros((2, 6, 2)))
    mod.coriolis_batch(k, zb + 1.0, zb, zb, zb, np.zeros((2, 2, 2)))
    mod.kinetic_energy_batch(k, zb + 1.0, zb, zb, zb, np.zeros(2))


def _warm_control(mod) -> None:
    """Load the control path's kernels (:func:`warmup` ``'control'``)."""
    for name in CONTROL_ENTRIES:
        getattr(mod, name)
    k = np.zeros((3, mod.KERNEL_WIDTH))
    k[:, mod.R00] = k[:, mod.R11] = k[:, mod.R22] = 1.0
    k.setflags(write=False)  # as RobotModel.kernel_data()
    z, zb, ext = np.zeros(2), np.zeros((2, 2)), np.zeros(mod.EXT_WIDTH)
    mod.rnea(k, z + 1.0, z, z, z, z, ext, np.zeros(2))  # a contact wrench from the topic
    mod.rnea_batch(k, zb + 1.0, zb, zb, zb, zb, ext, np.zeros((2, 2)))  # trajectories
