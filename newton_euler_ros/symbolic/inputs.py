"""
The kernels' inputs on sympy: a model's numbers as symbols (or exact numbers).

Link parameters become symbols whose numeric values are recorded (``m1``, ``l1``, ``Ixx1``,
``g``, ``fv1``, ...; see :mod:`newton_euler_ros.symbolic`); rotations stay numeric, with
entries within :data:`EPS` of 0 or ±1 made exact.
"""

from __future__ import annotations

import sympy as sp

from .. import _kernels
from ..model import RobotModel

#: a config number this close to 0 (or to ±1 for a rotation entry) is taken as exact
EPS = 1e-12


def clean(v: float):
    """Return a config number as an exact sympy value where it is 0 or ±1 (rotation entries)."""
    v = float(v)
    if abs(v) < EPS:
        return sp.Integer(0)
    if abs(abs(v) - 1.0) < EPS:
        return sp.Integer(1 if v > 0 else -1)
    return sp.Float(v)


class Namer:
    """Symbols for magnitudes, tied by value: ``value -> ±symbol``."""

    def __init__(self, prefix: str, values: dict):
        self.prefix = prefix
        self.values = values
        self.seen: list[tuple[float, sp.Symbol]] = []

    def __call__(self, v: float, tie: bool = True):
        if abs(v) < EPS:
            return sp.Integer(0)
        a = abs(v)
        if tie:
            for val, sym in self.seen:
                if abs(val - a) <= EPS * max(1.0, a):
                    return sym if v > 0 else -sym
        sym = sp.Symbol(f'{self.prefix}{len(self.seen) + 1}', positive=True)
        self.seen.append((a, sym))
        self.values[sym] = a
        return sym if v > 0 else -sym


def symbolic_inputs(
    model: RobotModel, parameters: str, tie_lengths: bool, friction_symbols: bool
):
    """Kernel rows, ``ext`` (gravity, contact), friction coefficients and the symbol values."""
    if parameters not in ('symbols', 'numeric'):
        raise ValueError(f"parameters: expected 'symbols' or 'numeric', got {parameters!r}")
    if model.is_tree:
        raise ValueError(
            f'model: closed forms are for serial chains; {model.name!r} is a tree with tips '
            f'{list(model.tips)} (load one tip for a chain)'
        )
    rows = model.kernel_rows()
    n = model.dof
    values: dict = {}
    sym = parameters == 'symbols'
    length = Namer('l', values)

    def param(name: str, v: float, keep_zero: bool = False, **assumptions):
        """
        Return the symbol ``name`` standing for ``v`` (recorded in ``values``).

        An exact 0 for a zero value unless ``keep_zero``.
        """
        if abs(v) < EPS and not keep_zero:
            return sp.Integer(0)
        s = sp.Symbol(name, **assumptions)
        values[s] = float(v)
        return s

    K = []
    kk = _kernels
    for i, row in enumerate(rows):
        k = [clean(v) for v in row[kk.R00:kk.R22 + 1]]  # rotation: numeric
        origin = row[kk.PX:kk.PZ + 1]
        k += [length(v, tie_lengths) for v in origin] if sym else [clean(v) for v in origin]
        if i < n:
            idx = i + 1
            if sym:
                k.append(param(f'm{idx}', row[kk.MASS], positive=True))
                k += [length(v, tie_lengths) for v in row[kk.CX:kk.CZ + 1]]
                k += [
                    param(f'I{name}{idx}', v, real=True)
                    for name, v in zip(('xx', 'yy', 'zz', 'xy', 'xz', 'yz'),
                                       row[kk.IXX:kk.IYZ + 1])
                ]
            else:
                k += [clean(v) for v in row[kk.MASS:kk.IYZ + 1]]
            # joint type stays a plain number (the kernels branch on it)
            k.append(float(row[kk.PRISMATIC]))
            a = row[kk.ARMATURE]
            k.append(param(f'Ia{idx}', a, nonnegative=True) if sym else clean(a))
        k += [0.0] * (kk.KERNEL_WIDTH - len(k))  # no friction columns; a chain: PARENT 0
        K.append(k)
    grav = model.gravity
    if sym:
        nz = [abs(x) for x in grav if abs(x) > EPS]
        if nz and max(nz) - min(nz) <= EPS * max(nz):
            gs = sp.Symbol('g', positive=True)
            values[gs] = nz[0]
            g = [sp.Integer(0) if abs(x) < EPS else (gs if x > 0 else -gs) for x in grav]
        else:
            g = [param(f'g_{axis}', x, real=True) for axis, x in zip('xyz', grav)]
    else:
        g = [clean(x) for x in grav]
    contact = [clean(x) for x in model.contact.force] + [clean(x) for x in model.contact.torque]
    fr = model.friction
    fv, fc = [], []
    for i in range(n):
        for arr, name, out in ((fr.viscous, 'fv', fv), (fr.coulomb, 'fc', fc)):
            v = float(arr[i])
            out.append(
                param(f'{name}{i + 1}', v, keep_zero=friction_symbols, nonnegative=True)
                if sym
                else clean(v)
            )
    return K, g, contact, fv, fc, values
