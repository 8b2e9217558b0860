"""
Wrist force/torque sensor compensation: the tool's own load taken out of the measured wrench.

A sensor between the arm's last link and a tool measures what the tool side exerts on it (the
convention F/T drivers publish): the tool's weight, its inertial wrench from the arm's motion,
whatever the environment does to the tool, and a constant offset (the bias). This module
computes the tool's load from the chain's kinematics (:func:`tool_load`), removes bias and load
(:func:`compensate`), sets the bias at any pose (:func:`bias_from_window`) and identifies the
tool's mass and centre of mass from static poses (:func:`identify_tool`). ROS-free; the maths
is in doc/equations.md ("Wrist force/torque sensor") and doc/mounting.md.

Frames and units
----------------
* The sensor frame {S} is fixed in the tool frame {n+1} (:class:`SensorMount`): for a URDF
  model the tool frame is the tip link's frame; default: {S} is the tool frame.
* Wrenches are 6-vectors ``[fx, fy, fz, tx, ty, tz]`` [N, N·m] in sensor axes, moment about
  the sensor origin (the layout of ``geometry_msgs/Wrench``); batches are ``(N, 6)``.
* The tool (:class:`Tool`) is one rigid body beyond the sensor: mass [kg], centre of mass [m]
  in sensor axes, inertia [kg·m²] about the centre of mass in sensor axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field
import math

import numpy as np

from . import _backend
from . import _kernels
from . import dynamics
from . import inertia as _inertia
from .identification.payload import distinct_directions
from .identification.payload import MAX_COM_STD
from .identification.payload import MAX_CONDITION
from .identification.payload import orientation_subsample
from .identification.payload import PayloadError
from .identification.payload import significance
from .kernel_inputs import checked_base
from .model import finite_float
from .model import finite_vec
from .model import ModelError
from .model import RobotModel
from .transforms import rpy_matrix

__all__ = [
    'SensorMount',
    'Tool',
    'SensorMotion',
    'ToolEstimate',
    'sensor_motion',
    'tool_load',
    'compensate',
    'bias_from_window',
    'identify_tool',
    'MIN_TOOL_ORIENTATIONS',
]

#: distinct directions of gravity in the sensor frame the tool identification needs: two
#: determine the mass and the force bias, the moment ``c × m g`` leaves ``m c`` along ``g``
#: free at each pose, so a third direction off the first two's difference fixes it
MIN_TOOL_ORIENTATIONS = 3
_FORCE = slice(0, 3)
_TORQUE = slice(3, 6)
#: the static parameters [m, m c, b_f, b_t] of :func:`identify_tool`
_PARAMETERS = 10
_MASS = 0
_FIRST_MOMENT = slice(1, 4)
_MASS_AND_MOMENT = slice(0, 4)
_BIAS = slice(4, 10)


@dataclass(frozen=True, eq=False)
class SensorMount:
    """
    The sensor frame {S} in the tool frame {n+1}: ``rotation = ^TR_S``, ``translation = ^TP_S``.

    Build it from URDF-style ``xyz``/``rpy`` with :meth:`from_xyz_rpy`; the default is the
    tool frame itself.
    """

    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: the sensor origin from the tool origin in sensor axes, ``^TR_Sᵀ ^TP_S`` (derived)
    offset: np.ndarray = field(init=False, repr=False)
    offset_components: tuple = field(init=False, repr=False)

    def __post_init__(self):
        r = np.array(self.rotation, dtype=float)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise ModelError('ft_sensor.rpy', 'expected a finite 3x3 rotation matrix')
        if np.max(np.abs(r @ r.T - np.eye(3))) > 1e-9 or np.linalg.det(r) < 0.0:
            raise ModelError('ft_sensor.rpy', 'not a proper rotation (R Rᵀ ≠ I or det < 0)')
        object.__setattr__(self, 'rotation', _read_only(r))
        p = finite_vec('ft_sensor.xyz', self.translation, 3)
        object.__setattr__(self, 'translation', _read_only(p))
        object.__setattr__(self, 'offset', _read_only(r.T @ p))
        object.__setattr__(self, 'offset_components', tuple(self.offset.tolist()))

    @classmethod
    def from_xyz_rpy(cls, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> 'SensorMount':
        """Mount at ``xyz`` [m] turned by URDF roll-pitch-yaw ``rpy`` [rad], in the tool frame."""
        return cls(rpy_matrix(finite_vec('ft_sensor.rpy', rpy, 3)), xyz)


@dataclass(frozen=True, eq=False)
class Tool:
    """The rigid body beyond the sensor: mass [kg], com [m] and inertia about it, sensor axes."""

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    #: ``com`` and ``inertia`` as floats (derived; the per-message arithmetic uses them)
    com_components: tuple = field(init=False, repr=False)
    inertia_components: tuple = field(init=False, repr=False)
    _row: tuple | None = field(init=False, repr=False, default=None)  # (mount, sensor_row)

    def __post_init__(self):
        m = finite_float('tool.mass', self.mass)
        if m < 0.0:
            raise ModelError('tool.mass', f'negative mass {m}')
        object.__setattr__(self, 'mass', m)
        object.__setattr__(self, 'com', _read_only(finite_vec('tool.com', self.com, 3)))
        try:  # 3x3 or the six entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]
            tensor, _ = _inertia.check(self.inertia, name='tool.inertia')
        except (TypeError, ValueError) as exc:
            raise ModelError('tool.inertia', str(exc).split(': ', 1)[-1]) from None
        object.__setattr__(self, 'inertia', _read_only(tensor))
        object.__setattr__(self, 'com_components', tuple(self.com.tolist()))
        object.__setattr__(self, 'inertia_components', tuple(map(tuple, tensor.tolist())))

    def sensor_row(self, mount: SensorMount) -> np.ndarray:
        """Return :func:`sensor_row` of this tool beyond ``mount`` (kept for the last mount)."""
        kept = self._row
        if kept is None or kept[0] is not mount:
            kept = (mount, sensor_row(mount, self))
            object.__setattr__(self, '_row', kept)
        return kept[1]

    @classmethod
    def from_payload(cls, model: RobotModel, mount: SensorMount) -> 'Tool':
        """
        Return the model's payload (tool frame) as the tool beyond ``mount`` (sensor frame).

        ``c_S = ^TR_Sᵀ (c_T − ^TP_S)``, ``I_S = ^TR_Sᵀ I_T ^TR_S``.
        """
        r, p = mount.rotation, mount.translation
        pay = model.payload
        return cls(pay.mass, r.T @ (pay.com - p), r.T @ pay.inertia @ r)


@dataclass(frozen=True, eq=False)
class SensorMotion:
    """
    The sensor frame's motion, sensor axes; arrays ``(3,)`` or ``(N, 3)`` for a batch.

    ``gravity``: the model's gravity [m/s²]; ``angular_velocity`` ω [rad/s],
    ``angular_acceleration`` ω̇ [rad/s²], ``linear_acceleration`` the sensor origin's
    acceleration [m/s²] (gravity excluded).
    """

    gravity: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    linear_acceleration: np.ndarray


@dataclass(frozen=True, eq=False)
class ToolEstimate:
    """
    The tool's mass and centre of mass (sensor frame) and the sensor's bias, with standard errors.

    ``bias``: the wrench the sensor reads with nothing attached and nothing touching
    (``[f; t]``, sensor frame); ``condition_number`` of the column-scaled regressor;
    ``orientations``: distinct directions of gravity in the sensor frame; ``rms``: of the
    wrench residual.
    """

    mass: float
    com: np.ndarray
    bias: np.ndarray
    mass_std: float
    com_std: np.ndarray
    bias_std: np.ndarray
    condition_number: float
    samples: int
    orientations: int
    rms: float

    @property
    def tool(self) -> Tool:
        """Return the estimate as a point-mass :class:`Tool` (the inertia is not identified)."""
        return Tool(self.mass, self.com)

    def summary(self) -> str:
        """One line with the values and their standard errors."""
        c, cs = self.com * 1e3, self.com_std * 1e3
        return (
            f'mass {self.mass:.4g} ± {self.mass_std:.2g} kg, com [{c[0]:.1f}, {c[1]:.1f}, '
            f'{c[2]:.1f}] ± [{cs[0]:.1f}, {cs[1]:.1f}, {cs[2]:.1f}] mm (sensor frame), '
            f'{self.samples} samples, {self.orientations} orientations '
            f'(cond {self.condition_number:.3g})'
        )


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _finite_rows(name: str, value, width: int, count: int | None = None) -> np.ndarray:
    """Return ``value`` as finite ``(width,)`` or ``(N, width)`` floats; ModelError naming it."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(name, f'expected numbers, got {type(value).__name__}') from None
    if a.ndim not in (1, 2) or a.shape[-1] != width:
        raise ModelError(name, f'expected shape ({width},) or (N, {width}), got {a.shape}')
    if count is not None and (a.shape[0] if a.ndim == 2 else None) != count:
        raise ModelError(name, f'expected {count} rows (one per sample), got shape {a.shape}')
    bad = ~np.isfinite(a)
    if bad.any():
        where = f' (sample {int(np.argwhere(bad)[0][0])})' if a.ndim == 2 else ''
        raise ModelError(name, f'non-finite value{where}')
    return a


def _state(model: RobotModel, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check ``(q, q̇, q̈)`` (one shape for all); a ``None`` rate becomes zeros (static)."""
    single = (model.dof,)
    if all(type(x) is np.ndarray and x.shape == single for x in (q, qd, qdd)):
        # one state of float arrays (the node's per-message call): one finiteness check for
        # all three, 2 us against 9 us for the checks below; those name what is wrong
        if q.dtype == qd.dtype == qdd.dtype == np.float64:
            if np.isfinite(np.concatenate((q, qd, qdd))).all():
                return q, qd, qdd
    q = _finite_rows('q', q, model.dof)
    count = q.shape[0] if q.ndim == 2 else None
    out = [q]
    for name, x in (('qd', qd), ('qdd', qdd)):
        if x is None:
            out.append(np.zeros_like(q))
            continue
        x = _finite_rows(name, x, model.dof, count)
        if x.shape != q.shape:
            raise ModelError(name, f'expected the shape of q {q.shape}, got {x.shape}')
        out.append(x)
    return out[0], out[1], out[2]


# Vectors below are 3 components, each a float (one state) or an (N,) array (a batch): the same
# arithmetic serves both, and one state costs a few microseconds of float arithmetic where
# numpy's per-call overhead on 3-vectors (np.cross: ~15 us) would cost hundreds.
def _cross(a, b) -> tuple:
    ax, ay, az = a
    bx, by, bz = b
    return (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)


def _add(a, b) -> tuple:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b) -> tuple:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scaled(k, a) -> tuple:
    return (k * a[0], k * a[1], k * a[2])


def _times(matrix, a) -> tuple:
    """``matrix @ a`` for a constant 3×3 ``matrix`` (nested floats)."""
    return tuple(row[0] * a[0] + row[1] * a[1] + row[2] * a[2] for row in matrix)


_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


def sensor_row(mount: SensorMount, tool: Tool) -> np.ndarray:
    """Return the kernels' row of ``tool`` beyond ``mount`` (layout ``S_*``, read-only)."""
    row = np.zeros(_kernels.SENSOR_WIDTH)
    row[_kernels.S_R00:_kernels.S_R22 + 1] = mount.rotation.reshape(-1)
    row[_kernels.S_RX:_kernels.S_RZ + 1] = mount.offset
    row[_kernels.S_MASS] = tool.mass
    row[_kernels.S_CX:_kernels.S_CZ + 1] = tool.com
    i = tool.inertia
    row[_kernels.S_IXX:_kernels.S_IYZ + 1] = (
        i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]
    )
    row.setflags(write=False)
    return row


def _base(base):
    """Return ``base`` as three float 3-vectors (None: zeros); ModelError naming the part."""
    if base is None:
        return _ZERO3, _ZERO3, _ZERO3
    if type(base) in (tuple, list) and len(base) == 3 and all(
        type(x) is np.ndarray and x.shape == (3,) and x.dtype == np.float64 for x in base
    ):
        return base  # checked for finite values by the kernel (False: the checks below)
    try:
        return checked_base(base, None)
    except ValueError as exc:
        raise ModelError('base', str(exc)) from None


def _one_load(model: RobotModel, row: np.ndarray, q, qd, qdd, base) -> np.ndarray | None:
    """
    :func:`tool_load` of one state in one kernel call (``tool_load_entry``), None: not so.

    The outward recursion's motion of the tool frame and the tool's Newton-Euler in scalar
    arithmetic: 3.4 us (compiled) against 37-45 us for the forward kinematics, ``J`` and
    ``J̇`` of the general form and 11 us for its finiteness check alone (the kernel checks)
    (Panda, loaded 2-core machine, timeit). Only float64 1-D arrays of the model's length
    take it; anything else (or a non-finite value) takes the general path, whose checks
    name the input.
    """
    n = model.dof
    for x in (q, qd, qdd):
        if type(x) is not np.ndarray or x.shape != (n,) or x.dtype != np.float64:
            return None
    w, dw, a = _base(base)
    jit = _backend.compiled()
    kernels = _kernels if jit is None else jit
    wrench = np.empty(6)
    ok = kernels.tool_load_entry(
        model.kernel_pack.data, dynamics.ID_ROW, q, qd, qdd, w, dw, a, row, wrench
    )
    return wrench if ok else None


def _motion(model: RobotModel, mount: SensorMount, q, qd, qdd) -> list:
    """
    ``[g, ω, ω̇, v̇_S]`` in sensor axes, each 3 components (floats, or ``(N,)`` for a batch).

    ``qd`` and ``qdd`` ``None``: static (zeros, no Jacobian computed).
    """
    static = qd is None and qdd is None
    q, qd, qdd = _state(model, q, qd, qdd)
    if q.ndim == 1:  # one state: 1-D products (the batch form's broadcasting costs ~30 us)
        rotation = dynamics.forward_kinematics(model, q)[-1, :3, :3] @ mount.rotation
        if static:
            world = model.gravity[None]
        else:
            j = dynamics.jacobian(model, q, frame='base')
            acceleration = j @ qdd + dynamics.jacobian_derivative(model, q, qd, 'base') @ qd
            twist = j[_TORQUE] @ qd
            world = np.concatenate(
                (model.gravity, twist, acceleration[_TORQUE], acceleration[_FORCE])
            ).reshape(4, 3)
    else:
        rotations = [dynamics.forward_kinematics(model, qi)[-1, :3, :3] for qi in q]
        rotation = np.array(rotations) @ mount.rotation
        world = np.empty(q.shape[:-1] + ((1,) if static else (4,)) + (3,))
        world[:, 0, :] = model.gravity
        if not static:
            j = dynamics.jacobian(model, q, frame='base')
            jd = dynamics.jacobian_derivative(model, q, qd, frame='base')
            # base-frame twist and its rate: [v; ω] = J Θ̇, [v̇; ω̇] = J Θ̈ + J̇ Θ̇
            world[:, 1, :] = (j[:, _TORQUE, :] @ qd[..., None])[..., 0]
            acceleration = (j @ qdd[..., None] + jd @ qd[..., None])[..., 0]
            world[:, 2, :] = acceleration[:, _TORQUE]
            world[:, 3, :] = acceleration[:, _FORCE]
    # rows of world vectors times ^0R_S: their components in sensor axes
    local = world @ rotation
    vectors = local.tolist() if q.ndim == 1 else list(np.moveaxis(local, 0, -1))
    if static:
        zero = (0.0, 0.0, 0.0)
        return [vectors[0], zero, zero, zero]
    gravity, w, wd, a = vectors
    # the sensor origin, r = ^TR_Sᵀ ^TP_S from the tool origin in sensor axes (a constant)
    r = mount.offset_components
    return [gravity, w, wd, _add(_add(a, _cross(wd, r)), _cross(w, _cross(w, r)))]


def sensor_motion(model: RobotModel, mount: SensorMount, q, qd=None, qdd=None) -> SensorMotion:
    """
    Return the sensor frame's motion (:class:`SensorMotion`) at ``(q, q̇, q̈)``.

    ``q``, ``qd``, ``qdd``: ``(n,)`` or ``(N, n)``; ``qd``/``qdd`` ``None``: a static pose
    (no Jacobian is computed). The tool frame's velocities come from the base-frame
    ``J`` and ``J̇`` (``ω = J_ω Θ̇``, ``ω̇ = J_ω Θ̈ + J̇_ω Θ̇``,
    ``v̇_T = J_v Θ̈ + J̇_v Θ̇``), turned into sensor axes, and the sensor origin's
    acceleration from the rigid-body transfer ``v̇_S = v̇_T + ω̇ × r + ω × (ω × r)``
    (``r``: the sensor origin from the tool origin).
    """
    vectors = _motion(model, mount, q, qd, qdd)
    count = np.shape(vectors[0][0])  # () for one state, (N,) for a batch
    # a static pose's rates are float zeros: broadcast them to the batch
    return SensorMotion(
        *(np.stack([np.broadcast_to(x, count) for x in v], axis=-1) for v in vectors)
    )


def _load(tool: Tool, motion: list) -> tuple:
    """Return the tool's wrench on the sensor (6 components) for :func:`_motion`'s output."""
    gravity, w, wd, a = motion
    c = tool.com_components
    com_acceleration = _add(_add(a, _cross(wd, c)), _cross(w, _cross(w, c)))
    force = _scaled(tool.mass, _sub(gravity, com_acceleration))
    i = tool.inertia_components
    spin = _add(_times(i, wd), _cross(w, _times(i, w)))
    return force + _sub(_cross(c, force), spin)


def tool_load(
    model: RobotModel, mount: SensorMount, tool: Tool, q, qd=None, qdd=None, base=None
):
    """
    Return the wrench the tool exerts on the sensor: its weight and its inertial wrench.

    Newton-Euler of the tool as one rigid body (doc/equations.md, "Wrist force/torque
    sensor"), sensor frame, moment about the sensor origin::

        f = m (g − v̇_C)                 v̇_C = v̇_S + ω̇ × c + ω × (ω × c)
        t = c × f − (I_C ω̇ + ω × I_C ω)

    ``q``, ``qd``, ``qdd``: ``(n,)`` gives ``(6,)``, ``(N, n)`` gives ``(N, 6)``;
    ``qd``/``qdd`` ``None``: a static pose (weight only). With nothing touching the tool, a
    bias-free sensor reads exactly this. ``base``: the root frame's motion for one state, as
    :func:`~.dynamics.inverse_dynamics` takes it (a mobile base; None: fixed).
    """
    if qd is not None or qdd is not None or base is not None:
        fast = _one_load(model, tool.sensor_row(mount), q, qd, qdd, base)
        if fast is not None:
            return fast
        if base is not None:
            _state(model, q, qd, qdd)  # names a bad q, q̇ or q̈
            if np.ndim(q) != 1:
                raise ModelError('base', 'a moving base is taken for one state, not a batch')
            _base(base)  # names a bad part
            raise ModelError('base', 'non-finite value')
    wrench = np.array(_load(tool, _motion(model, mount, q, qd, qdd)))
    return wrench.T


def compensate(measured_wrench, bias, load) -> np.ndarray:
    """
    Return what the environment exerts on the tool: ``measured − bias − load``.

    Sensor frame, moment about the sensor origin; ``(6,)`` or ``(N, 6)`` (``bias`` may be
    ``(6,)`` for a batch). The sensor reads ``bias + load + w_env``: the tool side's wrench on
    the sensor is the tool's load plus the wrench the environment applies to the tool (the
    tool passes it on), so with nothing touching the tool the result is zero in any pose
    and any motion.
    """
    measured = _finite_rows('wrench', measured_wrench, 6)
    bias = _finite_rows('bias', bias, 6)
    load = _finite_rows('load', load, 6)
    for name, x in (('bias', bias), ('load', load)):
        if x.ndim == 2 and x.shape != measured.shape:
            raise ModelError(name, f'expected shape (6,) or {measured.shape}, got {x.shape}')
    return measured - bias - load


def bias_from_window(
    model: RobotModel, mount: SensorMount, tool: Tool, q, wrench, qd=None, qdd=None
) -> np.ndarray:
    """
    Return the sensor's bias from a window of samples: ``mean(wrench − tool_load)``.

    ``q`` ``(N, n)``, ``wrench`` ``(N, 6)`` (``qd``, ``qdd`` ``(N, n)`` or ``None``: static).
    The tool's load at each sample is taken out, so the sensor can be zeroed at any pose;
    nothing may touch the tool during the window. :class:`~.model.ModelError` naming the
    field when the window is empty, mis-shaped or holds a non-finite value.
    """
    q, wrench = np.asarray(q, dtype=float), np.asarray(wrench, dtype=float)
    if q.ndim != 2 or q.shape[0] == 0:
        raise ModelError('wrench', 'no samples in the window (expected q of shape (N, n))')
    wrench = _finite_rows('wrench', wrench, 6, q.shape[0])
    return np.mean(wrench - tool_load(model, mount, tool, q, qd, qdd), axis=0)


def _rows(gravity: np.ndarray) -> np.ndarray:
    """
    Return the static regressor ``Y`` (``(N, 6, 10)``): ``wrench = Y [m, m c, b_f, b_t]``.

    ``f = m g + b_f``, ``t = c × m g + b_t = −[g]× (m c) + b_t``.
    """
    y = np.zeros((len(gravity), 6, _PARAMETERS))
    y[:, _FORCE, _MASS] = gravity
    # column k of −[g]× is e_k × g
    y[:, _TORQUE, _FIRST_MOMENT] = np.swapaxes(np.cross(np.eye(3), gravity[:, None, :]), 1, 2)
    y[:, :, _BIAS] = np.eye(6)
    return y


def _scaled_condition(y: np.ndarray) -> float:
    """Condition number of the regressor ``y`` (rows × parameters) with unit columns."""
    norms = np.linalg.norm(y, axis=0)
    if not (norms > 0.0).all():
        return math.inf
    return float(np.linalg.cond(y / norms))


def identify_tool(model: RobotModel, mount: SensorMount, q, wrench) -> ToolEstimate:
    """
    Identify the tool's mass and centre of mass and the bias from static poses (least squares).

    ``q`` ``(N, n)``, ``wrench`` ``(N, 6)``: held poses (the arm at rest), nothing touching
    the tool. Standard errors from the residual (``σ² (YᵀY)⁻¹``). Raises
    :class:`~.identification.payload.PayloadError` with the reason when fewer than
    :data:`MIN_TOOL_ORIENTATIONS` gravity directions were seen, the pose set is
    ill-conditioned or the centre of mass is not determined; ``NoPayload`` when the mass is
    not significant (the payload estimate's rule).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[0] == 0:
        raise PayloadError('no samples (expected q of shape (N, n))')
    wrench = _finite_rows('wrench', wrench, 6, q.shape[0])
    gravity = np.array(_motion(model, mount, q, None, None)[0]).T
    # at most 400 directions compared (all pairs: quadratic), as the payload estimate does
    sample = gravity[orientation_subsample(len(gravity))]
    seen = distinct_directions(sample / max(np.linalg.norm(model.gravity), 1e-300))
    if seen < MIN_TOOL_ORIENTATIONS:
        raise PayloadError(
            f'{seen} distinct sensor orientation(s): the tool needs at least '
            f'{MIN_TOOL_ORIENTATIONS} directions of gravity in the sensor frame'
        )
    y = _rows(gravity).reshape(-1, _PARAMETERS)
    target = wrench.reshape(-1)
    cond = _scaled_condition(y)
    if not cond <= MAX_CONDITION:
        raise PayloadError(
            f'the poses do not determine the tool (condition number {cond:.3g})', cond
        )
    gram = y.T @ y
    pi = np.linalg.solve(gram, y.T @ target)
    residual = target - y @ pi
    dof = max(target.size - pi.size, 1)
    cov = float(residual @ residual) / dof * np.linalg.inv(gram)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    mass, h = float(pi[_MASS]), pi[_FIRST_MOMENT]
    significance(mass, float(std[_MASS]), cond)
    com = h / mass
    # first order: c = h / m, dc/dm = −c / m, dc/dh = I / m
    jac = np.hstack([-com[:, None] / mass, np.eye(3) / mass])
    mass_com = cov[_MASS_AND_MOMENT, _MASS_AND_MOMENT]
    com_std = np.sqrt(np.maximum(np.diag(jac @ mass_com @ jac.T), 0.0))
    if not float(np.max(com_std)) <= MAX_COM_STD:
        raise PayloadError(
            f'centre of mass not determined: standard error {np.max(com_std) * 1e3:.3g} mm '
            f'(at most {MAX_COM_STD * 1e3:g} mm)',
            cond,
        )
    return ToolEstimate(
        mass=mass,
        com=com,
        bias=pi[_BIAS],
        mass_std=float(std[_MASS]),
        com_std=com_std,
        bias_std=std[_BIAS],
        condition_number=cond,
        samples=len(q),
        orientations=seen,
        rms=float(np.sqrt(residual @ residual / target.size)),
    )
