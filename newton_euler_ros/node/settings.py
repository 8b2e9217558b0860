"""The node's settings: one table, everything else generated from it.

:data:`SETTINGS` lists every node setting once (ROS parameter name, default, type, whether a
running node accepts a change, a one-line description with units, range or choices). From it
come the :class:`Settings` dataclass, :data:`SETTINGS_DEFAULTS`, :data:`WRITABLE_SETTINGS`,
:data:`READONLY_SETTINGS`, the validation in :func:`settings_from_parameters` and, in
:mod:`newton_euler_ros.node.ros`, the ROS ``ParameterDescriptor`` of each parameter. The
README's and ``doc/parameters.md``'s tables are tested against it.

The robot model's own parameters (``robot.*``, ``friction.*``, ``payload.*``, ``contact.*``)
are the schema of :mod:`newton_euler_ros.parameters`; the ``robot.*`` keys listed here are the
ones the node itself reads (source and chain ends of a URDF robot).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math
from typing import Any, Mapping

from ..model import ModelError

__all__ = [
    'Setting',
    'SETTINGS',
    'Settings',
    'SETTINGS_DEFAULTS',
    'WRITABLE_SETTINGS',
    'READONLY_SETTINGS',
    'ROS_PARAMETERS',
    'WRITABLE_SECTIONS',
    'WRITABLE_VALUES',
    'settings_from_parameters',
]


@dataclass(frozen=True)
class Setting:
    """One node setting (a row of :data:`SETTINGS`)."""

    name: str  #: ROS parameter name
    default: Any
    kind: type  #: bool, int, float, str or tuple (of finite numbers)
    writable: bool  #: accepted by a running node (SetParameters)
    description: str  #: one line, units in brackets
    minimum: float | None = None  #: numeric range, inclusive unless exclusive_minimum
    maximum: float | None = None
    exclusive_minimum: bool = False
    choices: tuple = ()  #: allowed strings (empty: any)

    @property
    def field(self) -> str:
        """Attribute name in :class:`Settings` (``robot.root_link`` -> ``root_link``)."""
        return self.name.rsplit('.', 1)[-1]

    def check(self, value) -> Any:
        """``value`` converted to the setting's type; :class:`ModelError` naming it otherwise."""
        kind = self.kind
        if kind is bool:
            if isinstance(value, bool):
                return value
            raise ModelError(self.name, f'expected true or false, got {value!r}')
        if kind is str:
            if not isinstance(value, str):
                raise ModelError(self.name, f'expected a string, got {value!r}')
            if self.choices and value not in self.choices:
                raise ModelError(self.name, f"expected {' or '.join(self.choices)}, got {value!r}")
            return value
        if kind is tuple:
            return _number_tuple(self, value)
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int) or not self._in_range(value):
                raise ModelError(
                    self.name, f'expected an integer {self._range_text()}, got {value!r}'
                )
            return value
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(float(value))
            or not self._in_range(float(value))
        ):
            raise ModelError(
                self.name, f'expected a finite number {self._range_text()}, got {value!r}'
            )
        return float(value)

    def _in_range(self, v) -> bool:
        lo, hi = self.minimum, self.maximum
        if lo is not None and (v <= lo if self.exclusive_minimum else v < lo):
            return False
        return hi is None or v <= hi

    def _range_text(self) -> str:
        parts = []
        if self.minimum is not None:
            parts.append(f"{'>' if self.exclusive_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f'<= {self.maximum:g}')
        return ' and '.join(parts)


def _number_tuple(setting: Setting, value) -> tuple:
    """``value`` (a list of finite numbers, each within the setting's range) as a tuple."""
    if isinstance(value, (str, bytes, bool)) or not hasattr(value, '__iter__'):
        raise ModelError(setting.name, f'expected a list of numbers, got {value!r}')
    items = list(value)
    for v in items:
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(float(v))
            or not setting._in_range(float(v))
        ):
            raise ModelError(
                setting.name,
                f'expected finite numbers {setting._range_text()}, got {_short(items)}',
            )
    return tuple(float(v) for v in items)


def _short(items: list) -> str:
    text = repr(items)
    return text if len(text) <= 80 else text[:77] + '...'


#: every node setting, in the order of the README table
SETTINGS: tuple[Setting, ...] = (
    Setting(
        'state_timeout',
        0.5,
        float,
        True,
        '[s] a joint not updated for longer is stale (no torques); desired accelerations, '
        'reference and contact wrench expire after it too',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Setting(
        'stamp_future_tolerance',
        1.0,
        float,
        True,
        '[s] a joint_states or contact_wrench header stamp further ahead of the node clock '
        '(ROS time; sim time with use_sim_time) is rejected (stamp_future)',
        minimum=0.0,
    ),
    Setting(
        'output_limit',
        0.0,
        float,
        True,
        '[N·m | N] torques above it are not published (output.implausible); 0: 1000 x the '
        'largest effort limit, or 1e6 when no limit is known',
        minimum=0.0,
    ),
    Setting('publish_feedforward', True, bool, True, 'publish ~/feedforward'),
    Setting('publish_effort_command', True, bool, True, 'publish ~/effort_command'),
    Setting('publish_gravity_compensation', True, bool, True, 'publish ~/gravity_compensation'),
    Setting('publish_mass_matrix', True, bool, True, 'publish ~/mass_matrix'),
    Setting(
        'mass_matrix_decimation',
        1,
        int,
        True,
        'publish M(q) (and refresh its diagnostics) every k-th joint_states message',
        minimum=1,
    ),
    Setting(
        'diagnostics_period',
        1.0,
        float,
        False,
        '[s] period of /diagnostics',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Setting(
        'joint_states_qos',
        'sensor_data',
        str,
        False,
        'QoS of joint_states: sensor_data (best effort, depth 5) or reliable (depth 10)',
        choices=('sensor_data', 'reliable'),
    ),
    Setting(
        'contact_frame',
        '',
        str,
        True,
        "frame_id accepted on ~/contact_wrench besides ''; empty: robot.tip_link (URDF) "
        'or tool',
    ),
    Setting(
        'robot_description',
        '',
        str,
        True,
        'URDF text (robot.source: urdf); used instead of the robot_description topic',
    ),
    Setting(
        'robot.source',
        'parameters',
        str,
        False,
        'where the robot comes from: parameters (DH schema) or urdf',
        choices=('parameters', 'urdf'),
    ),
    Setting(
        'external_torque.enabled',
        True,
        bool,
        True,
        'run the momentum observer on joint_states that carry effort (~/external_torque, '
        '~/external_wrench, ~/collision)',
    ),
    Setting(
        'external_torque.gain',
        50.0,
        float,
        True,
        '[1/s] observer bandwidth K: r follows the external torque with time constant 1/K',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Setting(
        'external_torque.threshold',
        (),
        tuple,
        True,
        '[N·m | N] per joint (model order): ~/collision is true above it, false again below '
        'half of it; empty: 10 % of the effort limit, 2.0 where unknown',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Setting(
        'external_torque.damping',
        0.005,
        float,
        True,
        '[m] damping λ of the least-squares inverse in ~/external_wrench '
        '(bias about λ²/σ_min(J)²)',
        minimum=0.0,
    ),
    Setting(
        'payload_estimation.window',
        5.0,
        float,
        True,
        '[s] joint states with effort kept for ~/estimate_payload',
        minimum=0.0,
        exclusive_minimum=True,
    ),
    Setting('robot.root_link', '', str, False, 'URDF source: first link of the chain'),
    Setting('robot.tip_link', '', str, False, 'URDF source: last link of the chain (tool frame)'),
)
_BY_NAME = {s.name: s for s in SETTINGS}

#: defaults of the settings the node declares itself (``robot.*`` comes with the robot)
SETTINGS_DEFAULTS: dict[str, Any] = {
    s.name: s.default for s in SETTINGS if not s.name.startswith('robot.')
}
#: node settings a running node accepts through SetParameters
WRITABLE_SETTINGS = frozenset(s.name for s in SETTINGS if s.writable)
#: node settings fixed at start (they shape subscriptions and timers)
READONLY_SETTINGS = frozenset(
    s.name for s in SETTINGS if not s.writable and not s.name.startswith('robot.')
)
#: parameters rclpy itself declares
ROS_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})
#: model sections a running node accepts changes of
WRITABLE_SECTIONS = ('friction', 'payload', 'contact', 'armature')
#: the writable model parameters that are one value (a list per joint), not a section
WRITABLE_VALUES = ('armature',)
_LOCKED_PREFIX = 'robot.locked_joints.'


def _effective_contact_frame(self) -> str:
    if self.contact_frame:
        return self.contact_frame
    return self.tip_link if (self.source == 'urdf' and self.tip_link) else 'tool'


#: the validated settings of one node (immutable; a parameter set builds a new one)
Settings = dataclasses.make_dataclass(
    'Settings',
    [(s.field, s.kind, dataclasses.field(default=s.default)) for s in SETTINGS]
    + [('locked_joints', Mapping[str, float], dataclasses.field(default_factory=dict))],
    frozen=True,
    namespace={
        'effective_contact_frame': property(_effective_contact_frame),
        '__module__': __name__,
        '__doc__': 'Validated node settings, one field per row of SETTINGS '
        '(+ locked_joints: URDF joint name -> position [rad or m]).',
    },
)


def _locked_joints(flat: Mapping[str, Any]) -> dict[str, float]:
    locked = {}
    for key, value in flat.items():
        if key.startswith(_LOCKED_PREFIX):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(float(value))
            ):
                raise ModelError(key, f'expected a finite joint position, got {value!r}')
            locked[key[len(_LOCKED_PREFIX) :]] = float(value)
    return locked


def settings_from_parameters(flat: Mapping[str, Any]) -> Settings:
    """Node settings from flat (dotted) parameters; raises :class:`ModelError` naming the key."""
    values = {s.field: s.check(flat.get(s.name, s.default)) for s in SETTINGS}
    return Settings(**values, locked_joints=_locked_joints(flat))


def setting(name: str) -> Setting | None:
    """The table row of ``name`` (``None``: not a node setting)."""
    return _BY_NAME.get(name)
