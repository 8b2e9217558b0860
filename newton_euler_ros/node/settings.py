"""
The node's settings: one table, everything else generated from it.

:data:`SETTINGS` lists every node setting once (ROS parameter name, default, type, whether a
running node accepts a change, a one-line description with units, range or choices). From it
come the :class:`Settings` dataclass, :data:`SETTINGS_DEFAULTS`, :data:`WRITABLE_SETTINGS`,
:data:`READONLY_SETTINGS`, the validation in :func:`settings_from_parameters` and, in
:mod:`newton_euler_ros.node.ros`, the ROS ``ParameterDescriptor`` of each parameter. The
``doc/parameters.md`` is generated from it (and tested to match).

The robot model's own parameters (``robot.*``, ``friction.*``, ``payload.*``, ``contact.*``)
are the schema of :mod:`newton_euler_ros.parameters`, described row by row (units, ranges,
read-only structure) in :data:`MODEL_PARAMETERS`; the ``robot.*`` keys in :data:`SETTINGS`
are the ones the node itself reads (URDF source, chain ends, description file).
:func:`check_parameter` applies a row to a value (numbers take integers or doubles only; a
type error names the type given); :func:`parameters_markdown` is ``doc/parameters.md``.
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
    'MODEL_PARAMETERS',
    'MODEL_DEFAULTS',
    'WRITABLE_VALUES',
    'STARTUP_ONLY',
    'check_runtime_change',
    'numeric_list_from_text',
    'settings_from_parameters',
    'parameter_spec',
    'check_parameter',
    'check_parameters',
    'known_parameter',
    'closest_parameter',
    'type_of',
    'parameters_markdown',
]


@dataclass(frozen=True)
class Setting:
    """One parameter (a row of :data:`SETTINGS` or :data:`MODEL_PARAMETERS`)."""

    name: str  #: ROS parameter name (``<joint>``: any model joint in MODEL_PARAMETERS)
    default: Any
    kind: type  #: bool, int, float or str (of the items, for an array)
    writable: bool  #: accepted by a running node (SetParameters)
    description: str  #: one line, units in brackets
    minimum: float | None = None  #: numeric range (inclusive), of every item of an array
    maximum: float | None = None
    choices: tuple = ()  #: allowed strings (empty: any)
    length: int | None = None  #: None: a scalar; 0: an array of any length; n: exactly n items

    @property
    def field(self) -> str:
        """Attribute name in :class:`Settings` (``robot.root_link`` -> ``root_link``)."""
        return self.name.rsplit('.', 1)[-1]

    @property
    def type_name(self) -> str:
        """ROS type as the docs show it: ``double``, ``double[3]``, ``string[]``, ..."""
        base = _TYPE_NAMES[self.kind]
        if self.length is None:
            return base
        return f"{base}[{self.length or ''}]"

    def check(self, value) -> Any:
        """
        Convert ``value`` to the setting's type (a tuple for an array).

        Raises :class:`ModelError` naming the parameter and the type or value given.
        """
        if self.length is None:
            return self._item(value)
        if isinstance(value, (str, bytes, bool, int, float)) or not hasattr(value, '__len__'):
            hint = _MIXED_LIST_HINT if isinstance(value, str) and self.kind is float else ''
            raise ModelError(
                self.name, f'expected {self._expected()}, got {_given(value)}{hint}'
            )
        items = list(value)
        if self.length and len(items) != self.length:
            raise ModelError(
                self.name, f'expected {self._expected()}, got {len(items)} values'
            )
        if not all(_kind_ok(self.kind, v) for v in items):
            raise ModelError(self.name, f'expected {self._expected()}, got {_given(value)}')
        return tuple(self._item(v, f'[{i}]') for i, v in enumerate(items))

    def _expected(self) -> str:
        what = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string'}
        if self.length is None:
            return f'{what[self.kind]} {self._range_text()}'.rstrip()
        count = f'{self.length} ' if self.length else ''
        items = {float: 'numbers', int: 'integers', str: 'strings', bool: 'booleans'}[self.kind]
        return f'an array of {count}{items} {self._range_text()}'.rstrip()

    def _item(self, value, where: str = '') -> Any:
        if not _kind_ok(self.kind, value):
            raise ModelError(self.name, f'expected {self._expected()}, got {_given(value)}')
        if self.kind is str:
            if self.choices and value not in self.choices:
                raise ModelError(
                    self.name, f"expected {' or '.join(self.choices)}, got {_preview(value)}"
                )
            return value
        if self.kind is bool:
            return value
        number = float(value)
        if not math.isfinite(number) or not self._in_range(number):
            raise ModelError(
                self.name,
                f'expected {self._expected()}, got {_preview(value)}'
                + (f' at {where}' if where else ''),
            )
        return value if self.kind is int else number

    def _in_range(self, v) -> bool:
        lo, hi = self.minimum, self.maximum
        return (lo is None or v >= lo) and (hi is None or v <= hi)

    def _range_text(self) -> str:
        parts = []
        if self.minimum is not None:
            parts.append(f'>= {self.minimum:g}')
        if self.maximum is not None:
            parts.append(f'<= {self.maximum:g}')
        return ' and '.join(parts)


_TYPE_NAMES = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}


def _kind_ok(kind: type, value) -> bool:
    """Integer or double for numbers (never bool, bytes or str), exact types otherwise."""
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


#: said when a string arrives for a numeric array (and is not a list of numbers)
_MIXED_LIST_HINT = (
    '; write every number as a double, e.g. [0.0, 0.0, 0.1] (ros2 param set makes a list '
    'that mixes integers and doubles a string)'
)
#: characters of a string read as a numeric list at most (a per-joint list is far shorter)
_NUMERIC_TEXT_CHARS = 100_000


def numeric_list_from_text(text) -> tuple[float, ...] | None:
    """
    Read ``'[0, 0, 0.1]'`` as ``(0.0, 0.0, 0.1)``; ``None`` unless it is a list of numbers.

    What ``ros2 param set`` sends for a list mixing integers and doubles. JSON, so the cost
    is linear; longer than 100,000 characters: ``None``. Range and length are checked later.
    """
    import json

    if not isinstance(text, str) or len(text) > _NUMERIC_TEXT_CHARS:
        return None
    if not text.strip().startswith('['):
        return None
    try:
        items = json.loads(text)
    except ValueError:
        return None
    if not isinstance(items, list) or not all(_kind_ok(float, v) for v in items):
        return None
    return tuple(float(v) for v in items)


def type_of(value) -> str:
    """Name the ROS parameter type of a value: ``double``, ``string``, ``byte array``, ..."""
    for kind, name in ((bool, 'bool'), (bytes, 'byte'), (str, 'string')):
        if isinstance(value, kind):
            return name
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    try:
        items = list(value)
    except TypeError:
        return type(value).__name__
    if not items:
        return 'empty array'
    first = type_of(items[0])
    same = all(type_of(v) == first for v in items)
    return f'{first} array' if same else 'mixed array'


def _preview(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def _given(value) -> str:
    """Describe what was given, for a type error: ``a string ('[0, 0, 0.1]')``, ..."""
    kind = type_of(value)
    article = 'an' if kind[0] in 'aeiou' else 'a'
    if kind in ('string', 'integer', 'double', 'bool'):
        return f'{article} {kind} ({_preview(value)})'
    return f'{article} {kind}'


#: every node setting, in the order of doc/parameters.md
SETTINGS: tuple[Setting, ...] = (
    Setting(
        'state_timeout',
        0.5,
        float,
        True,
        '[s] a joint not updated for longer is stale (no torques); desired accelerations, '
        'reference and contact wrench expire after it too',
        # 1 ms: one period of a 1 kHz loop; shorter would call every state stale
        minimum=1e-3,
        maximum=3600.0,
    ),
    Setting(
        'stale_command',
        'zero',
        str,
        True,
        'when the state goes stale: zero (publish one all-zero ~/effort_command, then '
        'nothing) or hold (publish nothing: the controller keeps its last command)',
        choices=('zero', 'hold'),
    ),
    Setting(
        'command_joints',
        (),
        str,
        False,
        "order and subset of ~/effort_command (the controller's joints: list); "
        'empty: model order',
        length=0,
    ),
    Setting(
        'stamp_future_tolerance',
        1.0,
        float,
        True,
        '[s] a joint_states or contact_wrench header stamp further ahead of the node clock '
        '(ROS time; sim time with use_sim_time) is rejected (stamp_future)',
        minimum=0.0,
        maximum=3600.0,
    ),
    Setting(
        'output_limit',
        0.0,
        float,
        True,
        '[N·m | N] torques above it are not published (output.implausible); 0: 1000 x the '
        'largest effort limit, or 1e6 when no limit is known',
        minimum=0.0,
        maximum=1e12,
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
        maximum=1_000_000,
    ),
    Setting(
        'diagnostics_period',
        1.0,
        float,
        False,
        '[s] period of /diagnostics (and of the console warnings about the input)',
        minimum=0.01,
        maximum=3600.0,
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
        'robot_description_timeout',
        10.0,
        float,
        False,
        '[s] lifecycle configure with the robot_description topic waits this long for a '
        'valid description, then fails',
        minimum=0.0,
        maximum=3600.0,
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
        # 0.01 1/s: a time constant of 100 s; 1e5 1/s: far above any joint-state rate
        minimum=0.01,
        maximum=1e5,
    ),
    Setting(
        'external_torque.threshold',
        (),
        float,
        True,
        '[N·m | N] per joint (model order): ~/collision is true above it, false again below '
        'half of it; empty: 10 % of the effort limit, 2.0 where unknown',
        minimum=1e-6,
        maximum=1e7,
        length=0,
    ),
    Setting(
        'external_torque.damping',
        0.005,
        float,
        True,
        '[m] damping λ of the least-squares inverse in ~/external_wrench '
        '(bias about λ²/σ_min(J)²)',
        minimum=0.0,
        maximum=10.0,
    ),
    Setting(
        'payload_estimation.window',
        5.0,
        float,
        True,
        '[s] joint states with effort kept for ~/estimate_payload',
        minimum=0.1,
        maximum=600.0,
    ),
    Setting(
        'trajectory.max_points',
        100000,
        int,
        True,
        'points a ~/trajectory_in message may have (more: rejected, trajectory.too_many_points)',
        # 10^5 Panda points: 26 MB on ~/trajectory_out and about 2 s of annotation; 10^7 is
        # the most a 2 GB message could hold at 7 joints
        minimum=1,
        maximum=10_000_000,
    ),
    Setting('robot.root_link', '', str, False, 'URDF source: first link of the chain'),
    Setting('robot.tip_link', '', str, False, 'URDF source: last link of the chain (tool frame)'),
    Setting(
        'robot.description_file',
        '',
        str,
        False,
        'URDF source: a .urdf or .xacro file read at startup, instead of the '
        'robot_description parameter or topic; command line or params file only (a xacro '
        'file is code): read-only on both nodes',
    ),
    Setting(
        'robot.xacro_args',
        (),
        str,
        False,
        'xacro arguments of robot.description_file, each name:=value (the value a literal '
        'string); command line or params file only',
        length=0,
    ),
)
_BY_NAME = {s.name: s for s in SETTINGS}

_ANGLE = 2.0 * math.pi
#: the model schema (:mod:`newton_euler_ros.parameters`) as parameter rows; ``<joint>`` stands
#: for every name of ``robot.joints`` (DH source) or of the URDF chain (locked joints)
MODEL_PARAMETERS: tuple[Setting, ...] = (
    Setting('robot.name', 'robot', str, False, 'robot name (logs, diagnostics)'),
    Setting(
        'robot.convention',
        'modified',
        str,
        False,
        'DH convention: modified (Craig) or standard',
        choices=('modified', 'standard'),
    ),
    Setting('robot.joints', (), str, False, 'joint names base to tip (the model order)', length=0),
    Setting(
        'robot.gravity',
        (0.0, 0.0, -9.81),
        float,
        False,
        '[m/s^2] gravity in the base (root) frame',
        minimum=-1e3,
        maximum=1e3,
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
        'revolute',
        str,
        False,
        'revolute or prismatic',
        choices=('revolute', 'prismatic'),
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
        1e-3,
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

#: defaults of the node settings declared at startup (``robot.*`` included)
SETTINGS_DEFAULTS: dict[str, Any] = {s.name: s.default for s in SETTINGS}
#: model parameters declared with their default when not given (every robot source)
MODEL_DEFAULTS: dict[str, Any] = {
    s.name: s.default
    for s in MODEL_PARAMETERS
    if s.writable and s.length != 0
}
#: node settings a running node accepts through SetParameters
WRITABLE_SETTINGS = frozenset(s.name for s in SETTINGS if s.writable)
#: node settings fixed at start (they shape subscriptions and timers)
READONLY_SETTINGS = frozenset(
    s.name for s in SETTINGS if not s.writable and not s.name.startswith('robot.')
)
#: parameters only the operator sets, on the command line or in a params file: read-only on
#: both nodes from startup (the lifecycle node too), because a ``.xacro`` description file is
#: code (xacro's ``${...}`` is Python, not a sandbox) and without SROS2 every DDS peer may call
#: ``set_parameters``
STARTUP_ONLY = frozenset({'robot.description_file', 'robot.xacro_args'})
#: parameters rclpy itself declares
ROS_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})
#: model sections a running node accepts changes of
WRITABLE_SECTIONS = ('friction', 'payload', 'contact', 'armature')
#: the writable model parameters that are one value (a list per joint), not a section
WRITABLE_VALUES = ('armature',)
_LOCKED_PREFIX = 'robot.locked_joints.'


def parameter_spec(name: str) -> Setting | None:
    """
    Return the row describing parameter ``name`` (a setting or a model parameter).

    ``None``: unknown.

    ``robot.<x>.<key>`` with a joint key is a joint row whatever ``x`` is.
    """
    row = _BY_NAME.get(name) or _MODEL_BY_NAME.get(name)
    if row is not None:
        return row
    if name.startswith(_LOCKED_PREFIX):
        return _MODEL_BY_NAME['robot.locked_joints.<joint>']
    parts = name.split('.')
    if len(parts) == 3 and parts[0] == 'robot' and parts[1] not in ('tool', 'locked_joints'):
        return _MODEL_BY_NAME.get(_JOINT_KEY_PREFIX + parts[2])
    return None


def check_runtime_change(name: str) -> None:
    """
    Refuse a runtime change (``set_parameters``) of a :data:`STARTUP_ONLY` parameter.

    Raises :class:`ModelError` naming ``name`` and why; anything else passes (the other
    checks judge it).
    """
    if name in STARTUP_ONLY:
        raise ModelError(
            name,
            'set only at startup (command line or params file): a description file may be '
            'xacro, which is code; a running node (lifecycle: in any state) never reads a '
            'file a peer named. Give the URDF text in robot_description instead',
        )


def check_parameter(name: str, value) -> Any:
    """
    Check ``value`` against the row of ``name`` (type, length, range, choices).

    Returns the converted value, or raises :class:`ModelError` naming ``name``; unknown names
    pass unchanged.
    """
    spec = parameter_spec(name)
    return value if spec is None else dataclasses.replace(spec, name=name).check(value)


def check_parameters(flat: Mapping[str, Any]) -> None:
    """:func:`check_parameter` of every entry (raises the first :class:`ModelError`)."""
    for name, value in flat.items():
        if value is not None:
            check_parameter(name, value)


def known_parameter(name: str, joint_names=()) -> bool:
    """Tell whether ``name`` is a setting, a model parameter or a joint parameter."""
    if name in ROS_PARAMETERS or name in _BY_NAME or name in _MODEL_BY_NAME:
        return True
    parts = name.split('.')
    if name.startswith(_LOCKED_PREFIX):
        return True
    return (
        len(parts) == 3
        and parts[0] == 'robot'
        and parts[1] in joint_names
        and (_JOINT_KEY_PREFIX + parts[2]) in _MODEL_BY_NAME
    )


def closest_parameter(name: str, joint_names=()) -> str | None:
    """Return the valid parameter name closest to ``name`` (difflib), ``None`` if none is."""
    import difflib

    candidates = [s.name for s in SETTINGS] + [
        s.name for s in MODEL_PARAMETERS if '<joint>' not in s.name
    ]
    for joint in joint_names:
        candidates += [
            s.name.replace('<joint>', joint)
            for s in MODEL_PARAMETERS
            if s.name.startswith(_JOINT_KEY_PREFIX)
        ]
    match = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return match[0] if match else None


def _effective_contact_frame(self) -> str:
    if self.contact_frame:
        return self.contact_frame
    return self.tip_link if (self.source == 'urdf' and self.tip_link) else 'tool'


#: the validated settings of one node (immutable; a parameter set builds a new one)
Settings = dataclasses.make_dataclass(
    'Settings',
    [
        (s.field, tuple if s.length is not None else s.kind, dataclasses.field(default=s.default))
        for s in SETTINGS
    ]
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
    spec = _MODEL_BY_NAME['robot.locked_joints.<joint>']
    return {
        key[len(_LOCKED_PREFIX):]: dataclasses.replace(spec, name=key).check(value)
        for key, value in flat.items()
        if key.startswith(_LOCKED_PREFIX)
    }


def settings_from_parameters(flat: Mapping[str, Any]) -> Settings:
    """Node settings from flat (dotted) parameters; raises :class:`ModelError` naming the key."""
    values = {s.field: s.check(flat.get(s.name, s.default)) for s in SETTINGS}
    return Settings(**values, locked_joints=_locked_joints(flat))


def setting(name: str) -> Setting | None:
    """Return the table row of ``name`` (``None``: not a node setting)."""
    return _BY_NAME.get(name)


# ---------------------------------------------------------------------------- doc/parameters.md
def _cell(value) -> str:
    if isinstance(value, tuple):
        return f"`[{', '.join(_cell(v).strip('`') for v in value)}]`"
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    if isinstance(value, str):
        return f"`'{value}'`" if value else "`''`"
    return f'`{value:g}`' if isinstance(value, float) else f'`{value}`'


def _range_cell(s: Setting) -> str:
    if s.choices:
        return ' \\| '.join(f'`{c}`' for c in s.choices)
    if s.minimum is None and s.maximum is None:
        return ''
    lo = '' if s.minimum is None else f'{s.minimum:g}'
    hi = '' if s.maximum is None else f'{s.maximum:g}'
    return f'[{lo}, {hi}]' + (' each' if s.length is not None else '')


def _table(rows) -> list[str]:
    lines = [
        '| parameter | type | default | runtime | range | description |',
        '|---|---|---|---|---|---|',
    ]
    for s in rows:
        runtime = 'writable' if s.writable else 'read-only'
        default = '(per joint)' if s.length == 0 and s.kind is float else _cell(s.default)
        lines.append(
            f'| `{s.name}` | {s.type_name} | {default} | {runtime} | {_range_cell(s)} '
            f"| {s.description.replace('|', '/')} |"
        )
    return lines


def parameters_markdown() -> str:
    """``doc/parameters.md``: both tables (``scripts/gen_parameters_doc.py`` writes it)."""
    lines = [
        '# Parameters of the inverse-dynamics node',
        '',
        '<!-- generated by `python scripts/gen_parameters_doc.py` '
        'from the tables in newton_euler_ros/node/settings.py; do not edit -->',
        '',
        'Every parameter is declared at startup with a ROS `ParameterDescriptor` made from '
        'these rows (`ros2 param describe` shows the description, `read_only` and the range). '
        '"read-only" parameters are fixed while the node runs: rclpy refuses a set before the '
        'node sees it. Ranges are inclusive and checked for every item of an array; numbers '
        'take integer or double values (arrays of them), nothing else. An empty array '
        '(`armature`, `external_torque.threshold`, ...) is declared with its type (`double[]`), '
        'so `ros2 param get` and `describe` answer for it too. A list that mixes integers and '
        'doubles (`ros2 param set /node payload.com "[0, 0, 0.1]"`, which ros2cli sends as a '
        'string) is read as the list of doubles it means.',
        '',
        '## Node settings',
        '',
        *_table(SETTINGS),
        '',
        '## Robot model (`robot.*`, `friction.*`, `payload.*`, `contact.*`)',
        '',
        '`<joint>` is each name of `robot.joints`. With `robot.source: urdf` the structure '
        'comes from the URDF (`robot.joints` is then set by the node, read-only, in model '
        'order), and explicit `friction.*`/`payload.*`/`contact.*` override its values. On '
        'the lifecycle node `robot.*` is not read-only (it may change while unconfigured; a '
        'configured node refuses other values: cleanup, set, configure), except '
        '`robot.description_file` and `robot.xacro_args`: only the command line or a params '
        'file sets them, on both nodes (a xacro file is code; see the trust model in '
        '[failure_behaviour.md](failure_behaviour.md)).',
        '',
        *_table(MODEL_PARAMETERS),
        '',
    ]
    return '\n'.join(lines)
