"""
The node's fused per-message step: observer, tip wrench, output checks and payload window in one
compiled call.

A call whose code and data are not in the cache costs about 10 us in the node before it computes
anything (measured): :func:`observer_window_entry` replaces five.
"""

import collections
import math

import numpy as np

from .entries import finite
from .entries import pack_split
from .entries import rnea_entry
from .entries import trig
from .friction import minus_friction
from .kinematics import forward_kinematics
from .kinematics import jacobian_columns
from .kinematics import jacobian_to_tool
from .layout import FRAME_WIDTH
from .layout import PACK_FRICTION_ID
from .layout import PACK_GRAVITY
from .mass_matrix import crba
from .newton_euler import rnea
from .observer import damped_wrench
from .observer import estimate_peaks
from .observer import momentum_start
from .observer import momentum_step
from .observer import momentum_terms
from .observer import OBS_GAIN
from .observer import OBS_JACOBIAN
from .observer import OBS_R
from .observer import OBS_ROWS
from .observer import peak_of
from .signature import entry
from .window import window_step


#: what :func:`output_checks` found: published, torques not finite, gravity torques or M(q)
#: not finite, above the bound
OUTPUT_OK, OUTPUT_TAU_NON_FINITE, OUTPUT_TERMS_NON_FINITE, OUTPUT_IMPLAUSIBLE = range(4)


@entry('bool(pack, vec, vec, vec, float, out2, out2, out)')
def observer_terms_entry(P, q, qd, tau, h, state, M, G):
    """
    One sample of the momentum observer (``observer.MomentumObserver``) in one call.

    Trig, forward kinematics and the tool-frame Jacobian (into the state's OBS_JACOBIAN rows,
    kept for the tip wrench), then ``M`` (:func:`crba`) into ``M`` and ``G`` (:func:`rnea`,
    the pack's gravity row) into ``G``, :func:`momentum_terms` (same frames; no Coriolis
    matrix), and :func:`momentum_step` over ``h`` [s] with the OBS_GAIN row
    (:func:`momentum_start` when ``h`` is 0). ``tau``: the measured effort; the model's
    friction (the pack's PACK_FRICTION_ID row, no look-ahead) is taken out of it here
    (:func:`minus_friction`). ``M``
    and ``G`` are what :func:`crba_entry` and :func:`gravity_entry` give (the same calls on
    the same trig): the node publishes them instead of computing them again. Returns False
    (nothing written) as :func:`rnea_entry` does.
    """
    n = q.shape[0]
    K, E = pack_split(P, n)
    if (
        K.shape[0] == 0
        or qd.shape[0] != n
        or tau.shape[0] != n
        or state.shape[0] != OBS_ROWS
        or state.shape[1] != n
        or M.shape[0] != n
        or M.shape[1] != n
        or G.shape[0] != n
        or not (finite(qd) and finite(tau))
    ):
        return False
    cs = np.zeros((3, n))
    if not trig(q, cs):
        return False
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    forward_kinematics(K, cs[0], cs[1], q, frames)
    J = state[OBS_JACOBIAN:]
    jacobian_columns(K, frames, n, 0, J)  # the first tip's
    jacobian_to_tool(frames, qd, 0, False, J, J)
    crba(K, cs[0], cs[1], q, M)
    rnea(K, cs[0], cs[1], q, cs[2], cs[2], E[PACK_GRAVITY], G)
    p = np.empty(n)
    beta = np.empty(n)
    observed = np.empty(n)
    minus_friction(K, qd, E[PACK_FRICTION_ID], tau, observed)
    momentum_terms(K, qd, frames, G, observed, p, beta)
    if h > 0.0:
        decay = np.empty(n)
        for i in range(n):
            decay[i] = math.exp(-state[OBS_GAIN, i] * h)
        momentum_step(p, beta, decay, 1.0 / h, state)
    else:
        momentum_start(p, beta, state)
    return True


#: what :func:`observer_window_entry` did (its result's ``done``): the measured effort refused
#: (``peak``: its largest magnitude, nothing written), nothing written (the caller's general
#: path names the problem), all but the payload window (another width, or full and
#: ``may_grow``), all
STEP_REFUSED, STEP_NOT_DONE, STEP_NO_WINDOW, STEP_DONE = -1, 0, 1, 2
#: :func:`observer_window_entry`'s result by name, as ``MomentumObserver.step_in_window``
#: returns it: ``done`` (STEP_*), the estimate's ``peak`` and ``top`` ratio, the output
#: checks' ``outcome`` (OUTPUT_*, -1 when not checked) and ``out_peak``. The entry returns a
#: plain tuple: a named tuple returned from compiled code costs about 1 us more a call
#: (measured, doc/performance.md)
StepResult = collections.namedtuple('StepResult', 'done peak top outcome out_peak')


@entry(
    '(int, float, float, int, float)(pack, vec, vec, vec, float, out2, out2, out, out, out, '
    'float, vec, float, pack, vec, out2, counts, int, bool, float, float, vec, int, vec, vec, '
    'vec, out, bool, bool, vec, out, counts)'
)
def observer_window_entry(
    P, q, qd, tau, h, state, M, G, R, F, lam2, L, bound, A, g, W, ring, batch, may_grow,
    t, horizon, tau_m, e, qf, qdf, qddf, T, check, check_mass, L_out, top_out, exceed,
):
    """
    Run the node's effort step in one call: the fields of :data:`StepResult`.

    First the measured effort ``tau_m``: not finite, or above ``bound`` in magnitude, and
    ``done`` is STEP_REFUSED with ``peak`` its largest magnitude (NaN when not finite), nothing
    written. With ``e`` > 0, :func:`rnea_entry` ``(P, e, qf, qdf, qddf, T)``: the node's
    feedforward torques (``e`` a friction row: friction included). Then
    :func:`observer_terms_entry` (``tau``: the measured effort, as ``tau_m``; ``M`` and ``G``
    too) and :func:`_estimate_into` (``R``, ``F``, ``peak``,
    ``top``); with ``check``, :func:`output_checks` of ``T``, ``G``, ``M`` against ``bound``
    (``outcome``, ``out_peak``; else ``outcome`` -1); last :func:`window_reserve` and
    :func:`window_entry` on the ring ``W``, ``ring`` of the arm pack ``A``. A call whose
    code and data are not in the cache costs about 10 us in the node before it computes
    anything (measured): this one replaces five. ``done``: STEP_NOT_DONE (nothing written;
    the caller's general path names the problem), STEP_NO_WINDOW (all but the window:
    another width, or full and ``may_grow``), STEP_DONE (all).
    """
    measured = peak_of(tau_m)
    if not measured <= bound:
        return STEP_REFUSED, measured, 0.0, -1, 0.0
    n = q.shape[0]
    if R.shape[0] != n or F.shape[0] != 6 or L.shape[0] != n:
        return STEP_NOT_DONE, 0.0, 0.0, -1, 0.0
    if e > 0 and not rnea_entry(P, e, qf, qdf, qddf, T):
        return STEP_NOT_DONE, 0.0, 0.0, -1, 0.0
    if not observer_terms_entry(P, q, qd, tau, h, state, M, G):
        return STEP_NOT_DONE, 0.0, 0.0, -1, 0.0
    peak, top = _estimate_into(state, lam2, L, R, F)
    outcome, out_peak = -1, 0.0
    if check and e > 0:
        outcome, out_peak = output_checks(T, G, M, check_mass, bound, L_out, top_out, exceed)
    if window_step(A, g, W, ring, batch, may_grow, t, horizon, q, qd, tau_m):
        return STEP_DONE, peak, top, outcome, out_peak
    return STEP_NO_WINDOW, peak, top, outcome, out_peak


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


@entry('(int, float)(vec, vec, mat, bool, float, vec, out, counts)')
def output_checks_entry(T, G, M, check_mass, bound, L, top, exceed):
    """:func:`output_checks` on arrays (``(-1, nan)`` on wrong lengths, nothing written)."""
    n = T.shape[0]
    if G.shape[0] != n or L.shape[0] != n or top.shape[0] != n or exceed.shape[0] != n:
        return -1, math.nan
    if check_mass and (M.shape[0] != n or M.shape[1] != n):
        return -1, math.nan
    return output_checks(T, G, M, check_mass, bound, L, top, exceed)


@entry('bool(mat, vec, float, out)')
def wrench_entry(J, r, lam2, F):
    """One :func:`damped_wrench` call into ``F`` (False, nothing written, on wrong shapes)."""
    n = r.shape[0]
    if J.shape[0] != 6 or J.shape[1] != n or F.shape[0] != 6 or not lam2 > 0.0:
        return False
    A = np.empty((6, 6))
    damped_wrench(J, r, lam2, A, F)
    return True
