"""
The joint-space dynamics: ``τ``, ``G``, ``V``, ``M``, friction, Coriolis, the energies.

Also contact torques and forward dynamics (doc/equations.md §3-§6, §9, §12.1).

The public names are those of :mod:`newton_euler_ros.dynamics`. A function marked
``@fast_path`` is its general path (the checks that name the argument and the joint, batches,
the plain kernels); its single-state fast path, one compiled call, is written out in front of
it from its row of :data:`newton_euler_ros.fast_paths.FAST_PATHS`.
"""

from __future__ import annotations

import numpy as np

from . import _backend
from . import _kernels
from .fast_paths import fast_path
from .kernel_inputs import as_floats
from .kernel_inputs import checked_array
from .kernel_inputs import checked_base
from .kernel_inputs import checked_contact
from .kernel_inputs import checked_state
from .kernel_inputs import compiled_batch_args
from .kernel_inputs import ext_row
from .kernel_inputs import id_row
from .kernel_inputs import kernel_ext
from .kernel_inputs import NDARRAY
from .kernel_inputs import no_contact
from .kernel_inputs import plain_args
from .kernel_inputs import SEQUENCES
from .kernel_inputs import vector_args
from .kernel_inputs import ZERO3
from .kinematics import forward_kinematics
from .kinematics import frames
from .model import RobotModel


def rnea_call(
    model: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, ext: np.ndarray
) -> np.ndarray:
    jit = _backend.compiled()
    if q.ndim == 1:
        if jit is not None:
            tau = np.empty(model.dof)
            jit.rnea(model.kernel_data(), np.cos(q), np.sin(q), q, qd, qdd, ext, tau)
            return tau
        tau = [0.0] * model.dof
        _kernels.rnea(*plain_args(model, q, qd, qdd), ext.tolist(), tau)
        return np.array(tau)
    if jit is not None:
        tau = np.empty(q.shape)
        batch = jit.rnea_batch if ext.ndim == 1 else jit.rnea_batch_rows
        batch(*compiled_batch_args(model, q, qd, qdd), ext, tau)
        return tau
    # vectorized: every per-joint quantity is a length-N array (joints along axis 0)
    tau = np.empty((model.dof, q.shape[0]))
    _kernels.rnea(*vector_args(model, q, qd, qdd), kernel_ext(ext), tau)
    return tau.T.copy()


def crba_call(model: RobotModel, q: np.ndarray) -> np.ndarray:
    jit = _backend.compiled()
    n = model.dof
    if q.ndim == 1:
        if jit is not None:
            m = np.empty((n, n))
            jit.crba(model.kernel_data(), np.cos(q), np.sin(q), q, m)
            return m
        m = [[0.0] * n for _ in range(n)]
        _kernels.crba(*plain_args(model, q), m)
        return np.array(m)
    if jit is not None:
        m = np.empty((q.shape[0], n, n))
        jit.crba_batch(*compiled_batch_args(model, q), m)
        return m
    m = np.empty((n, n, q.shape[0]))
    _kernels.crba(*vector_args(model, q), m)
    return np.moveaxis(m, 2, 0).copy()


def not_positive_definite() -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError('mass matrix is not positive definite')


def forward_call(model: RobotModel, q, qd, tau, ext) -> np.ndarray:
    """:func:`_kernels.forward_dynamics` on checked ``(n,)`` or ``(N, n)`` inputs."""
    jit = _backend.compiled()
    n = model.dof
    if q.ndim == 2:
        if jit is not None:
            qdd = np.empty(q.shape)
            rows = ext.ndim == 2  # a base moving per sample
            batch = jit.forward_dynamics_batch_rows if rows else jit.forward_dynamics_batch
            if not batch(*compiled_batch_args(model, q, qd, tau), ext, qdd):
                raise not_positive_definite()
            return qdd
        K, c, s, qt, qdt, taut = vector_args(model, q, qd, tau)
        m = np.empty((n, n, q.shape[0]))
        qdd = np.empty((n, q.shape[0]))
        _kernels.forward_dynamics(
            K, c, s, qt, qdt, np.zeros_like(qt), taut, kernel_ext(ext), m, qdd
        )
        if not (np.diagonal(m) > 0.0).all():
            raise not_positive_definite()
        return qdd.T.copy()
    if jit is not None:
        m = np.empty((n, n))
        qdd = np.empty(n)
        jit.forward_dynamics(
            model.kernel_data(), np.cos(q), np.sin(q), q, qd, np.zeros(n), tau, ext, m, qdd
        )
        if not (np.diagonal(m) > 0.0).all():
            raise not_positive_definite()
        return qdd
    K, c, s, ql, qdl, taul = plain_args(model, q, qd, tau)
    m = [[0.0] * n for _ in range(n)]
    qdd = [0.0] * n
    try:
        _kernels.forward_dynamics(K, c, s, ql, qdl, [0.0] * n, taul, ext.tolist(), m, qdd)
    except ZeroDivisionError:
        raise not_positive_definite() from None
    if not all(m[i][i] > 0.0 for i in range(n)):
        raise not_positive_definite()
    return np.array(qdd)


@fast_path
def inverse_dynamics(
    model: RobotModel,
    q,
    qd,
    qdd,
    *,
    gravity: bool = True,
    friction: bool = True,
    contact=None,
    base=None,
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
    :func:`friction_torques` (``qdd`` drives its breakaway look-ahead), in the same kernel.

    ``base = (angular_velocity, angular_acceleration, linear_acceleration)``: the motion of
    the root frame {0} (a mobile, tilting or shaking mount), each a 3-vector in {0}'s
    components [rad/s, rad/s², m/s²], ``linear_acceleration`` that of {0}'s origin with
    gravity excluded (the model's gravity still applies, unless ``gravity=False``): Craig's
    ``ω_0``, ``ω̇_0`` and ``v̇_0 = linear_acceleration − g`` (doc/equations.md §4.5). None: a
    fixed base. For a batch each part may be ``(N, 3)`` (one per sample) or ``(3,)`` (all).

    ``q, qd, qdd``: shape ``(n,)`` or ``(N, n)``. Returns ``τ`` of the same shape.
    """
    jit = _backend.compiled()
    if jit is not None and contact is None and base is not None:
        tau = moving_base_rnea(jit, model, q, qd, qdd, id_row(gravity, friction), base)
        if tau is not None:
            return tau
    rubbing = friction and model.kernel_pack.has_friction
    q, qd, qdd = checked_state(model, q=q, qd=qd, qdd=qdd)
    force, torque, more = checked_contact(model, contact)
    moving = checked_base(base, q.shape[0] if q.ndim == 2 else None)
    g = model.gravity if gravity else ZERO3
    ext = ext_row(g, force, torque, moving, more, model.friction if rubbing else None)
    return rnea_call(model, q, qd, qdd, ext)


def moving_base_rnea(jit, model: RobotModel, q, qd, qdd, row: int, base):
    """
    ``τ`` of a moving base in one compiled call, or None for the general path to check.

    For 1-D arrays ``q, qd, qdd`` and a base of three 3-vectors (arrays, lists or tuples):
    3.3 us a call on the Panda, against 27-39 us through the general path's checks and
    ``ext`` row (measured, best of 51 repeats on a loaded machine).
    """
    if type(q) is not NDARRAY or type(qd) is not NDARRAY or type(qdd) is not NDARRAY:
        return None
    if type(base) not in SEQUENCES or len(base) != 3:
        return None
    w, dw, a = (as_floats(x) for x in base)
    if type(w) is not NDARRAY or type(dw) is not NDARRAY or type(a) is not NDARRAY:
        return None
    pack = model.kernel_pack
    tau = np.empty(pack.dof)
    try:
        ok = jit.rnea_moving_entry(pack.data, row, q, qd, qdd, w, dw, a, tau)
    except TypeError:  # not 1-D float arrays
        return None
    return tau if ok else None


@fast_path
def gravity_torques(model: RobotModel, q) -> np.ndarray:
    """
    ``G(Θ)``: RNEA with ``Θ̇ = Θ̈ = 0`` and gravity on.

    Payload included, no contact, no friction.
    """
    (q,) = checked_state(model, q=q)
    z = np.zeros_like(q)
    ext = ext_row(model.gravity, ZERO3, ZERO3, None, no_contact(model))
    return rnea_call(model, q, z, z, ext)


@fast_path
def velocity_torques(model: RobotModel, q, qd) -> np.ndarray:
    """``V(Θ, Θ̇)``: Coriolis and centrifugal torques, RNEA with ``Θ̈ = 0`` and gravity off."""
    q, qd = checked_state(model, q=q, qd=qd)
    ext = ext_row(ZERO3, ZERO3, ZERO3, None, no_contact(model))
    return rnea_call(model, q, qd, np.zeros_like(q), ext)


def contact_torques(model: RobotModel, q, contact=None) -> np.ndarray:
    """Joint torques that hold the contact wrench: ``τ = Jᵀ F`` (tool-frame J, F = [f; n])."""
    (q,) = checked_state(model, q=q)
    force, torque, more = checked_contact(model, contact)
    z = np.zeros_like(q)
    return rnea_call(model, q, z, z, ext_row(ZERO3, force, torque, None, more))


@fast_path
def mass_matrix(model: RobotModel, q) -> np.ndarray:
    """
    ``M(Θ)``, n×n symmetric positive definite, by the composite-rigid-body method.

    Column j equals RNEA with ``Θ̇ = 0``, gravity off, ``Θ̈ = e_j`` (doc/equations.md §6.2); the
    tests check both. ``q`` of shape ``(N, n)`` gives ``(N, n, n)``.
    """
    (q,) = checked_state(model, q=q)
    return crba_call(model, q)


def friction_of(model: RobotModel, qd: np.ndarray, qdd) -> np.ndarray:
    """
    :func:`_kernels.joint_friction` of checked ``(n,)`` or ``(N, n)`` arrays, every joint at once.

    ``qdd`` None: no look-ahead (``θ̈ = 0``).
    """
    f = model.friction
    columns = model.kernel_data()[:model.dof].T  # the coefficients of every joint as rows
    qdd = 0.0 if qdd is None else qdd
    return _kernels.joint_friction(columns, qd, qdd, f.velocity_threshold, f.breakaway_lookahead)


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
        q, qd = checked_state(model, q=q, qd=qd)
    else:
        q, qd, qdd = checked_state(model, q=q, qd=qd, qdd=qdd)
    return friction_of(model, qd, qdd)


def coriolis_centrifugal(model: RobotModel, q) -> tuple[np.ndarray, np.ndarray]:
    """
    ``(B(Θ), C(Θ))`` of the configuration-space form ``V = B [Θ̇Θ̇] + C [Θ̇²]``.

    ``[Θ̇Θ̇] = [θ̇1θ̇2, θ̇1θ̇3, …, θ̇_{n−1}θ̇_n]`` (that order), so ``B`` is n × n(n−1)/2 and
    ``C`` is n × n. V is quadratic in Θ̇: ``C[:, j] = V(e_j)``, and
    ``B[:, (j,k)] = V(e_j + e_k) − V(e_j) − V(e_k)``.
    """
    q = checked_array(model, 'q', q, batch_ok=False)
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


@fast_path
def coriolis_matrix(model: RobotModel, q, qd) -> np.ndarray:
    """
    ``C(Θ, Θ̇)``, n×n: ``C Θ̇ = V(Θ, Θ̇)`` and ``Ṁ = C + Cᵀ`` (``Ṁ − 2C`` skew-symmetric).

    The Christoffel-symbol factorisation (``C_ij = Σ_k Γ_ijk θ̇_k``), the matrix Pinocchio's
    ``computeCoriolisMatrix`` returns; computed from composite link inertias, their rates
    and momenta in one pass (:func:`newton_euler_ros._kernels.coriolis`), O(n²).
    ``(N, n)`` inputs give ``(N, n, n)``.
    """
    jit = _backend.compiled()
    q, qd = checked_state(model, q=q, qd=qd)
    n = model.dof
    if jit is not None:
        c = np.empty(q.shape + (n,))
        if q.ndim == 1:
            jit.coriolis_entry(model.kernel_pack.data, q, qd, c)
        else:
            jit.coriolis_batch(*compiled_batch_args(model, q, qd), c)
        return c
    if q.ndim == 2:
        K, cq, sq, qt, qdt = vector_args(model, q, qd)
        f = np.zeros((len(K), _kernels.FRAME_WIDTH, q.shape[0]))
        c = np.empty((n, n, q.shape[0]))
        _kernels.forward_kinematics(K, cq, sq, qt, f)
        _kernels.coriolis(K, cq, sq, qt, qdt, f, c)
        return np.moveaxis(c, 2, 0).copy()
    c = [[0.0] * n for _ in range(n)]
    _kernels.coriolis(*plain_args(model, q, qd), frames(model, q).tolist(), c)
    return np.array(c)


@fast_path
def forward_dynamics(
    model: RobotModel, q, qd, tau, *, contact=None, friction: bool = True, base=None
) -> np.ndarray:
    """
    ``Θ̈`` from ``τ`` (the simulation problem): solves ``M Θ̈ = τ − (V + G + F + Jᵀ F_c)``.

    One compiled kernel: RNEA with ``Θ̈ = 0`` for the bias, the composite-rigid-body ``M`` and
    an ``L D Lᵀ`` (square-root-free Cholesky) solve, never the inverse of ``M``. Batches of
    shape ``(N, n)`` work. ``np.linalg.LinAlgError`` if ``M`` is not positive definite.

    ``base``: the root frame's motion as for :func:`inverse_dynamics`; it changes the bias
    (``V + G`` become those of the moving base), never ``M``.
    """
    q, qd, tau = checked_state(model, q=q, qd=qd, tau=tau)
    force, torque, more = checked_contact(model, contact)
    if friction and model.kernel_pack.has_friction:
        tau = tau - friction_of(model, qd, None)
    moving = checked_base(base, q.shape[0] if q.ndim == 2 else None)
    return forward_call(model, q, qd, tau, ext_row(model.gravity, force, torque, moving, more))


@fast_path
def kinetic_energy(model: RobotModel, q, qd):
    """``½ Θ̇ᵀ M(Θ) Θ̇`` [J], one outward pass over the links (``(N, n)`` gives ``(N,)``)."""
    jit = _backend.compiled()
    q, qd = checked_state(model, q=q, qd=qd)
    if jit is not None:
        if q.ndim == 1:
            return jit.kinetic_energy_entry(model.kernel_pack.data, q, qd)
        e = np.empty(q.shape[0])
        jit.kinetic_energy_batch(*compiled_batch_args(model, q, qd), e)
        return e
    if q.ndim == 1:
        return _kernels.kinetic_energy(*plain_args(model, q, qd))
    return np.asarray(_kernels.kinetic_energy(*vector_args(model, q, qd)), dtype=float)


def potential_energy(model: RobotModel, q) -> float:
    """``−Σ m_i gᵀ ^0P_{Ci}`` [J], payload included (zero at the base origin)."""
    q = checked_array(model, 'q', q, batch_ok=False)
    t = forward_kinematics(model, q)
    k = model.kernel_data()
    e = 0.0
    for i in range(model.dof):
        p = t[i, :3, :3] @ k[i, _kernels.CX:_kernels.CZ + 1] + t[i, :3, 3]
        e -= k[i, _kernels.MASS] * float(model.gravity @ p)
    return e
