"""The algorithms, written once in scalar arithmetic.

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
more than a literal index). Equation numbers (§) refer to ``doc/equations.md``.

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
#: ``τ`` and to the diagonal of ``M`` (doc/identification.md)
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


def cross(ax, ay, az, bx, by, bz):
    """a × b."""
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
    """Recursive Newton-Euler inverse dynamics (doc/equations.md §3-§5).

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
    """Composite-rigid-body mass matrix ``M(Θ)`` (O(n²)).

    Composite bodies are accumulated tip to base with the parallel-axis theorem
    (equations.md, "Inertia"); the force that a unit joint acceleration of joint i needs
    (``Θ̇ = 0``, gravity off: column i of ``M``, equations.md "Structure") is then carried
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
    """Poses of joint frames {1..n} and the tool frame {n+1} in the base frame {0}.

    ``frames[i] = [R (9, row-major), p (3)]`` as 12 entries, ``^0T_{i+1}``; ``frames[n]``
    is the tool frame. Chains ``^0T_i = ^0T_{i-1} ^{i-1}T_i`` (equations.md, "Link frames").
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


def jacobian(K, c, s, q, qd, frames, J, Jdot):
    """Geometric Jacobian of the tool frame in the base frame, and its time derivative.

    Column i: revolute ``[z_i × (p_T − p_i); z_i]``, prismatic ``[z_i; 0]`` (linear rows
    first), with ``z_i``, ``p_i`` of joint frame {i} from :func:`forward_kinematics`
    (``frames`` filled). ``Jdot = dJ/dt`` along ``qd``: ``ż_i = ω_i × z_i``,
    ``d/dt (p_T − p_i) = v_T − v_i``.
    """
    n = len(q)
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
    """The outward iterations of :func:`rnea` alone: ``(ω, ω̇, v̇)`` of every link in its
    own frame {i} (9 values per link), with gravity as the base acceleration ``−g``."""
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
    """The wrench ``(f, n)`` about the origin of {i}, axes of {i}, per unit of link parameter
    ``p``: Newton-Euler about the origin, ``f = m v̇ + ω̇ × h + ω × (ω × h)``,
    ``n = I_o ω̇ + ω × I_o ω + h × v̇`` with ``h = m·c`` (doc/identification.md)."""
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


def regressor(K, c, s, q, qd, qdd, ext, Y):
    """Link part of the joint-torque regressor: ``Y[i][LINK_PARAMETERS·j + p] = ∂τ_i/∂π_jp``.

    ``τ`` of :func:`rnea` (gravity from ``ext``; the contact entries of ``ext`` are not used,
    they are not linear in the link parameters) equals ``Y π`` for the link parameters ``π``
    (P_M..P_IZZ per link). Each link's body regressor is carried inwards with the inward
    iteration transforms ``f = R f``, ``n = R n + P × R f``. ``Y`` must be zero on entry
    (entries with ``i > j`` are not written).
    """
    n = len(q)
    motions = link_motions(K, c, s, q, qd, qdd, ext)
    for j in range(n):
        wx, wy, wz, dwx, dwy, dwz, ax, ay, az = motions[j]
        for p in range(LINK_PARAMETERS):
            f0, f1, f2, n0, n1, n2 = body_regressor_column(
                p, wx, wy, wz, dwx, dwy, dwz, ax, ay, az
            )
            col = LINK_PARAMETERS * j + p
            for b in range(j + 1):
                i = j - b
                k = K[i]
                pr = k[PRISMATIC] > 0.5
                Y[i][col] = f2 if pr else n2
                if i > 0:  # carry into frame i-1
                    rf = rot(k, c[i], s[i], pr, f0, f1, f2)
                    rn = rot(k, c[i], s[i], pr, n0, n1, n2)
                    px, py, pz = origin(k, q[i], pr)
                    pxf = cross(px, py, pz, rf[0], rf[1], rf[2])
                    f0, f1, f2 = rf
                    n0 = rn[0] + pxf[0]
                    n1 = rn[1] + pxf[1]
                    n2 = rn[2] + pxf[2]


def rnea_batch(K, c, s, q, qd, qdd, ext, tau):
    """:func:`rnea` for every row of ``(N, n)`` inputs (the compiled batch loop)."""
    for b in range(q.shape[0]):
        rnea(K, c[b], s[b], q[b], qd[b], qdd[b], ext, tau[b])


def crba_batch(K, c, s, q, M):
    """:func:`crba` for every row of ``(N, n)`` inputs into ``M`` of shape ``(N, n, n)``."""
    for b in range(q.shape[0]):
        crba(K, c[b], s[b], q[b], M[b])


def regressor_batch(K, c, s, q, qd, qdd, ext, Y):
    """:func:`regressor` for every row of ``(N, n)`` inputs into zeroed ``Y`` (N, n, 10n)."""
    for b in range(q.shape[0]):
        regressor(K, c[b], s[b], q[b], qd[b], qdd[b], ext, Y[b])


# ---------------------------------------------------------------------------- compiled entry points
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
    """``cs[0] = cos q``, ``cs[1] = sin q``; False (and nothing computed) if any ``q`` is non-finite."""
    if not _finite(q):
        return False
    for i in range(q.shape[0]):
        cs[0, i] = math.cos(q[i])
        cs[1, i] = math.sin(q[i])
    return True


def rnea_entry(P, e, q, qd, qdd, tau):
    """One :func:`rnea` call into ``tau`` for a model pack ``P`` and its ``ext`` row ``n + e``.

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


def gravity_entry(P, q, tau):
    """``G(Θ)`` into ``tau``: :func:`rnea` with ``Θ̇ = Θ̈ = 0`` and the pack's gravity row
    (returns False as :func:`rnea_entry` does)."""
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
