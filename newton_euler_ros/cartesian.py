"""
Cartesian-space dynamics ``(M_X, V_X, G_X)`` of the tool frame (doc/equations.md §8).

The public name is that of :mod:`newton_euler_ros.dynamics`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import _backend
from .joint_space import crba_call
from .joint_space import gravity_torques
from .joint_space import velocity_torques
from .kernel_inputs import checked_state
from .kernel_inputs import NDARRAY
from .kinematics import jacobians
from .kinematics import tip_of
from .model import RobotModel


def cartesian_dynamics(
    model: RobotModel,
    q,
    qd,
    *,
    form: str = 'force',
    frame: str = 'tool',
    rows: Sequence[int] | None = None,
    rcond: float = 1e-9,
    tip=None,
):
    """
    Cartesian-space dynamics ``(M_X, V_X, G_X)`` (doc/equations.md §8).

    ``form="torque"``: ``τ = M_X Ẍ + V_X + G_X`` with ``M_X = M J⁻¹``,
    ``V_X = V − M J⁻¹ J̇ Θ̇``, ``G_X = G``.
    ``form="force"``: ``F = M_X Ẍ + V_X + G_X`` with ``M_X = J⁻ᵀ M J⁻¹``,
    ``V_X = J⁻ᵀ (V − M J⁻¹ J̇ Θ̇)``, ``G_X = J⁻ᵀ G``.

    ``rows`` selects task rows of the 6×n Jacobian (e.g. ``(0, 1)`` for planar x, y); the
    selected Jacobian must be square and non-singular (``ValueError`` otherwise, with its
    shape or condition number). ``(N, n)`` inputs give stacks ``(N, k, k)``, ``(N, k)``.
    ``tip``: the tip whose tool frame is the task frame (None: the only tip; on a tree the
    other branches' zero columns make ``J`` singular, so select rows of a model whose tip
    path holds every joint).
    """
    if form not in ('force', 'torque'):
        raise ValueError(f"form: expected 'force' or 'torque', got {form!r}")
    t = tip_of(model, tip)
    terms = _cartesian_terms_fast(model, q, qd, frame, t)
    if terms is None:
        q, qd = checked_state(model, q=q, qd=qd)
        j, jd = jacobians(model, q, qd, frame, t)
        m, v, g = crba_call(model, q), velocity_torques(model, q, qd), gravity_torques(model, q)
    else:
        j, jd, m, v, g = terms
    if rows is not None:
        rows = list(rows)
        if any(not (0 <= r < 6) for r in rows) or len(set(rows)) != len(rows):
            raise ValueError(f'rows: expected distinct indices in 0..5, got {rows}')
        j, jd = j[..., rows, :], jd[..., rows, :]
    if j.shape[-2] != j.shape[-1]:
        raise ValueError(
            f'cartesian_dynamics: Jacobian is {j.shape[-2]}x{j.shape[-1]}, not square; '
            'select task rows with rows=...'
        )
    sv = np.linalg.svd(j, compute_uv=False)
    singular = sv[..., -1] <= rcond * np.maximum(sv[..., 0], 1.0)
    if singular.any():
        bad = int(np.argmax(singular)) if q.ndim == 2 else None
        where = '' if bad is None else f' (sample {bad})'
        smallest = sv[..., -1] if bad is None else sv[bad, -1]
        raise ValueError(
            f'cartesian_dynamics: Jacobian is singular at this configuration{where} '
            f'(smallest singular value {smallest:.3g})'
        )
    # one inverse serves both forms (J square and well conditioned here): 5 us less than a
    # solve for M J⁻¹ plus an inverse for J⁻ᵀ (measured, 6×6)
    j_inv = np.linalg.inv(j)
    m_jinv = m @ j_inv  # M J⁻¹
    vx = v - _times(m_jinv, _times(jd, qd))
    if form == 'torque':
        return m_jinv, vx, g
    j_inv_t = np.swapaxes(j_inv, -1, -2)  # J⁻ᵀ
    return j_inv_t @ m_jinv, _times(j_inv_t, vx), _times(j_inv_t, g)


def _cartesian_terms_fast(model: RobotModel, q, qd, frame: str, tip: int):
    """
    Return the Cartesian terms of one state from the compiled entry points.

    ``(J, J̇, M, V, G)`` for one state from the compiled entry points, whose checks replace
    the general path's ``checked_state`` (3.6 us, measured); None when they do not pass.
    """
    jit = _backend.compiled()
    if jit is None or type(q) is not NDARRAY or type(qd) is not NDARRAY or q.ndim != 1:
        return None
    if frame not in ('tool', 'base'):
        return None
    pack = model.kernel_pack
    j = np.empty((6, pack.dof))
    jd = np.empty(j.shape)
    m = np.empty(pack.square)
    v = np.empty(pack.dof)
    g = np.empty(pack.dof)
    p = pack.data
    try:
        ok = (
            jit.jacobian_entry(p, q, qd, tip, frame == 'tool', True, j, jd)
            and jit.crba_entry(p, q, m)
            and jit.velocity_entry(p, q, qd, v)
            and jit.gravity_entry(p, q, g)
        )
    except TypeError:
        return None
    return (j, jd, m, v, g) if ok else None


def _times(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Return ``a @ x`` for one matrix and vector or stacks of them."""
    return a @ x if x.ndim == 1 else (a @ x[..., None])[..., 0]
