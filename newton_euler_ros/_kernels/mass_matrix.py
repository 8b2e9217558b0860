"""
The mass matrix by composite rigid bodies (CRBA), its ``L D Lᵀ`` solve and forward dynamics.
"""

from .layout import ARMATURE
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
from .layout import PRISMATIC
from .newton_euler import is_chain
from .newton_euler import parent_of
from .newton_euler import rnea
from .newton_euler import wrench_to_parent
from .signature import inline
from .spatial import origin
from .spatial import rot


@inline
def composite_to_parent(k, c, s, q, body):
    """
    Carry a composite body from frame {i+1} into frame {i} (``k``: joint i+1's row at ``q``).

    ``body = (m, h, I)``: mass, first moment ``h = m·c`` and the inertia about the frame's
    origin as ``(xx, yy, zz, xy, xz, yz)``. Rotation ``R I Rᵀ``, ``R h``, then the reference
    point moved by ``P`` (doc/equations.md §2.2, §2.3).
    """
    cm, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = body
    pr = k[PRISMATIC] > 0.5
    px, py, pz = origin(k, q, pr)
    r0 = rot(k, c, s, pr, 1.0, 0.0, 0.0)
    r1 = rot(k, c, s, pr, 0.0, 1.0, 0.0)
    r2 = rot(k, c, s, pr, 0.0, 0.0, 1.0)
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
    return (
        cm,
        g0 + cm * px,
        g1 + cm * py,
        g2 + cm * pz,
        rxx + d - (2.0 * px * g0 + cm * px * px),
        ryy + d - (2.0 * py * g1 + cm * py * py),
        rzz + d - (2.0 * pz * g2 + cm * pz * pz),
        rxy - (px * g1 + g0 * py + cm * px * py),
        rxz - (px * g2 + g0 * pz + cm * px * pz),
        ryz - (py * g2 + g1 * pz + cm * py * pz),
    )


@inline
def add_link(k, body):
    """
    Add link i itself to a composite body in its frame {i} (doc/equations.md §2.2, §2.5).

    Its inertia about the origin of {i} is ``^CI + m (P_Cᵀ P_C 1 − P_C P_Cᵀ)``.
    """
    cm, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = body
    m = k[MASS]
    x = k[CX]
    y = k[CY]
    z = k[CZ]
    return (
        cm + m,
        h0 + m * x,
        h1 + m * y,
        h2 + m * z,
        Ixx + k[IXX] + m * (y * y + z * z),
        Iyy + k[IYY] + m * (x * x + z * z),
        Izz + k[IZZ] + m * (x * x + y * y),
        Ixy + k[IXY] - m * x * y,
        Ixz + k[IXZ] - m * x * z,
        Iyz + k[IYZ] - m * y * z,
    )


def composites(K, c, s, q):
    """
    The composite bodies of the subtrees, each in the frame of its first joint (inward pass).

    ``composites(...)[i]`` is the composite of link i and every link beyond it, in {i}
    (:func:`add_link`; each composite carried into its parent's frame by
    :func:`composite_to_parent` and added there, :func:`add_bodies`). For a chain, links
    i..n−1.
    """
    n = len(q)
    zero = 0.0 * c[0]
    bodies = [(zero, zero, zero, zero, zero, zero, zero, zero, zero, zero)] * n
    for j in range(n):
        i = n - 1 - j
        body = add_link(K[i], bodies[i])
        bodies[i] = body
        p = parent_of(K, i)
        if p >= 0:
            bodies[p] = add_bodies(bodies[p], composite_to_parent(K[i], c[i], s[i], q[i], body))
    return bodies


@inline
def add_bodies(a, b):
    """The sum of two composite bodies ``(m, h, I)`` in the same frame (entry by entry)."""
    return (
        a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4],
        a[5] + b[5], a[6] + b[6], a[7] + b[7], a[8] + b[8], a[9] + b[9],
    )


@inline
def unit_wrench(k, body):
    """
    The wrench a unit acceleration of joint i needs from the composite ``body`` of links i..n.

    ``Θ̇ = 0``, gravity off, in {i} (doc/equations.md §6.2): revolute ``f = Ẑ × h``,
    ``n = I_o Ẑ``; prismatic ``f = m Ẑ``, ``n = h × Ẑ``.
    """
    cm, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = body
    zero = 0.0 * cm
    if k[PRISMATIC] > 0.5:
        return zero, zero, cm, h1, -h0, zero
    return -h1, h0, zero, Ixz, Iyz, Izz


def crba(K, c, s, q, M):
    """
    Composite-rigid-body mass matrix ``M(Θ)`` (O(n·depth)).

    Composite bodies are accumulated over the subtrees (:func:`composites`, the
    parallel-axis theorem of doc/equations.md §2.2); the wrench that a unit joint acceleration
    of joint i needs (``Θ̇ = 0``, gravity off: column i of ``M``, doc/equations.md §6.2,
    :func:`unit_wrench`) is then carried inwards through i's ancestors with the inward
    recursion's transform (:func:`~newton_euler_ros._kernels.newton_euler.wrench_to_parent`).
    Entries of two joints on different branches are zero. Writes the full symmetric matrix
    into ``M[i][j]``.
    """
    n = len(q)
    bodies = composites(K, c, s, q)
    zero = 0.0 * c[0]
    if not is_chain(K, n):  # a tree: the entries of unrelated joints stay zero
        for i in range(n):
            for j in range(n):
                M[i][j] = zero
    for j in range(n):
        i = n - 1 - j
        k = K[i]
        w = unit_wrench(k, bodies[i])
        M[i][i] = (w[2] if k[PRISMATIC] > 0.5 else w[5]) + k[ARMATURE]
        child = i
        a = parent_of(K, i)
        while a >= 0:  # carry from the frame of ``child`` into that of its parent ``a``
            kn = K[child]
            w = wrench_to_parent(kn, c[child], s[child], q[child], kn[PRISMATIC] > 0.5, w)
            axis = w[2] if K[a][PRISMATIC] > 0.5 else w[5]
            M[a][i] = axis
            M[i][a] = axis
            child = a
            a = parent_of(K, a)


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
