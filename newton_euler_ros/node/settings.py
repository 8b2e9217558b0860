"""
The node's settings: one table, everything else generated from it.

:data:`SETTINGS` lists every node setting once (ROS parameter name, default, type, whether a
running node accepts a change, a one-line description with units, range or choices). From it
come the :class:`Settings` dataclass, :data:`SETTINGS_DEFAULTS`, :data:`WRITABLE_SETTINGS`,
:data:`READONLY_SETTINGS`, the validation in :func:`settings_from_parameters` and, in
:mod:`newton_euler_ros.node.ros`, the ROS ``ParameterDescriptor`` of each parameter. The
``doc/parameters.md`` is generated from it (:mod:`.parameters_doc`, tested to match).

A row is a :class:`~.setting_type.Setting` (:mod:`.setting_type`). The robot model's own
parameters (``robot.*``, ``friction.*``, ``payload.*``, ``contact.*``) are the schema of
:mod:`newton_euler_ros.parameters`, described row by row (units, ranges, read-only structure)
in :data:`~.model_schema.MODEL_PARAMETERS` (:mod:`.model_schema`); the ``robot.*`` keys in
:data:`SETTINGS` are the ones the node itself reads (URDF source, chain ends, description
file). :func:`parameter_spec` finds the row of any parameter name in both tables;
:func:`check_parameter` applies it to a value (numbers take integers or doubles only; a type
error names the type given). Every name listed in ``__all__`` is importable from here.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from .model_schema import check_gravity_magnitude
from .model_schema import GRAVITY_LIMIT
from .model_schema import GRAVITY_PARAMETERS
from .model_schema import known_model_parameter
from .model_schema import locked_joints
from .model_schema import MODEL_DEFAULTS
from .model_schema import model_parameter_names
from .model_schema import model_parameter_spec
from .model_schema import MODEL_PARAMETERS
from .model_schema import WRITABLE_SECTIONS
from .model_schema import WRITABLE_VALUES
from .parameters_doc import parameters_page
from .setting_type import numeric_list_from_text
from .setting_type import Setting
from .setting_type import type_of
from ..base_motion import MAX_MOUNT_DISTANCE
from ..external_torque import DEFAULT_DAMPING
from ..external_torque import DEFAULT_GAIN
from ..model import DEFAULT_GRAVITY
from ..model import ModelError
from ..parameters import DEFAULT_SOURCE
from ..parameters import ROBOT_SOURCES

__all__ = [
    'FEEDFORWARD_GRAVITY_MODES',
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

#: ``feedforward_gravity``: what the feed-forward outputs carry of G (the default first)
FEEDFORWARD_GRAVITY_MODES = ('include', 'exclude', 'difference')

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
        'feedforward_gravity',
        FEEDFORWARD_GRAVITY_MODES[0],
        str,
        True,
        'gravity in ~/feedforward and ~/effort_command: include (tau), exclude (tau - G: the '
        'robot adds G itself) or difference (tau - G for robot.internal_gravity: the robot '
        'adds G for the gravity it assumes); ~/gravity_compensation is always the full G',
        choices=FEEDFORWARD_GRAVITY_MODES,
    ),
    Setting(
        'robot.internal_gravity',
        DEFAULT_GRAVITY,
        float,
        True,
        "[m/s^2] feedforward_gravity difference: the gravity the robot's own controller "
        'compensates, in the base frame, magnitude <= 100',
        minimum=-GRAVITY_LIMIT,
        maximum=GRAVITY_LIMIT,
        length=3,
    ),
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
        'or tool; a tree (robot.tip_links) takes one of its tip links, never empty',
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
        DEFAULT_SOURCE,
        str,
        False,
        'where the robot comes from: parameters (DH schema) or urdf',
        choices=ROBOT_SOURCES,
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
        DEFAULT_GAIN,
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
        DEFAULT_DAMPING,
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
    Setting(
        'base_imu.enabled',
        False,
        bool,
        False,
        'take the base motion from ~/base_imu (sensor_msgs/Imu): its specific force replaces '
        'robot.gravity while fresh (state_timeout), else robot.gravity and a fixed base',
        attribute='imu_enabled',
    ),
    Setting(
        'base_imu.xyz',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[m] the IMU frame origin in the root frame (base frame of the model)',
        # per component: the norm stays within the library's MAX_MOUNT_DISTANCE
        minimum=-MAX_MOUNT_DISTANCE / 2.0,
        maximum=MAX_MOUNT_DISTANCE / 2.0,
        length=3,
        attribute='imu_xyz',
    ),
    Setting(
        'base_imu.rpy',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[rad] the IMU frame orientation in the root frame (URDF roll, pitch, yaw)',
        minimum=-10.0,
        maximum=10.0,
        length=3,
        attribute='imu_rpy',
    ),
    Setting(
        'base_imu.derivative_window',
        0.02,
        float,
        True,
        '[s] the angular acceleration is the least-squares slope of the angular velocity over '
        'this window (delay: half of it)',
        minimum=1e-3,
        maximum=1.0,
        attribute='imu_window',
    ),
    Setting(
        'ft_sensor.enabled',
        False,
        bool,
        False,
        'compensate a wrist force/torque sensor: ~/wrench_in (geometry_msgs/WrenchStamped) '
        'minus bias and tool load on ~/wrench_compensated; service ~/bias_ft_sensor',
        attribute='ft_enabled',
    ),
    Setting(
        'ft_sensor.link',
        '',
        str,
        False,
        "the link the sensor is mounted on: the chain's tip (robot.tip_link, tool for the DH "
        'schema); empty: the tip',
        attribute='ft_link',
    ),
    Setting(
        'ft_sensor.xyz',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[m] the sensor frame origin in the tool frame; the tool beyond it is the payload',
        minimum=-10.0,
        maximum=10.0,
        length=3,
        attribute='ft_xyz',
    ),
    Setting(
        'ft_sensor.rpy',
        (0.0, 0.0, 0.0),
        float,
        True,
        '[rad] the sensor frame orientation in the tool frame (URDF roll, pitch, yaw)',
        minimum=-10.0,
        maximum=10.0,
        length=3,
        attribute='ft_rpy',
    ),
    Setting(
        'ft_sensor.frame_id',
        'ft_sensor',
        str,
        True,
        "header.frame_id accepted on ~/wrench_in besides ''; ~/wrench_compensated carries it",
        attribute='ft_frame_id',
    ),
    Setting('robot.root_link', '', str, False, 'URDF source: first link of the chain'),
    Setting('robot.tip_link', '', str, False, 'URDF source: last link of the chain (tool frame)'),
    Setting(
        'robot.tip_links',
        (),
        str,
        False,
        'URDF source: the tip links of a kinematic tree (two arms, fingers), set instead of '
        'robot.tip_link: the model spans the paths from robot.root_link to each; the first '
        'is the tip of ~/external_wrench',
        length=0,
    ),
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
_BY_NAME = {s.name: s for s in SETTINGS}

#: defaults of the node settings declared at startup (``robot.*`` included)
SETTINGS_DEFAULTS: dict[str, Any] = {s.name: s.default for s in SETTINGS}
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


def parameter_spec(name: str) -> Setting | None:
    """
    Return the row describing parameter ``name`` (a setting or a model parameter).

    ``None``: unknown.

    ``robot.<x>.<key>`` with a joint key is a joint row whatever ``x`` is.
    """
    return _BY_NAME.get(name) or model_parameter_spec(name)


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
    if spec is None:
        return value
    checked = dataclasses.replace(spec, name=name).check(value)
    if name in GRAVITY_PARAMETERS:
        check_gravity_magnitude(name, checked)
    return checked


def check_parameters(flat: Mapping[str, Any]) -> None:
    """:func:`check_parameter` of every entry (raises the first :class:`ModelError`)."""
    for name, value in flat.items():
        if value is not None:
            check_parameter(name, value)


def known_parameter(name: str, joint_names=()) -> bool:
    """Tell whether ``name`` is a setting, a model parameter or a joint parameter."""
    if name in ROS_PARAMETERS or name in _BY_NAME:
        return True
    return known_model_parameter(name, joint_names)


def closest_parameter(name: str, joint_names=()) -> str | None:
    """Return the valid parameter name closest to ``name`` (difflib), ``None`` if none is."""
    import difflib

    candidates = [s.name for s in SETTINGS] + model_parameter_names(joint_names)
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


def settings_from_parameters(flat: Mapping[str, Any]) -> Settings:
    """Node settings from flat (dotted) parameters; raises :class:`ModelError` naming the key."""
    values = {s.field: s.check(flat.get(s.name, s.default)) for s in SETTINGS}
    return Settings(**values, locked_joints=locked_joints(flat))


def setting(name: str) -> Setting | None:
    """Return the table row of ``name`` (``None``: not a node setting)."""
    return _BY_NAME.get(name)


def parameters_markdown() -> str:
    """``doc/parameters.md``: both tables (``scripts/gen_parameters_doc.py`` writes it)."""
    return parameters_page(SETTINGS, MODEL_PARAMETERS)
