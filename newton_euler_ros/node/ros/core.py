"""The ROS plumbing shared by the plain and the lifecycle node: :class:`InverseDynamicsCore`.

Messages and parameters go into :class:`~newton_euler_ros.node.logic.InverseDynamicsLogic`
(ROS-free: model, validation, statistics); its results become messages. Topics, parameters,
units and frames: ``doc/node.md``.
"""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import qos_profile_sensor_data
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from .effort_io import EffortIO
from ..inputs import Rejected
from ..logic import InverseDynamicsLogic
from ..report import clip
from ..report import clip_items
from ..settings import ROS_PARAMETERS
from ..settings import SETTINGS_DEFAULTS
from ... import dynamics
from ...model import ModelError
from ...parameters import default_robot_parameters

NODE_NAME = 'inverse_dynamics'
_LEVELS = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.WARN, 2: DiagnosticStatus.ERROR}
_DYNAMIC = dict(dynamic_typing=True)
#: model warnings / notes logged at most (the rest: in /diagnostics, also bounded)
MODEL_LINES = 20


def _stamp_s(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def _plain(value: Any) -> Any:
    """rclpy parameter values (array.array for numeric arrays) -> plain Python values."""
    if hasattr(value, 'typecode'):
        return list(value)
    return value


def _joint_state(stamp, names: list, effort) -> JointState:
    js = JointState()
    js.header.stamp = stamp
    js.name = names
    js.effort = effort
    return js


def _mass_matrix_msg(n: int, data) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.layout.dim = [
        MultiArrayDimension(label='rows', size=n, stride=n * n),
        MultiArrayDimension(label='cols', size=n, stride=n),
    ]
    msg.data = data
    return msg


class InverseDynamicsCore:
    """The ROS plumbing shared by the plain node and the lifecycle node.

    ``declare`` (in the constructor) -> ``configure`` (model, subscriptions, publishers) ->
    ``active = True`` (publishing) ... ``cleanup``.
    """

    def __init__(self, node: Node):
        self.node = node
        self.log = node.get_logger()
        self.logic: InverseDynamicsLogic | None = None
        self.active = False
        self._subs: list = []
        self._pubs: dict = {}
        self._timer = None
        self.effort_io: EffortIO | None = None
        self._pending = None
        self.callback_error: Exception | None = None
        self.flat = self._declare()
        node.add_on_set_parameters_callback(self._on_set_parameters)
        node.add_post_set_parameters_callback(self._post_set_parameters)

    # ------------------------------------------------------------------ parameters
    def _declare(self) -> dict:
        node = self.node
        overrides = {
            name: _plain(p.value)
            for name, p in node._parameter_overrides.items()
            if name not in ROS_PARAMETERS
        }
        flat = dict(overrides)
        self.default_robot = None
        if not any(k.startswith('robot.') for k in overrides):
            defaults, path = default_robot_parameters()
            self.default_robot = path
            flat = {**defaults, **overrides}
            self.log.info(
                f'no robot.* parameters given: starting on the embedded default robot '
                f"'{defaults.get('robot.name', 'panda')}' ({path}); pass --params-file to use yours"
            )
        for k, v in SETTINGS_DEFAULTS.items():
            flat.setdefault(k, v)
        for name, value in flat.items():
            if node.has_parameter(name):
                continue
            if value is None or (isinstance(value, (list, tuple)) and not value):
                continue  # rclpy cannot type an empty list; the model builder sees it in self.flat
            node.declare_parameter(name, value, ParameterDescriptor(**_DYNAMIC))
        return flat

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes = {
            p.name: (None if p.type_ == Parameter.Type.NOT_SET else _plain(p.value))
            for p in params
        }
        changes = {k: v for k, v in changes.items() if k not in ROS_PARAMETERS}
        if not changes:
            return SetParametersResult(successful=True)
        if self.logic is None:  # unconfigured lifecycle node: anything goes, configure validates
            self._pending = ('flat', changes)
            return SetParametersResult(successful=True)
        try:
            proposal = self.logic.propose(changes)
        except ModelError as exc:
            reason = clip(str(exc))  # the value in it may be a 10^6-element array
            self._parameters_rejected(exc.key, reason)
            return SetParametersResult(successful=False, reason=reason)
        self._pending = ('proposal', proposal)
        return SetParametersResult(successful=True)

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
        """Log a rejected parameter set at most once per second per parameter section (a
        bounded set of keys, whatever names the sets carry), like rejected messages."""
        ok, suppressed = self.logic.limiter.allow(self.logic.parameter_reason(key), time.monotonic())
        if ok:
            more = f' (+{suppressed} more since the last report)' if suppressed else ''
            self.log.warning(f'parameter change rejected: {reason}{more}')

    # ------------------------------------------------------------------ lifecycle
    def configure(self) -> str | None:
        """Build the model and the ROS entities; returns an error text (nothing created) or None."""
        try:
            logic = InverseDynamicsLogic(self.flat)
        except ModelError as exc:
            return str(exc)
        node = self.node
        self.logic = logic
        st = logic.settings
        js_qos = (
            qos_profile_sensor_data
            if st.joint_states_qos == 'sensor_data'
            else QoSProfile(depth=10)
        )
        self._subs = [
            node.create_subscription(
                JointState, 'joint_states', self._cb(self._on_joint_state), js_qos
            ),
            node.create_subscription(
                Float64MultiArray, '~/desired_accelerations', self._cb(self._on_accelerations), 10
            ),
            node.create_subscription(
                JointTrajectory, '~/reference', self._cb(self._on_reference), 10
            ),
            node.create_subscription(
                WrenchStamped, '~/contact_wrench', self._cb(self._on_wrench), 10
            ),
        ]
        if st.source == 'urdf' and not st.robot_description:
            latched = QoSProfile(
                depth=1,
                history=HistoryPolicy.KEEP_LAST,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
            self._subs.append(
                node.create_subscription(
                    String, 'robot_description', self._cb(self._on_description), latched
                )
            )
            self.log.info('robot.source: urdf, waiting for the robot_description topic')
        self._pubs = {
            'feedforward': node.create_publisher(JointState, '~/feedforward', 10),
            'effort_command': node.create_publisher(Float64MultiArray, '~/effort_command', 10),
            'gravity': node.create_publisher(JointState, '~/gravity_compensation', 10),
            'mass_matrix': node.create_publisher(Float64MultiArray, '~/mass_matrix', 10),
            'diagnostics': node.create_publisher(DiagnosticArray, '/diagnostics', 10),
        }
        self._timer = node.create_timer(st.diagnostics_period, self._cb(self._publish_diagnostics))
        self.effort_io = EffortIO(self)
        dynamics.warmup()  # numba JIT (cached on disk) now, not on the first control message
        if logic.model is not None:
            self._log_model('model loaded')
        return None

    def cleanup(self) -> None:
        self.active = False
        for s in self._subs:
            self.node.destroy_subscription(s)
        for p in self._pubs.values():
            self.node.destroy_publisher(p)
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
        if self.effort_io is not None:
            self.effort_io.destroy()
        self._subs, self._pubs, self._timer, self.logic = [], {}, None, None
        self.effort_io = None

    def _log_model(self, what: str) -> None:
        m = self.logic.model
        s = m.summary()
        self.log.info(
            f"{what}: {clip_items([s['name']])} ({self.logic.settings.source}), {m.dof} joints "
            f'{clip_items(m.joint_names, m.dof)}, total mass {m.total_mass:.4g} kg, '
            f'dynamics {dynamics.jit_status()}'
        )
        for w in m.warnings[:MODEL_LINES]:  # texts from the URDF: clipped, and not thousands
            self.log.warning(f'model: {clip(w)}')
        for n in m.notes[:MODEL_LINES]:
            self.log.info(f'model: {clip(n)}')

    # ------------------------------------------------------------------ inputs
    def _cb(self, fn):
        """``fn`` as an executor callback. An error raised after shutdown began (a signal shut
        the context down mid-callback, e.g. "publisher's context is invalid" under a flood) is
        the shutdown, not a crash: dropped. Any other error is kept in ``callback_error`` for
        :func:`spin_until_shutdown` to raise, as ``SingleThreadedExecutor.spin`` would (the
        EventsExecutor only logs callback errors)."""

        def callback(*args):
            try:
                fn(*args)
            except KeyboardInterrupt as exc:
                self.callback_error = exc
            except Exception as exc:
                if self.node.context.ok():
                    self.callback_error = exc

        return callback

    def _rejected(self, exc: Rejected, now: float) -> None:
        ok, suppressed = self.logic.limiter.allow(exc.reason, now)
        if ok:
            more = f' (+{suppressed} more since the last report)' if suppressed else ''
            topic = exc.reason.split('.')[0]
            what = 'not published' if topic == 'output' else f'rejected {topic} message'
            self.log.warning(f'{what} ({exc.reason}): {exc.detail}{more}')

    def _clock_s(self) -> float:
        """The node's ROS clock [s] (sim time with use_sim_time): future stamps are judged
        against it."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _on_joint_state(self, msg: JointState) -> None:
        now = time.monotonic()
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
        if out is not None and self.active:
            effort = self.logic.effort_estimate
            if effort is not None:  # first: ~/collision is the time-critical output
                self.effort_io.publish(effort, msg.header.stamp)
            self._publish(out, msg.header.stamp)

    def _on_accelerations(self, msg: Float64MultiArray) -> None:
        now = time.monotonic()
        try:
            self.logic.on_accelerations(msg.data, now)
        except Rejected as exc:
            self._rejected(exc, now)

    def _on_reference(self, msg: JointTrajectory) -> None:
        now = time.monotonic()
        try:
            self.logic.on_reference(msg.joint_names, msg.points, now)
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
        try:
            self.logic.on_description(msg.data)
        except Rejected as exc:
            self.log.error(f'robot_description rejected, keeping the running model: {exc.detail}')
            return
        self._log_model('model built from robot_description')

    # ------------------------------------------------------------------ outputs
    def _publish(self, out, stamp) -> None:
        st = self.logic.settings
        names = list(self.logic.merger.names)  # the model's joint names
        tau = out.tau.tolist()
        if st.publish_feedforward:
            self._pubs['feedforward'].publish(_joint_state(stamp, names, tau))
        if st.publish_effort_command:
            self._pubs['effort_command'].publish(Float64MultiArray(data=tau))
        if st.publish_gravity_compensation:
            self._pubs['gravity'].publish(_joint_state(stamp, names, out.gravity.tolist()))
        if st.publish_mass_matrix and out.mass_matrix is not None:
            self._pubs['mass_matrix'].publish(
                _mass_matrix_msg(len(names), out.mass_matrix.reshape(-1).tolist())
            )

    def _publish_diagnostics(self) -> None:
        if not self.active or self.logic is None:
            return
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        hw = self.logic.model.name if self.logic.model is not None else 'unknown'
        for name, level, message, values in self.logic.diagnostics(time.monotonic()):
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
