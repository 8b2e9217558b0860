"""
The Coriolis matrix (Christoffel factorisation) and the kinetic energy (doc/equations.md §6.5,
§12.1).
"""

from .layout import ARMATURE
from .layout import CX
from .layout import CY
from .layout import CZ
from .layout import MASS
from .layout import PRISMATIC
from .newton_euler import is_chain
from .newton_euler import parent_of
from .spatial import add3
from .spatial import add6
from .spatial import cross
from .spatial import dot6
from .spatial import force_cross
from .spatial import inertia_apply
from .spatial import inertia_times
from .spatial import origin
from .spatial import rot_t
from .spatial import scale6
from .spatial import world_body
from .spatial import world_motions


def kinetic_energy(K, c, s, q, qd):
    """
    Compute the kinetic energy in one outward pass.

    ``½ Θ̇ᵀ M Θ̇`` as ``Σ ½ (m |v_C|² + ωᵀ I ω + armature θ̇²)`` over the links: one outward
    pass (O(n)), each link's velocity from its parent's.
    """
    n = len(q)
    zero = 0.0 * qd[0]
    e = zero
    still = (zero, zero, zero, zero, zero, zero)  # the base
    moving = [still] * n  # each link's (v, ω) in its frame
    for i in range(n):
        k = K[i]
        p = parent_of(K, i)
        vx, vy, vz, wx, wy, wz = moving[p] if p >= 0 else still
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
        moving[i] = (vx, vy, vz, wx, wy, wz)
        u = cross(wx, wy, wz, k[CX], k[CY], k[CZ])
        cx = vx + u[0]
        cy = vy + u[1]
        cz = vz + u[2]
        iw = inertia_times(k, wx, wy, wz)
        rot_e = wx * iw[0] + wy * iw[1] + wz * iw[2]
        rotor = k[ARMATURE] * qd[i] * qd[i]  # the armature's share of ½ Θ̇ᵀ M Θ̇
        e = e + 0.5 * (k[MASS] * (cx * cx + cy * cy + cz * cz) + rot_e + rotor)
    return e


def coriolis(K, c, s, q, qd, frames, C):
    """
    Coriolis matrix ``C(Θ, Θ̇)`` with ``C Θ̇ = V`` and ``Ṁ = C + Cᵀ`` (Christoffel symbols).

    ``frames`` filled by :func:`forward_kinematics`. In world-frame spatial vectors (angular
    first), with joint axes ``S_i``, link velocities ``v_k`` and ``Ṡ_i = v_i × S_i``:
    ``C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)`` with ``B_k = ½ (İ_k + (I_k v_k) ×̄)``, so that
    ``B_k v_k = v_k ×* I_k v_k`` and ``B_k + B_kᵀ = İ_k``. Summed over the subtree of j
    (composite ``I^C``, ``İ^C``, momentum ``μ^C``, all linear): for ``i`` j or an ancestor
    ``C_ij = S_i · (I^C_j Ṡ_j + B^C_j S_j)`` and ``C_ji = Ṡ_i · I^C_j S_j + S_i · B^Cᵀ_j S_j``.
    O(n) composite pass, O(n·depth) entries (zero for joints on different branches).
    Writes ``C[i][j]``.
    """
    n = len(q)
    zero = 0.0 * qd[0]
    z3 = (zero, zero, zero)
    z6 = (zero, zero, zero, zero, zero, zero)
    axes, rates, velocities = world_motions(K, qd, frames)
    if not is_chain(K, n):  # a tree: the entries of unrelated joints stay zero
        for i in range(n):
            for j in range(n):
                C[i][j] = zero
    # composites of the subtrees (mass, first moment, inertia, their rates, momentum)
    subtree = [(zero, z3, z6, z3, z6, z6)] * n
    for b in range(n):
        j = n - 1 - b
        m, h, io, dh, dio, mom = world_body(K[j], frames[j], velocities[j])
        cm, ch, ci, cdh, cdi, cmu = subtree[j]
        cm = cm + m
        ch = add3(ch, h)
        ci = add6(ci, io)
        cdh = add3(cdh, dh)
        cdi = add6(cdi, dio)
        cmu = add6(cmu, mom)
        p = parent_of(K, j)
        if p >= 0:
            pm, ph, pi, pdh, pdi, pmu = subtree[p]
            subtree[p] = (pm + cm, add3(ph, ch), add6(pi, ci), add3(pdh, cdh), add6(pdi, cdi),
                          add6(pmu, cmu))
        a = axes[j]
        ia = inertia_apply(cm, ch, ci, axes[j])  # I^C S_j
        ir = inertia_apply(cm, ch, ci, rates[j])  # I^C Ṡ_j
        da = inertia_apply(zero, cdh, cdi, a)  # İ^C S_j (İ^C has no mass rate)
        xm = force_cross(a, cmu)  # (μ^C ×̄) S_j = S_j ×* μ^C
        # B^C S_j = ½ (İ^C S_j + S_j ×* μ^C) ;  B^Cᵀ S_j = ½ (İ^C S_j − S_j ×* μ^C)
        f1 = add6(ir, scale6(0.5, add6(da, xm)))
        f3 = scale6(0.5, add6(da, scale6(-1.0, xm)))
        C[j][j] = dot6(a, f1)
        i = p
        while i >= 0:  # the ancestors of j
            C[i][j] = dot6(axes[i], f1)
            C[j][i] = dot6(rates[i], ia) + dot6(axes[i], f3)
            i = parent_of(K, i)
