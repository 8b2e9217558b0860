"""
A :class:`~newton_euler_ros.model.RobotModel` written as a ROS 2 params file.

The file loads with :meth:`RobotModel.from_yaml` and with the node (``--params-file``): its
single entry is ``/**``, so every node name finds it.

* A DH model (built from the parameter schema, or identified from such a prior) is written
  by :func:`newton_euler_ros.parameters.model_parameters`: its DH rows with the model's
  masses, centres of mass and inertias.
* Any other model (a URDF chain or tree) is written as ``robot.source: urdf`` with its URDF
  (:meth:`RobotModel.to_urdf`, joint frames as links ``base_link`` … ``tool0``, a tree's
  tool links named after its tips, listed in ``robot.tip_links``) in
  ``robot_description``; the URDF has no rotor inertia and no static friction level, so
  ``armature`` and ``friction`` are written as parameters next to it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import inertia as _inertia
from ..model import RobotModel
from ..parameters import model_parameters

__all__ = ['params_of', 'write_params_file', 'URDF_ROOT', 'URDF_TIP']

#: chain ends of :meth:`RobotModel.to_urdf`
URDF_ROOT = 'base_link'
URDF_TIP = 'tool0'


def _floats(values) -> list:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def _is_dh(model: RobotModel) -> bool:
    d = model.description
    return isinstance(d, dict) and d.get('convention') in ('modified', 'standard')


def _urdf_parameters(model: RobotModel) -> dict:
    """``robot.source: urdf`` with the chain's URDF, and what a URDF cannot hold."""
    f = model.friction
    params = {
        'robot': {
            'source': 'urdf',
            'root_link': URDF_ROOT,
            **({'tip_links': list(model.tips)} if model.is_tree else {'tip_link': URDF_TIP}),
            'gravity': _floats(model.gravity),
        },
        'robot_description': model.to_urdf(),
        'friction': {
            'viscous': _floats(f.viscous),
            'coulomb': _floats(f.coulomb),
            'static': _floats(f.static),
            'velocity_threshold': float(f.velocity_threshold),
            'breakaway_lookahead': float(f.breakaway_lookahead),
        },
        'armature': _floats(model.armature),
    }
    loaded = [(tip, f[3]) for tip, f in zip(model.tips, model.tip_frames())
              if f[3].mass or np.any(f[3].inertia)]
    if loaded:  # the schema holds one payload: a tree's first loaded tip's, named
        tip, payload = loaded[0]
        params['payload'] = {
            'mass': float(payload.mass),
            'com': _floats(payload.com),
            'inertia': _floats(_inertia.entries(payload.inertia)),
            **({'link': tip} if model.is_tree else {}),
        }
    if np.any(model.contact.force) or np.any(model.contact.torque):
        params['contact'] = {
            'force': _floats(model.contact.force),
            'torque': _floats(model.contact.torque),
        }
    return params


def params_of(model: RobotModel) -> dict:
    """Return the ``ros__parameters`` dict of ``model`` (see the module docstring)."""
    if _is_dh(model):
        return model_parameters(model)
    return _urdf_parameters(model)


def write_params_file(path, model: RobotModel, *, header: str = '') -> None:
    """Write ``model`` as a params file (``/**: ros__parameters: ...``); ``header``: a comment."""
    import yaml

    comment = ''.join(f'# {line}\n' for line in header.splitlines())
    text = yaml.safe_dump({'/**': {'ros__parameters': params_of(model)}}, sort_keys=False)
    Path(path).write_text(comment + text)
