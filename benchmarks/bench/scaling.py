"""Section "Growth with n": random chains of 2..30 joints."""

from __future__ import annotations

import numpy as np

from .models import random_chain
from .models import SIZES
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import us


def _cases() -> dict:
    """Ours and Pinocchio on every chain size (checked to agree first)."""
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
    return cases


def _add_times(rep: Report, res: dict, rounds: int) -> None:
    """Add the table of the best time per size."""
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


def _fits(res: dict) -> tuple[list, dict]:
    """Return the fit rows and ``{case: (growth exponent, linear R^2, n^2 share at 30)}``."""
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
    return fits, growth


def _add_fits(rep: Report, fits: list, growth: dict) -> None:
    """Add the fits table, the verdict and the growth target."""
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


def section_scaling(rep: Report, rounds: int):
    t = interleaved(_cases(), rounds, 1e-3)
    res = {k: min(v) for k, v in t.items()}  # best round: the least disturbed by other load
    _add_times(rep, res, rounds)
    _add_fits(rep, *_fits(res))
