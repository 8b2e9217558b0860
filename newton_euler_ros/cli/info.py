"""``newton_euler info``: dof, masses, limits, warnings, M at home, kernel status."""

from __future__ import annotations

import json

import numpy as np

from .common import config_arguments
from .common import model_of


def add_parser(sub) -> None:
    """Add ``info``."""
    s = sub.add_parser('info', help='dof, masses, limits, warnings, M at home, JIT status')
    config_arguments(s)
    s.add_argument('--json', action='store_true', help='machine-readable output')
    s.set_defaults(func=cmd_info)


def cmd_info(args) -> int:
    from .. import dynamics

    model = model_of(args)
    n = model.dof
    home = np.zeros(n)
    m = dynamics.mass_matrix(model, home)
    g = dynamics.gravity_torques(model, home)
    jit = dynamics.jit_status()
    if args.json:
        out = model.summary()
        out.update(mass_matrix_home=m.tolist(), gravity_home=g.tolist(), jit=jit)
        print(json.dumps(out, indent=2))
        return 0
    print(
        f'robot: {model.name} ({n} joints), total mass {model.total_mass:.4g} kg '
        f'(payload {model.payload.mass:g} kg)'
    )
    print(f'gravity [m/s²] (base frame): {model.gravity.tolist()}')
    print(f"{'joint':<16} {'type':<10} {'mass [kg]':>10} {'effort limit':>14}")
    for j in model.joints:
        unit = 'N' if j.is_prismatic else 'N·m'
        lim = f'{j.effort_limit:g} {unit}' if j.effort_limit > 0 else 'unknown'
        print(f'{j.name:<16} {j.type:<10} {j.mass:>10.4g} {lim:>14}')
    fr = model.friction
    print(
        'friction: '
        + (
            'none'
            if fr.is_zero
            else (
                f'viscous {fr.viscous.tolist()}, coulomb {fr.coulomb.tolist()}, '
                f'static {fr.static.tolist()}'
            )
        )
    )
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        print('M(q = 0) [kg·m² | kg]:')
        print(m)
        print(f'G(q = 0) [N·m | N]: {g}')
        ev = np.linalg.eigvalsh(m)
        print(f'M(q = 0) eigenvalues: {ev} (condition number {ev[-1] / ev[0]:.3g})')
    print('warnings: ' + ('none' if not model.warnings else ''))
    for w in model.warnings:
        print(f'  - {w}')
    for note in model.notes:
        print(f'note: {note}')
    print(f'kernels: {jit}')
    return 0
