"""
The constant robot model: joints, link inertias, tool frame, friction, payload, contact.

A :class:`RobotModel` is immutable. Changing friction, payload, contact or gravity returns a
new model (``with_friction``, ``with_payload``, ``with_contact``, ``with_gravity``), so a
running controller can never observe a half-updated model. Scratch buffers live in the
algorithms, not here (the Pinocchio model/data split).

Frames and units
----------------
* Joint frame {i} is the frame that joint i moves: revolute joints rotate about its ``Ẑ``,
  prismatic joints translate along it. For Craig's (modified) DH it is Craig's link frame {i};
  for standard DH it is DH frame {i-1} carried by joint i; for URDF it is the joint frame
  with its z axis turned onto ``<axis>``.
* ``Joint.rotation`` / ``Joint.translation``: ``^{i-1}R_i`` and ``^{i-1}P_i`` at ``q_i = 0``.
* ``Joint.mass`` [kg], ``Joint.com`` (``^iP_{Ci}`` [m]) and ``Joint.inertia`` (``^{Ci}I_i``
  [kg·m²], about the centre of mass, axes of {i}).
* The tool frame {n+1} is fixed in {n}: ``tool_rotation = ^nR_{n+1}``, ``tool_translation
  = ^nP_{n+1}``. Payload and contact are expressed in it.
* ``gravity``: gravity vector in the base frame {0} [m/s²] (e.g. ``[0, 0, -9.81]``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from dataclasses import field
import functools
import math
import struct
import typing
from typing import Any, Mapping, Sequence

import numpy as np

from . import _kernels as _k
from . import inertia as _inertia
from ._kernels import KERNEL_WIDTH
from .transforms import modified_dh_placement
from .transforms import rpy_matrix
from .transforms import standard_dh_parts

__all__ = [
    'ModelError',
    'Joint',
    'Friction',
    'Payload',
    'Contact',
    'RobotModel',
    'KERNEL_WIDTH',
    'DEFAULT_GRAVITY',
    'DEFAULT_ROBOT_NAME',
    'DEFAULT_VELOCITY_THRESHOLD',
    'DH_CONVENTIONS',
]

REVOLUTE = 'revolute'
PRISMATIC = 'prismatic'
#: the joint types, the default first
JOINT_TYPES = (REVOLUTE, PRISMATIC)
#: the DH conventions: modified (Craig), the default, and standard
DH_CONVENTIONS = ('modified', 'standard')
#: gravity in the base frame [m/s²] when none is given: down the base z axis, 9.81 m/s²
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: a model's name when none is given
DEFAULT_ROBOT_NAME = 'robot'
#: [rad/s | m/s] half-width of the friction band where the Coulomb term ramps through zero
DEFAULT_VELOCITY_THRESHOLD = 1e-3


class ModelError(ValueError):
    """Invalid robot description. ``key`` names the offending parameter, ``reason`` says why."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f'{key}: {reason}')


def _ro(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def finite_vec(key: str, value, n: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float vector (``n`` values); ModelError naming ``key``."""
    if isinstance(value, (str, bytes)) or isinstance(value, Mapping):
        raise ModelError(key, f'expected a list of numbers, got {type(value).__name__}')
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(key, f'expected a list of numbers, got {value!r}') from None
    if n is not None and arr.shape != (n,):
        raise ModelError(key, f'expected {n} values, got {arr.size}')
    if not np.all(np.isfinite(arr)):
        raise ModelError(key, 'non-finite value')
    return arr


def finite_float(key: str, value) -> float:
    """Return ``value`` as a finite float (not a bool); :class:`ModelError` naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ModelError(key, f'expected a number, got {value!r}')
    v = float(value)
    if not math.isfinite(v):
        raise ModelError(key, 'non-finite value')
    return v


def _rotation(key: str, value) -> np.ndarray:
    r = np.array(value, dtype=float)
    if r.shape != (3, 3) or not np.all(np.isfinite(r)):
        raise ModelError(key, 'expected a finite 3x3 rotation matrix')
    if np.max(np.abs(r @ r.T - np.eye(3))) > 1e-9 or np.linalg.det(r) < 0.0:
        raise ModelError(key, 'not a proper rotation (R Rᵀ ≠ I or det < 0)')
    return r


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint and the link it moves (see the module docstring for frames and units)."""

    name: str
    type: str = REVOLUTE  # noqa: A003 (public API field, as in URDF <joint type>)
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    effort_limit: float = 0.0  #: [N·m or N]; 0 = unknown

    def __post_init__(self):
        key = f'robot.{self.name}'
        if not isinstance(self.name, str) or not self.name:
            raise ModelError(
                'robot.joints', f'joint name must be a non-empty string, got {self.name!r}'
            )
        if self.type not in JOINT_TYPES:
            raise ModelError(
                f'{key}.type', f'unknown joint type {self.type!r} (expected revolute or prismatic)'
            )
        set_ = object.__setattr__
        set_(self, 'rotation', _ro(_rotation(f'{key}.rotation', self.rotation)))
        set_(self, 'translation', _ro(finite_vec(f'{key}.translation', self.translation, 3)))
        mass = finite_float(f'{key}.mass', self.mass)
        if mass < 0.0:
            raise ModelError(f'{key}.mass', f'negative mass {mass}')
        set_(self, 'mass', mass)
        set_(self, 'com', _ro(finite_vec(f'{key}.com', self.com, 3)))
        try:
            tensor, _ = _inertia.check(self.inertia, name=f'{key}.inertia')
        except ModelError:
            raise
        except ValueError as exc:
            raise ModelError(f'{key}.inertia', str(exc).split(': ', 1)[-1]) from None
        set_(self, 'inertia', _ro(tensor))
        limit = finite_float(f'{key}.effort_limit', self.effort_limit)
        if limit < 0.0:
            raise ModelError(f'{key}.effort_limit', f'negative limit {limit}')
        set_(self, 'effort_limit', limit)

    @property
    def is_prismatic(self) -> bool:
        return self.type == PRISMATIC

    def replace(self, **changes) -> 'Joint':
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class Friction:
    """
    Per-joint friction, added to the rigid-body torque (doc/equations.md §9).

    ``tau_f = coulomb·sgn(qd) + viscous·qd`` when ``|qd| > velocity_threshold``; inside the
    band the Coulomb term is replaced by ``static·clip(u/velocity_threshold, -1, 1)`` with
    ``u = qd + breakaway_lookahead·qdd`` — a ramp through zero that never chatters
    (:func:`newton_euler_ros.dynamics.friction_torques`).
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    velocity_threshold: float = DEFAULT_VELOCITY_THRESHOLD
    breakaway_lookahead: float = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        n = np.asarray(self.viscous).size
        for name in ('viscous', 'coulomb', 'static'):
            v = finite_vec(f'friction.{name}', getattr(self, name), n)
            if np.any(v < 0.0):
                raise ModelError(f'friction.{name}', 'coefficients must be >= 0')
            set_(self, name, _ro(v))
        vt = finite_float('friction.velocity_threshold', self.velocity_threshold)
        if vt <= 0.0:
            raise ModelError('friction.velocity_threshold', 'must be > 0')
        set_(self, 'velocity_threshold', vt)
        la = finite_float('friction.breakaway_lookahead', self.breakaway_lookahead)
        if la < 0.0:
            raise ModelError('friction.breakaway_lookahead', 'must be >= 0')
        set_(self, 'breakaway_lookahead', la)

    @classmethod
    def zero(cls, n: int) -> 'Friction':
        return cls(np.zeros(n), np.zeros(n), np.zeros(n))

    @property
    def is_zero(self) -> bool:
        return not (np.any(self.viscous) or np.any(self.coulomb) or np.any(self.static))


@dataclass(frozen=True, eq=False)
class Payload:
    """
    Rigid body fixed to the tool frame: mass [kg], com [m], inertia about the com.

    All in tool axes.
    """

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        set_ = object.__setattr__
        m = finite_float('payload.mass', self.mass)
        if m < 0.0:
            raise ModelError('payload.mass', f'negative mass {m}')
        set_(self, 'mass', m)
        set_(self, 'com', _ro(finite_vec('payload.com', self.com, 3)))
        try:
            tensor, _ = _inertia.check(self.inertia, name='payload.inertia')
        except ValueError as exc:
            raise ModelError('payload.inertia', str(exc).split(': ', 1)[-1]) from None
        set_(self, 'inertia', _ro(tensor))


@dataclass(frozen=True, eq=False)
class Contact:
    """
    Craig's ``f_{n+1}``, ``n_{n+1}``: the end effector's wrench on the environment.

    The force [N] and moment [N·m] the end effector exerts on the environment, in the tool
    frame, moment about the tool-frame origin.
    """

    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, 'force', _ro(finite_vec('contact.force', self.force, 3)))
        object.__setattr__(self, 'torque', _ro(finite_vec('contact.torque', self.torque, 3)))


@dataclass(frozen=True, eq=False)
class RobotModel:
    """
    An immutable serial-chain robot (see the module docstring for frames and units).

    Build it with :meth:`from_parameters`, :meth:`from_yaml` or :meth:`from_urdf`, or directly
    from :class:`Joint` objects.
    """

    joints: tuple
    name: str = DEFAULT_ROBOT_NAME
    tool_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    tool_translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_GRAVITY))
    friction: Friction | None = None
    payload: Payload = field(default_factory=Payload)
    contact: Contact = field(default_factory=Contact)
    #: how the chain was described: {"convention": "modified"|"standard", "links": [dh dicts]},
    #: {"source": "urdf", ...} or None
    description: Any = None
    #: notes for humans: parameter warnings (e.g. triangle inequality), merged/locked links
    warnings: tuple = ()
    notes: tuple = ()
    #: reflected rotor inertia per joint [kg·m² | kg], >= 0 (None: zeros): ``τ_i += a_i q̈_i``
    armature: Any = None

    def __post_init__(self):
        set_ = object.__setattr__
        joints = tuple(self.joints)
        if not joints:
            raise ModelError('robot.joints', 'a robot needs at least one joint')
        for j in joints:
            if not isinstance(j, Joint):
                raise ModelError('robot.joints', f'expected Joint objects, got {type(j).__name__}')
        names = [j.name for j in joints]
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ModelError('robot.joints', f'duplicate joint names {dup}')
        set_(self, 'joints', joints)
        set_(self, 'tool_rotation', _ro(_rotation('robot.tool.rpy', self.tool_rotation)))
        set_(
            self, 'tool_translation', _ro(finite_vec('robot.tool.xyz', self.tool_translation, 3))
        )
        set_(self, 'gravity', _ro(finite_vec('robot.gravity', self.gravity, 3)))
        n = len(joints)
        friction = self.friction if self.friction is not None else Friction.zero(n)
        if friction.viscous.size != n:
            raise ModelError(
                'friction.viscous',
                f'expected {n} values (one per joint), got {friction.viscous.size}',
            )
        set_(self, 'friction', friction)
        set_(self, 'armature', _armature(self.armature, n))
        warnings = list(self.warnings)
        for j in joints:
            for w in _inertia.triangle_violations(j.inertia):
                msg = f'robot.{j.name}.inertia: triangle inequality violated: {w}'
                if msg not in warnings:
                    warnings.append(msg)
        set_(self, 'warnings', tuple(warnings))
        set_(self, 'notes', tuple(self.notes))

    # ------------------------------------------------------------------ properties
    @property
    def dof(self) -> int:
        """Return the number of joints n."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple:
        """Joint names in chain order (base to tip): the order of every q, qd, qdd, tau."""
        return tuple(j.name for j in self.joints)

    @property
    def joint_types(self) -> tuple:
        return tuple(j.type for j in self.joints)

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limits [N·m or N] in joint order; ``inf`` where unknown."""
        return np.array([j.effort_limit if j.effort_limit > 0.0 else np.inf for j in self.joints])

    @property
    def total_mass(self) -> float:
        """Mass of all links plus the payload [kg]."""
        return float(sum(j.mass for j in self.joints) + self.payload.mass)

    def index(self, joint_name: str) -> int:
        return self.joint_names.index(joint_name)

    # ------------------------------------------------------------------ new models
    def with_friction(
        self,
        viscous=None,
        coulomb=None,
        static=None,
        velocity_threshold=None,
        breakaway_lookahead=None,
    ) -> 'RobotModel':
        """Return a new model with the given friction coefficients replaced (others kept)."""
        for key, value in (('viscous', viscous), ('coulomb', coulomb), ('static', static)):
            if value is not None and np.size(value) != self.dof:
                raise ModelError(
                    f'friction.{key}',
                    f'expected {self.dof} values (one per joint), got {np.size(value)}',
                )
        f = self.friction
        new = Friction(
            f.viscous if viscous is None else viscous,
            f.coulomb if coulomb is None else coulomb,
            f.static if static is None else static,
            f.velocity_threshold if velocity_threshold is None else velocity_threshold,
            f.breakaway_lookahead if breakaway_lookahead is None else breakaway_lookahead,
        )
        if new.viscous.size != self.dof:
            raise ModelError(
                'friction.viscous',
                f'expected {self.dof} values (one per joint), got {new.viscous.size}',
            )
        return dataclasses.replace(self, friction=new)

    def with_armature(self, values) -> 'RobotModel':
        """
        Return a new model with the reflected rotor inertias ``values``.

        ``values``: one per joint, >= 0.
        """
        return dataclasses.replace(self, armature=values)

    def with_payload(self, mass=0.0, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6) -> 'RobotModel':
        """
        Return a new model carrying a rigid payload fixed to the tool frame.

        ``com``, ``inertia`` in tool axes.
        """
        return dataclasses.replace(self, payload=Payload(mass, com, _payload_tensor(inertia)))

    def with_contact(self, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0)) -> 'RobotModel':
        """
        Return a new model whose end effector exerts ``force``/``torque`` on the environment.

        Both in the tool frame.
        """
        return dataclasses.replace(self, contact=Contact(force, torque))

    def with_gravity(self, gravity) -> 'RobotModel':
        """Return a new model with another gravity vector (base frame, m/s²)."""
        return dataclasses.replace(self, gravity=gravity)

    # ------------------------------------------------------------------ kernel data
    def effective_last_link(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(mass, com, inertia about com) of link n with the payload merged in, frame {n}."""
        last = self.joints[-1]
        if self.payload.mass == 0.0 and not np.any(self.payload.inertia):
            return last.mass, np.array(last.com), np.array(last.inertia)
        r, p = self.tool_rotation, self.tool_translation
        pay = (self.payload.mass, r @ self.payload.com + p, r @ self.payload.inertia @ r.T)
        return _inertia.combine([(last.mass, last.com, last.inertia), pay])

    def kernel_data(self) -> np.ndarray:
        """
        Return the model packed for the algorithms: an ``(n+1, KERNEL_WIDTH)`` read-only array.

        Row i < n (joint i+1 in Craig's numbering): placement, mass, centre of mass, inertia
        about the centre of mass and joint type, in the columns named in
        :mod:`newton_euler_ros._kernels`; the payload is merged into the last link. Row n: the
        tool frame's ``R`` and ``p``.
        """
        return self._kernel_tables[0]

    def kernel_rows(self) -> list:
        """:meth:`kernel_data` as nested Python lists (fast element access from Python)."""
        return self._kernel_tables[1]

    @functools.cached_property
    def _kernel_tables(self) -> tuple[np.ndarray, list]:
        # cached_property stores into the instance __dict__, bypassing the frozen __setattr__:
        # the model's fields never change, this is derived data computed once
        n = self.dof
        k = np.zeros((n + 1, KERNEL_WIDTH))
        for i, j in enumerate(self.joints):
            k[i, _k.R00:_k.R22 + 1] = j.rotation.reshape(9)
            k[i, _k.PX:_k.PZ + 1] = j.translation
            k[i, _k.MASS] = j.mass
            k[i, _k.CX:_k.CZ + 1] = j.com
            k[i, _k.IXX:_k.IYZ + 1] = _inertia.entries(j.inertia)
            k[i, _k.PRISMATIC] = 1.0 if j.is_prismatic else 0.0
        k[:n, _k.ARMATURE] = self.armature
        f = self.friction
        k[:n, _k.VISCOUS], k[:n, _k.COULOMB], k[:n, _k.STATIC] = f.viscous, f.coulomb, f.static
        m, c, ic = self.effective_last_link()
        k[n - 1, _k.MASS] = m
        k[n - 1, _k.CX:_k.CZ + 1] = c
        k[n - 1, _k.IXX:_k.IYZ + 1] = _inertia.entries(ic)
        k[n, _k.R00:_k.R22 + 1] = self.tool_rotation.reshape(9)
        k[n, _k.PX:_k.PZ + 1] = self.tool_translation
        k.setflags(write=False)
        return k, k.tolist()

    @functools.cached_property
    def kernel_pack(self) -> 'KernelPack':
        """Per-model constants of the compiled single-call path (:class:`KernelPack`)."""
        n = self.dof
        k = self.kernel_data()
        pack = np.zeros((n + 1 + _k.PACK_EXTRA, KERNEL_WIDTH))
        pack[: n + 1] = k
        force, torque = self.contact.force, self.contact.torque
        zero = np.zeros(3)
        for row, (gravity, f, t) in (
            (_k.PACK_ID, (self.gravity, force, torque)),
            (_k.PACK_ID_NO_GRAVITY, (zero, force, torque)),
            (_k.PACK_GRAVITY, (self.gravity, zero, zero)),
            (_k.PACK_FRICTION_ID, (self.gravity, force, torque)),
            (_k.PACK_FRICTION_ID_NO_GRAVITY, (zero, force, torque)),
        ):
            pack[n + row, _k.G_X:_k.G_Z + 1] = gravity
            pack[n + row, _k.F_X:_k.F_Z + 1] = f
            pack[n + row, _k.N_X:_k.N_Z + 1] = t
        friction = not self.friction.is_zero
        if friction:  # a band of 0.0 (no friction) otherwise
            for row in (_k.PACK_FRICTION_ID, _k.PACK_FRICTION_ID_NO_GRAVITY):
                pack[n + row, _k.FRICTION_BAND] = self.friction.velocity_threshold
                pack[n + row, _k.FRICTION_LOOKAHEAD] = self.friction.breakaway_lookahead
        pack.setflags(write=False)
        packers = tuple(struct.Struct(f'{k * n}d') for k in range(4))
        return KernelPack(pack, friction, n, (n, n), packers)

    # ------------------------------------------------------------------ reporting
    def summary(self) -> dict:
        """Plain-data description for logs, diagnostics and ``newton_euler info``."""
        return {
            'name': self.name,
            'dof': self.dof,
            'joints': list(self.joint_names),
            'types': list(self.joint_types),
            'link_masses': [j.mass for j in self.joints],
            'payload_mass': self.payload.mass,
            'armature': self.armature.tolist(),
            'total_mass': self.total_mass,
            'gravity': self.gravity.tolist(),
            'effort_limits': [j.effort_limit for j in self.joints],
            'warnings': list(self.warnings),
            'notes': list(self.notes),
        }

    def __repr__(self) -> str:
        return f'RobotModel(name={self.name!r}, dof={self.dof}, joints={list(self.joint_names)})'

    # ------------------------------------------------------------------ loaders
    @classmethod
    def from_parameters(cls, params: Mapping[str, Any]) -> 'RobotModel':
        """
        Build a model from the dict a ROS params file holds under ``ros__parameters``.

        Nested dicts and dotted keys (``{"robot.joint1.mass": 1.0}``) are both accepted, and may
        be mixed. Keys outside ``robot``, ``friction``, ``payload`` and ``contact`` (node
        settings) are ignored. See README "Parameter schema".
        """
        from .parameters import model_from_parameters

        return model_from_parameters(params)

    @classmethod
    def from_yaml(cls, path, node_name: str | None = None) -> 'RobotModel':
        """
        Build the model from a ROS 2 params file.

        Read a ROS 2 params file (``/**`` or a node name) and build the model, as the node
        does (``robot.source: urdf`` takes the URDF from ``robot_description``).
        """
        from .parameters import flatten
        from .parameters import load_params_file
        from .parameters import model_from_node_parameters

        return model_from_node_parameters(flatten(load_params_file(path, node_name)))

    @classmethod
    def from_urdf(
        cls,
        urdf_xml: str,
        root_link: str,
        tip_link: str,
        *,
        locked_joints=None,
        gravity=DEFAULT_GRAVITY,
    ) -> 'RobotModel':
        """
        Build the chain ``root_link`` → ``tip_link`` of a URDF.

        See :mod:`newton_euler_ros.urdf`.
        """
        from .urdf import model_from_urdf

        return model_from_urdf(
            urdf_xml, root_link, tip_link, locked_joints=locked_joints, gravity=gravity
        )

    @classmethod
    def from_description_file(
        cls,
        path,
        root_link: str,
        tip_link: str,
        *,
        xacro_args=None,
        locked_joints=None,
        gravity=DEFAULT_GRAVITY,
    ) -> 'RobotModel':
        """
        Build the chain of a ``.urdf`` file, or of a ``.xacro`` file expanded first.

        :meth:`from_urdf` of the file's text; ``xacro_args`` (``{name: value}``) go to xacro
        (needs the ``xacro`` package).
        """
        from .urdf import model_from_description_file

        return model_from_description_file(
            path,
            root_link,
            tip_link,
            xacro_args=xacro_args,
            locked_joints=locked_joints,
            gravity=gravity,
        )

    def to_urdf(self) -> str:
        """URDF text of this chain (fixed base ``base_link``, one link per joint, tool link)."""
        from .urdf import model_to_urdf

        return model_to_urdf(self)


class KernelPack(typing.NamedTuple):
    """What the compiled single-call entry points need of a model, computed once per model."""

    #: kernel rows, then the ``ext`` rows ``_kernels.PACK_*`` (read-only)
    data: np.ndarray
    #: True if any friction coefficient is non-zero (``Friction.is_zero`` costs ~5 us a call)
    has_friction: bool
    dof: int
    #: ``(n, n)``, the shape of M (a prebuilt tuple saves its construction per call)
    square: tuple
    #: ``packers[k]`` packs ``k n`` floats (k lists or tuples of n) into the bytes the
    #: ``_kernels.*_packed_entry`` functions take
    packers: tuple


def _armature(values, n: int) -> np.ndarray:
    if values is None:
        return _ro(np.zeros(n))
    a = finite_vec('armature', values, n)
    if np.any(a < 0.0):
        raise ModelError('armature', 'reflected rotor inertias must be >= 0')
    return _ro(a)


def _payload_tensor(inertia) -> np.ndarray:
    try:
        return _inertia.tensor(inertia)
    except ValueError as exc:
        raise ModelError('payload.inertia', str(exc).split(': ', 1)[-1]) from None


def joints_from_dh(convention: str, links: Sequence[Mapping[str, Any]], tool_xyz, tool_rpy):
    """
    Build the joints and tool placement from DH rows.

    The rows are dicts with name, type, a, alpha, d, theta, mass, com, inertia, effort_limit;
    com/inertia in DH link frame {i}.

    Returns ``(joints, tool_rotation, tool_translation)`` in joint-frame form.
    """
    tool_r = rpy_matrix(tool_rpy)
    tool_p = np.asarray(tool_xyz, dtype=float)
    joints = []
    if convention == 'modified':
        for row in links:
            r, p = modified_dh_placement(row['a'], row['alpha'], row['d'], row['theta'])
            joints.append(
                Joint(
                    row['name'],
                    row['type'],
                    r,
                    p,
                    row['mass'],
                    row['com'],
                    row['inertia'],
                    row.get('effort_limit', 0.0),
                )
            )
        return joints, tool_r, tool_p
    if convention == 'standard':
        prev_r, prev_p = np.eye(3), np.zeros(3)
        for row in links:
            # joint frame {i} = DH frame {i-1} moved by joint i: placement = previous link part
            fr, fp = standard_dh_parts(row['a'], row['alpha'], row['d'], row['theta'])
            com = fr @ np.asarray(row['com'], dtype=float) + fp
            inertia = fr @ _inertia.tensor(row['inertia']) @ fr.T
            joints.append(
                Joint(
                    row['name'],
                    row['type'],
                    prev_r,
                    prev_p,
                    row['mass'],
                    com,
                    inertia,
                    row.get('effort_limit', 0.0),
                )
            )
            prev_r, prev_p = fr, fp
        return joints, prev_r @ tool_r, prev_r @ tool_p + prev_p
    raise ModelError(
        'robot.convention', f'unknown convention {convention!r} (expected modified or standard)'
    )
