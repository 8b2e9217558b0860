"""
The ROS side of the measured-effort pipeline (:mod:`newton_euler_ros.node.effort`).

Publishers ``~/external_torque`` (JointState, effort = r), ``~/external_wrench``
(WrenchStamped in the contact frame), ``~/collision`` (Bool), and the Trigger services
``~/reset_external_torque`` and ``~/estimate_payload``. The estimate sets ``payload.*``
through the node's own parameter path (one atomic set: validated, swapped as one model, seen
on ``/parameter_events``).
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from .entities import publisher
from ..effort import payload_parameters
from ..report import clip
from ...identification.payload import PayloadError

__all__ = ['EffortIO']


class EffortIO:
    """Publishers and services of the effort pipeline of one :class:`InverseDynamicsCore`."""

    def __init__(self, core):
        self.core = core
        node = core.node
        self.pubs = {
            'torque': publisher(node, JointState, '~/external_torque', 10),
            'wrench': publisher(node, WrenchStamped, '~/external_wrench', 10),
            'collision': publisher(node, Bool, '~/collision', 10),
        }
        self.services = [
            node.create_service(Trigger, '~/reset_external_torque', core.locked(self._on_reset)),
            node.create_service(Trigger, '~/estimate_payload', core.locked(self._on_estimate)),
        ]

    def destroy(self) -> None:
        node = self.core.node
        for p in self.pubs.values():
            node.destroy_publisher(p)
        for s in self.services:
            node.destroy_service(s)
        self.pubs, self.services = {}, []

    def publish(self, estimate, stamp) -> None:
        """Publish the three messages of one estimate (``stamp``: the input's header stamp)."""
        logic = self.core.logic
        js = JointState()
        js.header.stamp = stamp
        js.name = list(logic.model.joint_names)
        js.effort = estimate.residual.tolist()
        ws = WrenchStamped()
        ws.header.stamp = stamp
        ws.header.frame_id = logic.settings.effective_contact_frame
        f, n = estimate.wrench[:3].tolist(), estimate.wrench[3:].tolist()
        ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z = f
        ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z = n
        self.pubs['collision'].publish(Bool(data=estimate.collision))
        self.pubs['torque'].publish(js)
        self.pubs['wrench'].publish(ws)

    def _on_reset(self, request, response):
        logic = self.core.logic
        if logic is None or logic.model is None:
            response.success, response.message = False, 'no model yet'
            return response
        logic.effort.reset('service')
        response.success, response.message = True, 'external torque observer re-zeroed'
        return response

    def _on_estimate(self, request, response):
        logic = self.core.logic
        try:
            if logic is None:
                raise PayloadError('node not configured')
            estimate = logic.effort.estimate_payload()
        except PayloadError as exc:
            cond = exc.condition_number
            response.success = False
            response.message = clip(f'refused: {exc.reason} (condition number {cond:.3g})')
            return response
        params = [Parameter(k, value=v) for k, v in payload_parameters(estimate).items()]
        result = self.core.node.set_parameters_atomically(params)
        if not result.successful:
            response.success = False
            response.message = clip(f'estimate not applied: {result.reason}; {estimate.summary()}')
            return response
        response.success = True
        response.message = clip(f'payload set: {estimate.summary()}')
        self.core.log.info(response.message)
        return response
