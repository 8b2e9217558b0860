"""Section "Single call, Panda": ours against Pinocchio and KDL, and the entry points."""

from __future__ import annotations

import numpy as np

from .models import panda
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import ratio
from .timing import us

#: single-call targets, ours / Pinocchio
TARGETS = {'inverse_dynamics': 2.0, 'gravity_torques': 2.0, 'mass_matrix': 3.0}
#: (our function, Pinocchio's case, KDL's case) of each row
COMPARED = (
    ('inverse_dynamics', 'pin rnea', 'CartToJnt'),
    ('gravity_torques', 'pin computeGeneralizedGravity', 'JntToGravity'),
    ('mass_matrix', 'pin crba', 'JntToMass'),
)
#: (our function, its compiled entry point) of the profile table
ENTRIES = (
    ('inverse_dynamics', 'rnea_entry'),
    ('gravity_torques', 'gravity_entry'),
    ('mass_matrix', 'crba_entry'),
)


def _ours_and_pinocchio(m, pm, pd, q, qd, qdd) -> dict:
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin

    return {
        'ours inverse_dynamics': lambda: dyn.inverse_dynamics(m, q, qd, qdd),
        'pin rnea': lambda: pin.rnea(pm, pd, q, qd, qdd),
        'ours gravity_torques': lambda: dyn.gravity_torques(m, q),
        'pin computeGeneralizedGravity': lambda: pin.computeGeneralizedGravity(pm, pd, q),
        'ours mass_matrix': lambda: dyn.mass_matrix(m, q),
        'pin crba': lambda: pin.crba(pm, pd, q),
    }


def _kdl_cases(m, q, qd, qdd) -> dict:
    """Return KDL's solvers on pre-filled arrays, and with the numpy conversion (checked)."""
    from newton_euler_ros import dynamics as dyn
    import PyKDL as kdl
    from helpers.reference import kdl_chain

    chain = kdl_chain(m)
    grav = kdl.Vector(*np.asarray(m.gravity, dtype=float).tolist())
    rne = kdl.ChainIdSolver_RNE(chain, grav)
    dp = kdl.ChainDynParam(chain, grav)
    n = m.dof
    jq, jqd, jqdd, jt, jg = (kdl.JntArray(n) for _ in range(5))
    jm = kdl.JntSpaceInertiaMatrix(n)
    wrenches = [kdl.Wrench() for _ in range(chain.getNrOfSegments())]
    idx = range(n)

    def fill(a, v):
        for i, x in enumerate(v.tolist()):
            a[i] = x

    for a, v in ((jq, q), (jqd, qd), (jqdd, qdd)):
        fill(a, v)

    def rne_conv():
        fill(jq, q)
        fill(jqd, qd)
        fill(jqdd, qdd)
        rne.CartToJnt(jq, jqd, jqdd, wrenches, jt)
        return np.array([jt[i] for i in idx])

    def grav_conv():
        fill(jq, q)
        dp.JntToGravity(jq, jg)
        return np.array([jg[i] for i in idx])

    def mass_conv():
        fill(jq, q)
        dp.JntToMass(jq, jm)
        return np.array([[jm[i, j] for j in idx] for i in idx])

    # the KDL results agree with ours (else the timing is meaningless)
    assert np.allclose(rne_conv(), dyn.inverse_dynamics(m, q, qd, qdd), atol=1e-9)
    assert np.allclose(grav_conv(), dyn.gravity_torques(m, q), atol=1e-9)
    assert np.allclose(mass_conv(), dyn.mass_matrix(m, q), atol=1e-9)
    return {
        'kdl CartToJnt': lambda: rne.CartToJnt(jq, jqd, jqdd, wrenches, jt),
        'kdl CartToJnt+conv': rne_conv,
        'kdl JntToGravity': lambda: dp.JntToGravity(jq, jg),
        'kdl JntToGravity+conv': grav_conv,
        'kdl JntToMass': lambda: dp.JntToMass(jq, jm),
        'kdl JntToMass+conv': mass_conv,
    }


def _entry_cases(m, q, qd, qdd) -> tuple:
    """
    Return ``(compiled functions or None, cases)``: the entry points called directly.

    What the public functions add is the Python wrapper; an empty numba function of the same
    arguments and ``np.empty(7)`` give the scale.
    """
    from newton_euler_ros import _backend
    import numba

    jit = _backend.compiled()
    pack = m.kernel_pack.data
    out, mout = np.empty(m.dof), np.empty((m.dof, m.dof))
    empty = numba.njit(lambda p, e, a, b, c, o: True)
    empty(pack, 1, q, qd, qdd, out)
    if jit is None:
        return None, {}
    return jit, {
        'entry rnea_entry': lambda: jit.rnea_entry(pack, 1, q, qd, qdd, out),
        'entry gravity_entry': lambda: jit.gravity_entry(pack, q, out),
        'entry crba_entry': lambda: jit.crba_entry(pack, q, mout),
        'numba call, empty function': lambda: empty(pack, 1, q, qd, qdd, out),
        'np.empty(7)': lambda: np.empty(7),
    }


def _comparison_rows(rep: Report, t: dict, kdl_ok: bool, plain: dict | None) -> list:
    """Return the rows of the comparison table; add each row's target to ``rep``."""
    rows = []
    for ours, ref, kname in COMPARED:
        r = ratio(t[f'ours {ours}'], t[ref])
        lim = TARGETS[ours]
        kd = us(med(t[f'kdl {kname}'])) if kdl_ok else 'n/a'
        kc = us(med(t[f'kdl {kname}+conv'])) if kdl_ok else 'n/a'
        pl = us(plain['single'][ours]) if plain else 'n/a'
        rows.append(
            [
                f'`{ours}`',
                us(med(t[f'ours {ours}'])),
                f'{us(med(t[ref]))} (`{ref[4:]}`)',
                f'{kd} / {kc}',
                f'{r:.2f}x',
                f'<= {lim:g}x',
                'PASS' if r <= lim else 'FAIL',
                pl,
            ]
        )
        rep.target(f'`{ours}` single call / Pinocchio', f'{r:.2f}x', f'<= {lim:g}x', r <= lim)
    return rows


def _add_comparison(rep: Report, rows: list, rounds: int, kdl_err: str | None, plain) -> None:
    rep.add(
        f'## Single call, Panda (7-DoF), microseconds per call ({rounds} interleaved rounds, '
        'median)',
        '',
    )
    rep.add(
        *table(
            [
                'function',
                'ours (JIT)',
                'Pinocchio',
                'KDL / KDL with numpy conversion',
                'ours / Pinocchio',
                'target',
                'result',
                'ours, plain path (NEWTON_EULER_JIT=0)',
            ],
            rows,
        )
    )
    rep.add(
        '',
        'Ours is the public API (input checks included: shapes, finiteness) called with float64 '
        'numpy arrays. '
        '`pin.crba` fills only the upper triangle; ours returns the full symmetric matrix. KDL: '
        '`ChainIdSolver_RNE.'
        'CartToJnt`, `ChainDynParam.JntToGravity` / `JntToMass` on pre-filled `JntArray`s, and '
        'the same including '
        'numpy -> `JntArray` -> numpy conversion. '
        + ('' if kdl_err is None else f'KDL not measured: {kdl_err}. ')
        + (
            f"The plain path ran in a subprocess with NEWTON_EULER_JIT=0 ({plain['status']})."
            if plain
            else 'The plain-path subprocess did not run.'
        ),
        '',
    )


def _add_profile(rep: Report, t: dict) -> None:
    """Add the public function against its compiled entry point called directly."""
    prof = []
    for ours, entry in ENTRIES:
        a, b = med(t[f'ours {ours}']), med(t[f'entry {entry}'])
        prof.append([f'`{ours}`', us(a), f'{us(b)} (`_kernels.{entry}`)', us(a - b)])
    rep.add(
        'Where the time goes (same run): the public function, its compiled entry point '
        'called directly '
        '(numba dispatch + finiteness/shape checks + cos/sin + kernel), and the difference '
        '(Python wrapper: '
        'model-constant lookup, output allocation, type guard). For scale: a numba call of '
        'an empty function '
        f"with the same 6 arguments costs {us(med(t['numba call, empty function']))} us, "
        '`np.empty(7)` '
        f"{us(med(t['np.empty(7)']))} us.",
        '',
    )
    rep.add(
        *table(
            [
                'function',
                'public API [us]',
                'compiled entry alone [us]',
                'Python wrapper [us]',
            ],
            prof,
        ),
        '',
    )


def section_single(rep: Report, rounds: int, plain: dict | None):
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin
    from helpers.reference import pinocchio_model

    m = panda()
    dyn.warmup()
    pm, pd, _ = pinocchio_model(m)
    q, qd, qdd = state(m.dof)
    cases = _ours_and_pinocchio(m, pm, pd, q, qd, qdd)
    kdl_err = None
    try:
        cases.update(_kdl_cases(m, q, qd, qdd))
    except Exception as exc:  # noqa: BLE001 - KDL is optional
        kdl_err = f'{type(exc).__name__}: {exc}'
    # sanity: the compared results agree
    assert np.allclose(
        dyn.inverse_dynamics(m, q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd), atol=1e-10
    )
    jit, entries = _entry_cases(m, q, qd, qdd)
    cases.update(entries)
    t = interleaved(cases, rounds)
    rows = _comparison_rows(rep, t, kdl_err is None, plain)
    _add_comparison(rep, rows, rounds, kdl_err, plain)
    if jit is not None:
        _add_profile(rep, t)
    return t
