#!/usr/bin/env python3
"""
``make bench``: performance of newton_euler_ros against Pinocchio (and KDL).

Prints a markdown report and writes the same text to ``benchmarks/results.md``. Sections:
single calls on the Panda (ours, Pinocchio, KDL, ratio, target, pass/fail, and the plain
path without the JIT), batches of N = 10,000, growth with the number of joints (random
chains of 2..30 joints), startup (warm cache, cold cache, read-only install), what the JIT
costs, and the node latency (``benchmarks/node_latency.py``).

Times are interleaved (every round times each case once, ``--rounds`` rounds) and reported
as the median over rounds of a best-of-3 per round; ratios are the median of the per-round
ratios, so slow drifts of the machine load affect both sides alike. Never fails: a section
that cannot run says why, and the exit status is 0.

Options: ``--quick`` (fewer rounds, for a smoke test), ``--no-node``, ``--out PATH``,
``--ident-samples N`` (size of the identification benchmark), ``--workers-samples N`` (size of
the ``identify --workers`` measurement).
Internal: ``--worker plain|startup|ident`` (run in subprocesses).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import timeit
import traceback

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# test/helpers/reference.py (Pinocchio / KDL builders) and node_latency.py; the package itself
# comes from the installed (editable) distribution or PYTHONPATH, never from a path added here
# (the read-only check runs a copy through PYTHONPATH)
for p in (str(ROOT / 'test'), str(HERE)):
    if p not in sys.path:
        sys.path.append(p)

N_BATCH = 10_000
SIZES = (2, 3, 5, 7, 10, 15, 20, 25, 30)
TARGETS = {'inverse_dynamics': 2.0, 'gravity_torques': 2.0, 'mass_matrix': 3.0}


# ---------------------------------------------------------------------------- timing
def best_of(f, number: int, repeat: int = 3) -> float:
    """Seconds per call: best of ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def calibrate(f, target_s: float = 2e-3) -> int:
    """Return the calls per measurement so that one measurement takes about ``target_s``."""
    f()
    t = best_of(f, 10, 2)
    return max(1, int(target_s / max(t, 1e-9)))


def interleaved(cases: dict, rounds: int, target_s: float = 2e-3) -> dict:
    """``{name: [seconds per call, one per round]}``, the cases timed in turn every round."""
    numbers = {k: calibrate(f, target_s) for k, f in cases.items()}
    out = {k: [] for k in cases}
    for _ in range(rounds):
        for k, f in cases.items():
            out[k].append(best_of(f, numbers[k]))
    return out


def med(xs) -> float:
    return float(np.median(np.asarray(xs, dtype=float)))


def ratio(a, b) -> float:
    """Median of the per-round ratios ``a[i] / b[i]``."""
    return med(np.asarray(a) / np.asarray(b))


def us(x) -> str:
    return 'n/a' if x is None else f'{1e6 * x:.2f}'


def shown_path(path) -> str:
    """
    Return ``path`` as shown in the report.

    ``path`` for the report: relative to the repository, else only the NUMBA_CACHE_DIR
    variable (no absolute path of this machine in the committed results).
    """
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return '$NUMBA_CACHE_DIR'


def load_avg() -> str:
    try:
        return ' / '.join(f'{x:.2f}' for x in os.getloadavg())
    except OSError:
        return 'n/a'


def table(header, rows) -> list[str]:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '|'.join('---' for _ in header) + '|']
    lines += ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows]
    return lines


# ---------------------------------------------------------------------------- models
def panda():
    from newton_euler_ros import configs
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(configs.config_path('panda'))


def random_chain(n: int, seed: int = 0):
    """
    Return a random serial chain of ``n`` joints, physically valid inertias.

    Every 4th joint is prismatic.
    """
    from newton_euler_ros import inertia
    from newton_euler_ros.model import Joint
    from newton_euler_ros.model import RobotModel
    from newton_euler_ros.transforms import rpy_matrix

    rng = np.random.default_rng(seed + 1000 * n)
    joints = []
    for i in range(n):
        m = rng.uniform(0.5, 3.0)
        r = rpy_matrix(rng.uniform(-np.pi, np.pi, 3))
        box = inertia.box(m, *rng.uniform(0.05, 0.3, 3))
        joints.append(
            Joint(
                name=f'j{i + 1}',
                type='prismatic' if i % 4 == 3 else 'revolute',
                rotation=rpy_matrix(rng.uniform(-np.pi, np.pi, 3)),
                translation=rng.uniform(-0.2, 0.2, 3),
                mass=m,
                com=rng.uniform(-0.05, 0.05, 3),
                inertia=r @ box @ r.T,
            )
        )
    return RobotModel(
        joints=tuple(joints), name=f'random{n}', tool_translation=np.array([0.0, 0.0, 0.1])
    )


def state(n: int, seed: int = 1, count: int | None = None):
    rng = np.random.default_rng(seed)
    shape = (n,) if count is None else (count, n)
    return (
        rng.uniform(-1.5, 1.5, shape),
        rng.uniform(-1.0, 1.0, shape),
        rng.uniform(-2.0, 2.0, shape),
    )


# ------------------------------------------------------------------------ workers (subprocesses)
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


def run_worker(
    mode: str,
    env_extra: dict | None = None,
    env_drop=(),
    timeout: float = 300.0,
    python_path=None,
    prefix=(),
    args=(),
) -> tuple[dict | None, float, str]:
    """
    Run ``run.py --worker mode`` in a fresh interpreter.

    Returns (its JSON, wall seconds to its output, stderr).
    """
    env = dict(os.environ)
    for k in env_drop:
        env.pop(k, None)
    env.update(env_extra or {})
    if python_path is not None:
        env['PYTHONPATH'] = python_path + os.pathsep + env.get('PYTHONPATH', '')
    cmd = [*prefix, sys.executable, str(HERE / 'run.py'), '--worker', mode, *args]
    errf = tempfile.TemporaryFile(mode='w+')
    t0 = time.perf_counter()
    # cwd: a neutral folder, so that the package is imported from the install (or PYTHONPATH)
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=errf, text=True, cwd=tempfile.gettempdir()
    )
    info, wall, other = None, None, []
    try:
        for line in proc.stdout:  # the time of the JSON line: "first output" of the process
            if line.startswith('{') and info is None:
                wall = time.perf_counter() - t0
                try:
                    info = json.loads(line)
                except ValueError:
                    other.append(line)
            else:
                other.append(line)
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    errf.seek(0)
    err = errf.read()[-2000:] + ''.join(other)[-500:]
    errf.close()
    return info, (wall if wall is not None else time.perf_counter() - t0), err


# ---------------------------------------------------------------------------- sections
class Report:

    def __init__(self):
        self.lines: list[str] = []
        self.targets: list[tuple] = []  # (target, measured, limit, pass)

    def add(self, *lines):
        for line in lines:
            self.lines.append(line)
            print(line, flush=True)

    def target(self, name, measured, limit, ok):
        self.targets.append(
            (name, measured, limit, 'PASS' if ok else ('n/a' if ok is None else 'FAIL'))
        )


def section_machine(rep: Report):
    import numba
    import pinocchio as pin

    cpu = 'unknown'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import PyKDL  # noqa: F401

        kdl = 'PyKDL (Debian python3-pykdl)'
    except ImportError:
        kdl = 'not available'
    rep.add(
        '## Machine',
        '',
        f'- CPU: {cpu}, {os.cpu_count()} logical cores; {platform.system()} {platform.release()}',
        f'- Python {platform.python_version()}, numpy {np.__version__}, numba '
        f'{numba.__version__}, '
        f'Pinocchio {pin.__version__}, KDL: {kdl}',
        f"- OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}; "
        f'load average at start (1/5/15 min): {load_avg()}',
        f"- date: {time.strftime('%Y-%m-%d %H:%M:%S %Z')}",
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
    cases = {
        'ours inverse_dynamics': lambda: dyn.inverse_dynamics(m, q, qd, qdd),
        'pin rnea': lambda: pin.rnea(pm, pd, q, qd, qdd),
        'ours gravity_torques': lambda: dyn.gravity_torques(m, q),
        'pin computeGeneralizedGravity': lambda: pin.computeGeneralizedGravity(pm, pd, q),
        'ours mass_matrix': lambda: dyn.mass_matrix(m, q),
        'pin crba': lambda: pin.crba(pm, pd, q),
    }
    kdl_ok = False
    try:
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
        for a, v in ((jq, q), (jqd, qd), (jqdd, qdd)):
            for i, x in enumerate(v.tolist()):
                a[i] = x
        idx = range(n)

        def fill(a, v):
            for i, x in enumerate(v.tolist()):
                a[i] = x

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
        cases.update(
            {
                'kdl CartToJnt': lambda: rne.CartToJnt(jq, jqd, jqdd, wrenches, jt),
                'kdl CartToJnt+conv': rne_conv,
                'kdl JntToGravity': lambda: dp.JntToGravity(jq, jg),
                'kdl JntToGravity+conv': grav_conv,
                'kdl JntToMass': lambda: dp.JntToMass(jq, jm),
                'kdl JntToMass+conv': mass_conv,
            }
        )
        kdl_ok = True
    except Exception as exc:  # noqa: BLE001 - KDL is optional
        kdl_err = f'{type(exc).__name__}: {exc}'
    # sanity: the compared results agree
    assert np.allclose(
        dyn.inverse_dynamics(m, q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd), atol=1e-10
    )
    # profile: the compiled entry points called directly (what the public functions add is the
    # Python wrapper)
    from newton_euler_ros import _backend
    import numba

    jit = _backend.compiled()
    pack = m.kernel_pack.data
    out, mout = np.empty(m.dof), np.empty((m.dof, m.dof))
    empty = numba.njit(lambda p, e, a, b, c, o: True)
    empty(pack, 1, q, qd, qdd, out)
    if jit is not None:
        cases.update(
            {
                'entry rnea_entry': lambda: jit.rnea_entry(pack, 1, q, qd, qdd, out),
                'entry gravity_entry': lambda: jit.gravity_entry(pack, q, out),
                'entry crba_entry': lambda: jit.crba_entry(pack, q, mout),
                'numba call, empty function': lambda: empty(pack, 1, q, qd, qdd, out),
                'np.empty(7)': lambda: np.empty(7),
            }
        )
    t = interleaved(cases, rounds)
    rows = []
    names = [
        ('inverse_dynamics', 'pin rnea', 'CartToJnt'),
        ('gravity_torques', 'pin computeGeneralizedGravity', 'JntToGravity'),
        ('mass_matrix', 'pin crba', 'JntToMass'),
    ]
    for ours, ref, kname in names:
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
        + ('' if kdl_ok else f'KDL not measured: {kdl_err}. ')
        + (
            f"The plain path ran in a subprocess with NEWTON_EULER_JIT=0 ({plain['status']})."
            if plain
            else 'The plain-path subprocess did not run.'
        ),
        '',
    )
    if jit is not None:
        prof = []
        for ours, entry in (
            ('inverse_dynamics', 'rnea_entry'),
            ('gravity_torques', 'gravity_entry'),
            ('mass_matrix', 'crba_entry'),
        ):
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
    return t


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


# ---------------------------------------------------------------------------- Performance II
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


def pinocchio_cartesian(pm, pd, fid):
    """Return the Pinocchio recipe for ``cartesian_dynamics`` (force form, tool frame)."""
    import pinocchio as pin

    def f(q, qd):
        mm = pin.crba(pm, pd, q)
        mm = np.triu(mm) + np.triu(mm, 1).T
        pin.computeJointJacobiansTimeVariation(pm, pd, q, qd)
        pin.updateFramePlacements(pm, pd)
        j = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL)
        jd = pin.getFrameJacobianTimeVariation(pm, pd, fid, pin.LOCAL)
        g = pin.computeGeneralizedGravity(pm, pd, q)
        v = pin.nonLinearEffects(pm, pd, q, qd) - g
        j_inv = np.linalg.inv(j)
        m_jinv = mm @ j_inv
        return j_inv.T @ m_jinv, j_inv.T @ (v - m_jinv @ (jd @ qd)), j_inv.T @ g

    return f


def puma():
    from newton_euler_ros import configs
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(configs.config_path('puma560'))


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
    apm, apd, afid = pinocchio_model(arm.with_friction(viscous=[0.0] * 6, coulomb=[0.0] * 6,
                                                       static=[0.0] * 6))
    aq, aqd, _ = state(arm.dof, 4)
    pin_cart = pinocchio_cartesian(apm, apd, afid)
    for a, b in zip(dyn.cartesian_dynamics(arm, aq, aqd), pin_cart(aq, aqd)):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9)
    cases = {}
    for name in ours:
        cases[f'ours {name}'] = lambda f=ours[name]: f(q, qd, tau)
        cases[f'pin {name}'] = lambda f=pins[name]: f(q, qd, tau)
    cases['ours cartesian_dynamics'] = lambda: dyn.cartesian_dynamics(arm, aq, aqd)
    cases['pin cartesian_dynamics'] = lambda: pin_cart(aq, aqd)
    # lists against arrays, every function with a fast path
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
    for name, (arr, lst) in lists.items():
        cases[f'array {name}'] = arr
        cases[f'list {name}'] = lst
    t = interleaved(cases, rounds)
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
    apm, apd, afid = pinocchio_model(arm.with_friction(viscous=[0.0] * 6, coulomb=[0.0] * 6,
                                                       static=[0.0] * 6))
    pin_cart = pinocchio_cartesian(apm, apd, afid)
    cases = {}
    for name in ours:
        cases[f'ours {name}'] = lambda f=ours[name]: f(Q, QD, TAU)
        cases[f'pin {name}'] = lambda f=pins[name]: [f(a, b, c) for a, b, c in zip(Q, QD, TAU)]
    cases['ours cartesian_dynamics'] = lambda: dyn.cartesian_dynamics(arm, AQ, AQD)
    cases['pin cartesian_dynamics'] = lambda: [pin_cart(a, b) for a, b in zip(AQ, AQD)]
    cases['pin abaInParallel'] = lambda: pin.abaInParallel(1, pool, qt, qdt, taut)
    cases['pin rneaInParallel (qdd = 0)'] = lambda: pin.rneaInParallel(1, pool, qt, qdt, zero)
    t = interleaved(cases, max(3, rounds // 3), 0.0)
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


# ---------------------------------------------------------------- regressor, identification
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


#: samples of the ``--workers`` measurement: the target's 1 h of 1 kHz Panda data (writing the
#: CSV takes ~55 s, ``newton_euler identify`` ~66 s with one worker); at 360,000 samples the
#: ~2.4 s that stay serial (start, imports, solve, exit) hold the ratio at ~1.5x
WORKERS_SAMPLES = 3_600_000
WORKERS_TARGET = 1.6


def measure_workers(samples: int, rounds: int = 2) -> dict:
    """
    Time ``newton_euler identify --workers 1`` and ``--workers 2`` end to end.

    ``benchmarks/identify_scale.py``'s measurement: a CSV recording of ``samples`` samples
    written to a temporary folder (removed afterwards), then the command as a user runs it, in
    alternating runs (1, 2, 1, 2, ...). Wall seconds of every run per worker count.
    """
    import identify_scale  # benchmarks/identify_scale.py

    walls = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix='newton_euler_workers_') as tmp:
        folder = Path(tmp)
        data = folder / 'panda.csv'
        start = time.monotonic()
        identify_scale.write_csv(data, samples, 1000.0)
        written = time.monotonic() - start
        for _ in range(rounds if samples < 1_000_000 else 1):  # 1 h: one run each (~100 s)
            for workers in walls:
                walls[workers].append(identify_scale.run(data, workers, folder, [])[0])
        read = reading_time(data) if samples < 1_000_000 else None
    return {'walls': walls, 'written': written, 'read': read}


def reading_time(data: Path) -> float:
    """Seconds to read and parse ``data`` into sample chunks (what the command's reader does)."""
    from newton_euler_ros.identification import sources

    names = panda().joint_names
    start = time.monotonic()
    for _ in sources.data_chunks(data, names):
        pass
    return time.monotonic() - start


def section_workers(rep: Report, samples: int):
    """Report ``identify --workers 2`` against ``--workers 1`` (:func:`measure_workers`)."""
    name = 'identification with `--workers 2` / 1 worker'
    try:
        info = measure_workers(samples)
    except SystemExit as exc:  # identify_scale.run: the command failed
        rep.target(name, 'error', f'>= {WORKERS_TARGET:g}x', None)
        rep.add('## Identification with worker processes', '', f'`identify` failed: {exc}', '')
        return
    one, two = min(info['walls'][1]), min(info['walls'][2])
    r = one / two
    rep.target(
        f'{name} ({samples:,} samples, end to end)',
        f'{r:.2f}x ({one:.1f} s vs {two:.1f} s)',
        f'>= {WORKERS_TARGET:g}x',
        r >= WORKERS_TARGET,
    )
    runs = ', '.join(
        f"--workers {w}: {' / '.join(f'{x:.1f}' for x in xs)} s" for w, xs in info['walls'].items()
    )
    rep.add(
        '## Identification with worker processes (Panda, CSV)',
        '',
        f'`newton_euler identify --config panda --data <csv> --workers W --quiet` on '
        f'{samples:,} samples of 1 kHz data ({samples / 3.6e6:.2f} h; written in '
        f"{info['written']:.0f} s by `benchmarks/identify_scale.py`, which also runs the 1 h "
        f'case), wall time of the whole command in alternating runs ({runs}); the ratio of '
        f'the best of each: {r:.2f}x (target >= {WORKERS_TARGET:g}x). The command only scans '
        'the CSV for where its chunks start; each worker reads, parses and reduces its own '
        'chunks, forked from a process that loaded the compiled kernels once. '
        + (
            'Reading and parsing the whole file in one process (`sources.data_chunks`) took '
            f"{info['read']:.1f} s, the share the workers now split; on top of both: the "
            'fixed costs (imports, the base parameters, the final solve).'
            if info['read'] is not None
            else 'On top of the reduction, about 2.4 s stay serial (process start, imports, '
            'the base parameters, the final solve, exit).'
        ),
        '',
    )


def section_scaling(rep: Report, rounds: int):
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin
    from helpers.reference import pinocchio_model

    cases = {}
    for n in SIZES:  # every round times every size: load bursts spread over all n
        m = random_chain(n)
        pm, pd, _ = pinocchio_model(m)
        q, qd, qdd = state(n, 3)
        assert np.allclose(
            dyn.inverse_dynamics(m, q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd), atol=1e-9
        )
        cases.update(
            {
                (n, 'id'): lambda m=m, q=q, qd=qd, qdd=qdd: dyn.inverse_dynamics(m, q, qd, qdd),
                (n, 'rnea'): lambda pm=pm, pd=pd, q=q, qd=qd, qdd=qdd: pin.rnea(
                    pm, pd, q, qd, qdd
                ),
                (n, 'mm'): lambda m=m, q=q: dyn.mass_matrix(m, q),
                (n, 'crba'): lambda pm=pm, pd=pd, q=q: pin.crba(pm, pd, q),
            }
        )
    t = interleaved(cases, rounds, 1e-3)
    res = {k: min(v) for k, v in t.items()}  # best round: the least disturbed by other load
    rows = [
        [
            n,
            us(res[n, 'id']),
            us(res[n, 'rnea']),
            f"{res[n, 'id'] / res[n, 'rnea']:.2f}",
            us(res[n, 'mm']),
            us(res[n, 'crba']),
            f"{res[n, 'mm'] / res[n, 'crba']:.2f}",
        ]
        for n in SIZES
    ]
    rep.add(
        '## Growth with the number of joints (random chains, every 4th joint prismatic), us per '
        'call '
        f'(best of {rounds} interleaved rounds)',
        '',
    )
    rep.add(
        *table(
            [
                'n',
                'ours inverse_dynamics',
                'pin rnea',
                'ratio',
                'ours mass_matrix',
                'pin crba',
                'ratio',
            ],
            rows,
        )
    )
    ns = np.array(SIZES, dtype=float)
    fits = []
    growth = {}
    for key, label in (
        ('id', 'ours inverse_dynamics'),
        ('rnea', 'pin rnea'),
        ('mm', 'ours mass_matrix'),
        ('crba', 'pin crba'),
    ):
        y = np.array([res[n, key] for n in SIZES]) * 1e6
        c2, c1, c0 = np.polyfit(ns, y, 2)
        lin = np.polyfit(ns, y, 1)
        r2 = 1.0 - np.sum((np.polyval(lin, ns) - y) ** 2) / np.sum((y - y.mean()) ** 2)
        # growth exponent of the time above the n = 2 call, between n = 15 and n = 30
        e = float(np.log((y[-1] - y[0]) / (y[SIZES.index(15)] - y[0])) / np.log(28.0 / 13.0))
        growth[key] = (e, r2, c2 * 900 / y[-1])
        fits.append(
            [
                label,
                f'{c0:.2f} + {c1:.3f} n + {c2:.4f} n^2',
                f'{100 * c2 * 900 / y[-1]:.0f} %',
                f'{r2:.4f}',
                f'{e:.2f}',
            ]
        )
    rep.add(
        '',
        'Least-squares fits t(n) [us] over n = 2..30, the share of the n^2 term in t(30), the '
        'R^2 of a '
        'straight line, and the growth exponent of (t(n) - t(2)) between n = 15 and 30 (1 = '
        'linear, 2 = quadratic):',
        '',
    )
    rep.add(
        *table(
            ['function', 'fit t(n)', 'n^2 share at n=30', 'R^2 linear fit', 'exponent 15..30'],
            fits,
        )
    )
    e, r2, share = growth['id']
    em = growth['mm'][0]
    rep.add(
        '',
        f'Ours: RNEA grows with exponent {e:.2f} (linear fit R^2 {r2:.3f}, n^2 term '
        f'{100 * share:.0f} % of '
        't(30)): '
        f"{'O(n)' if e < 1.3 else 'NOT clearly O(n) in this run (noise? see the table)'}; "
        'the composite-'
        f'rigid-body mass matrix grows with exponent {em:.2f}: O(n^2) (n(n-1)/2 force '
        'transformations after an '
        'O(n) composite-inertia pass), with the O(n) part and the fixed call overhead still a '
        'large share below '
        '30 joints. The fixed cost per call (~1 us: numba dispatch, output allocation, checks) '
        'is why the ratio '
        'to Pinocchio is highest for small n.',
        '',
    )
    rep.target('RNEA cost O(n) (growth exponent, n = 15..30)', f'{e:.2f}', '~1 (< 1.3)', e < 1.3)


def _startup_row(label: str, wall: float, info: dict) -> list:
    """Return a row of the startup table from a ``startup`` worker's answer."""
    return [
        label,
        f'{wall:.3f}',
        f"{info['import']:.3f}",
        f"{info['model']:.3f}",
        f"{info['warmup']:.3f}",
        f"{1e3 * info['first_calls']:.2f}",
        f"{1e3 * info['second_calls']:.3f}",
    ]


def _warm_startup(scope: str) -> tuple[float, dict] | None:
    """Return the median of 3 warm-cache startups with ``warmup(scope)``: (wall, info)."""
    warm = []
    for _ in range(3):
        info, wall, _ = run_worker('startup', args=('--scope', scope))
        if info:
            warm.append((wall, info))
    return sorted(warm, key=lambda x: x[0])[len(warm) // 2] if warm else None


def section_startup(rep: Report):
    rows = []
    # warm cache (the cache this process uses: NUMBA_CACHE_DIR from scripts/ros_env.sh,
    # else the default)
    run_worker('startup', args=('--scope', 'all'))  # make sure the cache is populated
    control = _warm_startup('control')
    if control:
        wall, info = control
        cache = '`' + info['cache_dir'] + '`'
        rows.append(_startup_row(f"warm cache ({cache}), `warmup('control')`", wall, info))
        rep.target('startup to first output (warm cache)', f'{wall:.2f} s', '< 1 s', wall < 1.0)
    else:
        rep.target('startup to first output (warm cache)', 'error', '< 1 s', None)
    every = _warm_startup('all')
    if every:
        rows.append(_startup_row('warm cache, `warmup()` (every kernel)', *every))
    cold_dir = tempfile.mkdtemp(prefix='nb_cold_')
    try:
        info, wall, err = run_worker(
            'startup', {'NUMBA_CACHE_DIR': cold_dir}, args=('--scope', 'all')
        )
        size = sum(f.stat().st_size for f in Path(cold_dir).rglob('*') if f.is_file())
        if info:
            label = f'cold cache (empty NUMBA_CACHE_DIR), `warmup()`; writes {size / 1e6:.1f} MB'
            rows.append(_startup_row(label, wall, info))
        else:
            rows.append(['cold cache', 'error', err[-200:], '', '', '', ''])
    finally:
        shutil.rmtree(cold_dir, ignore_errors=True)
    ro_rows, ro_text = readonly_install()
    rows += ro_rows
    rep.add(
        '## Startup (fresh interpreter: import + Panda model + `warmup` + first calls), seconds',
        '',
        "The node runs `warmup('control')` before it is ready: the kernels of its control path "
        '(`_backend.CONTROL_ENTRIES` and the batch inverse dynamics); every other kernel loads '
        'from the cache at its first call. The read-only rows run the same.',
        '',
    )
    rep.add(
        *table(
            [
                'case',
                'process start -> first output',
                'import',
                'model load',
                'warmup (compile / load cache)',
                'first 3 calls [ms]',
                'next 3 calls [ms]',
            ],
            rows,
        )
    )
    rep.add('', ro_text, '')


def readonly_install() -> tuple[list, str]:
    """
    Copy the package to a read-only folder and run it with NUMBA_CACHE_DIR unset and a fresh HOME.

    As root, permission bits do not stop writes: the runs drop CAP_DAC_OVERRIDE (setpriv), so the
    read-only folder is really read-only for them.
    """
    base = Path(tempfile.mkdtemp(prefix='ne_ro_'))
    rows = []
    try:
        site = base / 'site'
        home = base / 'home'
        home.mkdir()
        shutil.copytree(
            ROOT / 'newton_euler_ros',
            site / 'newton_euler_ros',
            ignore=shutil.ignore_patterns('__pycache__', '*.pyc'),
        )
        shutil.copytree(ROOT / 'config', site / 'config')
        subprocess.run(['chmod', '-R', 'a-w', str(site)], check=True)
        prefix = ()
        if os.geteuid() == 0 and shutil.which('setpriv'):
            caps = '-dac_override,-dac_read_search,-fowner'
            prefix = ('setpriv', f'--inh-caps={caps}', f'--bounding-set={caps}')
        env = {'HOME': str(home), 'XDG_CACHE_HOME': str(home / '.cache')}
        out = []
        for label in (
            'read-only install, 1st run (empty user cache)',
            'read-only install, 2nd run',
        ):
            info, wall, err = run_worker(
                'startup', env, env_drop=('NUMBA_CACHE_DIR',), python_path=str(site), prefix=prefix
            )
            if info and not info['kernels_file'].startswith(str(site)):
                info, err = None, f"imported {info['kernels_file']}, not the read-only copy"
            out.append((label, info, wall, err))
            if info:
                rows.append(_startup_row(label, wall, info))
            else:
                rows.append(
                    [
                        label,
                        'error',
                        err.strip().splitlines()[-1][:200] if err.strip() else '?',
                        '',
                        '',
                        '',
                        '',
                    ]
                )
        in_pkg = [
            p for p in (site / 'newton_euler_ros').rglob('*') if p.suffix in ('.nbi', '.nbc')
        ]
        user = sorted({str(p.parent.relative_to(home)) for p in home.rglob('*.nbi')})
        ok = all(o[1] for o in out)
        # nothing writable at all: read-only install and read-only HOME
        home2 = base / 'home_ro'
        home2.mkdir()
        home2.chmod(0o555)
        env2 = {'HOME': str(home2), 'XDG_CACHE_HOME': str(home2 / '.cache')}
        info, wall, err = run_worker(
            'startup', env2, env_drop=('NUMBA_CACHE_DIR',), python_path=str(site), prefix=prefix
        )
        label = 'read-only install and read-only HOME (no cache possible)'
        if info:
            rows.append(_startup_row(label, wall, info))
            nocache = (
                ' With HOME read-only too, numba has no cache location: the JIT still works '
                f"({info['status']})."
            )
        else:
            rows.append(
                [
                    label,
                    'error',
                    err.strip().splitlines()[-1][:200] if err.strip() else '?',
                    '',
                    '',
                    '',
                    '',
                ]
            )
            nocache = ' With HOME read-only too: FAILED, see the table.'
        text = (
            'Read-only install (package copied to a folder made read-only with `chmod -R a-w`, '
            'run '
            + ('without CAP_DAC_OVERRIDE so that root cannot write it, ' if prefix else '')
            + 'NUMBA_CACHE_DIR unset, HOME a fresh writable folder): '
            + (
                'works; numba finds `__pycache__` beside `_kernels.py` not writable and caches '
                'in the user '
                f"cache folder `~/{user[0] if user else '?'}` ({len(user)} folder(s), "
                f'{len(in_pkg)} cache files '
                f'inside the package); the 2nd run loads from there.'
                if ok
                else 'FAILED, see the table.'
            )
            + nocache
        )
        return rows, text
    except Exception as exc:  # noqa: BLE001
        return rows, f'Read-only install check failed: {type(exc).__name__}: {exc}'
    finally:
        subprocess.run(['chmod', '-R', 'u+w', str(base)], check=False)
        shutil.rmtree(base, ignore_errors=True)


def du(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob('*') if f.is_file() and not f.is_symlink())


def section_jit_cost(rep: Report):
    import llvmlite
    import numba

    nb = Path(numba.__file__).parent
    ll = Path(llvmlite.__file__).parent
    cache = os.environ.get('NUMBA_CACHE_DIR')
    csize = du(Path(cache)) if cache and Path(cache).is_dir() else None
    rep.add(
        '## What the JIT costs',
        '',
        f'- install size: numba {numba.__version__} {du(nb) / 1e6:.0f} MB + llvmlite '
        f'{llvmlite.__version__} '
        f'{du(ll) / 1e6:.0f} MB (site-packages)',
        (
            f'- on-disk cache: {csize / 1e6:.1f} MB in `{shown_path(cache)}` (every kernel '
            "version compiled into it so far; one version's size: the 'cold cache' row above)"
            if csize is not None
            else '- on-disk cache: numba default (`__pycache__` beside `_kernels.py`, else '
                 '`~/.cache/numba`)'
        ),
        "- first-compile time: the 'cold cache' row above (once per machine and kernel version; "
        'the cache is '
        'invalidated when `_kernels.py` changes)',
        '',
    )


def section_node(rep: Report, quick: bool):
    try:
        import node_latency
    except Exception as exc:  # noqa: BLE001
        rep.add('## Node latency', '', f'node latency benchmark not importable: {exc}', '')
        rep.target('node p99 / echo p99 at 1 kHz', 'n/a', '<= 1.2x', None)
        rep.target('node lost messages at 2 kHz <= echo', 'n/a', '<=', None)
        return
    node_latency.section(rep, quick=quick)


def section_no_node(rep: Report):
    """Add the node-level observer rows as n/a (``--no-node``)."""
    import node_latency

    node_latency.observer_targets(rep, None)


def section_effort(rep: Report, quick: bool):
    import effort  # benchmarks/effort.py: observer cost and collision latency

    effort.section(rep, quick=quick)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--worker', choices=('plain', 'startup', 'ident'))
    ap.add_argument('--scope', choices=('control', 'all'), default='control')
    ap.add_argument('--rounds', type=int, default=15)
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--no-node', action='store_true')
    ap.add_argument(
        '--ident-samples',
        type=int,
        default=IDENT_SAMPLES,
        help='samples of the identification benchmark (default 3.6 M; --quick: 200,000)',
    )
    ap.add_argument(
        '--workers-samples',
        type=int,
        default=WORKERS_SAMPLES,
        help='samples of the identify --workers measurement (default 3.6 M; --quick: 60,000)',
    )
    ap.add_argument('--out', default=str(HERE / 'results.md'))
    args = ap.parse_args()
    if args.quick:
        args.rounds = 4
        args.ident_samples = min(args.ident_samples, 200_000)
        args.workers_samples = min(args.workers_samples, 60_000)
    if args.worker == 'plain':
        print(json.dumps(worker_plain(max(3, args.rounds // 2))))
        return 0
    if args.worker == 'startup':
        print(json.dumps(worker_startup(args.scope)))
        return 0
    if args.worker == 'ident':
        print(json.dumps(worker_ident(args.ident_samples)))
        return 0

    rep = Report()
    t_start = time.time()
    rep.add(
        '# Benchmark results (`make bench`)',
        '',
        'Generated by `benchmarks/run.py`; reproduce with `make bench`. Ratios measured in '
        'one run on the machine below.',
        '',
    )
    sections = [('machine', lambda: section_machine(rep))]
    plain = {}

    def run_plain():
        info, _, err = run_worker(
            'plain', {'NEWTON_EULER_JIT': '0'}, args=('--rounds', str(args.rounds))
        )
        if info is None:
            rep.add(f'(plain-path subprocess failed: {err[-300:]})', '')
        plain['v'] = info

    sections += [
        ('plain path (subprocess)', run_plain),
        ('single calls', lambda: section_single(rep, args.rounds, plain.get('v'))),
        ('batch', lambda: section_batch(rep, args.rounds, plain.get('v'))),
        ('single calls, other functions', lambda: section_single_ii(rep, args.rounds)),
        ('batch, other functions', lambda: section_batch_ii(rep, args.rounds)),
        (
            'regressor and identification',
            lambda: section_regressor(rep, args.rounds, args.ident_samples),
        ),
        ('identification workers', lambda: section_workers(rep, args.workers_samples)),

        ('growth with n', lambda: section_scaling(rep, max(3, args.rounds // 2))),
    ]
    if not args.no_node:
        sections.append(('node latency', lambda: section_node(rep, args.quick)))
        sections.append(('measured effort', lambda: section_effort(rep, args.quick)))
    else:
        sections.append(('observer in the node', lambda: section_no_node(rep)))
    sections += [
        ('startup', lambda: section_startup(rep)),
        ('jit cost', lambda: section_jit_cost(rep)),
    ]
    for name, fn in sections:
        try:
            fn()
        except Exception:  # noqa: BLE001 - a benchmark never fails the build
            rep.add(
                f'**section {name} failed:**',
                '',
                '```',
                traceback.format_exc().rstrip(),
                '```',
                '',
            )
    summary = (
        ['## Targets', '']
        + table(['target', 'measured', 'limit', 'result'], rep.targets)
        + [
            '',
            f'Load average at the end (1/5/15 min): {load_avg()}; the benchmark took '
            f'{time.time() - t_start:.0f} s.',
            '',
        ]
    )
    for line in summary:
        print(line)
    lines = rep.lines[:4] + summary + rep.lines[4:]
    try:
        Path(args.out).write_text('\n'.join(lines) + '\n')
        print(f'written to {args.out}')
    except OSError as exc:
        print(f'could not write {args.out}: {exc}')
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except SystemExit:
        raise
    except BaseException:  # noqa: BLE001
        traceback.print_exc()
        sys.exit(0)
