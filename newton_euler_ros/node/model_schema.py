"""
The robot model's parameters as rows: what ``robot.*``, ``friction.*``, ... mean.

The rows cover ``robot.*``, ``friction.*``, ``payload.*``, ``contact.*`` and ``armature``.

:data:`MODEL_PARAMETERS` describes the schema of :mod:`newton_euler_ros.parameters` row by
row (units, ranges, read-only structure); the defaults are the model's own
(:data:`~newton_euler_ros.model.DEFAULT_GRAVITY`, ...), stated once there. ``<joint>`` in a
row's name stands for any joint of the model; :func:`model_parameter_spec` and
:func:`known_model_parameter` resolve a concrete name to its row.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from .setting_type import Setting
from ..model import DEFAULT_GRAVITY
from ..model import DEFAULT_ROBOT_NAME
from ..model import DEFAULT_VELOCITY_THRESHOLD
from ..model import DH_CONVENTIONS
from ..model import JOINT_TYPES
from ..model import ModelError
from ..model import REVOLUTE

__all__ = [
    'MODEL_PARAMETERS',
    'MODEL_DEFAULTS',
    'WRITABLE_SECTIONS',
    'WRITABLE_VALUES',
    'model_parameter_spec',
    'known_model_parameter',
    'model_parameter_names',
    'locked_joints',
    'GRAVITY_LIMIT',
    'GRAVITY_PARAMETERS',
    'check_gravity_magnitude',
]

_ANGLE = 2.0 * math.pi
#: [m/s^2] the largest gravity magnitude a gravity parameter accepts: 10 g, ten times the
#: Earth's and far above any mounting or base acceleration an arm sees; a larger value is a
#: unit error (mm/s^2, a sign of 1e3 ...) and would give implausible torques
GRAVITY_LIMIT = 100.0
#: the parameters that hold a gravity vector (checked for :data:`GRAVITY_LIMIT` as a whole)
GRAVITY_PARAMETERS = ('robot.gravity', 'robot.internal_gravity')
#: the model schema (:mod:`newton_euler_ros.parameters`) as parameter rows; ``<joint>`` stands
#: for every name of ``robot.joints`` (DH source) or of the URDF chain (locked joints)
MODEL_PARAMETERS: tuple[Setting, ...] = (
    Setting('robot.name', DEFAULT_ROBOT_NAME, str, False, 'robot name (logs, diagnostics)'),
    Setting(
        'robot.convention',
        DH_CONVENTIONS[0],
        str,
        False,
        'DH convention: modified (Craig) or standard',
        choices=DH_CONVENTIONS,
    ),
    Setting('robot.joints', (), str, False, 'joint names base to tip (the model order)', length=0),
    Setting(
        'robot.gravity',
        DEFAULT_GRAVITY,
        float,
        True,
        '[m/s^2] gravity in the base (root) frame, magnitude <= 100 (10 g: far above any mount; '
        'a larger value is a unit error); writable at runtime (a tilted or moving mount)',
        minimum=-GRAVITY_LIMIT,
        maximum=GRAVITY_LIMIT,
        length=3,
    ),
    Setting(
        'robot.tool.xyz',
        (0.0, 0.0, 0.0),
        float,
        False,
        '[m] tool frame origin in the last DH frame',
        minimum=-1e3,
        maximum=1e3,
        length=3,
    ),
    Setting(
        'robot.tool.rpy',
        (0.0, 0.0, 0.0),
        float,
        False,
        '[rad] tool frame orientation (roll, pitch, yaw) in the last DH frame',
        minimum=-_ANGLE,
        maximum=_ANGLE,
        length=3,
    ),
    Setting(
        'robot.<joint>.type',
        REVOLUTE,
        str,
        False,
        'revolute or prismatic',
        choices=JOINT_TYPES,
    ),
    Setting('robot.<joint>.a', 0.0, float, False, '[m] DH link length', minimum=-1e3, maximum=1e3),
    Setting(
        'robot.<joint>.alpha',
        0.0,
        float,
        False,
        '[rad] DH link twist',
        minimum=-_ANGLE,
        maximum=_ANGLE,
    ),
    Setting('robot.<joint>.d', 0.0, float, False, '[m] DH link offset', minimum=-1e3, maximum=1e3),
    Setting(
        'robot.<joint>.theta',
        0.0,
        float,
        False,
        '[rad] DH joint angle offset',
        minimum=-_ANGLE,
        maximum=_ANGLE,
    ),
    Setting(
        'robot.<joint>.mass',
        0.0,
        float,
        False,
        '[kg] link mass (10 t: far above any arm link)',
        minimum=0.0,
        maximum=1e4,
    ),
    Setting(
        'robot.<joint>.com',
        (0.0, 0.0, 0.0),
        float,
        False,
        '[m] centre of mass in the DH link frame',
        minimum=-1e3,
        maximum=1e3,
        length=3,
    ),
    Setting(
        'robot.<joint>.inertia',
        (0.0,) * 6,
        float,
        False,
        '[kg m^2] ixx, iyy, izz, ixy, ixz, iyz about the centre of mass (link frame axes)',
        minimum=-1e4,
        maximum=1e4,
        length=6,
    ),
    Setting(
        'robot.<joint>.effort_limit',
        0.0,
        float,
        False,
        '[N m or N] effort limit for diagnostics (0: unknown)',
        minimum=0.0,
        maximum=1e7,
    ),
    Setting(
        'robot.locked_joints.<joint>',
        0.0,
        float,
        False,
        '[rad or m] URDF source: position of a locked off-chain joint',
        minimum=-1e3,
        maximum=1e3,
    ),
    Setting(
        'friction.viscous',
        (),
        float,
        True,
        '[N m s/rad or N s/m] viscous coefficient per joint',
        minimum=0.0,
        maximum=1e6,
        length=0,
    ),
    Setting(
        'friction.coulomb',
        (),
        float,
        True,
        '[N m or N] Coulomb level per joint',
        minimum=0.0,
        maximum=1e6,
        length=0,
    ),
    Setting(
        'friction.static',
        (),
        float,
        True,
        '[N m or N] static (breakaway) level per joint; default: the Coulomb level',
        minimum=0.0,
        maximum=1e6,
        length=0,
    ),
    Setting(
        'friction.velocity_threshold',
        DEFAULT_VELOCITY_THRESHOLD,
        float,
        True,
        '[rad/s or m/s] half-width of the band where the Coulomb term ramps through zero',
        minimum=1e-9,
        maximum=1e3,
    ),
    Setting(
        'friction.breakaway_lookahead',
        0.0,
        float,
        True,
        '[s] the ramp is evaluated at qd + lookahead * qdd',
        minimum=0.0,
        maximum=10.0,
    ),
    Setting(
        'payload.mass',
        0.0,
        float,
        True,
        '[kg] payload mass (10 t: above any arm payload)',
        minimum=0.0,
        maximum=1e4,
    ),
    Setting(
        'payload.com',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[m] payload centre of mass in the tool frame',
        minimum=-1e3,
        maximum=1e3,
        length=3,
    ),
    Setting(
        'payload.link',
        '',
        str,
        True,
        'the tip link carrying the payload (robot.tip_links for a tree; tool for the DH '
        'schema); empty: the only tip (a tree with a payload must name one)',
    ),
    Setting(
        'payload.inertia',
        (0.0,) * 6,
        float,
        True,
        '[kg m^2] payload ixx, iyy, izz, ixy, ixz, iyz about its centre of mass',
        minimum=-1e4,
        maximum=1e4,
        length=6,
    ),
    Setting(
        'contact.force',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[N] force the tool exerts on the environment, tool-frame components',
        minimum=-1e6,
        maximum=1e6,
        length=3,
    ),
    Setting(
        'contact.torque',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[N m] moment the tool exerts about the tool-frame origin',
        minimum=-1e6,
        maximum=1e6,
        length=3,
    ),
    Setting(
        'armature',
        (),
        float,
        True,
        '[kg m^2 or kg] reflected rotor inertia per joint: tau_i += a_i qdd_i, M += diag(a)',
        minimum=0.0,
        maximum=1e4,
        length=0,
    ),
)
_MODEL_BY_NAME = {s.name: s for s in MODEL_PARAMETERS}
_JOINT_KEY_PREFIX = 'robot.<joint>.'
_LOCKED_PREFIX = 'robot.locked_joints.'

#: model parameters declared with their default when not given (every robot source)
MODEL_DEFAULTS: dict[str, Any] = {
    s.name: s.default
    for s in MODEL_PARAMETERS
    if s.writable and s.length != 0
}
#: model sections a running node accepts changes of
WRITABLE_SECTIONS = ('friction', 'payload', 'contact', 'armature')
#: the writable model parameters that are one value (a list per joint), not a section
WRITABLE_VALUES = ('armature',)


def model_parameter_spec(name: str) -> Setting | None:
    """
    Return the row describing model parameter ``name`` (``None``: not one).

    ``robot.<x>.<key>`` with a joint key is a joint row whatever ``x`` is.
    """
    row = _MODEL_BY_NAME.get(name)
    if row is not None:
        return row
    if name.startswith(_LOCKED_PREFIX):
        return _MODEL_BY_NAME['robot.locked_joints.<joint>']
    parts = name.split('.')
    if len(parts) == 3 and parts[0] == 'robot' and parts[1] not in ('tool', 'locked_joints'):
        return _MODEL_BY_NAME.get(_JOINT_KEY_PREFIX + parts[2])
    return None


def known_model_parameter(name: str, joint_names=()) -> bool:
    """Tell whether ``name`` is a model parameter, or a joint parameter of ``joint_names``."""
    if name in _MODEL_BY_NAME or name.startswith(_LOCKED_PREFIX):
        return True
    parts = name.split('.')
    return (
        len(parts) == 3
        and parts[0] == 'robot'
        and parts[1] in joint_names
        and (_JOINT_KEY_PREFIX + parts[2]) in _MODEL_BY_NAME
    )


def model_parameter_names(joint_names=()) -> list[str]:
    """Return every model parameter name: the fixed ones, then each joint's."""
    names = [s.name for s in MODEL_PARAMETERS if '<joint>' not in s.name]
    for joint in joint_names:
        names += [
            s.name.replace('<joint>', joint)
            for s in MODEL_PARAMETERS
            if s.name.startswith(_JOINT_KEY_PREFIX)
        ]
    return names


def check_gravity_magnitude(name: str, vector) -> None:
    """
    Refuse a gravity vector longer than :data:`GRAVITY_LIMIT` (each item is range-checked).

    Raises :class:`~newton_euler_ros.model.ModelError` naming ``name`` and the magnitude.
    """
    magnitude = math.sqrt(sum(float(v) * float(v) for v in vector))
    if not magnitude <= GRAVITY_LIMIT:
        raise ModelError(
            name,
            f'gravity magnitude {magnitude:.6g} m/s^2 above {GRAVITY_LIMIT:g} m/s^2 '
            '(10 g: a unit error?)',
        )


def locked_joints(flat: Mapping[str, Any]) -> dict[str, float]:
    """Return ``{joint: position}`` of the ``robot.locked_joints.*`` entries, each checked."""
    spec = _MODEL_BY_NAME['robot.locked_joints.<joint>']
    return {
        key[len(_LOCKED_PREFIX):]: dataclasses.replace(spec, name=key).check(value)
        for key, value in flat.items()
        if key.startswith(_LOCKED_PREFIX)
    }
