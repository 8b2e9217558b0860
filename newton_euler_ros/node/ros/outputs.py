"""
The publishers of one :class:`~newton_euler_ros.node.ros.core.InverseDynamicsCore`.

``~/feedforward``, ``~/effort_command``, ``~/gravity_compensation``, ``~/mass_matrix``,
``~/trajectory_out`` and ``/diagnostics`` (the effort pipeline's outputs:
:mod:`.effort_io`). The four per-joint-state outputs go out serialized (:mod:`.serialized`:
the message of the current model is serialized once, then only its stamp and numbers are
overwritten), or as messages when the model cannot be serialized that way; an output without
a subscriber is skipped (:class:`.entities.Audience`). Torque commands go through the core's
:class:`~newton_euler_ros.node.command_watch.CommandWatch`, so a zero command and a torque
command never interleave.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory

from .entities import Audience
from .entities import publish_large
from .entities import publisher
from .serialized import array_template
from .serialized import joint_state_template

__all__ = ['Outputs']

_LEVELS = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.WARN, 2: DiagnosticStatus.ERROR}
#: the outputs published per joint state (the audience: skipped without a subscriber)
_PER_STATE = ('feedforward', 'effort_command', 'gravity', 'mass_matrix')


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


class Outputs:
    """
    Publishers and output messages of a core (created by ``configure``, gone at cleanup).

    Reads ``core.node``, ``core.logic``, ``core.active`` and ``core.commands``.
    """

    def __init__(self, core):
        self.core = core
        self.pubs: dict = {}
        self.audience = Audience({})
        self._templates = (None, None)  # (model joints and command length, templates)

    def create(self) -> None:
        """Create the publishers (configure)."""
        node = self.core.node
        self.pubs = {
            'feedforward': publisher(node, JointState, '~/feedforward', 10),
            'effort_command': publisher(node, Float64MultiArray, '~/effort_command', 10),
            'gravity': publisher(node, JointState, '~/gravity_compensation', 10),
            'mass_matrix': publisher(node, Float64MultiArray, '~/mass_matrix', 10),
            'diagnostics': publisher(node, DiagnosticArray, '/diagnostics', 10),
            'trajectory': publisher(node, JointTrajectory, '~/trajectory_out', 10),
        }
        self.audience = Audience({key: self.pubs[key] for key in _PER_STATE})

    def detach(self) -> dict:
        """Return the publishers (for the caller to destroy); nothing is published after."""
        pubs, self.pubs = self.pubs, {}
        return pubs

    def send_zero(self, logic) -> None:
        """Publish one all-zero ``~/effort_command`` (under the commands' lock)."""
        pub = self.pubs.get('effort_command')
        if pub is not None:
            pub.publish(Float64MultiArray(data=logic.zero_command()))

    def publish_trajectory(self, raw: bytes) -> None:
        """Publish an annotated trajectory (serialized)."""
        publish_large(self.pubs['trajectory'], raw)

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

    def publish(self, out, stamp) -> None:
        """Publish the outputs of one JointState that are on and have a subscriber."""
        logic = self.core.logic
        st = logic.settings
        self.audience.refresh(time.monotonic())
        names = logic.merger.names  # the model's joint names
        command = logic.command(out.tau)
        templates = self._output_templates(names, len(command))
        if templates is None:
            self._publish_messages(out, stamp, list(names), command)
            return
        stamp = (stamp.sec, stamp.nanosec)
        if st.publish_feedforward:
            self._send('feedforward', templates, out.tau, stamp)
        if st.publish_effort_command:
            self.core.commands.command(
                self._commanding, lambda: self._send('effort_command', templates, command)
            )
        if st.publish_gravity_compensation:
            self._send('gravity', templates, out.gravity, stamp)
        if st.publish_mass_matrix and out.mass_matrix is not None:
            self._send('mass_matrix', templates, out.mass_matrix.reshape(-1))

    def _commanding(self) -> bool:
        """Tell whether a torque command may go out now (under the commands' lock)."""
        return self.core.active and self.core.logic is not None

    def _send(self, key: str, templates: dict, values, stamp=None) -> None:
        if not self.audience[key]:
            return
        template = templates[key]
        if stamp is not None:
            template.write('stamp', *stamp)
        template.write_array('values', values)
        self.pubs[key].publish(template.serialized())

    def _publish_messages(self, out, stamp, names: list, command) -> None:
        st, listened = self.core.logic.settings, self.audience
        if st.publish_feedforward and listened['feedforward']:
            self.pubs['feedforward'].publish(_joint_state(stamp, names, out.tau.tolist()))
        if st.publish_effort_command:
            msg = Float64MultiArray(data=command.tolist())
            pub = self.pubs['effort_command'] if listened['effort_command'] else None
            self.core.commands.command(self._commanding, lambda: pub and pub.publish(msg))
        if st.publish_gravity_compensation and listened['gravity']:
            self.pubs['gravity'].publish(_joint_state(stamp, names, out.gravity.tolist()))
        if st.publish_mass_matrix and out.mass_matrix is not None and listened['mass_matrix']:
            self.pubs['mass_matrix'].publish(
                _mass_matrix_msg(len(names), out.mass_matrix.reshape(-1).tolist())
            )

    def publish_diagnostics(self, input_values) -> None:
        """Publish ``/diagnostics``: the logic's statuses, ``input_values()`` added to input."""
        node, logic = self.core.node, self.core.logic
        arr = DiagnosticArray()
        arr.header.stamp = node.get_clock().now().to_msg()
        hw = logic.model.name if logic.model is not None else 'unknown'
        for name, level, message, values in logic.diagnostics(time.monotonic()):
            if name == 'input':
                values = {**values, **input_values()}
            arr.status.append(
                DiagnosticStatus(
                    level=_LEVELS[level],
                    name=f'{node.get_name()}: {name}',
                    message=message,
                    hardware_id=hw,
                    values=[KeyValue(key=k, value=v) for k, v in values.items()],
                )
            )
        self.pubs['diagnostics'].publish(arr)
