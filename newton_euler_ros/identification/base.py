"""
Base parameters: the identifiable combinations ``β = π_I + K π_D`` of ``π``.

Found numerically (Gautier & Khalil): the regressor stacked over random states has rank ``r``
(QR with column pivoting of the column-scaled stack); the independent columns are chosen in
the order of ``π`` (a column is independent when it is not in the span of the earlier ones), so
that a regrouped parameter is named after the first link it belongs to (e.g. link 1's ``Izz``
absorbs link 2's ``Iyy`` and the armature of joint 1). ``K`` solves ``Y_I K = Y_D``, so that
``Y π = Y_I β`` for every state (doc/equations.md §11.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._optional import optional
from .regressor import armature_columns
from .regressor import coulomb_columns
from .regressor import link_columns
from .regressor import parameter_names
from .regressor import parameter_vector
from .regressor import regressor
from .regressor import viscous_columns
from ..model import RobotModel

__all__ = ['BaseParameters', 'base_parameters', 'identified_columns']

#: |R_kk| below this (columns scaled to unit norm) is a structural dependency: exact
#: dependencies come out near 1e-15, the weakest genuine ones of the shipped robots near 1e-3
RANK_TOLERANCE = 1e-8
#: column norm (relative to the largest) below which a column is structurally zero
ZERO_COLUMN = 1e-10
#: entries of K below this are round-off of an exact zero
PROJECTION_ROUNDING = 1e-10


def identified_columns(n: int, *, friction: bool = True, armature: bool = True) -> np.ndarray:
    """
    Return the indices of ``π`` that identification estimates.

    The others are known: the prior's.
    """
    cols = [link_columns(n)]
    if armature:
        cols.append(armature_columns(n))
    if friction:
        cols += [viscous_columns(n), coulomb_columns(n)]
    return np.concatenate(cols)


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """
    The base parameters of a model (see the module docstring).

    ``independent``/``dependent``: indices into ``π`` (both within ``columns``, the identified
    entries); ``fixed``: the entries that are not identified (known from the prior model);
    ``projection``: ``K`` of shape ``(r, len(dependent))``; ``model``: the model they were found
    for (its kinematics, gravity and friction band define ``Y``; its inertials play no part).
    """

    independent: np.ndarray
    dependent: np.ndarray
    projection: np.ndarray
    columns: np.ndarray
    fixed: np.ndarray
    names: tuple
    parameter_names: tuple
    model: RobotModel

    @property
    def size(self) -> int:
        """Return the number of base parameters r."""
        return int(self.independent.size)

    @property
    def matrix(self) -> np.ndarray:
        """``P`` of shape ``(r, 13 n)`` with ``β = P π`` (zero on the fixed entries)."""
        p = np.zeros((self.size, len(self.parameter_names)))
        p[:, self.independent] = np.eye(self.size)
        p[:, self.dependent] = self.projection
        return p

    def of(self, model: RobotModel) -> np.ndarray:
        """``β`` of ``model``."""
        return self.matrix @ parameter_vector(model)

    def regressor(self, q, qd, qdd) -> np.ndarray:
        """``Y_b`` (the independent columns of ``Y``), so that ``Y_b β = Y π − Y_F π_F``."""
        return regressor(self.model, q, qd, qdd)[..., self.independent]

    def parameters_from(self, beta, prior: RobotModel) -> np.ndarray:
        """Return the ``π`` with ``P π = β`` that keeps the prior's dependent and fixed entries."""
        pi = parameter_vector(prior)
        pi[self.independent] = np.asarray(beta, dtype=float) - self.projection @ pi[self.dependent]
        return pi


def _random_states(model: RobotModel, count: int, seed: int):
    rng = np.random.default_rng(seed)
    n = model.dof
    q = rng.uniform(-np.pi, np.pi, (count, n))
    q[:, [j.is_prismatic for j in model.joints]] *= 0.3
    return q, rng.normal(size=(count, n)), rng.normal(size=(count, n))


def _name(i: int, dependent: np.ndarray, k_row: np.ndarray, names: tuple) -> str:
    text = names[i]
    for d, k in zip(dependent, k_row):
        if k == 0.0:
            continue
        if k == 1.0 or k == -1.0:
            text += f" {'+' if k > 0 else '-'} {names[d]}"
        else:
            text += f" {'+' if k > 0 else '-'} {abs(k):.6g}*{names[d]}"
    return text


def base_parameters(
    model: RobotModel,
    *,
    friction: bool = True,
    armature: bool = True,
    states: int | None = None,
    seed: int = 0,
) -> BaseParameters:
    """
    Compute the base parameters of ``model``.

    The base parameters of ``model`` for the identified entries (``friction``/``armature``
    False: those entries are known, not identified). ``states``: random states stacked
    (default ``max(40, 4·13n/n)``; the rank is generic, the result does not depend on them).
    """
    n = model.dof
    cols = identified_columns(n, friction=friction, armature=armature)
    fixed = np.setdiff1d(np.arange(len(parameter_names(model))), cols)
    count = states if states is not None else max(40, 4 * cols.size // n)
    y = regressor(model, *_random_states(model, count, seed))[..., cols].reshape(-1, cols.size)
    norms = np.linalg.norm(y, axis=0)
    # a structurally zero column holds round-off (1e-17 for the shipped robots): zero it, else
    # the unit scaling below would make it a random independent column
    live = norms > ZERO_COLUMN * norms.max()
    scale = np.where(live, norms, 1.0)
    ys = np.where(live, y / scale, 0.0)
    independent = _ordered_independent(ys)
    dep_local = np.setdiff1d(np.arange(cols.size), independent)
    k, *_ = np.linalg.lstsq(ys[:, independent], ys[:, dep_local], rcond=None)
    k = k * scale[dep_local] / scale[independent][:, None]  # undo the column scaling
    k = np.where(np.abs(k) < PROJECTION_ROUNDING, 0.0, k)
    k = np.where(np.abs(k - np.round(k)) < PROJECTION_ROUNDING, np.round(k), k)
    names = parameter_names(model)
    ind, dep = cols[independent], cols[dep_local]
    return BaseParameters(
        independent=ind,
        dependent=dep,
        projection=k,
        columns=cols,
        fixed=fixed,
        names=tuple(_name(i, dep, k[r], names) for r, i in enumerate(ind)),
        parameter_names=names,
        model=model,
    )


def _ordered_independent(ys: np.ndarray) -> np.ndarray:
    """
    Columns of ``ys`` (unit-norm columns) that are not in the span of the earlier columns.

    The rank comes from QR with column pivoting; the choice from QR in the natural order
    (``|R_kk|`` is column k's distance from the span of columns 0..k-1). If the two disagree
    (a near-dependency at the tolerance), the pivoted choice is taken.
    """
    scipy_linalg = optional('scipy.linalg')
    _, r_piv, piv = scipy_linalg.qr(ys, mode='economic', pivoting=True)
    d = np.abs(np.diag(r_piv))
    rank = int(np.sum(d > RANK_TOLERANCE * d[0])) if d.size and d[0] > 0 else 0
    r_nat = scipy_linalg.qr(ys, mode='r')[0]
    ordered = np.flatnonzero(np.abs(np.diag(r_nat)) > RANK_TOLERANCE)
    if ordered.size == rank:
        return ordered
    return np.sort(piv[:rank])
