"""
The ROS plumbing shared by the plain and the lifecycle node: :class:`InverseDynamicsCore`.

Messages and parameters go into :class:`~newton_euler_ros.node.logic.InverseDynamicsLogic`
(ROS-free: model, validation, statistics); its results become messages. The core composes
:class:`~.parameters_io.ParameterIO` (declaring the parameters, answering their set
callbacks), :class:`~.outputs.Outputs` (publishers and output messages) and
:class:`~.effort_io.EffortIO` (the measured-effort pipeline); it owns the subscriptions, the
lifecycle and the lock. Topics, parameters, units and frames: ``doc/node.md``.
"""

from __future__ import annotations

import threading
import time

from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import qos_profile_sensor_data
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from .effort_io import EffortIO
from .entities import subscription
from .hot_path import HotPath
from .hot_path import SameNode
from .outputs import Outputs
from .parameters_io import as_declared_types
from .parameters_io import descriptor
from .parameters_io import ParameterIO
from .sensors_io import SensorsIO
from ..backend_switch import BackendSwitch
from ..command_watch import CommandWatch
from ..command_watch import Watchdog
from ..diagnostics import RateLimiter
from ..inputs import Rejected
from ..logic import InverseDynamicsLogic
from ..memory import large
from ..memory import release_free_memory
from ..report import clip
from ..report import clip_items
from ..report import ITEM_CHARS
from ..stack import input_warnings
from ..stack import InputEdges
from ... import dynamics
from ...model import ModelError

#: ``descriptor`` lives in :mod:`.parameters_io`, and is still importable from here
__all__ = ['InverseDynamicsCore', 'MODEL_LINES', 'NODE_NAME', 'descriptor']

NODE_NAME = 'inverse_dynamics'
#: seconds between checks for a stale state (zero command): adds at most this to state_timeout
_STALE_CHECK_PERIOD = 0.02
#: JointStates taken after the one the executor handed over: bounded, so that a burst does not
#: keep the thread from its next wait (a closing node, a destroyed subscription)
_QUEUED_PER_WAKEUP = 8
#: seconds between two console warnings of one kind (a trajectory while there is no model)
_INPUT_WARNING_PERIOD = 5.0
#: model warnings / notes logged at most (the rest: in /diagnostics, also bounded)
MODEL_LINES = 20


def _stamp_s(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def _deserialize_reference(raw: bytes) -> JointTrajectory:
    return deserialize_message(raw, JointTrajectory)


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
        self.outputs = Outputs(self)
        self._timer = None
        self._joint_state_sub = None
        self._description_sub = None
        #: callbacks run on two threads (see hot_path): one at a time, never mid-change
        self.lock = threading.RLock()
        self.hot = HotPath(node) if isinstance(node, Node) else SameNode(node)
        self.effort_io: EffortIO | None = None
        self.sensors_io: SensorsIO | None = None
        self.callback_error: Exception | None = None
        #: torque and zero commands: their own lock, and a thread of their own for the stale
        #: check, so a stall of the main lock (a rebuild, a payload estimate) still ends in the
        #: zero command on time (command_watch)
        self.commands = CommandWatch()
        real = isinstance(node, Node)  # not a stand-in node (tests): no thread for it
        self._watchdog = Watchdog(_STALE_CHECK_PERIOD, self.check_stale) if real else None
        #: plain dynamics at once, compiled when ready (a stand-in node: compiled, as before)
        self.backend = BackendSwitch(self.lock, self.log.info, self.log.warning) if real else None
        self.warn_limiter = RateLimiter(_INPUT_WARNING_PERIOD)
        self.input_edges, self._edges_of = InputEdges(), None
        #: robot.* and fixed settings are read-only parameters (the lifecycle node: False,
        #: they may change while it is unconfigured; the callback refuses them once configured)
        self.structure_read_only = structure_read_only
        self.busy = False  # a callback of this node is running (a signal aborts it)
        self.stopping = False  # a signal came (set by the handler in spin.py)
        self.trim_pending = False  # a large message was freed: release memory on the timer
        self.parameters = ParameterIO(self)  # declares every parameter
        node.add_pre_set_parameters_callback(as_declared_types)
        node.add_on_set_parameters_callback(self._abortable(self.parameters.on_set))
        node.add_post_set_parameters_callback(self.locked(self.parameters.post_set))

    @property
    def flat(self) -> dict:
        """Return the flat parameters the model is built from (:attr:`.ParameterIO.flat`)."""
        return self.parameters.flat

    @property
    def default_robot(self) -> str | None:
        """Return the default robot's file when no robot.* parameter was given, else None."""
        return self.parameters.default_robot

    def publish_joint_order(self) -> None:
        """``robot.joints`` = the model's joint order, read-only, whatever the source."""
        model = self.logic.model if self.logic is not None else None
        if model is not None:
            self.parameters.publish_joint_order(model)

    def close(self) -> None:
        """Stop the control-path and stale-check threads; ``destroy_node`` calls this first."""
        if self._watchdog is not None:
            self._watchdog.stop()
        if self.backend is not None:
            self.backend.stop()  # the compiling child with it
        self.hot.close()

    def locked(self, fn):
        """``fn`` under the core's lock (service and parameter callbacks)."""

        def callback(*args):
            with self.lock:
                return fn(*args)

        return callback

    # ------------------------------------------------------------------ lifecycle
    def configure(self, *, wait_for_description: bool = False) -> str | None:
        """
        Build the model and the ROS entities; returns an error text (nothing created) or None.

        ``wait_for_description`` (lifecycle configure): with the robot_description topic, wait
        up to ``robot_description_timeout`` for a valid description, else fail.
        """
        with self.lock:
            error = self._configure(wait_for_description)
        if self.backend is not None and error is None:
            self.backend.release()  # the compiled kernels may load now
        return error

    def _configure(self, wait_for_description: bool) -> str | None:
        if self.backend is not None:
            self.backend.start()  # before the model: nothing waits for a compile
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
        self.outputs.create()
        self._timer = node.create_timer(st.diagnostics_period, self._cb(self._publish_diagnostics))
        self.effort_io = EffortIO(self)
        self.sensors_io = SensorsIO(self)  # base IMU, F/T sensor (when enabled)
        if self.backend is None:
            # the control path's compiled kernels (cached on disk) now, not on the first
            # control message; the others (services, offline tools) load at their first call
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
                pubs, self.logic = self.outputs.detach(), None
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
            if self.sensors_io is not None:
                self.sensors_io.destroy()
            self._subs, self._timer, self._joint_state_sub = [], None, None
            self.effort_io = self.sensors_io = None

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

    def callback(self, fn):
        """Return ``fn`` as a locked executor callback of this node (:meth:`_cb`)."""
        return self._cb(fn)

    def rejected(self, exc: Rejected, now: float) -> None:
        """Log a rejected input at most once a second per reason (:meth:`_rejected`)."""
        self._rejected(exc, now)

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
            self.outputs.publish(out, msg.header.stamp)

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
            self.outputs.publish_trajectory(out)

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
            self.outputs.send_zero(logic)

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
        self.outputs.publish_diagnostics(self._input_values)

    def _publish(self, out, stamp) -> None:
        """Publish the outputs of one JointState (:meth:`.Outputs.publish`)."""
        self.outputs.publish(out, stamp)
