"""
A base IMU's differentiator: the least-squares slope of the angular velocity over a window.

``newton_euler_ros.base_motion.ImuDifferentiator`` keeps the samples in two buffers (stamps,
and one row of ω per stamp); :func:`window_slope` fits a straight line to the rows
``start .. end − 1`` with their real stamps.
"""

from .signature import entry


@entry('bool(vec, mat, int, int, out)')
def window_slope(stamps, omegas, start, end, slope):
    """
    The least-squares slope of ``omegas[start:end]`` over ``stamps[start:end]`` into ``slope``.

    Stamps relative to the first (exact for close stamps), then centred: an epoch stamp's
    rounding would otherwise leave ``Σ t ≠ 0`` at ~1e-7 s; the first ω is taken off too, so
    its offset cannot leak in through a ``Σ t`` that is zero only to rounding. False (``slope``
    untouched) for fewer than two samples or equal stamps.
    """
    n = end - start
    if n < 2 or slope.shape[0] != 3 or omegas.shape[1] != 3:
        return False
    first = stamps[start]
    mean = 0.0
    for i in range(start, end):
        mean += stamps[i] - first
    mean = mean / n
    tt = 0.0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for i in range(start, end):
        t = stamps[i] - first - mean
        tt += t * t
        sx += t * (omegas[i, 0] - omegas[start, 0])
        sy += t * (omegas[i, 1] - omegas[start, 1])
        sz += t * (omegas[i, 2] - omegas[start, 2])
    if not tt > 0.0:
        return False
    slope[0] = sx / tt
    slope[1] = sy / tt
    slope[2] = sz / tt
    return True
