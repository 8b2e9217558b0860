"""Section "Batch": N = 10,000 samples per call against Pinocchio."""

from __future__ import annotations

import numpy as np

from .models import N_BATCH
from .models import panda
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med


def section_batch(rep: Report, rounds: int, plain: dict | None):
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin
    from helpers.reference import pinocchio_model

    m = panda()
    pm, pd, _ = pinocchio_model(m)
    Q, QD, QDD = state(m.dof, 2, N_BATCH)
    pool = pin.ModelPool(pm, 1)
    qt, qdt, qddt = (np.ascontiguousarray(x.T) for x in (Q, QD, QDD))  # pin wants (nq, N)
    tau_f = np.zeros((m.dof, N_BATCH), order='F')
    qtf, qdtf, qddtf = (np.asfortranarray(x.T) for x in (Q, QD, QDD))
    ref = pin.rneaInParallel(1, pool, qt, qdt, qddt)
    assert np.allclose(dyn.inverse_dynamics(m, Q, QD, QDD), np.asarray(ref).T, atol=1e-9)
    cases = {
        'inverse_dynamics': lambda: dyn.inverse_dynamics(m, Q, QD, QDD),
        'gravity_torques': lambda: dyn.gravity_torques(m, Q),
        'mass_matrix': lambda: dyn.mass_matrix(m, Q),
        'pin rneaInParallel': lambda: pin.rneaInParallel(1, pool, qt, qdt, qddt),
        'pin rneaInParallel (out)': lambda: pin.rneaInParallel(1, pool, qtf, qdtf, qddtf, tau_f),
        'pin gravity loop': lambda: [pin.computeGeneralizedGravity(pm, pd, x) for x in Q],
        'pin crba loop': lambda: [pin.crba(pm, pd, x) for x in Q],
    }
    t = interleaved(cases, max(3, rounds // 3), 0.0)
    pin_best = min(med(t['pin rneaInParallel']), med(t['pin rneaInParallel (out)']))
    pin_rate = N_BATCH / pin_best
    rows = []
    for name, ref_name in (
        ('inverse_dynamics', 'pin rneaInParallel'),
        ('gravity_torques', 'pin gravity loop'),
        ('mass_matrix', 'pin crba loop'),
    ):
        rate = N_BATCH / med(t[name])
        ok = rate >= pin_rate
        same = N_BATCH / med(t[ref_name]) if ref_name != 'pin rneaInParallel' else pin_rate
        rows.append(
            [
                f'`{name}`',
                f'{rate / 1e6:.2f}',
                f'{pin_rate / 1e6:.2f}',
                f'{same / 1e6:.2f} ({ref_name[4:]})',
                f'{rate / pin_rate:.2f}x',
                '>= 1x',
                'PASS' if ok else 'FAIL',
                f"{plain['batch'][name] / 1e6:.2f}" if plain else 'n/a',
            ]
        )
        rep.target(
            f'`{name}` batch N={N_BATCH:,} / rneaInParallel(1 thread)',
            f'{rate / pin_rate:.2f}x',
            '>= 1x',
            ok,
        )
    rep.add(f'## Batch, Panda, N = {N_BATCH:,} samples, million samples per second', '')
    rep.add(
        *table(
            [
                'function',
                'ours (JIT)',
                'Pinocchio `rneaInParallel(1, ...)`',
                'Pinocchio, same function',
                'ours / rneaInParallel',
                'target',
                'result',
                'ours, plain path (numpy vectorized)',
            ],
            rows,
        )
    )
    rep.add(
        '',
        'Ours: the public functions on `(N, 7)` arrays (checks included), returning `(N, 7)` / '
        '`(N, 7, 7)`. Pinocchio has a batch API only for RNEA (and ABA): '
        '`rneaInParallel(num_threads=1, ModelPool, q, v, a[, tau])` with `(nq, N)` arrays (best '
        'of '
        'the allocating and the `tau=` variant); for gravity and the mass matrix the '
        "'same function' column is a Python loop over `computeGeneralizedGravity` / `crba` "
        'calls. The target compares every function with `rneaInParallel`.',
        '',
    )
