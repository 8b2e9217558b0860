"""
The ROS parameter schema (README "Parameter schema") <-> :class:`RobotModel`.

ROS-free: takes the plain dict a params file holds under ``ros__parameters`` (nested or with
dotted keys), as rclpy parameters or ``yaml.safe_load`` produce it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import inertia as _inertia
from .bounded_text import clip
from .model import Contact
from .model import DEFAULT_GRAVITY
from .model import DEFAULT_ROBOT_NAME
from .model import DEFAULT_TIP
from .model import DEFAULT_VELOCITY_THRESHOLD
from .model import DH_CONVENTIONS
from .model import finite_float
from .model import finite_vec
from .model import Friction
from .model import JOINT_TYPES
from .model import joints_from_dh
from .model import ModelError
from .model import Payload
from .model import RobotModel
from .tip_parameters import plain_list
from .tip_parameters import urdf_tips
from .tip_parameters import with_tip_payload

__all__ = [
    'flatten',
    'nest',
    'model_from_parameters',
    'model_from_node_parameters',
    'default_robot_parameters',
    'load_params_file',
    'description_from_file',
    'check_urdf_source',
    'model_parameters',
    'dh_links',
    'MODEL_SECTIONS',
    'ROBOT_SOURCES',
    'DEFAULT_SOURCE',
    'ROBOT_KEYS',
    'JOINT_KEYS',
]

#: top-level keys of the model: sections, and ``armature`` (a list, one value per joint)
MODEL_SECTIONS = ('robot', 'friction', 'payload', 'contact', 'armature')
#: where a node's robot comes from (``robot.source``), the default first
ROBOT_SOURCES = ('parameters', 'urdf')
DEFAULT_SOURCE = ROBOT_SOURCES[0]
ROBOT_KEYS = {
    'name',
    'convention',
    'joints',
    'gravity',
    'internal_gravity',
    'tool',
    'source',
    'root_link',
    'tip_link',
    'tip_links',
    'locked_joints',
    'description',
    'description_file',
    'xacro_args',
}
JOINT_KEYS = {'type', 'a', 'alpha', 'd', 'theta', 'mass', 'com', 'inertia', 'effort_limit'}
FRICTION_KEYS = {'viscous', 'coulomb', 'static', 'velocity_threshold', 'breakaway_lookahead'}
PAYLOAD_KEYS = {'mass', 'com', 'inertia', 'link'}
CONTACT_KEYS = {'force', 'torque'}


def flatten(params: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """
    Flatten nested keys: ``{"a": {"b": 1}, "c.d": 2}`` -> ``{"a.b": 1, "c.d": 2}``.

    Lists are values, not nested.
    """
    out: dict[str, Any] = {}
    for key, value in params.items():
        full = f'{prefix}{key}'
        if isinstance(value, Mapping):
            out.update(flatten(value, full + '.'))
        else:
            if full in out:
                raise ModelError(full, 'given twice (nested and dotted)')
            out[full] = value
    return out


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Inverse of :func:`flatten`."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        node = out
        parts = key.split('.')
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise ModelError(key, f"'{p}' is both a value and a section")
            node = nxt
        node[parts[-1]] = value
    return out


def _list(value) -> list:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return list(value)
    try:  # array.array from rclpy
        return list(value)
    except TypeError:
        return [value]


def _section(tree: Mapping[str, Any], name: str, allowed: set[str]) -> dict[str, Any]:
    sec = tree.get(name, {})
    if not isinstance(sec, Mapping):
        raise ModelError(name, 'expected a section (mapping)')
    unknown = sorted(set(sec) - allowed)
    if unknown:
        raise ModelError(
            f'{name}.{unknown[0]}', f"unknown key (allowed: {', '.join(sorted(allowed))})"
        )
    return dict(sec)


def _string(key: str, value) -> str:
    if not isinstance(value, str) or not value:
        raise ModelError(key, f'expected a non-empty string, got {value!r}')
    return value


def model_from_parameters(params: Mapping[str, Any]) -> RobotModel:
    """Build a :class:`RobotModel` from a ``ros__parameters`` dict (schema in README)."""
    if not isinstance(params, Mapping):
        raise ModelError('ros__parameters', f'expected a mapping, got {type(params).__name__}')
    flat = {k: v for k, v in flatten(params).items() if k.split('.', 1)[0] in MODEL_SECTIONS}
    tree = nest(flat)
    robot = _robot_section(tree)
    names = _joint_names(robot)
    convention = robot.get('convention', DH_CONVENTIONS[0])
    if convention not in DH_CONVENTIONS:
        raise ModelError(
            'robot.convention',
            f'unknown convention {convention!r} (expected modified or standard)',
        )
    links = [_link_row(robot, name) for name in names]
    tool_xyz, tool_rpy = _tool(robot)
    joints, tool_r, tool_p = joints_from_dh(convention, links, tool_xyz, tool_rpy)
    gravity = finite_vec('robot.gravity', _list(robot.get('gravity', DEFAULT_GRAVITY)), 3)
    friction = friction_from_section(_section(tree, 'friction', FRICTION_KEYS), len(names))
    payload, contact = _payload(tree), _contact(tree)
    armature = tree.get('armature')
    if isinstance(armature, Mapping):
        raise ModelError('armature', 'expected a list of numbers (one per joint), not a section')
    description = {
        'convention': convention,
        'links': [
            {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in row.items()}
            for row in links
        ],
        'tool': {'xyz': tool_xyz.tolist(), 'rpy': tool_rpy.tolist()},
    }
    return RobotModel(
        joints=tuple(joints),
        name=str(robot.get('name', DEFAULT_ROBOT_NAME)),
        tool_rotation=tool_r,
        tool_translation=tool_p,
        gravity=gravity,
        friction=friction,
        payload=payload,
        contact=contact,
        description=description,
        armature=None if armature is None else finite_vec('armature', _list(armature)),
    )


def _robot_section(tree: Mapping[str, Any]) -> Mapping[str, Any]:
    """Return the ``robot`` section of a model described by parameters (``robot.source``)."""
    robot = tree.get('robot')
    if not isinstance(robot, Mapping):
        raise ModelError('robot', 'missing robot section')
    source = robot.get('source', DEFAULT_SOURCE)
    if source == 'urdf':
        raise ModelError(
            'robot.source', 'urdf: build the model with RobotModel.from_urdf (the node does this)'
        )
    if source != 'parameters':
        raise ModelError(
            'robot.source', f'unknown source {source!r} (expected parameters or urdf)'
        )
    return robot


def _joint_names(robot: Mapping[str, Any]) -> list[str]:
    """Return ``robot.joints``, checked, and check that every other key of ``robot`` is known."""
    if 'joints' not in robot:
        raise ModelError('robot.joints', 'missing: list the joint names base to tip')
    names = [_string('robot.joints', n) for n in _list(robot['joints'])]
    if not names:
        raise ModelError('robot.joints', 'empty list')
    if len(set(names)) != len(names):
        raise ModelError('robot.joints', f'duplicate joint names in {names}')
    clash = sorted(set(names) & ROBOT_KEYS)
    if clash:
        raise ModelError(f'robot.{clash[0]}', 'a joint may not be named like a robot key')
    for key in robot:
        if key not in ROBOT_KEYS and key not in names:
            raise ModelError(
                f'robot.{key}',
                'unknown key: neither a robot setting nor a joint listed in robot.joints',
            )
    return names


def _link_row(robot: Mapping[str, Any], name: str) -> dict:
    """Return the checked DH row of joint ``name`` (its section ``robot.<name>``)."""
    key = f'robot.{name}'
    sec = robot.get(name)
    if not isinstance(sec, Mapping):
        raise ModelError(key, 'missing joint section')
    unknown = sorted(set(sec) - JOINT_KEYS)
    if unknown:
        raise ModelError(
            f'{key}.{unknown[0]}', f"unknown key (allowed: {', '.join(sorted(JOINT_KEYS))})"
        )
    jtype = sec.get('type', 'revolute')
    if jtype not in JOINT_TYPES:
        raise ModelError(
            f'{key}.type', f'unknown joint type {jtype!r} (expected revolute or prismatic)'
        )
    row = {'name': name, 'type': jtype}
    for k in ('a', 'alpha', 'd', 'theta', 'mass', 'effort_limit'):
        row[k] = finite_float(f'{key}.{k}', sec.get(k, 0.0))
    if row['mass'] < 0.0:
        raise ModelError(f'{key}.mass', f"negative mass {row['mass']}")
    if row['effort_limit'] < 0.0:
        raise ModelError(f'{key}.effort_limit', f"negative limit {row['effort_limit']}")
    row['com'] = finite_vec(f'{key}.com', _list(sec.get('com', [0.0] * 3)), 3)
    six = finite_vec(f'{key}.inertia', _list(sec.get('inertia', [0.0] * 6)), 6)
    try:
        row['inertia'], _ = _inertia.check(six, name=f'{key}.inertia')
    except ValueError as exc:
        raise ModelError(f'{key}.inertia', str(exc).split(': ', 1)[-1]) from None
    return row


def _tool(robot: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Return ``robot.tool``'s ``xyz`` and ``rpy`` (zeros where not given)."""
    tool = robot.get('tool', {})
    if not isinstance(tool, Mapping):
        raise ModelError('robot.tool', 'expected {xyz: [..], rpy: [..]}')
    unknown = sorted(set(tool) - {'xyz', 'rpy'})
    if unknown:
        raise ModelError(f'robot.tool.{unknown[0]}', 'unknown key (allowed: rpy, xyz)')
    tool_xyz = finite_vec('robot.tool.xyz', _list(tool.get('xyz', [0.0] * 3)), 3)
    tool_rpy = finite_vec('robot.tool.rpy', _list(tool.get('rpy', [0.0] * 3)), 3)
    return tool_xyz, tool_rpy


def _payload(tree: Mapping[str, Any]) -> Payload:
    """Return the ``payload`` section as a :class:`Payload` (none where not given)."""
    pay = _section(tree, 'payload', PAYLOAD_KEYS)
    link = pay.get('link', '')
    if link not in ('', DEFAULT_TIP):
        raise ModelError(
            'payload.link', f'{clip(str(link), 80)!r}: a DH model has one tip, {DEFAULT_TIP!r}'
        )
    return Payload(
        finite_float('payload.mass', pay.get('mass', 0.0)),
        finite_vec('payload.com', _list(pay.get('com', [0.0] * 3)), 3),
        _inertia.tensor(finite_vec('payload.inertia', _list(pay.get('inertia', [0.0] * 6)), 6)),
    )


def _contact(tree: Mapping[str, Any]) -> Contact:
    """Return the ``contact`` section as a :class:`Contact` (none where not given)."""
    con = _section(tree, 'contact', CONTACT_KEYS)
    return Contact(
        finite_vec('contact.force', _list(con.get('force', [0.0] * 3)), 3),
        finite_vec('contact.torque', _list(con.get('torque', [0.0] * 3)), 3),
    )


def friction_from_section(sec: Mapping[str, Any], n: int) -> Friction:
    """
    :class:`Friction` from a ``friction`` section.

    Missing ``viscous``/``coulomb`` lists are zeros; a missing ``static`` list equals
    ``coulomb`` (no breakaway peak: the torque is then continuous in velocity).
    """
    vals = {}
    for k in ('viscous', 'coulomb', 'static'):
        default = (
            vals['coulomb'] if k == 'static' else [0.0] * n
        )  # static defaults to the Coulomb level
        v = finite_vec(f'friction.{k}', _list(sec.get(k, default)))
        if v.size != n:
            raise ModelError(f'friction.{k}', f'expected {n} values (one per joint), got {v.size}')
        vals[k] = v
    return Friction(
        vals['viscous'],
        vals['coulomb'],
        vals['static'],
        finite_float(
            'friction.velocity_threshold',
            sec.get('velocity_threshold', DEFAULT_VELOCITY_THRESHOLD),
        ),
        finite_float('friction.breakaway_lookahead', sec.get('breakaway_lookahead', 0.0)),
    )


def load_params_file(path, node_name: str | None = None) -> dict[str, Any]:
    """
    Return the ``ros__parameters`` dict of a ROS 2 params file.

    Takes the entry for ``node_name`` (with or without leading slash / namespace), else
    ``/**``, else the only entry; wildcard entries are merged under a specific one, as
    rcl does.
    """
    import yaml

    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise ModelError(str(path), f'cannot read params file: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ModelError(str(path), f'not valid YAML: {exc}') from None
    if not isinstance(data, Mapping):
        raise ModelError(
            str(path), "not a ROS 2 params file (expected '<node>: {ros__parameters: ...}')"
        )
    entries = {
        k: v.get('ros__parameters')
        for k, v in data.items()
        if isinstance(v, Mapping) and isinstance(v.get('ros__parameters'), Mapping)
    }
    if not entries:
        raise ModelError(str(path), "no 'ros__parameters' section found")
    merged: dict[str, Any] = {}
    for wildcard in ('/**', '**'):
        if wildcard in entries:
            merged.update(flatten(entries[wildcard]))
    specific = None
    if node_name is not None:
        for k in entries:
            if k.lstrip('/') == node_name.lstrip('/') or k.rsplit('/', 1)[-1] == node_name.lstrip(
                '/'
            ):
                specific = k
    elif not merged:
        specific = next(iter(entries))
    if specific is not None:
        merged.update(flatten(entries[specific]))
    if not merged:
        raise ModelError(
            str(path), f'no parameters for node {node_name!r} (entries: {sorted(entries)})'
        )
    return nest(merged)


# ---------------------------------------------------------------------------- node parameters
def default_robot_parameters() -> tuple[dict[str, Any], str]:
    """Flat parameters of the embedded default robot (the shipped Panda config) and its path."""
    from .configs import config_path
    from .configs import DEFAULT_ROBOT

    path = config_path(DEFAULT_ROBOT)
    return flatten(load_params_file(path)), str(path)


def _model_keys(flat: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in flat.items() if k.split('.', 1)[0] in MODEL_SECTIONS}


def model_from_node_parameters(
    flat: Mapping[str, Any], description: str | None = None
) -> RobotModel:
    """
    Build the model a node's flat parameters describe (``robot.source: parameters`` or ``urdf``).

    ``description``: URDF text (for ``urdf``; else the ``robot_description`` parameter).
    Raises :class:`ModelError` naming the parameter; for ``urdf`` without any description yet,
    ``ModelError("robot_description", "not set ...")``.
    """
    params = _model_keys(flat)
    if flat.get('robot.source', DEFAULT_SOURCE) != 'urdf':
        if flat.get('robot.description_file'):
            raise ModelError('robot.description_file', 'needs robot.source: urdf')
        return model_from_parameters(params)
    xml = description if description else flat.get('robot_description', '')
    if not xml and flat.get('robot.description_file'):
        xml = description_from_file(flat)
    if not xml:
        raise ModelError('robot_description', 'not set (waiting for the robot_description topic)')
    return _with_overrides(_urdf_model(flat, xml), params)


def description_from_file(flat: Mapping[str, Any]) -> str:
    """
    Read the URDF text of ``robot.description_file``.

    xacro is expanded with ``robot.xacro_args``; :class:`ModelError` if the file is given
    together with the ``robot_description`` parameter.
    """
    from .urdf import parse_xacro_args
    from .urdf import read_description_file

    if flat.get('robot_description'):
        raise ModelError(
            'robot.description_file',
            'give either robot.description_file or the robot_description parameter, not both',
        )
    args = parse_xacro_args(plain_list(flat.get('robot.xacro_args', [])))
    return read_description_file(flat['robot.description_file'], args)


def check_urdf_source(flat: Mapping[str, Any]) -> None:
    """Check the URDF-source parameters that can be checked before any description exists."""
    if flat.get('robot.source', DEFAULT_SOURCE) != 'urdf':
        return
    root = flat.get('robot.root_link', '')
    if not isinstance(root, str) or not root:
        raise ModelError('robot.root_link', 'required with robot.source: urdf')
    urdf_tips(flat)


def _urdf_model(flat: Mapping[str, Any], xml: str) -> RobotModel:
    check_urdf_source(flat)
    root, tip = flat['robot.root_link'], urdf_tips(flat)
    locked = {}
    for k, v in flat.items():
        if k.startswith('robot.locked_joints.'):
            locked[k[len('robot.locked_joints.'):]] = finite_float(k, v)
    gravity = flat.get('robot.gravity', DEFAULT_GRAVITY)
    try:
        return RobotModel.from_urdf(
            xml, root, tip, locked_joints=locked or None, gravity=plain_list(gravity)
        )
    except ModelError:
        raise
    except Exception as exc:  # a loader bug or an unexpected parse error: still a clear rejection
        raise ModelError('robot_description', f'{type(exc).__name__}: {exc}') from None


def _subsection(params: Mapping[str, Any], section: str, allowed: set[str]) -> dict[str, Any]:
    sub = {k.split('.', 1)[1]: v for k, v in params.items() if k.startswith(section + '.')}
    for k in sub:
        if k not in allowed:
            raise ModelError(
                f'{section}.{k}', f"unknown key (allowed: {', '.join(sorted(allowed))})"
            )
    return sub


def _with_overrides(model: RobotModel, params: Mapping[str, Any]) -> RobotModel:
    """
    Apply the explicit parameters over the URDF's values.

    Explicit friction/payload/contact/armature parameters override the URDF's values
    (a URDF has no rotor inertia: armature is zero unless given).
    """
    fr = _subsection(params, 'friction', FRICTION_KEYS)
    if fr:
        model = model.with_friction(
            **{
                k: (plain_list(v) if k in ('viscous', 'coulomb', 'static') else v)
                for k, v in fr.items()
            }
        )
    pay = _subsection(params, 'payload', PAYLOAD_KEYS)
    if pay:
        model = with_tip_payload(model, pay)
    con = _subsection(params, 'contact', CONTACT_KEYS)
    if con:
        first = model.tips[0]  # a tree's contact parameters: its first tip (doc/node.md)
        model = model.with_contact(
            plain_list(con.get('force', model.contact.force)),
            plain_list(con.get('torque', model.contact.torque)),
            tip=first,
        )
    if 'armature' in params:
        armature = params['armature']
        if isinstance(armature, Mapping):
            raise ModelError('armature', 'expected a list of numbers (one per joint)')
        model = model.with_armature(finite_vec('armature', plain_list(armature)))
    return model


# ---------------------------------------------------------------------------- model -> parameters
def dh_links(joints, description: Mapping[str, Any]) -> list[dict[str, Any]]:
    """
    Return the DH rows of ``description`` with the mass, com and inertia of ``joints``.

    ``joints`` hold com and inertia in the joint frames {i}; the rows hold them in the DH link
    frames of the convention: the same frame for modified DH, ``com = Rᵀ (c − p)``,
    ``I = Rᵀ I R`` with ``(R, p)`` = the link's fixed part for standard DH (the inverse of
    :func:`newton_euler_ros.model.joints_from_dh`).
    """
    from .transforms import standard_dh_parts

    convention = description.get('convention')
    if convention not in DH_CONVENTIONS or 'links' not in description:
        raise ModelError('robot.convention', 'the model was not described by DH parameters')
    rows = []
    for row, joint in zip(description['links'], joints):
        com, tensor = np.array(joint.com), np.array(joint.inertia)
        if convention == 'standard':
            r, p = standard_dh_parts(row['a'], row['alpha'], row['d'], row['theta'])
            com, tensor = r.T @ (com - p), r.T @ tensor @ r
        rows.append({**row, 'mass': joint.mass, 'com': com.tolist(), 'inertia': tensor.tolist()})
    return rows


def model_parameters(model: RobotModel) -> dict[str, Any]:
    """
    Return the parameters that build ``model`` again.

    The nested ``ros__parameters`` dict (README "Parameter schema") that builds ``model``
    again with :func:`model_from_parameters`: for models described by DH parameters (the
    geometry comes from ``model.description``, the inertials from ``model.joints``).
    """
    d = model.description or {}
    links = dh_links(model.joints, d)
    robot: dict[str, Any] = {
        'name': model.name,
        'convention': d['convention'],
        'joints': [row['name'] for row in links],
        'gravity': model.gravity.tolist(),
        'tool': {'xyz': list(d['tool']['xyz']), 'rpy': list(d['tool']['rpy'])},
    }
    for row in links:
        robot[row['name']] = {
            'type': row['type'],
            **{k: float(row[k]) for k in ('a', 'alpha', 'd', 'theta', 'mass', 'effort_limit')},
            'com': row['com'],
            'inertia': _inertia.entries(np.array(row['inertia'])),
        }
    f, pay, con = model.friction, model.payload, model.contact
    return {
        'robot': robot,
        'friction': {
            'viscous': f.viscous.tolist(),
            'coulomb': f.coulomb.tolist(),
            'static': f.static.tolist(),
            'velocity_threshold': f.velocity_threshold,
            'breakaway_lookahead': f.breakaway_lookahead,
        },
        'payload': {
            'mass': pay.mass,
            'com': pay.com.tolist(),
            'inertia': _inertia.entries(pay.inertia),
        },
        'contact': {'force': con.force.tolist(), 'torque': con.torque.tolist()},
        'armature': model.armature.tolist(),
    }
