"""
Public dynamics API: the reference's equations of motion for a :class:`RobotModel`.

Units: joint positions [rad | m], velocities [rad/s | m/s], accelerations [rad/s² | m/s²],
torques/forces [N·m | N] (revolute | prismatic), in the model's joint order
(``model.joint_names``). Sections cited as ``doc/equations.md §N`` are those of the
package's own equation document.

Every dynamics function accepts one state (arrays of shape ``(n,)``, lists too) or a batch
(shape ``(N, n)``) and returns the matching shape. Wrong shapes or non-finite values raise
``ValueError`` naming the argument and the joint.

Structure (doc/equations.md §6)::

    τ = M(Θ) Θ̈ + V(Θ, Θ̇) + G(Θ) + F(Θ, Θ̇) + Jᵀ(Θ) F_contact
"""

from __future__ import annotations

import math
import struct
from typing import Sequence

import numpy as np

from . import _backend
from . import _kernels
from .model import RobotModel

__all__ = [
    'inverse_dynamics',
    'gravity_torques',
    'velocity_torques',
    'mass_matrix',
    'friction_torques',
    'contact_torques',
    'coriolis_centrifugal',
    'coriolis_matrix',
    'forward_dynamics',
    'forward_kinematics',
    'jacobian',
    'jacobian_derivative',
    'cartesian_dynamics',
    'kinetic_energy',
    'potential_energy',
    'warmup',
    'jit_status',
]

warmup = _backend.warmup
jit_status = _backend.jit_status
_ZERO3 = (0.0, 0.0, 0.0)
_NDARRAY = np.ndarray
_SEQUENCES = (list, tuple)
#: what struct.pack raises for values that are not numbers
_NOT_NUMBERS = (struct.error, TypeError, ValueError, OverflowError)
_ID = _kernels.PACK_ID
_ID_NO_GRAVITY = _kernels.PACK_ID_NO_GRAVITY


# ---------------------------------------------------------------------------- input checks
def _array(model: RobotModel, name: str, x, *, batch_ok: bool = True) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected numbers, got {type(x).__name__}') from None
    n = model.dof
    if a.ndim == 1 and a.shape[0] == n:
        pass
    elif batch_ok and a.ndim == 2 and a.shape[1] == n:
        pass
    else:
        want = f'({n},)' + (f' or (N, {n})' if batch_ok else '')
        raise ValueError(
            f'{name}: expected shape {want} for joints {list(model.joint_names)}, got {a.shape}'
        )
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        joint = model.joint_names[int(bad[-1])]
        where = f' (sample {int(bad[0])})' if a.ndim == 2 else ''
        raise ValueError(f'{name}: non-finite value for joint {joint!r}{where}')
    return a


def _state(model: RobotModel, **arrays) -> list[np.ndarray]:
    out = [_array(model, k, v) for k, v in arrays.items()]
    shapes = {a.shape for a in out}
    if len(shapes) > 1:
        raise ValueError(f"{', '.join(arrays)}: shapes differ {[a.shape for a in out]}")
    return out


def _contact(model: RobotModel, contact) -> tuple[np.ndarray, np.ndarray]:
    if contact is None:
        return model.contact.force, model.contact.torque
    try:
        force, torque = contact
        f = np.asarray(force, dtype=float).reshape(3)
        t = np.asarray(torque, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ValueError('contact: expected (force[3], torque[3]) in the tool frame') from None
    if not (np.isfinite(f).all() and np.isfinite(t).all()):
        raise ValueError('contact: non-finite value')
    return f, t


def _ext(gravity, force, torque) -> np.ndarray:
    ext = np.empty(_kernels.EXT_WIDTH)
    ext[_kernels.G_X:_kernels.G_Z + 1] = gravity
    ext[_kernels.F_X:_kernels.F_Z + 1] = force
    ext[_kernels.N_X:_kernels.N_Z + 1] = torque
    return ext


# ---------------------------------------------------------------------------- kernel calls
def _rnea(
    model: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, ext: np.ndarray
) -> np.ndarray:
    jit = _backend.compiled()
    if q.ndim == 1:
        if jit is not None:
            tau = np.empty(model.dof)
            jit.rnea(model.kernel_data(), np.cos(q), np.sin(q), q, qd, qdd, ext, tau)
            return tau
        tau = [0.0] * model.dof
        _kernels.rnea(*_plain_args(model, q, qd, qdd), ext.tolist(), tau)
        return np.array(tau)
    if jit is not None:
        tau = np.empty(q.shape)
        jit.rnea_batch(*_compiled_batch_args(model, q, qd, qdd), ext, tau)
        return tau
    # vectorized: every per-joint quantity is a length-N array (joints along axis 0)
    tau = np.empty((model.dof, q.shape[0]))
    _kernels.rnea(*_vector_args(model, q, qd, qdd), ext.tolist(), tau)
    return tau.T.copy()


def _crba(model: RobotModel, q: np.ndarray) -> np.ndarray:
    jit = _backend.compiled()
    n = model.dof
    if q.ndim == 1:
        if jit is not None:
            m = np.empty((n, n))
            jit.crba(model.kernel_data(), np.cos(q), np.sin(q), q, m)
            return m
        m = [[0.0] * n for _ in range(n)]
        _kernels.crba(*_plain_args(model, q), m)
        return np.array(m)
    if jit is not None:
        m = np.empty((q.shape[0], n, n))
        jit.crba_batch(*_compiled_batch_args(model, q), m)
        return m
    m = np.empty((n, n, q.shape[0]))
    _kernels.crba(*_vector_args(model, q), m)
    return np.moveaxis(m, 2, 0).copy()


def _plain_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    """Kernel arguments ``(K, c, s, q, *vectors)`` of the plain path for one state (floats)."""
    ql = q.tolist()
    c = [math.cos(x) for x in ql]
    s = [math.sin(x) for x in ql]
    return (model.kernel_rows(), c, s, ql, *(v.tolist() for v in vectors))


def _vector_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    """Kernel arguments of the vectorized plain path for ``(N, n)`` states (joints first)."""
    qt = q.T
    return (model.kernel_rows(), np.cos(qt), np.sin(qt), qt, *(v.T for v in vectors))


def _compiled_batch_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    c = np.ascontiguousarray
    q = c(q)  # first: cos and sin of a Fortran-order q would be too (another specialisation)
    return (model.kernel_data(), np.cos(q), np.sin(q), q, *(c(v) for v in vectors))


def _floats(x):
    """
    Convert lists and tuples to float arrays for the fast paths.

    Lists and tuples as a float array for the fast paths (anything else unchanged: the
    general path then reports what is wrong with it).
    """
    if type(x) is list or type(x) is tuple:
        try:
            return np.array(x, dtype=float)
        except (TypeError, ValueError):
            return x
    return x


def _packed(pack, a, b, c=None):
    """
    Pack two or three lists/tuples of n numbers into the bytes of a ``*_packed_entry``.

    One ``struct.pack`` of all the values, ``q`` first: 0.23 us for two 7-joint lists against
    0.35 us for each ``np.array(list, dtype=float)``, and the packed entry's numba dispatch
    costs what the array entry's does (measured; numba's reflected lists cost 5.8 us a call).
    None for anything else (another type, a wrong length, a non-number): the general path
    then names the argument.
    """
    n = pack.dof
    if type(a) not in _SEQUENCES or type(b) not in _SEQUENCES or len(a) != n or len(b) != n:
        return None
    try:
        if c is None:
            return pack.packers[2].pack(*a, *b)
        if type(c) not in _SEQUENCES or len(c) != n:
            return None
        return pack.packers[3].pack(*a, *b, *c)
    except _NOT_NUMBERS:
        return None


def _not_positive_definite() -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError('mass matrix is not positive definite')


def _forward(model: RobotModel, q, qd, tau, ext) -> np.ndarray:
    """:func:`_kernels.forward_dynamics` on checked ``(n,)`` or ``(N, n)`` inputs."""
    jit = _backend.compiled()
    n = model.dof
    if q.ndim == 2:
        if jit is not None:
            qdd = np.empty(q.shape)
            if not jit.forward_dynamics_batch(*_compiled_batch_args(model, q, qd, tau), ext, qdd):
                raise _not_positive_definite()
            return qdd
        K, c, s, qt, qdt, taut = _vector_args(model, q, qd, tau)
        m = np.empty((n, n, q.shape[0]))
        qdd = np.empty((n, q.shape[0]))
        _kernels.forward_dynamics(K, c, s, qt, qdt, np.zeros_like(qt), taut, ext, m, qdd)
        if not (np.diagonal(m) > 0.0).all():
            raise _not_positive_definite()
        return qdd.T.copy()
    if jit is not None:
        m = np.empty((n, n))
        qdd = np.empty(n)
        jit.forward_dynamics(
            model.kernel_data(), np.cos(q), np.sin(q), q, qd, np.zeros(n), tau, ext, m, qdd
        )
        if not (np.diagonal(m) > 0.0).all():
            raise _not_positive_definite()
        return qdd
    K, c, s, ql, qdl, taul = _plain_args(model, q, qd, tau)
    m = [[0.0] * n for _ in range(n)]
    qdd = [0.0] * n
    try:
        _kernels.forward_dynamics(K, c, s, ql, qdl, [0.0] * n, taul, ext.tolist(), m, qdd)
    except ZeroDivisionError:
        raise _not_positive_definite() from None
    if not all(m[i][i] > 0.0 for i in range(n)):
        raise _not_positive_definite()
    return np.array(qdd)


# ---------------------------------------------------------------------------- dynamics
def inverse_dynamics(
    model: RobotModel, q, qd, qdd, *, gravity: bool = True, friction: bool = True, contact=None
) -> np.ndarray:
    """
    Joint torques ``τ`` for a motion (the control problem): recursive Newton-Euler.

    Outward iterations (ω, ω̇, v̇ per link), Newton ``F = m v̇_C`` and Euler
    ``N = I ω̇ + ω × I ω`` per link, inward iterations (f, n, τ = nᵀẐ or fᵀẐ), exactly as
    doc/equations.md §4 and §5. Gravity enters as the base acceleration
    ``^0v̇_0 = −g`` (``gravity=False``
    drops it). The payload is part of the last link. ``contact = (force, torque)``: Craig's
    ``f_{n+1}``, ``n_{n+1}`` (what the end effector exerts on the environment, tool frame,
    moment about the tool origin) overriding the model's contact wrench. ``friction`` adds
    :func:`friction_torques` (``qdd`` drives its breakaway look-ahead).

    ``q, qd, qdd``: shape ``(n,)`` or ``(N, n)``. Returns ``τ`` of the same shape.
    """
    jit = _backend.compiled()
    # fast path: one compiled call, checks included. Only 1-D arrays try it (the compiled entry
    # rejects other array types with a TypeError that costs ~50 us); lists and tuples take the
    # packed entry (see _packed).
    # Written out here and in gravity_torques / mass_matrix on purpose: a shared helper call
    # doubles the Python wrapper's cost (0.3 -> 0.6 us, measured with make bench) and G(q) is
    # held to 2x Pinocchio's 0.7 us.
    if (
        jit is not None
        and contact is None
        and type(q) is _NDARRAY
        and type(qd) is _NDARRAY
        and type(qdd) is _NDARRAY
        and q.ndim == 1
    ):
        pack = model.kernel_pack
        tau = np.empty(pack.dof)
        try:
            ok = jit.rnea_entry(pack.data, _ID if gravity else _ID_NO_GRAVITY, q, qd, qdd, tau)
        except TypeError:  # not 1-D float arrays: the general path below
            ok = False
        if ok:
            if friction and pack.has_friction:
                tau += _friction(model, qd, qdd)
            return tau
    elif jit is not None and contact is None:
        # lists and tuples: packed as by _packed, written out (lists took 1.45x the arrays' time
        # through the helper, 1.36x so; measured)
        pack = model.kernel_pack
        n = pack.dof
        if (
            type(q) in _SEQUENCES
            and type(qd) in _SEQUENCES
            and type(qdd) in _SEQUENCES
            and len(q) == n
            and len(qd) == n
            and len(qdd) == n
        ):
            tau = np.empty(n)
            try:
                b = pack.packers[3].pack(*q, *qd, *qdd)
            except _NOT_NUMBERS:
                b = None
            if b is not None and jit.rnea_packed_entry(
                pack.data, _ID if gravity else _ID_NO_GRAVITY, b, tau
            ):
                if friction and pack.has_friction:
                    qd, qdd = np.frombuffer(b)[n:].reshape(2, n)
                    tau += _friction(model, qd, qdd)
                return tau
    q, qd, qdd = _state(model, q=q, qd=qd, qdd=qdd)
    force, torque = _contact(model, contact)
    tau = _rnea(model, q, qd, qdd, _ext(model.gravity if gravity else _ZERO3, force, torque))
    if friction and model.kernel_pack.has_friction:
        tau += _friction(model, qd, qdd)
    return tau


def gravity_torques(model: RobotModel, q) -> np.ndarray:
    """
    ``G(Θ)``: RNEA with ``Θ̇ = Θ̈ = 0`` and gravity on.

    Payload included, no contact, no friction.
    """
    jit = _backend.compiled()
    if jit is not None and type(q) is not _NDARRAY:
        q = _floats(q)
    if jit is not None and type(q) is _NDARRAY and q.ndim == 1:  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        tau = np.empty(pack.dof)
        try:
            ok = jit.gravity_entry(pack.data, q, tau)
        except TypeError:
            ok = False
        if ok:
            return tau
    (q,) = _state(model, q=q)
    z = np.zeros_like(q)
    return _rnea(model, q, z, z, _ext(model.gravity, _ZERO3, _ZERO3))


def velocity_torques(model: RobotModel, q, qd) -> np.ndarray:
    """``V(Θ, Θ̇)``: Coriolis and centrifugal torques, RNEA with ``Θ̈ = 0`` and gravity off."""
    jit = _backend.compiled()
    if jit is not None:  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        tau = np.empty(pack.dof)
        if type(q) is not _NDARRAY or type(qd) is not _NDARRAY:
            b = _packed(pack, q, qd)
            if b is not None and jit.velocity_packed_entry(pack.data, b, tau):
                return tau
            q, qd = _floats(q), _floats(qd)
        if type(q) is _NDARRAY and type(qd) is _NDARRAY and q.ndim == 1:
            try:
                ok = jit.velocity_entry(pack.data, q, qd, tau)
            except TypeError:
                ok = False
            if ok:
                return tau
    q, qd = _state(model, q=q, qd=qd)
    return _rnea(model, q, qd, np.zeros_like(q), _ext(_ZERO3, _ZERO3, _ZERO3))


def contact_torques(model: RobotModel, q, contact=None) -> np.ndarray:
    """Joint torques that hold the contact wrench: ``τ = Jᵀ F`` (tool-frame J, F = [f; n])."""
    (q,) = _state(model, q=q)
    force, torque = _contact(model, contact)
    z = np.zeros_like(q)
    return _rnea(model, q, z, z, _ext(_ZERO3, force, torque))


def mass_matrix(model: RobotModel, q) -> np.ndarray:
    """
    ``M(Θ)``, n×n symmetric positive definite, by the composite-rigid-body method.

    Column j equals RNEA with ``Θ̇ = 0``, gravity off, ``Θ̈ = e_j`` (doc/equations.md §6.2); the
    tests check both. ``q`` of shape ``(N, n)`` gives ``(N, n, n)``.
    """
    jit = _backend.compiled()
    if jit is not None and type(q) is not _NDARRAY:
        q = _floats(q)
    if jit is not None and type(q) is _NDARRAY and q.ndim == 1:  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        m = np.empty(pack.square)
        try:
            ok = jit.crba_entry(pack.data, q, m)
        except TypeError:
            ok = False
        if ok:
            return m
    (q,) = _state(model, q=q)
    return _crba(model, q)


def _friction(model: RobotModel, qd: np.ndarray, qdd) -> np.ndarray:
    f = model.friction
    vt = f.velocity_threshold
    u = qd if (qdd is None or f.breakaway_lookahead == 0.0) else qd + f.breakaway_lookahead * qdd
    moving = np.abs(qd) > vt
    coulomb = np.where(moving, f.coulomb * np.sign(qd), f.static * np.clip(u / vt, -1.0, 1.0))
    return coulomb + f.viscous * qd


def friction_torques(model: RobotModel, q, qd, qdd=None) -> np.ndarray:
    """
    Joint friction ``F(Θ, Θ̇)`` (doc/equations.md §9): viscous + Coulomb + static.

    * ``|θ̇| > velocity_threshold``: ``τ_f = c·sgn(θ̇) + v·θ̇`` (dynamic Coulomb level c).
    * ``|θ̇| ≤ velocity_threshold``: ``τ_f = s·clip(u / velocity_threshold, −1, 1) + v·θ̇``
      with the static (breakaway) level s and ``u = θ̇ + breakaway_lookahead·θ̈`` (``θ̈``
      when given, else ``u = θ̇``).

    Zero-velocity rule: inside the band the torque is a linear ramp through zero, so velocity
    noise around ``θ̇ = 0`` gives a proportionally small torque instead of a ±c sign flip
    (no chatter). A look-ahead > 0 lets a commanded acceleration from rest apply the breakaway
    torque before the joint moves. ``q`` is accepted for the general ``F(Θ, Θ̇)`` signature.
    """
    if qdd is None:
        q, qd = _state(model, q=q, qd=qd)
    else:
        q, qd, qdd = _state(model, q=q, qd=qd, qdd=qdd)
    return _friction(model, qd, qdd)


def coriolis_centrifugal(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray]:
    """
    ``(B(Θ), C(Θ))`` of the configuration-space form ``V = B [Θ̇Θ̇] + C [Θ̇²]``.

    ``[Θ̇Θ̇] = [θ̇1θ̇2, θ̇1θ̇3, …, θ̇_{n−1}θ̇_n]`` (that order), so ``B`` is n × n(n−1)/2 and
    ``C`` is n × n. V is quadratic in Θ̇: ``C[:, j] = V(e_j)``, and
    ``B[:, (j,k)] = V(e_j + e_k) − V(e_j) − V(e_k)``.
    """
    q = _array(model, 'q', q, batch_ok=False)
    n = model.dof
    eye = np.eye(n)
    qs = np.tile(q, (n, 1))
    c = velocity_torques(model, qs, eye).T
    pairs = [(j, k) for j in range(n) for k in range(j + 1, n)]
    if not pairs:
        return np.zeros((n, 0)), c
    sums = np.array([eye[j] + eye[k] for j, k in pairs])
    v = velocity_torques(model, np.tile(q, (len(pairs), 1)), sums).T
    b = np.stack([v[:, p] - c[:, j] - c[:, k] for p, (j, k) in enumerate(pairs)], axis=1)
    return b, c


def coriolis_matrix(model: RobotModel, q, qd) -> np.ndarray:
    """
    ``C(Θ, Θ̇)``, n×n: ``C Θ̇ = V(Θ, Θ̇)`` and ``Ṁ = C + Cᵀ`` (``Ṁ − 2C`` skew-symmetric).

    The Christoffel-symbol factorisation (``C_ij = Σ_k Γ_ijk θ̇_k``), the matrix Pinocchio's
    ``computeCoriolisMatrix`` returns; computed from composite link inertias, their rates
    and momenta in one pass (:func:`newton_euler_ros._kernels.coriolis`), O(n²).
    ``(N, n)`` inputs give ``(N, n, n)``.
    """
    jit = _backend.compiled()
    if jit is not None:  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        c = np.empty(pack.square)
        if type(q) is not _NDARRAY or type(qd) is not _NDARRAY:
            b = _packed(pack, q, qd)
            if b is not None and jit.coriolis_packed_entry(pack.data, b, c):
                return c
            q, qd = _floats(q), _floats(qd)
        if type(q) is _NDARRAY and type(qd) is _NDARRAY and q.ndim == 1:
            try:
                ok = jit.coriolis_entry(pack.data, q, qd, c)
            except TypeError:
                ok = False
            if ok:
                return c
    q, qd = _state(model, q=q, qd=qd)
    n = model.dof
    if jit is not None:
        c = np.empty(q.shape + (n,))
        if q.ndim == 1:
            jit.coriolis_entry(model.kernel_pack.data, q, qd, c)
        else:
            jit.coriolis_batch(*_compiled_batch_args(model, q, qd), c)
        return c
    if q.ndim == 2:
        K, cq, sq, qt, qdt = _vector_args(model, q, qd)
        f = np.zeros((n + 1, _kernels.FRAME_WIDTH, q.shape[0]))
        c = np.empty((n, n, q.shape[0]))
        _kernels.forward_kinematics(K, cq, sq, qt, f)
        _kernels.coriolis(K, cq, sq, qt, qdt, f, c)
        return np.moveaxis(c, 2, 0).copy()
    c = [[0.0] * n for _ in range(n)]
    _kernels.coriolis(*_plain_args(model, q, qd), _frames(model, q).tolist(), c)
    return np.array(c)


def forward_dynamics(
    model: RobotModel, q, qd, tau, *, contact=None, friction: bool = True
) -> np.ndarray:
    """
    ``Θ̈`` from ``τ`` (the simulation problem): solves ``M Θ̈ = τ − (V + G + F + Jᵀ F_c)``.

    One compiled kernel: RNEA with ``Θ̈ = 0`` for the bias, the composite-rigid-body ``M`` and
    an ``L D Lᵀ`` (square-root-free Cholesky) solve, never the inverse of ``M``. Batches of
    shape ``(N, n)`` work. ``np.linalg.LinAlgError`` if ``M`` is not positive definite.
    """
    jit = _backend.compiled()
    pack = model.kernel_pack
    if jit is not None and contact is None and not (friction and pack.has_friction):
        # fast path (see inverse_dynamics)
        qdd = np.empty(pack.dof)
        if type(q) is not _NDARRAY or type(qd) is not _NDARRAY or type(tau) is not _NDARRAY:
            b = _packed(pack, q, qd, tau)
            if b is not None and jit.forward_dynamics_packed_entry(pack.data, b, qdd):
                return qdd
            q, qd, tau = _floats(q), _floats(qd), _floats(tau)
        if (
            type(q) is _NDARRAY
            and type(qd) is _NDARRAY
            and type(tau) is _NDARRAY
            and q.ndim == 1
        ):
            try:
                ok = jit.forward_dynamics_entry(pack.data, q, qd, tau, qdd)
            except TypeError:
                ok = False
            if ok:
                return qdd
    q, qd, tau = _state(model, q=q, qd=qd, tau=tau)
    force, torque = _contact(model, contact)
    if friction and model.kernel_pack.has_friction:
        tau = tau - _friction(model, qd, None)
    return _forward(model, q, qd, tau, _ext(model.gravity, force, torque))


# ---------------------------------------------------------------------------- kinematics
def _frames(model: RobotModel, q: np.ndarray) -> np.ndarray:
    frames = np.zeros((model.dof + 1, _kernels.FRAME_WIDTH))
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
    """``^0T_i`` for joint frames {1..n} and the tool frame: array of shape ``(n+1, 4, 4)``."""
    q = _array(model, 'q', q, batch_ok=False)
    f = _frames(model, q)
    t = np.zeros((model.dof + 1, 4, 4))
    t[:, :3, :3] = f[:, _kernels.R00:_kernels.R22 + 1].reshape(-1, 3, 3)
    t[:, :3, 3] = f[:, _kernels.PX:_kernels.PZ + 1]
    t[:, 3, 3] = 1.0
    return t


def _jacobians(model: RobotModel, q: np.ndarray, qd: np.ndarray, frame: str):
    """``(J, J̇)`` on checked ``(n,)`` or ``(N, n)`` inputs (``(6, n)`` or ``(N, 6, n)``)."""
    if frame not in ('tool', 'base'):
        raise ValueError(f"frame: expected 'tool' or 'base', got {frame!r}")
    tool = frame == 'tool'
    n = model.dof
    jit = _backend.compiled()
    if jit is not None:
        j = np.empty(q.shape[:-1] + (6, n))
        jd = np.empty(j.shape)
        if q.ndim == 1:
            jit.jacobian_entry(model.kernel_pack.data, q, qd, tool, True, j, jd)
        else:
            jit.jacobian_batch(*_compiled_batch_args(model, q, qd), tool, j, jd)
        return j, jd
    if q.ndim == 2:
        K, c, s, qt, qdt = _vector_args(model, q, qd)
        f = np.zeros((n + 1, _kernels.FRAME_WIDTH, q.shape[0]))
        j = np.empty((6, n, q.shape[0]))
        jd = np.empty(j.shape)
        _kernels.forward_kinematics(K, c, s, qt, f)
        _kernels.jacobian(K, c, s, qt, qdt, f, j, jd)
        if tool:
            _kernels.jacobian_to_tool(f, qdt, True, j, jd)
        return np.moveaxis(j, 2, 0).copy(), np.moveaxis(jd, 2, 0).copy()
    K, c, s, ql, qdl = _plain_args(model, q, qd)
    f = _frames(model, q).tolist()
    jl = [[0.0] * n for _ in range(6)]
    jdl = [[0.0] * n for _ in range(6)]
    _kernels.jacobian(K, c, s, ql, qdl, f, jl, jdl)
    if tool:
        _kernels.jacobian_to_tool(f, qdl, True, jl, jdl)
    return np.array(jl), np.array(jdl)


def jacobian(model: RobotModel, q, frame: str = 'tool') -> np.ndarray:
    """
    Geometric Jacobian of the tool frame origin, 6×n, linear rows first.

    ``frame="tool"``: components in the tool frame {n+1} (``Ẋ = J Θ̇`` as the reference writes
    it for Cartesian dynamics); ``frame="base"``: components in the base frame {0}.
    ``q`` of shape ``(N, n)`` gives ``(N, 6, n)``.
    """
    jit = _backend.compiled()
    if jit is not None:  # fast path (see inverse_dynamics)
        if type(q) is not _NDARRAY:
            q = _floats(q)
        tool = frame == 'tool'
        if type(q) is _NDARRAY and q.ndim == 1 and (tool or frame == 'base'):
            pack = model.kernel_pack
            j = np.empty((6, pack.dof))
            try:  # J alone: J̇ is not written, j stands in for it
                ok = jit.jacobian_entry(pack.data, q, q, tool, False, j, j)
            except TypeError:
                ok = False
            if ok:
                return j
    q = _array(model, 'q', q)
    return _jacobians(model, q, np.zeros_like(q), frame)[0]


def jacobian_derivative(model: RobotModel, q, qd, frame: str = 'tool') -> np.ndarray:
    """
    Return the time derivative of the Jacobian along ``Θ̇``.

    ``J̇ = dJ/dt`` along ``Θ̇`` (same frame convention as :func:`jacobian`), so that
    ``Ẍ = J Θ̈ + J̇ Θ̇`` (equations.md, "Cartesian space"). ``(N, n)`` inputs give
    ``(N, 6, n)``.
    """
    jit = _backend.compiled()
    tool = frame == 'tool'
    if jit is not None and (tool or frame == 'base'):  # fast path (see inverse_dynamics)
        pack = model.kernel_pack
        jd = np.empty((6, pack.dof))
        if type(q) is not _NDARRAY or type(qd) is not _NDARRAY:
            b = _packed(pack, q, qd)
            if b is not None and jit.jacobian_packed_entry(
                pack.data, b, tool, np.empty(jd.shape), jd
            ):
                return jd
            q, qd = _floats(q), _floats(qd)
        if type(q) is _NDARRAY and type(qd) is _NDARRAY and q.ndim == 1:
            try:
                ok = jit.jacobian_entry(pack.data, q, qd, tool, True, np.empty(jd.shape), jd)
            except TypeError:
                ok = False
            if ok:
                return jd
    q, qd = _state(model, q=q, qd=qd)
    return _jacobians(model, q, qd, frame)[1]


def cartesian_dynamics(
    model: RobotModel,
    q,
    qd,
    *,
    form: str = 'force',
    frame: str = 'tool',
    rows: Sequence[int] | None = None,
    rcond: float = 1e-9,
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
    """
    if form not in ('force', 'torque'):
        raise ValueError(f"form: expected 'force' or 'torque', got {form!r}")
    terms = _cartesian_terms_fast(model, q, qd, frame)
    if terms is None:
        q, qd = _state(model, q=q, qd=qd)
        j, jd = _jacobians(model, q, qd, frame)
        m, v, g = _crba(model, q), velocity_torques(model, q, qd), gravity_torques(model, q)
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


def _cartesian_terms_fast(model: RobotModel, q, qd, frame: str):
    """
    Return the Cartesian terms of one state from the compiled entry points.

    ``(J, J̇, M, V, G)`` for one state from the compiled entry points, whose checks replace
    the general path's ``_state`` (3.6 us, measured); None when they do not pass.
    """
    jit = _backend.compiled()
    if jit is None or type(q) is not _NDARRAY or type(qd) is not _NDARRAY or q.ndim != 1:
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
            jit.jacobian_entry(p, q, qd, frame == 'tool', True, j, jd)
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


# ---------------------------------------------------------------------------- energy
def kinetic_energy(model: RobotModel, q, qd):
    """``½ Θ̇ᵀ M(Θ) Θ̇`` [J], one outward pass over the links (``(N, n)`` gives ``(N,)``)."""
    jit = _backend.compiled()
    if jit is not None:  # fast path (see inverse_dynamics)
        if type(q) is not _NDARRAY or type(qd) is not _NDARRAY:
            # _packed written out: the cheapest call (0.8 us) would take 1.47x as long with
            # lists through the helper, 1.38x so (measured)
            pack = model.kernel_pack
            n = pack.dof
            if type(q) in _SEQUENCES and type(qd) in _SEQUENCES and len(q) == n and len(qd) == n:
                try:
                    e = jit.kinetic_energy_packed_entry(pack.data, pack.packers[2].pack(*q, *qd))
                except _NOT_NUMBERS:
                    e = math.nan
                if e == e:  # not NaN: the inputs passed the entry's checks
                    return e
            q, qd = _floats(q), _floats(qd)
        if type(q) is _NDARRAY and type(qd) is _NDARRAY and q.ndim == 1:
            try:
                e = jit.kinetic_energy_entry(model.kernel_pack.data, q, qd)
            except TypeError:
                e = math.nan
            if e == e:  # not NaN: the inputs passed the entry's checks
                return e
    q, qd = _state(model, q=q, qd=qd)
    if jit is not None:
        if q.ndim == 1:
            return jit.kinetic_energy_entry(model.kernel_pack.data, q, qd)
        e = np.empty(q.shape[0])
        jit.kinetic_energy_batch(*_compiled_batch_args(model, q, qd), e)
        return e
    if q.ndim == 1:
        return _kernels.kinetic_energy(*_plain_args(model, q, qd))
    return np.asarray(_kernels.kinetic_energy(*_vector_args(model, q, qd)), dtype=float)


def potential_energy(model: RobotModel, q) -> float:
    """``−Σ m_i gᵀ ^0P_{Ci}`` [J], payload included (zero at the base origin)."""
    q = _array(model, 'q', q, batch_ok=False)
    t = forward_kinematics(model, q)
    k = model.kernel_data()
    e = 0.0
    for i in range(model.dof):
        p = t[i, :3, :3] @ k[i, _kernels.CX:_kernels.CZ + 1] + t[i, :3, 3]
        e -= k[i, _kernels.MASS] * float(model.gravity @ p)
    return e
