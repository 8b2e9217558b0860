"""
The ROS side of the measured-effort pipeline (:mod:`newton_euler_ros.node.effort`).

Publishers ``~/external_torque`` (JointState, effort = r), ``~/external_wrench``
(WrenchStamped in the contact frame), ``~/collision`` (Bool), and the Trigger services
``~/reset_external_torque`` and ``~/estimate_payload``. The estimate sets ``payload.*``
through the node's own parameter path (one atomic set: validated, swapped as one model, seen
on ``/parameter_events``). A tree (``robot.tip_links``) has one topic per tip besides,
``~/external_wrench/<tip link>`` (frame_id the tip link; RViz's WrenchStamped display shows
one topic's last message), and ``~/external_wrench`` carries the first tip's.

The three messages go out per joint state with effort, so they are published serialized
(:mod:`.serialized`): the message of the current model and contact frame is
serialized once, and per estimate only its stamp and numbers are overwritten in the bytes.
The three publishes cost 26.6 us as messages (building them is most of it) and about 5 us
this way (measured in one process; the rmw's serialization of the same message is used, so
subscribers receive exactly the message they would otherwise). An output without a
subscriber is skipped (:class:`.entities.Audience`).
"""

from __future__ import annotations

import copy
import re
import time

from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from .entities import Audience
from .entities import publisher
from .entities import SERVICE_QOS
from .serialized import joint_state_template
from .serialized import placeholders
from .serialized import SerializedTemplate
from .serialized import STAMP_FIELD
from .serialized import stamped
from ..report import clip
from ...identification.payload import NoPayload
from ...identification.payload import payload_parameters
from ...identification.payload import PayloadError

__all__ = ['EffortIO', 'wrench_template', 'tip_topic']


#: characters of a tip link's name kept in its topic's name
TIP_TOKEN_CHARS = 100


def tip_topic(tip: str) -> str:
    """
    ``~/external_wrench/<tip>``: a tip's topic (characters a ROS name refuses become _).

    At most :data:`TIP_TOKEN_CHARS` characters of the name: a topic name over 255 characters
    in all is refused when the publisher is created.
    """
    token = re.sub(r'[^A-Za-z0-9_]', '_', tip[:TIP_TOKEN_CHARS])
    return '~/external_wrench/' + (token if token[:1].isalpha() else 'tip_' + token)


def wrench_template(frame_id: str) -> SerializedTemplate:
    """``~/external_wrench``: WrenchStamped in ``frame_id``, force then torque."""
    ws = stamped(WrenchStamped())
    ws.header.frame_id = frame_id
    values = placeholders(6)
    f, n = tuple(values[:3]), tuple(values[3:])
    ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z = f
    ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z = n
    return SerializedTemplate(ws, {'stamp': STAMP_FIELD, 'values': ('6d', f + n)})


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
        tips = tuple(core.logic.settings.tip_links) if core.logic is not None else ()
        self.tips = tips if len(tips) > 1 else ()  # a tree's: one more topic per tip
        topics = set()
        for tip in self.tips:  # two names made the same (left-tool, left_tool): one more _
            topic = tip_topic(tip)
            while topic in topics:
                topic += '_'
            topics.add(topic)
            self.pubs['wrench/' + tip] = publisher(node, WrenchStamped, topic, 10)
        self.audience = Audience(self.pubs)
        self.services = [
            node.create_service(
                Trigger, '~/reset_external_torque', core.locked(self._on_reset),
                qos_profile=SERVICE_QOS,
            ),
            # not under the lock: it takes the lock only to copy the window (see _on_estimate)
            node.create_service(
                Trigger, '~/estimate_payload', self._on_estimate, qos_profile=SERVICE_QOS
            ),
        ]
        self._flags = {v: serialize_message(Bool(data=v)) for v in (False, True)}
        self._templates = (None, None, None)  # (key, torque, wrench)

    def destroy(self) -> None:
        node = self.core.node
        for p in self.pubs.values():
            node.destroy_publisher(p)
        for s in self.services:
            node.destroy_service(s)
        self.pubs, self.services = {}, []

    def _current(self):
        """Return the templates of the model and contact frame (``None``: publish messages)."""
        logic = self.core.logic
        key = (logic.model.joint_names, logic.settings.effective_contact_frame)
        if self._templates[0] != key:
            try:
                frames = self._frames(key[1])
                self._templates = (
                    key, joint_state_template(key[0]), [wrench_template(f) for f in frames]
                )
            except ValueError:
                self._templates = (key, None, None)
        wrenches = self._templates[2]
        return self._templates[1], None if wrenches is None else wrenches[0], wrenches

    def _frames(self, contact_frame: str) -> list:
        """Return the frame of ``~/external_wrench``, then a tree's tips' (their topics)."""
        return [self.tips[0], *self.tips] if self.tips else [contact_frame]

    def publish(self, estimate, stamp, now: float | None = None) -> None:
        """
        Publish the three messages of one estimate (``stamp``: the input's header stamp).

        ``now``: ``time.monotonic()`` of the caller, for the subscriber counts' refresh.
        """
        listened = self.audience
        listened.refresh(time.monotonic() if now is None else now)
        if not listened.any:  # nothing more to do (11 us per message in the node otherwise)
            return
        torque, wrench, wrenches = self._current()
        if torque is None:
            self._publish_messages(estimate, stamp)
            return
        sec, nanosec = stamp.sec, stamp.nanosec
        if listened['collision']:
            self.pubs['collision'].publish(self._flags[bool(estimate.collision)])
        if listened['torque']:
            torque.write('stamp', sec, nanosec)
            torque.write('values', *estimate.residual.tolist())
            self.pubs['torque'].publish(torque.serialized())
        if listened['wrench']:
            wrench.write('stamp', sec, nanosec)
            values = estimate.wrench  # a tree's: 6 per tip, the first tip's first
            wrench.write('values', *(values[:6] if self.tips else values).tolist())
            self.pubs['wrench'].publish(wrench.serialized())
        if self.tips:
            self._publish_tips(estimate.wrench, wrenches, sec, nanosec)

    def _publish_tips(self, values, templates, sec: int, nanosec: int) -> None:
        """Publish a tree's ``~/external_wrench/<tip>`` topics (6 values per tip)."""
        for t, tip in enumerate(self.tips):
            key = 'wrench/' + tip
            if not self.audience[key] or values.shape[0] < 6 * t + 6:
                continue
            template = templates[t + 1]
            template.write('stamp', sec, nanosec)
            template.write('values', *values[6 * t:6 * t + 6].tolist())
            self.pubs[key].publish(template.serialized())

    def _publish_messages(self, estimate, stamp) -> None:
        logic = self.core.logic
        js = JointState()
        js.header.stamp = stamp
        js.name = list(logic.model.joint_names)
        js.effort = estimate.residual.tolist()
        frames = self._frames(logic.settings.effective_contact_frame)
        messages = {'collision': Bool(data=estimate.collision), 'torque': js}
        for t, key in enumerate(['wrench'] + ['wrench/' + tip for tip in self.tips]):
            ws = WrenchStamped()
            ws.header.stamp = stamp
            ws.header.frame_id = frames[t]
            o = 6 * max(t - 1, 0)  # the first tip's on ~/external_wrench and on its own
            f, n = estimate.wrench[o:o + 3].tolist(), estimate.wrench[o + 3:o + 6].tolist()
            ws.wrench.force.x, ws.wrench.force.y, ws.wrench.force.z = f
            ws.wrench.torque.x, ws.wrench.torque.y, ws.wrench.torque.z = n
            messages[key] = ws
        for key, msg in messages.items():
            if self.audience[key]:
                self.pubs[key].publish(msg)

    def flush(self, now: float) -> None:
        """
        Publish ``~/collision: false`` once when the observer has just stopped.

        ``now``: ``time.monotonic()``. Called per joint state without an estimate and by the
        diagnostics timer (all input stopped): :meth:`~..effort.EffortPipeline.poll`.
        """
        logic = self.core.logic
        if logic is not None and logic.effort.poll(now) and self.core.active:
            self.pubs['collision'].publish(self._flags[False])

    def _on_reset(self, request, response):
        logic = self.core.logic
        if logic is None or logic.model is None:
            response.success, response.message = False, 'no model yet'
            return response
        logic.effort.reset('service')
        response.success, response.message = True, 'external torque observer re-zeroed'
        return response

    def _on_estimate(self, request, response):
        """
        Estimate on a copy of the window, then set ``payload.*`` through the parameter path.

        Only the copy holds the node's lock (about a millisecond): the estimate (seconds on a
        cold kernel cache) and the parameter set's model rebuild (53-157 ms measured) run while
        the control path keeps answering; the set swaps the new model in as one assignment.
        """
        with self.core.lock:
            logic = self.core.logic
            effort = None if logic is None else _detached(logic.effort)
            link = '' if logic is None else logic.flat.get('payload.link', '')
        try:
            if effort is None:
                raise PayloadError('node not configured')
            estimate = effort.estimate_payload(link)
        except NoPayload as exc:  # nothing to apply: the noise of a zero mass is no payload
            response.success = False
            response.message = clip(f'{exc.reason}; payload.* unchanged')
            return response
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


def _detached(effort):
    """
    Return a copy of the effort pipeline ``effort`` that the control path no longer writes.

    A shallow copy with its own copy of the payload window's samples and ring state: what the
    estimate reads stays one consistent window while new samples go into the original.
    """
    if getattr(effort, 'window', None) is None:  # no model yet: nothing to copy
        return effort
    mine = copy.copy(effort)
    window = mine.window = copy.copy(effort.window)
    window.data, window.ring = effort.window.data.copy(), effort.window.ring.copy()
    return mine
