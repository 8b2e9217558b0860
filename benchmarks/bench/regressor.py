"""Section "Regressor and identification", and its ``ident`` worker."""

from __future__ import annotations

import time

import numpy as np

from .models import N_BATCH
from .models import panda
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import ratio
from .timing import run_worker
from .timing import us


#: 1 h of 7-joint data at 1 kHz
IDENT_SAMPLES = 3_600_000
IDENT_CHUNK = 100_000


def pinocchio_regressor(model, pm, pd, q, qd, qdd):
    """
    Build our full regressor from Pinocchio's joint-torque regressor.

    Our full regressor ``(N, n, 13 n)`` with the link columns from Pinocchio's
    ``computeJointTorqueRegressor`` (one call per sample) and the armature, viscous and
    Coulomb columns built with numpy, as our ``regressor`` builds them.
    """
    import importlib

    import pinocchio as pin

    # the module (the package re-exports its function ``regressor`` under the same name)
    reg = importlib.import_module('newton_euler_ros.identification.regressor')
    n = model.dof
    y = np.zeros((q.shape[0], n, reg.parameter_count(n)))
    y[..., : reg.LINK_PARAMETERS * n] = [
        pin.computeJointTorqueRegressor(pm, pd, a, b, c) for a, b, c in zip(q, qd, qdd)
    ]
    diag = np.arange(n)
    for cols, signal in (
        (reg.armature_columns(n), qdd),
        (reg.viscous_columns(n), qd),
        (reg.coulomb_columns(n), reg.coulomb_signal(model, qd, qdd)),
    ):
        y[..., diag, cols] = signal
    return y


def pinocchio_normal_equations(model, pm, pd, samples, base):
    """
    Build the normal equations from :func:`pinocchio_regressor`.

    The normal equations of ``identification.normal_equations`` (unit weights), built
    from :func:`pinocchio_regressor` in chunks of ``identification.normal.CHUNK`` samples.
    """
    from newton_euler_ros.identification import normal as ne

    n = model.dof
    total = ne.NormalEquations.zero(base, n)
    for start in range(0, len(samples), ne.CHUNK):
        part = slice(start, start + ne.CHUNK)
        q, qd, qdd = samples.q[part], samples.qd[part], samples.qdd[part]
        effort = samples.effort[part]
        y = pinocchio_regressor(model, pm, pd, q, qd, qdd)
        target = effort - ne.known_torques(model, base, y, q, qd, qdd)
        # the reduction of identification.normal_equations (unit weights): joints first, one
        # batched matrix product per chunk
        yb = np.take(y, base.independent, axis=2).transpose(1, 0, 2).copy()  # (n, N, r)
        yb_t = yb.transpose(0, 2, 1)
        total = total + ne.NormalEquations(
            np.matmul(yb_t, yb),
            np.matmul(yb_t, target.T[..., None])[..., 0],
            np.einsum('tj,tj->j', target, target),
            np.full(n, float(q.shape[0])),
            effort.min(axis=0),
            effort.max(axis=0),
            int(q.shape[0]),
            base.names,
        )
    return total


def time_regressor(rounds: int) -> dict:
    """
    Time ``identification.regressor`` against ``computeJointTorqueRegressor`` on the Panda.

    One state and a batch of ``N_BATCH // 10``, after checking that our full regressor equals
    :func:`pinocchio_regressor` (Pinocchio's link columns and our joint columns).
    """
    from helpers.reference import pinocchio_model
    from newton_euler_ros import identification as ident
    import pinocchio as pin

    m = panda()
    pm, pd, _ = pinocchio_model(m)
    n = m.dof
    q, qd, qdd = state(n)
    nb = N_BATCH // 10
    Q, QD, QDD = state(n, 7, nb)
    full = pinocchio_regressor(m, pm, pd, q[None], qd[None], qdd[None])[0]
    assert np.allclose(ident.regressor(m, q, qd, qdd), full, rtol=0, atol=1e-9)
    full = pinocchio_regressor(m, pm, pd, Q, QD, QDD)
    assert np.allclose(ident.regressor(m, Q, QD, QDD), full, rtol=0, atol=1e-9)
    single = interleaved(
        {
            'ours': lambda: ident.regressor(m, q, qd, qdd),
            'pin': lambda: pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd),
            'pin, full Y': lambda: pinocchio_regressor(m, pm, pd, q[None], qd[None], qdd[None]),
        },
        rounds,
    )
    batch = interleaved(
        {
            'ours': lambda: ident.regressor(m, Q, QD, QDD),
            'pin': lambda: [
                pin.computeJointTorqueRegressor(pm, pd, a, b, c) for a, b, c in zip(Q, QD, QDD)
            ],
            'pin, full Y': lambda: pinocchio_regressor(m, pm, pd, Q, QD, QDD),
        },
        max(3, rounds // 3),
        0.0,
    )
    return {'single': single, 'batch': batch, 'nb': nb, 'n': n}


def regressor_rows(t: dict, r1: float, rb: float) -> list:
    """
    Return the single-call and batch rows of the regressor table.

    From :func:`time_regressor` and the ratios ``r1`` (single call, ours / Pinocchio) and
    ``rb`` (batch, Pinocchio / ours).
    """
    one, batch, nb, n = t['single'], t['batch'], t['nb'], t['n']
    shapes = f'`({n}, {13 * n})` against `({n}, {10 * n})`'
    return [
        [
            f'`regressor` single call, us ({shapes})',
            us(med(one['ours'])),
            f"{us(med(one['pin']))} (`computeJointTorqueRegressor`; with our joint columns "
            f"added in numpy: {us(med(one['pin, full Y']))})",
            f'{r1:.2f}x (<= 2x)',
            'PASS' if r1 <= 2.0 else 'FAIL',
        ],
        [
            f'`regressor` batch N = {nb:,}, us per sample ({shapes} per sample)',
            us(med(batch['ours']) / nb),
            f"{us(med(batch['pin']) / nb)} (Python loop; with our joint columns added in "
            f"numpy: {us(med(batch['pin, full Y']) / nb)})",
            f'{rb:.2f}x faster (>= 1x)',
            'PASS' if rb >= 1.0 else 'FAIL',
        ],
    ]


def section_regressor(rep: Report, rounds: int, ident_samples: int):
    """
    Time ``regressor`` and the identification pipeline.

    ``regressor`` single and batch against ``computeJointTorqueRegressor``, and the
    identification pipeline (regressor -> normal equations) at data-set scale.
    """
    try:
        from newton_euler_ros import identification  # noqa: F401 - the optional extra
    except ImportError as exc:
        for name in ('regressor single call', 'regressor batch', 'identification'):
            rep.target(name, 'n/a', '', None)
        rep.add('## Regressor and identification', '', f'not in this build: {exc}', '')
        return
    t = time_regressor(rounds)
    r1 = ratio(t['single']['ours'], t['single']['pin'])
    rb = ratio(t['batch']['pin'], t['batch']['ours'])
    rep.target('`regressor` single call / Pinocchio', f'{r1:.2f}x', '<= 2x', r1 <= 2.0)
    rep.target('`regressor` batch / Pinocchio loop', f'{rb:.2f}x', '>= 1x', rb >= 1.0)
    rows = regressor_rows(t, r1, rb)
    # identification: in a subprocess with one BLAS thread (the target is for one core)
    info, _, err = run_worker(
        'ident',
        {'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'},
        timeout=7200.0,
        args=('--ident-samples', str(ident_samples)),
    )
    if info is None:
        rep.target('identification / Pinocchio pipeline (1 core)', 'error', '>= 1x', None)
        rep.add('## Regressor and identification (Panda)', '', f'identification worker: {err}', '')
        return
    t_ours, t_pin, reps, chunk = info['ours'], info['pin'], info['reps'], info['chunk']
    total = reps * chunk
    ri = t_pin / t_ours
    rep.target(
        f'identification, {total:,} samples -> normal equations / Pinocchio pipeline (1 core)',
        f'{ri:.2f}x ({t_ours:.1f} s vs {t_pin:.1f} s)',
        '>= 1x',
        ri >= 1.0,
    )
    rows.append(
        [
            f'identification: {total:,} samples -> normal equations, s',
            f'{t_ours:.1f}',
            f'{t_pin:.1f} (`computeJointTorqueRegressor` per sample, numpy reduction)',
            f'{ri:.2f}x faster (>= 1x)',
            'PASS' if ri >= 1.0 else 'FAIL',
        ]
    )
    rep.add('## Regressor and identification (Panda)', '')
    rep.add(*table(['case', 'ours', 'Pinocchio', 'ratio (target)', 'result'], rows))
    rep.add(
        '',
        'Ours: `identification.regressor`, the full regressor: link columns, then the '
        'armature, viscous and Coulomb columns (`(n, 13 n)`; one compiled call for one state, '
        'one compiled loop for a batch). `computeJointTorqueRegressor` returns the `(n, 10 n)` '
        'link columns only; the ratios compare ours with it alone (ours computes more), the '
        'figure in brackets is the like-for-like full regressor (`pinocchio_regressor` in '
        "this file: Pinocchio's link columns, our joint columns added with numpy), checked "
        'equal to ours first. Identification: `identification.normal_equations` (per-joint '
        f'Gram matrices of the base regressor) on {reps} x the same {chunk:,}-sample chunk, '
        'against the same reduction (same numpy code) of the regressor built from '
        '`computeJointTorqueRegressor` in chunks of `identification.normal.CHUNK`, timed in '
        'turn chunk by chunk in one subprocess with one BLAS thread (OPENBLAS_NUM_THREADS=1). '
        'Results checked equal on 2,000 samples first.',
        '',
    )


def worker_ident(ident_samples: int) -> dict:
    """
    Time the identification pipelines, ours and Pinocchio's.

    The identification pipelines on the same chunk of samples again and again (the normal
    equations add up), ours and Pinocchio's timed in turn on every chunk.
    """
    from helpers.reference import pinocchio_model
    from newton_euler_ros import dynamics as dyn
    from newton_euler_ros import identification as ident

    m = panda()
    dyn.warmup()
    pm, pd, _ = pinocchio_model(m)
    n = m.dof
    chunk = min(IDENT_CHUNK, ident_samples)
    reps = max(1, ident_samples // chunk)
    cq, cqd, cqdd = state(n, 8, chunk)
    effort = dyn.inverse_dynamics(m, cq, cqd, cqdd)
    samples = ident.Samples(np.arange(chunk) * 1e-3, cq, cqd, cqdd, effort)
    base = ident.base_parameters(m)
    small = samples.select(slice(0, 2000))
    a = ident.normal_equations(m, small, base)
    b = pinocchio_normal_equations(m, pm, pd, small, base)
    assert np.allclose(a.gram, b.gram, rtol=0, atol=1e-9 * np.abs(a.gram).max())
    assert np.allclose(a.moment, b.moment, rtol=0, atol=1e-9 * np.abs(a.moment).max())
    t_ours = t_pin = 0.0
    for _ in range(reps):
        t0 = time.perf_counter()
        ident.normal_equations(m, samples, base)
        t1 = time.perf_counter()
        pinocchio_normal_equations(m, pm, pd, samples, base)
        t_pin += time.perf_counter() - t1
        t_ours += t1 - t0
    return {'ours': t_ours, 'pin': t_pin, 'reps': reps, 'chunk': chunk}
