"""
Small vector algebra on scalars: cross products, joint rotations, spatial motions and forces.

Every function returns tuples of scalars (floats, numpy arrays of a batch, sympy symbols), so
the same source runs on every path of the package (see the package docstring).
"""

from .layout import CX
from .layout import CY
from .layout import CZ
from .layout import IXX
from .layout import IXY
from .layout import IXZ
from .layout import IYY
from .layout import IYZ
from .layout import IZZ
from .layout import MASS
from .layout import PARENT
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
from .signature import inline


@inline
def parent_of(K, i):
    """``λ(i)``: the row of the joint that row ``i`` hangs from (−1: the base), its PARENT."""
    return i - 1 - int(K[i][PARENT])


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


def motion_cross(a, b):
    """Spatial motion cross product ``a × b`` of ``(ω, v)`` 6-tuples (angular first)."""
    w = cross(a[0], a[1], a[2], b[0], b[1], b[2])
    u = cross(a[0], a[1], a[2], b[3], b[4], b[5])
    t = cross(a[3], a[4], a[5], b[0], b[1], b[2])
    return w[0], w[1], w[2], u[0] + t[0], u[1] + t[1], u[2] + t[2]


def force_cross(a, f):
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


def inertia_apply(m, h, i, a):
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


def add3(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def add6(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]


def scale6(x, a):
    return x * a[0], x * a[1], x * a[2], x * a[3], x * a[4], x * a[5]


def dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


def world_inertia(k, f):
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


def world_body(k, f, v):
    """
    Return a link's world-frame inertia, its rate and its momentum.

    Link of kernel row ``k`` with pose ``f`` (frame row) and world spatial velocity ``v``:
    its world-frame inertia ``(m, h, I_O)``, the rate ``(ḣ, İ_O)`` of it and its momentum.
    """
    m, com, ic, io = world_inertia(k, f)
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
    mom = inertia_apply(m, h, io, v)
    return m, h, io, dh, dio, mom


def world_axis(k, f, zero):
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


@inline
def world_motions(K, qd, frames):
    """
    The world-frame outward pass of velocities: ``(axes, rates, velocities)`` per joint.

    ``frames`` of :func:`~newton_euler_ros._kernels.kinematics.forward_kinematics`: joint i's
    motion axis ``S_i`` (:func:`world_axis`), the velocity ``v_i = v_{λ(i)} + S_i θ̇_i`` of the
    link it moves and the axis rate ``Ṡ_i = v_i × S_i``, all spatial 6-tuples in world axes
    (angular first; what the Coriolis matrix and the momentum observer sum over).
    """
    zero = 0.0 * qd[0]
    base = (zero, zero, zero, zero, zero, zero)
    axes = []
    rates = []
    velocities = []
    for i in range(len(qd)):
        a = world_axis(K[i], frames[i], zero)
        p = parent_of(K, i)
        v = add6(base if p < 0 else velocities[p], scale6(qd[i], a))
        axes.append(a)
        rates.append(motion_cross(v, a))
        velocities.append(v)
    return axes, rates, velocities
