"""
The node's payload window ring (``node.payload_window``): reservation and the payload rows.
"""

import numpy as np

from .entries import finite
from .entries import pack_split
from .entries import trig
from .kinematics import forward_kinematics
from .layout import FRAME_WIDTH
from .layout import LINK_PARAMETERS
from .layout import PACK_GRAVITY
from .layout import PACK_FRICTION_ID
from .layout import R00
from .layout import R01
from .layout import R02
from .layout import R10
from .layout import R11
from .layout import R12
from .layout import R20
from .layout import R21
from .layout import R22
from .newton_euler import outward
from .newton_euler import rnea
from .regression import link_regressor
from .signature import entry


#: the state of the node's payload window ring (``node.payload_window``): its first row, its
#: samples, the newest samples without payload rows, and the last reservation (the row, the
#: first row due, the rows due)
RING_START, RING_COUNT, RING_TODO, RING_ROW, RING_FIRST, RING_DUE = range(6)
RING_FIELDS = 6

#: columns of a row of the node's payload window (``node.payload_window``), one row per
#: sample: the time, 1.0 once the sample's payload rows are stored (else 0.0), the unit
#: gravity direction in the tool frame (3), then :func:`window_columns`' blocks
WIN_T, WIN_STORED, WIN_GX, WIN_GY, WIN_GZ = range(5)
WIN_BLOCKS = 5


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


@entry('bool(pack, vec, out2, float, vec, vec, vec, int, int, int)')
def window_entry(P, g, W, t, q, qd, tau, k, first, count):
    """
    Store a sample in row ``k`` of the window ``W``; then the payload rows of ``count`` rows.

    The rows ``first .. first + count - 1`` (modulo the ring's length), each with both
    neighbours in the window: ``Θ̈`` (numpy.gradient's central difference of ``Θ̇`` over the
    times), the last link's block of :func:`regressor` (the payload's regressor before the
    map from tool-frame parameters, which the service applies to the sums), the target
    (``τ_m`` minus :func:`rnea` of the arm pack ``P``'s friction row: gravity, its zero
    contact, the arm's friction), the unit gravity ``g`` in the tool frame and WIN_STORED = 1 (0 when a value
    is not finite). False (nothing written) on wrong shapes.
    """
    n = q.shape[0]
    cq, cqd, ctau, cqdd, ctarget, crows, width = window_columns(n)
    if (
        pack_split(P, n)[0].shape[0] == 0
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
    if not (finite(qd) and finite(qdd) and finite(row[ctau:ctau + n])):
        return False
    cs = np.zeros((2, n))
    if not trig(q, cs):
        return False
    tau = np.empty(n)
    K, E = pack_split(P, n)
    rnea(K, cs[0], cs[1], q, qd, qdd, E[PACK_FRICTION_ID], tau)
    for i in range(n):
        row[ctarget + i] = row[ctau + i] - tau[i]
    motions = outward(K, cs[0], cs[1], q, qd, qdd, E[PACK_GRAVITY])
    Y = row[crows:width].reshape((n, LINK_PARAMETERS))
    link_regressor(K, cs[0], cs[1], q, motions[n - 1], n - 1, Y, 0)
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    forward_kinematics(K, cs[0], cs[1], q, frames)
    f = frames[n]
    row[WIN_GX] = f[R00] * g[0] + f[R10] * g[1] + f[R20] * g[2]
    row[WIN_GY] = f[R01] * g[0] + f[R11] * g[1] + f[R21] * g[2]
    row[WIN_GZ] = f[R02] * g[0] + f[R12] * g[1] + f[R22] * g[2]
    return True


def window_step(A, g, W, ring, batch, may_grow, t, horizon, q, qd, tau_m):
    """:func:`window_reserve`, then :func:`window_entry`; False (not stored) on other shapes."""
    n = q.shape[0]
    if (
        W.shape[1] != window_columns(n)[-1]
        or pack_split(A, n)[0].shape[0] == 0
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
