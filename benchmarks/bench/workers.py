"""Bodies of the ``run.py --worker`` subprocesses: the plain path and a startup."""

from __future__ import annotations

import time

from .models import N_BATCH
from .models import panda
from .models import state
from .report import shown_path
from .timing import interleaved
from .timing import med


def worker_plain(rounds: int) -> dict:
    """NEWTON_EULER_JIT=0: single calls and one batch on the plain (vectorized numpy) path."""
    from newton_euler_ros import dynamics as dyn

    m = panda()
    q, qd, qdd = state(m.dof)
    single = interleaved(
        {
            'inverse_dynamics': lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            'gravity_torques': lambda: dyn.gravity_torques(m, q),
            'mass_matrix': lambda: dyn.mass_matrix(m, q),
        },
        rounds,
    )
    Q, QD, QDD = state(m.dof, 2, N_BATCH)
    batch = interleaved(
        {
            'inverse_dynamics': lambda: dyn.inverse_dynamics(m, Q, QD, QDD),
            'gravity_torques': lambda: dyn.gravity_torques(m, Q),
            'mass_matrix': lambda: dyn.mass_matrix(m, Q),
        },
        max(2, rounds // 3),
        0.0,
    )
    return {
        'status': dyn.jit_status(),
        'single': {k: med(v) for k, v in single.items()},
        'batch': {k: N_BATCH / med(v) for k, v in batch.items()},
    }


def worker_startup(scope: str = 'control') -> dict:
    """
    Import + model load + warmup + first call, timed from inside the process.

    ``scope``: of ``warmup``; ``'control'`` is what the node runs before it is ready.
    """
    t0 = time.perf_counter()
    from newton_euler_ros import dynamics as dyn

    t1 = time.perf_counter()
    m = panda()
    t2 = time.perf_counter()
    q, qd, qdd = state(m.dof)
    t2 = time.perf_counter()
    dyn.warmup(scope)
    t3 = time.perf_counter()
    dyn.inverse_dynamics(m, q, qd, qdd)
    dyn.gravity_torques(m, q)
    dyn.mass_matrix(m, q)
    t4 = time.perf_counter()
    dyn.inverse_dynamics(m, q, qd, qdd)
    dyn.gravity_torques(m, q)
    dyn.mass_matrix(m, q)
    t5 = time.perf_counter()
    import numba

    return {
        'import': t1 - t0,
        'model': t2 - t1,
        'warmup': t3 - t2,
        'first_calls': t4 - t3,
        'second_calls': t5 - t4,
        'status': dyn.jit_status(),
        'cache_dir': shown_path(numba.config.CACHE_DIR) if numba.config.CACHE_DIR else '(default)',
        'kernels_file': dyn._kernels.__file__,
    }
