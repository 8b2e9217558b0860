#!/usr/bin/env python3
"""
Identification benchmarks on the shipped Panda.

Identification figures on the shipped Panda (doc/equations.md §11): regressor and
normal-equation cost per sample, the excitation trajectory's condition number, the held-out
NRMSE of a synthetic identification.

* Regressor and normal equations: CPU time (``time.process_time``, so the load of a shared
  machine does not count) over 50 000 random states, compiled path, BLAS limited to one thread
  by the caller (``OPENBLAS_NUM_THREADS=1``: on 2 busy cores more threads only spin).
* Excitation: ``excitation_trajectory`` with its defaults and the Panda datasheet limits, 10 s.
* Synthetic identification: the perturbed Panda of test/unit/test_identification.py tracking
  that trajectory at 1 kHz, effort noise 0.05 N·m, fit on 80 %, NRMSE on the last 20 %.

Run alone: ``OPENBLAS_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python benchmarks/identification.py``.
"""

from __future__ import annotations

from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test'), str(ROOT / 'test' / 'unit')]

from helpers import load  # noqa: E402
from helpers.simulation import perturbed  # noqa: E402
from helpers.simulation import simulate  # noqa: E402
from newton_euler_ros import dynamics  # noqa: E402
from newton_euler_ros import identification as ident  # noqa: E402
import numpy as np  # noqa: E402
from test_identification import PANDA_Q  # noqa: E402
from test_identification import PANDA_QD  # noqa: E402
from test_identification import PANDA_QDD  # noqa: E402

STATES = 50_000
HOUR = 3_600_000  # samples in one hour at 1 kHz


def cpu(f) -> float:
    start = time.process_time()
    f()
    return time.process_time() - start


def per_sample(model, base) -> None:
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.normal(size=(3, STATES, model.dof))
    samples = ident.Samples(
        np.arange(STATES) * 1e-3, q, qd, qdd, dynamics.inverse_dynamics(model, q, qd, qdd)
    )
    ident.normal_equations(model, samples.select(slice(0, 10)), base)  # compile or load
    y = cpu(lambda: ident.regressor(model, q[:4096], qd[:4096], qdd[:4096])) / 4096
    ne = cpu(lambda: ident.normal_equations(model, samples, base)) / STATES
    print(f'regressor (n=7, 91 columns): {1e6 * y:.2f} us CPU per sample')
    print(
        f'normal equations ({base.size} base parameters): {1e6 * ne:.2f} us CPU per sample; '
        f'one hour at 1 kHz ({HOUR:,} samples): {HOUR * ne:.0f} s CPU in one process'
    )


def main() -> int:
    model = load('panda')
    base = ident.base_parameters(model)
    per_sample(model, base)
    start = time.perf_counter()
    trajectory = ident.excitation_trajectory(
        model, duration=10.0, q_limits=PANDA_Q, qd_limits=PANDA_QD, qdd_limits=PANDA_QDD
    )
    print(
        f'excitation (10 s, 5 harmonics, defaults): cond(Y_b) = '
        f'{trajectory.condition_number:.1f} ({time.perf_counter() - start:.0f} s)'
    )
    n = model.dof
    true = perturbed(
        model,
        spread=0.3,
        armature=np.linspace(0.4, 0.1, n),
        viscous=np.linspace(0.6, 0.2, n),
        coulomb=np.linspace(0.8, 0.3, n),
    )
    recording = simulate(true, model, trajectory)
    rng = np.random.default_rng(7)
    effort = recording.effort + rng.normal(0.0, 0.05, recording.effort.shape)
    fit, validation = ident.prepare(recording.t, recording.q, effort).split(0.2)
    for method in ident.solve.METHODS:
        result = ident.identify(model, fit, method=method)
        held_out = ident.normal_equations(model, validation, result.base_parameters)
        nrmse = 100.0 * held_out.nrmse(result.base)
        print(
            f'{method:>10}: held-out NRMSE per joint [%] {np.array2string(nrmse, precision=3)}, '
            f'cond(Y_b) over the samples {result.condition_number:.1f}, '
            f"model {'ok' if result.model is not None else result.model_error}"
        )
    return 0


if __name__ == '__main__':
    sys.exit(main())
