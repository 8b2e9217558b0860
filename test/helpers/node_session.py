"""
The shared inverse-dynamics node of the real-DDS node tests, and its closed forms.

One node process on planar_rr (params file + ``-p`` overrides) serves most tests of a test
module (``ros_node``, ``ros`` and ``fresh_ros`` in ``test/ros/conftest.py``). Before each test
the ``ros`` fixture waits until every latched input of earlier tests has expired
(state_timeout 0.4 s) and restores the runtime parameters (:data:`BASELINE`), so the tests run
in any order.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from helpers import CONFIG_DIR
from helpers.ros import finish_after
from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import stamp_of
from helpers.ros import unique_name
from helpers.worked_example import closed_G
from helpers.worked_example import closed_M
from helpers.worked_example import closed_tau
from newton_euler_ros.model import RobotModel
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
from newton_euler_ros.parameters import nest
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

TIMEOUT = 0.4
M2 = 2.5  # -p robot.joint2.mass:=2.5 (the file says 1.5)
VISCOUS = [0.5, 0.25]  # -p friction.viscous:=[0.5,0.25] (the file says zeros)
NAMES = ['joint1', 'joint2']


def closed_form(q, qd, qdd, m2=M2):
    """
    Return the worked example (doc/equations.md §10) plus viscous friction.

    Planar RR, point masses: (tau, G, M) for the node started with ``-p robot.joint2.mass`` /
    ``friction.viscous``.
    """
    tau = closed_tau(q, qd, qdd, m2=m2) + np.array(VISCOUS) * np.asarray(qd)
    return tau, closed_G(q, m2=m2), closed_M(q, m2=m2)


def library_model():
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))
    flat['robot.joint2.mass'] = M2
    flat['friction.viscous'] = VISCOUS
    return RobotModel.from_parameters(nest(flat))


def wrench_message(force, torque=(0.0, 0.0, 0.0), frame=''):
    """Return a WrenchStamped of ``force`` [N] and ``torque`` [N·m] in ``frame``."""
    w = WrenchStamped()
    w.header.frame_id = frame
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = force
    w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = torque
    return w


def _level(level) -> int:
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


class Session:

    def __init__(self, probe, proc, name):
        self.probe, self.proc, self.name = probe, proc, name
        self.stamp = 1000.0
        self.model = library_model()

    def topic(self, t):
        return f'/{self.name}/{t}'

    def next_stamp(self):
        self.stamp += 0.01
        return self.stamp

    def output_for(self, topic, stamp, timeout=3.0):
        got = []

        def find():
            got[:] = [
                m
                for m in self.probe.received[self.topic(topic)]
                if abs(stamp_of(m) - stamp) < 1e-9
            ]
            return bool(got)

        self.probe.wait_for(find, timeout)
        return got[0] if got else None

    def send_state(
        self, names, q, qd=None, *, accel=None, expect=None, resend=None, timeout=3.0
    ):
        """
        Publish (accelerations, then) a JointState; return the feedforward for it or None.

        With ``expect`` (torques an input published just before must produce: the node takes
        each topic when it arrives, in no order across topics), publish fresh states until
        the feed-forward equals ``expect`` or 5 s pass, and return the last one. ``resend``
        (a callable) publishes that input again before each state: the first message of a
        new publisher can be lost while discovery completes, although it is matched.
        """
        if accel is not None:
            self.probe.publish(
                self.topic('desired_accelerations'),
                Float64MultiArray(data=list(map(float, accel))),
            )
            self.probe.spin_for(0.05)
        end = time.monotonic() + 5.0
        while True:
            if resend is not None:
                resend()
                self.probe.spin_for(0.02)
            stamp = self.next_stamp()
            self.probe.publish(self.topic('joint_states'), joint_state(names, q, qd, stamp))
            ff = self.output_for('feedforward', stamp, timeout)
            if expect is None or time.monotonic() > end:
                return stamp, ff
            if ff is not None and np.allclose(ff.effort, expect, rtol=0, atol=1e-9):
                return stamp, ff

    def warm_up(self, timeout: float = 20.0) -> None:
        """
        Publish states until one is answered (20 s at most).

        A fresh node answers its first states late (first calls, discovery), later than the
        0.4 s a latched input stays fresh.
        """
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            _, ff = self.send_state(NAMES, [0.0, 0.0], [0.0, 0.0], timeout=0.5)
            if ff is not None:
                return
        raise AssertionError('the node answered no state: ' + self.proc.output()[-2000:])

    def latest_diagnostics(self, after: float, timeout=3.0):
        """
        Return a DiagnosticArray from our node received after monotonic time ``after``.

        As {short status name: (level, message, {key: value})}.
        """
        box = []

        def find():
            for t, m in reversed(self.probe.received['/diagnostics_t']):
                if t > after and any(s.name.startswith(self.name + ':') for s in m.status):
                    box[:] = [m]
                    return True
            return False

        assert self.probe.wait_for(find, timeout), 'no diagnostics'
        return {
            s.name.split(': ', 1)[1]: (
                _level(s.level),
                s.message,
                {kv.key: kv.value for kv in s.values},
            )
            for s in box[0].status
            if s.name.startswith(self.name + ':')
        }


def start_session():
    """Start the planar_rr node and its probe; wait until they are connected."""
    name = unique_name('idn')
    probe = Probe(unique_name('probe'))  # first: nothing can fail between node start and try
    proc = NodeProcess.inverse_dynamics(
        name,
        CONFIG_DIR / 'planar_rr.yaml',
        (
            f'robot.joint2.mass:={M2}',
            'friction.viscous:=[0.5, 0.25]',
            f'state_timeout:={TIMEOUT}',
            'diagnostics_period:=0.2',
        ),
    )
    s = Session(probe, proc, name)
    try:
        for t, typ in (
            ('feedforward', JointState),
            ('effort_command', Float64MultiArray),
            ('gravity_compensation', JointState),
            ('mass_matrix', Float64MultiArray),
        ):
            probe.subscribe(s.topic(t), typ)
        probe.node.create_subscription(
            DiagnosticArray,
            '/diagnostics',
            lambda m: probe.received['/diagnostics_t'].append((time.monotonic(), m)),
            50,
        )
        assert proc.wait_for_output('ready', 30), proc.output()
        assert probe.wait_connected(
            s.topic('joint_states'), JointState
        ), 'node never subscribed joint_states'
        assert probe.wait_connected(s.topic('desired_accelerations'), Float64MultiArray)
        assert probe.wait_for(
            lambda: probe.node.count_subscribers(s.topic('feedforward')) >= 0
            and probe.node.count_publishers(s.topic('feedforward')) > 0,
            10,
        )
    except BaseException:
        finish_after(proc, probe)
        raise
    return s


def end_session(s):
    rc, out = finish_after(s.proc, s.probe)
    assert rc == 0, out
    assert 'Traceback' not in out, out


#: the runtime parameters the tests may change, at their start values
BASELINE = {'payload.mass': 0.0, 'payload.com': [0.0, 0.0, 0.0], 'friction.viscous': VISCOUS,
            'contact.force': [0.0, 0.0, 0.0], 'contact.torque': [0.0, 0.0, 0.0]}
