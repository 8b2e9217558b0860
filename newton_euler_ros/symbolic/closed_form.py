"""
:class:`ClosedForm`: the kernels of :mod:`newton_euler_ros._kernels` called on sympy symbols.

See :mod:`newton_euler_ros.symbolic` for what each quantity is and the size cap.
"""

from __future__ import annotations

from functools import cached_property
import types
from typing import Sequence

import sympy as sp

from .inputs import symbolic_inputs
from .simplify import simplify_polynomial
from .simplify import simplify_rational
from .. import _kernels
from ..model import RobotModel

#: entries are trig-simplified only up to this many joints (see the module docstring)
SIMPLIFY_MAX_DOF = 3
#: the Cartesian closed form (symbolic J⁻¹) is limited to this many joints
CARTESIAN_MAX_DOF = 3

#: the joint-space quantities, by attribute name (:meth:`ClosedForm.quantity`)
QUANTITIES = ('tau', 'M', 'V', 'G', 'B', 'C', 'F')


class ClosedForm:
    """
    Closed-form dynamics of one model (quantities computed lazily, then cached).

    ``q, qd, qdd``: the joint symbols (``q1..qn``, ``qd1..``, ``qdd1..``). Expressions use the
    symbols ``c1, s1, ...`` (:attr:`cos_symbols`, :attr:`sin_symbols`; 1 and 0 for a
    prismatic joint) for ``cos q_i, sin q_i`` when unsimplified, and ``sympy.cos``/``sin``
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
        self.cos_symbols = [
            sp.Integer(1) if self.prismatic[i] else sp.Symbol(f'c{i + 1}', real=True)
            for i in range(n)
        ]
        self.sin_symbols = [
            sp.Integer(0) if self.prismatic[i] else sp.Symbol(f's{i + 1}', real=True)
            for i in range(n)
        ]
        self.trig = {}
        for i in range(n):
            if not self.prismatic[i]:
                self.trig[self.cos_symbols[i]] = sp.cos(self.q[i])
                self.trig[self.sin_symbols[i]] = sp.sin(self.q[i])
        self._K, self._g, self._contact, self._fv, self._fc, self.values = symbolic_inputs(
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
        cos, sin = self.cos_symbols, self.sin_symbols
        _kernels.rnea(self._K, cos, sin, list(self.q), list(qd), list(qdd), ext, tau)
        return tau

    def _finish(self, entries, dyn=None):
        if not self.simplified:
            return [sp.sympify(e) for e in entries]
        dyn = list(self.qd) + list(self.qdd) if dyn is None else dyn
        return [simplify_polynomial(e, dyn, self.trig) for e in entries]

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
        _kernels.crba(self._K, self.cos_symbols, self.sin_symbols, list(self.q), m)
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
        cos, sin = self.cos_symbols, self.sin_symbols
        _kernels.forward_kinematics(self._K, cos, sin, q, frames)
        J = [[sp.Integer(0)] * n for _ in range(6)]
        Jd = [[sp.Integer(0)] * n for _ in range(6)]
        _kernels.jacobian(self._K, cos, sin, q, list(self.qd), frames, 0, J, Jd)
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
            J = J.applyfunc(lambda e: simplify_rational(e, [], self.trig))
            Jd = Jd.applyfunc(lambda e: simplify_rational(e, list(self.qd), self.trig))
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
                m.applyfunc(lambda e: simplify_rational(e, d, self.trig))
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
        from .export import to_text  # export builds on this module

        return to_text(self, quantities, extra)

    def latex(self, quantities: Sequence[str] = ('tau',), extra=None) -> str:
        r"""
        Return LaTeX (``align*``) of the closed form.

        ``c_{12}`` notation, ``θ, \dot θ, \ddot θ`` (``d`` for prismatic).
        """
        from .export import to_latex

        return to_latex(self, quantities, extra)

    def python_source(self, quantities: Sequence[str] = QUANTITIES) -> str:
        """Return a standalone Python module evaluating the closed form (see the module doc)."""
        from .export import python_source

        return python_source(self, quantities)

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
