"""
The ROS side of the base IMU and the wrist F/T sensor (:mod:`..base_imu`, :mod:`..ft_input`).

``base_imu.enabled``: the subscription ``~/base_imu`` (``sensor_msgs/Imu``). ``ft_sensor.enabled``:
the subscription ``~/wrench_in`` (``geometry_msgs/WrenchStamped``), the publisher
``~/wrench_compensated`` (sensor frame, the input's stamp) and the Trigger service
``~/bias_ft_sensor``. Both subscriptions take the sensor_data QoS (best effort, depth 5: a
reliable publisher reaches it too). Every decision is the ROS-free logic's; a rejected message
is logged at most once per second per reason and counted in ``/diagnostics``.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger

from .entities import publisher
from .entities import SERVICE_QOS
from .entities import subscription
from ..inputs import Rejected
from ..report import clip

__all__ = ['SensorsIO']


def _stamp_s(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class SensorsIO:
    """Subscriptions, publisher and service of the sensors of one :class:`InverseDynamicsCore`."""

    def __init__(self, core):
        self.core = core
        node = core.node
        st = core.logic.settings
        self.subs, self.pubs, self.services = [], {}, []
        if st.imu_enabled:
            self.subs.append(
                subscription(
                    node, Imu, '~/base_imu', core.callback(self._on_imu), qos_profile_sensor_data
                )
            )
        if st.ft_enabled:
            self.subs.append(
                subscription(
                    node, WrenchStamped, '~/wrench_in', core.callback(self._on_wrench),
                    qos_profile_sensor_data,
                )
            )
            self.pubs['wrench'] = publisher(node, WrenchStamped, '~/wrench_compensated', 10)
            self.services.append(
                node.create_service(
                    Trigger, '~/bias_ft_sensor', core.locked(self._on_bias),
                    qos_profile=SERVICE_QOS,
                )
            )

    def destroy(self) -> None:
        node = self.core.node
        for s in self.subs:
            node.destroy_subscription(s)
        for p in self.pubs.values():
            node.destroy_publisher(p)
        for s in self.services:
            node.destroy_service(s)
        self.subs, self.pubs, self.services = [], {}, []

    def _on_imu(self, msg: Imu) -> None:
        now = time.monotonic()
        a, w = msg.linear_acceleration, msg.angular_velocity
        try:
            self.core.logic.on_imu(
                (a.x, a.y, a.z), (w.x, w.y, w.z), _stamp_s(msg.header.stamp), now
            )
        except Rejected as exc:
            self.core.rejected(exc, now)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        now = time.monotonic()
        f, t = msg.wrench.force, msg.wrench.torque
        try:
            out = self.core.logic.on_wrench_in(
                (f.x, f.y, f.z), (t.x, t.y, t.z), msg.header.frame_id, now
            )
        except Rejected as exc:
            self.core.rejected(exc, now)
            return
        if out is None or not self.core.active:
            return
        ws = WrenchStamped()
        ws.header.stamp = msg.header.stamp
        ws.header.frame_id = self.core.logic.settings.ft_frame_id
        fx, fy, fz, tx, ty, tz = out.tolist()
        ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z = fx, fy, fz
        ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z = tx, ty, tz
        self.pubs['wrench'].publish(ws)

    def _on_bias(self, request, response):
        logic = self.core.logic
        if logic is None:
            response.success, response.message = False, 'node not configured'
            return response
        try:
            response.message = clip(logic.bias_ft_sensor(time.monotonic()))
            response.success = True
            self.core.log.info(f'~/bias_ft_sensor: {response.message}')
        except Rejected as exc:
            response.success = False
            response.message = clip(f'refused ({exc.reason}): {exc.detail}')
        return response
