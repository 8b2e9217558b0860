"""
Least squares on the normal equations: the solves that OLS, WLS and the consistent fit share.

Everything here works on a (summed) :class:`~.normal.NormalEquations`, never on the samples:

* :func:`solve_spd`: ``A x = b`` and ``A⁻¹`` for the symmetric positive definite ``A`` of the
  base parameters, Jacobi-scaled (the parameters span kg to kg·m²);
* :func:`ols`, :func:`wls`: the estimates and their standard errors;
* :func:`joint_weights`: the WLS weights ``1/σ_j²``, ``σ_j`` a joint's residual RMS, floored
  where double precision cannot resolve the residual (noise-free data);
* :func:`whitened`: ``(R, z)`` with ``|R β − z|² = βᵀ A β − 2 bᵀ β + const`` (the data term of
  the consistent fit, a second-order cone the solver takes as it is).
"""

from __future__ import annotations

import numpy as np

from .normal import NormalEquations

__all__ = [
    'check_finite',
    'joint_weights',
    'ols',
    'RESOLUTION',
    'solve_spd',
    'weighted_sums',
    'whitened',
    'wls',
]

#: smallest residual variance, relative to the mean square target of the joint, that the
#: per-joint sums resolve: ``residual_sq = Σ τ² − 2 bᵀβ + βᵀAβ`` cancels to about 1e-16 of
#: ``Σ τ²`` in double precision, so a smaller variance is rounding, not a measurement
RESOLUTION = 1e-16


def check_finite(ne: NormalEquations) -> None:
    """Raise ``ValueError`` when a sum overflowed (a value too large to square)."""
    for name in ('gram', 'moment', 'target_sq'):
        if not np.isfinite(getattr(ne, name)).all():
            raise ValueError(
                f'the normal equations are not finite ({name}): an effort, position, velocity '
                'or acceleration of the data is too large to square (|x| > 1e154)'
            )


def solve_spd(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Solve ``A x = b`` and invert ``A``.

    ``(x, A⁻¹)`` for symmetric positive definite ``A``, with Jacobi scaling (the base
    parameters span kg to kg·m², scaling keeps the Cholesky factor well conditioned).
    """
    chol, d = _scaled_cholesky(a)
    inv = np.linalg.inv(chol)
    scaled_inv = inv.T @ inv
    return (scaled_inv @ (b / d)) / d, scaled_inv / np.outer(d, d)


def _scaled_cholesky(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(L, d)`` with ``A = D L Lᵀ D``, ``D = diag(d)``; ``ValueError`` when singular."""
    d = np.sqrt(np.maximum(np.diag(a), 1e-300))
    try:
        return np.linalg.cholesky(a / np.outer(d, d)), d
    except np.linalg.LinAlgError:
        raise ValueError(
            'the samples do not excite every base parameter (Y_bᵀ Y_b is singular): '
            'record a richer motion, e.g. identification.excitation_trajectory(...)'
        ) from None


def ols(ne: NormalEquations) -> tuple[np.ndarray, np.ndarray]:
    """``(β̂, std)``: ordinary least squares and its standard errors."""
    beta, a_inv = solve_spd(ne.total_gram, ne.total_moment)
    dof = max(float(ne.weight_sum.sum()) - beta.size, 1.0)
    sigma2 = float(ne.residual_sq(beta).sum()) / dof
    return beta, np.sqrt(np.maximum(np.diag(a_inv) * sigma2, 0.0))


def wls(ne: NormalEquations) -> tuple[np.ndarray, np.ndarray]:
    """``(β̂, std)``: each joint weighted by ``1/σ_j²`` of its OLS residual."""
    beta, _ = ols(ne)
    a, b = weighted_sums(ne, joint_weights(ne, beta))
    beta, a_inv = solve_spd(a, b)
    return beta, np.sqrt(np.maximum(np.diag(a_inv), 0.0))


def joint_weights(ne: NormalEquations, beta: np.ndarray) -> np.ndarray:
    """
    Return the WLS weights ``1/σ_j²``.

    ``σ_j²``: the per-joint residual variance of ``beta``, floored at :data:`RESOLUTION` times
    the joint's mean square target (noise-free data: finite weights in proportion to each
    joint's scale, never ``1/0``).
    """
    r_per_joint = beta.size / ne.gram.shape[0]
    var = ne.residual_sq(beta) / np.maximum(ne.weight_sum - r_per_joint, 1.0)
    mean_sq = ne.target_sq / np.maximum(ne.weight_sum, 1.0)
    floor = np.maximum(RESOLUTION * mean_sq, 1e-12 * max(float(var.max()), 0.0))
    return 1.0 / np.maximum(var, np.maximum(floor, 1e-280))


def weighted_sums(ne: NormalEquations, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(A, b) = (Σ_j w_j gram_j, Σ_j w_j moment_j)``."""
    a = np.einsum('j,jrs->rs', weights, ne.gram)
    b = np.einsum('j,jr->r', weights, ne.moment)
    return a, b


def whitened(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R, z)`` with ``Rᵀ R = A`` and ``Rᵀ z = b``: ``|R β − z|²`` is 0 at ``A⁻¹ b``."""
    chol, d = _scaled_cholesky(a)
    return chol.T * d, np.linalg.solve(chol, b / d)
