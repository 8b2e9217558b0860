"""
The joint-torque regressor ``τ = Y π`` (doc/equations.md §11.3) and its joint columns.

The link columns use the motions of the outward recursion
(:func:`~newton_euler_ros._kernels.newton_euler.outward`, the forward pass of ``rnea``) and
joint axes carried out to each link (instead of an inward pass per column).
"""

import numpy as np

from .layout import G_X
from .layout import J_ARMATURE
from .layout import J_COULOMB
from .layout import J_VISCOUS
from .layout import LINK_PARAMETERS
from .layout import P_IXX
from .layout import P_IXY
from .layout import P_IXZ
from .layout import P_IYY
from .layout import P_IYZ
from .layout import P_M
from .layout import P_MCX
from .layout import P_MCY
from .layout import P_MCZ
from .layout import PRISMATIC
from .newton_euler import outward
from .newton_euler import parent_of
from .spatial import cross
from .spatial import origin
from .spatial import rot_t


def unit_inertia_times(p, x, y, z):
    """``E v`` for the unit inertia tensor ``E`` of link parameter ``p`` (P_IXX..P_IZZ)."""
    o = 0.0 * x
    if p == P_IXX:
        return x, o, o
    if p == P_IXY:
        return y, x, o
    if p == P_IYY:
        return o, y, o
    if p == P_IXZ:
        return z, o, x
    if p == P_IYZ:
        return o, z, y
    return o, o, z


def body_regressor_column(p, wx, wy, wz, dwx, dwy, dwz, ax, ay, az):
    """
    Return the body wrench per unit of one link parameter.

    The wrench ``(f, n)`` about the origin of {i}, axes of {i}, per unit of link parameter
    ``p``: Newton-Euler about the origin, ``f = m v̇ + ω̇ × h + ω × (ω × h)``,
    ``n = I_o ω̇ + ω × I_o ω + h × v̇`` with ``h = m·c`` (doc/equations.md §11.3).
    """
    o = 0.0 * wx
    if p == P_M:
        return ax, ay, az, o, o, o
    if p <= P_MCZ:
        ex = 1.0 if p == P_MCX else 0.0
        ey = 1.0 if p == P_MCY else 0.0
        ez = 1.0 if p == P_MCZ else 0.0
        u1 = cross(dwx, dwy, dwz, ex, ey, ez)
        u2 = cross(wx, wy, wz, ex, ey, ez)
        u3 = cross(wx, wy, wz, u2[0], u2[1], u2[2])
        m = cross(ex, ey, ez, ax, ay, az)
        return u1[0] + u3[0], u1[1] + u3[1], u1[2] + u3[2], m[0], m[1], m[2]
    ew = unit_inertia_times(p, wx, wy, wz)
    edw = unit_inertia_times(p, dwx, dwy, dwz)
    g = cross(wx, wy, wz, ew[0], ew[1], ew[2])
    return o, o, o, edw[0] + g[0], edw[1] + g[1], edw[2] + g[2]


def joint_axis(prismatic, zero):
    """
    Joint i's motion axis ``(u, v)`` in its own frame {i}.

    ``(Ẑ, 0)`` for a revolute joint, ``(0, Ẑ)`` for a prismatic one: the torque of a wrench
    ``(f, n)`` (about the origin of {i}) on the joint is ``u·n + v·f``.
    """
    one = zero + 1.0
    if prismatic:
        return zero, zero, zero, zero, zero, one
    return zero, zero, one, zero, zero, zero


def axis_to_child(k, c, s, prismatic, px, py, pz, a):
    """
    Carry a motion axis ``a = (u, v)`` from frame {i-1} into {i} (joint row ``k``).

    ``u' = Rᵀ u``, ``v' = Rᵀ (v + u × P)`` with ``R = ^{i-1}R_i``, ``P = ^{i-1}P_i``: the
    velocity propagation of doc/equations.md §4, so that ``u'·n + v'·f`` is still the joint's
    torque for a wrench ``(f, n)`` given about the origin of {i} in axes of {i}.
    """
    t = cross(a[0], a[1], a[2], px, py, pz)
    u = rot_t(k, c, s, prismatic, a[0], a[1], a[2])
    v = rot_t(k, c, s, prismatic, a[3] + t[0], a[4] + t[1], a[5] + t[2])
    return u[0], u[1], u[2], v[0], v[1], v[2]


def regressor(K, c, s, q, qd, qdd, ext, Y):
    """
    Link part of the joint-torque regressor: ``Y[i][LINK_PARAMETERS·j + p] = ∂τ_i/∂π_jp``.

    ``τ`` of :func:`rnea` (gravity from ``ext``; the contact entries of ``ext`` are not used,
    they are not linear in the link parameters) equals ``Y π`` for the link parameters ``π``
    (P_M..P_IZZ per link). Joint i's torque from link j's body regressor column ``(f, n)``
    (frame {j}) is ``u·n + v·f``, ``(u, v)`` joint i's axis carried out to {j}
    (:func:`axis_to_child`): n(n−1)/2 axis transforms instead of carrying each of the 10 n
    columns inwards (2.0 -> 1.3 us per Panda sample in the compiled batch loop, measured side
    by side). On a tree the axes are those of j's ancestors (:func:`path_axes` at each new
    branch). ``Y`` must be zero on entry (entries with ``i`` not an ancestor of ``j`` or ``j``
    itself are not written).
    """
    motions = outward(K, c, s, q, qd, qdd, ext)
    zero = 0.0 * ext[G_X]
    axes = no_axes(zero)
    rows = [0][:0]
    chain = True  # joints 0..j so far a chain: axes[i] is joint i's (no list of rows kept)
    for j in range(len(q)):
        p = parent_of(K, j)
        if p != j - 1:  # a new branch: the axes of j's ancestors, from the base out
            axes, rows = path_axes(K, c, s, q, p, zero)
            chain = False
        axes.append(carry_axes(K[j], c[j], s[j], q[j], zero, axes))
        if not chain:
            rows.append(j)
        link_block(axes, rows, chain, motions[j], Y, LINK_PARAMETERS * j)


def no_axes(zero):
    """Return an empty list of axes, typed (numba cannot type ``[]`` passed on unappended)."""
    return [joint_axis(False, zero)][:0]


def path_axes(K, c, s, q, j, zero):
    """
    ``(axes, rows)``: the axes of the joints from the base to ``j`` (inclusive) in frame {j}.

    :func:`carry_axes` joint by joint along the path; ``rows``: those joints' indices (empty
    for ``j = −1``, the base).
    """
    path = [0][:0]
    a = j
    while a >= 0:
        path.append(a)
        a = parent_of(K, a)
    axes = no_axes(zero)
    rows = [0][:0]
    for b in range(len(path)):
        m = path[len(path) - 1 - b]
        axes.append(carry_axes(K[m], c[m], s[m], q[m], zero, axes))
        rows.append(m)
    return axes, rows


def carry_axes(k, c, s, q, zero, axes):
    """
    Carry the axes of joint j's ancestors out into frame {j} (joint row ``k``).

    Returns joint j's own axis, for the caller to append.
    """
    pr = k[PRISMATIC] > 0.5
    px, py, pz = origin(k, q, pr)
    for i in range(len(axes)):
        axes[i] = axis_to_child(k, c, s, pr, px, py, pz, axes[i])
    return joint_axis(pr, zero)


def link_block(axes, rows, chain, motion, Y, col0):
    """
    Write one link's 10 columns ``col0 .. col0 + 9`` of the regressor into ``Y``.

    ``axes``: the axes of the joints ``rows`` (j and its ancestors) in the link's frame {j}
    (:func:`carry_axes`); ``motion``: its ``(ω, ω̇, v̇)`` from :func:`outward`. Rows ``rows``
    are written; with ``chain`` rows ``0 .. j`` (``rows`` not read: the row through a list
    cost the compiled Panda regressor 2.37 -> 2.69 us a batch sample, measured side by side).
    """
    wx, wy, wz, dwx, dwy, dwz, ax, ay, az = motion
    for p in range(LINK_PARAMETERS):
        f0, f1, f2, n0, n1, n2 = body_regressor_column(p, wx, wy, wz, dwx, dwy, dwz, ax, ay, az)
        col = col0 + p
        for i in range(len(axes)):
            a = axes[i]
            row = i if chain else rows[i]
            Y[row][col] = a[0] * n0 + a[1] * n1 + a[2] * n2 + a[3] * f0 + a[4] * f1 + a[5] * f2


def link_regressor(K, c, s, q, motion, j, Y, col0):
    """
    Link ``j``'s block of :func:`regressor` alone, into the columns ``col0 .. col0 + 9``.

    The payload's regressor (``node/payload_window.py``): :func:`path_axes` up to {j},
    then :func:`link_block`. The rows of j and its ancestors are written, the others not.
    """
    axes, rows = path_axes(K, c, s, q, j, 0.0 * q[0])
    link_block(axes, rows, False, motion, Y, col0)


def coulomb_signal(qd, qdd, velocity_threshold, lookahead):
    """
    Return the Coulomb column of the friction regressor for arrays ``qd``, ``qdd``.

    ``∂τ_f/∂coulomb`` (doc/equations.md §9): ``sgn(q̇)`` outside the velocity band, the
    zero-velocity ramp ``clip(u / velocity_threshold, −1, 1)`` with the look-ahead
    ``u = q̇ + lookahead·q̈`` inside it (static level = Coulomb level). numpy, not scalar
    code: one implementation for numpy and numba arrays of any shape.
    """
    u = qd + lookahead * qdd if lookahead != 0.0 else qd * 1.0
    ramp = np.clip(u / velocity_threshold, -1.0, 1.0)
    return np.where(np.abs(qd) > velocity_threshold, np.sign(qd), ramp)


def joint_columns(qd, qdd, coulomb, Y):
    """
    Write the armature, viscous and Coulomb columns of one state's regressor into ``Y``.

    ``∂τ_i/∂armature_i = q̈_i``, ``∂τ_i/∂viscous_i = q̇_i`` and the Coulomb signal (from
    :func:`coulomb_signal`) on the diagonals of the blocks J_ARMATURE..J_COULOMB; the other
    entries of those blocks are left as they are (zero).
    """
    n = len(qd)
    for i in range(n):
        Y[i][J_ARMATURE * n + i] = qdd[i]
        Y[i][J_VISCOUS * n + i] = qd[i]
        Y[i][J_COULOMB * n + i] = coulomb[i]
