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
    for name, sig in entries.items():
        setattr(
            mod,
            name,
            numba.njit(sig, cache=cache, fastmath=False, error_model='numpy')(getattr(mod, name)),
        )
    return mod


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


def warmup() -> None:
    """
    Compile (or load from cache) every compiled kernel now.

    Never during the first control call.
    """
    mod = compiled()
    if mod is None:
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
