"""
A wrist force/torque sensor's tool: its load from the tool frame's motion (one rigid body).

The same Newton-Euler of one body as ``newton_euler_ros.ft_sensor.tool_load`` (doc/equations.md,
"Wrist force/torque sensor"), in scalar arithmetic from the outward recursion's motion of the
tool frame (gravity in ``v̇``, Craig's ``v̇ = a − g``), so ``f = m (g − a_C) = −m v̇_C``.
The tool's row ``S`` is laid out as :data:`~.layout.SENSOR_WIDTH` columns (layout ``S_*``).
"""

from .layout import S_CX
from .layout import S_CY
from .layout import S_CZ
from .layout import S_IXX
from .layout import S_IXY
from .layout import S_IXZ
from .layout import S_IYY
from .layout import S_IYZ
from .layout import S_IZZ
from .layout import S_MASS
from .layout import S_R00
from .layout import S_R01
from .layout import S_R02
from .layout import S_R10
from .layout import S_R11
from .layout import S_R12
from .layout import S_R20
from .layout import S_R21
from .layout import S_R22
from .layout import S_RX
from .layout import S_RY
from .layout import S_RZ
from .signature import inline
from .spatial import cross


@inline
def to_sensor(S, x, y, z):
    """``^TR_Sᵀ v``: tool-frame components to sensor-frame components."""
    return (
        S[S_R00] * x + S[S_R10] * y + S[S_R20] * z,
        S[S_R01] * x + S[S_R11] * y + S[S_R21] * z,
        S[S_R02] * x + S[S_R12] * y + S[S_R22] * z,
    )


@inline
def moved(wx, wy, wz, dx, dy, dz, ax, ay, az, px, py, pz):
    """``v̇ + ω̇ × p + ω × (ω × p)``: the acceleration of a point ``p`` of the body."""
    t1 = cross(dx, dy, dz, px, py, pz)
    t2 = cross(wx, wy, wz, px, py, pz)
    t3 = cross(wx, wy, wz, t2[0], t2[1], t2[2])
    return ax + t1[0] + t3[0], ay + t1[1] + t3[1], az + t1[2] + t3[2]


def sensor_load(S, motion, wrench):
    """
    The tool's wrench on the sensor ``[f; t]`` (sensor axes, about its origin) into ``wrench``.

    ``motion``: the tool frame's ``(ω, ω̇, v̇)`` in its axes, gravity in ``v̇``. In sensor axes
    ``v̇_S = ^TR_Sᵀ v̇_T + ω̇ × r + ω × (ω × r)``, ``v̇_C = v̇_S + ω̇ × c + ω × (ω × c)``;
    ``f = −m v̇_C``, ``t = c × f − (I ω̇ + ω × I ω)``.
    """
    wx, wy, wz = to_sensor(S, motion[0], motion[1], motion[2])
    dx, dy, dz = to_sensor(S, motion[3], motion[4], motion[5])
    ax, ay, az = to_sensor(S, motion[6], motion[7], motion[8])
    ax, ay, az = moved(wx, wy, wz, dx, dy, dz, ax, ay, az, S[S_RX], S[S_RY], S[S_RZ])
    cx, cy, cz = S[S_CX], S[S_CY], S[S_CZ]
    ax, ay, az = moved(wx, wy, wz, dx, dy, dz, ax, ay, az, cx, cy, cz)
    m = S[S_MASS]
    fx, fy, fz = -m * ax, -m * ay, -m * az
    ixx, iyy, izz, ixy, ixz, iyz = S[S_IXX], S[S_IYY], S[S_IZZ], S[S_IXY], S[S_IXZ], S[S_IYZ]
    ix = ixx * wx + ixy * wy + ixz * wz
    iy = ixy * wx + iyy * wy + iyz * wz
    iz = ixz * wx + iyz * wy + izz * wz
    spin = cross(wx, wy, wz, ix, iy, iz)
    moment = cross(cx, cy, cz, fx, fy, fz)
    wrench[0], wrench[1], wrench[2] = fx, fy, fz
    wrench[3] = moment[0] - (ixx * dx + ixy * dy + ixz * dz + spin[0])
    wrench[4] = moment[1] - (ixy * dx + iyy * dy + iyz * dz + spin[1])
    wrench[5] = moment[2] - (ixz * dx + iyz * dy + izz * dz + spin[2])
