"""
Closed-form equations of motion: the kernels of :mod:`newton_euler_ros._kernels` run on sympy.

The numeric library and this module share ONE implementation of the iterations: the
scalar-arithmetic functions ``_kernels.rnea``, ``_kernels.crba``, ``_kernels.forward_kinematics``
and ``_kernels.jacobian`` are called here with sympy symbols in place of floats (``c_i``,
``s_i`` stand for ``cos θ_i``, ``sin θ_i``). Nothing of doc/equations.md §4–§8 is re-derived.

* ``τ``: RNEA on symbols (gravity and the model's contact wrench on, plus friction).
* ``M(Θ)``: CRBA on symbols. ``V(Θ, Θ̇)``: RNEA with ``Θ̈ = 0``, gravity off.
  ``G(Θ)``: RNEA with ``Θ̇ = Θ̈ = 0``, gravity on.
* ``B(Θ)``, ``C(Θ)`` (``V = B [Θ̇Θ̇] + C [Θ̇²]``): ``C[:, j] = V(e_j)`` and
  ``B[:, (j,k)] = V(e_j + e_k) − V(e_j) − V(e_k)`` — RNEA with unit velocities, the same
  construction as :func:`newton_euler_ros.dynamics.coriolis_centrifugal`.
* ``F(Θ̇)``: friction ``f_c sgn(θ̇) + f_v θ̇`` (the moving branch of
  :func:`~newton_euler_ros.dynamics.friction_torques`; the static band is not modelled).
* Cartesian ``M_X, V_X, G_X`` (doc/equations.md §8, force or torque form) from
  the symbolic Jacobian and ``J̇`` in the tool or base frame.

Parameters: ``parameters="symbols"`` (default) replaces link parameters by symbols whose
numeric values are kept in :attr:`ClosedForm.values`: masses ``m1..mn`` (per joint),
lengths ``l1, l2, ...`` for the nonzero entries of joint offsets, centres of mass and the tool
offset (named in order of first appearance; entries of equal magnitude share a symbol, with
the sign kept: the planar arm's config writes ``l1`` both as link 1's com and joint 2's
offset), inertia entries ``Ixx1, Iyy1, ...``, gravity magnitude ``g`` and friction
coefficients ``fv1, fc1, ...``. ``parameters="numeric"`` keeps the config's numbers.
Rotations always stay numeric (entries within 1e-12 of 0 or ±1 are made exact).

Size cap: entries are simplified (expanded, split into monomials of ``θ̇, θ̈``, each
coefficient ``trigsimp``-ed so that ``c1 c2 − s1 s2`` becomes ``c12``) only for
``dof <= SIMPLIFY_MAX_DOF = 3``. Beyond that the expanded polynomials explode (the expanded
RNEA of a 6-joint arm has tens of thousands of terms and ``trigsimp`` takes minutes to
hours), so larger models keep the unexpanded kernel expressions and are exported through
common-subexpression elimination (``sympy.cse``): straight-line code, linear in the
kernels' operation count. The Cartesian closed form needs a symbolic ``J⁻¹`` and is
likewise limited to ``dof <= 3``.

Exports: :meth:`ClosedForm.text` (``c12``/``s2`` notation), :meth:`ClosedForm.latex`, and
:meth:`ClosedForm.python_source` — a standalone module (``import math`` only) with
``tau``, ``mass_matrix``, ``velocity``, ``gravity``, ``coriolis``, ``centrifugal``,
``friction`` functions; :meth:`ClosedForm.compile` executes it.
"""

from __future__ import annotations

from functools import cached_property
import types
from typing import Sequence

try:
    import sympy as sp
    from sympy.printing.latex import LatexPrinter
    from sympy.printing.pycode import PythonCodePrinter
    from sympy.printing.str import StrPrinter
except ImportError as exc:  # optional extra
    raise ImportError(
        "newton_euler_ros.symbolic needs the optional extra 'symbolic' (sympy): "
        "pip install 'newton_euler_ros[symbolic]' (or apt install python3-sympy)"
    ) from exc


from . import _kernels
from .model import RobotModel

__all__ = [
    'SIMPLIFY_MAX_DOF',
    'CARTESIAN_MAX_DOF',
    'ClosedForm',
    'closed_form',
    'to_text',
    'to_latex',
]

#: entries are trig-simplified only up to this many joints (see the module docstring)
SIMPLIFY_MAX_DOF = 3
#: the Cartesian closed form (symbolic J⁻¹) is limited to this many joints
CARTESIAN_MAX_DOF = 3

_EPS = 1e-12
QUANTITIES = ('tau', 'M', 'V', 'G', 'B', 'C', 'F')


def _clean(v: float):
    """Return a config number as an exact sympy value where it is 0 or ±1 (rotation entries)."""
    v = float(v)
    if abs(v) < _EPS:
        return sp.Integer(0)
    if abs(abs(v) - 1.0) < _EPS:
        return sp.Integer(1 if v > 0 else -1)
    return sp.Float(v)


class _Namer:
    """Symbols for magnitudes, tied by value: ``value -> ±symbol``."""

    def __init__(self, prefix: str, values: dict):
        self.prefix = prefix
        self.values = values
        self.seen: list[tuple[float, sp.Symbol]] = []

    def __call__(self, v: float, tie: bool = True):
        if abs(v) < _EPS:
            return sp.Integer(0)
        a = abs(v)
        if tie:
            for val, sym in self.seen:
                if abs(val - a) <= _EPS * max(1.0, a):
                    return sym if v > 0 else -sym
        sym = sp.Symbol(f'{self.prefix}{len(self.seen) + 1}', positive=True)
        self.seen.append((a, sym))
        self.values[sym] = a
        return sym if v > 0 else -sym


def _symbolic_inputs(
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
    length = _Namer('l', values)

    def param(name: str, v: float, keep_zero: bool = False, **assumptions):
        """
        Return the symbol ``name`` standing for ``v`` (recorded in ``values``).

        An exact 0 for a zero value unless ``keep_zero``.
        """
        if abs(v) < _EPS and not keep_zero:
            return sp.Integer(0)
        s = sp.Symbol(name, **assumptions)
        values[s] = float(v)
        return s

    K = []
    kk = _kernels
    for i, row in enumerate(rows):
        k = [_clean(v) for v in row[kk.R00:kk.R22 + 1]]  # rotation: numeric
        origin = row[kk.PX:kk.PZ + 1]
        k += [length(v, tie_lengths) for v in origin] if sym else [_clean(v) for v in origin]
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
                k += [_clean(v) for v in row[kk.MASS:kk.IYZ + 1]]
            # joint type stays a plain number (the kernels branch on it)
            k.append(float(row[kk.PRISMATIC]))
            a = row[kk.ARMATURE]
            k.append(param(f'Ia{idx}', a, nonnegative=True) if sym else _clean(a))
        k += [0.0] * (kk.KERNEL_WIDTH - len(k))  # a chain: the PARENT column is 0
        K.append(k)
    grav = model.gravity
    if sym:
        nz = [abs(x) for x in grav if abs(x) > _EPS]
        if nz and max(nz) - min(nz) <= _EPS * max(nz):
            gs = sp.Symbol('g', positive=True)
            values[gs] = nz[0]
            g = [sp.Integer(0) if abs(x) < _EPS else (gs if x > 0 else -gs) for x in grav]
        else:
            g = [param(f'g_{axis}', x, real=True) for axis, x in zip('xyz', grav)]
    else:
        g = [_clean(x) for x in grav]
    contact = [_clean(x) for x in model.contact.force] + [_clean(x) for x in model.contact.torque]
    fr = model.friction
    fv, fc = [], []
    for i in range(n):
        for arr, name, out in ((fr.viscous, 'fv', fv), (fr.coulomb, 'fc', fc)):
            v = float(arr[i])
            out.append(
                param(f'{name}{i + 1}', v, keep_zero=friction_symbols, nonnegative=True)
                if sym
                else _clean(v)
            )
    return K, g, contact, fv, fc, values


def _simplify(expr, dyn: Sequence, trig: dict):
    """
    Expand, trigsimp and factor ``expr`` monomial by monomial.

    Splits into monomials of the dynamic variables ``dyn`` (θ̇, θ̈), trigsimps each
    coefficient (combining ``c1 c2 − s1 s2`` into ``cos(θ1+θ2)``) and factors it.
    """
    e = sp.expand(_integer_floats(expr)).xreplace(trig)
    if e == 0:
        return sp.Integer(0)
    if not dyn:
        return sp.factor(sp.trigsimp(e))
    poly = sp.Poly(e, *dyn)
    out = sp.Integer(0)
    for mon, coef in poly.terms():
        c = sp.factor(sp.trigsimp(coef))
        out += c * sp.Mul(*[v**p for v, p in zip(dyn, mon)])
    return out


def _integer_floats(expr):
    """
    Turn ``2.0 → 2`` (kernel constants such as ``2.0 *`` and ``1.0``).

    So that symbolic results are exact. Rebuilds the expression DAG once per distinct node.
    """
    memo: dict = {}

    def rec(e):  # keyed by id (hash(Float(2.0)) == hash(Integer(2)))
        if id(e) in memo:
            return memo[id(e)]
        if e.is_Float:
            out = sp.Integer(int(e)) if float(e).is_integer() else e
        elif not e.args:
            out = e
        else:
            args = [rec(a) for a in e.args]
            out = e.func(*args) if any(a is not b for a, b in zip(args, e.args)) else e
        memo[id(e)] = out
        return out

    return rec(sp.sympify(expr))


def _simplify_rational(expr, dyn: Sequence, trig: dict):
    """
    Simplify a Cartesian entry, rational in ``c_i, s_i``.

    Reduces the numerator modulo ``c_i² + s_i² = 1`` (Gröbner reduction, ``c_i² → 1 − s_i²``),
    splits it into terms over their own reduced denominators (``m2 + m1/s2²`` rather than one
    fraction), then simplifies every group like :func:`_simplify`.
    """
    e = sp.cancel(sp.together(sp.expand(_integer_floats(expr))))
    if e == 0:
        return sp.Integer(0)
    num, den = sp.fraction(e)
    present = num.free_symbols | den.free_symbols
    cs = [c for c in trig if c.name.startswith('c') and c in present]
    ss = {c: sp.Symbol('s' + c.name[1:], real=True) for c in cs}
    idents = [c**2 + ss[c] ** 2 - 1 for c in cs]
    if idents:
        gens = sorted(present | set(ss.values()), key=lambda x: (x not in cs, x.name))
        _, num = sp.reduced(sp.expand(num), idents, *gens, order='lex')
        _, den = sp.reduced(sp.expand(den), idents, *gens, order='lex')
        num, den = sp.fraction(sp.cancel(num / den))
    groups: dict = {}
    for term in sp.Add.make_args(sp.expand(num)):
        t = sp.cancel(term / den)
        tn, td = sp.fraction(t)
        groups[td] = groups.get(td, 0) + tn
    out = sp.Integer(0)
    for td, tn in groups.items():
        out += _simplify(tn, dyn, trig) / sp.factor(td.xreplace(trig))
    return out


class ClosedForm:
    """
    Closed-form dynamics of one model (quantities computed lazily, then cached).

    ``q, qd, qdd``: the joint symbols (``q1..qn``, ``qd1..``, ``qdd1..``). Expressions use the
    symbols ``c1, s1, ...`` for ``cos q_i, sin q_i`` when unsimplified, and ``sympy.cos``/``sin``
    of (sums of) ``q_i`` when simplified (:attr:`simplified`). ``values``: numeric value of
    every parameter symbol (the config's numbers).
    """

    def __init__(
        self,
        model: RobotModel,
        parameters: str = 'symbols',
        simplify: bool | None = None,
        *,
        tie_lengths: bool = True,
        friction_symbols: bool = False,
    ):
        n = model.dof
        if simplify is None:
            simplify = n <= SIMPLIFY_MAX_DOF
        if simplify and n > SIMPLIFY_MAX_DOF:
            raise ValueError(
                f'simplify: limited to dof <= {SIMPLIFY_MAX_DOF} (this model has {n} joints; '
                'expanded expressions grow too large), use simplify=False'
            )
        self.model = model
        self.n = n
        self.parameters = parameters
        self.simplified = bool(simplify)
        self.joint_names = model.joint_names
        self.prismatic = tuple(j.is_prismatic for j in model.joints)
        self.q = sp.symbols(f'q1:{n + 1}', real=True)
        self.qd = sp.symbols(f'qd1:{n + 1}', real=True)
        self.qdd = sp.symbols(f'qdd1:{n + 1}', real=True)
        self._c = [
            sp.Integer(1) if self.prismatic[i] else sp.Symbol(f'c{i + 1}', real=True)
            for i in range(n)
        ]
        self._s = [
            sp.Integer(0) if self.prismatic[i] else sp.Symbol(f's{i + 1}', real=True)
            for i in range(n)
        ]
        self.trig = {}
        for i in range(n):
            if not self.prismatic[i]:
                self.trig[self._c[i]] = sp.cos(self.q[i])
                self.trig[self._s[i]] = sp.sin(self.q[i])
        self._K, self._g, self._contact, self._fv, self._fc, self.values = _symbolic_inputs(
            model, parameters, tie_lengths, friction_symbols
        )
        self._zero = [sp.Integer(0)] * n

    # ------------------------------------------------------------------ kernel calls
    def _rnea(self, qd, qdd, gravity: bool, contact: bool):
        ext = (list(self._g) if gravity else [sp.Integer(0)] * 3) + (
            list(self._contact) if contact else [sp.Integer(0)] * 6
        )
        ext += [sp.Integer(0)] * (_kernels.EXT_WIDTH - _kernels.W0_X)  # a fixed base
        tau = [sp.Integer(0)] * self.n
        _kernels.rnea(self._K, self._c, self._s, list(self.q), list(qd), list(qdd), ext, tau)
        return tau

    def _finish(self, entries, dyn=None):
        if not self.simplified:
            return [sp.sympify(e) for e in entries]
        dyn = list(self.qd) + list(self.qdd) if dyn is None else dyn
        return [_simplify(e, dyn, self.trig) for e in entries]

    @cached_property
    def F(self) -> sp.Matrix:
        """Friction ``f_c sgn(θ̇) + f_v θ̇`` per joint (n×1)."""
        return sp.Matrix(
            [self._fc[i] * sp.sign(self.qd[i]) + self._fv[i] * self.qd[i] for i in range(self.n)]
        )

    @cached_property
    def rigid_tau(self) -> sp.Matrix:
        """RNEA on symbols: ``M Θ̈ + V + G`` plus the model's contact wrench (n×1), no friction."""
        return sp.Matrix(self._finish(self._rnea(self.qd, self.qdd, True, True)))

    @cached_property
    def tau(self) -> sp.Matrix:
        """
        ``τ = M Θ̈ + V + G + F`` (+ the model's contact wrench).

        What ``inverse_dynamics`` returns.
        """
        return self.rigid_tau + self.F

    @cached_property
    def _raw_M(self):
        n = self.n
        m = [[sp.Integer(0)] * n for _ in range(n)]
        _kernels.crba(self._K, self._c, self._s, list(self.q), m)
        return sp.Matrix(m)

    @cached_property
    def _raw_V(self):
        return sp.Matrix(self._rnea(self.qd, self._zero, False, False))

    @cached_property
    def _raw_G(self):
        return sp.Matrix(self._rnea(self._zero, self._zero, True, False))

    @cached_property
    def M(self) -> sp.Matrix:
        """Mass matrix by CRBA on symbols (n×n, symmetric)."""
        return sp.Matrix(self.n, self.n, self._finish(list(self._raw_M), dyn=[]))

    @cached_property
    def V(self) -> sp.Matrix:
        """Coriolis and centrifugal torques (RNEA, ``Θ̈ = 0``, gravity off)."""
        return sp.Matrix(self._finish(list(self._raw_V), dyn=list(self.qd)))

    @cached_property
    def G(self) -> sp.Matrix:
        """Gravity torques (RNEA, ``Θ̇ = Θ̈ = 0``, gravity on)."""
        return sp.Matrix(self._finish(list(self._raw_G), dyn=[]))

    @cached_property
    def C(self) -> sp.Matrix:
        """Centrifugal matrix (n×n): ``C[:, j] = V(e_j)``."""
        n = self.n
        cols = [self._unit_v(j) for j in range(n)]
        return sp.Matrix(n, n, lambda i, j: cols[j][i])

    @cached_property
    def B(self) -> sp.Matrix:
        """Coriolis matrix (n × n(n−1)/2), columns ordered θ̇1θ̇2, θ̇1θ̇3, …, θ̇_{n−1}θ̇_n."""
        n = self.n
        pairs = self.pairs
        cols = []
        for j, k in pairs:
            e = [sp.Integer(0)] * n
            e[j] = e[k] = sp.Integer(1)
            both = self._rnea(e, self._zero, False, False)
            cj, ck = self._unit_v(j, raw=True), self._unit_v(k, raw=True)
            cols.append(self._finish([both[i] - cj[i] - ck[i] for i in range(n)], dyn=[]))
        return sp.Matrix(n, len(pairs), lambda i, p: cols[p][i]) if pairs else sp.zeros(n, 0)

    @property
    def pairs(self) -> list:
        return [(j, k) for j in range(self.n) for k in range(j + 1, self.n)]

    def _unit_v(self, j, raw=False):
        cache = self.__dict__.setdefault('_unit_cache', {})
        if j not in cache:
            e = [sp.Integer(0)] * self.n
            e[j] = sp.Integer(1)
            cache[j] = self._rnea(e, self._zero, False, False)
        return cache[j] if raw else self._finish(cache[j], dyn=[])

    def quantity(self, name: str) -> sp.Matrix:
        if name not in QUANTITIES:
            raise ValueError(f'quantity: expected one of {list(QUANTITIES)}, got {name!r}')
        return getattr(self, name)

    # ------------------------------------------------------------------ kinematics / Cartesian
    def jacobians(self, frame: str = 'tool', simplify: bool | None = None):
        """
        Symbolic geometric Jacobian ``J`` (6×n, linear rows first) and ``J̇`` of the tool frame.

        Components in ``frame`` ('tool' or 'base'), from the kinematics kernels.
        """
        if frame not in ('tool', 'base'):
            raise ValueError(f"frame: expected 'tool' or 'base', got {frame!r}")
        n = self.n
        frames = [[sp.Integer(0)] * 12 for _ in range(n + 1)]
        q = list(self.q)
        _kernels.forward_kinematics(self._K, self._c, self._s, q, frames)
        J = [[sp.Integer(0)] * n for _ in range(6)]
        Jd = [[sp.Integer(0)] * n for _ in range(6)]
        _kernels.jacobian(self._K, self._c, self._s, q, list(self.qd), frames, 0, J, Jd)
        J, Jd = sp.Matrix(J), sp.Matrix(Jd)
        if frame == 'tool':
            # J_T = diag(Rᵀ, Rᵀ) J_0 ;  J̇_T = diag(Rᵀ, Rᵀ) (J̇_0 − [ω_T]× J_0)
            # (as dynamics.jacobian)
            r = sp.Matrix(3, 3, frames[n][:9])
            w = J[3:, :] * sp.Matrix(self.qd)
            wx = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            jt = sp.Matrix.vstack(r.T * J[:3, :], r.T * J[3:, :])
            jdt = sp.Matrix.vstack(
                r.T * (Jd[:3, :] - wx * J[:3, :]), r.T * (Jd[3:, :] - wx * J[3:, :])
            )
            J, Jd = jt, jdt
        if self.simplified if simplify is None else simplify:
            J = J.applyfunc(lambda e: _simplify_rational(e, [], self.trig))
            Jd = Jd.applyfunc(lambda e: _simplify_rational(e, list(self.qd), self.trig))
        return J, Jd

    def cartesian(
        self, form: str = 'force', frame: str = 'tool', rows: Sequence[int] | None = None
    ):
        """
        Cartesian-space dynamics ``(M_X, V_X, G_X)`` (doc/equations.md §8).

        ``rows`` select task rows of the 6×n Jacobian so that it is square (e.g. ``(0, 1)``:
        planar x, y).
        """
        if form not in ('force', 'torque'):
            raise ValueError(f"form: expected 'force' or 'torque', got {form!r}")
        if self.n > CARTESIAN_MAX_DOF:
            raise ValueError(
                f'cartesian: the symbolic J⁻¹ is limited to dof <= {CARTESIAN_MAX_DOF} '
                f'(this model has {self.n} joints)'
            )
        J, Jd = self.jacobians(frame, simplify=False)
        if rows is not None:
            rows = list(rows)
            J, Jd = J.extract(rows, list(range(self.n))), Jd.extract(rows, list(range(self.n)))
        if J.shape[0] != J.shape[1]:
            raise ValueError(
                f'cartesian: Jacobian is {J.shape[0]}x{J.shape[1]}, not square; select rows=...'
            )
        Jinv = J.inv()
        qd = sp.Matrix(self.qd)
        mjinv = self._raw_M * Jinv
        vx = self._raw_V - mjinv * Jd * qd
        if form == 'torque':
            out = (mjinv, vx, self._raw_G)
        else:
            jit = Jinv.T
            out = (jit * mjinv, jit * vx, jit * self._raw_G)
        if self.simplified:
            out = tuple(
                m.applyfunc(lambda e: _simplify_rational(e, d, self.trig))
                for m, d in zip(out, ([], list(self.qd), []))
            )
        return out

    # ------------------------------------------------------------------ numbers
    def subs_values(self, expr):
        """``expr`` with every parameter symbol replaced by its config value."""
        return expr.xreplace({k: sp.Float(v) for k, v in self.values.items()})

    # ------------------------------------------------------------------ export
    def text(self, quantities: Sequence[str] = ('tau',), extra=None) -> str:
        """Plain text, ``c12``/``s2`` notation (``q1, qd1, qdd1`` = θ1, θ̇1, θ̈1)."""
        return to_text(self, quantities, extra)

    def latex(self, quantities: Sequence[str] = ('tau',), extra=None) -> str:
        r"""
        Return LaTeX (``align*``) of the closed form.

        ``c_{12}`` notation, ``θ, \dot θ, \ddot θ`` (``d`` for prismatic).
        """
        return to_latex(self, quantities, extra)

    def python_source(self, quantities: Sequence[str] = QUANTITIES) -> str:
        """Return a standalone Python module evaluating the closed form (see the module doc)."""
        return _python_source(self, quantities)

    def compile(  # noqa: A003 (public API name: compile the generated source)
        self, quantities: Sequence[str] = QUANTITIES
    ) -> types.SimpleNamespace:
        """Execute :meth:`python_source`; returns a namespace with the generated functions."""
        src = self.python_source(quantities)
        ns: dict = {}
        exec(compile(src, f'<closed form of {self.model.name}>', 'exec'), ns)
        return types.SimpleNamespace(**{k: v for k, v in ns.items() if not k.startswith('__')})


def closed_form(
    model: RobotModel, parameters: str = 'symbols', simplify: bool | None = None, **kw
) -> ClosedForm:
    """
    Return the :class:`ClosedForm` of ``model``.

    ``parameters``: 'symbols' or 'numeric'; ``simplify`` defaults to
    ``dof <= SIMPLIFY_MAX_DOF``.
    """
    return ClosedForm(model, parameters, simplify, **kw)


# ---------------------------------------------------------------------------- printing
def _angle_indices(arg, cf: ClosedForm):
    """``q1 + q2`` → "12" (sum of distinct joint angles with coefficient 1), else None."""
    terms = sp.Add.make_args(arg)
    idx = []
    for t in terms:
        if t in cf.q:
            idx.append(cf.q.index(t) + 1)
        else:
            return None
    idx.sort()
    if len(set(idx)) != len(idx):
        return None
    return ('' if max(idx) < 10 else ',').join(str(i) for i in idx)


class _TextPrinter(StrPrinter):

    def __init__(self, cf, settings=None):
        super().__init__(settings or {})
        self.cf = cf

    def _trig(self, letter, expr):
        ix = _angle_indices(expr.args[0], self.cf)
        if ix is None:
            return StrPrinter._print_Function(self, expr)
        return f'{letter}{ix}'

    def _print_cos(self, expr):
        return self._trig('c', expr)

    def _print_sin(self, expr):
        return self._trig('s', expr)


class _LatexPrinter(LatexPrinter):

    def __init__(self, cf, settings=None):
        names = {}
        for i in range(cf.n):
            base = 'd' if cf.prismatic[i] else r'\theta'
            names[cf.q[i]] = f'{base}_{{{i + 1}}}'
            names[cf.qd[i]] = rf'\dot{{{base}}}_{{{i + 1}}}'
            names[cf.qdd[i]] = rf'\ddot{{{base}}}_{{{i + 1}}}'
        super().__init__(dict(settings or {}, symbol_names=names))
        self.cf = cf

    def _trig(self, letter, expr, exp=None):
        ix = _angle_indices(expr.args[0], self.cf)
        if ix is None:
            fn = LatexPrinter._print_Function
            return fn(self, expr, exp) if exp is not None else fn(self, expr)
        s = f'{letter}_{{{ix}}}'
        return f'{s}^{{{exp}}}' if exp is not None else s

    def _print_cos(self, expr, exp=None):
        return self._trig('c', expr, exp)

    def _print_sin(self, expr, exp=None):
        return self._trig('s', expr, exp)


_LABELS = {'tau': 'tau', 'M': 'M', 'V': 'V', 'G': 'G', 'B': 'B', 'C': 'C', 'F': 'F'}
_LATEX_LABELS = {'tau': r'\tau', 'M': 'M', 'V': 'V', 'G': 'G', 'B': 'B', 'C': 'C', 'F': 'F'}


def _blocks(cf: ClosedForm, quantities, extra):
    """(text label, latex label, [(index, expr)]) per quantity, then the ``extra`` matrices."""
    out = []
    items = [(_LABELS[q], _LATEX_LABELS[q], cf.quantity(q)) for q in quantities] + list(
        extra or []
    )
    for lab, llab, m in items:
        ent = []
        vector = lab in ('tau', 'V', 'G', 'F', 'V_X', 'G_X')
        for i in range(m.rows):
            for j in range(m.cols):
                ent.append((f'{i + 1}' if vector else f'{i + 1},{j + 1}', m[i, j]))
        if ent:
            out.append((lab, llab, ent))
    return out


def _header(cf: ClosedForm) -> list[str]:
    lines = [
        f"closed form of {cf.model.name} ({cf.n} joints: {', '.join(cf.joint_names)})",
        'notation: q_i = joint i position, qd_i, qdd_i its velocity, acceleration; '
        'c1 = cos(q1), s12 = sin(q1 + q2)',
    ]
    if cf.values:
        lines.append('parameters: ' + ', '.join(f'{k} = {v:g}' for k, v in cf.values.items()))
    if not cf.simplified:
        lines.append(
            f'(not simplified: dof > {SIMPLIFY_MAX_DOF} or simplify=False; '
            'common subexpressions x0, x1, ... shown)'
        )
    return lines


def _rows(cf: ClosedForm, quantities, extra):
    """
    Yield per block ``(label, latex_label, substitutions, [(index, expr)])``.

    The entries as they are when simplified, else through ``sympy.cse`` (common
    subexpressions x0, x1, ... first).
    """
    for lab, llab, ent in _blocks(cf, quantities, extra):
        if cf.simplified:
            yield lab, llab, [], ent
        else:
            subs, red = sp.cse([e for _, e in ent])
            yield lab, llab, subs, [(idx, e) for (idx, _), e in zip(ent, red)]


def to_text(cf: ClosedForm, quantities: Sequence[str] = ('tau',), extra=None) -> str:
    """
    Plain text of ``quantities`` (names of :data:`QUANTITIES`) and ``extra`` matrices.

    ``extra``: ``(label, latex_label, Matrix)`` triples, e.g. the Cartesian ``M_X``.
    """
    pr = _TextPrinter(cf)
    lines = _header(cf)
    for lab, _, subs, ent in _rows(cf, quantities, extra):
        lines.append('')
        lines += [f'  {s} = {pr.doprint(e)}' for s, e in subs]
        lines += [f'{lab}[{idx}] = {pr.doprint(e)}' for idx, e in ent]
    return '\n'.join(lines) + '\n'


def to_latex(cf: ClosedForm, quantities: Sequence[str] = ('tau',), extra=None) -> str:
    """Return LaTeX ``align*`` of ``quantities`` and ``extra`` matrices (see :func:`to_text`)."""
    pr = _LatexPrinter(cf)
    rows = []
    for _, llab, subs, ent in _rows(cf, quantities, extra):
        rows += [f'{pr.doprint(s)} &= {pr.doprint(e)}' for s, e in subs]
        rows += [f'{llab}_{{{idx}}} &= {pr.doprint(e)}' for idx, e in ent]
    return '\\begin{align*}\n' + ' \\\\\n'.join(rows) + '\n\\end{align*}\n'


# ---------------------------------------------------------------------------- code generation
class _CodePrinter(PythonCodePrinter):

    def _print_Symbol(self, expr):
        return expr.name


_SIGNATURES = {
    'tau': ('tau', 'q, qd, qdd', 'joint torques tau = M qdd + V + G + F (+ contact), list of n'),
    'M': ('mass_matrix', 'q', 'mass matrix M(q), n x n nested list'),
    'V': ('velocity', 'q, qd', 'Coriolis + centrifugal torques V(q, qd), list of n'),
    'G': ('gravity', 'q', 'gravity torques G(q), list of n'),
    'B': ('coriolis', 'q', 'Coriolis matrix B(q), n x n(n-1)/2 nested list'),
    'C': ('centrifugal', 'q', 'centrifugal matrix C(q), n x n nested list'),
    'F': ('friction', 'qd', 'friction torques F(qd) = fc sgn(qd) + fv qd, list of n'),
}


def _python_source(cf: ClosedForm, quantities: Sequence[str]) -> str:
    pr = _CodePrinter({'fully_qualified_modules': True, 'standard': 'python3'})
    n = cf.n
    params = list(cf.values)
    kw = ''.join(f', {p.name}={float(cf.values[p])!r}' for p in params)
    lines = [
        f'"""Closed-form dynamics of {cf.model.name}, generated by newton_euler_ros.symbolic '
        f'(sympy {sp.__version__}).',
        '',
        f'Joint order: {list(cf.joint_names)}. Units: SI (rad, m, N·m, N).',
        'Keyword arguments are the model parameters; defaults are the config values.',
        f'Simplified: {cf.simplified}.',
        '"""',
        'import math',
        '',
    ]
    for name in quantities:
        fname, args, doc = _SIGNATURES[name]
        m = cf.quantity(name)
        exprs = list(m)
        subs, red = sp.cse(exprs, symbols=sp.numbered_symbols('_x'))
        used = set()
        for e in list(red) + [e for _, e in subs]:
            used |= e.free_symbols
        lines.append(f'def {fname}({args}{kw}):')
        lines.append(f'    """{doc}."""')
        for vec in args.split(', '):
            syms = {'q': cf.q, 'qd': cf.qd, 'qdd': cf.qdd}[vec]
            lines.append(f"    {', '.join(s.name for s in syms)}{',' if n == 1 else ''} = {vec}")
        for i in range(n):
            if cf.prismatic[i]:
                continue
            if cf._c[i] in used:
                lines.append(f'    c{i + 1} = math.cos(q{i + 1})')
            if cf._s[i] in used:
                lines.append(f'    s{i + 1} = math.sin(q{i + 1})')
        for s, e in subs:
            lines.append(f'    {s.name} = {pr.doprint(e)}')
        vals = [pr.doprint(e) for e in red]
        if name in ('tau', 'V', 'G', 'F'):
            lines.append(f"    return [{', '.join(vals)}]")
        else:
            rows = [', '.join(vals[i * m.cols:(i + 1) * m.cols]) for i in range(m.rows)]
            lines.append('    return [' + ', '.join(f'[{r}]' for r in rows) + ']')
        lines.append('')
        lines.append('')
    return '\n'.join(lines).rstrip() + '\n'


def numeric_values(cf: ClosedForm) -> dict:
    """Parameter name → value (keyword arguments of the generated functions)."""
    return {k.name: float(v) for k, v in cf.values.items()}
