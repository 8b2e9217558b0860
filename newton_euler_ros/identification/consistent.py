"""Physically consistent identification: a semidefinite least-squares problem (cvxpy + Clarabel).

Unknowns: the identified entries of ``π`` (all of them, not only the base parameters), so that
the constraints can be stated per link. For link i with mass ``m``, first moment ``h = m·c``
and inertia ``I`` about the origin of {i}, the pseudo-inertia (Wensing, Kim & Slotine 2017)

    J_i = [[½ tr(I) 1 − I, h], [hᵀ, m]]

is the second-moment matrix ``∫ [x; 1][x; 1]ᵀ dρ`` of a mass density, and ``J_i ⪰ 0`` holds
exactly when some non-negative density has these parameters (mass ≥ 0, inertia about the
centre of mass positive semi-definite, triangle inequalities). Armature, viscous and Coulomb
coefficients are constrained to be ≥ 0. The objective is the WLS residual of the base
parameters ``β = P π`` computed from the normal equations, divided by the number of weighted
residuals (≈ 1 at the noise level), plus ``prior_weight · |π − π_prior|²`` (SI units of the
entries), which keeps the directions the data cannot see at the prior's values.
"""

from __future__ import annotations

import numpy as np

from .base import BaseParameters
from .normal import NormalEquations
from .regressor import armature_columns
from .regressor import coulomb_columns
from .regressor import LINK_PARAMETERS
from .regressor import parameter_vector
from .regressor import viscous_columns
from .. import _kernels
from ..model import RobotModel

__all__ = ['consistent_parameters', 'PSD_MARGIN']

#: J_i ⪰ PSD_MARGIN · 1 (kg, kg·m, kg·m²): a strictly feasible link, so that the solver's
#: 1e-8 feasibility tolerance cannot turn into a slightly indefinite inertia of the model
PSD_MARGIN = 1e-7


def _pseudo_inertia(cp, x_link):
    """``J`` (4×4 affine expression) of one link's 10 entries (order P_M..P_IZZ)."""
    m = x_link[_kernels.P_M]
    hx, hy, hz = (x_link[_kernels.P_MCX], x_link[_kernels.P_MCY], x_link[_kernels.P_MCZ])
    ixx, iyy, izz = (x_link[_kernels.P_IXX], x_link[_kernels.P_IYY], x_link[_kernels.P_IZZ])
    ixy, ixz, iyz = (x_link[_kernels.P_IXY], x_link[_kernels.P_IXZ], x_link[_kernels.P_IYZ])
    half = 0.5 * (ixx + iyy + izz)
    return cp.bmat(
        [
            [half - ixx, -ixy, -ixz, hx],
            [-ixy, half - iyy, -iyz, hy],
            [-ixz, -iyz, half - izz, hz],
            [hx, hy, hz, m],
        ]
    )


def _data_term(normal: NormalEquations, beta_ols: np.ndarray):
    """``(R, z, scale)`` with the WLS residual ``= |R β − z|² + const`` over ``scale``."""
    from .solve import joint_weights

    w = joint_weights(normal, beta_ols)
    a = np.einsum('j,jrs->rs', w, normal.gram)
    b = np.einsum('j,jr->r', w, normal.moment)
    d = np.sqrt(np.maximum(np.diag(a), 1e-300))
    chol = np.linalg.cholesky(a / np.outer(d, d))  # a = D L Lᵀ D
    r = chol.T * d  # R = Lᵀ D, Rᵀ R = a
    z = np.linalg.solve(chol, b / d)  # R⁻ᵀ b
    return r, z, float(w @ normal.weight_sum)


def consistent_parameters(
    model: RobotModel,
    normal: NormalEquations,
    base: BaseParameters,
    *,
    prior_weight: float = 0.0,
) -> np.ndarray:
    """The full ``π`` (prior values on ``base.fixed``) minimising the WLS residual subject to
    ``J_i ⪰ 0`` per link and armature, viscous, Coulomb ≥ 0 (see the module docstring)."""
    try:
        import cvxpy as cp
    except ImportError as exc:
        raise ImportError(
            "method='consistent' needs the optional extra 'identification' "
            "(pip install 'newton_euler_ros[identification]': cvxpy, clarabel, scipy)"
        ) from exc
    if prior_weight < 0.0 or not np.isfinite(prior_weight):
        raise ValueError(f'prior_weight: expected a finite value >= 0, got {prior_weight}')
    from .solve import _ols

    n = model.dof
    prior = parameter_vector(model)
    cols = base.columns
    p_cols = base.matrix[:, cols]
    r, z, scale = _data_term(normal, _ols(normal)[0])
    x = cp.Variable(cols.size)
    objective = cp.sum_squares(r @ p_cols @ x - z) / scale
    if prior_weight > 0.0:
        objective = objective + prior_weight * cp.sum_squares(x - prior[cols])
    position = {int(c): k for k, c in enumerate(cols)}
    constraints = []
    for i in range(n):
        link = [x[position[LINK_PARAMETERS * i + p]] for p in range(LINK_PARAMETERS)]
        constraints.append(_pseudo_inertia(cp, link) >> PSD_MARGIN * np.eye(4))
    for group in (armature_columns(n), viscous_columns(n), coulomb_columns(n)):
        idx = [position[int(c)] for c in group if int(c) in position]
        if idx:
            constraints.append(x[idx] >= 0.0)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    problem.solve(solver=cp.CLARABEL)
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or x.value is None:
        raise ValueError(f'consistent identification: the solver ended {problem.status!r}')
    pi = prior.copy()
    pi[cols] = x.value
    return pi
