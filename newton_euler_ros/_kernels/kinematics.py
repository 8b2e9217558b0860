"""
Forward kinematics and the geometric Jacobian with its rate (doc/equations.md §1.2, §7).
"""

from .layout import PRISMATIC
from .layout import PX
from .layout import PY
from .layout import PZ
from .layout import R00
from .layout import R01
from .layout import R02
from .layout import R10
from .layout import R11
from .layout import R12
from .layout import R20
from .layout import R21
from .layout import R22
from .newton_euler import parent_of
from .spatial import cross
from .spatial import origin
from .spatial import rot


def forward_kinematics(K, c, s, q, frames):
    """
    Poses of joint frames {1..n} and the tool frames of the tips in the base frame {0}.

    ``frames[i] = [R (9, row-major), p (3)]`` as 12 entries, ``^0T_{i+1}``; ``frames[n + t]``
    is tip t's tool frame (``frames[n]`` that of a chain). Each from its parent's pose
    (:func:`~.newton_euler.parent_of`): ``^0T_i = ^0T_{λ(i)} ^{λ(i)}T_i``
    (doc/equations.md §1.2).
    """
    n = len(q)
    for i in range(len(frames)):
        k = K[i]
        if i >= n:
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
        p = parent_of(K, i)
        if p < 0:
            r00, r01, r02, t0 = 1.0, 0.0, 0.0, 0.0
            r10, r11, r12, t1 = 0.0, 1.0, 0.0, 0.0
            r20, r21, r22, t2 = 0.0, 0.0, 1.0, 0.0
        else:
            g = frames[p]
            r00, r01, r02, r10, r11, r12 = g[R00], g[R01], g[R02], g[R10], g[R11], g[R12]
            r20, r21, r22, t0, t1, t2 = g[R20], g[R21], g[R22], g[PX], g[PY], g[PZ]
        t0 = t0 + r00 * px + r01 * py + r02 * pz
        t1 = t1 + r10 * px + r11 * py + r12 * pz
        t2 = t2 + r20 * px + r21 * py + r22 * pz
        e0 = rot(k, ci, si, pr, 1.0, 0.0, 0.0)
        e1 = rot(k, ci, si, pr, 0.0, 1.0, 0.0)
        e2 = rot(k, ci, si, pr, 0.0, 0.0, 1.0)
        # new R = R_parent · R_local, R_local columns e0, e1, e2
        f = frames[i]
        f[R00] = r00 * e0[0] + r01 * e0[1] + r02 * e0[2]
        f[R10] = r10 * e0[0] + r11 * e0[1] + r12 * e0[2]
        f[R20] = r20 * e0[0] + r21 * e0[1] + r22 * e0[2]
        f[R01] = r00 * e1[0] + r01 * e1[1] + r02 * e1[2]
        f[R11] = r10 * e1[0] + r11 * e1[1] + r12 * e1[2]
        f[R21] = r20 * e1[0] + r21 * e1[1] + r22 * e1[2]
        f[R02] = r00 * e2[0] + r01 * e2[1] + r02 * e2[2]
        f[R12] = r10 * e2[0] + r11 * e2[1] + r12 * e2[2]
        f[R22] = r20 * e2[0] + r21 * e2[1] + r22 * e2[2]
        f[PX] = t0
        f[PY] = t1
        f[PZ] = t2


def on_path(K, n, tip):
    """
    ``mask[i]``: True for the joints on the path from the base to tip ``tip``.

    The joint the tip's tool row hangs from, and up through its parents.
    """
    mask = [False] * n
    a = parent_of(K, n + tip)
    while a >= 0:
        mask[a] = True
        a = parent_of(K, a)
    return mask


def jacobian_columns(K, frames, n, tip, J):
    """Compute the ``J`` part of :func:`jacobian` alone (``n`` joints, tip ``tip``)."""
    f = frames[n + tip]
    tx = f[PX]
    ty = f[PY]
    tz = f[PZ]
    mask = on_path(K, n, tip)
    for i in range(n):
        f = frames[i]
        zx = f[R02]
        zy = f[R12]
        zz = f[R22]
        if not mask[i]:  # a joint on another branch does not move this tip
            for r in range(6):
                J[r][i] = 0.0 * zx
        elif K[i][PRISMATIC] > 0.5:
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


def jacobian(K, c, s, q, qd, frames, tip, J, Jdot):
    """
    Geometric Jacobian of tip ``tip``'s tool frame in the base frame, and its time derivative.

    Column i: revolute ``[z_i × (p_T − p_i); z_i]``, prismatic ``[z_i; 0]`` (linear rows
    first), with ``z_i``, ``p_i`` of joint frame {i} from :func:`forward_kinematics`
    (``frames`` filled); zero for a joint not on the tip's path (:func:`on_path`).
    ``Jdot = dJ/dt`` along ``qd``: ``ż_i = ω_i × z_i``, ``d/dt (p_T − p_i) = v_T − v_i``,
    sums over the path's joints (the path is a chain: its joints before i are i's ancestors).
    """
    n = len(q)
    jacobian_columns(K, frames, n, tip, J)
    tx = frames[n + tip][PX]
    ty = frames[n + tip][PY]
    tz = frames[n + tip][PZ]
    mask = on_path(K, n, tip)
    # Σ_{k>i} J_v[:, k] θ̇_k for every i (one backward pass): the tool's motion due to the
    # joints after i, stored in after[n - 1 - i] (off-path columns are zero)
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
        if not mask[i]:
            for r in range(6):
                Jdot[r][i] = 0.0 * tx
            continue
        f = frames[i]
        zx = f[R02]
        zy = f[R12]
        zz = f[R22]
        if K[i][PRISMATIC] <= 0.5:  # ω_i = Σ_{k<=i on the path, revolute} z_k θ̇_k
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


def jacobian_to_tool(frames, qd, tip, rates, J, Jdot):
    """
    Turn a base-frame Jacobian (and its rate) into tool-frame components.

    Base-frame ``J`` (and ``J̇`` if ``rates``) from :func:`jacobian` into tool-frame
    components, in place: ``J_T = diag(Rᵀ, Rᵀ) J``, ``J̇_T = diag(Rᵀ, Rᵀ) (J̇ − [ω_T]× J)``
    (``R = ^0R_{n+1}`` of tip ``tip``, ``ω_T = J_ω Θ̇``).
    """
    n = len(qd)
    f = frames[n + tip]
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
