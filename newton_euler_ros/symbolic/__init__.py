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

try:
    import sympy  # noqa: F401
except ImportError as exc:  # optional extra
    raise ImportError(
        "newton_euler_ros.symbolic needs the optional extra 'symbolic' (sympy): "
        "pip install 'newton_euler_ros[symbolic]' (or apt install python3-sympy)"
    ) from exc

from .closed_form import CARTESIAN_MAX_DOF
from .closed_form import closed_form
from .closed_form import ClosedForm
from .closed_form import QUANTITIES  # noqa: F401 (re-exported: the CLI's choices)
from .closed_form import SIMPLIFY_MAX_DOF
from .export import numeric_values  # noqa: F401 (re-exported)
from .export import to_latex
from .export import to_text

__all__ = [
    'SIMPLIFY_MAX_DOF',
    'CARTESIAN_MAX_DOF',
    'ClosedForm',
    'closed_form',
    'to_text',
    'to_latex',
]
