"""
The parameter vector ``π`` of a model and the joint-torque regressor ``Y`` with ``τ = Y π``.

``π`` has ``13 n`` entries (doc/equations.md §11.2): for each link in joint
order the 10 values ``[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` (centre of mass
``c`` in the joint frame {i}, inertia about the ORIGIN of {i}, axes of {i}; the payload merged
into the last link), then ``armature`` (n), ``viscous`` (n) and ``coulomb`` (n).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _backend
from .. import _kernels
from .. import dynamics
from ..model import ModelError
from ..model import RobotModel

__all__ = [
    'LINK_PARAMETERS',
    'LINK_PARAMETER_NAMES',
    'parameter_count',
    'link_columns',
    'armature_columns',
    'viscous_columns',
    'coulomb_columns',
    'parameter_vector',
    'parameter_names',
    'model_from_parameter_vector',
    'regressor',
    'link_parameters',
]

LINK_PARAMETERS = _kernels.LINK_PARAMETERS
_NDARRAY = np.ndarray
#: name suffixes of a link's 10 entries, in the order of the kernel columns P_M..P_IZZ
LINK_PARAMETER_NAMES = ('m', 'mcx', 'mcy', 'mcz', 'Ixx', 'Ixy', 'Iyy', 'Ixz', 'Iyz', 'Izz')
#: per-joint entries after the link blocks, in this order
JOINT_PARAMETER_NAMES = ('armature', 'viscous', 'coulomb')


def parameter_count(n: int) -> int:
    """Length of ``π`` for ``n`` joints: ``13 n``."""
    return (LINK_PARAMETERS + len(JOINT_PARAMETER_NAMES)) * n


def link_columns(n: int, i: int | None = None) -> np.ndarray:
    """
    Return the indices of link ``i``'s 10 entries in ``π``.

    All links' entries for ``i=None``.
    """
    if i is None:
        return np.arange(LINK_PARAMETERS * n)
    return np.arange(LINK_PARAMETERS * i, LINK_PARAMETERS * (i + 1))


def armature_columns(n: int) -> np.ndarray:
    return np.arange(_kernels.J_ARMATURE * n, (_kernels.J_ARMATURE + 1) * n)


def viscous_columns(n: int) -> np.ndarray:
    return np.arange(_kernels.J_VISCOUS * n, (_kernels.J_VISCOUS + 1) * n)


def coulomb_columns(n: int) -> np.ndarray:
    return np.arange(_kernels.J_COULOMB * n, (_kernels.J_COULOMB + 1) * n)


def link_parameters(mass: float, com, inertia_com) -> np.ndarray:
    """
    Return the 10 link parameters of a body.

    ``[m, m·c, I_o]`` (10 values) of a body from its mass, centre of mass and inertia about
    the centre of mass: ``I_o = I_C + m (|c|² 1 − c cᵀ)`` (parallel axes).
    """
    c = np.asarray(com, dtype=float)
    i_o = np.asarray(inertia_com, dtype=float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    h = mass * c
    return np.array(
        [
            mass,
            h[0],
            h[1],
            h[2],
            i_o[0, 0],
            i_o[0, 1],
            i_o[1, 1],
            i_o[0, 2],
            i_o[1, 2],
            i_o[2, 2],
        ]
    )


def _body(key: str, values: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Inverse of :func:`link_parameters`: ``(mass, com, inertia about the com)``."""
    m = float(values[_kernels.P_M])
    h = np.array(values[_kernels.P_MCX:_kernels.P_MCZ + 1], dtype=float)
    v = values
    i_o = np.array(
        [
            [v[_kernels.P_IXX], v[_kernels.P_IXY], v[_kernels.P_IXZ]],
            [v[_kernels.P_IXY], v[_kernels.P_IYY], v[_kernels.P_IYZ]],
            [v[_kernels.P_IXZ], v[_kernels.P_IYZ], v[_kernels.P_IZZ]],
        ],
        dtype=float,
    )
    scale = max(1.0, float(np.max(np.abs(values))))
    if m < 0.0:
        raise ModelError(f'{key}.m', f'negative mass {m:.6g}')
    if m <= 1e-12 * scale:
        if np.max(np.abs(h)) > 1e-12 * scale:
            raise ModelError(
                f'{key}.m', f'mass {m:.6g} with a first moment {h.tolist()}: no centre of mass'
            )
        return 0.0, np.zeros(3), i_o
    c = h / m
    return m, c, i_o - (h @ h * np.eye(3) - np.outer(h, h)) / m


def _payload_parameters(model: RobotModel, i: int) -> np.ndarray:
    """
    Return the ``[m, m·c, I_o]`` in frame {i} of the payloads of the tips on joint i.

    That is what link i's entries include (zero when no tip's payload is on it).
    """
    out = np.zeros(10)
    for joint, r, p, pay, _ in model.tip_frames():
        if joint == i:
            out += link_parameters(pay.mass, r @ pay.com + p, r @ pay.inertia @ r.T)
    return out


def parameter_vector(model: RobotModel) -> np.ndarray:
    """``π`` of ``model`` (13 n values; see the module docstring)."""
    n = model.dof
    k = model.kernel_data()
    out = np.empty(parameter_count(n))
    for i in range(n):
        com = k[i, _kernels.CX:_kernels.CZ + 1]
        six = k[i, _kernels.IXX:_kernels.IYZ + 1]
        out[link_columns(n, i)] = link_parameters(k[i, _kernels.MASS], com, _tensor(six))
    out[armature_columns(n)] = model.armature
    out[viscous_columns(n)] = model.friction.viscous
    out[coulomb_columns(n)] = model.friction.coulomb
    return out


def _tensor(six) -> np.ndarray:
    xx, yy, zz, xy, xz, yz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def parameter_names(model: RobotModel) -> tuple:
    """
    Return a name per entry of ``π``.

    The names are ``<joint>.m``, ``<joint>.mcx``, ..., ``<joint>.armature``.
    """
    joints = model.joint_names
    names = [f'{j}.{p}' for j in joints for p in LINK_PARAMETER_NAMES]
    names += [f'{j}.{p}' for p in JOINT_PARAMETER_NAMES for j in joints]
    return tuple(names)


def model_from_parameter_vector(model: RobotModel, pi) -> RobotModel:
    """
    Return the model with the link inertials, armature, viscous and Coulomb friction of ``pi``.

    Inverse of :func:`parameter_vector`: the payload of ``model`` is kept and taken out of the
    last link's entries; the static friction level is set to the Coulomb level (the level the
    regressor's Coulomb column models); a DH description gets the new inertials, so that
    :func:`newton_euler_ros.parameters.model_parameters` writes a params file of the result.
    Raises :class:`ModelError` naming the entry when a link is not a physical body (mass < 0,
    a first moment without mass, an inertia that is not positive semi-definite) or a joint
    coefficient is negative.
    """
    n = model.dof
    pi = np.asarray(pi, dtype=float).reshape(-1)
    if pi.size != parameter_count(n):
        raise ModelError('pi', f'expected {parameter_count(n)} values, got {pi.size}')
    if not np.isfinite(pi).all():
        raise ModelError('pi', 'non-finite value')
    joints = []
    for i, joint in enumerate(model.joints):
        values = pi[link_columns(n, i)] - _payload_parameters(model, i)
        mass, com, inertia = _body(f'robot.{joint.name}', values)
        joints.append(joint.replace(mass=mass, com=com, inertia=inertia))
    coulomb = pi[coulomb_columns(n)]
    new = dataclasses.replace(  # tool, payloads, contacts, tips and the tree kept
        model,
        joints=tuple(joints),
        description=_description(model.description, joints),
        warnings=(),
        armature=pi[armature_columns(n)],
    )
    return new.with_friction(viscous=pi[viscous_columns(n)], coulomb=coulomb, static=coulomb)


def _description(description, joints):
    """
    Return the description with the new inertials.

    The prior's description with the new inertials in its DH rows (so that
    :func:`newton_euler_ros.parameters.model_parameters` writes them); other descriptions
    (URDF) are kept as they are: they describe the geometry, the joints hold the inertials.
    """
    from ..parameters import dh_links

    if isinstance(description, dict) and description.get('convention') in ('modified', 'standard'):
        return {**description, 'links': dh_links(joints, description)}
    return description


# ---------------------------------------------------------------------------- regressor
def _gravity_ext(model: RobotModel) -> np.ndarray:
    ext = np.zeros(_kernels.EXT_WIDTH)
    ext[_kernels.G_X:_kernels.G_Z + 1] = model.gravity
    return ext


def _regressor(model: RobotModel, q, qd, qdd) -> np.ndarray:
    """
    Return ``Y`` of checked ``(n,)`` or ``(N, n)`` inputs (compiled, plain or vectorized).

    The kernels :func:`_kernels.regressor` (link columns) and :func:`_kernels.joint_columns`
    write into a zeroed full-width array in place (copying a separate link block cost more
    than the kernel itself: 15 against 5 us per Panda sample).
    """
    n = model.dof
    width = parameter_count(n)
    f = model.friction
    vt, lookahead = f.velocity_threshold, f.breakaway_lookahead
    jit = _backend.compiled()
    if jit is not None:
        y = np.zeros(q.shape[:-1] + (n, width))
        if q.ndim == 1:
            jit.regressor_entry(model.kernel_pack.data, q, qd, qdd, vt, lookahead, y)
        else:
            args = dynamics.compiled_batch_args(model, q, qd, qdd)
            jit.regressor_batch(*args, _gravity_ext(model), vt, lookahead, y)
        return y
    coulomb = _kernels.coulomb_signal(qd, qdd, vt, lookahead)
    ext = _gravity_ext(model)
    if q.ndim == 1:
        y = [[0.0] * width for _ in range(n)]
        K, c, s, ql, qdl, qddl = dynamics.plain_args(model, q, qd, qdd)
        _kernels.regressor(K, c, s, ql, qdl, qddl, ext.tolist(), y)
        _kernels.joint_columns(qdl, qddl, coulomb.tolist(), y)
        return np.array(y)
    # vectorized: each per-joint quantity is a length-N array
    y = np.zeros((n, width, q.shape[0]))
    K, c, s, qt, qdt, qddt = dynamics.vector_args(model, q, qd, qdd)
    _kernels.regressor(K, c, s, qt, qdt, qddt, ext, y)
    _kernels.joint_columns(qdt, qddt, coulomb.T, y)
    return np.moveaxis(y, 2, 0).copy()


def coulomb_signal(model: RobotModel, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """
    Return the Coulomb column of the friction regressor.

    ``∂τ_f/∂coulomb``: ``sgn(q̇)`` outside the velocity band, the model's zero-velocity
    ramp ``clip(u / velocity_threshold, −1, 1)`` inside it (static level = Coulomb level);
    :func:`_kernels.coulomb_signal` with the model's friction constants.
    """
    f = model.friction
    return _kernels.coulomb_signal(qd, qdd, f.velocity_threshold, f.breakaway_lookahead)


def regressor(model: RobotModel, q, qd, qdd) -> np.ndarray:
    """
    ``Y`` with ``Y @ parameter_vector(model) == inverse_dynamics(model, q, qd, qdd)``.

    Exact to round-off with gravity on, no contact wrench and friction whose static level
    equals the Coulomb level. Shape ``(n, 13 n)`` for one state, ``(N, n, 13 n)`` for a batch
    ``(N, n)``. Columns: the link blocks (the scalar kernel ``_kernels.regressor``), then
    ``diag(q̈)`` (armature), ``diag(q̇)`` (viscous), ``diag(sgn q̇)`` (Coulomb).
    """
    jit = _backend.compiled()
    # fast path: one compiled call, checks included (see dynamics.inverse_dynamics); the
    # general path's input checks alone cost 5 us, more than the kernel (measured)
    if (
        jit is not None
        and type(q) is _NDARRAY
        and type(qd) is _NDARRAY
        and type(qdd) is _NDARRAY
        and q.ndim == 1
    ):
        pack = model.kernel_pack
        y = np.zeros((pack.dof, parameter_count(pack.dof)))
        f = model.friction
        try:
            ok = jit.regressor_entry(
                pack.data, q, qd, qdd, f.velocity_threshold, f.breakaway_lookahead, y
            )
        except TypeError:  # not 1-D float arrays: the general path below
            ok = False
        if ok:
            return y
    q, qd, qdd = dynamics.checked_state(model, q=q, qd=qd, qdd=qdd)
    return _regressor(model, q, qd, qdd)
