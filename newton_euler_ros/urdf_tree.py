"""
A parsed URDF as a tree of links and joints: parsing, poses, link bodies, locked positions.

What :func:`newton_euler_ros.urdf.model_from_urdf` builds a model from; errors are
:class:`~newton_euler_ros.model.ModelError` naming the URDF element (see that module).
"""

from __future__ import annotations

import math
import threading
from typing import Mapping

import numpy as np

from . import inertia as _inertia
from .bounded_text import clip
from .bounded_text import clip_items
from .model import ModelError
from .transforms import rpy_matrix

MOVABLE = ('revolute', 'continuous', 'prismatic')
PARSE_LOCK = threading.Lock()


def parse_urdf(urdf_xml: str):
    """
    Parse URDF text with urdf_parser_py, without its stderr chatter.

    Returns ``(robot, messages)``: the ``urdf_parser_py.urdf.Robot`` and the parser's
    messages (unknown tags/attributes). Raises ``ModelError("robot_description", ...)``.
    """
    if isinstance(urdf_xml, bytes):
        urdf_xml = urdf_xml.decode('utf-8')
    if not isinstance(urdf_xml, str) or not urdf_xml.strip():
        raise ModelError('robot_description', 'empty URDF text')
    from urdf_parser_py import urdf as _urdf
    from urdf_parser_py.xml_reflection import core as _core

    messages: list[str] = []
    with PARSE_LOCK:
        saved = _core.on_error
        _core.on_error = messages.append
        try:
            robot = _urdf.URDF.from_xml_string(urdf_xml.encode('utf-8'))
        except Exception as exc:  # the parser raises many types (lxml, Assertion, Value, Key...)
            raise ModelError(
                'robot_description', f'cannot parse URDF: {type(exc).__name__}: {exc}'
            ) from None
        finally:
            _core.on_error = saved
    return robot, messages


def pose(origin) -> tuple[np.ndarray, np.ndarray]:
    """``(R, p)`` of a URDF ``<origin>`` (identity for None)."""
    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = origin.xyz if origin.xyz is not None else (0.0, 0.0, 0.0)
    rpy = origin.rpy if origin.rpy is not None else (0.0, 0.0, 0.0)
    return rpy_matrix(rpy), np.array(xyz, dtype=float)


def joint_axis(joint) -> np.ndarray:
    """Return a joint's unit ``<axis>`` (``(1, 0, 0)`` when missing, the URDF default)."""
    a = np.array(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    key = f'urdf.joint.{joint.name}'
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ModelError(
            key, f'joint {joint.name!r}: <axis xyz> must be 3 finite numbers, got {joint.axis!r}'
        )
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:
        raise ModelError(key, f'joint {joint.name!r}: <axis xyz> is the zero vector')
    return a / norm


def link_body(link) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, com, inertia about com) of a URDF link in its own link frame."""
    inertial = link.inertial
    if inertial is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    key = f'urdf.link.{link.name}'
    mass = float(inertial.mass if inertial.mass is not None else 0.0)
    if not math.isfinite(mass) or mass < 0.0:
        raise ModelError(
            f'{key}.mass', f'link {link.name!r}: mass must be finite and >= 0, got {mass}'
        )
    r, p = pose(inertial.origin)
    i = inertial.inertia
    six = [0.0] * 6 if i is None else [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz]
    try:
        local, _ = _inertia.check(six, name=f'{key}.inertia')
    except ValueError as exc:
        raise ModelError(
            f'{key}.inertia', f"link {link.name!r}: {str(exc).split(': ', 1)[-1]}"
        ) from None
    return mass, p, r @ local @ r.T


def moved(joint, position: float) -> tuple[np.ndarray, np.ndarray]:
    """Child link frame in the parent link frame for a (locked) joint at ``position``."""
    r0, p0 = pose(joint.origin)
    if joint.type == 'fixed' or position == 0.0:
        return r0, p0
    a = joint_axis(joint)
    if joint.type == 'prismatic':
        return r0, p0 + r0 @ (a * position)
    kx = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    rot = np.eye(3) + math.sin(position) * kx + (1.0 - math.cos(position)) * (kx @ kx)
    return r0 @ rot, p0


class UrdfTree:
    """Parent/child maps of a parsed URDF with loop and dangling-reference checks."""

    def __init__(self, robot):
        self.robot = robot
        self.links = {}
        for link in robot.links:
            if link.name in self.links:
                raise ModelError(f'urdf.link.{link.name}', f'link {link.name!r} is defined twice')
            self.links[link.name] = link
        self.joints = {}
        self.parent_joint = {}  # child link -> joint
        self.children = {}  # link -> [joints]
        for j in robot.joints:
            key = f'urdf.joint.{j.name}'
            if j.name in self.joints:
                raise ModelError(key, f'joint {j.name!r} is defined twice')
            self.joints[j.name] = j
            for role, link in (('parent', j.parent), ('child', j.child)):
                if link not in self.links:
                    raise ModelError(key, f'joint {j.name!r}: {role} link {link!r} does not exist')
            if j.child in self.parent_joint:
                other = self.parent_joint[j.child].name
                raise ModelError(
                    key,
                    f'closed loop: link {j.child!r} is the child of joints {other!r} and '
                    f'{j.name!r} (a URDF must be a tree)',
                )
            self.parent_joint[j.child] = j
            self.children.setdefault(j.parent, []).append(j)
        self._check_no_cycle()

    def _check_no_cycle(self) -> None:
        """
        Reject a cycle without a double parent: a chain of parents that never reaches a root.

        Every link has at most one parent here, so walking up from each link once and
        marking what is known to reach a root makes this O(links) (walking up from every
        link anew took 16 s for a 15,000-link chain).
        """
        rooted = set()  # links whose chain of parents ends at a root
        for start in self.links:
            walk = []
            on_walk = set()
            link = start
            while link in self.parent_joint and link not in rooted:
                if link in on_walk:
                    raise ModelError(
                        f'urdf.joint.{self.parent_joint[link].name}',
                        f'closed loop through link {link!r} (a URDF must be a tree)',
                    )
                walk.append(link)
                on_walk.add(link)
                link = self.parent_joint[link].parent
            rooted.update(walk)

    def path(self, root: str, tip: str) -> list:
        """Joints from root to tip (tip must lie below root; an iterative walk up)."""
        for key, name in (('robot.root_link', root), ('robot.tip_link', tip)):
            if not isinstance(name, str) or name not in self.links:
                shown = clip(name, 80) if isinstance(name, str) else name
                raise ModelError(
                    key,
                    f'link {shown!r} is not in the URDF '
                    f'(links: {clip_items(sorted(self.links), len(self.links), 40)})',
                )
        joints = []
        link = tip
        while link != root:
            j = self.parent_joint.get(link)
            if j is None:
                raise ModelError(
                    'robot.tip_link',
                    f'link {clip(tip, 80)!r} is not below root link {clip(root, 80)!r}',
                )
            joints.append(j)
            link = j.parent
        joints.reverse()
        return joints


def locked_positions(tree: UrdfTree, chain_names: set, locked_joints) -> dict:
    """Return the checked ``locked_joints`` (``{name: position}``): off-chain movable joints."""
    given = {}
    if locked_joints:
        if not isinstance(locked_joints, Mapping):
            raise ModelError(
                'robot.locked_joints',
                f'expected a mapping joint name -> position, '
                f'got {type(locked_joints).__name__}',
            )
        for name, value in locked_joints.items():
            key = f'robot.locked_joints.{name}'
            j = tree.joints.get(name)
            if j is None:
                raise ModelError(key, f'joint {name!r} is not in the URDF')
            if name in chain_names:
                raise ModelError(
                    key,
                    f'joint {name!r} is on the chain between root and tip; it cannot be locked',
                )
            if j.type not in MOVABLE:
                raise ModelError(
                    key,
                    f'joint {name!r} is {j.type}; only revolute, continuous and prismatic '
                    'joints can be locked at a position',
                )
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float, np.integer, np.floating))
                or not math.isfinite(float(value))
            ):
                raise ModelError(key, f'expected a finite number, got {value!r}')
            given[name] = float(value)
    return given
