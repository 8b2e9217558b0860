"""
Estimating the base parameters from the normal equations: OLS, WLS, physically consistent.

* ``ols``: ``β̂ = (Y_bᵀ Y_b)⁻¹ Y_bᵀ τ``; standard errors from the residual variance.
* ``wls``: each joint weighted by ``1/σ_j²``, ``σ_j`` its OLS residual RMS (one extra solve
  from the same per-joint sums, no second pass over the data).
* ``consistent``: :mod:`newton_euler_ros.identification.consistent` (semidefinite program);
  its ``std`` are the WLS standard errors (the unconstrained approximation: exact while no
  constraint is active).

``ols``/``wls`` give a model that reproduces ``β̂`` with the prior's values of the dependent
entries (:meth:`BaseParameters.parameters_from`); when no physical model has those values
(e.g. a negative mass), ``.model`` is ``None`` and ``.model_error`` says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import base_parameters
from .base import BaseParameters
from .consistent import consistent_fit
from .least_squares import check_finite
from .least_squares import joint_weights
from .least_squares import ols
from .least_squares import wls
from .normal import as_samples
from .normal import normal_equations
from .normal import NormalEquations
from .regressor import model_from_parameter_vector
from ..model import ModelError
from ..model import RobotModel

__all__ = [
    'IdentificationResult',
    'identify',
    'identify_from_normal_equations',
    'joint_weights',
    'METHODS',
]

METHODS = ('ols', 'wls', 'consistent')


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """
    What :func:`identify` found.

    ``model``: the identified :class:`RobotModel` (``None`` with ``model_error`` when ``β̂``
    has no physical model); ``base``: ``β̂``; ``std``: standard errors of ``β̂``; ``rms``,
    ``nrmse``: per joint on the fitted samples; ``condition_number``: ``cond(Y_b)``;
    ``samples``: number of samples used; ``pi``: the full parameter vector of ``model``;
    ``route``: ``consistent`` only, how the estimate was found (the least-squares estimate
    when it is physical, else the semidefinite program).
    """

    model: RobotModel | None
    base: np.ndarray
    std: np.ndarray
    rms: np.ndarray
    nrmse: np.ndarray
    condition_number: float
    samples: int
    method: str
    base_parameters: BaseParameters
    pi: np.ndarray
    model_error: str | None = None
    route: str | None = None

    @property
    def names(self) -> tuple:
        """Readable name of each base parameter."""
        return self.base_parameters.names


def identify_from_normal_equations(
    model: RobotModel,
    normal: NormalEquations,
    base: BaseParameters,
    *,
    method: str = 'ols',
    prior_weight: float = 0.0,
) -> IdentificationResult:
    """
    Estimate ``β`` from normal equations.

    Estimate ``β`` from a (summed) :class:`NormalEquations` of ``base``; ``model`` is the
    prior (values of the dependent and fixed entries, and the pull of ``prior_weight``).
    """
    if method not in METHODS:
        raise ValueError(f'method: expected one of {METHODS}, got {method!r}')
    if normal.names != base.names:
        raise ValueError('normal equations were reduced for other base parameters')
    if normal.count == 0:
        raise ValueError('no samples')
    check_finite(normal)
    error = route = None
    if method == 'consistent':
        fit = consistent_fit(model, normal, base, prior_weight=prior_weight)
        pi, route = fit.pi, fit.route
        beta = base.matrix @ pi
        _, std = wls(normal)
    else:
        beta, std = (ols if method == 'ols' else wls)(normal)
        pi = base.parameters_from(beta, model)
    try:
        identified = model_from_parameter_vector(model, pi)
    except ModelError as exc:
        identified, error = None, str(exc)
    return IdentificationResult(
        model=identified,
        base=beta,
        std=std,
        rms=normal.rms(beta),
        nrmse=normal.nrmse(beta),
        condition_number=normal.condition_number(),
        samples=normal.count,
        method=method,
        base_parameters=base,
        pi=pi,
        model_error=error,
        route=route,
    )


def identify(
    model: RobotModel,
    samples,
    *,
    method: str = 'ols',
    friction: bool = True,
    armature: bool = True,
    prior_weight: float = 0.0,
    weights=None,
) -> IdentificationResult:
    """
    Identify ``model``'s parameters from ``samples`` (t, q, qd, qdd, effort).

    ``friction``/``armature`` False: those entries keep the prior's values (not identified).
    ``method``: ``ols``, ``wls`` or ``consistent`` (see the module docstring); ``prior_weight``
    (``consistent`` only) pulls the parameters towards the prior's.
    """
    base = base_parameters(model, friction=friction, armature=armature)
    normal = normal_equations(model, as_samples(samples), base, weights)
    return identify_from_normal_equations(
        model, normal, base, method=method, prior_weight=prior_weight
    )
