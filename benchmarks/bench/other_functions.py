"""Sections "Single call / batch, other functions": the remaining public API."""

from __future__ import annotations

import numpy as np

from .models import N_BATCH
from .models import panda
from .models import puma
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import ratio
from .timing import us


#: single-call targets of the remaining public functions: ours / Pinocchio's equivalent
TARGETS_II = 2.0
#: lists / tuples against float arrays, per function
TARGET_LISTS = 1.5


def pinocchio_recipes(pm, pd, fid):
    """Return what a Pinocchio user calls for each of our functions: ``{name: f(q, qd, tau)}``."""
    import pinocchio as pin

    def jac(ref):
        def f(q, qd, tau):
            pin.computeJointJacobians(pm, pd, q)
            pin.updateFramePlacements(pm, pd)
            return pin.getFrameJacobian(pm, pd, fid, ref)

        return f

    def jac_dot(ref):
        def f(q, qd, tau):
            pin.computeJointJacobiansTimeVariation(pm, pd, q, qd)
            pin.updateFramePlacements(pm, pd)
            return pin.getFrameJacobianTimeVariation(pm, pd, fid, ref)

        return f

    return {
        'forward_dynamics': lambda q, qd, tau: pin.aba(pm, pd, q, qd, tau),
        'velocity_torques': lambda q, qd, tau: pin.nonLinearEffects(pm, pd, q, qd),
        'jacobian (tool)': jac(pin.LOCAL),
        'jacobian (base)': jac(pin.LOCAL_WORLD_ALIGNED),
        'jacobian_derivative (tool)': jac_dot(pin.LOCAL),
        'jacobian_derivative (base)': jac_dot(pin.LOCAL_WORLD_ALIGNED),
        'coriolis_matrix': lambda q, qd, tau: pin.computeCoriolisMatrix(pm, pd, q, qd),
        'kinetic_energy': lambda q, qd, tau: pin.computeKineticEnergy(pm, pd, q, qd),
    }


PIN_NAMES = {
    'forward_dynamics': '`aba`',
    'velocity_torques': '`nonLinearEffects` (V + G: one call, no subtraction)',
    'jacobian (tool)': '`computeJointJacobians` + `updateFramePlacements` + '
    '`getFrameJacobian(LOCAL)`',
    'jacobian (base)': 'same, `LOCAL_WORLD_ALIGNED`',
    'jacobian_derivative (tool)': '`computeJointJacobiansTimeVariation` + '
    '`updateFramePlacements` + `getFrameJacobianTimeVariation(LOCAL)`',
    'jacobian_derivative (base)': 'same, `LOCAL_WORLD_ALIGNED`',
    'coriolis_matrix': '`computeCoriolisMatrix`',
    'kinetic_energy': '`computeKineticEnergy`',
    'cartesian_dynamics': '`crba` + Jacobian and its rate (as above) + `nonLinearEffects` + '
    '`computeGeneralizedGravity` + `np.linalg.inv(J)` + the products',
}


def ours_functions(m):
    """Our public functions with the signature of :func:`pinocchio_recipes`' entries."""
    from newton_euler_ros import dynamics as dyn

    return {
        'forward_dynamics': lambda q, qd, tau: dyn.forward_dynamics(m, q, qd, tau),
        'velocity_torques': lambda q, qd, tau: dyn.velocity_torques(m, q, qd),
        'jacobian (tool)': lambda q, qd, tau: dyn.jacobian(m, q, 'tool'),
        'jacobian (base)': lambda q, qd, tau: dyn.jacobian(m, q, 'base'),
        'jacobian_derivative (tool)': lambda q, qd, tau: dyn.jacobian_derivative(m, q, qd, 'tool'),
        'jacobian_derivative (base)': lambda q, qd, tau: dyn.jacobian_derivative(m, q, qd, 'base'),
        'coriolis_matrix': lambda q, qd, tau: dyn.coriolis_matrix(m, q, qd),
        'kinetic_energy': lambda q, qd, tau: dyn.kinetic_energy(m, q, qd),
    }


def _puma_cartesian(arm):
    """Return Pinocchio's ``cartesian_dynamics`` recipe ``f(q, qd)`` on ``arm`` (no friction)."""
    from helpers.reference import pinocchio_cartesian
    from helpers.reference import pinocchio_model

    apm, apd, afid = pinocchio_model(arm.with_friction(viscous=[0.0] * 6, coulomb=[0.0] * 6,
                                                       static=[0.0] * 6))
    return lambda q, qd: pinocchio_cartesian(apm, apd, afid, q, qd)


def _list_cases(m, ours: dict, q, qd, qdd, tau) -> dict:
    """``{name: (call with arrays, call with lists)}``, every function with a fast path."""
    from newton_euler_ros import dynamics as dyn

    ql, qdl, qddl, taul = (x.tolist() for x in (q, qd, qdd, tau))
    qt, qdt, qddt = tuple(ql), tuple(qdl), tuple(qddl)  # built once: not part of the call
    lists = {
        'inverse_dynamics': (
            lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            lambda: dyn.inverse_dynamics(m, ql, qdl, qddl),
        ),
        'inverse_dynamics (tuples)': (
            lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            lambda: dyn.inverse_dynamics(m, qt, qdt, qddt),
        ),
        'gravity_torques': (lambda: dyn.gravity_torques(m, q), lambda: dyn.gravity_torques(m, ql)),
        'mass_matrix': (lambda: dyn.mass_matrix(m, q), lambda: dyn.mass_matrix(m, ql)),
    }
    for name, f in ours.items():
        lists[name] = (lambda f=f: f(q, qd, tau), lambda f=f: f(ql, qdl, taul))
    return lists


def _add_single_ii(rep: Report, t: dict, ours: dict, rounds: int) -> None:
    """Add the single-call table of the other functions and their targets."""
    rows = []
    for name in [*ours, 'cartesian_dynamics']:
        r = ratio(t[f'ours {name}'], t[f'pin {name}'])
        ok = r <= TARGETS_II
        robot = 'Puma 560' if name == 'cartesian_dynamics' else 'Panda'
        rows.append(
            [
                f'`{name}` ({robot})',
                us(med(t[f'ours {name}'])),
                f"{us(med(t[f'pin {name}']))} ({PIN_NAMES[name]})",
                f'{r:.2f}x',
                f'<= {TARGETS_II:g}x',
                'PASS' if ok else 'FAIL',
            ]
        )
        rep.target(f'`{name}` single call / Pinocchio', f'{r:.2f}x', f'<= {TARGETS_II:g}x', ok)
    rep.add(
        f'## Single call, the other public functions, microseconds per call ({rounds} '
        'interleaved rounds, median)',
        '',
    )
    rep.add(*table(['function', 'ours (JIT)', 'Pinocchio', 'ratio', 'target', 'result'], rows))
    rep.add(
        '',
        'Panda unless stated; float64 numpy inputs; ours includes the input checks. The '
        'Pinocchio column is what a user of Pinocchio calls to get the same matrix or vector '
        '(results checked equal before timing). `velocity_torques` is compared with '
        '`nonLinearEffects` alone, which also contains G (a user subtracts '
        '`computeGeneralizedGravity`, a second call not timed here). `cartesian_dynamics` needs '
        "a square Jacobian, so it runs on the 6-joint Puma 560 (the Panda's J is 6x7).",
        '',
    )


def _add_lists(rep: Report, t: dict, lists: dict) -> None:
    """Add the lists-against-arrays table and its targets."""
    rows = []
    for name in lists:
        r = ratio(t[f'list {name}'], t[f'array {name}'])
        ok = r <= TARGET_LISTS
        rows.append(
            [
                f'`{name}`',
                us(med(t[f'array {name}'])),
                us(med(t[f'list {name}'])),
                f'{r:.2f}x',
                'PASS' if ok else 'FAIL',
            ]
        )
        rep.target(
            f'`{name}` lists / arrays', f'{r:.2f}x', f'<= {TARGET_LISTS:g}x', ok
        )
    rep.add('## Lists and tuples against float arrays (Panda), microseconds per call', '')
    rep.add(*table(['function', 'arrays', 'lists', 'ratio', 'result'], rows))
    rep.add(
        '',
        f'Target <= {TARGET_LISTS:g}x. The functions of two or three vectors pack their lists '
        'or tuples with one `struct.pack` and take a compiled entry that reads the packed '
        'bytes (`_kernels.*_packed_entry`); those of `q` alone convert it with `np.array` and '
        'take the array entry.',
        '',
    )


def section_single_ii(rep: Report, rounds: int):
    """Single calls of the remaining public functions against Pinocchio, and lists vs arrays."""
    from helpers.reference import pinocchio_model
    from newton_euler_ros import dynamics as dyn

    m = panda()
    dyn.warmup()
    pm, pd, fid = pinocchio_model(m)
    q, qd, qdd = state(m.dof)
    tau = dyn.inverse_dynamics(m, q, qd, qdd)
    ours, pins = ours_functions(m), pinocchio_recipes(pm, pd, fid)
    g = dyn.gravity_torques(m, q)
    for name, f in ours.items():  # the compared results agree (else the timing is meaningless)
        want = pins[name](q, qd, tau) - (g if name == 'velocity_torques' else 0.0)
        assert np.allclose(f(q, qd, tau), want, atol=1e-9), name
    # Cartesian dynamics needs a square Jacobian: the 6-joint Puma 560 (the Panda's is 6x7)
    arm = puma()
    aq, aqd, _ = state(arm.dof, 4)
    pin_cart = _puma_cartesian(arm)
    for a, b in zip(dyn.cartesian_dynamics(arm, aq, aqd), pin_cart(aq, aqd)):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9)
    cases = {}
    for name in ours:
        cases[f'ours {name}'] = lambda f=ours[name]: f(q, qd, tau)
        cases[f'pin {name}'] = lambda f=pins[name]: f(q, qd, tau)
    cases['ours cartesian_dynamics'] = lambda: dyn.cartesian_dynamics(arm, aq, aqd)
    cases['pin cartesian_dynamics'] = lambda: pin_cart(aq, aqd)
    lists = _list_cases(m, ours, q, qd, qdd, tau)
    for name, (arr, lst) in lists.items():
        cases[f'array {name}'] = arr
        cases[f'list {name}'] = lst
    t = interleaved(cases, rounds)
    _add_single_ii(rep, t, ours, rounds)
    _add_lists(rep, t, lists)


def _batch_rows(rep: Report, t: dict, ours: dict, nb: int) -> list:
    """Return the batch rows of the other functions; add their targets to ``rep``."""
    parallel = {
        'forward_dynamics': 'pin abaInParallel',
        'velocity_torques': 'pin rneaInParallel (qdd = 0)',
    }
    rows = []
    for name in [*ours, 'cartesian_dynamics']:
        rate = nb / med(t[f'ours {name}'])
        loop = nb / med(t[f'pin {name}'])
        ok = rate >= loop
        rep.target(f'`{name}` batch / Pinocchio loop', f'{rate / loop:.2f}x', '>= 1x', ok)
        par = ''
        if name in parallel:
            prate = nb / med(t[parallel[name]])
            ok_p = rate >= prate
            ok = ok and ok_p
            par = f'{prate / 1e6:.3f} ({rate / prate:.2f}x)'
            rep.target(
                f'`{name}` batch / `{parallel[name][4:]}` (1 thread)',
                f'{rate / prate:.2f}x',
                '>= 1x',
                ok_p,
            )
        rows.append(
            [
                f'`{name}`',
                f'{rate / 1e6:.3f}',
                f'{loop / 1e6:.3f} ({rate / loop:.2f}x)',
                par or 'n/a',
                'PASS' if ok else 'FAIL',
            ]
        )
    return rows


def _add_batch_ii(rep: Report, rows: list, nb: int) -> None:
    rep.add(
        f'## Batch, the other public functions, N = {nb:,} samples, million samples per second',
        '',
    )
    rep.add(
        *table(
            [
                'function',
                'ours (JIT)',
                'Pinocchio, Python loop (ours / it)',
                'Pinocchio `*InParallel(1, ...)` (ours / it)',
                'result (>= 1x both)',
            ],
            rows,
        )
    )
    rep.add(
        '',
        'Ours: the public functions on `(N, n)` arrays (checks included). The loop column runs '
        'the single-call recipes of the table above once per sample; `abaInParallel` / '
        '`rneaInParallel` take `(nq, N)` Fortran-ordered arrays (`rneaInParallel` with zero '
        'acceleration returns V + G). `cartesian_dynamics` on the Puma 560 with q5 kept in '
        '[0.3, 1.5] rad (away from the wrist singularity).',
        '',
    )


def section_batch_ii(rep: Report, rounds: int):
    """
    Time the batch forms of the remaining functions.

    Batch forms of the remaining functions against Python loops over Pinocchio's calls and
    against ``abaInParallel`` / ``rneaInParallel`` (one thread) where Pinocchio has them.
    """
    from helpers.reference import pinocchio_model
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin

    m = panda()
    pm, pd, fid = pinocchio_model(m)
    nb = N_BATCH // 10  # the Python loops over Pinocchio cost ~1 s per 10,000 per function
    Q, QD, QDD = state(m.dof, 5, nb)
    TAU = dyn.inverse_dynamics(m, Q, QD, QDD)
    pool = pin.ModelPool(pm, 1)
    qt, qdt, taut = (np.asfortranarray(x.T) for x in (Q, QD, TAU))
    zero = np.zeros_like(qt)
    ours, pins = ours_functions(m), pinocchio_recipes(pm, pd, fid)
    ref = np.asarray(pin.abaInParallel(1, pool, qt, qdt, taut)).T
    assert np.allclose(dyn.forward_dynamics(m, Q, QD, TAU), ref, atol=1e-8)
    c3 = pins['coriolis_matrix'](Q[3], QD[3], TAU[3])
    assert np.allclose(ours['coriolis_matrix'](Q, QD, TAU)[3], c3)
    arm = puma()
    AQ, AQD, _ = state(arm.dof, 6, nb)
    AQ[:, 4] = np.clip(AQ[:, 4], 0.3, 1.5)  # away from the wrist singularity (q5 = 0)
    pin_cart = _puma_cartesian(arm)
    cases = {}
    for name in ours:
        cases[f'ours {name}'] = lambda f=ours[name]: f(Q, QD, TAU)
        cases[f'pin {name}'] = lambda f=pins[name]: [f(a, b, c) for a, b, c in zip(Q, QD, TAU)]
    cases['ours cartesian_dynamics'] = lambda: dyn.cartesian_dynamics(arm, AQ, AQD)
    cases['pin cartesian_dynamics'] = lambda: [pin_cart(a, b) for a, b in zip(AQ, AQD)]
    cases['pin abaInParallel'] = lambda: pin.abaInParallel(1, pool, qt, qdt, taut)
    cases['pin rneaInParallel (qdd = 0)'] = lambda: pin.rneaInParallel(1, pool, qt, qdt, zero)
    t = interleaved(cases, max(3, rounds // 3), 0.0)
    _add_batch_ii(rep, _batch_rows(rep, t, ours, nb), nb)
