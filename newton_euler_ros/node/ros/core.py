"""
The ROS plumbing shared by the plain and the lifecycle node: :class:`InverseDynamicsCore`.

Messages and parameters go into :class:`~newton_euler_ros.node.logic.InverseDynamicsLogic`
(ROS-free: model, validation, statistics); its results become messages. Topics, parameters,
units and frames: ``doc/node.md``.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import IntegerRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import qos_profile_sensor_data
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from .effort_io import EffortIO
from .entities import Audience
from .entities import publish_large
from .entities import publisher
from .entities import subscription
from .hot_path import HotPath
from .hot_path import SameNode
from .serialized import array_template
from .serialized import joint_state_template
from ..command_watch import CommandWatch
from ..command_watch import Watchdog
from ..config_checks import params_file_warnings
from ..config_checks import params_files
from ..config_checks import unknown_parameter_warnings
from ..diagnostics import RateLimiter
from ..inputs import Rejected
from ..logic import InverseDynamicsLogic
from ..memory import large
from ..memory import release_free_memory
from ..report import clip
from ..report import clip_items
from ..report import ITEM_CHARS
from ..settings import check_parameter
from ..settings import check_runtime_change
from ..settings import known_parameter
from ..settings import MODEL_DEFAULTS
from ..settings import MODEL_PARAMETERS
from ..settings import numeric_list_from_text
from ..settings import parameter_spec
from ..settings import ROS_PARAMETERS
from ..settings import Setting
from ..settings import SETTINGS_DEFAULTS
from ..settings import STARTUP_ONLY
from ..stack import input_warnings
from ..stack import InputEdges
from ... import dynamics
from ...model import ModelError
from ...parameters import default_robot_parameters

NODE_NAME = 'inverse_dynamics'
_LEVELS = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.WARN, 2: DiagnosticStatus.ERROR}
#: seconds between checks for a stale state (zero command): adds at most this to state_timeout
_STALE_CHECK_PERIOD = 0.02
#: JointStates taken after the one the executor handed over: bounded, so that a burst does not
#: keep the thread from its next wait (a closing node, a destroyed subscription)
_QUEUED_PER_WAKEUP = 8
#: seconds between two console warnings of one kind (a trajectory while there is no model)
_INPUT_WARNING_PERIOD = 5.0
_INT64 = 2**63 - 1
#: model warnings / notes logged at most (the rest: in /diagnostics, also bounded)
MODEL_LINES = 20


def _range_text(spec: Setting) -> str:
    parts = []
    if spec.choices:
        parts.append('one of: ' + ', '.join(spec.choices))
    if spec.length is not None:
        parts.append(f'{spec.length} values' if spec.length else 'any number of values')
    if spec.minimum is not None or spec.maximum is not None:
        each = 'each ' if spec.length is not None else ''
        parts.append(f'{each}in [{spec.minimum:g}, {spec.maximum:g}]')
    if spec.kind is float:
        parts.append('integer or double')
    return '; '.join(parts)


def descriptor(spec: Setting, name: str, *, read_only: bool, ranged: bool = True):
    """
    Build the ``ParameterDescriptor`` of a table row: description, read_only, range.

    Numbers are dynamically typed (an integer is a valid double: ``mass: 1`` in YAML) and
    checked by the node's callback; strings and booleans are statically typed, so rclpy's
    own refusal names the given type. ``ranged=False``: no range (the value given at startup
    violates it; the configure step reports that with the node's reason).
    """
    d = ParameterDescriptor(
        name=name,
        description=spec.description,
        read_only=read_only,
        additional_constraints=_range_text(spec),
        dynamic_typing=spec.kind in (int, float) or not ranged,
    )
    if ranged and spec.minimum is not None and spec.length is None:
        if spec.kind is int:
            hi = _INT64 if spec.maximum is None else int(spec.maximum)
            d.integer_range = [IntegerRange(from_value=int(spec.minimum), to_value=hi, step=1)]
        elif spec.kind is float:
            hi = float('inf') if spec.maximum is None else float(spec.maximum)
            d.floating_point_range = [
                FloatingPointRange(from_value=float(spec.minimum), to_value=hi, step=0.0)
            ]
    return d


def _copy(d: ParameterDescriptor, **changes) -> ParameterDescriptor:
    fields = {f: getattr(d, f) for f in d.get_fields_and_field_types()}
    return ParameterDescriptor(**{**fields, **changes})


def _unchanged(value, current) -> bool:
    """Tell whether a set repeats the value the node has (``ros2 param load`` of a dump)."""
    if isinstance(current, (list, tuple)) and isinstance(value, (list, tuple)):
        return list(value) == list(current) and len(value) == len(current)
    return type(value) is type(current) and value == current


#: the parameter type of an empty list, by the row's item type
_ARRAY_TYPES = {
    float: Parameter.Type.DOUBLE_ARRAY,
    int: Parameter.Type.INTEGER_ARRAY,
    str: Parameter.Type.STRING_ARRAY,
    bool: Parameter.Type.BOOL_ARRAY,
}


def _as_declared_types(params: list[Parameter]) -> list[Parameter]:
    """
    Give a numeric-array value the double-array type its row declares (pre-set callback).

    ``ros2 param set /n payload.com "[0, 0, 0.1]"`` arrives as a string (ros2cli makes a
    list mixing integers and doubles a string) and ``"[1, 2]"`` as an integer array: both
    become the double array they mean. Anything else is left for the checks to judge.
    """
    out = []
    for p in params:
        spec = parameter_spec(p.name) if p.name not in ROS_PARAMETERS else None
        if spec is not None and spec.kind is float and spec.length is not None:
            if p.type_ == Parameter.Type.INTEGER_ARRAY:
                values = [float(v) for v in p.value]
            elif p.type_ == Parameter.Type.STRING:
                values = numeric_list_from_text(p.value)
            else:
                values = None
            if values is not None:
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, list(values))
        out.append(p)
    return out


def _stamp_s(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def _plain(value: Any) -> Any:
    """Convert rclpy parameter values (array.array for numeric arrays) to plain Python values."""
    if hasattr(value, 'typecode'):
        return list(value)
    return value


def _joint_state(stamp, names: list, effort) -> JointState:
    js = JointState()
    js.header.stamp = stamp
    js.name = names
    js.effort = effort
    return js


def _deserialize_reference(raw: bytes) -> JointTrajectory:
    return deserialize_message(raw, JointTrajectory)


def _mass_matrix_msg(n: int, data) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label='rows', size=n, stride=n * n),
        MultiArrayDimension(label='cols', size=n, stride=n),
    ]
    msg.data = data
    return msg


class InverseDynamicsCore:
    """
    The ROS plumbing shared by the plain node and the lifecycle node.

    ``declare`` (in the constructor) -> ``configure`` (model, subscriptions, publishers) ->
    ``active = True`` (publishing) ... ``cleanup``.
    """

    def __init__(self, node: Node, *, structure_read_only: bool = True):
        self.node = node
        self.log = node.get_logger()
        self.logic: InverseDynamicsLogic | None = None
        self.active = False
        self._subs: list = []
        self._pubs: dict = {}
        self._audience = Audience({})
        self._timer = None
        self._joint_state_sub = None
        self._description_sub = None
        self._templates = (None, None)  # (model joints and command length, templates)
        #: callbacks run on two threads (see hot_path): one at a time, never mid-change
        self.lock = threading.RLock()
        self.hot = HotPath(node) if isinstance(node, Node) else SameNode(node)
        self.effort_io: EffortIO | None = None
        self._pending = None
        self._internal = False  # the node itself sets a parameter (robot.joints): no checks
        self.callback_error: Exception | None = None
        #: torque and zero commands: their own lock, and a thread of their own for the stale
        #: check, so a stall of the main lock (a rebuild, a payload estimate) still ends in the
        #: zero command on time (command_watch)
        self.commands = CommandWatch()
        real = isinstance(node, Node)  # not a stand-in node (tests): no thread for it
        self._watchdog = Watchdog(_STALE_CHECK_PERIOD, self.check_stale) if real else None
        self.warn_limiter = RateLimiter(_INPUT_WARNING_PERIOD)
        self.input_edges, self._edges_of = InputEdges(), None
        #: robot.* and fixed settings are read-only parameters (the lifecycle node: False,
        #: they may change while it is unconfigured; the callback refuses them once configured)
        self.structure_read_only = structure_read_only
        self.busy = False  # a callback of this node is running (a signal aborts it)
        self.stopping = False  # a signal came (set by the handler in spin.py)
        self.trim_pending = False  # a large message was freed: release memory on the timer
        self.flat = self._declare()
        node.add_pre_set_parameters_callback(_as_declared_types)
        node.add_on_set_parameters_callback(self._abortable(self._on_set_parameters))
        node.add_post_set_parameters_callback(self.locked(self._post_set_parameters))

    def close(self) -> None:
        """Stop the control-path and stale-check threads; ``destroy_node`` calls this first."""
        if self._watchdog is not None:
            self._watchdog.stop()
        self.hot.close()

    def locked(self, fn):
        """``fn`` under the core's lock (service and parameter callbacks)."""

        def callback(*args):
            with self.lock:
                return fn(*args)

        return callback

    # ------------------------------------------------------------------ parameters
    def _declare(self) -> dict:
        """
        Declare every parameter, with its descriptor.

        Warns about files and names that contribute nothing. Returns the flat parameters the
        model is built from.
        """
        node = self.node
        overrides = {
            name: _plain(p.value)
            for name, p in node._parameter_overrides.items()
            if name not in ROS_PARAMETERS
        }
        files = params_files(sys.argv)
        for warning in params_file_warnings(files, node.get_fully_qualified_name()):
            self.log.warning(warning)
        flat = dict(overrides)
        self.default_robot = None
        if not any(k.startswith('robot.') for k in overrides):
            defaults, path = default_robot_parameters()
            self.default_robot = path
            flat = {**defaults, **overrides}
            hint = (
                'the --params-file given has no robot.* parameters for this node'
                if files
                else 'pass --params-file to use yours'
            )
            self.log.info(
                f'no robot.* parameters given: starting on the embedded default robot '
                f"'{defaults.get('robot.name', 'panda')}' ({path}); {hint}"
            )
        joints = flat.get('robot.joints') or []
        joints = list(joints) if isinstance(joints, (list, tuple)) else []
        for warning in unknown_parameter_warnings(flat, joints):
            self.log.warning(warning)
        for k, v in {**SETTINGS_DEFAULTS, **MODEL_DEFAULTS}.items():
            flat.setdefault(k, list(v) if isinstance(v, tuple) else v)
        for name, value in flat.items():
            if not node.has_parameter(name) and known_parameter(name, joints):
                self._declare_one(name, value)
        # per-joint lists not given (armature, ...): declared empty, so that list, get and
        # describe answer for them, but kept out of the model's parameters ("not given")
        self._empty_rows = set()
        for row in MODEL_PARAMETERS:
            if row.writable and row.length == 0 and not node.has_parameter(row.name):
                self._declare_one(row.name, [])
                self._empty_rows.add(row.name)
        return flat

    def _declare_one(self, name: str, value) -> None:
        spec = parameter_spec(name) if name not in ROS_PARAMETERS else None
        if spec is None or value is None:
            return
        try:
            check_parameter(name, value)
            ranged = True
        except ModelError:
            ranged = False  # configure reports it (the lifecycle node may be fixed first)
        read_only = name in STARTUP_ONLY or (not spec.writable and self.structure_read_only)
        d = descriptor(spec, name, read_only=read_only, ranged=ranged)
        if isinstance(value, (list, tuple)) and not value:
            # an empty list has no type of its own: declared with the row's array type, then
            # set (an uninitialised parameter makes get_parameters, i.e. ros2 param dump, fail
            # for the whole request, and ros2 param get says "not set"), then made read-only
            kind = _ARRAY_TYPES[spec.kind]
            typed = _copy(d, read_only=False, dynamic_typing=False)
            self.node.declare_parameter(name, kind, typed)
            self.node.set_parameters([Parameter(name, kind, [])])
            self.node.set_descriptor(name, _copy(typed, read_only=read_only, type=kind.value))
            return
        self.node.declare_parameter(name, value, d)

    def publish_joint_order(self) -> None:
        """``robot.joints`` = the model's joint order, read-only, whatever the source."""
        model = self.logic.model if self.logic is not None else None
        if model is None:
            return
        names = list(model.joint_names)
        name = 'robot.joints'
        spec = parameter_spec(name)
        d = descriptor(spec, name, read_only=self.structure_read_only)
        self._internal = True
        try:
            if not self.node.has_parameter(name):
                self.node.declare_parameter(name, names, d)
            elif list(self.node.get_parameter(name).value) != names:
                # read-only for everybody else; rclpy's own route for new descriptors
                self.node._set_parameters_atomically_common(
                    [Parameter(name, value=names)], descriptors={name: d}
                )
        finally:
            self._internal = False

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        if self._internal:
            return SetParametersResult(successful=True)
        changes = {
            p.name: (None if p.type_ == Parameter.Type.NOT_SET else _plain(p.value))
            for p in params
        }
        changes = {
            k: v
            for k, v in changes.items()
            if k not in ROS_PARAMETERS and not self._repeats(k, v)
        }
        if not changes:  # nothing new (e.g. ros2 param load of a dump): nothing to rebuild
            return SetParametersResult(successful=True)
        try:
            for name, value in changes.items():
                check_runtime_change(name)  # robot.description_file: never from a peer
                if value is not None:
                    check_parameter(name, value)  # types and ranges, naming the given type
        except ModelError as exc:
            self.log.warning(f'parameter change rejected: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        if self.logic is None:  # unconfigured lifecycle node: configure validates the rest
            self._pending = ('flat', changes)
            return SetParametersResult(successful=True)
        try:
            proposal = self.logic.propose(changes, lifecycle=not self.structure_read_only)
        except ModelError as exc:
            reason = clip(str(exc))  # the value in it may be a 10^6-element array
            self._parameters_rejected(exc.key, reason)
            return SetParametersResult(successful=False, reason=reason)
        self._pending = ('proposal', proposal)
        return SetParametersResult(successful=True)

    def _repeats(self, name: str, value) -> bool:
        """Tell whether a set leaves ``name`` as it is (a dump loaded back, an empty row)."""
        if name in self.flat:
            return _unchanged(value, self.flat[name])
        return name in self._empty_rows and isinstance(value, (list, tuple)) and not value

    def _post_set_parameters(self, params: list[Parameter]) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            return
        kind, value = pending
        if kind == 'flat':
            self.flat.update(value)
            return
        self.logic.apply(value)  # one assignment each: the next message sees the whole change
        self.flat = dict(value.flat)
        names = [p.name for p in params]
        self.log.info(f'parameters applied: {clip_items(names, len(names))}')

    def _parameters_rejected(self, key: str, reason: str) -> None:
        """
        Log a rejected parameter set, rate-limited.

        Log a rejected parameter set at most once per second per parameter section (a
        bounded set of keys, whatever names the sets carry), like rejected messages.
        """
        reason_key = self.logic.parameter_reason(key)
        ok, suppressed = self.logic.limiter.allow(reason_key, time.monotonic())
        if ok:
            more = f' (+{suppressed} more since the last report)' if suppressed else ''
            self.log.warning(f'parameter change rejected: {reason}{more}')

    # ------------------------------------------------------------------ lifecycle
    def configure(self, *, wait_for_description: bool = False) -> str | None:
        """
        Build the model and the ROS entities; returns an error text (nothing created) or None.

        ``wait_for_description`` (lifecycle configure): with the robot_description topic, wait
        up to ``robot_description_timeout`` for a valid description, else fail.
        """
        with self.lock:
            return self._configure(wait_for_description)

    def _configure(self, wait_for_description: bool) -> str | None:
        try:
            logic = InverseDynamicsLogic(self.flat)
        except ModelError as exc:
            return clip(str(exc))  # logged: a value in it may be huge
        node = self.node
        self.logic = logic
        st = logic.settings
        js_qos = (
            qos_profile_sensor_data
            if st.joint_states_qos == 'sensor_data'
            else QoSProfile(depth=10)
        )
        self._joint_state_sub = self.hot.subscription(
            JointState, 'joint_states', self._cb(self._on_joint_states), js_qos
        )
        self._subs = [
            subscription(
                node,
                Float64MultiArray,
                '~/desired_accelerations',
                self._cb(self._on_accelerations),
                10,
            ),
            # depth 1: only the newest reference is used, and the middleware keeps a buffer
            # as large as the largest message per slot of the queue; taken as bytes, of which
            # only the names and points[0] are read (node/reference_cdr.py)
            subscription(
                node, JointTrajectory, '~/reference', self._cb(self._on_reference), 1, raw=True
            ),
            subscription(node, WrenchStamped, '~/contact_wrench', self._cb(self._on_wrench), 10),
            # as bytes, annotated without the lock (_on_trajectory)
            subscription(
                node,
                JointTrajectory,
                '~/trajectory_in',
                self._cb(self._on_trajectory, locked=False),
                10,
                raw=True,
            ),
        ]
        if st.source == 'urdf' and logic.description is None and not st.robot_description:
            latched = QoSProfile(
                depth=1,
                history=HistoryPolicy.KEEP_LAST,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
            self._description_sub = node.create_subscription(
                String,
                'robot_description',
                self._cb(self._on_description, locked=False),
                latched,
            )
            self._subs.append(self._description_sub)
            self.log.info('robot.source: urdf, waiting for the robot_description topic')
        self._pubs = {
            'feedforward': publisher(node, JointState, '~/feedforward', 10),
            'effort_command': publisher(node, Float64MultiArray, '~/effort_command', 10),
            'gravity': publisher(node, JointState, '~/gravity_compensation', 10),
            'mass_matrix': publisher(node, Float64MultiArray, '~/mass_matrix', 10),
            'diagnostics': publisher(node, DiagnosticArray, '/diagnostics', 10),
            'trajectory': publisher(node, JointTrajectory, '~/trajectory_out', 10),
        }
        outputs = ('feedforward', 'effort_command', 'gravity', 'mass_matrix')
        self._audience = Audience({key: self._pubs[key] for key in outputs})
        self._timer = node.create_timer(st.diagnostics_period, self._cb(self._publish_diagnostics))
        self.effort_io = EffortIO(self)
        # the control path's compiled kernels (cached on disk) now, not on the first control
        # message; the others (services, offline tools) load at their first call
        dynamics.warmup('control')
        if logic.model is None and wait_for_description:
            error = self._wait_for_description(st.robot_description_timeout)
            if error is not None:
                self.cleanup()
                return error
        if logic.model is not None:
            self._log_model('model loaded')
            self.publish_joint_order()
        return None

    def _wait_for_description(self, timeout: float) -> str | None:
        """
        Take robot_description messages until one gives a model or ``timeout`` [s] passes.

        The executor is busy with this transition, so the messages are taken here. Returns
        the error text, or None.
        """
        sub = self._description_sub
        self.log.info(f'configure: waiting up to {timeout:g} s for a valid robot_description')
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.node.context.ok():
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                time.sleep(0.02)
                continue
            self._on_description(taken[0])
            if self.logic.model is not None:
                return None
        last = self.logic.last_rejection.get('robot_description.invalid')
        why = f'; last rejection: {last}' if last else ' (none received)'
        return f'robot_description: no valid description within {timeout:g} s{why}'

    def cleanup(self) -> None:
        with self.lock:
            self.active = False
            with self.commands.lock:  # the stale check sees all or nothing of the teardown
                pubs, self._pubs, self.logic = self._pubs, {}, None
            for s in self._subs:
                self.node.destroy_subscription(s)
            for p in pubs.values():
                self.node.destroy_publisher(p)
            if self._timer is not None:
                self.node.destroy_timer(self._timer)
            if self._joint_state_sub is not None:
                self.hot.destroy_subscription(self._joint_state_sub)
            if self.effort_io is not None:
                self.effort_io.destroy()
            self._subs, self._timer, self._joint_state_sub = [], None, None
            self.effort_io = None

    def _log_model(self, what: str) -> None:
        m = self.logic.model
        s = m.summary()
        name = clip(s['name'], ITEM_CHARS)
        self.log.info(
            f'{what}: {name!r} ({self.logic.settings.source}), {m.dof} joints '
            f'{clip_items(m.joint_names, m.dof)}, total mass {m.total_mass:.4g} kg, '
            f'dynamics {dynamics.jit_status()}'
        )
        for w in m.warnings[:MODEL_LINES]:  # texts from the URDF: clipped, and not thousands
            self.log.warning(f'model: {clip(w)}')
        for n in m.notes[:MODEL_LINES]:
            self.log.info(f'model: {clip(n)}')

    # ------------------------------------------------------------------ inputs
    def _cb(self, fn, *, locked: bool = True):
        """
        ``fn`` as an executor callback.

        An error raised after shutdown began (a signal shut
        the context down mid-callback, e.g. "publisher's context is invalid" under a flood) is
        the shutdown, not a crash: dropped. Any other error is kept in ``callback_error`` for
        :func:`spin_until_shutdown` to raise, as ``SingleThreadedExecutor.spin`` would (the
        EventsExecutor only logs callback errors).
        """

        def callback(*args):
            if self.stopping:  # a signal came: start nothing new (a URDF parse takes seconds)
                return
            # only the main thread's callbacks can be aborted by a signal (spin.py), and the
            # control-path thread must not clear the flag of a parse running there
            main = threading.current_thread() is threading.main_thread()
            self.busy = self.busy or main
            try:
                if locked:
                    with self.lock:
                        if self.logic is not None:  # else: cleaned up since it was taken
                            fn(*args)
                elif self.logic is not None:
                    fn(*args)
            except KeyboardInterrupt as exc:
                self.callback_error = exc
            except Exception as exc:
                if self.node.context.ok():
                    self.callback_error = exc
            finally:
                if main:
                    self.busy = False

        return callback

    def _abortable(self, fn):
        """
        Wrap ``fn`` so that a signal can abort it.

        ``fn`` (a parameter callback) marked busy like a :meth:`_cb` callback: a signal
        aborts it (:func:`~newton_euler_ros.node.ros.spin.spin_until_shutdown`).
        """

        def callback(*args):
            if self.stopping:
                return SetParametersResult(successful=False, reason='the node is shutting down')
            self.busy = True
            try:  # not under the lock: validating may parse a URDF (seconds); applying locks
                return fn(*args)
            finally:
                self.busy = False

        return callback

    def _rejected(self, exc: Rejected, now: float) -> None:
        ok, suppressed = self.logic.limiter.allow(exc.reason, now)
        if ok:
            more = f' (+{suppressed} more since the last report)' if suppressed else ''
            topic = exc.reason.split('.')[0]
            what = 'not published' if topic == 'output' else f'rejected {topic} message'
            self.log.warning(f'{what} ({exc.reason}): {exc.detail}{more}')

    def _clock_s(self) -> float:
        """
        Return the node's ROS clock [s].

        The node's ROS clock [s] (sim time with use_sim_time): future stamps are judged
        against it.
        """
        clock = self.node.get_clock()
        handle = getattr(clock, 'handle', None)  # None: a stand-in node (tests)
        if handle is None:
            return clock.now().nanoseconds * 1e-9
        with handle:  # what Clock.now() reads, without its Time object: 0.5 against 4.7 us
            return handle.get_now().nanoseconds * 1e-9

    def _on_joint_states(self, msg: JointState) -> None:
        """
        Answer ``msg``, then the JointStates already queued behind it (at most a few).

        A message taken here costs its take and callback; through the executor it costs a
        wake-up too (rclpy rebuilds the wait set in Python each time). So when the node
        falls behind (a burst, a 2 kHz stream) it catches up instead of losing what the
        depth-5 queue overwrites.
        """
        self._on_joint_state(msg)
        sub = self._joint_state_sub
        handle = getattr(sub, 'handle', None)  # None: a stand-in node (tests)
        for _ in range(_QUEUED_PER_WAKEUP):
            if handle is None or self.stopping or self.logic is None:
                return
            with handle:
                taken = handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                return
            self._on_joint_state(taken[0])

    def _on_joint_state(self, msg: JointState) -> None:
        now = time.monotonic()
        self.trim_pending |= large(len(msg.name))
        stamp = _stamp_s(msg.header.stamp)
        try:
            out = self.logic.on_joint_state(
                msg.name,
                msg.position,
                msg.velocity,
                stamp,
                now,
                clock=self._clock_s(),
                effort=msg.effort,
            )
        except Rejected as exc:
            self._rejected(exc, now)
            return
        effort = self.logic.effort_estimate
        if effort is None:  # the observer may have stopped: ~/collision false once
            self.effort_io.flush(now)
        if out is not None and self.active:
            if effort is not None:  # first: ~/collision is the time-critical output
                self.effort_io.publish(effort, msg.header.stamp, now)
            self._publish(out, msg.header.stamp)

    def _on_accelerations(self, msg: Float64MultiArray) -> None:
        now = time.monotonic()
        self.trim_pending |= large(len(msg.data))
        try:
            self.logic.on_accelerations(msg.data, now)
        except Rejected as exc:
            self._rejected(exc, now)

    def _on_reference(self, raw: bytes) -> None:
        now = time.monotonic()
        self.trim_pending |= large(len(raw) // 100)  # deserialized when 4096+ names
        try:
            self.logic.on_serialized_reference(raw, _deserialize_reference, now)
        except Rejected as exc:
            self._rejected(exc, now)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        now = time.monotonic()
        w = msg.wrench
        try:
            self.logic.on_wrench(
                (w.force.x, w.force.y, w.force.z),
                (w.torque.x, w.torque.y, w.torque.z),
                msg.header.frame_id,
                _stamp_s(msg.header.stamp),
                now,
                clock=self._clock_s(),
            )
        except Rejected as exc:
            self._rejected(exc, now)

    def _on_description(self, msg: String) -> None:
        """
        Build the new model without the lock, then swap it in under the lock.

        Joint states keep being answered by the running model while a URDF is parsed
        (seconds for a large one); only this thread and parameter changes, which run on the
        same executor, ever change the model.
        """
        self.trim_pending |= large(len(msg.data) // 100)
        logic = self.logic
        try:
            model = logic.build_description(msg.data)
        except Rejected as exc:
            self.log.error(f'robot_description rejected, keeping the running model: {exc.detail}')
            return
        if model is None:
            return  # identical to the running one
        with self.lock:
            if self.logic is not logic:  # cleaned up meanwhile (lifecycle)
                return
            first = logic.model is None
            logic.use_description(msg.data, model)
            self._log_model('model built from robot_description')
            self.publish_joint_order()
            if first and self.active:  # the plain node said it was waiting for it
                self.log.info('ready')

    def _on_trajectory(self, raw: bytes) -> None:
        """
        Annotate a trajectory without the lock, from its bytes to the bytes published.

        Not under the lock and never a message object (node/trajectory.py): a 10^5-point
        trajectory held the lock and the interpreter for 4.15 s, and the joint states waited.
        The model is read once; only this executor's callbacks (parameters, cleanup) change
        what the annotation reads, and they run after it.
        """
        now = time.monotonic()
        self.trim_pending |= large(len(raw) // 100)
        logic = self.logic
        try:
            out = logic.annotate_serialized(raw, lambda: not self.stopping)
        except Rejected as exc:
            self._rejected(exc, now)
            return
        if out is None:
            if logic.model is None:
                ok, _ = self.warn_limiter.allow('trajectory_no_model', now)
                if ok:
                    self.log.warning('~/trajectory_in: no model yet, trajectory dropped')
            return
        if self.active:
            publish_large(self._pubs['trajectory'], out)

    # ------------------------------------------------------------------ control stack
    def check_stale(self) -> bool:
        """
        stale_command: one zero command when the state goes stale (or publishing stops).

        Runs on its own thread (:class:`~newton_euler_ros.node.command_watch.Watchdog`) and
        never takes the main lock: it reads the logic's receive times as they are (each a
        single assignment by the control path) under the commands' lock. False: the node is
        shutting down (the thread ends).
        """
        context = getattr(self.node, 'context', None)  # None: a stand-in node (tests)
        if self.stopping or (context is not None and not context.ok()):
            return False
        logic = self.logic
        if logic is None:
            return True

        def expired() -> bool:
            return not self.active or logic.command_expired(time.monotonic())

        def send_zero() -> None:
            pub = self._pubs.get('effort_command')
            if pub is not None:
                pub.publish(Float64MultiArray(data=logic.zero_command()))

        try:
            sent = self.commands.check(expired, logic.settings.stale_command, send_zero)
        except Exception as exc:
            if (context is None or context.ok()) and not self.stopping:
                self.callback_error = exc
            return False
        if sent:
            self.log.warning(
                'torques stopped (stale or incomplete joint_states, or deactivated): published '
                'one all-zero ~/effort_command (stale_command: zero)'
            )
        return True

    def _warn_about_input(self) -> None:
        """Log a warning about the input once when it starts, once when it ends."""
        if self._edges_of is not self.logic:  # another configuration: its own story
            self._edges_of, self.input_edges = self.logic, InputEdges()
        for level, text in self.input_edges.update(input_warnings(self.logic, time.monotonic())):
            if level == 'warning':  # one call site per severity: rclpy requires it
                self.log.warning(text)
            else:
                self.log.info(text)

    # ------------------------------------------------------------------ outputs
    def _output_templates(self, names, n_command: int) -> dict | None:
        """Return the serialized outputs of the model (:mod:`.serialized`; None: messages)."""
        key = (tuple(names), n_command)
        if self._templates[0] != key:
            n = len(names)
            try:
                templates = {
                    'feedforward': joint_state_template(names),
                    'gravity': joint_state_template(names),
                    'effort_command': array_template(n_command),
                    'mass_matrix': array_template(n * n, rows=n),
                }
            except ValueError:
                templates = None
            self._templates = (key, templates)
        return self._templates[1]

    def _publish(self, out, stamp) -> None:
        """Publish the outputs of one JointState that are on and have a subscriber."""
        st = self.logic.settings
        self._audience.refresh(time.monotonic())
        names = self.logic.merger.names  # the model's joint names
        command = self.logic.command(out.tau)
        templates = self._output_templates(names, len(command))
        if templates is None:
            self._publish_messages(out, stamp, list(names), command)
            return
        stamp = (stamp.sec, stamp.nanosec)
        if st.publish_feedforward:
            self._send('feedforward', templates, out.tau, stamp)
        if st.publish_effort_command:
            self.commands.command(
                self._commanding, lambda: self._send('effort_command', templates, command)
            )
        if st.publish_gravity_compensation:
            self._send('gravity', templates, out.gravity, stamp)
        if st.publish_mass_matrix and out.mass_matrix is not None:
            self._send('mass_matrix', templates, out.mass_matrix.reshape(-1))

    def _commanding(self) -> bool:
        """Tell whether a torque command may go out now (under the commands' lock)."""
        return self.active and self.logic is not None

    def _send(self, key: str, templates: dict, values, stamp=None) -> None:
        if not self._audience[key]:
            return
        template = templates[key]
        if stamp is not None:
            template.write('stamp', *stamp)
        template.write_array('values', values)
        self._pubs[key].publish(template.serialized())

    def _publish_messages(self, out, stamp, names: list, command) -> None:
        st, listened = self.logic.settings, self._audience
        if st.publish_feedforward and listened['feedforward']:
            self._pubs['feedforward'].publish(_joint_state(stamp, names, out.tau.tolist()))
        if st.publish_effort_command:
            msg = Float64MultiArray(data=command.tolist())
            pub = self._pubs['effort_command'] if listened['effort_command'] else None
            self.commands.command(self._commanding, lambda: pub and pub.publish(msg))
        if st.publish_gravity_compensation and listened['gravity']:
            self._pubs['gravity'].publish(_joint_state(stamp, names, out.gravity.tolist()))
        if st.publish_mass_matrix and out.mass_matrix is not None and listened['mass_matrix']:
            self._pubs['mass_matrix'].publish(
                _mass_matrix_msg(len(names), out.mass_matrix.reshape(-1).tolist())
            )

    def _input_values(self) -> dict[str, str]:
        """Where joint_states is subscribed (another node), how often it went stale."""
        started = self.input_edges.started
        values = {
            'joint_states.stale_episodes': str(started['stale_joint_states']),
            'joint_states.waiting_episodes': str(started['waiting_for_joints']),
        }
        if self.hot.subscriber_node:  # not on this node (ros2 node info shows it there)
            values['joint_states.subscribed_on'] = self.hot.subscriber_node
        return values

    def _publish_diagnostics(self) -> None:
        if self.trim_pending:  # here, not per message: about 20 ms after a 10^5-point message
            self.trim_pending = False
            release_free_memory()
        if not self.active or self.logic is None:
            return
        self.effort_io.flush(time.monotonic())  # all input stopped: the observer is idle
        self._warn_about_input()
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        hw = self.logic.model.name if self.logic.model is not None else 'unknown'
        for name, level, message, values in self.logic.diagnostics(time.monotonic()):
            if name == 'input':
                values = {**values, **self._input_values()}
            arr.status.append(
                DiagnosticStatus(
                    level=_LEVELS[level],
                    name=f'{self.node.get_name()}: {name}',
                    message=message,
                    hardware_id=hw,
                    values=[KeyValue(key=k, value=v) for k, v in values.items()],
                )
            )
        self._pubs['diagnostics'].publish(arr)
