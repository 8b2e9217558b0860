"""
The compiled single-call entry points of the dynamics functions.

Each checks its inputs' lengths and values, computes ``cos``/``sin`` and makes one kernel call
into a caller-allocated output; False (or NaN) when a check fails, and the caller then runs its
own checks, which name the argument and the joint. Their signatures are stated with
:func:`~newton_euler_ros._kernels.signature.entry`.
"""

import math

import numpy as np

from .coriolis_energy import coriolis
from .coriolis_energy import kinetic_energy
from .kinematics import forward_kinematics
from .kinematics import jacobian
from .kinematics import jacobian_columns
from .kinematics import jacobian_to_tool
from .layout import A0_X
from .layout import A0_Y
from .layout import A0_Z
from .layout import DW0_X
from .layout import DW0_Y
from .layout import DW0_Z
from .layout import FRAME_WIDTH
from .layout import G_X
from .layout import G_Y
from .layout import G_Z
from .layout import JOINT_PARAMETERS
from .layout import LINK_PARAMETERS
from .layout import PACK_EXTRA
from .layout import PACK_GRAVITY
from .layout import PACK_ID
from .layout import PACK_ID_NO_GRAVITY
from .layout import SENSOR_WIDTH
from .layout import W0_X
from .layout import W0_Y
from .layout import W0_Z
from .mass_matrix import crba
from .mass_matrix import forward_dynamics
from .newton_euler import base_motion
from .newton_euler import outward
from .newton_euler import outward_step
from .newton_euler import rnea
from .regression import coulomb_signal
from .regression import joint_columns
from .regression import regressor
from .signature import entry
from .spatial import parent_of
from .tool_load import sensor_load


def pack_split(P, n):
    """
    ``(K, E)``: a pack's ``n + T`` kernel rows and its ``ext`` rows as ``E[PACK_ID]``...

    Both empty when ``P`` has too few rows for ``n`` joints and a tip (a caller checks
    ``K.shape[0]``).
    """
    tips = P.shape[0] - n - PACK_EXTRA
    if tips < 1:
        return P[:0], P[:0]
    return P[:n + tips], P[n + tips - 1:]


def finite(q):
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    return True


def trig(q, cs):
    """
    ``cs[0] = cos q``, ``cs[1] = sin q``.

    False (and nothing computed) if any ``q`` is non-finite.
    """
    if not finite(q):
        return False
    for i in range(q.shape[0]):
        cs[0, i] = math.cos(q[i])
        cs[1, i] = math.sin(q[i])
    return True


@entry('bool(pack, int, vec, vec, vec, out)')
def rnea_entry(P, e, q, qd, qdd, tau):
    """
    One :func:`rnea` call into ``tau`` for a model pack ``P`` and its ``ext`` row ``n + e``.

    Returns False (``tau`` untouched) when a length is not ``n`` or a value is non-finite: the
    caller then runs its own checks, which name the argument and the joint.
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if (
        K.shape[0] == 0
        or qd.shape[0] != n
        or qdd.shape[0] != n
        or tau.shape[0] != n
        or e < 1
        or e > PACK_EXTRA
        or not (finite(qd) and finite(qdd))
    ):
        return False
    cs = np.empty((2, n))
    if not trig(q, cs):
        return False
    rnea(K, cs[0], cs[1], q, qd, qdd, E[e], tau)
    return True


def moving_ext(row, w, dw, a):
    """
    A copy of the ``ext`` row ``row`` with the base's motion ``w``, ``dw``, ``a`` set.

    ``w``, ``dw``, ``a``: 3-vectors, the columns W0_X..W0_Z, DW0_X..DW0_Z, A0_X..A0_Z.
    """
    ext = np.empty(row.shape[0])
    for i in range(row.shape[0]):
        ext[i] = row[i]
    ext[W0_X], ext[W0_Y], ext[W0_Z] = w[0], w[1], w[2]
    ext[DW0_X], ext[DW0_Y], ext[DW0_Z] = dw[0], dw[1], dw[2]
    ext[A0_X], ext[A0_Y], ext[A0_Z] = a[0], a[1], a[2]
    return ext


@entry('bool(pack, int, vec, vec, vec, vec, vec, vec, out)')
def rnea_moving_entry(P, e, q, qd, qdd, w, dw, a, tau):
    """
    :func:`rnea_entry` on a moving base: ``w``, ``dw``, ``a`` its ``ω_0``, ``ω̇_0``, ``a_0``.

    The pack's ``ext`` row ``n + e`` with those base columns (:func:`moving_ext`); False (``tau``
    untouched) as :func:`rnea_entry`, or when a base part is not 3 finite values.
    """
    n = q.shape[0]
    cs = np.empty((2, n))
    if tau.shape[0] != n or not moving_ready(P, e, q, qd, qdd, w, dw, a, cs):
        return False
    K, E = pack_split(P, n)
    rnea(K, cs[0], cs[1], q, qd, qdd, moving_ext(E[e], w, dw, a), tau)
    return True


def moving_ready(P, e, q, qd, qdd, w, dw, a, cs):
    """
    Check a moving-base entry's arguments; ``cs`` = cos, sin of ``q``.

    False (a check failed): a length is not ``n`` (or 3 for a base part), ``e`` is not an
    ``ext`` row of the pack, or a value is non-finite.
    """
    n = q.shape[0]
    if w.shape[0] != 3 or dw.shape[0] != 3 or a.shape[0] != 3:
        return False
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or e < 1 or e > PACK_EXTRA:
        return False
    if qd.shape[0] != n or qdd.shape[0] != n:
        return False
    if not (finite(qd) and finite(qdd) and finite(w) and finite(dw) and finite(a)):
        return False
    return trig(q, cs)


@entry('bool(pack, vec, vec, vec, vec, vec, bool, out, out)')
def base_terms_entry(P, q, qd, w, dw, a, with_delta, held, delta):
    """
    A base IMU's terms: the torques holding the arm still on its base, and the base's own.

    ``w``, ``dw``, ``a``: Craig's ``ω_0``, ``ω̇_0``, ``v̇_0`` (gravity in ``v̇_0``, the model's
    gravity not used). ``held = τ(q, 0, 0; base)`` (no contact wrench, as the gravity
    torques); with ``with_delta`` also ``delta = h(q, q̇; base) − h(q, q̇)`` (RNEA at
    ``q̈ = 0``, the model's gravity and contact wrench for ``h``: the contact cancels). One
    call for what took three. False as :func:`rnea_moving_entry`.
    """
    n = q.shape[0]
    cs = np.empty((2, n))
    if held.shape[0] != n or delta.shape[0] != n:
        return False
    if not moving_ready(P, PACK_ID_NO_GRAVITY, q, qd, qd, w, dw, a, cs):
        return False
    K, E = pack_split(P, n)  # the kernel rows only: rnea reads every row as a joint or tip
    zero = np.zeros(n)
    still = moving_ext(E[PACK_GRAVITY], w, dw, a)
    still[G_X], still[G_Y], still[G_Z] = 0.0, 0.0, 0.0  # gravity is in v̇_0
    rnea(K, cs[0], cs[1], q, zero, zero, still, held)
    if with_delta:
        fixed = np.empty(n)
        moving = moving_ext(E[PACK_ID_NO_GRAVITY], w, dw, a)
        rnea(K, cs[0], cs[1], q, qd, zero, moving, delta)
        rnea(K, cs[0], cs[1], q, qd, zero, E[PACK_ID], fixed)
        for i in range(n):
            delta[i] = delta[i] - fixed[i]
    return True


@entry('bool(pack, int, vec, vec, vec, vec, vec, vec, out)')
def tool_motion_entry(P, e, q, qd, qdd, w, dw, a, motion):
    """
    The tool frame's motion ``(ω, ω̇, v̇)`` in its own axes, into ``motion`` (9 values).

    The outward recursion of :func:`rnea` alone (doc/equations.md §4) from the base motion of
    the pack's ``ext`` row ``n + e`` with the base columns ``w``, ``dw``, ``a``
    (:func:`moving_ext`), then one fixed step to the tool frame {n+1} (the tool row: no joint
    motion). ``v̇`` is Craig's, gravity included (``a_T − g``). False (``motion`` untouched)
    as :func:`rnea_moving_entry`.
    """
    n = q.shape[0]
    cs = np.empty((2, n))
    if motion.shape[0] != 9 or not moving_ready(P, e, q, qd, qdd, w, dw, a, cs):
        return False
    K, E = pack_split(P, n)
    ext = moving_ext(E[e], w, dw, a)
    parent = parent_of(K, n)  # the joint the first tip hangs from
    if parent < 0:
        link = base_motion(ext)
    else:
        link = outward(K, cs[0], cs[1], q, qd, qdd, ext)[parent]
    tool = outward_step(K[n], 1.0, 0.0, 0.0, 0.0, 0.0, link)
    for i in range(9):
        motion[i] = tool[i]
    return True


@entry('bool(pack, int, vec, vec, vec, vec, vec, vec, vec, out)')
def tool_load_entry(P, e, q, qd, qdd, w, dw, a, S, wrench):
    """
    A wrist sensor's tool load (:func:`sensor_load`) into ``wrench`` (6 values).

    The tool frame's motion of :func:`tool_motion_entry` (same arguments, same refusals),
    the tool's row ``S`` (:data:`SENSOR_WIDTH` values); False (``wrench`` untouched) when a
    check fails.
    """
    if S.shape[0] != SENSOR_WIDTH or wrench.shape[0] != 6 or not finite(S):
        return False
    motion = np.empty(9)
    if not tool_motion_entry(P, e, q, qd, qdd, w, dw, a, motion):
        return False
    sensor_load(S, motion, wrench)
    return True


@entry('bool(pack, int, bytes, out)')
def rnea_packed_entry(P, e, b, tau):
    """
    Run :func:`rnea_entry` on ``q, qd, qdd`` packed in ``b``.

    ``b``: the ``3n`` float64 values of a caller's lists or tuples (one ``struct.pack``; the
    ``*_packed_entry`` functions below take their arguments so).
    """
    n = tau.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 3 * n and rnea_entry(P, e, x[:n], x[n:2 * n], x[2 * n:], tau)


@entry('bool(pack, vec, out)')
def gravity_entry(P, q, tau):
    """
    Write ``G(Θ)`` into ``tau``.

    :func:`rnea` with ``Θ̇ = Θ̈ = 0`` and the pack's gravity row (returns False as
    :func:`rnea_entry` does).
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or tau.shape[0] != n:
        return False
    cs = np.zeros((3, n))
    if not trig(q, cs):
        return False
    rnea(K, cs[0], cs[1], q, cs[2], cs[2], E[PACK_GRAVITY], tau)
    return True


@entry('bool(pack, vec, out2)')
def crba_entry(P, q, M):
    """One :func:`crba` call into ``M`` (n×n; returns False as :func:`rnea_entry` does)."""
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or M.shape[0] != n or M.shape[1] != n:
        return False
    cs = np.empty((2, n))
    if not trig(q, cs):
        return False
    crba(K, cs[0], cs[1], q, M)
    return True


@entry('bool(pack, vec, vec, out)')
def velocity_entry(P, q, qd, tau):
    """
    Compute the velocity torques ``V(Θ, Θ̇)``.

    ``V(Θ, Θ̇)`` into ``tau``: :func:`rnea` with ``Θ̈ = 0``, no gravity and no contact
    (returns False as :func:`rnea_entry` does).
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or tau.shape[0] != n:
        return False
    if not finite(qd):
        return False
    cs = np.zeros((3, n))
    if not trig(q, cs):
        return False
    rnea(K, cs[0], cs[1], q, qd, cs[2], np.zeros(E.shape[1]), tau)
    return True


@entry('bool(pack, bytes, out)')
def velocity_packed_entry(P, b, tau):
    """:func:`velocity_entry` on ``q, qd`` packed in ``b`` (see :func:`rnea_packed_entry`)."""
    n = tau.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and velocity_entry(P, x[:n], x[n:], tau)


@entry('bool(pack, vec, vec, vec, out)')
def forward_dynamics_entry(P, q, qd, tau, qdd):
    """
    Compute the joint accelerations from a pack.

    One :func:`forward_dynamics` call (gravity and the model's contact wrench, the pack's
    ``PACK_ID`` row) into ``qdd``; False as :func:`rnea_entry`, or if ``M`` is not positive
    definite.
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or tau.shape[0] != n:
        return False
    if qdd.shape[0] != n or not (finite(qd) and finite(tau)):
        return False
    cs = np.zeros((3, n))
    if not trig(q, cs):
        return False
    M = np.empty((n, n))
    forward_dynamics(K, cs[0], cs[1], q, qd, cs[2], tau, E[PACK_ID], M, qdd)
    for i in range(n):
        if not M[i, i] > 0.0:
            return False
    return True


@entry('bool(pack, bytes, out)')
def forward_dynamics_packed_entry(P, b, qdd):
    """:func:`forward_dynamics_entry` on ``q, qd, tau`` packed in ``b`` (3n values)."""
    n = qdd.shape[0]
    x = np.frombuffer(b, np.float64)
    if x.shape[0] != 3 * n:
        return False
    return forward_dynamics_entry(P, x[:n], x[n:2 * n], x[2 * n:], qdd)


@entry('bool(pack, vec, vec, int, bool, bool, out2, out2)')
def jacobian_entry(P, q, qd, tip, tool, rates, J, Jdot):
    """
    Compute tip ``tip``'s Jacobian (and its rate) from a pack.

    :func:`jacobian` (``rates``: with ``J̇`` along ``qd``, else ``J`` alone), in tool-frame
    components if ``tool`` (:func:`jacobian_to_tool`), into ``J`` and ``Jdot`` (returns False
    as :func:`rnea_entry` does, or for a tip the pack does not have).
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or tip < 0 or tip >= K.shape[0] - n:
        return False
    if J.shape[1] != n or Jdot.shape[1] != n or (rates and not finite(qd)):
        return False
    cs = np.zeros((3, n))
    if not trig(q, cs):
        return False
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    forward_kinematics(K, cs[0], cs[1], q, frames)
    if rates:
        jacobian(K, cs[0], cs[1], q, qd, frames, tip, J, Jdot)
    else:  # J alone (Jdot untouched): jacobian() 1.74 -> 1.35 us a call, measured
        jacobian_columns(K, frames, n, tip, J)
    if tool:
        jacobian_to_tool(frames, qd, tip, rates, J, Jdot)
    return True


@entry('bool(pack, bytes, int, bool, out2, out2)')
def jacobian_packed_entry(P, b, tip, tool, J, Jdot):
    """:func:`jacobian_entry` with its rate, ``q, qd`` packed in ``b`` (2n values)."""
    n = J.shape[1]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and jacobian_entry(P, x[:n], x[n:], tip, tool, True, J, Jdot)


@entry('bool(pack, vec, vec, out2)')
def coriolis_entry(P, q, qd, C):
    """One :func:`coriolis` call into ``C`` (n×n; returns False as :func:`rnea_entry` does)."""
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or C.shape[0] != n:
        return False
    if C.shape[1] != n or not finite(qd):
        return False
    cs = np.empty((2, n))
    if not trig(q, cs):
        return False
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    forward_kinematics(K, cs[0], cs[1], q, frames)
    coriolis(K, cs[0], cs[1], q, qd, frames, C)
    return True


@entry('bool(pack, bytes, out2)')
def coriolis_packed_entry(P, b, C):
    """:func:`coriolis_entry` on ``q, qd`` packed in ``b`` (2n values)."""
    n = C.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and coriolis_entry(P, x[:n], x[n:], C)


@entry('float(pack, vec, vec)')
def kinetic_energy_entry(P, q, qd):
    """:func:`kinetic_energy`, or NaN where :func:`rnea_entry` returns False."""
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or not finite(qd):
        return math.nan
    cs = np.empty((2, n))
    if not trig(q, cs):
        return math.nan
    return kinetic_energy(K, cs[0], cs[1], q, qd)


@entry('float(pack, bytes)')
def kinetic_energy_packed_entry(P, b):
    """:func:`kinetic_energy_entry` on ``q, qd`` packed in ``b`` (2n values)."""
    x = np.frombuffer(b, np.float64)
    n = x.shape[0] // 2
    if x.shape[0] != 2 * n:
        return math.nan
    return kinetic_energy_entry(P, x[:n], x[n:])


@entry('bool(pack, vec, vec, vec, float, float, out2)')
def regressor_entry(P, q, qd, qdd, velocity_threshold, lookahead, Y):
    """
    Write one state's full regressor into zeroed ``Y`` (n×13n).

    :func:`regressor` with the pack's gravity row (``PACK_GRAVITY``), then
    :func:`joint_columns` (returns False as :func:`rnea_entry` does).
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if K.shape[0] == 0 or qd.shape[0] != n or qdd.shape[0] != n:
        return False
    width = (LINK_PARAMETERS + JOINT_PARAMETERS) * n
    if Y.shape[0] != n or Y.shape[1] != width or not (finite(qd) and finite(qdd)):
        return False
    cs = np.empty((2, n))
    if not trig(q, cs):
        return False
    regressor(K, cs[0], cs[1], q, qd, qdd, E[PACK_GRAVITY], Y)
    joint_columns(qd, qdd, coulomb_signal(qd, qdd, velocity_threshold, lookahead), Y)
    return True
