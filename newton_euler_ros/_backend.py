"""
Choose how the kernels of :mod:`newton_euler_ros._kernels` run.

* ``plain``: the module itself on Python floats (always available).
* ``compiled``: a second copy of the same source file, every function ``numba.njit``-ed
  (optional extra ``jit``). Compiled code is cached on disk (``NUMBA_CACHE_DIR``, else
  numba's default: ``__pycache__`` beside the source, or ``~/.cache/numba`` for a read-only
  install; with no writable location at all it compiles in memory, in every process's
  ``warmup()``). Set ``NEWTON_EULER_JIT=0`` to disable.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
import threading

import numpy as np

from . import _kernels

__all__ = ['compiled', 'jit_available', 'warmup']

_FUNCTIONS = (
    'cross',
    'rot_t',
    'rot',
    'origin',
    'inertia_times',
    'rnea',
    'crba',
    'forward_kinematics',
    'jacobian_columns',
    'jacobian',
    'link_motions',
    'unit_inertia_times',
    'body_regressor_column',
    'joint_axis',
    'axis_to_child',
    'no_axes',
    'carry_axes',
    'link_block',
    'link_regressor',
    'regressor',
    'coulomb_signal',
    'joint_columns',
    'ldl_solve',
    'damped_wrench',
    'momentum_terms',
    'momentum_step',
    'momentum_start',
    'window_columns',
    'window_reserve',
    '_estimate_into',
    'estimate_peaks',
    'peak_of',
    '_window_step',
    'output_checks',
    '_peak',
    '_window_rows',
    'forward_dynamics',
    'kinetic_energy',
    '_motion_cross',
    '_force_cross',
    '_sym_times',
    '_inertia_apply',
    '_add3',
    '_add6',
    '_scale6',
    '_dot6',
    '_world_inertia',
    '_world_axis',
    '_world_body',
    'coriolis',
    'jacobian_to_tool',
    'rnea_batch',
    'crba_batch',
    'regressor_batch',
    'forward_dynamics_batch',
    'jacobian_batch',
    'coriolis_batch',
    'kinetic_energy_batch',
    '_finite',
    '_trig',
)
_lock = threading.Lock()
_state = {'loaded': False, 'module': None, 'error': None, 'uncached': None}


def _load():
    if os.environ.get('NEWTON_EULER_JIT', '1').strip().lower() in ('0', 'false', 'off', 'no'):
        _state['error'] = 'disabled by NEWTON_EULER_JIT=0'
        return None
    try:
        import numba
    except ImportError as exc:  # optional extra not installed
        _state['error'] = f'numba not installed ({exc})'
        return None
    try:
        with _scipy_hidden():
            return _compile(numba, cache=True)
    except (
        RuntimeError
    ) as exc:  # no writable cache location (read-only install and read-only HOME)
        if 'cannot cache' not in str(exc):
            raise
        _state['uncached'] = (
            'not cached: no writable cache folder (__pycache__ beside the package, '
            '~/.cache/numba); set NUMBA_CACHE_DIR, else every process compiles in warmup()'
        )
        with _scipy_hidden():
            return _compile(numba, cache=False)


#: what numba's BLAS probe imports (``numba.np.linalg.ensure_blas``); ``import numba`` itself
#: imports only the top-level ``scipy`` package (a version check, a few ms)
_BLAS_PROBE = 'scipy.linalg'


@contextlib.contextmanager
def _scipy_hidden():
    """
    Keep numba from importing scipy.linalg while it sets itself up (the kernels never use it).

    numba's first compile or cache load imports its numpy support, whose BLAS probe
    (``numba.np.arraymath._HAVE_BLAS``) imports ``scipy.linalg``: 0.25 s of a node start
    of about 1 s, and ~30 MB, for a flag that only picks how numba-compiled ``np.correlate``
    and ``np.convolve`` multiply (with its own loop instead of BLAS, same results). Nothing
    else changes: numba-compiled ``np.dot`` or ``np.linalg`` in the same process import
    scipy when they are compiled, and a process that imported scipy before is left alone.
    """
    if _BLAS_PROBE in sys.modules:
        yield
        return
    sys.modules[_BLAS_PROBE] = None  # "import scipy.linalg..." raises ImportError meanwhile
    try:
        yield
    finally:
        if _BLAS_PROBE in sys.modules and sys.modules[_BLAS_PROBE] is None:
            del sys.modules[_BLAS_PROBE]


def _compile(numba, cache: bool):
    spec = importlib.util.spec_from_file_location(
        'newton_euler_ros._kernels_compiled', _kernels.__file__
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # numba's on-disk cache re-imports the module by name
    spec.loader.exec_module(mod)
    for name in _FUNCTIONS:  # helpers first: the kernels resolve them as compiled globals
        setattr(
            mod,
            name,
            numba.njit(cache=cache, fastmath=False, error_model='numpy')(getattr(mod, name)),
        )
    # single-call entry points: explicit signatures (compiled or loaded from the cache now, and
    # no type dispatch per call). Inputs are typed as read-only any-layout float64 arrays, so
    # writable, read-only and strided arrays all match; anything else (lists, ints, (N, n))
    # raises TypeError and the caller takes its general path. The caller allocates the output
    # (cheaper than returning a numba-allocated array). Lists and tuples come packed into one
    # bytes object (dynamics._packed): the ``*_packed_entry`` functions.
    t = numba.types
    pack = t.Array(t.float64, 2, 'C', readonly=True)
    vec = t.Array(t.float64, 1, 'A', readonly=True)
    packed = t.Bytes(t.uint8, 1, 'C', readonly=True)
    mat = t.Array(t.float64, 2, 'A', readonly=True)
    entries = {
        'rnea_entry': t.boolean(pack, t.intp, vec, vec, vec, t.float64[::1]),
        'rnea_packed_entry': t.boolean(pack, t.intp, packed, t.float64[::1]),  # after rnea_entry
        'gravity_entry': t.boolean(pack, vec, t.float64[::1]),
        'crba_entry': t.boolean(pack, vec, t.float64[:, ::1]),
        'velocity_entry': t.boolean(pack, vec, vec, t.float64[::1]),
        'forward_dynamics_entry': t.boolean(pack, vec, vec, vec, t.float64[::1]),
        'jacobian_entry': t.boolean(
            pack, vec, vec, t.boolean, t.boolean, t.float64[:, ::1], t.float64[:, ::1]
        ),
        'coriolis_entry': t.boolean(pack, vec, vec, t.float64[:, ::1]),
        'kinetic_energy_entry': t.float64(pack, vec, vec),
        'regressor_entry': t.boolean(pack, vec, vec, vec, t.float64, t.float64, t.float64[:, ::1]),
        # lists and tuples, packed into one bytes object (after the entries they call)
        'velocity_packed_entry': t.boolean(pack, packed, t.float64[::1]),
        'forward_dynamics_packed_entry': t.boolean(pack, packed, t.float64[::1]),
        'jacobian_packed_entry': t.boolean(
            pack, packed, t.boolean, t.float64[:, ::1], t.float64[:, ::1]
        ),
        'coriolis_packed_entry': t.boolean(pack, packed, t.float64[:, ::1]),
        'kinetic_energy_packed_entry': t.float64(pack, packed),
        'observer_terms_entry': t.boolean(
            pack, vec, vec, vec, t.float64, t.float64[:, ::1], t.float64[:, ::1], t.float64[::1]
        ),
        'wrench_entry': t.boolean(mat, vec, t.float64, t.float64[::1]),
        'window_entry': t.boolean(
            pack, vec, t.float64[:, ::1], t.float64, vec, vec, vec, t.intp, t.intp, t.intp
        ),
        'output_checks_entry': t.Tuple((t.intp, t.float64))(
            vec, vec, mat, t.boolean, t.float64, vec, t.float64[::1], t.int64[::1]
        ),
        'observer_window_entry': t.Tuple((t.intp, t.float64, t.float64, t.intp, t.float64))(
            pack, vec, vec, vec, t.float64, t.float64[:, ::1], t.float64[:, ::1],
            t.float64[::1], t.float64[::1], t.float64[::1], t.float64, vec, t.float64,
            pack, vec, t.float64[:, ::1], t.int64[::1], t.intp, t.boolean,
            t.float64, t.float64, vec, t.intp, vec, vec, vec, t.float64[::1],
            t.boolean, t.boolean, vec, t.float64[::1], t.int64[::1],
        ),
    }
    _install_entries(numba, mod, entries, cache)
    return mod


def _install_entries(numba, mod, entries: dict, cache: bool) -> None:
    """
    Compile each entry point of ``entries`` (name: signature) at its first use.

    An entry's Python function leaves the module; the module's ``__getattr__`` compiles it
    (from the cache: about 10 ms an entry, measured) at the first ``mod.<entry>``, the entries
    it calls first (its code resolves them as compiled globals), and puts the dispatcher in
    its place. So a process loads only the entries it uses: :func:`warmup` loads them all,
    ``warmup('control')`` those of the node's control path (:data:`CONTROL_ENTRIES`).
    """
    pending = {name: (mod.__dict__.pop(name), sig) for name, sig in entries.items()}
    lock = threading.RLock()

    def load(name: str):
        with lock, _scipy_hidden():
            if name in mod.__dict__:  # loaded by another thread meanwhile
                return mod.__dict__[name]
            if name not in pending:
                raise AttributeError(f'module {mod.__name__!r} has no attribute {name!r}')
            fn, sig = pending[name]
            for callee in _entries_called(mod, fn, pending):
                load(callee)
            dispatcher = numba.njit(sig, cache=cache, fastmath=False, error_model='numpy')(fn)
            setattr(mod, name, dispatcher)
            del pending[name]
            return dispatcher

    mod.__getattr__ = load  # PEP 562: called for names not in the module's dict
    mod.PENDING_ENTRIES = pending  # what is not loaded yet (tests)
    mod.ENTRIES = tuple(entries)


def _entries_called(mod, fn, pending: dict) -> list[str]:
    """Return the pending entries ``fn`` calls, directly or through compiled helpers."""
    found, seen, todo = [], set(), [fn.__code__]
    while todo:
        for name in todo.pop().co_names:
            if name in seen:
                continue
            seen.add(name)
            if name in pending:
                found.append(name)
            helper = getattr(mod.__dict__.get(name), 'py_func', None)
            if helper is not None:
                todo.append(helper.__code__)
    return [name for name in found if pending[name][0] is not fn]


def compiled():
    """
    Return the numba-compiled kernel module.

    ``None`` when the JIT is unavailable/disabled.
    """
    if not _state['loaded']:
        with _lock:
            if not _state['loaded']:
                _state['module'] = _load()
                _state['loaded'] = True
    return _state['module']


def jit_available() -> bool:
    return compiled() is not None


def jit_status() -> str:
    """Human-readable: which path the dynamics functions use."""
    if compiled() is None:
        return f"plain Python ({_state['error']})"
    return 'compiled (numba)' + (f", {_state['uncached']}" if _state['uncached'] else '')


#: the compiled entries the node's control path calls: per joint state (arrays and packed
#: lists, the observer's step and its checked path, the tip wrench, the payload window, the
#: output checks), per trajectory (the batch inverse dynamics)
CONTROL_ENTRIES = (
    'rnea_entry',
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
    if scope not in ('all', 'control'):
        raise ValueError(f"scope: expected 'all' or 'control', got {scope!r}")
    mod = compiled()
    if mod is None:
        return
    if scope == 'control':
        _warm_control(mod)
        return
    k = np.zeros((3, mod.KERNEL_WIDTH))
    k[:, mod.R00] = k[:, mod.R11] = k[:, mod.R22] = 1.0
    k[1, mod.PRISMATIC] = 1.0
    z = np.zeros(2)
    ext = np.zeros(mod.EXT_WIDTH)
    p = np.zeros((3 + mod.PACK_EXTRA, mod.KERNEL_WIDTH))
    p[:3] = k
    p.setflags(write=False)
    mod.rnea_entry(p, 1, z, z, z, np.empty(2))
    b = bytes(8 * 6)  # the float64 zeros of three 2-joint lists, packed
    mod.rnea_packed_entry(p, 1, b, np.empty(2))
    mod.gravity_entry(p, z, np.empty(2))
    mod.crba_entry(p, z, np.empty((2, 2)))
    mod.velocity_entry(p, z, z, np.empty(2))
    mod.forward_dynamics_entry(p, z, z, z, np.empty(2))
    mod.jacobian_entry(p, z, z, True, True, np.empty((6, 2)), np.empty((6, 2)))
    mod.coriolis_entry(p, z, z, np.empty((2, 2)))
    mod.kinetic_energy_entry(p, z, z)
    mod.velocity_packed_entry(p, b[:32], np.empty(2))
    mod.forward_dynamics_packed_entry(p, b, np.empty(2))
    mod.jacobian_packed_entry(p, b[:32], True, np.empty((6, 2)), np.empty((6, 2)))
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
    mod.jacobian(k, z + 1.0, z, z, z, frames, np.zeros((6, 2)), np.zeros((6, 2)))
    zb = np.zeros((2, 2))
    mod.rnea_batch(k, zb + 1.0, zb, zb, zb, zb, ext, np.zeros((2, 2)))
    mod.crba_batch(k, zb + 1.0, zb, zb, np.zeros((2, 2, 2)))
    mod.forward_dynamics_batch(k, zb + 1.0, zb, zb, zb, zb, ext, np.zeros((2, 2)))
    j6 = np.zeros((2, 6, 2))
    mod.jacobian_batch(k, zb + 1.0, zb, zb, zb, True, j6, np.zeros((2, 6, 2)))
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
