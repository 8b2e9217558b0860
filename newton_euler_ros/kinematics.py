"""
Forward kinematics, the geometric Jacobian of a tip's tool frame and its time derivative.

The public names are those of :mod:`newton_euler_ros.dynamics` (doc/equations.md §1.2, §7).
"""

from __future__ import annotations

import math

import numpy as np

from . import _backend
from . import _kernels
from .kernel_inputs import as_floats
from .kernel_inputs import checked_array
from .kernel_inputs import checked_state
from .kernel_inputs import compiled_batch_args
from .kernel_inputs import NDARRAY
from .kernel_inputs import packed
from .kernel_inputs import plain_args
from .kernel_inputs import vector_args
from .model import RobotModel


def frames(model: RobotModel, q: np.ndarray) -> np.ndarray:
    frames = np.zeros((model.dof + len(model.tips), _kernels.FRAME_WIDTH))
    jit = _backend.compiled()
    if jit is not None:
        jit.forward_kinematics(model.kernel_data(), np.cos(q), np.sin(q), q, frames)
    else:
        rows = frames.tolist()
        ql = q.tolist()
        _kernels.forward_kinematics(
            model.kernel_rows(), [math.cos(x) for x in ql], [math.sin(x) for x in ql], ql, rows
        )
        frames = np.array(rows)
    return frames


def forward_kinematics(model: RobotModel, q) -> np.ndarray:
    """
    ``^0T_i`` for joint frames {1..n} and the tips' tool frames: shape ``(n+T, 4, 4)``.

    ``T`` = ``len(model.tips)`` (1 for a chain: the tool frame last).
    """
    q = checked_array(model, 'q', q, batch_ok=False)
    f = frames(model, q)
    t = np.zeros((f.shape[0], 4, 4))
    t[:, :3, :3] = f[:, _kernels.R00:_kernels.R22 + 1].reshape(-1, 3, 3)
    t[:, :3, 3] = f[:, _kernels.PX:_kernels.PZ + 1]
    t[:, 3, 3] = 1.0
    return t


def jacobians(model: RobotModel, q: np.ndarray, qd: np.ndarray, frame: str, tip: int = 0):
    """
    ``(J, J̇)`` of tip ``tip`` (an index) on checked ``(n,)`` or ``(N, n)`` inputs.

    ``(6, n)`` or ``(N, 6, n)``.
    """
    if frame not in ('tool', 'base'):
        raise ValueError(f"frame: expected 'tool' or 'base', got {frame!r}")
    tool = frame == 'tool'
    n = model.dof
    jit = _backend.compiled()
    if jit is not None:
        j = np.empty(q.shape[:-1] + (6, n))
        jd = np.empty(j.shape)
        if q.ndim == 1:
            jit.jacobian_entry(model.kernel_pack.data, q, qd, tip, tool, True, j, jd)
        else:
            jit.jacobian_batch(*compiled_batch_args(model, q, qd), tip, tool, j, jd)
        return j, jd
    if q.ndim == 2:
        K, c, s, qt, qdt = vector_args(model, q, qd)
        f = np.zeros((len(K), _kernels.FRAME_WIDTH, q.shape[0]))
        j = np.empty((6, n, q.shape[0]))
        jd = np.empty(j.shape)
        _kernels.forward_kinematics(K, c, s, qt, f)
        _kernels.jacobian(K, c, s, qt, qdt, f, tip, j, jd)
        if tool:
            _kernels.jacobian_to_tool(f, qdt, tip, True, j, jd)
        return np.moveaxis(j, 2, 0).copy(), np.moveaxis(jd, 2, 0).copy()
    K, c, s, ql, qdl = plain_args(model, q, qd)
    f = frames(model, q).tolist()
    jl = [[0.0] * n for _ in range(6)]
    jdl = [[0.0] * n for _ in range(6)]
    _kernels.jacobian(K, c, s, ql, qdl, f, tip, jl, jdl)
    if tool:
        _kernels.jacobian_to_tool(f, qdl, tip, True, jl, jdl)
    return np.array(jl), np.array(jdl)


def tip_of(model: RobotModel, tip) -> int:
    """Return the index of tip ``tip`` (:meth:`RobotModel.tip_index`; a ``ValueError``)."""
    if tip is None and not model.more_tips:
        return 0
    return model.tip_index(tip)


def jacobian(model: RobotModel, q, frame: str = 'tool', tip=None) -> np.ndarray:
    """
    Geometric Jacobian of a tip's tool frame origin, 6×n, linear rows first.

    ``frame="tool"``: components in the tool frame {n+1} (``Ẋ = J Θ̇`` as the reference writes
    it for Cartesian dynamics); ``frame="base"``: components in the base frame {0}.
    ``tip``: a name of ``model.tips`` (None: the only tip); columns of joints not on the
    path from the base to that tip are zero. ``q`` of shape ``(N, n)`` gives ``(N, 6, n)``.
    """
    jit = _backend.compiled()
    t = tip_of(model, tip)
    if jit is not None:  # fast path (see inverse_dynamics)
        if type(q) is not NDARRAY:
            q = as_floats(q)
        tool = frame == 'tool'
        if type(q) is NDARRAY and q.ndim == 1 and (tool or frame == 'base'):
            pack = model.kernel_pack
            j = np.empty((6, pack.dof))
            try:  # J alone: J̇ is not written, j stands in for it
                ok = jit.jacobian_entry(pack.data, q, q, t, tool, False, j, j)
            except TypeError:
                ok = False
            if ok:
                return j
    q = checked_array(model, 'q', q)
    return jacobians(model, q, np.zeros_like(q), frame, t)[0]


def jacobian_derivative(model: RobotModel, q, qd, frame: str = 'tool', tip=None) -> np.ndarray:
    """
    Return the time derivative of a tip's Jacobian along ``Θ̇``.

    ``J̇ = dJ/dt`` along ``Θ̇`` (same frame and ``tip`` conventions as :func:`jacobian`), so
    that ``Ẍ = J Θ̈ + J̇ Θ̇`` (equations.md, "Cartesian space"). ``(N, n)`` inputs give
    ``(N, 6, n)``.
    """
    jit = _backend.compiled()
    tool = frame == 'tool'
    t = tip_of(model, tip)
    if jit is not None and (tool or frame == 'base'):  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        jd = np.empty((6, pack.dof))
        if type(q) is not NDARRAY or type(qd) is not NDARRAY:
            b = packed(pack, q, qd)
            if b is not None and jit.jacobian_packed_entry(
                pack.data, b, t, tool, np.empty(jd.shape), jd
            ):
                return jd
            q, qd = as_floats(q), as_floats(qd)
        if type(q) is NDARRAY and type(qd) is NDARRAY and q.ndim == 1:
            try:
                ok = jit.jacobian_entry(pack.data, q, qd, t, tool, True, np.empty(jd.shape), jd)
            except TypeError:
                ok = False
            if ok:
                return jd
    q, qd = checked_state(model, q=q, qd=qd)
    return jacobians(model, q, qd, frame, t)[1]
