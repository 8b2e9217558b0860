"""
Hypothesis strategies: random valid robots (1 to 12 joints) and states.

Robots are described by random placements (``Joint`` objects), random modified DH or random
standard DH rows; masses in [0.1, 10] kg, physically valid inertias ``R diag(I1, I2, I3) Rᵀ``
with the principal moments meeting the triangle inequality, random com, tool frame, gravity,
payload and friction.
"""

import math
import os

from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
from newton_euler_ros.model import Joint
from newton_euler_ros.model import RobotModel
from newton_euler_ros.transforms import rot_x
from newton_euler_ros.transforms import rot_y
from newton_euler_ros.transforms import rot_z
import numpy as np

#: NER_HYPOTHESIS_EXAMPLES=1000 for a longer search; no example database (no .hypothesis/ folder)
SETTINGS = settings(
    max_examples=int(os.environ.get('NER_HYPOTHESIS_EXAMPLES', '40')),
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

unit = st.floats(-1.0, 1.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
length = st.floats(-0.6, 0.6, allow_nan=False)


@st.composite
def rotations(draw):
    return rot_z(draw(angle)) @ rot_y(draw(angle)) @ rot_x(draw(angle))


@st.composite
def inertias(draw):
    """R diag(a, b, c) Rᵀ with a, b >= 1e-3 and |a − b| <= c <= a + b (triangle inequality)."""
    a = draw(st.floats(1e-3, 0.5))
    b = draw(st.floats(1e-3, 0.5))
    c = abs(a - b) + draw(st.floats(0.0, 1.0)) * (a + b - abs(a - b))
    c = max(c, 1e-3)
    r = draw(rotations())
    return r @ np.diag([a, b, c]) @ r.T


@st.composite
def links(draw):
    return {
        'mass': draw(st.floats(0.1, 10.0)),
        'com': [draw(length) for _ in range(3)],
        'inertia': draw(inertias()),
        'type': draw(st.sampled_from(['revolute', 'revolute', 'prismatic'])),
    }


def _six(t):
    return [
        float(t[0, 0]),
        float(t[1, 1]),
        float(t[2, 2]),
        float(t[0, 1]),
        float(t[0, 2]),
        float(t[1, 2]),
    ]


@st.composite
def robots(draw, max_joints=12):
    n = draw(st.integers(1, max_joints))
    kind = draw(st.sampled_from(['placement', 'modified', 'standard']))
    bodies = [draw(links()) for _ in range(n)]
    names = [f'j{i}' for i in range(n)]
    gravity = [draw(st.floats(-10.0, 10.0)) for _ in range(3)]
    if kind == 'placement':
        joints = tuple(
            Joint(
                name,
                b['type'],
                draw(rotations()),
                [draw(length) for _ in range(3)],
                b['mass'],
                b['com'],
                b['inertia'],
            )
            for name, b in zip(names, bodies)
        )
        model = RobotModel(
            joints=joints,
            tool_rotation=draw(rotations()),
            tool_translation=[draw(length) for _ in range(3)],
            gravity=gravity,
        )
    else:
        robot = {
            'convention': kind,
            'joints': names,
            'gravity': gravity,
            'tool': {
                'xyz': [draw(length) for _ in range(3)],
                'rpy': [draw(angle) for _ in range(3)],
            },
        }
        for name, b in zip(names, bodies):
            robot[name] = {
                'type': b['type'],
                'a': draw(length),
                'alpha': draw(angle),
                'd': draw(length),
                'theta': draw(angle),
                'mass': b['mass'],
                'com': b['com'],
                'inertia': _six(b['inertia']),
            }
        model = RobotModel.from_parameters({'robot': robot})
    if draw(st.booleans()):
        model = model.with_payload(
            mass=draw(st.floats(0.0, 5.0)),
            com=[draw(length) for _ in range(3)],
            inertia=_six(draw(inertias())),
        )
    if draw(st.booleans()):
        model = model.with_friction(
            viscous=[draw(st.floats(0.0, 2.0)) for _ in range(n)],
            coulomb=[draw(st.floats(0.0, 2.0)) for _ in range(n)],
            static=[draw(st.floats(0.0, 3.0)) for _ in range(n)],
            velocity_threshold=draw(st.floats(1e-4, 0.1)),
        )
    return model


@st.composite
def robot_and_state(draw, max_joints=12):
    model = draw(robots(max_joints))
    n = model.dof
    vec = lambda lo, hi: np.array([draw(st.floats(lo, hi)) for _ in range(n)])  # noqa: E731
    return model, vec(-math.pi, math.pi), vec(-3.0, 3.0), vec(-5.0, 5.0)
