"""
Recursive Newton-Euler: the outward recursion, the inward recursion, and ``rnea``.

The two passes are the ones Pinocchio and the Robotics Toolbox call the *forward pass* and the
*backward pass*:

* :func:`outward` (forward pass, doc/equations.md §4): each link's ``(ω, ω̇, v̇)`` from its
  parent's, from the base out (:func:`outward_step`, one link);
* :func:`inward` (backward pass, doc/equations.md §5): each link's ``(f, n)`` from its own
  inertial force and moment (:func:`body_wrench`, §3 and §4.3) and the wrench its child exerts
  (:func:`carried_parts`, :func:`wrench_to_parent`), from the tool in, and the joint torques.

Every pass takes a link's motion or wrench from one neighbour through one function of the joint
row. On a kinematic tree the neighbour is the parent ``λ(i)`` (:func:`parent_of`, the PARENT
column) outward and the sum over the children inward; a serial chain is the case
``λ(i) = i − 1`` with one child per link (doc/equations.md §5.3). The tool rows, one per tip,
carry each tip's contact wrench into the link it hangs from.

A *motion* is the 9-tuple ``(ωx, ωy, ωz, ω̇x, ω̇y, ω̇z, v̇x, v̇y, v̇z)`` of a link in its own frame
{i}; a *wrench* the 6-tuple ``(fx, fy, fz, nx, ny, nz)``, the moment about the origin of the
frame it is written in.
"""

from .layout import ARMATURE
from .layout import CX
from .layout import CY
from .layout import A0_X
from .layout import A0_Y
from .layout import A0_Z
from .layout import CZ
from .layout import DW0_X
from .layout import DW0_Y
from .layout import DW0_Z
from .layout import EXT_WIDTH
from .layout import F_X
from .layout import FRICTION_BAND
from .layout import G_X
from .layout import G_Y
from .layout import G_Z
from .layout import MASS
from .layout import PARENT
from .layout import PRISMATIC
from .layout import TIP_WRENCH
from .layout import W0_X
from .layout import W0_Y
from .layout import W0_Z
from .friction import add_friction
from .signature import inline
from .spatial import cross
from .spatial import inertia_times
from .spatial import origin
from .spatial import parent_of
from .spatial import rot
from .spatial import rot_t


def is_chain(K, n):
    """True if the ``n`` joints and the tool rows of ``K`` form a serial chain with one tip."""
    if len(K) != n + 1:
        return False
    for i in range(n + 1):
        if K[i][PARENT] != 0.0:
            return False
    return True


@inline
def tip_wrench(ext, t):
    """Tip ``t``'s contact wrench ``(f, n)`` of ``ext`` (F_X..N_Z for the first tip)."""
    o = F_X if t == 0 else EXT_WIDTH + TIP_WRENCH * (t - 1)
    return ext[o], ext[o + 1], ext[o + 2], ext[o + 3], ext[o + 4], ext[o + 5]


@inline
def base_motion(ext):
    """
    The motion of the base {0}: Craig's ``ω_0``, ``ω̇_0``, ``v̇_0`` (doc/equations.md §4.4, §4.5).

    ``ω_0``, ``ω̇_0`` are ``ext``'s W0_X..DW0_Z; gravity enters as part of the base
    acceleration, ``v̇_0 = a_0 − g`` (``a_0``: A0_X..A0_Z, gravity excluded; G_X..G_Z). Written
    ``−(g − a_0)``: for a fixed base (``a_0 = +0.0``) that is ``−g`` bit for bit, signed zeros
    included, so the fixed base's torques are those of before the base columns existed, bit
    for bit (compared on the shipped robots, upright and tilted gravity, both paths).
    """
    return (
        ext[W0_X],
        ext[W0_Y],
        ext[W0_Z],
        ext[DW0_X],
        ext[DW0_Y],
        ext[DW0_Z],
        -(ext[G_X] - ext[A0_X]),
        -(ext[G_Y] - ext[A0_Y]),
        -(ext[G_Z] - ext[A0_Z]),
    )


@inline
def outward_step(k, c, s, q, qd, qdd, parent):
    """
    One step of the outward recursion: link i's motion from its parent's (doc/equations.md §4).

    ``k``: joint i's kernel row, ``q``, ``qd``, ``qdd`` its position, rate and acceleration
    (``c``, ``s``: ``cos q``, ``sin q``); ``parent``: the motion of the link it hangs from, in
    that link's frame. Revolute §4.1, prismatic §4.2.
    """
    wx, wy, wz, dwx, dwy, dwz, ax, ay, az = parent
    pr = k[PRISMATIC] > 0.5
    px, py, pz = origin(k, q, pr)
    # ^iω̇_i × ^iP_{i+1} + ^iω_i × (^iω_i × ^iP_{i+1}) + ^iv̇_i   (in the parent's frame)
    t1 = cross(dwx, dwy, dwz, px, py, pz)
    t2 = cross(wx, wy, wz, px, py, pz)
    t3 = cross(wx, wy, wz, t2[0], t2[1], t2[2])
    ax, ay, az = rot_t(k, c, s, pr, t1[0] + t3[0] + ax, t1[1] + t3[1] + ay, t1[2] + t3[2] + az)
    rwx, rwy, rwz = rot_t(k, c, s, pr, wx, wy, wz)
    rdx, rdy, rdz = rot_t(k, c, s, pr, dwx, dwy, dwz)
    if pr:
        # ω, ω̇ carried over; v̇ += 2 ω × ḋ Ẑ + d̈ Ẑ
        return (
            rwx, rwy, rwz, rdx, rdy, rdz, ax + 2.0 * rwy * qd, ay - 2.0 * rwx * qd, az + qdd
        )
    # ω = R ω + θ̇ Ẑ ;  ω̇ = R ω̇ + (R ω) × θ̇ Ẑ + θ̈ Ẑ
    return rwx, rwy, rwz + qd, rdx + rwy * qd, rdy - rwx * qd, rdz + qdd, ax, ay, az


@inline
def outward(K, c, s, q, qd, qdd, ext):
    """
    The outward recursion (forward pass) of Newton-Euler, doc/equations.md §4.

    From the base's motion (:func:`base_motion`: the base columns and gravity of ``ext``) out,
    one :func:`outward_step` per joint from its parent's motion (:func:`parent_of`): returns
    the list of every link's motion, ``motions[i]`` that of the link joint i+1 moves, in its
    own frame {i+1}.

    Compiled into :func:`rnea` with :func:`inward` (:func:`~.signature.inline`): a compiled
    kernel that allocates or calls keeps numba's reference counts of its array arguments (a
    call each on entry and exit), and the two passes as calls of their own paid them twice;
    the list is allocated at its length once instead of grown by appends. Both together: the
    compiled Panda ``rnea`` 0.50-0.51 -> 0.47-0.48 us a batch sample (measured side by side).
    """
    base = base_motion(ext)
    motion = base  # the motion of the link of row i − 1, kept at hand for a chain
    motions = [base] * len(q)
    for i in range(len(q)):
        p = parent_of(K, i)
        if p != i - 1:  # a branch: its parent's motion (or the base's)
            motion = base if p < 0 else motions[p]
        motion = outward_step(K[i], c[i], s[i], q[i], qd[i], qdd[i], motion)
        motions[i] = motion
    return motions


@inline
def body_wrench(k, motion):
    """
    Link i's inertial force ``F_i`` and moment ``N_i`` from its motion, in {i} (§3, §4.3).

    ``v̇_C = ω̇ × P_C + ω × (ω × P_C) + v̇``, ``F = m v̇_C``, ``N = I ω̇ + ω × I ω``, about the
    centre of mass.
    """
    wx, wy, wz, dwx, dwy, dwz, ax, ay, az = motion
    u1 = cross(dwx, dwy, dwz, k[CX], k[CY], k[CZ])
    u2 = cross(wx, wy, wz, k[CX], k[CY], k[CZ])
    u3 = cross(wx, wy, wz, u2[0], u2[1], u2[2])
    m = k[MASS]
    iw = inertia_times(k, wx, wy, wz)
    idw = inertia_times(k, dwx, dwy, dwz)
    g = cross(wx, wy, wz, iw[0], iw[1], iw[2])
    return (
        m * (u1[0] + u3[0] + ax),
        m * (u1[1] + u3[1] + ay),
        m * (u1[2] + u3[2] + az),
        idw[0] + g[0],
        idw[1] + g[1],
        idw[2] + g[2],
    )


@inline
def carried_parts(k, c, s, q, prismatic, w):
    """
    The parts of a wrench of frame {i+1} carried into its parent's frame {i} (§5.1).

    ``k``: the child's joint row (at ``q``; ``c``, ``s``: cos, sin): ``(^iR_{i+1} f,
    ^iR_{i+1} n, ^iP_{i+1} × ^iR_{i+1} f)``, three 3-tuples.
    """
    rf = rot(k, c, s, prismatic, w[0], w[1], w[2])
    rn = rot(k, c, s, prismatic, w[3], w[4], w[5])
    px, py, pz = origin(k, q, prismatic)
    return rf, rn, cross(px, py, pz, rf[0], rf[1], rf[2])


@inline
def wrench_to_parent(k, c, s, q, prismatic, w):
    """
    Carry a wrench from frame {i+1} into the frame {i} of its parent (doc/equations.md §5.1).

    ``(^iR_{i+1} f, ^iR_{i+1} n + ^iP_{i+1} × ^iR_{i+1} f)`` (:func:`carried_parts`): the same
    wrench, its moment about the origin of {i}.
    """
    rf, rn, a = carried_parts(k, c, s, q, prismatic, w)
    return rf[0], rf[1], rf[2], rn[0] + a[0], rn[1] + a[1], rn[2] + a[2]


@inline
def inward_step(k, motion, carried):
    """
    One step of the inward recursion: link i's ``(f_i, n_i)`` (doc/equations.md §5.1).

    ``carried``: the wrench of its child in {i} (:func:`carried_parts`); adds the link's own
    ``F_i`` and ``N_i + P_Ci × F_i`` (:func:`body_wrench` of ``motion``), summed in the order
    of §5.1 (``N + R n + P_C × F + P × R f``).
    """
    rf, rn, a2 = carried
    fx, fy, fz, nx, ny, nz = body_wrench(k, motion)
    a1 = cross(k[CX], k[CY], k[CZ], fx, fy, fz)
    return (
        rf[0] + fx,
        rf[1] + fy,
        rf[2] + fz,
        nx + rn[0] + a1[0] + a2[0],
        ny + rn[1] + a1[1] + a2[1],
        nz + rn[2] + a1[2] + a2[2],
    )


@inline
def joint_torque(k, w, qdd):
    """``τ_i``: the wrench's axis component (§5.1) plus the armature's ``a_i q̈_i`` (§11.1)."""
    if k[PRISMATIC] > 0.5:
        return w[2] + k[ARMATURE] * qdd
    return w[5] + k[ARMATURE] * qdd


@inline
def inward(K, c, s, q, qdd, motions, ext, tau):
    """
    The inward recursion (backward pass) of Newton-Euler, doc/equations.md §5.

    From the wrenches the tips exert on the environment (:func:`tip_wrench` of ``ext``, each
    in its tool frame, §5.2) in: link i's wrench is :func:`inward_step` of its motion
    ``motions[i]`` (:func:`outward`) and the sum of its children's wrenches carried into {i}
    (:func:`carried_parts`, the tool rows for the tips; :func:`add_parts`), which is then
    carried on into its parent. Writes ``τ_i`` (:func:`joint_torque`) into ``tau[i]``.
    """
    n = len(q)
    zero = 0.0 * ext[G_X]
    # Every wrench goes from row i + 1 (the first tool row for i = n − 1) straight into row i
    # when that is its parent, as on a chain; a tree's other tips and children add theirs into
    # its link's sum, kept after the motions (``motions[n + i]``, flat). A list of sums for
    # every link cost a chain's compiled rnea 0.45 -> 0.6 us per Panda sample; this 0.5 us
    # (measured side by side with the chain-only kernel)
    tree = not is_chain(K, n)
    if tree:
        for i in range(n):
            motions.append((zero, zero, zero, zero, zero, zero, zero, zero, zero))
        for t in range(len(K) - n):
            p = parent_of(K, n + t)
            if t > 0 or p != n - 1:
                carried = carried_parts(K[n + t], 1.0, 0.0, 0.0, True, tip_wrench(ext, t))
                motions[n + p] = add_parts(motions[n + p], carried)
    w = tip_wrench(ext, 0)
    for j in range(n):
        i = n - 1 - j
        if i == n - 1:  # the tool frame: its fixed R and P
            carried = carried_parts(K[n], 1.0, 0.0, 0.0, True, w)
        else:
            kn = K[i + 1]
            carried = carried_parts(kn, c[i + 1], s[i + 1], q[i + 1], kn[PRISMATIC] > 0.5, w)
        if tree:  # row i + 1 (a joint or the first tool row) adds in only if i is its parent
            u = motions[n + i]
            if parent_of(K, i + 1) == i:
                u = add_parts(u, carried)
            carried = ((u[0], u[1], u[2]), (u[3], u[4], u[5]), (u[6], u[7], u[8]))
        w = inward_step(K[i], motions[i], carried)
        tau[i] = joint_torque(K[i], w, qdd[i])
        if tree:
            p = parent_of(K, i)
            if p >= 0 and p != i - 1:  # a branch: into its parent's sum
                k = K[i]
                carried = carried_parts(k, c[i], s[i], q[i], k[PRISMATIC] > 0.5, w)
                motions[n + p] = add_parts(motions[n + p], carried)


@inline
def add_parts(u, b):
    """A flat sum (9 values) plus :func:`carried_parts` ``b``, part by part."""
    return (
        u[0] + b[0][0], u[1] + b[0][1], u[2] + b[0][2],
        u[3] + b[1][0], u[4] + b[1][1], u[5] + b[1][2],
        u[6] + b[2][0], u[7] + b[2][1], u[8] + b[2][2],
    )


def rnea(K, c, s, q, qd, qdd, ext, tau):
    """
    Recursive Newton-Euler inverse dynamics (doc/equations.md §3-§5).

    :func:`outward`, then :func:`inward`. ``ext`` (columns of ``layout``): gravity in {0},
    Craig's ``f_{n+1}``, ``n_{n+1}`` in the tool frame (of every tip: :func:`tip_wrench`), the
    base's ``ω_0``, ``ω̇_0`` and linear acceleration (gravity excluded; together
    ``^0v̇_0 = a_0 − g``, :func:`base_motion`), the friction band. Writes ``τ_i`` into
    ``tau[i]``, plus the joint friction (§9, :func:`add_friction`) when ``ext``'s
    FRICTION_BAND is > 0.
    """
    inward(K, c, s, q, qdd, outward(K, c, s, q, qd, qdd, ext), ext, tau)
    if ext[FRICTION_BAND] > 0.0:
        add_friction(K, qd, qdd, ext, tau)
