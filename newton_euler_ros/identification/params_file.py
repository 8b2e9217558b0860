"""A :class:`~newton_euler_ros.model.RobotModel` written as a ROS 2 params file.

The file loads with :meth:`RobotModel.from_yaml` and with the node (``--params-file``): its
single entry is ``/**``, so every node name finds it.

* A DH model (built from the parameter schema, or identified from such a prior) is written
  in its convention, the DH rows with the model's masses, centres of mass and inertias
  (converted back to the DH link frames for standard DH).
* Any other model (a URDF chain) is written as ``robot.source: urdf`` with the chain's URDF
  (:meth:`RobotModel.to_urdf`, joint frames as links ``base_link`` … ``tool0``) in
  ``robot_description``; the URDF has no rotor inertia and no static friction level, so
  ``armature`` and ``friction`` are written as parameters next to it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import inertia as _inertia
from ..model import RobotModel
from ..transforms import standard_dh_parts

__all__ = ['model_parameters', 'write_params_file', 'URDF_ROOT', 'URDF_TIP']

#: chain ends of :meth:`RobotModel.to_urdf`
URDF_ROOT = 'base_link'
URDF_TIP = 'tool0'


def _floats(values) -> list:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def _dh_rows(model: RobotModel, description: dict) -> dict:
    """Each joint's DH row with the model's inertial values (in the DH link frame {i})."""
    rows = {}
    convention = description['convention']
    for joint, link in zip(model.joints, description['links']):
        com, tensor = np.asarray(joint.com), np.asarray(joint.inertia)
        if convention == 'standard':  # joint frame {i} -> DH link frame {i}: inverse of the load
            r, p = standard_dh_parts(link['a'], link['alpha'], link['d'], link['theta'])
            com, tensor = r.T @ (com - p), r.T @ tensor @ r
        rows[joint.name] = {
            'type': joint.type,
            **{k: float(link[k]) for k in ('a', 'alpha', 'd', 'theta')},
            'mass': float(joint.mass),
            'com': _floats(com),
            'inertia': _floats(_inertia.entries(tensor)),
            'effort_limit': float(joint.effort_limit),
        }
    return rows


def _dh_description(model: RobotModel, prior: RobotModel | None):
    """The DH description that places ``model``'s joints: its own, or ``prior``'s when the
    placements are the same (an identified model shares its prior's kinematics)."""
    for candidate in (model, prior):
        d = getattr(candidate, 'description', None)
        if isinstance(d, dict) and d.get('convention') in ('modified', 'standard'):
            if candidate is model or _same_placements(model, candidate):
                return d
    return None


def _same_placements(a: RobotModel, b: RobotModel) -> bool:
    pairs = [(j.rotation, k.rotation) for j, k in zip(a.joints, b.joints)]
    pairs += [(j.translation, k.translation) for j, k in zip(a.joints, b.joints)]
    pairs += [(a.tool_rotation, b.tool_rotation), (a.tool_translation, b.tool_translation)]
    return (
        a.joint_names == b.joint_names
        and a.joint_types == b.joint_types
        and all(np.array_equal(x, y) for x, y in pairs)
    )


def _robot_section(model: RobotModel, description) -> dict:
    if description is not None:
        convention = description['convention']
        return {
            'name': model.name,
            'convention': convention,
            'joints': list(model.joint_names),
            'gravity': _floats(model.gravity),
            'tool': {k: _floats(v) for k, v in description['tool'].items()},
            **_dh_rows(model, description),
        }
    return {
        'source': 'urdf',
        'root_link': URDF_ROOT,
        'tip_link': URDF_TIP,
        'gravity': _floats(model.gravity),
    }


def model_parameters(model: RobotModel, prior: RobotModel | None = None) -> dict:
    """The ``ros__parameters`` dict of ``model`` (see the module docstring).

    ``prior``: a model with the same joint placements whose DH description to use when
    ``model`` has none (identified models keep their prior's kinematics, not its rows).
    """
    f = model.friction
    params = {'robot': _robot_section(model, _dh_description(model, prior))}
    if params['robot'].get('source') == 'urdf':
        params['robot_description'] = model.to_urdf()
    params['friction'] = {
        'viscous': _floats(f.viscous),
        'coulomb': _floats(f.coulomb),
        'static': _floats(f.static),
        'velocity_threshold': float(f.velocity_threshold),
        'breakaway_lookahead': float(f.breakaway_lookahead),
    }
    params['armature'] = _floats(model.armature)
    if model.payload.mass or np.any(model.payload.inertia):
        params['payload'] = {
            'mass': float(model.payload.mass),
            'com': _floats(model.payload.com),
            'inertia': _floats(_inertia.entries(model.payload.inertia)),
        }
    if np.any(model.contact.force) or np.any(model.contact.torque):
        params['contact'] = {
            'force': _floats(model.contact.force),
            'torque': _floats(model.contact.torque),
        }
    return params


def write_params_file(path, model: RobotModel, *, prior=None, header: str = '') -> None:
    """Write ``model`` as a params file (``/**: ros__parameters: ...``); ``header``: a comment,
    ``prior``: see :func:`model_parameters`."""
    import yaml

    comment = ''.join(f'# {line}\n' for line in header.splitlines())
    params = model_parameters(model, prior)
    text = yaml.safe_dump({'/**': {'ros__parameters': params}}, sort_keys=False)
    Path(path).write_text(comment + text)
