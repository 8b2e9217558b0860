"""
Section "sensors in the node": what a base IMU and a wrist F/T sensor add per message.

The ROS-free step of the node (``InverseDynamicsLogic``, what the callbacks call after
converting the message) on the Panda, the sensors off and on: a joint state without and with
effort (the observer's step), with a fresh base IMU; one ``~/base_imu`` sample; one
``~/wrench_in`` measurement compensated. Interleaved rounds as the other sections; the ROS
callbacks' message conversion and publishing are not in these figures (``node`` section).
"""

from __future__ import annotations

import itertools

import numpy as np

from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import us

#: [s] the most a sensor may add to the node's per-message cost (its target)
TARGET_ADDED = 20e-6


def _logics():
    """Return the node logic of the Panda: sensors off, base IMU on, F/T sensor on."""
    from newton_euler_ros import configs
    from newton_euler_ros.node import InverseDynamicsLogic
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file

    flat = flatten(load_params_file(configs.config_path('panda')))
    flat.update(state_timeout=3600.0, **{'payload.mass': 1.2, 'payload.com': [0.0, 0.01, 0.05]})
    imu = {'base_imu.enabled': True, 'base_imu.xyz': [0.2, 0.0, 0.1], 'base_imu.rpy': [0.1] * 3}
    ft = {'ft_sensor.enabled': True, 'ft_sensor.xyz': [0.0, 0.0, 0.02]}
    return (
        InverseDynamicsLogic(flat),
        InverseDynamicsLogic({**flat, **imu}),
        InverseDynamicsLogic({**flat, **ft}),
    )


def _cases(logics, dof: int) -> dict:
    off, imu, ft = logics
    names = list(off.model.joint_names)
    rng = np.random.default_rng(3)
    q, qd, effort = (list(x) for x in rng.uniform(-1.0, 1.0, (3, dof)))
    clock = itertools.count(1)

    def now():  # unstamped messages 1 ms apart: the observer's step takes every one
        return 1e-3 * next(clock)

    for k in range(30):  # a settled differentiator: the IMU at 1 kHz, a turning base
        imu.on_imu([0.1, -0.2, 9.81], [0.1, 0.2 + 0.01 * k, -0.1], 0.0, now())
    for lg in logics:
        lg.on_joint_state(names, q, qd, 0.0, now(), effort=effort)
    force, torque = [1.0, -2.0, 12.0], [0.1, 0.2, -0.05]
    return {
        'joint state, sensors off': lambda: off.on_joint_state(names, q, qd, 0.0, now()),
        'joint state, base IMU on': lambda: imu.on_joint_state(names, q, qd, 0.0, now()),
        'joint state + effort, sensors off': lambda: off.on_joint_state(
            names, q, qd, 0.0, now(), effort=effort
        ),
        'joint state + effort, base IMU on': lambda: imu.on_joint_state(
            names, q, qd, 0.0, now(), effort=effort
        ),
        'joint state, F/T sensor on': lambda: ft.on_joint_state(names, q, qd, 0.0, now()),
        '~/base_imu sample': lambda: imu.on_imu(
            [0.1, -0.2, 9.81], [0.1, 0.2, -0.1], 0.0, now()
        ),
        '~/wrench_in measurement': lambda: ft.on_wrench_in(force, torque, '', now()),
    }


#: (row, the case it is compared with: None for a message only the sensor brings)
_ROWS = (
    ('joint state, base IMU on', 'joint state, sensors off'),
    ('joint state + effort, base IMU on', 'joint state + effort, sensors off'),
    ('joint state, F/T sensor on', 'joint state, sensors off'),
    ('~/base_imu sample', None),
    ('~/wrench_in measurement', None),
)


def section_sensors(rep: Report, rounds: int) -> None:
    """Time the node's step with the sensors off and on; the added cost against its target."""
    from newton_euler_ros import dynamics

    dynamics.warmup('control')
    logics = _logics()
    t = interleaved(_cases(logics, logics[0].model.dof), rounds)
    rows = []
    for name, base in _ROWS:
        own = med(t[name])
        added = own - (0.0 if base is None else med(t[base]))
        ok = added <= TARGET_ADDED
        rows.append((name, us(own), '' if base is None else us(med(t[base])), us(added),
                     'PASS' if ok else 'FAIL'))
        rep.target(f'sensors: {name} adds', f'{1e6 * added:.1f} us', '20 us', ok)
    rep.add(
        "The node's ROS-free step on the Panda (µs per message, median of the rounds' best "
        'of 3; a 1.2 kg payload is the tool; the base IMU fresh and turning):', '',
        *table(['message', 'sensors on', 'sensors off', 'added', '≤ 20 µs'], rows), '',
    )
