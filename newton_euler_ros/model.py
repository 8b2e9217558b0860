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

Trees
-----
A model may be a kinematic tree (two arms on a torso, a hand's fingers): ``parents[i]`` is
the index of the joint whose link joint i hangs from (−1: the base), parents before children;
``^{i-1}R_i`` and ``^{i-1}P_i`` then read ``^{λ(i)}R_i``, ``^{λ(i)}P_i``. Each tip has a tool
frame in the frame of the joint it hangs from: the first tip's is ``tool_rotation`` /
``tool_translation`` on joint ``tool_joint`` (the last joint of a chain), with ``payload`` and
``contact``; the others are :class:`Tip` objects in ``more_tips``. ``tips`` names them all. A
serial chain is the tree with ``parents = (−1, 0, 1, …)`` and one tip.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from dataclasses import field
import functools
import struct
import typing
from typing import Any, Mapping

import numpy as np

from . import _kernels as _k
from . import inertia as _inertia
from ._kernels import KERNEL_WIDTH
from .model_parts import checked_armature
from .model_parts import checked_rotation
from .model_parts import Contact
from .model_parts import DEFAULT_VELOCITY_THRESHOLD
from .model_parts import finite_float
from .model_parts import finite_vec
from .model_parts import Friction
from .model_parts import Joint
from .model_parts import JOINT_TYPES
from .model_parts import joints_from_dh
from .model_parts import ModelError
from .model_parts import Payload
from .model_parts import payload_tensor
from .model_parts import PRISMATIC
from .model_parts import read_only
from .model_parts import REVOLUTE
from .model_parts import Tip

__all__ = [
    'ModelError',
    'Joint',
    'Friction',
    'Payload',
    'Contact',
    'Tip',
    'RobotModel',
    'KERNEL_WIDTH',
    'DEFAULT_GRAVITY',
    'DEFAULT_ROBOT_NAME',
    'DEFAULT_VELOCITY_THRESHOLD',
    'DEFAULT_TIP',
    'DH_CONVENTIONS',
    # the parts' names, re-exported (model_parts)
    'JOINT_TYPES', 'PRISMATIC', 'REVOLUTE', 'finite_float', 'finite_vec', 'joints_from_dh',
]

#: the DH conventions: modified (Craig), the default, and standard
DH_CONVENTIONS = ('modified', 'standard')
#: gravity in the base frame [m/s²] when none is given: down the base z axis, 9.81 m/s²
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: a model's name when none is given
DEFAULT_ROBOT_NAME = 'robot'
#: the name of a model's (first) tip when none is given
DEFAULT_TIP = 'tool'


@dataclass(frozen=True, eq=False)
class RobotModel:
    """
    An immutable robot: a serial chain or a kinematic tree (module docstring: frames, units).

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
    #: each joint's parent joint index, −1 at the base (None: a chain, ``(−1, 0, 1, …)``)
    parents: Any = None
    #: the first tip's name and the joint it hangs from (None: the last joint)
    tip: str = DEFAULT_TIP
    tool_joint: Any = None
    #: the other tips (:class:`Tip`), in order
    more_tips: tuple = ()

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
        set_(self, 'tool_rotation', read_only(
            checked_rotation('robot.tool.rpy', self.tool_rotation)))
        set_(self, 'tool_translation', read_only(
            finite_vec('robot.tool.xyz', self.tool_translation, 3)))
        set_(self, 'gravity', read_only(finite_vec('robot.gravity', self.gravity, 3)))
        n = len(joints)
        friction = self.friction if self.friction is not None else Friction.zero(n)
        if friction.viscous.size != n:
            raise ModelError(
                'friction.viscous',
                f'expected {n} values (one per joint), got {friction.viscous.size}',
            )
        set_(self, 'friction', friction)
        set_(self, 'armature', checked_armature(self.armature, n))
        self._check_tree(n)
        warnings = list(self.warnings)
        for j in joints:
            for w in _inertia.triangle_violations(j.inertia):
                msg = f'robot.{j.name}.inertia: triangle inequality violated: {w}'
                if msg not in warnings:
                    warnings.append(msg)
        set_(self, 'warnings', tuple(warnings))
        set_(self, 'notes', tuple(self.notes))

    def _check_tree(self, n: int) -> None:
        """Check and normalise ``parents``, ``tip``, ``tool_joint`` and ``more_tips``."""
        set_ = object.__setattr__
        parents = tuple(range(-1, n - 1)) if self.parents is None else tuple(self.parents)
        if len(parents) != n:
            raise ModelError('robot.parents', f'expected {n} values (one per joint)')
        for i, p in enumerate(parents):
            if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not -1 <= p < i:
                raise ModelError(
                    'robot.parents',
                    f'joint {self.joints[i].name!r}: parent {p!r} is not -1 or an earlier joint',
                )
        set_(self, 'parents', tuple(int(p) for p in parents))
        tool_joint = n - 1 if self.tool_joint is None else self.tool_joint
        if isinstance(tool_joint, bool) or tool_joint not in range(n):
            raise ModelError('robot.tool_joint', f'expected a joint index 0..{n - 1}')
        set_(self, 'tool_joint', int(tool_joint))
        more = tuple(self.more_tips)
        for t in more:
            if not isinstance(t, Tip) or t.joint not in range(n):
                raise ModelError('robot.tips', f'expected Tip objects on joints 0..{n - 1}')
        if not isinstance(self.tip, str) or not self.tip:
            raise ModelError('robot.tip', f'expected a tip name, got {self.tip!r}')
        set_(self, 'more_tips', more)
        names = self.tips
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ModelError('robot.tips', f'duplicate tip names {dup}')

    # ------------------------------------------------------------------ properties
    @property
    def dof(self) -> int:
        """Return the number of joints n."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple:
        """Joint names, parents before children: the order of every q, qd, qdd, tau."""
        return tuple(j.name for j in self.joints)

    @property
    def joint_types(self) -> tuple:
        return tuple(j.type for j in self.joints)

    @property
    def tips(self) -> tuple:
        """Return the tips' names (tip link names for a URDF model), the first tip first."""
        return (self.tip,) + tuple(t.link for t in self.more_tips)

    @property
    def is_tree(self) -> bool:
        """Return True unless the model is a serial chain with one tip on its last joint."""
        return bool(self.more_tips) or self.parents != tuple(range(-1, self.dof - 1)) or (
            self.tool_joint != self.dof - 1
        )

    def tip_index(self, tip=None) -> int:
        """
        Return the index of tip ``tip`` in :attr:`tips` (None: the only tip).

        :class:`ModelError` naming ``tip`` when it is not one of the tips, or None for a
        model with several.
        """
        names = self.tips
        if tip is None:
            if len(names) > 1:
                raise ModelError('tip', f'the model has several tips {list(names)}: name one')
            return 0
        if not isinstance(tip, str) or tip not in names:
            raise ModelError('tip', f'{tip!r} is not a tip of the model (tips: {list(names)})')
        return names.index(tip)

    def tip_frames(self) -> tuple:
        """Each tip's ``(joint, rotation, translation, payload, contact)``, the first first."""
        first = (self.tool_joint, self.tool_rotation, self.tool_translation, self.payload,
                 self.contact)
        return (first,) + tuple(
            (t.joint, t.rotation, t.translation, t.payload, t.contact) for t in self.more_tips
        )

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limits [N·m or N] in joint order; ``inf`` where unknown."""
        return np.array([j.effort_limit if j.effort_limit > 0.0 else np.inf for j in self.joints])

    @property
    def total_mass(self) -> float:
        """Mass of all links plus the payloads [kg]."""
        return float(sum(j.mass for j in self.joints) + sum(f[3].mass for f in self.tip_frames()))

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

    def with_payload(
        self, mass=0.0, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6, tip=None
    ) -> 'RobotModel':
        """
        Return a new model carrying a rigid payload fixed to tip ``tip``'s tool frame.

        ``com``, ``inertia`` in tool axes; ``tip``: a name of :attr:`tips` (None: the only
        tip, :meth:`tip_index`).
        """
        payload = Payload(mass, com, payload_tensor(inertia))
        return self._with_tip_part(tip, 'payload', payload)

    def with_contact(
        self, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0), tip=None
    ) -> 'RobotModel':
        """
        Return a new model whose tip ``tip`` exerts ``force``/``torque`` on the environment.

        Both in that tip's tool frame (None: the only tip, :meth:`tip_index`).
        """
        return self._with_tip_part(tip, 'contact', Contact(force, torque))

    def _with_tip_part(self, tip, part: str, value) -> 'RobotModel':
        t = self.tip_index(tip)
        if t == 0:
            return dataclasses.replace(self, **{part: value})
        more = list(self.more_tips)
        more[t - 1] = more[t - 1].replace(**{part: value})
        return dataclasses.replace(self, more_tips=tuple(more))

    def with_gravity(self, gravity) -> 'RobotModel':
        """Return a new model with another gravity vector (base frame, m/s²)."""
        return dataclasses.replace(self, gravity=gravity)

    # ------------------------------------------------------------------ kernel data
    def loaded_link(self, i: int) -> tuple[float, np.ndarray, np.ndarray]:
        """(mass, com, inertia about com) of link i with its tips' payloads merged, frame {i}."""
        j = self.joints[i]
        bodies = [(j.mass, j.com, j.inertia)]
        for joint, r, p, payload, _ in self.tip_frames():
            if joint == i and (payload.mass != 0.0 or np.any(payload.inertia)):
                bodies.append((payload.mass, r @ payload.com + p, r @ payload.inertia @ r.T))
        if len(bodies) == 1:
            return j.mass, np.array(j.com), np.array(j.inertia)
        return _inertia.combine(bodies)

    def effective_last_link(self) -> tuple[float, np.ndarray, np.ndarray]:
        """:meth:`loaded_link` of the first tip's joint (the last link of a chain)."""
        return self.loaded_link(self.tool_joint)

    def kernel_data(self) -> np.ndarray:
        """
        Return the model packed for the algorithms: an ``(n+T, KERNEL_WIDTH)`` read-only array.

        Row i < n (joint i+1 in Craig's numbering): placement, mass, centre of mass, inertia
        about the centre of mass, joint type and parent, in the columns named in
        :mod:`newton_euler_ros._kernels`; the payloads are merged into their links. Rows
        n .. n+T−1: the tips' tool frames ``R`` and ``p`` and the joints they hang from.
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
        frames = self.tip_frames()
        k = np.zeros((n + len(frames), KERNEL_WIDTH))
        for i, j in enumerate(self.joints):
            k[i, _k.R00:_k.R22 + 1] = j.rotation.reshape(9)
            k[i, _k.PX:_k.PZ + 1] = j.translation
            m, c, ic = self.loaded_link(i)
            k[i, _k.MASS] = m
            k[i, _k.CX:_k.CZ + 1] = c
            k[i, _k.IXX:_k.IYZ + 1] = _inertia.entries(ic)
            k[i, _k.PRISMATIC] = 1.0 if j.is_prismatic else 0.0
            k[i, _k.PARENT] = i - 1 - self.parents[i]  # _kernels.parent_of reads it back
        k[:n, _k.ARMATURE] = self.armature
        f = self.friction
        k[:n, _k.VISCOUS], k[:n, _k.COULOMB], k[:n, _k.STATIC] = f.viscous, f.coulomb, f.static
        for t, (joint, r, p, _, _) in enumerate(frames):
            k[n + t, _k.R00:_k.R22 + 1] = r.reshape(9)
            k[n + t, _k.PX:_k.PZ + 1] = p
            k[n + t, _k.PARENT] = n + t - 1 - joint
        k.setflags(write=False)
        return k, k.tolist()

    def ext_width(self) -> int:
        """Entries of this model's ``ext`` vectors: the first tip's wrench and the others'."""
        return _k.EXT_WIDTH + _k.TIP_WRENCH * len(self.more_tips)

    def contact_entries(self) -> np.ndarray:
        """Return the tips' contact wrenches as the entries of an ``ext`` vector (rest zero)."""
        ext = np.zeros(self.ext_width())
        for t, (_, _, _, _, contact) in enumerate(self.tip_frames()):
            o = _k.F_X if t == 0 else _k.EXT_WIDTH + _k.TIP_WRENCH * (t - 1)
            ext[o:o + 3] = contact.force
            ext[o + 3:o + 6] = contact.torque
        return ext

    @functools.cached_property
    def kernel_pack(self) -> 'KernelPack':
        """Per-model constants of the compiled single-call path (:class:`KernelPack`)."""
        n = self.dof
        k = self.kernel_data()
        rows = k.shape[0]
        pack = np.zeros((rows + _k.PACK_EXTRA, max(KERNEL_WIDTH, self.ext_width())))
        pack[:rows, :KERNEL_WIDTH] = k
        contact = self.contact_entries()
        friction = not self.friction.is_zero
        for row, gravity, with_contact, with_friction in (
            (_k.PACK_ID, self.gravity, True, False),
            (_k.PACK_ID_NO_GRAVITY, np.zeros(3), True, False),
            (_k.PACK_GRAVITY, self.gravity, False, False),
            (_k.PACK_FRICTION_ID, self.gravity, True, True),
            (_k.PACK_FRICTION_ID_NO_GRAVITY, np.zeros(3), True, True),
        ):
            ext = pack[rows - 1 + row]
            if with_contact:
                ext[:contact.size] = contact
            ext[_k.G_X:_k.G_Z + 1] = gravity
            if with_friction and friction:  # a band of 0.0 (no friction) otherwise
                ext[_k.FRICTION_BAND] = self.friction.velocity_threshold
                ext[_k.FRICTION_LOOKAHEAD] = self.friction.breakaway_lookahead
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
            **({'parents': list(self.parents), 'tips': list(self.tips)} if self.is_tree else {}),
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
        tip_link,
        *,
        locked_joints=None,
        gravity=DEFAULT_GRAVITY,
    ) -> 'RobotModel':
        """
        Build the chain ``root_link`` → ``tip_link`` of a URDF, or the tree to several tips.

        ``tip_link``: a link name (a chain) or a sequence of link names (the tree of the paths
        from ``root_link`` to each). See :mod:`newton_euler_ros.urdf`.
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
        tip_link,
        *,
        xacro_args=None,
        locked_joints=None,
        gravity=DEFAULT_GRAVITY,
    ) -> 'RobotModel':
        """
        Build the chain (or tree) of a ``.urdf`` file, or of a ``.xacro`` file expanded first.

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
        """URDF text of this model (fixed base ``base_link``, one link per joint, tool links)."""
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
