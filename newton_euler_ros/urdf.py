"""
URDF in and out: the serial chain ``root_link`` → ``tip_link`` of a URDF as a :class:`RobotModel`.

Reading (:func:`model_from_urdf`)
--------------------------------
The file is parsed with ``urdf_parser_py`` (urdfdom-py); its complaints about tags it does
not know (``<ros2_control>``, ``<gazebo>`` extensions, ...) are collected instead of printed
and kept in ``model.description["parser_messages"]``.

* The movable joints (``revolute``, ``continuous``, ``prismatic``) on the path from
  ``root_link`` to ``tip_link`` become the model's joints, in path order, named as in the
  URDF. ``continuous`` is a revolute joint without position limits. A missing ``<axis>``
  means ``(1, 0, 0)`` (URDF spec); the axis is normalised.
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
``robot.locked_joints.<name>`` or ``robot_description`` (unparsable text).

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

from dataclasses import dataclass
import importlib.util
import math
from pathlib import Path
import threading
from typing import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np

from . import inertia as _inertia
from .model import DEFAULT_GRAVITY
from .model import DEFAULT_ROBOT_NAME
from .model import Friction
from .model import Joint
from .model import ModelError
from .model import PRISMATIC
from .model import REVOLUTE
from .model import RobotModel
from .transforms import align_z
from .transforms import matrix_rpy
from .transforms import rpy_matrix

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

MOVABLE = ('revolute', 'continuous', 'prismatic')
_PARSE_LOCK = threading.Lock()
#: bytes of the child's stderr kept for the error message
_MESSAGE_BYTES = 2000
_FILE_KEY = 'robot.description_file'


# ---------------------------------------------------------------------------- parsing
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
    with _PARSE_LOCK:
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


def _pose(origin) -> tuple[np.ndarray, np.ndarray]:
    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = origin.xyz if origin.xyz is not None else (0.0, 0.0, 0.0)
    rpy = origin.rpy if origin.rpy is not None else (0.0, 0.0, 0.0)
    return rpy_matrix(rpy), np.array(xyz, dtype=float)


def _axis(joint) -> np.ndarray:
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


def _link_body(link) -> tuple[float, np.ndarray, np.ndarray]:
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
    r, p = _pose(inertial.origin)
    i = inertial.inertia
    six = [0.0] * 6 if i is None else [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz]
    try:
        local, _ = _inertia.check(six, name=f'{key}.inertia')
    except ValueError as exc:
        raise ModelError(
            f'{key}.inertia', f"link {link.name!r}: {str(exc).split(': ', 1)[-1]}"
        ) from None
    return mass, p, r @ local @ r.T


def _moved(joint, position: float) -> tuple[np.ndarray, np.ndarray]:
    """Child link frame in the parent link frame for a (locked) joint at ``position``."""
    r0, p0 = _pose(joint.origin)
    if joint.type == 'fixed' or position == 0.0:
        return r0, p0
    a = _axis(joint)
    if joint.type == 'prismatic':
        return r0, p0 + r0 @ (a * position)
    kx = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    rot = np.eye(3) + math.sin(position) * kx + (1.0 - math.cos(position)) * (kx @ kx)
    return r0 @ rot, p0


class _Tree:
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
        """Joints from root to tip (tip must lie below root)."""
        for key, name in (('robot.root_link', root), ('robot.tip_link', tip)):
            if not isinstance(name, str) or name not in self.links:
                raise ModelError(
                    key, f'link {name!r} is not in the URDF (links: {sorted(self.links)})'
                )
        joints = []
        link = tip
        while link != root:
            j = self.parent_joint.get(link)
            if j is None:
                raise ModelError('robot.tip_link', f'link {tip!r} is not below root link {root!r}')
            joints.append(j)
            link = j.parent
        joints.reverse()
        return joints


def _locked_positions(tree: _Tree, chain_names: set, locked_joints) -> dict:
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


# ---------------------------------------------------------------------------- URDF -> model
def model_from_urdf(
    urdf_xml: str, root_link: str, tip_link: str, *, locked_joints=None, gravity=DEFAULT_GRAVITY
) -> RobotModel:
    """
    Build the serial chain ``root_link`` → ``tip_link`` of a URDF (see the module docstring).

    ``locked_joints``: positions [rad | m] for off-chain movable joints (others are locked
    at 0). ``gravity``: gravity vector in the ``root_link`` frame [m/s²].
    """
    robot, messages = parse_urdf(urdf_xml)
    tree = _Tree(robot)
    path = tree.path(root_link, tip_link)
    chain_names = {j.name for j in path}
    given = _locked_positions(tree, chain_names, locked_joints)

    notes: list[str] = []
    for j in path:
        key = f'urdf.joint.{j.name}'
        if j.type in MOVABLE and j.mimic is not None:
            raise ModelError(
                key,
                f'joint {j.name!r} mimics {j.mimic.joint!r} and lies between root '
                f'{root_link!r} and tip {tip_link!r}: coupled joints are not supported '
                '(lock it off the chain or choose another tip)',
            )
        if j.type not in MOVABLE and j.type != 'fixed':
            raise ModelError(
                key,
                f'joint {j.name!r} of type {j.type!r} between root and tip: only revolute, '
                'continuous, prismatic and fixed joints are supported on the chain',
            )
    movable = [j for j in path if j.type in MOVABLE]
    if not movable:
        raise ModelError(
            'robot.tip_link', f'no movable joint between root {root_link!r} and tip {tip_link!r}'
        )

    # positions of locked joints: explicit, else mimic of a locked leader, else 0
    locked_at: dict = {}

    def position_of(j) -> float:
        if j.name in locked_at:
            return locked_at[j.name]
        if j.name in given:
            value = given[j.name]
        elif (
            j.mimic is not None
            and j.mimic.joint in tree.joints
            and j.mimic.joint not in chain_names
            and j.mimic.joint != j.name
        ):
            leader = tree.joints[j.mimic.joint]
            locked_at[j.name] = 0.0  # guards mimic cycles
            mult = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
            off = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            value = mult * position_of(leader) + off
        else:
            value = 0.0
            if j.mimic is not None and j.mimic.joint in chain_names:
                notes.append(
                    f'joint {j.name!r} mimics chain joint {j.mimic.joint!r} but is off the chain: '
                    f'locked at 0'
                )
        locked_at[j.name] = value
        return value

    # rigid bodies per segment: segment 0 = fixed base, segment i = moved by chain joint i
    bodies: list[list] = [[] for _ in range(len(movable) + 1)]
    members: list[list] = [[] for _ in range(len(movable) + 1)]

    def attach(link_name: str, seg: int, r: np.ndarray, p: np.ndarray, skip: str | None, how: str):
        """
        Add link ``link_name`` (frame (r, p) in the segment frame) and what hangs from it.

        Everything hanging from it is added too, except the child joint ``skip`` (the next chain
        joint).
        """
        m, c, i = _link_body(tree.links[link_name])
        bodies[seg].append((m, r @ c + p, r @ i @ r.T))
        if how:
            members[seg].append(f'{link_name!r} ({how}, {m:g} kg)')
        for cj in tree.children.get(link_name, []):
            if cj.name == skip:
                continue
            if cj.type == 'fixed':
                why = f'fixed joint {cj.name!r}'
                pos = 0.0
            elif cj.type in MOVABLE:
                pos = position_of(cj)
                why = f'joint {cj.name!r} locked at {pos:g}'
            else:  # floating / planar off the chain: locked at its origin
                pos = 0.0
                why = f'{cj.type} joint {cj.name!r} locked at its origin'
            rj, pj = _moved(cj, pos)
            attach(cj.child, seg, r @ rj, r @ pj + p, None, why)

    # walk the path: (r, p) = current link frame in the current segment frame
    r, p = np.eye(3), np.zeros(3)
    seg = 0
    placements = []
    link = root_link
    how = ''
    for j in path:
        attach(link, seg, r, p, j.name, how)
        if j.type == 'fixed':
            r0, p0 = _pose(j.origin)
            r, p = r @ r0, r @ p0 + p
            how = f'chain fixed joint {j.name!r}'
        else:
            how = ''
            r0, p0 = _pose(j.origin)
            a = align_z(_axis(j))
            placements.append((r @ r0 @ a, r @ p0 + p))
            seg += 1
            r, p = a.T, np.zeros(3)
        link = j.child
    attach(link, seg, r, p, None, how)
    tool_r, tool_p = r, p

    joints = []
    damping, coulomb = [], []
    for k, (j, (jr, jp)) in enumerate(zip(movable, placements)):
        m, c, i = _inertia.combine(bodies[k + 1])
        effort = 0.0
        if j.limit is not None and j.limit.effort is not None:
            effort = float(j.limit.effort)
            if not math.isfinite(effort) or effort < 0.0:
                raise ModelError(
                    f'urdf.joint.{j.name}.limit.effort',
                    f'joint {j.name!r}: effort limit must be finite and >= 0, got {effort}',
                )
        joints.append(
            Joint(
                j.name, PRISMATIC if j.type == 'prismatic' else REVOLUTE, jr, jp, m, c, i, effort
            )
        )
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
        merged = list(members[k + 1])
        if merged:
            notes.append(f'merged into the link of joint {j.name!r}: ' + ', '.join(merged))

    base_mass = sum(b[0] for b in bodies[0])
    notes.insert(
        0,
        f'root link {root_link!r} is the fixed base: its inertia and that of the links rigidly '
        f'fixed to it are ignored ({base_mass:g} kg'
        + (': ' + ', '.join(members[0]) if members[0] else '')
        + ')',
    )
    for name, v in sorted(locked_at.items()):
        notes.append(f'off-chain joint {name!r} locked at {v:g}')
    for name in given:
        if name not in locked_at:
            notes.append(f'locked joint {name!r} does not hang from the chain: ignored')
    if messages:
        notes.append(f'URDF parser ignored {len(messages)} unknown element(s)/attribute(s)')

    friction = None
    if any(damping) or any(coulomb):
        friction = Friction(damping, coulomb, coulomb)
    description = {
        'source': 'urdf',
        'robot_name': robot.name,
        'root_link': root_link,
        'tip_link': tip_link,
        'joints': [j.name for j in movable],
        'locked_joints': dict(sorted(locked_at.items())),
        'fixed_joints': [j.name for j in path if j.type == 'fixed'],
        'parser_messages': list(messages),
    }
    return RobotModel(
        tuple(joints),
        name=robot.name or DEFAULT_ROBOT_NAME,
        tool_rotation=tool_r,
        tool_translation=tool_p,
        gravity=gravity,
        friction=friction,
        description=description,
        notes=tuple(notes),
    )


# ---------------------------------------------------------------------------- files and xacro
def parse_xacro_args(items) -> dict[str, str]:
    """
    Turn ``['name:=value', ...]`` into ``{name: value}``.

    The xacro command-line form, as the node's ``robot.xacro_args``; :class:`ModelError` for
    a malformed item.
    """
    args = {}
    for item in items:
        name, sep, value = str(item).partition(':=')
        if not sep or not name.strip():
            raise ModelError('robot.xacro_args', f'expected name:=value, got {item!r}')
        args[name.strip()] = value
    return args


def read_description_file(
    path,
    xacro_args: Mapping[str, str] | None = None,
    *,
    limits: XacroLimits | None = None,
) -> str:
    """
    Read the URDF text of a ``.urdf`` file, or of an expanded ``.xacro`` file.

    A ``.xacro`` (``.urdf.xacro``) file is expanded by the ``xacro`` package with
    ``xacro_args`` (``$(arg name)``, literal strings) in a child process
    (:func:`expand_xacro`, bounded by ``limits``). Errors are
    ``ModelError("robot.description_file", ...)`` naming the file.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(_FILE_KEY, f'no such file: {str(p)!r}')
    if p.suffix != '.xacro':
        if xacro_args:
            raise ModelError('robot.xacro_args', f'given for {p.name}, which is not a .xacro file')
        try:
            return p.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(_FILE_KEY, f'cannot read {str(p)!r}: {exc}') from None
    return expand_xacro(p, xacro_args, limits or XacroLimits())


@dataclass(frozen=True)
class XacroLimits:
    """What one xacro expansion may cost before it is refused (:func:`expand_xacro`)."""

    #: [s] wall time of the child process; the 2-joint test arm takes 0.34-0.44 s (Python
    #: start and the xacro import included) on the shared 2-core test machine at load 10
    timeout: float = 30.0
    #: [bytes] address space of the child: an interpreter with xacro uses about 40 MB
    memory: int = 1 << 30
    #: [bytes] the expanded URDF (and the child's messages); 64 MiB is about 500,000 links
    output: int = 64 << 20
    #: macro expansions: a real arm's xacro expands a few hundred; xacro's cost per expansion
    #: grows with the document, 20,000 took 5.3 s on the shared 2-core test machine
    macro_calls: int = 20_000


def expand_xacro(path, xacro_args: Mapping[str, str] | None, limits: XacroLimits) -> str:
    """
    Expand a xacro file in a child process (``newton_euler_ros/xacro_child.py``).

    A xacro file is code, run with the rights of this process: only a file the operator
    chose may be given (the node takes it from its command line or params file only). The
    child keeps a runaway file from taking the caller with it: it is killed after
    ``limits.timeout``, its memory and output are bounded, and it refuses includes from
    outside the file's folder (and the ROS packages' share folders), recursive includes and
    more than ``limits.macro_calls`` macro expansions. ``xacro_args`` values are handed to
    xacro as literal strings. Raises ``ModelError("robot.description_file", ...)``.
    """
    import subprocess
    import sys
    import tempfile

    p = Path(path)
    where = str(p)
    if importlib.util.find_spec('xacro') is None:  # the child needs it: say so in one line
        raise ModelError(_FILE_KEY, f'{p.name}: install the xacro package to expand it')
    items = [f'{k}:={v}' for k, v in (xacro_args or {}).items()]
    with tempfile.TemporaryDirectory(prefix='xacro-') as tmp:
        out, err = Path(tmp) / 'urdf', Path(tmp) / 'stderr'
        # -P (3.11+): the package folder does not go on the child's sys.path (its model.py,
        # urdf.py, ... would shadow modules of the same name)
        isolated = ['-P'] if sys.version_info >= (3, 11) else []
        command = [sys.executable, *isolated, str(Path(__file__).with_name('xacro_child.py')),
                   str(p.resolve()), str(out), str(limits.macro_calls), str(limits.output),
                   str(limits.memory), str(math.ceil(limits.timeout) + 1), *items]
        with open(err, 'wb') as stderr:
            try:
                done = subprocess.run(
                    command, stdin=subprocess.DEVNULL, stdout=stderr, stderr=stderr,
                    timeout=limits.timeout, start_new_session=True, check=False,
                )
            except subprocess.TimeoutExpired:
                raise ModelError(
                    _FILE_KEY,
                    f'{where!r}: xacro expansion took longer than {limits.timeout:g} s: refused '
                    '(a macro that expands without bound?)',
                ) from None
        if done.returncode != 0:
            raise ModelError(_FILE_KEY, f'{where!r}: {_child_failure(err, done.returncode)}')
        if out.stat().st_size > limits.output:  # the child checks it: a second guard
            raise ModelError(
                _FILE_KEY, f'{where!r}: the expanded URDF exceeds {limits.output} bytes: refused'
            )
        return out.read_text(encoding='utf-8')


def _child_failure(err: Path, returncode: int) -> str:
    """Say why the child failed: its last message (bounded), or what killed it."""
    import signal

    with open(err, 'rb') as f:
        f.seek(max(0, err.stat().st_size - _MESSAGE_BYTES))
        lines = f.read().decode('utf-8', 'replace').strip().splitlines()
    if returncode < 0:
        name = signal.Signals(-returncode).name
        why = {'SIGXCPU': 'CPU time limit', 'SIGXFSZ': 'output size limit',
               'SIGKILL': 'killed'}.get(name, name)
        return f'xacro expansion stopped ({why}): refused'
    if lines and 'MemoryError' in lines[-1]:
        return 'xacro expansion ran out of its memory limit: refused'
    return lines[-1] if lines else f'xacro exited with code {returncode}'


def model_from_description_file(
    path,
    root_link: str,
    tip_link: str,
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

    ``base_link`` → ``<joint>_link`` … → ``tool0``.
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
    parent = 'base_link'
    f = model.friction
    for k, j in enumerate(model.joints):
        link = f'{j.name}_link'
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
        parent = link
    out += [
        '  <link name="tool0"/>',
        '  <joint name="tool0_joint" type="fixed">',
        f'    <parent link={q(parent)}/>',
        '    <child link="tool0"/>',
        f'    <origin xyz="{_vec(model.tool_translation)}" '
        f'rpy="{_vec(matrix_rpy(model.tool_rotation))}"/>',
        '  </joint>',
        '</robot>',
        '',
    ]
    return '\n'.join(out)
