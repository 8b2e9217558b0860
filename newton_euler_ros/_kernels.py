"""
The algorithms, written once in scalar arithmetic.

Every function here uses only ``+ - *``, indexing and loops over joints, with the joint
angles entering through precomputed ``c[i] = cos q_i`` and ``s[i] = sin q_i``. The same
source therefore runs

* on Python floats (the plain path),
* compiled by numba (:mod:`newton_euler_ros._backend` loads a second copy of this module and
  ``njit``-s every function in it: the compiled path),
* on numpy arrays of shape ``(N,)`` per joint quantity (the vectorized batch path: each
  "scalar" is a whole batch), and
* on sympy expressions (:mod:`newton_euler_ros.symbolic`: the closed-form path).

``K`` is :attr:`RobotModel.kernel_data` (or its nested-list form): row ``i < n`` describes
joint ``i+1`` and the link it moves, row ``n`` the tool frame. The columns are named by the
constants below (numba freezes module globals into the compiled code, so a name costs no
more than a literal index). Sections cited as ``doc/equations.md §N`` are those of
the package's own equation document.

The ``*_entry`` functions at the end are not algorithms: they are the compiled single-call
entry points (input check, ``cos``/``sin``, then one kernel call into a caller-allocated
output), kept in this file so that numba's on-disk cache of them is invalidated with the
kernels (numba does not track changes in functions of other files).
"""

import math

import numpy as np

# ---------------------------------------------------------------------------- packed columns
#: joint row: ``^{i-1}R_i`` at ``q_i = 0``, row-major (the tool row: ``^nR_{n+1}``)
R00, R01, R02, R10, R11, R12, R20, R21, R22 = range(9)
#: joint row: ``^{i-1}P_i`` at ``q_i = 0`` [m] (the tool row: ``^nP_{n+1}``)
PX, PY, PZ = 9, 10, 11
#: link mass [kg], centre of mass ``^iP_Ci`` [m], inertia about the centre of mass, axes of {i}
MASS = 12
CX, CY, CZ = 13, 14, 15
IXX, IYY, IZZ, IXY, IXZ, IYZ = 16, 17, 18, 19, 20, 21
#: 1.0 for a prismatic joint, 0.0 for a revolute one (compared with ``> 0.5``)
PRISMATIC = 22
#: reflected rotor inertia ("armature") of the joint [kg·m² | kg]: adds ``armature·q̈`` to
#: ``τ`` and to the diagonal of ``M`` (doc/equations.md §11.1)
ARMATURE = 23
#: number of columns of a kernel row
KERNEL_WIDTH = 24
#: entries of a frame row of :func:`forward_kinematics`: ``R`` (R00..R22) then the origin
FRAME_WIDTH = 12
#: columns of an ``ext`` vector: gravity in {0} [m/s²], then Craig's ``f_{n+1}`` [N] and
#: ``n_{n+1}`` [N·m] in the tool frame
G_X, G_Y, G_Z, F_X, F_Y, F_Z, N_X, N_Y, N_Z = range(9)
EXT_WIDTH = 9
#: columns of one link's block of the regressor (:func:`regressor`): mass, first moment
#: ``m·c`` and the inertia about the origin of {i} (the order of Pinocchio's
#: ``Inertia.toDynamicParameters``)
P_M, P_MCX, P_MCY, P_MCZ, P_IXX, P_IXY, P_IYY, P_IXZ, P_IYZ, P_IZZ = range(10)
LINK_PARAMETERS = 10
#: column blocks of the joint terms after the ``n`` link blocks: joint i's armature, viscous
#: and Coulomb entries are ``Y[i][n·J_ARMATURE + i]``, ``Y[i][n·J_VISCOUS + i]``, ...
J_ARMATURE, J_VISCOUS, J_COULOMB = 10, 11, 12
JOINT_PARAMETERS = 3


def cross(ax, ay, az, bx, by, bz):
    """Return a × b."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def rot_t(k, c, s, prismatic, x, y, z):
    """``^{i}R_{i-1} v``: the transpose of joint i's rotation ``R0·RotZ(q)`` applied to v."""
    u0 = k[R00] * x + k[R10] * y + k[R20] * z
    u1 = k[R01] * x + k[R11] * y + k[R21] * z
    u2 = k[R02] * x + k[R12] * y + k[R22] * z
    if prismatic:
        return u0, u1, u2
    return c * u0 + s * u1, c * u1 - s * u0, u2


def rot(k, c, s, prismatic, x, y, z):
    """``^{i-1}R_i v`` for joint i (``R0·RotZ(q)``; ``R0`` alone for prismatic and the tool)."""
    if prismatic:
        v0, v1 = x, y
    else:
        v0 = c * x - s * y
        v1 = s * x + c * y
    return (
        k[R00] * v0 + k[R01] * v1 + k[R02] * z,
        k[R10] * v0 + k[R11] * v1 + k[R12] * z,
        k[R20] * v0 + k[R21] * v1 + k[R22] * z,
    )


def origin(k, q, prismatic):
    """``^{i-1}P_i``: the fixed offset, plus ``R0·Ẑ q`` for a prismatic joint."""
    if prismatic:
        return k[PX] + k[R02] * q, k[PY] + k[R12] * q, k[PZ] + k[R22] * q
    return k[PX], k[PY], k[PZ]


def inertia_times(k, x, y, z):
    """``^{Ci}I_i · v`` with the link's tensor entries."""
    return (
        k[IXX] * x + k[IXY] * y + k[IXZ] * z,
        k[IXY] * x + k[IYY] * y + k[IYZ] * z,
        k[IXZ] * x + k[IYZ] * y + k[IZZ] * z,
    )


def rnea(K, c, s, q, qd, qdd, ext, tau):
    """
    Recursive Newton-Euler inverse dynamics (doc/equations.md §3-§5).

    ``ext = [g0, g1, g2, fx, fy, fz, nx, ny, nz]``: gravity in {0} (entering as the base
    acceleration ``^0v̇_0 = −g``) and Craig's ``f_{n+1}``, ``n_{n+1}`` in the tool frame.
    Writes ``τ_i`` into ``tau[i]``.
    """
    n = len(q)
    wx = 0.0 * ext[G_X]
    wy = wx
    wz = wx
    dwx = wx
    dwy = wx
    dwz = wx
    ax = -ext[G_X]
    ay = -ext[G_Y]
    az = -ext[G_Z]
    forces = []
    # ---- outward iterations, i = 0 .. n-1 (joint i+1)
    for i in range(n):
        k = K[i]
        pr = k[PRISMATIC] > 0.5
        ci = c[i]
        si = s[i]
        px, py, pz = origin(k, q[i], pr)
        # ^iω̇_i × ^iP_{i+1} + ^iω_i × (^iω_i × ^iP_{i+1}) + ^iv̇_i   (in frame i)
        t1 = cross(dwx, dwy, dwz, px, py, pz)
        t2 = cross(wx, wy, wz, px, py, pz)
        t3 = cross(wx, wy, wz, t2[0], t2[1], t2[2])
        ax, ay, az = rot_t(
            k, ci, si, pr, t1[0] + t3[0] + ax, t1[1] + t3[1] + ay, t1[2] + t3[2] + az
        )
        rwx, rwy, rwz = rot_t(k, ci, si, pr, wx, wy, wz)
        rdx, rdy, rdz = rot_t(k, ci, si, pr, dwx, dwy, dwz)
        if pr:
            # ω, ω̇ carried over; v̇ += 2 ω × ḋ Ẑ + d̈ Ẑ
            wx, wy, wz = rwx, rwy, rwz
            dwx, dwy, dwz = rdx, rdy, rdz
            ax = ax + 2.0 * wy * qd[i]
            ay = ay - 2.0 * wx * qd[i]
            az = az + qdd[i]
        else:
            # ω = R ω + θ̇ Ẑ ;  ω̇ = R ω̇ + (R ω) × θ̇ Ẑ + θ̈ Ẑ
            wx, wy, wz = rwx, rwy, rwz + qd[i]
            dwx = rdx + rwy * qd[i]
            dwy = rdy - rwx * qd[i]
            dwz = rdz + qdd[i]
        # v̇_C = ω̇ × P_C + ω × (ω × P_C) + v̇ ;  F = m v̇_C ;  N = I ω̇ + ω × I ω
        u1 = cross(dwx, dwy, dwz, k[CX], k[CY], k[CZ])
        u2 = cross(wx, wy, wz, k[CX], k[CY], k[CZ])
        u3 = cross(wx, wy, wz, u2[0], u2[1], u2[2])
        m = k[MASS]
        fx = m * (u1[0] + u3[0] + ax)
        fy = m * (u1[1] + u3[1] + ay)
        fz = m * (u1[2] + u3[2] + az)
        iw = inertia_times(k, wx, wy, wz)
        idw = inertia_times(k, dwx, dwy, dwz)
        g = cross(wx, wy, wz, iw[0], iw[1], iw[2])
        forces.append((fx, fy, fz, idw[0] + g[0], idw[1] + g[1], idw[2] + g[2]))
    # ---- inward iterations, i = n-1 .. 0, starting from f_{n+1}, n_{n+1} in the tool frame
    f0 = ext[F_X]
    f1 = ext[F_Y]
    f2 = ext[F_Z]
    n0 = ext[N_X]
    n1 = ext[N_Y]
    n2 = ext[N_Z]
    for j in range(n):
        i = n - 1 - j
        k = K[i]
        kn = K[i + 1]
        if i == n - 1:
            nxt_pr = True  # the tool frame: fixed R, p
            cn = 1.0
            sn = 0.0
            qn = 0.0
        else:
            nxt_pr = kn[PRISMATIC] > 0.5
            cn = c[i + 1]
            sn = s[i + 1]
            qn = q[i + 1]
        rf = rot(kn, cn, sn, nxt_pr, f0, f1, f2)
        rn = rot(kn, cn, sn, nxt_pr, n0, n1, n2)
        px, py, pz = origin(kn, qn, nxt_pr)
        fx, fy, fz, nx, ny, nz = forces[i]
        a1 = cross(k[CX], k[CY], k[CZ], fx, fy, fz)
        a2 = cross(px, py, pz, rf[0], rf[1], rf[2])
        f0 = rf[0] + fx
        f1 = rf[1] + fy
        f2 = rf[2] + fz
        n0 = nx + rn[0] + a1[0] + a2[0]
        n1 = ny + rn[1] + a1[1] + a2[1]
        n2 = nz + rn[2] + a1[2] + a2[2]
        if k[PRISMATIC] > 0.5:
            tau[i] = f2 + k[ARMATURE] * qdd[i]
        else:
            tau[i] = n2 + k[ARMATURE] * qdd[i]


def crba(K, c, s, q, M):
    """
    Composite-rigid-body mass matrix ``M(Θ)`` (O(n²)).

    Composite bodies are accumulated tip to base with the parallel-axis theorem
    (doc/equations.md §2.2); the force that a unit joint acceleration of joint i needs
    (``Θ̇ = 0``, gravity off: column i of ``M``, doc/equations.md §6.2) is then carried
    inwards with the inward-iteration transforms ``f_j = R f``, ``n_j = R n + P × R f``.
    Writes the full symmetric matrix into ``M[i][j]``.
    """
    n = len(q)
    # composite body of links i..n in frame i: mass, first moment h = m·com, inertia about origin i
    cm = 0.0
    h0 = 0.0
    h1 = 0.0
    h2 = 0.0
    Ixx = 0.0
    Iyy = 0.0
    Izz = 0.0
    Ixy = 0.0
    Ixz = 0.0
    Iyz = 0.0
    comp = []
    for j in range(n):
        i = n - 1 - j
        k = K[i]
        if j > 0:
            # carry the composite of links i+2.. (frame i+1) into frame i
            kn = K[i + 1]
            pr = kn[PRISMATIC] > 0.5
            cn = c[i + 1]
            sn = s[i + 1]
            px, py, pz = origin(kn, q[i + 1], pr)
            r0 = rot(kn, cn, sn, pr, 1.0, 0.0, 0.0)
            r1 = rot(kn, cn, sn, pr, 0.0, 1.0, 0.0)
            r2 = rot(kn, cn, sn, pr, 0.0, 0.0, 1.0)
            # rotated inertia R I Rᵀ, with R's columns r0, r1, r2
            a0 = (
                Ixx * r0[0] + Ixy * r1[0] + Ixz * r2[0],
                Ixx * r0[1] + Ixy * r1[1] + Ixz * r2[1],
                Ixx * r0[2] + Ixy * r1[2] + Ixz * r2[2],
            )
            a1 = (
                Ixy * r0[0] + Iyy * r1[0] + Iyz * r2[0],
                Ixy * r0[1] + Iyy * r1[1] + Iyz * r2[1],
                Ixy * r0[2] + Iyy * r1[2] + Iyz * r2[2],
            )
            a2 = (
                Ixz * r0[0] + Iyz * r1[0] + Izz * r2[0],
                Ixz * r0[1] + Iyz * r1[1] + Izz * r2[1],
                Ixz * r0[2] + Iyz * r1[2] + Izz * r2[2],
            )
            # (R I Rᵀ)[a][b] = Σ_k r_k[a] · (I Rᵀ)[k][b] with (I Rᵀ)[k][b] = a_k[b]
            rxx = r0[0] * a0[0] + r1[0] * a1[0] + r2[0] * a2[0]
            ryy = r0[1] * a0[1] + r1[1] * a1[1] + r2[1] * a2[1]
            rzz = r0[2] * a0[2] + r1[2] * a1[2] + r2[2] * a2[2]
            rxy = r0[0] * a0[1] + r1[0] * a1[1] + r2[0] * a2[1]
            rxz = r0[0] * a0[2] + r1[0] * a1[2] + r2[0] * a2[2]
            ryz = r0[1] * a0[2] + r1[1] * a1[2] + r2[1] * a2[2]
            g0 = r0[0] * h0 + r1[0] * h1 + r2[0] * h2
            g1 = r0[1] * h0 + r1[1] * h1 + r2[1] * h2
            g2 = r0[2] * h0 + r1[2] * h1 + r2[2] * h2
            # shift the reference point by P: I += (2 P·h + m|P|²) I₃ − (P hᵀ + h Pᵀ + m P Pᵀ)
            d = 2.0 * (px * g0 + py * g1 + pz * g2) + cm * (px * px + py * py + pz * pz)
            Ixx = rxx + d - (2.0 * px * g0 + cm * px * px)
            Iyy = ryy + d - (2.0 * py * g1 + cm * py * py)
            Izz = rzz + d - (2.0 * pz * g2 + cm * pz * pz)
            Ixy = rxy - (px * g1 + g0 * py + cm * px * py)
            Ixz = rxz - (px * g2 + g0 * pz + cm * px * pz)
            Iyz = ryz - (py * g2 + g1 * pz + cm * py * pz)
            h0 = g0 + cm * px
            h1 = g1 + cm * py
            h2 = g2 + cm * pz
        # add link i itself: inertia about origin i = ^CI + m (PcᵀPc I₃ − Pc Pcᵀ)
        m = k[MASS]
        x = k[CX]
        y = k[CY]
        z = k[CZ]
        Ixx = Ixx + k[IXX] + m * (y * y + z * z)
        Iyy = Iyy + k[IYY] + m * (x * x + z * z)
        Izz = Izz + k[IZZ] + m * (x * x + y * y)
        Ixy = Ixy + k[IXY] - m * x * y
        Ixz = Ixz + k[IXZ] - m * x * z
        Iyz = Iyz + k[IYZ] - m * y * z
        cm = cm + m
        h0 = h0 + m * x
        h1 = h1 + m * y
        h2 = h2 + m * z
        comp.append((cm, h0, h1, h2, Ixz, Iyz, Izz))
    for j in range(n):
        i = n - 1 - j
        cm, h0, h1, h2, Ixz, Iyz, Izz = comp[j]
        k = K[i]
        if k[PRISMATIC] > 0.5:
            # unit d̈: f = m Ẑ, n = h × Ẑ
            f0 = 0.0 * cm
            f1 = f0
            f2 = cm
            n0 = h1
            n1 = -h0
            n2 = f0
            M[i][i] = f2 + k[ARMATURE]
        else:
            # unit θ̈: f = Ẑ × h, n = I_o Ẑ
            f0 = -h1
            f1 = h0
            f2 = 0.0 * cm
            n0 = Ixz
            n1 = Iyz
            n2 = Izz
            M[i][i] = n2 + k[ARMATURE]
        for b in range(i):
            a = i - 1 - b  # carry from frame a+1 to frame a
            kn = K[a + 1]
            pr = kn[PRISMATIC] > 0.5
            rf = rot(kn, c[a + 1], s[a + 1], pr, f0, f1, f2)
            rn = rot(kn, c[a + 1], s[a + 1], pr, n0, n1, n2)
            px, py, pz = origin(kn, q[a + 1], pr)
            pxf = cross(px, py, pz, rf[0], rf[1], rf[2])
            f0 = rf[0]
            f1 = rf[1]
            f2 = rf[2]
            n0 = rn[0] + pxf[0]
            n1 = rn[1] + pxf[1]
            n2 = rn[2] + pxf[2]
            if K[a][PRISMATIC] > 0.5:
                M[a][i] = f2
                M[i][a] = f2
            else:
                M[a][i] = n2
                M[i][a] = n2


def forward_kinematics(K, c, s, q, frames):
    """
    Poses of joint frames {1..n} and the tool frame {n+1} in the base frame {0}.

    ``frames[i] = [R (9, row-major), p (3)]`` as 12 entries, ``^0T_{i+1}``; ``frames[n]``
    is the tool frame. Chains ``^0T_i = ^0T_{i-1} ^{i-1}T_i`` (doc/equations.md §1.2).
    """
    n = len(q)
    r00 = 1.0
    r01 = 0.0
    r02 = 0.0
    r10 = 0.0
    r11 = 1.0
    r12 = 0.0
    r20 = 0.0
    r21 = 0.0
    r22 = 1.0
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    for i in range(n + 1):
        k = K[i]
        if i == n:
            pr = True
            ci = 1.0
            si = 0.0
            px = k[PX]
            py = k[PY]
            pz = k[PZ]
        else:
            pr = k[PRISMATIC] > 0.5
            ci = c[i]
            si = s[i]
            px, py, pz = origin(k, q[i], pr)
        t0 = t0 + r00 * px + r01 * py + r02 * pz
        t1 = t1 + r10 * px + r11 * py + r12 * pz
        t2 = t2 + r20 * px + r21 * py + r22 * pz
        e0 = rot(k, ci, si, pr, 1.0, 0.0, 0.0)
        e1 = rot(k, ci, si, pr, 0.0, 1.0, 0.0)
        e2 = rot(k, ci, si, pr, 0.0, 0.0, 1.0)
        # new R = R_prev · R_local, R_local columns e0, e1, e2
        n00 = r00 * e0[0] + r01 * e0[1] + r02 * e0[2]
        n10 = r10 * e0[0] + r11 * e0[1] + r12 * e0[2]
        n20 = r20 * e0[0] + r21 * e0[1] + r22 * e0[2]
        n01 = r00 * e1[0] + r01 * e1[1] + r02 * e1[2]
        n11 = r10 * e1[0] + r11 * e1[1] + r12 * e1[2]
        n21 = r20 * e1[0] + r21 * e1[1] + r22 * e1[2]
        n02 = r00 * e2[0] + r01 * e2[1] + r02 * e2[2]
        n12 = r10 * e2[0] + r11 * e2[1] + r12 * e2[2]
        n22 = r20 * e2[0] + r21 * e2[1] + r22 * e2[2]
        r00 = n00
        r01 = n01
        r02 = n02
        r10 = n10
        r11 = n11
        r12 = n12
        r20 = n20
        r21 = n21
        r22 = n22
        f = frames[i]
        f[R00] = r00
        f[R01] = r01
        f[R02] = r02
        f[R10] = r10
        f[R11] = r11
        f[R12] = r12
        f[R20] = r20
        f[R21] = r21
        f[R22] = r22
        f[PX] = t0
        f[PY] = t1
        f[PZ] = t2


def jacobian_columns(K, frames, n, J):
    """Compute the ``J`` part of :func:`jacobian` alone (``n`` joints)."""
    tx = frames[n][PX]
    ty = frames[n][PY]
    tz = frames[n][PZ]
    for i in range(n):
        f = frames[i]
        zx = f[R02]
        zy = f[R12]
        zz = f[R22]
        if K[i][PRISMATIC] > 0.5:
            J[0][i] = zx
            J[1][i] = zy
            J[2][i] = zz
            J[3][i] = 0.0 * zx
            J[4][i] = 0.0 * zx
            J[5][i] = 0.0 * zx
        else:
            v = cross(zx, zy, zz, tx - f[PX], ty - f[PY], tz - f[PZ])
            J[0][i] = v[0]
            J[1][i] = v[1]
            J[2][i] = v[2]
            J[3][i] = zx
            J[4][i] = zy
            J[5][i] = zz


def jacobian(K, c, s, q, qd, frames, J, Jdot):
    """
    Geometric Jacobian of the tool frame in the base frame, and its time derivative.

    Column i: revolute ``[z_i × (p_T − p_i); z_i]``, prismatic ``[z_i; 0]`` (linear rows
    first), with ``z_i``, ``p_i`` of joint frame {i} from :func:`forward_kinematics`
    (``frames`` filled). ``Jdot = dJ/dt`` along ``qd``: ``ż_i = ω_i × z_i``,
    ``d/dt (p_T − p_i) = v_T − v_i``.
    """
    n = len(q)
    jacobian_columns(K, frames, n, J)
    tx = frames[n][PX]
    ty = frames[n][PY]
    tz = frames[n][PZ]
    # Σ_{k>i} J_v[:, k] θ̇_k for every i (one backward pass): the tool's motion due to the
    # joints after i, stored in after[n - 1 - i]
    rx = 0.0 * tx
    ry = rx
    rz = rx
    after = []
    for j in range(n):
        i = n - 1 - j
        after.append((rx, ry, rz))
        rx = rx + J[0][i] * qd[i]
        ry = ry + J[1][i] * qd[i]
        rz = rz + J[2][i] * qd[i]
    wx = 0.0 * tx
    wy = wx
    wz = wx
    for i in range(n):
        f = frames[i]
        zx = f[R02]
        zy = f[R12]
        zz = f[R22]
        if K[i][PRISMATIC] <= 0.5:  # ω_i = Σ_{k<=i, revolute} z_k θ̇_k
            wx = wx + zx * qd[i]
            wy = wy + zy * qd[i]
            wz = wz + zz * qd[i]
        # ż_i = ω_i × z_i (joint i's own rate is along z_i and drops out)
        dz = cross(wx, wy, wz, zx, zy, zz)
        # v_T − v_i = ω_i × (p_T − p_i) + Σ_{k>i} J_v[:, k] θ̇_k
        wr = cross(wx, wy, wz, tx - f[PX], ty - f[PY], tz - f[PZ])
        ra = after[n - 1 - i]
        dvx = ra[0] + wr[0]
        dvy = ra[1] + wr[1]
        dvz = ra[2] + wr[2]
        if K[i][PRISMATIC] > 0.5:
            Jdot[0][i] = dz[0]
            Jdot[1][i] = dz[1]
            Jdot[2][i] = dz[2]
            Jdot[3][i] = 0.0 * tx
            Jdot[4][i] = 0.0 * tx
            Jdot[5][i] = 0.0 * tx
        else:
            a = cross(dz[0], dz[1], dz[2], tx - f[PX], ty - f[PY], tz - f[PZ])
            b = cross(zx, zy, zz, dvx, dvy, dvz)
            Jdot[0][i] = a[0] + b[0]
            Jdot[1][i] = a[1] + b[1]
            Jdot[2][i] = a[2] + b[2]
            Jdot[3][i] = dz[0]
            Jdot[4][i] = dz[1]
            Jdot[5][i] = dz[2]


def link_motions(K, c, s, q, qd, qdd, ext):
    """
    Return the motion of every link from the outward iterations.

    The outward iterations of :func:`rnea` alone: ``(ω, ω̇, v̇)`` of every link in its
    own frame {i} (9 values per link), with gravity as the base acceleration ``−g``.
    """
    n = len(q)
    wx = 0.0 * ext[G_X]
    wy = wx
    wz = wx
    dwx = wx
    dwy = wx
    dwz = wx
    ax = -ext[G_X]
    ay = -ext[G_Y]
    az = -ext[G_Z]
    motions = []
    for i in range(n):
        k = K[i]
        pr = k[PRISMATIC] > 0.5
        px, py, pz = origin(k, q[i], pr)
        t1 = cross(dwx, dwy, dwz, px, py, pz)
        t2 = cross(wx, wy, wz, px, py, pz)
        t3 = cross(wx, wy, wz, t2[0], t2[1], t2[2])
        ax, ay, az = rot_t(
            k, c[i], s[i], pr, t1[0] + t3[0] + ax, t1[1] + t3[1] + ay, t1[2] + t3[2] + az
        )
        rwx, rwy, rwz = rot_t(k, c[i], s[i], pr, wx, wy, wz)
        rdx, rdy, rdz = rot_t(k, c[i], s[i], pr, dwx, dwy, dwz)
        if pr:
            wx, wy, wz = rwx, rwy, rwz
            dwx, dwy, dwz = rdx, rdy, rdz
            ax = ax + 2.0 * wy * qd[i]
            ay = ay - 2.0 * wx * qd[i]
            az = az + qdd[i]
        else:
            wx, wy, wz = rwx, rwy, rwz + qd[i]
            dwx = rdx + rwy * qd[i]
            dwy = rdy - rwx * qd[i]
            dwz = rdz + qdd[i]
        motions.append((wx, wy, wz, dwx, dwy, dwz, ax, ay, az))
    return motions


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
    by side). ``Y`` must be zero on entry (entries with ``i > j`` are not written).
    """
    motions = link_motions(K, c, s, q, qd, qdd, ext)
    zero = 0.0 * ext[G_X]
    axes = no_axes(zero)
    for j in range(len(q)):
        axes.append(carry_axes(K[j], c[j], s[j], q[j], zero, axes))
        link_block(axes, motions[j], Y, LINK_PARAMETERS * j)


def no_axes(zero):
    """Return an empty list of axes, typed (numba cannot type ``[]`` passed on unappended)."""
    return [joint_axis(False, zero)][:0]


def carry_axes(k, c, s, q, zero, axes):
    """
    Carry the axes of joints 0..j−1 out into frame {j} (joint row ``k``).

    Returns joint j's own axis, for the caller to append.
    """
    pr = k[PRISMATIC] > 0.5
    px, py, pz = origin(k, q, pr)
    for i in range(len(axes)):
        axes[i] = axis_to_child(k, c, s, pr, px, py, pz, axes[i])
    return joint_axis(pr, zero)


def link_block(axes, motion, Y, col0):
    """
    Write one link's 10 columns ``col0 .. col0 + 9`` of the regressor into ``Y``.

    ``axes``: the axes of joints 0..j in the link's frame {j} (:func:`carry_axes`);
    ``motion``: its ``(ω, ω̇, v̇)`` from :func:`link_motions`. Rows 0..j are written.
    """
    wx, wy, wz, dwx, dwy, dwz, ax, ay, az = motion
    for p in range(LINK_PARAMETERS):
        f0, f1, f2, n0, n1, n2 = body_regressor_column(p, wx, wy, wz, dwx, dwy, dwz, ax, ay, az)
        col = col0 + p
        for i in range(len(axes)):
            a = axes[i]
            Y[i][col] = a[0] * n0 + a[1] * n1 + a[2] * n2 + a[3] * f0 + a[4] * f1 + a[5] * f2


def link_regressor(K, c, s, q, motion, j, Y, col0):
    """
    Link ``j``'s block of :func:`regressor` alone, into the columns ``col0 .. col0 + 9``.

    The payload's regressor (``node/payload_window.py``): :func:`carry_axes` up to {j},
    then :func:`link_block`. Rows ``0 .. j`` are written, the others not.
    """
    zero = 0.0 * q[0]
    axes = no_axes(zero)
    for m in range(j + 1):
        axes.append(carry_axes(K[m], c[m], s[m], q[m], zero, axes))
    link_block(axes, motion, Y, col0)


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


def ldl_solve(M, x):
    """
    Solve ``M x = b`` in place (``b`` given in ``x``) for a symmetric positive definite ``M``.

    ``M = L D Lᵀ`` (unit lower ``L`` below the diagonal of ``M``, ``D`` on it, overwriting
    ``M``): the Cholesky factorisation without square roots, so the same source runs on floats,
    arrays and symbols. A caller checks ``D > 0`` (the diagonal of ``M`` afterwards).
    """
    n = len(x)
    for j in range(n):
        d = M[j][j]
        for k in range(j):
            d = d - M[j][k] * M[j][k] * M[k][k]
        M[j][j] = d
        for i in range(j + 1, n):
            a = M[i][j]
            for k in range(j):
                a = a - M[i][k] * M[j][k] * M[k][k]
            M[i][j] = a / d
    for i in range(n):  # L y = b
        y = x[i]
        for k in range(i):
            y = y - M[i][k] * x[k]
        x[i] = y
    for j in range(n):  # Lᵀ x = D⁻¹ y, from the last row up
        i = n - 1 - j
        y = x[i] / M[i][i]
        for k in range(i + 1, n):
            y = y - M[k][i] * x[k]
        x[i] = y


def damped_wrench(J, r, lam2, A, F):
    """
    Tip wrench of the external torque ``r`` by damped least squares (doc/effort.md).

    ``F = −(J Jᵀ + λ² 1)⁻¹ J r`` (``lam2 = λ² > 0``, ``J``: 6 × n tool-frame Jacobian):
    ``A`` (6 × 6 scratch, left holding the ``L D Lᵀ`` factors) and ``F`` (6) are written.
    """
    n = len(r)
    for a in range(6):
        x = J[a][0] * r[0]
        for i in range(1, n):
            x = x + J[a][i] * r[i]
        F[a] = x
        for b in range(a + 1):
            y = J[a][0] * J[b][0]
            for i in range(1, n):
                y = y + J[a][i] * J[b][i]
            A[a][b] = y
            A[b][a] = y
        A[a][a] = A[a][a] + lam2
    ldl_solve(A, F)
    for a in range(6):
        F[a] = -F[a]


# ---------------------------------------------------------------------------- momentum observer
#: rows of the observer state (n columns): the residual r, ``p = M Θ̇`` and ``β`` of the last
#: sample, the gains K [1/s], then the 6 rows of the last sample's tool-frame Jacobian (one
#: array: every array argument of a compiled entry costs about 0.15 us of dispatch, measured)
OBS_R, OBS_P, OBS_BETA, OBS_GAIN, OBS_JACOBIAN = range(5)
OBS_ROWS = OBS_JACOBIAN + 6


def momentum_terms(K, qd, frames, G, tau, p, beta):
    """
    Momentum ``p = M Θ̇`` and its drive ``β = τ + Cᵀ Θ̇ − G`` of one sample, in O(n).

    ``frames`` of :func:`forward_kinematics`, ``G`` of :func:`rnea` with gravity only,
    ``tau`` the measured effort minus friction; world-frame spatial vectors as in
    :func:`coriolis`. With the link momenta ``μ_k = I_k v_k`` summed over links j.. into
    ``μ^C_j``: ``p_j = S_j · μ^C_j + a_j Θ̇_j`` (``a_j`` the armature), and, ``C`` being the
    Christoffel factorisation, ``(Cᵀ Θ̇)_j = ∂T/∂Θ_j = Ṡ_j · μ^C_j`` with ``Ṡ_j = v_j × S_j``
    (turning joint j carries links j.. rigidly about ``S_j``; doc/effort.md). No Coriolis
    matrix: 7 link momenta instead of the 49 entries of :func:`coriolis` for a Panda.
    Writes ``p`` and ``beta``.
    """
    n = len(qd)
    zero = 0.0 * qd[0]
    v = (zero, zero, zero, zero, zero, zero)
    axes = []
    rates = []
    momenta = []
    for i in range(n):
        f = frames[i]
        a = _world_axis(K[i], f, zero)
        v = _add6(v, _scale6(qd[i], a))
        axes.append(a)
        rates.append(_motion_cross(v, a))
        m, com, ic, io = _world_inertia(K[i], f)
        momenta.append(_inertia_apply(m, (m * com[0], m * com[1], m * com[2]), io, v))
    mu = (zero, zero, zero, zero, zero, zero)
    for b in range(n):
        j = n - 1 - b
        mu = _add6(mu, momenta[j])
        p[j] = _dot6(axes[j], mu) + K[j][ARMATURE] * qd[j]
        beta[j] = tau[j] + _dot6(rates[j], mu) - G[j]


def momentum_step(p, beta, decay, inv_h, state):
    """
    Advance the observer over one sampling interval ``h`` (doc/effort.md, "Observer").

    With the secant ``(p − p_last) / h`` and the trapezoid mean of ``β`` held over the
    interval, the filter ``ṙ = K (ṗ − β − r)`` is solved exactly:
    ``r ← drive − e^{−K h} (drive − r)`` (``decay[i] = e^{−K_i h}``, ``inv_h = 1 / h``).
    ``state`` rows OBS_R, OBS_P, OBS_BETA; ``p`` and ``beta`` become the last sample's.
    """
    r = state[OBS_R]
    p_last = state[OBS_P]
    beta_last = state[OBS_BETA]
    for i in range(len(p)):
        drive = (p[i] - p_last[i]) * inv_h - 0.5 * (beta[i] + beta_last[i])
        r[i] = drive - decay[i] * (drive - r[i])
        p_last[i] = p[i]
        beta_last[i] = beta[i]


def momentum_start(p, beta, state):
    """Start the integral at the first sample: ``r = 0``, ``p`` and ``beta`` kept."""
    for i in range(len(p)):
        state[OBS_R][i] = 0.0 * p[i]
        state[OBS_P][i] = p[i]
        state[OBS_BETA][i] = beta[i]


def forward_dynamics(K, c, s, q, qd, zero, tau, ext, M, qdd):
    """
    Compute the joint accelerations ``Θ̈`` (forward dynamics).

    ``Θ̈`` from ``M Θ̈ = τ − RNEA(Θ, Θ̇, 0; ext)`` (``zero``: n zeros; ``M``: scratch n×n,
    left holding the ``L D Lᵀ`` factors of the mass matrix).
    """
    rnea(K, c, s, q, qd, zero, ext, qdd)
    for i in range(len(q)):
        qdd[i] = tau[i] - qdd[i]
    crba(K, c, s, q, M)
    ldl_solve(M, qdd)


def kinetic_energy(K, c, s, q, qd):
    """
    Compute the kinetic energy in one outward pass.

    ``½ Θ̇ᵀ M Θ̇`` as ``Σ ½ (m |v_C|² + ωᵀ I ω + armature θ̇²)`` over the links: one outward
    pass (O(n)).
    """
    n = len(q)
    wx = 0.0 * qd[0]
    wy = wx
    wz = wx
    vx = wx
    vy = wx
    vz = wx
    e = wx
    for i in range(n):
        k = K[i]
        pr = k[PRISMATIC] > 0.5
        px, py, pz = origin(k, q[i], pr)
        # ^{i+1}v = R ᵀ (^iv + ^iω × ^iP_{i+1}) ;  ^{i+1}ω = Rᵀ ^iω  (+ the joint's own rate)
        t = cross(wx, wy, wz, px, py, pz)
        vx, vy, vz = rot_t(k, c[i], s[i], pr, vx + t[0], vy + t[1], vz + t[2])
        wx, wy, wz = rot_t(k, c[i], s[i], pr, wx, wy, wz)
        if pr:
            vz = vz + qd[i]
        else:
            wz = wz + qd[i]
        u = cross(wx, wy, wz, k[CX], k[CY], k[CZ])
        cx = vx + u[0]
        cy = vy + u[1]
        cz = vz + u[2]
        iw = inertia_times(k, wx, wy, wz)
        rot_e = wx * iw[0] + wy * iw[1] + wz * iw[2]
        rotor = k[ARMATURE] * qd[i] * qd[i]  # the armature's share of ½ Θ̇ᵀ M Θ̇
        e = e + 0.5 * (k[MASS] * (cx * cx + cy * cy + cz * cz) + rot_e + rotor)
    return e


def _motion_cross(a, b):
    """Spatial motion cross product ``a × b`` of ``(ω, v)`` 6-tuples (angular first)."""
    w = cross(a[0], a[1], a[2], b[0], b[1], b[2])
    u = cross(a[0], a[1], a[2], b[3], b[4], b[5])
    t = cross(a[3], a[4], a[5], b[0], b[1], b[2])
    return w[0], w[1], w[2], u[0] + t[0], u[1] + t[1], u[2] + t[2]


def _force_cross(a, f):
    """Return ``a ×* f``: motion ``a = (ω, v)`` acting on a force ``f = (n, f)``."""
    w = cross(a[0], a[1], a[2], f[0], f[1], f[2])
    u = cross(a[3], a[4], a[5], f[3], f[4], f[5])
    t = cross(a[0], a[1], a[2], f[3], f[4], f[5])
    return w[0] + u[0], w[1] + u[1], w[2] + u[2], t[0], t[1], t[2]


def _sym_times(i, x, y, z):
    """Symmetric 3×3 ``(xx, yy, zz, xy, xz, yz)`` times a vector."""
    return (
        i[0] * x + i[3] * y + i[4] * z,
        i[3] * x + i[1] * y + i[5] * z,
        i[4] * x + i[5] * y + i[2] * z,
    )


def _inertia_apply(m, h, i, a):
    """
    Apply a world-frame spatial inertia to a motion.

    World-frame spatial inertia (mass ``m``, first moment ``h``, rotational inertia ``i``
    about the origin) times motion ``a = (ω, v)``: ``(I ω + h × v, m v − h × ω)``.
    """
    u = _sym_times(i, a[0], a[1], a[2])
    t = cross(h[0], h[1], h[2], a[3], a[4], a[5])
    r = cross(h[0], h[1], h[2], a[0], a[1], a[2])
    return (
        u[0] + t[0],
        u[1] + t[1],
        u[2] + t[2],
        m * a[3] - r[0],
        m * a[4] - r[1],
        m * a[5] - r[2],
    )


def _add3(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def _add6(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]


def _scale6(x, a):
    return x * a[0], x * a[1], x * a[2], x * a[3], x * a[4], x * a[5]


def _dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


def _world_inertia(k, f):
    """
    Return a link's mass, centre of mass and inertia about it and about the origin.

    Link of kernel row ``k`` with pose ``f`` (frame row): ``(m, c, I_C, I_O)``, in world
    axes (inertias as ``(xx, yy, zz, xy, xz, yz)``).
    """
    m = k[MASS]
    # centre of mass and inertia about it, in world axes: c = R c_i + p, I_C = R I Rᵀ
    cx = f[R00] * k[CX] + f[R01] * k[CY] + f[R02] * k[CZ] + f[PX]
    cy = f[R10] * k[CX] + f[R11] * k[CY] + f[R12] * k[CZ] + f[PY]
    cz = f[R20] * k[CX] + f[R21] * k[CY] + f[R22] * k[CZ] + f[PZ]
    a0 = inertia_times(k, f[R00], f[R01], f[R02])  # I Rᵀ, column by column (rows of R)
    a1 = inertia_times(k, f[R10], f[R11], f[R12])
    a2 = inertia_times(k, f[R20], f[R21], f[R22])
    ic = (
        f[R00] * a0[0] + f[R01] * a0[1] + f[R02] * a0[2],
        f[R10] * a1[0] + f[R11] * a1[1] + f[R12] * a1[2],
        f[R20] * a2[0] + f[R21] * a2[1] + f[R22] * a2[2],
        f[R00] * a1[0] + f[R01] * a1[1] + f[R02] * a1[2],
        f[R00] * a2[0] + f[R01] * a2[1] + f[R02] * a2[2],
        f[R10] * a2[0] + f[R11] * a2[1] + f[R12] * a2[2],
    )
    # about the origin: I_O = I_C + m (|c|² 1 − c cᵀ)
    cc = cx * cx + cy * cy + cz * cz
    io = (
        ic[0] + m * (cc - cx * cx),
        ic[1] + m * (cc - cy * cy),
        ic[2] + m * (cc - cz * cz),
        ic[3] - m * cx * cy,
        ic[4] - m * cx * cz,
        ic[5] - m * cy * cz,
    )
    return m, (cx, cy, cz), ic, io


def _world_body(k, f, v):
    """
    Return a link's world-frame inertia, its rate and its momentum.

    Link of kernel row ``k`` with pose ``f`` (frame row) and world spatial velocity ``v``:
    its world-frame inertia ``(m, h, I_O)``, the rate ``(ḣ, İ_O)`` of it and its momentum.
    """
    m, com, ic, io = _world_inertia(k, f)
    cx, cy, cz = com
    h = (m * cx, m * cy, m * cz)
    # rates: ċ = v + ω × c ; İ_C = [ω]× I_C + ([ω]× I_C)ᵀ ; İ_O = İ_C + m (2 c·ċ 1 − ċ cᵀ − c ċᵀ)
    u = cross(v[0], v[1], v[2], cx, cy, cz)
    dx = v[3] + u[0]
    dy = v[4] + u[1]
    dz = v[5] + u[2]
    e0 = cross(v[0], v[1], v[2], ic[0], ic[3], ic[4])  # columns of [ω]× I_C
    e1 = cross(v[0], v[1], v[2], ic[3], ic[1], ic[5])
    e2 = cross(v[0], v[1], v[2], ic[4], ic[5], ic[2])
    cd = 2.0 * (cx * dx + cy * dy + cz * dz)
    dio = (
        2.0 * e0[0] + m * (cd - 2.0 * dx * cx),
        2.0 * e1[1] + m * (cd - 2.0 * dy * cy),
        2.0 * e2[2] + m * (cd - 2.0 * dz * cz),
        e1[0] + e0[1] - m * (dx * cy + cx * dy),
        e2[0] + e0[2] - m * (dx * cz + cx * dz),
        e2[1] + e1[2] - m * (dy * cz + cy * dz),
    )
    dh = (m * dx, m * dy, m * dz)
    mom = _inertia_apply(m, h, io, v)
    return m, h, io, dh, dio, mom


def _world_axis(k, f, zero):
    """
    Return the world-frame motion ``S`` of a unit rate of the joint of row ``k``, pose ``f``.

    ``(z, p × z)`` for a revolute joint about ``z`` through ``p`` (angular first, linear
    velocity of the point at the origin), ``(0, z)`` for a prismatic one.
    """
    zx = f[R02]
    zy = f[R12]
    zz = f[R22]
    if k[PRISMATIC] > 0.5:
        return (zero, zero, zero, zx, zy, zz)
    m = cross(f[PX], f[PY], f[PZ], zx, zy, zz)
    return (zx, zy, zz, m[0], m[1], m[2])


def coriolis(K, c, s, q, qd, frames, C):
    """
    Coriolis matrix ``C(Θ, Θ̇)`` with ``C Θ̇ = V`` and ``Ṁ = C + Cᵀ`` (Christoffel symbols).

    ``frames`` filled by :func:`forward_kinematics`. In world-frame spatial vectors (angular
    first), with joint axes ``S_i``, link velocities ``v_k`` and ``Ṡ_i = v_i × S_i``:
    ``C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)`` with ``B_k = ½ (İ_k + (I_k v_k) ×̄)``, so that
    ``B_k v_k = v_k ×* I_k v_k`` and ``B_k + B_kᵀ = İ_k``. Summed over the links k ≥ j
    (composite ``I^C``, ``İ^C``, momentum ``μ^C``, all linear): for ``i ≤ j``
    ``C_ij = S_i · (I^C_j Ṡ_j + B^C_j S_j)`` and ``C_ji = Ṡ_i · I^C_j S_j + S_i · B^Cᵀ_j S_j``.
    O(n) composite pass, O(n²) entries. Writes ``C[i][j]``.
    """
    n = len(q)
    zero = 0.0 * qd[0]
    z6 = (zero, zero, zero, zero, zero, zero)
    v = z6
    axes = []
    rates = []
    bodies = []
    for i in range(n):
        f = frames[i]
        a = _world_axis(K[i], f, zero)
        v = _add6(v, _scale6(qd[i], a))
        axes.append(a)
        rates.append(_motion_cross(v, a))
        bodies.append(_world_body(K[i], f, v))
    # composites of links j..n-1 (mass, first moment, inertia, their rates, momentum), tip first
    cm = zero
    ch = (zero, zero, zero)
    ci = z6
    cdh = ch
    cdi = z6
    cmu = z6
    for b in range(n):
        j = n - 1 - b
        m, h, io, dh, dio, mom = bodies[j]
        cm = cm + m
        ch = _add3(ch, h)
        ci = _add6(ci, io)
        cdh = _add3(cdh, dh)
        cdi = _add6(cdi, dio)
        cmu = _add6(cmu, mom)
        a = axes[j]
        ia = _inertia_apply(cm, ch, ci, axes[j])  # I^C S_j
        ir = _inertia_apply(cm, ch, ci, rates[j])  # I^C Ṡ_j
        da = _inertia_apply(zero, cdh, cdi, a)  # İ^C S_j (İ^C has no mass rate)
        xm = _force_cross(a, cmu)  # (μ^C ×̄) S_j = S_j ×* μ^C
        # B^C S_j = ½ (İ^C S_j + S_j ×* μ^C) ;  B^Cᵀ S_j = ½ (İ^C S_j − S_j ×* μ^C)
        f1 = _add6(ir, _scale6(0.5, _add6(da, xm)))
        f3 = _scale6(0.5, _add6(da, _scale6(-1.0, xm)))
        C[j][j] = _dot6(a, f1)
        for i in range(j):
            C[i][j] = _dot6(axes[i], f1)
            C[j][i] = _dot6(rates[i], ia) + _dot6(axes[i], f3)


def jacobian_to_tool(frames, qd, rates, J, Jdot):
    """
    Turn a base-frame Jacobian (and its rate) into tool-frame components.

    Base-frame ``J`` (and ``J̇`` if ``rates``) from :func:`jacobian` into tool-frame
    components, in place: ``J_T = diag(Rᵀ, Rᵀ) J``, ``J̇_T = diag(Rᵀ, Rᵀ) (J̇ − [ω_T]× J)``
    (``R = ^0R_{n+1}``, ``ω_T = J_ω Θ̇``).
    """
    n = len(qd)
    f = frames[n]
    wx = 0.0 * f[R00]
    wy = wx
    wz = wx
    if rates:
        for i in range(n):
            wx = wx + J[3][i] * qd[i]
            wy = wy + J[4][i] * qd[i]
            wz = wz + J[5][i] * qd[i]
    for i in range(n):
        for r in range(2):
            b = 3 * r
            # every new value computed before any is stored: on the vectorized path an entry
            # read from J is a view of J
            x = J[b][i]
            y = J[b + 1][i]
            z = J[b + 2][i]
            if rates:
                u = cross(wx, wy, wz, x, y, z)
                dx = Jdot[b][i] - u[0]
                dy = Jdot[b + 1][i] - u[1]
                dz = Jdot[b + 2][i] - u[2]
                Jdot[b][i] = f[R00] * dx + f[R10] * dy + f[R20] * dz
                Jdot[b + 1][i] = f[R01] * dx + f[R11] * dy + f[R21] * dz
                Jdot[b + 2][i] = f[R02] * dx + f[R12] * dy + f[R22] * dz
            tx = f[R00] * x + f[R10] * y + f[R20] * z
            ty = f[R01] * x + f[R11] * y + f[R21] * z
            tz = f[R02] * x + f[R12] * y + f[R22] * z
            J[b][i] = tx
            J[b + 1][i] = ty
            J[b + 2][i] = tz


def rnea_batch(K, c, s, q, qd, qdd, ext, tau):
    """:func:`rnea` for every row of ``(N, n)`` inputs (the compiled batch loop)."""
    for b in range(q.shape[0]):
        rnea(K, c[b], s[b], q[b], qd[b], qdd[b], ext, tau[b])


def crba_batch(K, c, s, q, M):
    """:func:`crba` for every row of ``(N, n)`` inputs into ``M`` of shape ``(N, n, n)``."""
    for b in range(q.shape[0]):
        crba(K, c[b], s[b], q[b], M[b])


def regressor_batch(K, c, s, q, qd, qdd, ext, velocity_threshold, lookahead, Y):
    """
    Run :func:`regressor` and :func:`joint_columns` on a batch.

    The full regressor of every row of ``(N, n)`` inputs into zeroed ``Y`` (N, n, 13n).
    """
    coulomb = coulomb_signal(qd, qdd, velocity_threshold, lookahead)
    for b in range(q.shape[0]):
        regressor(K, c[b], s[b], q[b], qd[b], qdd[b], ext, Y[b])
        joint_columns(qd[b], qdd[b], coulomb[b], Y[b])


def forward_dynamics_batch(K, c, s, q, qd, tau, ext, qdd):
    """
    Run :func:`forward_dynamics` on a batch.

    :func:`forward_dynamics` for every row of ``(N, n)`` inputs; False if a mass matrix
    is not positive definite.
    """
    n = q.shape[1]
    zero = np.zeros(n)
    M = np.empty((n, n))
    for b in range(q.shape[0]):
        forward_dynamics(K, c[b], s[b], q[b], qd[b], zero, tau[b], ext, M, qdd[b])
        for i in range(n):
            if not M[i, i] > 0.0:
                return False
    return True


def jacobian_batch(K, c, s, q, qd, tool, J, Jdot):
    """
    Run :func:`jacobian` on a batch.

    :func:`jacobian` (tool-frame components if ``tool``) for every row of ``(N, n)``
    inputs into ``J``, ``Jdot`` of shape ``(N, 6, n)``.
    """
    frames = np.empty((q.shape[1] + 1, FRAME_WIDTH))
    for b in range(q.shape[0]):
        forward_kinematics(K, c[b], s[b], q[b], frames)
        jacobian(K, c[b], s[b], q[b], qd[b], frames, J[b], Jdot[b])
        if tool:
            jacobian_to_tool(frames, qd[b], True, J[b], Jdot[b])


def coriolis_batch(K, c, s, q, qd, C):
    """:func:`coriolis` for every row of ``(N, n)`` inputs into ``C`` of shape ``(N, n, n)``."""
    frames = np.empty((q.shape[1] + 1, FRAME_WIDTH))
    for b in range(q.shape[0]):
        forward_kinematics(K, c[b], s[b], q[b], frames)
        coriolis(K, c[b], s[b], q[b], qd[b], frames, C[b])


def kinetic_energy_batch(K, c, s, q, qd, e):
    """:func:`kinetic_energy` for every row of ``(N, n)`` inputs into ``e[b]``."""
    for b in range(q.shape[0]):
        e[b] = kinetic_energy(K, c[b], s[b], q[b], qd[b])


# ------------------------------------------------------------------------ compiled entry points
#: rows of a model pack (:attr:`RobotModel.kernel_pack`) after the ``n + 1`` kernel rows,
#: each an ``ext`` vector (columns G_X..N_Z): inverse dynamics with gravity, inverse dynamics
#: without gravity (both with the model's contact wrench), gravity torques (gravity only)
PACK_ID = 1
PACK_ID_NO_GRAVITY = 2
PACK_GRAVITY = 3
PACK_EXTRA = 3


def _finite(q):
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    return True


def _trig(q, cs):
    """
    ``cs[0] = cos q``, ``cs[1] = sin q``.

    False (and nothing computed) if any ``q`` is non-finite.
    """
    if not _finite(q):
        return False
    for i in range(q.shape[0]):
        cs[0, i] = math.cos(q[i])
        cs[1, i] = math.sin(q[i])
    return True


def rnea_entry(P, e, q, qd, qdd, tau):
    """
    One :func:`rnea` call into ``tau`` for a model pack ``P`` and its ``ext`` row ``n + e``.

    Returns False (``tau`` untouched) when a length is not ``n`` or a value is non-finite: the
    caller then runs its own checks, which name the argument and the joint.
    """
    n = q.shape[0]
    if (
        P.shape[0] != n + 1 + PACK_EXTRA
        or qd.shape[0] != n
        or qdd.shape[0] != n
        or tau.shape[0] != n
        or e < 1
        or e > PACK_EXTRA
        or not (_finite(qd) and _finite(qdd))
    ):
        return False
    cs = np.empty((2, n))
    if not _trig(q, cs):
        return False
    rnea(P, cs[0], cs[1], q, qd, qdd, P[n + e], tau)
    return True


def rnea_packed_entry(P, e, b, tau):
    """
    Run :func:`rnea_entry` on ``q, qd, qdd`` packed in ``b``.

    ``b``: the ``3n`` float64 values of a caller's lists or tuples (one ``struct.pack``; the
    ``*_packed_entry`` functions below take their arguments so).
    """
    n = tau.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 3 * n and rnea_entry(P, e, x[:n], x[n:2 * n], x[2 * n:], tau)


def gravity_entry(P, q, tau):
    """
    Write ``G(Θ)`` into ``tau``.

    :func:`rnea` with ``Θ̇ = Θ̈ = 0`` and the pack's gravity row (returns False as
    :func:`rnea_entry` does).
    """
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or tau.shape[0] != n:
        return False
    cs = np.zeros((3, n))
    if not _trig(q, cs):
        return False
    rnea(P, cs[0], cs[1], q, cs[2], cs[2], P[n + PACK_GRAVITY], tau)
    return True


def crba_entry(P, q, M):
    """One :func:`crba` call into ``M`` (n×n; returns False as :func:`rnea_entry` does)."""
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or M.shape[0] != n or M.shape[1] != n:
        return False
    cs = np.empty((2, n))
    if not _trig(q, cs):
        return False
    crba(P, cs[0], cs[1], q, M)
    return True


def velocity_entry(P, q, qd, tau):
    """
    Compute the velocity torques ``V(Θ, Θ̇)``.

    ``V(Θ, Θ̇)`` into ``tau``: :func:`rnea` with ``Θ̈ = 0``, no gravity and no contact
    (returns False as :func:`rnea_entry` does).
    """
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n or tau.shape[0] != n:
        return False
    if not _finite(qd):
        return False
    cs = np.zeros((3, n))
    if not _trig(q, cs):
        return False
    rnea(P, cs[0], cs[1], q, qd, cs[2], np.zeros(EXT_WIDTH), tau)
    return True


def velocity_packed_entry(P, b, tau):
    """:func:`velocity_entry` on ``q, qd`` packed in ``b`` (see :func:`rnea_packed_entry`)."""
    n = tau.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and velocity_entry(P, x[:n], x[n:], tau)


def forward_dynamics_entry(P, q, qd, tau, qdd):
    """
    Compute the joint accelerations from a pack.

    One :func:`forward_dynamics` call (gravity and the model's contact wrench, the pack's
    ``PACK_ID`` row) into ``qdd``; False as :func:`rnea_entry`, or if ``M`` is not positive
    definite.
    """
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n or tau.shape[0] != n:
        return False
    if qdd.shape[0] != n or not (_finite(qd) and _finite(tau)):
        return False
    cs = np.zeros((3, n))
    if not _trig(q, cs):
        return False
    M = np.empty((n, n))
    forward_dynamics(P, cs[0], cs[1], q, qd, cs[2], tau, P[n + PACK_ID], M, qdd)
    for i in range(n):
        if not M[i, i] > 0.0:
            return False
    return True


def forward_dynamics_packed_entry(P, b, qdd):
    """:func:`forward_dynamics_entry` on ``q, qd, tau`` packed in ``b`` (3n values)."""
    n = qdd.shape[0]
    x = np.frombuffer(b, np.float64)
    if x.shape[0] != 3 * n:
        return False
    return forward_dynamics_entry(P, x[:n], x[n:2 * n], x[2 * n:], qdd)


def jacobian_entry(P, q, qd, tool, rates, J, Jdot):
    """
    Compute the Jacobian (and its rate) from a pack.

    :func:`jacobian` (``rates``: with ``J̇`` along ``qd``, else ``J`` alone), in tool-frame
    components if ``tool`` (:func:`jacobian_to_tool`), into ``J`` and ``Jdot`` (returns False
    as :func:`rnea_entry` does).
    """
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n:
        return False
    if J.shape[1] != n or Jdot.shape[1] != n or (rates and not _finite(qd)):
        return False
    cs = np.zeros((3, n))
    if not _trig(q, cs):
        return False
    frames = np.empty((n + 1, FRAME_WIDTH))
    forward_kinematics(P, cs[0], cs[1], q, frames)
    if rates:
        jacobian(P, cs[0], cs[1], q, qd, frames, J, Jdot)
    else:  # J alone (Jdot untouched): jacobian() 1.74 -> 1.35 us a call, measured
        jacobian_columns(P, frames, n, J)
    if tool:
        jacobian_to_tool(frames, qd, rates, J, Jdot)
    return True


def jacobian_packed_entry(P, b, tool, J, Jdot):
    """:func:`jacobian_entry` with its rate, ``q, qd`` packed in ``b`` (2n values)."""
    n = J.shape[1]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and jacobian_entry(P, x[:n], x[n:], tool, True, J, Jdot)


def coriolis_entry(P, q, qd, C):
    """One :func:`coriolis` call into ``C`` (n×n; returns False as :func:`rnea_entry` does)."""
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n or C.shape[0] != n:
        return False
    if C.shape[1] != n or not _finite(qd):
        return False
    cs = np.empty((2, n))
    if not _trig(q, cs):
        return False
    frames = np.empty((n + 1, FRAME_WIDTH))
    forward_kinematics(P, cs[0], cs[1], q, frames)
    coriolis(P, cs[0], cs[1], q, qd, frames, C)
    return True


def coriolis_packed_entry(P, b, C):
    """:func:`coriolis_entry` on ``q, qd`` packed in ``b`` (2n values)."""
    n = C.shape[0]
    x = np.frombuffer(b, np.float64)
    return x.shape[0] == 2 * n and coriolis_entry(P, x[:n], x[n:], C)


def kinetic_energy_entry(P, q, qd):
    """:func:`kinetic_energy`, or NaN where :func:`rnea_entry` returns False."""
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n or not _finite(qd):
        return math.nan
    cs = np.empty((2, n))
    if not _trig(q, cs):
        return math.nan
    return kinetic_energy(P, cs[0], cs[1], q, qd)


def kinetic_energy_packed_entry(P, b):
    """:func:`kinetic_energy_entry` on ``q, qd`` packed in ``b`` (2n values)."""
    n = P.shape[0] - 1 - PACK_EXTRA
    x = np.frombuffer(b, np.float64)
    if x.shape[0] != 2 * n:
        return math.nan
    return kinetic_energy_entry(P, x[:n], x[n:])


def regressor_entry(P, q, qd, qdd, velocity_threshold, lookahead, Y):
    """
    Write one state's full regressor into zeroed ``Y`` (n×13n).

    :func:`regressor` with the pack's gravity row (``PACK_GRAVITY``), then
    :func:`joint_columns` (returns False as :func:`rnea_entry` does).
    """
    n = q.shape[0]
    if P.shape[0] != n + 1 + PACK_EXTRA or qd.shape[0] != n or qdd.shape[0] != n:
        return False
    width = (LINK_PARAMETERS + JOINT_PARAMETERS) * n
    if Y.shape[0] != n or Y.shape[1] != width or not (_finite(qd) and _finite(qdd)):
        return False
    cs = np.empty((2, n))
    if not _trig(q, cs):
        return False
    regressor(P, cs[0], cs[1], q, qd, qdd, P[n + PACK_GRAVITY], Y)
    joint_columns(qd, qdd, coulomb_signal(qd, qdd, velocity_threshold, lookahead), Y)
    return True


def observer_terms_entry(P, q, qd, tau, h, state, M, G):
    """
    One sample of the momentum observer (``observer.MomentumObserver``) in one call.

    Trig, forward kinematics and the tool-frame Jacobian (into the state's OBS_JACOBIAN rows,
    kept for the tip wrench), then ``M`` (:func:`crba`) into ``M`` and ``G`` (:func:`rnea`,
    the pack's gravity row) into ``G``, :func:`momentum_terms` (same frames; no Coriolis
    matrix), and :func:`momentum_step` over ``h`` [s] with the OBS_GAIN row
    (:func:`momentum_start` when ``h`` is 0). ``tau``: measured effort minus friction. ``M``
    and ``G`` are what :func:`crba_entry` and :func:`gravity_entry` give (the same calls on
    the same trig): the node publishes them instead of computing them again. Returns False
    (nothing written) as :func:`rnea_entry` does.
    """
    n = q.shape[0]
    if (
        P.shape[0] != n + 1 + PACK_EXTRA
        or qd.shape[0] != n
        or tau.shape[0] != n
        or state.shape[0] != OBS_ROWS
        or state.shape[1] != n
        or M.shape[0] != n
        or M.shape[1] != n
        or G.shape[0] != n
        or not (_finite(qd) and _finite(tau))
    ):
        return False
    cs = np.zeros((3, n))
    if not _trig(q, cs):
        return False
    frames = np.empty((n + 1, FRAME_WIDTH))
    forward_kinematics(P, cs[0], cs[1], q, frames)
    J = state[OBS_JACOBIAN:]
    jacobian_columns(P, frames, n, J)
    jacobian_to_tool(frames, qd, False, J, J)
    crba(P, cs[0], cs[1], q, M)
    rnea(P, cs[0], cs[1], q, cs[2], cs[2], P[n + PACK_GRAVITY], G)
    p = np.empty(n)
    beta = np.empty(n)
    momentum_terms(P, qd, frames, G, tau, p, beta)
    if h > 0.0:
        decay = np.empty(n)
        for i in range(n):
            decay[i] = math.exp(-state[OBS_GAIN, i] * h)
        momentum_step(p, beta, decay, 1.0 / h, state)
    else:
        momentum_start(p, beta, state)
    return True


def observer_window_entry(
    P, q, qd, tau, h, state, M, G, R, F, lam2, L, bound, A, g, W, ring, batch, may_grow,
    t, horizon, tau_m, e, qf, qdf, qddf, T, check, check_mass, L_out, top_out, exceed,
):
    """
    Run the node's effort step in one call: ``(done, peak, top, outcome, out_peak)``.

    First the measured effort ``tau_m``: not finite, or above ``bound`` in magnitude, and
    ``done`` is -1 with ``peak`` its largest magnitude (NaN when not finite), nothing
    written. With ``e`` > 0, :func:`rnea_entry` ``(P, e, qf, qdf, qddf, T)``: the node's
    feedforward torques. Then :func:`observer_terms_entry` (``tau``: ``tau_m`` minus
    friction; ``M`` and ``G`` too) and :func:`_estimate_into` (``R``, ``F``, ``peak``,
    ``top``); with ``check``, :func:`output_checks` of ``T``, ``G``, ``M`` against ``bound``
    (``outcome``, ``out_peak``; else ``outcome`` -1); last :func:`window_reserve` and
    :func:`window_entry` on the ring ``W``, ``ring`` of the arm pack ``A``. A call whose
    code and data are not in the cache costs about 10 us in the node before it computes
    anything (measured): this one replaces five. ``done``: 0 (nothing written; the
    caller's general path names the problem), 1 (all but the window: another width, or
    full and ``may_grow``), 2 (all).
    """
    measured = peak_of(tau_m)
    if not measured <= bound:
        return -1, measured, 0.0, -1, 0.0
    n = q.shape[0]
    if R.shape[0] != n or F.shape[0] != 6 or L.shape[0] != n:
        return 0, 0.0, 0.0, -1, 0.0
    if e > 0 and not rnea_entry(P, e, qf, qdf, qddf, T):
        return 0, 0.0, 0.0, -1, 0.0
    if not observer_terms_entry(P, q, qd, tau, h, state, M, G):
        return 0, 0.0, 0.0, -1, 0.0
    peak, top = _estimate_into(state, lam2, L, R, F)
    outcome, out_peak = -1, 0.0
    if check and e > 0:
        outcome, out_peak = output_checks(T, G, M, check_mass, bound, L_out, top_out, exceed)
    if _window_step(A, g, W, ring, batch, may_grow, t, horizon, q, qd, tau_m):
        return 2, peak, top, outcome, out_peak
    return 1, peak, top, outcome, out_peak


def _estimate_into(state, lam2, L, R, F):
    """
    Copy ``r`` into ``R``, the damped wrench into ``F`` (``lam2 > 0``); ``(peak, top)``.

    :func:`estimate_peaks` of them (of ``r`` alone without the wrench).
    """
    r = state[OBS_R]
    for i in range(r.shape[0]):
        R[i] = r[i]
    if not lam2 > 0.0:
        return estimate_peaks(R, F[:0], L)
    A6 = np.empty((6, 6))
    damped_wrench(state[OBS_JACOBIAN:], r, lam2, A6, F)
    return estimate_peaks(R, F, L)


def estimate_peaks(r, F, L):
    """
    ``(peak, top)`` of an external-torque estimate ``r`` and its wrench ``F``.

    ``peak``: ``max |r_i|, |F_j|`` (NaN once one is NaN), for the plausibility bound;
    ``top``: ``max |r_i| L_i`` (``L``: the inverse collision thresholds), for the collision
    flag. Sized by ``len``: the plain path runs it on Python lists.
    """
    peak = _peak(peak_of(r), peak_of(F))
    top = 0.0
    for i in range(len(r)):
        top = max(top, abs(r[i]) * L[i])
    return peak, top


def peak_of(x):
    """``max |x_i|`` (0 when empty; NaN once a value is NaN, it then stays NaN)."""
    peak = 0.0
    for i in range(len(x)):
        peak = _peak(peak, x[i])
    return peak


def _window_step(A, g, W, ring, batch, may_grow, t, horizon, q, qd, tau_m):
    """:func:`window_reserve`, then :func:`window_entry`; False (not stored) on other shapes."""
    n = q.shape[0]
    if (
        W.shape[1] != window_columns(n)[-1]
        or A.shape[0] != n + 1 + PACK_EXTRA
        or tau_m.shape[0] != n
        or g.shape[0] != 3
        or ring.shape[0] != RING_FIELDS
        or not window_reserve(W, ring, t, horizon, batch, may_grow)
    ):
        return False
    due = ring[RING_DUE]
    window_entry(A, g, W, t, q, qd, tau_m, ring[RING_ROW], ring[RING_FIRST], due)
    ring[RING_TODO] -= due
    return True


#: what :func:`output_checks` found: published, torques not finite, gravity torques or M(q)
#: not finite, above the bound
OUTPUT_OK, OUTPUT_TAU_NON_FINITE, OUTPUT_TERMS_NON_FINITE, OUTPUT_IMPLAUSIBLE = range(4)


def output_checks(T, G, M, check_mass, bound, L, top, exceed):
    """
    Check the outputs the node would publish: ``(outcome, peak)``.

    ``T`` the feedforward torques, ``G`` the gravity torques, ``M`` (when ``check_mass``) the
    mass matrix: every value finite, and ``peak = max |T_i|, |G_i|`` at most ``bound``
    (else the OUTPUT_* outcome says which, and nothing is written). When published, the
    effort-limit statistics: ``exceed[i] += 1`` when ``|T_i| L_i > 1`` and
    ``top[i] = max(top[i], |T_i| L_i)`` (``L``: the inverse effort limits). Indexed as
    ``M[i][j]`` and sized by ``len``: the plain path runs it on Python lists.
    """
    n = len(T)
    for i in range(n):
        if not math.isfinite(T[i]):
            return OUTPUT_TAU_NON_FINITE, math.nan
    peak = 0.0
    for i in range(n):
        if not math.isfinite(G[i]):
            return OUTPUT_TERMS_NON_FINITE, math.nan
        peak = max(peak, abs(T[i]), abs(G[i]))
    if check_mass:
        for i in range(n):
            for j in range(n):
                if not math.isfinite(M[i][j]):
                    return OUTPUT_TERMS_NON_FINITE, math.nan
    if peak > bound:
        return OUTPUT_IMPLAUSIBLE, peak
    for i in range(n):
        ratio = abs(T[i]) * L[i]
        if ratio > 1.0:
            exceed[i] += 1
        if ratio > top[i]:
            top[i] = ratio
    return OUTPUT_OK, peak


def output_checks_entry(T, G, M, check_mass, bound, L, top, exceed):
    """:func:`output_checks` on arrays (``(-1, nan)`` on wrong lengths, nothing written)."""
    n = T.shape[0]
    if G.shape[0] != n or L.shape[0] != n or top.shape[0] != n or exceed.shape[0] != n:
        return -1, math.nan
    if check_mass and (M.shape[0] != n or M.shape[1] != n):
        return -1, math.nan
    return output_checks(T, G, M, check_mass, bound, L, top, exceed)


#: the state of the node's payload window ring (``node.payload_window``): its first row, its
#: samples, the newest samples without payload rows, and the last reservation (the row, the
#: first row due, the rows due)
RING_START, RING_COUNT, RING_TODO, RING_ROW, RING_FIRST, RING_DUE = range(6)
RING_FIELDS = 6


def window_reserve(W, ring, t, horizon, batch, may_grow):
    """
    Drop the samples before ``horizon`` from the ring ``W``, ``ring``; claim a row for ``t``.

    Full: the oldest sample goes, unless ``may_grow`` (then False: the caller grows ``W``
    and calls again). Writes the reservation: the row (its time set to ``t``), and the
    samples before the newest without payload rows, never the window's first, once
    ``batch`` of them wait (:func:`window_entry`'s ``first``, ``count``; else 0 rows).
    """
    cap = W.shape[0]
    start = ring[RING_START]
    count = ring[RING_COUNT]
    while count > 0 and W[start, WIN_T] < horizon:
        start = (start + 1) % cap
        count -= 1
    ring[RING_START] = start
    ring[RING_COUNT] = count
    if count == cap:
        if may_grow:
            return False
        start = (start + 1) % cap  # full: the oldest goes
        count -= 1
    k = (start + count) % cap
    count += 1
    ring[RING_START] = start
    ring[RING_COUNT] = count
    W[k, WIN_T] = t
    due = min(ring[RING_TODO], count - 2)
    ring[RING_TODO] += 1
    if due < batch:
        due = 0
    ring[RING_ROW] = k
    ring[RING_FIRST] = (k - due) % cap
    ring[RING_DUE] = due
    return True


def _peak(peak, x):
    """``max(peak, |x|)``, NaN once a value is NaN (it then stays NaN)."""
    a = abs(x)
    if a > peak or a != a:
        return a
    return peak


def wrench_entry(J, r, lam2, F):
    """One :func:`damped_wrench` call into ``F`` (False, nothing written, on wrong shapes)."""
    n = r.shape[0]
    if J.shape[0] != 6 or J.shape[1] != n or F.shape[0] != 6 or not lam2 > 0.0:
        return False
    A = np.empty((6, 6))
    damped_wrench(J, r, lam2, A, F)
    return True


#: columns of a row of the node's payload window (``node.payload_window``), one row per
#: sample: the time, 1.0 once the sample's payload rows are stored (else 0.0), the unit
#: gravity direction in the tool frame (3), then :func:`window_columns`' blocks
WIN_T, WIN_STORED, WIN_GX, WIN_GY, WIN_GZ = range(5)
WIN_BLOCKS = 5


def window_columns(n):
    """
    First columns of the n-wide blocks of a window row and the row's width.

    ``(q, qd, tau, qdd, target, rows, width)``: ``q``, ``Θ̇``, the measured effort, ``Θ̈``,
    the target ``τ_m − τ_arm`` (n each), then the last link's block of :func:`regressor`
    (n × LINK_PARAMETERS, row-major).
    """
    q = WIN_BLOCKS
    qd = q + n
    tau = qd + n
    qdd = tau + n
    target = qdd + n
    rows = target + n
    return q, qd, tau, qdd, target, rows, rows + LINK_PARAMETERS * n


def window_entry(P, g, W, t, q, qd, tau, k, first, count):
    """
    Store a sample in row ``k`` of the window ``W``; then the payload rows of ``count`` rows.

    The rows ``first .. first + count - 1`` (modulo the ring's length), each with both
    neighbours in the window: ``Θ̈`` (numpy.gradient's central difference of ``Θ̇`` over the
    times), the last link's block of :func:`regressor` (the payload's regressor before the
    map from tool-frame parameters, which the service applies to the sums), the target
    (``τ_m`` minus :func:`rnea` of the arm pack ``P``: gravity, its zero contact; friction is
    the caller's), the unit gravity ``g`` in the tool frame and WIN_STORED = 1 (0 when a value
    is not finite). False (nothing written) on wrong shapes.
    """
    n = q.shape[0]
    cq, cqd, ctau, cqdd, ctarget, crows, width = window_columns(n)
    if (
        P.shape[0] != n + 1 + PACK_EXTRA
        or qd.shape[0] != n
        or tau.shape[0] != n
        or W.shape[1] != width
        or g.shape[0] != 3
    ):
        return False
    row = W[k]
    row[WIN_T] = t
    row[WIN_STORED] = 0.0
    for i in range(n):
        row[cq + i] = q[i]
        row[cqd + i] = qd[i]
        row[ctau + i] = tau[i]
    size = W.shape[0]
    for b in range(count):
        k1 = (first + b) % size
        W[k1, WIN_STORED] = 0.0
        if _window_rows(P, g, W[(k1 - 1) % size], W[k1], W[(k1 + 1) % size], n):
            W[k1, WIN_STORED] = 1.0
    return True


def _window_rows(P, g, before, row, after, n):
    """Compute the payload rows of window row ``row`` (:func:`window_entry`); False: not finite."""
    cq, cqd, ctau, cqdd, ctarget, crows, width = window_columns(n)
    dx1 = row[WIN_T] - before[WIN_T]
    dx2 = after[WIN_T] - row[WIN_T]
    if not (dx1 > 0.0 and dx2 > 0.0):
        return False
    # numpy.gradient's second-order interior weights for uneven spacing
    wa = -dx2 / (dx1 * (dx1 + dx2))
    wb = (dx2 - dx1) / (dx1 * dx2)
    wc = dx1 / (dx2 * (dx1 + dx2))
    for i in range(n):
        row[cqdd + i] = wa * before[cqd + i] + wb * row[cqd + i] + wc * after[cqd + i]
    q = row[cq:cq + n]
    qd = row[cqd:cqd + n]
    qdd = row[cqdd:cqdd + n]
    if not (_finite(qd) and _finite(qdd) and _finite(row[ctau:ctau + n])):
        return False
    cs = np.zeros((2, n))
    if not _trig(q, cs):
        return False
    tau = np.empty(n)
    rnea(P, cs[0], cs[1], q, qd, qdd, P[n + PACK_ID], tau)
    for i in range(n):
        row[ctarget + i] = row[ctau + i] - tau[i]
    motions = link_motions(P, cs[0], cs[1], q, qd, qdd, P[n + PACK_GRAVITY])
    Y = row[crows:width].reshape((n, LINK_PARAMETERS))
    link_regressor(P, cs[0], cs[1], q, motions[n - 1], n - 1, Y, 0)
    frames = np.empty((n + 1, FRAME_WIDTH))
    forward_kinematics(P, cs[0], cs[1], q, frames)
    f = frames[n]
    row[WIN_GX] = f[R00] * g[0] + f[R10] * g[1] + f[R20] * g[2]
    row[WIN_GY] = f[R01] * g[0] + f[R11] * g[1] + f[R21] * g[2]
    row[WIN_GZ] = f[R02] * g[0] + f[R12] * g[1] + f[R22] * g[2]
    return True
