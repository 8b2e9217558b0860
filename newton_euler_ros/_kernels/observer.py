"""
The momentum observer's kernels and the tip wrench (doc/equations.md §12.2, §12.3).
"""

from .layout import ARMATURE
from .mass_matrix import ldl_solve
from .newton_euler import parent_of
from .spatial import add6
from .spatial import dot6
from .spatial import inertia_apply
from .spatial import world_inertia
from .spatial import world_motions


#: rows of the observer state (n columns): the residual r, ``p = M Θ̇`` and ``β`` of the last
#: sample, the gains K [1/s], then the 6 rows of the last sample's tool-frame Jacobian (one
#: array: every array argument of a compiled entry costs about 0.15 us of dispatch, measured)
OBS_R, OBS_P, OBS_BETA, OBS_GAIN, OBS_JACOBIAN = range(5)
OBS_ROWS = OBS_JACOBIAN + 6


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


def momentum_terms(K, qd, frames, G, tau, p, beta):
    """
    Momentum ``p = M Θ̇`` and its drive ``β = τ + Cᵀ Θ̇ − G`` of one sample, in O(n).

    ``frames`` of :func:`forward_kinematics`, ``G`` of :func:`rnea` with gravity only,
    ``tau`` the measured effort minus friction; world-frame spatial vectors as in
    :func:`coriolis`. With the link momenta ``μ_k = I_k v_k`` summed over j's subtree into
    ``μ^C_j``: ``p_j = S_j · μ^C_j + a_j Θ̇_j`` (``a_j`` the armature), and, ``C`` being the
    Christoffel factorisation, ``(Cᵀ Θ̇)_j = ∂T/∂Θ_j = Ṡ_j · μ^C_j`` with ``Ṡ_j = v_j × S_j``
    (turning joint j carries links j.. rigidly about ``S_j``; doc/effort.md). No Coriolis
    matrix: 7 link momenta instead of the 49 entries of :func:`coriolis` for a Panda.
    Writes ``p`` and ``beta``.
    """
    n = len(qd)
    zero = 0.0 * qd[0]
    axes, rates, velocities = world_motions(K, qd, frames)
    subtree = [(zero, zero, zero, zero, zero, zero)] * n  # μ^C_j, summed over j's subtree
    for b in range(n):
        j = n - 1 - b
        m, com, ic, io = world_inertia(K[j], frames[j])
        h = (m * com[0], m * com[1], m * com[2])
        mu = add6(subtree[j], inertia_apply(m, h, io, velocities[j]))  # + link j's μ_j
        subtree[j] = mu
        a = parent_of(K, j)
        if a >= 0:
            subtree[a] = add6(subtree[a], mu)
        p[j] = dot6(axes[j], mu) + K[j][ARMATURE] * qd[j]
        beta[j] = tau[j] + dot6(rates[j], mu) - G[j]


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


def _peak(peak, x):
    """``max(peak, |x|)``, NaN once a value is NaN (it then stays NaN)."""
    a = abs(x)
    if a > peak or a != a:
        return a
    return peak
