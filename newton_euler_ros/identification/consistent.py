"""
Physically consistent identification: a semidefinite least-squares problem (cvxpy + Clarabel).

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

from dataclasses import dataclass

import numpy as np

from ._optional import optional
from .base import BaseParameters
from .least_squares import check_finite
from .least_squares import joint_weights
from .least_squares import ols
from .least_squares import solve_spd
from .least_squares import weighted_sums
from .least_squares import whitened
from .normal import NormalEquations
from .regressor import armature_columns
from .regressor import coulomb_columns
from .regressor import link_columns
from .regressor import LINK_PARAMETERS
from .regressor import parameter_vector
from .regressor import viscous_columns
from .. import _kernels
from ..model import RobotModel

__all__ = [
    'consistent_fit',
    'consistent_parameters',
    'ConsistentFit',
    'is_consistent',
    'projected',
    'PROJECTION_COST',
    'PSD_MARGIN',
    'pseudo_inertia',
]

#: J_i ⪰ PSD_MARGIN · 1 (kg, kg·m, kg·m²): a strictly feasible link, so that the solver's
#: 1e-8 feasibility tolerance cannot turn into a slightly indefinite inertia of the model
PSD_MARGIN = 1e-7

#: the largest mean square change of a joint's prediction, over the joint's residual variance
#: σ_j² (the WLS weight), at which the least-squares estimate moved onto the constraints
#: (:func:`projected`) is taken as the consistent estimate: 3 % of the noise in RMS, far below
#: what the data can tell apart
PROJECTION_COST = 1e-3

#: noise-free data: σ_j² below this times the joint's mean square target counts as this, since
#: PSD_MARGIN itself moves the prediction of a point-mass link (J of rank 1, on the boundary)
#: by about 1e-7 of its RMS (planar_rr: a cost of 2e-3 at 1e-12); accepted changes stay below
#: 3e-7 of the RMS
MARGIN_RESOLUTION = 1e-10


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


def pseudo_inertia(link: np.ndarray) -> np.ndarray:
    """``J`` (4×4 array) of one link's 10 entries (order P_M..P_IZZ)."""
    m = link[_kernels.P_M]
    h = link[[_kernels.P_MCX, _kernels.P_MCY, _kernels.P_MCZ]]
    inertia = np.array(
        [
            [link[_kernels.P_IXX], link[_kernels.P_IXY], link[_kernels.P_IXZ]],
            [link[_kernels.P_IXY], link[_kernels.P_IYY], link[_kernels.P_IYZ]],
            [link[_kernels.P_IXZ], link[_kernels.P_IYZ], link[_kernels.P_IZZ]],
        ]
    )
    j = np.empty((4, 4))
    j[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    j[:3, 3] = j[3, :3] = h
    j[3, 3] = m
    return j


def is_consistent(pi: np.ndarray, n: int) -> bool:
    """Whether ``π`` meets the constraints of the fit: ``J_i ⪰ PSD_MARGIN``, friction ≥ 0."""
    if not np.isfinite(pi).all():
        return False
    for i in range(n):
        if np.linalg.eigvalsh(pseudo_inertia(pi[link_columns(n, i)]))[0] < PSD_MARGIN:
            return False
    signs = np.concatenate([armature_columns(n), viscous_columns(n), coulomb_columns(n)])
    return bool(np.all(pi[signs] >= 0.0))


def projected(pi: np.ndarray, n: int) -> np.ndarray:
    """
    Return ``π`` moved onto the constraints, entry by entry.

    Each link's ``J`` with its eigenvalues raised to ``PSD_MARGIN`` (×1.01, above rounding),
    armature and friction clipped at 0: the nearest consistent ``π`` of a nearly consistent
    one (a least-squares armature of -1e-12 where the robot has none).
    """
    out = np.array(pi, dtype=float)
    for i in range(n):
        cols = link_columns(n, i)
        values, vectors = np.linalg.eigh(pseudo_inertia(out[cols]))
        if values[0] >= PSD_MARGIN:
            continue
        j = (vectors * np.maximum(values, 1.01 * PSD_MARGIN)) @ vectors.T
        sigma = j[:3, :3]
        inertia = np.trace(sigma) * np.eye(3) - sigma  # Σ = ½ tr(I) 1 − I, inverted
        link = out[cols]
        link[_kernels.P_M] = j[3, 3]
        link[[_kernels.P_MCX, _kernels.P_MCY, _kernels.P_MCZ]] = j[:3, 3]
        link[[_kernels.P_IXX, _kernels.P_IYY, _kernels.P_IZZ]] = np.diag(inertia)
        link[[_kernels.P_IXY, _kernels.P_IXZ, _kernels.P_IYZ]] = inertia[[0, 0, 1], [1, 2, 2]]
        out[cols] = link
    signs = np.concatenate([armature_columns(n), viscous_columns(n), coulomb_columns(n)])
    out[signs] = np.maximum(out[signs], 0.0)
    return out


@dataclass(frozen=True)
class ConsistentFit:
    """A physically consistent ``π`` and how it was found (``route``, readable)."""

    pi: np.ndarray
    route: str


def consistent_fit(
    model: RobotModel,
    normal: NormalEquations,
    base: BaseParameters,
    *,
    prior_weight: float = 0.0,
) -> ConsistentFit:
    """
    Estimate a physically consistent ``π``, and say how.

    The full ``π`` (prior values on ``base.fixed``) minimising the WLS residual subject to
    ``J_i ⪰ PSD_MARGIN`` per link and armature, viscous, Coulomb ≥ 0 (see the module
    docstring). Without a prior pull, the WLS estimate itself when it meets the constraints
    (noise-free data of a physical robot: the least-squares residual, exactly); otherwise the
    semidefinite program.
    """
    if not (prior_weight >= 0.0 and np.isfinite(prior_weight)):
        raise ValueError(f'prior_weight: expected a finite value >= 0, got {prior_weight}')
    check_finite(normal)
    weights = joint_weights(normal, ols(normal)[0])
    a, b = weighted_sums(normal, weights)
    # the data term per weighted residual (about 1 at the noise level): whitening the scaled
    # sums, not scaling the whitened ones, keeps the solver's data near 1
    scale = float(weights @ normal.weight_sum)
    r, z = whitened(a / scale, b / scale)
    if prior_weight == 0.0:
        beta = solve_spd(a, b)[0]
        pi = projected(base.parameters_from(beta, model), model.dof)
        step = base.matrix @ pi - beta
        # per joint: the mean square change of the prediction over the joint's σ² (it bounds
        # the change of the joint's RMS residual), so that no joint is traded for another
        mean_sq = normal.target_sq / np.maximum(normal.weight_sum, 1.0)
        allowed = np.maximum(1.0 / weights, MARGIN_RESOLUTION * mean_sq)
        cost = np.einsum('r,jrs,s->j', step, normal.gram, step) / allowed
        cost = cost / np.maximum(normal.weight_sum, 1.0)
        if np.all(cost <= PROJECTION_COST) and is_consistent(pi, model.dof):
            return ConsistentFit(pi, 'the weighted least-squares estimate, physical as it is')
    pi = _semidefinite_fit(model, base, r, z, prior_weight)
    return ConsistentFit(pi, 'semidefinite program (the least-squares estimate is not physical)')


def consistent_parameters(
    model: RobotModel,
    normal: NormalEquations,
    base: BaseParameters,
    *,
    prior_weight: float = 0.0,
) -> np.ndarray:
    """
    Estimate a physically consistent ``π``.

    The full ``π`` (prior values on ``base.fixed``) minimising the WLS residual subject to
    ``J_i ⪰ 0`` per link and armature, viscous, Coulomb ≥ 0 (see the module docstring and
    :func:`consistent_fit`).
    """
    return consistent_fit(model, normal, base, prior_weight=prior_weight).pi


def _semidefinite_fit(model, base, r, z, prior_weight: float) -> np.ndarray:
    """``π`` minimising ``|R P π − z|² + prior_weight |π − π_prior|²`` under the constraints."""
    cp = optional('cvxpy')
    if not (np.isfinite(r).all() and np.isfinite(z).all()):
        raise ValueError('consistent identification: the weighted sums are not finite')
    n = model.dof
    prior = parameter_vector(model)
    cols = base.columns
    p_cols = base.matrix[:, cols]
    x = cp.Variable(cols.size)
    objective = cp.sum_squares(r @ p_cols @ x - z)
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
