"""
URDF in and out: the chain ``root_link`` → ``tip_link`` (or a tree) of a URDF as a model.

Reading (:func:`model_from_urdf`)
--------------------------------
The file is parsed with ``urdf_parser_py`` (urdfdom-py); its complaints about tags it does
not know (``<ros2_control>``, ``<gazebo>`` extensions, ...) are collected instead of printed
and kept in ``model.description["parser_messages"]``.

* The movable joints (``revolute``, ``continuous``, ``prismatic``) on the path from
  ``root_link`` to ``tip_link`` become the model's joints, in path order, named as in the
  URDF. ``tip_link`` may be a sequence of link names: the joints on the paths to each tip
  then become the model's joints (a joint the paths share, once), parents before children
  (depth first, children in URDF order), ``model.parents`` giving each joint's parent and
  ``model.tips`` the tips in the order given; each tip's tool frame is its link's frame in
  the frame of the joint it hangs from. Everything else is locked and merged as below
  ("the chain" reads "the tree"). ``continuous`` is a revolute joint without position
  limits. A missing ``<axis>`` means ``(1, 0, 0)`` (URDF spec); the axis is normalised.
* Joint frame {i} = parent link frame · ``<origin>`` · ``align_z(axis)``, so the joint turns
  about / slides along its local ``Ẑ`` exactly like a DH joint (the kernel is the same).
  ``fixed`` joints on the path are folded into the next placement (or the tool frame).
* Mass: each link's ``<inertial>`` (origin xyz/rpy, mass, inertia about the inertial frame)
  is expressed in the frame of the joint that moves it and merged exactly
  (:func:`newton_euler_ros.inertia.combine`). Merged into chain link i: every link rigidly
  attached to it through ``fixed`` joints (before, between and after the movable joints,
  including everything hanging beyond ``tip_link``) and every subtree of an off-chain movable
  joint (fingers, ...), locked at ``locked_joints[name]`` or 0. An off-chain ``mimic`` joint
  whose leader is also off the chain is locked at ``multiplier · leader + offset`` unless
  given explicitly; one whose leader is on the chain is locked (note).
* Links rigidly fixed to ``root_link`` (before the first movable joint) are part of the
  fixed base: their inertia is ignored and reported in ``model.notes``, as is every merge and
  lock.
* ``<limit effort>`` → ``Joint.effort_limit``; ``<dynamics damping friction>`` → the
  model's default viscous and Coulomb coefficients (static = Coulomb), overridable by the
  node's friction parameters.
* Tool frame = ``tip_link``'s frame in the last joint frame.

Errors are :class:`~newton_euler_ros.model.ModelError` whose key names the offending URDF
element: ``urdf.joint.<name>``, ``urdf.link.<name>``, ``robot.root_link``, ``robot.tip_link``,
``robot.locked_joints.<name>`` or ``robot_description`` (unparsable text). Parsing and
the URDF's tree are :mod:`newton_euler_ros.urdf_tree`; description files and xacro
:mod:`newton_euler_ros.description_file`.

Writing (:func:`model_to_urdf`)
------------------------------
Any model becomes a URDF: ``base_link``, one link ``<joint>_link`` per joint whose frame is
joint frame {i} (inertial in that frame), joint origins from ``Joint.rotation`` /
``Joint.translation`` (rpy by :func:`~newton_euler_ros.transforms.matrix_rpy`), axis
``0 0 1``, effort limits and friction, and the tool frame as link ``tool0`` on a fixed joint.
``model_from_urdf(model_to_urdf(m), "base_link", "tool0")`` has the same dynamics as ``m``
(payload and contact are run-time parameters and are not written; URDF has a single friction
value, so the static level comes back equal to Coulomb).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from . import inertia as _inertia
from .bounded_text import clip
from .bounded_text import clip_items
from .description_file import expand_xacro
from .description_file import parse_xacro_args
from .description_file import read_description_file
from .description_file import XacroLimits
from .model import DEFAULT_GRAVITY
from .model import DEFAULT_ROBOT_NAME
from .model import Friction
from .model import Joint
from .model import ModelError
from .model import PRISMATIC
from .model import REVOLUTE
from .model import RobotModel
from .model import Tip
from .transforms import align_z
from .transforms import matrix_rpy
from .urdf_tree import joint_axis
from .urdf_tree import link_body
from .urdf_tree import locked_positions
from .urdf_tree import MOVABLE
from .urdf_tree import moved
from .urdf_tree import parse_urdf
from .urdf_tree import pose
from .urdf_tree import UrdfTree

__all__ = [
    'model_from_urdf',
    'model_to_urdf',
    'parse_urdf',
    'read_description_file',
    'parse_xacro_args',
    'model_from_description_file',
    'expand_xacro',
    'XacroLimits',
]


# ---------------------------------------------------------------------------- URDF -> model
def tip_links(tip_link) -> list:
    """``tip_link`` as a list of distinct link names (one for a chain); ModelError naming it."""
    if isinstance(tip_link, str):
        return [tip_link]
    if not isinstance(tip_link, Sequence) or not tip_link:
        raise ModelError(
            'robot.tip_link', f'expected a link name or a list of link names, got {tip_link!r}'
        )
    tips = list(tip_link)
    for t in tips:
        if not isinstance(t, str) or not t:
            raise ModelError('robot.tip_link', f'expected link names, got {clip(repr(t), 80)}')
    seen, dup = set(), set()
    for t in tips:  # linear in the names (a count per name was quadratic: 4.8 s for 20,000)
        (dup if t in seen else seen).add(t)
    if dup:
        raise ModelError('robot.tip_link', f'tip links given twice: {clip_items(sorted(dup))}')
    return tips


def spanned_joints(tree: UrdfTree, root_link: str, tips: list) -> dict:
    """
    Return the joints on the paths ``root_link`` → each tip, by name (checked: no coupled joint).

    :class:`ModelError` naming the joint (a mimic or unsupported joint on a path) or
    ``robot.tip_link`` (a tip with no movable joint before it).
    """
    spanned = {}
    for tip in tips:
        path = tree.path(root_link, tip)
        for j in path:
            check_path_joint(j, root_link, tip)
            spanned[j.name] = j
        if not any(j.type in MOVABLE for j in path):
            raise ModelError(
                'robot.tip_link',
                f'no movable joint between root {clip(root_link, 80)!r} and tip {clip(tip, 80)!r}',
            )
    return spanned


def check_path_joint(j, root_link: str, tip: str) -> None:
    """Refuse a coupled (mimic) or unsupported joint between root and a tip."""
    key = f'urdf.joint.{j.name}'
    if j.type in MOVABLE and j.mimic is not None:
        raise ModelError(
            key,
            f'joint {j.name!r} mimics {j.mimic.joint!r} and lies between root '
            f'{root_link!r} and tip {tip!r}: coupled joints are not supported '
            '(lock it off the chain or choose another tip)',
        )
    if j.type not in MOVABLE and j.type != 'fixed':
        raise ModelError(
            key,
            f'joint {j.name!r} of type {j.type!r} between root and tip: only revolute, '
            'continuous, prismatic and fixed joints are supported on the chain',
        )


class LockedAt:
    """The positions of the locked joints: given, else a mimic of a locked leader, else 0."""

    def __init__(self, tree: UrdfTree, spanned: dict, given: dict, notes: list):
        self.tree, self.spanned, self.given, self.notes = tree, spanned, given, notes
        self.at: dict = {}

    def of(self, j) -> float:
        """Joint ``j``'s locked position [rad | m] (recorded in ``at``)."""
        if j.name in self.at:
            return self.at[j.name]
        mimic = j.mimic
        if j.name in self.given:
            value = self.given[j.name]
        elif (
            mimic is not None
            and mimic.joint in self.tree.joints
            and mimic.joint not in self.spanned
            and mimic.joint != j.name
        ):
            self.at[j.name] = 0.0  # guards mimic cycles
            mult = 1.0 if mimic.multiplier is None else float(mimic.multiplier)
            off = 0.0 if mimic.offset is None else float(mimic.offset)
            value = mult * self.of(self.tree.joints[mimic.joint]) + off
        else:
            value = 0.0
            if mimic is not None and mimic.joint in self.spanned:
                self.notes.append(
                    f'joint {j.name!r} mimics chain joint {mimic.joint!r} but is off the chain: '
                    f'locked at 0'
                )
        self.at[j.name] = value
        return value


class TreeWalk:
    """
    The model's segments from a depth-first walk of the URDF from ``root_link``.

    Segment 0 is the fixed base, segment ``i + 1`` the rigid body joint i moves: its
    ``bodies`` (mass, com, inertia in the segment frame) and ``members`` (notes); the joints
    (``movable``, ``placements``, ``parents``) in the order met (parents first) and the
    tips' ``tools`` (segment, R, p). A stack, not recursion: a URDF may be 15,000 links deep.
    """

    def __init__(self, tree: UrdfTree, spanned: dict, locked: LockedAt, tips: list):
        self.tree, self.spanned, self.locked, self.tips = tree, spanned, locked, set(tips)
        self.bodies, self.members = [[]], [[]]
        self.movable, self.placements, self.parents = [], [], []
        self.tools: dict = {}

    def run(self, root_link: str) -> 'TreeWalk':
        stack = [('link', root_link, 0, np.eye(3), np.zeros(3), '')]
        while stack:
            kind, item, seg, r, p, how = stack.pop()
            if kind == 'joint':
                stack.append(self.joint(item, seg, r, p))
            else:
                stack.extend(reversed(self.link(item, seg, r, p, how)))
        return self

    def joint(self, j, seg: int, r: np.ndarray, p: np.ndarray) -> tuple:
        """Make ``j`` the next model joint; the stack item of the link it moves."""
        r0, p0 = pose(j.origin)
        a = align_z(joint_axis(j))
        self.placements.append((r @ r0 @ a, r @ p0 + p))
        self.movable.append(j)
        self.parents.append(seg - 1)
        self.bodies.append([])
        self.members.append([])
        return ('link', j.child, len(self.movable), a.T, np.zeros(3), '')

    def link(self, name: str, seg: int, r: np.ndarray, p: np.ndarray, how: str) -> list:
        """Add link ``name`` (frame (r, p) in segment ``seg``); the stack items of its children."""
        m, c, i = link_body(self.tree.links[name])
        self.bodies[seg].append((m, r @ c + p, r @ i @ r.T))
        if how:
            self.members[seg].append(f'{name!r} ({how}, {m:g} kg)')
        if name in self.tips:
            self.tools[name] = (seg, r, p)
        items = []
        for cj in self.tree.children.get(name, []):
            if cj.name in self.spanned and cj.type in MOVABLE:
                items.append(('joint', cj, seg, r, p, ''))
                continue
            if cj.name in self.spanned:  # a fixed joint between root and a tip
                pos, why = 0.0, f'chain fixed joint {cj.name!r}'
            elif cj.type == 'fixed':
                pos, why = 0.0, f'fixed joint {cj.name!r}'
            elif cj.type in MOVABLE:
                pos = self.locked.of(cj)
                why = f'joint {cj.name!r} locked at {pos:g}'
            else:  # floating / planar off the chain: locked at its origin
                pos, why = 0.0, f'{cj.type} joint {cj.name!r} locked at its origin'
            rj, pj = moved(cj, pos)
            items.append(('link', cj.child, seg, r @ rj, r @ pj + p, why))
        return items


def model_joints(walk: TreeWalk, notes: list) -> tuple[list, Friction | None]:
    """Return the model's :class:`Joint` objects and the URDF's friction (None when all zero)."""
    joints, damping, coulomb = [], [], []
    for k, (j, (jr, jp)) in enumerate(zip(walk.movable, walk.placements)):
        m, c, i = _inertia.combine(walk.bodies[k + 1])
        effort = 0.0
        if j.limit is not None and j.limit.effort is not None:
            effort = float(j.limit.effort)
            if not math.isfinite(effort) or effort < 0.0:
                raise ModelError(
                    f'urdf.joint.{j.name}.limit.effort',
                    f'joint {j.name!r}: effort limit must be finite and >= 0, got {effort}',
                )
        kind = PRISMATIC if j.type == 'prismatic' else REVOLUTE
        joints.append(Joint(j.name, kind, jr, jp, m, c, i, effort))
        dyn = j.dynamics
        dv = float(dyn.damping) if dyn is not None and dyn.damping is not None else 0.0
        dc = float(dyn.friction) if dyn is not None and dyn.friction is not None else 0.0
        for what, v in (('damping', dv), ('friction', dc)):
            if not math.isfinite(v) or v < 0.0:
                raise ModelError(
                    f'urdf.joint.{j.name}.dynamics.{what}',
                    f'joint {j.name!r}: <dynamics {what}> must be finite and >= 0, got {v}',
                )
        damping.append(dv)
        coulomb.append(dc)
        if walk.members[k + 1]:
            notes.append(
                f'merged into the link of joint {j.name!r}: ' + ', '.join(walk.members[k + 1])
            )
    friction = Friction(damping, coulomb, coulomb) if any(damping) or any(coulomb) else None
    return joints, friction


def model_from_urdf(
    urdf_xml: str, root_link: str, tip_link, *, locked_joints=None, gravity=DEFAULT_GRAVITY
) -> RobotModel:
    """
    Build the chain ``root_link`` → ``tip_link`` of a URDF, or the tree to several tips.

    ``tip_link``: a link name, or a sequence of link names (see the module docstring).
    ``locked_joints``: positions [rad | m] for off-chain movable joints (others are locked
    at 0). ``gravity``: gravity vector in the ``root_link`` frame [m/s²].
    """
    tips = tip_links(tip_link)
    robot, messages = parse_urdf(urdf_xml)
    tree = UrdfTree(robot)
    spanned = spanned_joints(tree, root_link, tips)
    given = locked_positions(tree, set(spanned), locked_joints)
    notes: list[str] = []
    locked = LockedAt(tree, spanned, given, notes)
    walk = TreeWalk(tree, spanned, locked, tips).run(root_link)
    joints, friction = model_joints(walk, notes)
    base_mass = sum(b[0] for b in walk.bodies[0])
    members = walk.members[0]
    notes.insert(
        0,
        f'root link {root_link!r} is the fixed base: its inertia and that of the links rigidly '
        f'fixed to it are ignored ({base_mass:g} kg'
        + (': ' + ', '.join(members) if members else '')
        + ')',
    )
    for name, v in sorted(locked.at.items()):
        notes.append(f'off-chain joint {name!r} locked at {v:g}')
    for name in given:
        if name not in locked.at:
            notes.append(f'locked joint {name!r} does not hang from the chain: ignored')
    if messages:
        notes.append(f'URDF parser ignored {len(messages)} unknown element(s)/attribute(s)')
    description = {
        'source': 'urdf',
        'robot_name': robot.name,
        'root_link': root_link,
        'tip_link': tip_link if isinstance(tip_link, str) else list(tips),
        'joints': [j.name for j in walk.movable],
        'locked_joints': dict(sorted(locked.at.items())),
        'fixed_joints': [j.name for j in spanned.values() if j.type == 'fixed'],
        'parser_messages': list(messages),
    }
    seg, tool_r, tool_p = walk.tools[tips[0]]
    more = tuple(Tip(t, walk.tools[t][0] - 1, *walk.tools[t][1:]) for t in tips[1:])
    return RobotModel(
        tuple(joints),
        name=robot.name or DEFAULT_ROBOT_NAME,
        tool_rotation=tool_r,
        tool_translation=tool_p,
        gravity=gravity,
        friction=friction,
        description=description,
        notes=tuple(notes),
        parents=tuple(walk.parents),
        tip=tips[0],
        tool_joint=seg - 1,
        more_tips=more,
    )


def model_from_description_file(
    path,
    root_link: str,
    tip_link,
    *,
    xacro_args: Mapping[str, str] | None = None,
    locked_joints=None,
    gravity=DEFAULT_GRAVITY,
) -> RobotModel:
    """Build the model of a ``.urdf`` or ``.xacro`` file (:func:`read_description_file`)."""
    xml = read_description_file(path, xacro_args)
    return model_from_urdf(xml, root_link, tip_link, locked_joints=locked_joints, gravity=gravity)


# ---------------------------------------------------------------------------- model -> URDF
def _num(x) -> str:
    v = float(x)
    if v == 0.0:
        return '0'
    return repr(v)


def _vec(v) -> str:
    return ' '.join(_num(x) for x in v)


def model_to_urdf(model: RobotModel) -> str:
    """
    Return the URDF text of ``model`` (see the module docstring).

    ``base_link`` → ``<joint>_link`` … → ``tool0``; a tree's joints hang from their parents'
    links and its tool links are named after its tips.
    """
    q = quoteattr
    out = [
        '<?xml version="1.0"?>',
        f'<!-- generated by newton_euler_ros from RobotModel {model.name!r}: link <joint>_link '
        'is joint frame '
        '{i} (z = joint axis); effort 0 = unknown; payload and contact are not included -->',
        f'<robot name={q(model.name)}>',
        '  <link name="base_link"/>',
    ]
    f = model.friction
    for k, j in enumerate(model.joints):
        link = f'{j.name}_link'
        parent = link_of(model, model.parents[k])
        out.append(f'  <link name={q(link)}>')
        if j.mass > 0.0 or np.any(j.inertia):
            e = _inertia.entries(j.inertia)
            out += [
                '    <inertial>',
                f'      <origin xyz="{_vec(j.com)}" rpy="0 0 0"/>',
                f'      <mass value="{_num(j.mass)}"/>',
                f'      <inertia ixx="{_num(e[0])}" iyy="{_num(e[1])}" izz="{_num(e[2])}" '
                f'ixy="{_num(e[3])}" ixz="{_num(e[4])}" iyz="{_num(e[5])}"/>',
                '    </inertial>',
            ]
        out.append('  </link>')
        jtype = 'prismatic' if j.is_prismatic else 'continuous'
        out += [
            f'  <joint name={q(j.name)} type={q(jtype)}>',
            f'    <parent link={q(parent)}/>',
            f'    <child link={q(link)}/>',
            f'    <origin xyz="{_vec(j.translation)}" rpy="{_vec(matrix_rpy(j.rotation))}"/>',
            '    <axis xyz="0 0 1"/>',
        ]
        if j.is_prismatic:
            # URDF requires a range for prismatic joints; the model has none
            # (placeholder for sliders)
            out.append(
                f'    <limit effort="{_num(j.effort_limit)}" velocity="0" lower="-1" upper="1"/>'
            )
        elif j.effort_limit > 0.0:
            out.append(f'    <limit effort="{_num(j.effort_limit)}" velocity="0"/>')
        if f.viscous[k] or f.coulomb[k]:
            out.append(
                f'    <dynamics damping="{_num(f.viscous[k])}" friction="{_num(f.coulomb[k])}"/>'
            )
        out.append('  </joint>')
    names = model.tips if model.is_tree else ('tool0',)
    for name, (joint, r, p, _, _) in zip(names, model.tip_frames()):
        out += [
            f'  <link name={q(name)}/>',
            f'  <joint name={q(name + "_joint")} type="fixed">',
            f'    <parent link={q(link_of(model, joint))}/>',
            f'    <child link={q(name)}/>',
            f'    <origin xyz="{_vec(p)}" rpy="{_vec(matrix_rpy(r))}"/>',
            '  </joint>',
        ]
    out += ['</robot>', '']
    return '\n'.join(out)


def link_of(model: RobotModel, joint: int) -> str:
    """Return the written URDF's link of joint ``joint`` (``base_link`` for −1)."""
    return 'base_link' if joint < 0 else f'{model.joints[joint].name}_link'
