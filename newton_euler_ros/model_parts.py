"""
The parts of a robot model: joints, friction, payload, contact, tips, and their checks.

:class:`~newton_euler_ros.model.RobotModel` is built of these (see its module for frames and
units); every name here is also a name of :mod:`newton_euler_ros.model`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from dataclasses import field
import math
from typing import Any, Mapping, Sequence

import numpy as np

from . import inertia as _inertia
from .transforms import modified_dh_placement
from .transforms import rpy_matrix
from .transforms import standard_dh_parts

REVOLUTE = 'revolute'
PRISMATIC = 'prismatic'
#: the joint types, the default first
JOINT_TYPES = (REVOLUTE, PRISMATIC)
#: [rad/s | m/s] half-width of the friction band where the Coulomb term ramps through zero
DEFAULT_VELOCITY_THRESHOLD = 1e-3


class ModelError(ValueError):
    """Invalid robot description. ``key`` names the offending parameter, ``reason`` says why."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f'{key}: {reason}')


def read_only(a) -> np.ndarray:
    """Return ``a`` as a read-only float array (a copy)."""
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


def checked_rotation(key: str, value) -> np.ndarray:
    """``value`` as a proper 3x3 rotation; :class:`ModelError` naming ``key``."""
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
        set_(self, 'rotation', read_only(checked_rotation(f'{key}.rotation', self.rotation)))
        set_(self, 'translation', read_only(finite_vec(f'{key}.translation', self.translation, 3)))
        mass = finite_float(f'{key}.mass', self.mass)
        if mass < 0.0:
            raise ModelError(f'{key}.mass', f'negative mass {mass}')
        set_(self, 'mass', mass)
        set_(self, 'com', read_only(finite_vec(f'{key}.com', self.com, 3)))
        try:
            tensor, _ = _inertia.check(self.inertia, name=f'{key}.inertia')
        except ModelError:
            raise
        except ValueError as exc:
            raise ModelError(f'{key}.inertia', str(exc).split(': ', 1)[-1]) from None
        set_(self, 'inertia', read_only(tensor))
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
            set_(self, name, read_only(v))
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
        set_(self, 'com', read_only(finite_vec('payload.com', self.com, 3)))
        try:
            tensor, _ = _inertia.check(self.inertia, name='payload.inertia')
        except ValueError as exc:
            raise ModelError('payload.inertia', str(exc).split(': ', 1)[-1]) from None
        set_(self, 'inertia', read_only(tensor))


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
        object.__setattr__(self, 'force', read_only(finite_vec('contact.force', self.force, 3)))
        object.__setattr__(self, 'torque', read_only(finite_vec('contact.torque', self.torque, 3)))


@dataclass(frozen=True, eq=False)
class Tip:
    """
    A tip after a tree's first: its link, the joint it hangs from, tool frame, payload, contact.

    ``joint``: the index of the joint whose link carries it; ``rotation``, ``translation``:
    its tool frame in that joint's frame; ``payload`` and ``contact`` as the model's own (the
    first tip's), in this tool frame.
    """

    link: str
    joint: int
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    payload: Payload = field(default_factory=Payload)
    contact: Contact = field(default_factory=Contact)

    def __post_init__(self):
        set_ = object.__setattr__
        if not isinstance(self.link, str) or not self.link:
            raise ModelError('robot.tips', f'a tip needs a link name, got {self.link!r}')
        key = f'robot.tips.{self.link}'
        if isinstance(self.joint, bool) or not isinstance(self.joint, (int, np.integer)):
            raise ModelError(f'{key}.joint', f'expected a joint index, got {self.joint!r}')
        set_(self, 'joint', int(self.joint))
        set_(self, 'rotation', read_only(checked_rotation(f'{key}.rpy', self.rotation)))
        set_(self, 'translation', read_only(finite_vec(f'{key}.xyz', self.translation, 3)))

    def replace(self, **changes) -> 'Tip':
        return dataclasses.replace(self, **changes)


def checked_armature(values, n: int) -> np.ndarray:
    """Return the ``n`` reflected rotor inertias (zeros for None), >= 0; :class:`ModelError`."""
    if values is None:
        return read_only(np.zeros(n))
    a = finite_vec('armature', values, n)
    if np.any(a < 0.0):
        raise ModelError('armature', 'reflected rotor inertias must be >= 0')
    return read_only(a)


def payload_tensor(inertia) -> np.ndarray:
    """Return a payload's inertia tensor from its 6 entries or 3x3; :class:`ModelError`."""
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
