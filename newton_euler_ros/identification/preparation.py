"""
Data preparation: velocities and accelerations from measured positions, filtered effort.

When ``qd``/``qdd`` are not given, the positions are low-pass filtered with a zero-phase
Butterworth filter (``scipy.signal.sosfiltfilt``: forward and backward, so no delay between
motion and effort) and differentiated by central differences; the SAME filter is applied to
the effort, so that both sides of ``τ = Y π`` see the same frequency response. The squared
magnitude response of the forward-backward filter, ``1/(1 + (f/cutoff)^(2·order))``, is flat
to order ``2·order`` at zero frequency, so a polynomial motion of degree < ``2·order`` passes
unchanged (``q = ½ t²``
gives ``q̈ = 1``). Before filtering, each end is continued by the cubic fitted to its first
(last) ``1/cutoff`` seconds over ``PAD_PERIODS / cutoff`` seconds, so that the filter starts on
a signal without a jump in value, slope or curvature (scipy's default odd reflection flips the
curvature: q̈ of a parabola is then still 1.9 rad/s² wrong 0.2 s inside the data, 5e-9 with
the cubic). What remains of the start-up transient is in the first and last
``EDGE_PERIODS / cutoff`` seconds: those samples are dropped. Coulomb friction
jumps where a joint's velocity reverses; the filter smears that jump in the effort over about
``1/cutoff`` seconds while the regressor's Coulomb column stays sharp, so each joint's samples
within ``REVERSAL_PERIODS / cutoff`` of its own reversals get weight 0 (the RMS model error of
a simulated arm with 0.8 N·m Coulomb friction: 0.071 N·m with them, 0.002 N·m without).
doc/equations.md §11.8.
"""

from __future__ import annotations

import math

import numpy as np

from ._optional import optional
from .normal import Samples

__all__ = ['prepare', 'edge_samples', 'reversal_weights', 'DEFAULT_CUTOFF', 'FILTER_ORDER']

#: default cutoff [Hz]: above the bandwidth of excitation trajectories (harmonics of 0.1 Hz,
#: joint motion below ~5 Hz), below the encoder-noise band
DEFAULT_CUTOFF = 10.0
#: Butterworth order (applied twice by the forward-backward pass)
FILTER_ORDER = 4
#: samples dropped at each end, in periods of the cutoff frequency: the impulse response of the
#: 4th-order Butterworth filter has decayed below 1e-3 of its peak after 2 periods
EDGE_PERIODS = 2.0
#: samples left out around a velocity reversal, in periods of the cutoff (each side): 0.5,
#: 1.0, 1.5, 2.0 periods leave 0.014, 0.0045, 0.0019, 0.0015 N·m RMS model error (planar arm
#: above, 10 Hz cutoff) and keep 94, 89, 83, 78 % of the samples
REVERSAL_PERIODS = 1.5
#: length of the cubic continuation at each end, in periods of the cutoff: long enough for the
#: filter's start-up transient (it assumes a constant signal before the first sample) to decay
PAD_PERIODS = 10.0
#: relative spread of the sample intervals accepted as uniform sampling
UNIFORM_TOLERANCE = 0.05


def _periods(periods: float, rate: float, cutoff: float) -> int:
    """``periods / cutoff`` seconds in samples (the 1e-9 absorbs a rate like 1000.0000001)."""
    return int(math.ceil(periods * rate / cutoff - 1e-9))


def edge_samples(rate: float, cutoff: float) -> int:
    """Return the number of samples dropped at each end for a sample rate [Hz] and cutoff [Hz]."""
    return max(2, _periods(EDGE_PERIODS, rate, cutoff))


def _continued(x: np.ndarray, pad: int, fit: int) -> np.ndarray:
    """
    Extend ``x`` at both ends.

    ``x`` (N, n) with ``pad`` samples before and after from the cubic fitted to its first
    and last ``fit`` samples.
    """
    from numpy.polynomial import polynomial

    k = np.arange(fit, dtype=float)
    head = polynomial.polyfit(k, x[:fit], 3)
    tail = polynomial.polyfit(k, x[-fit:], 3)
    before = polynomial.polyval(np.arange(-pad, 0, dtype=float), head).T
    after = polynomial.polyval(np.arange(fit, fit + pad, dtype=float), tail).T
    return np.concatenate([before.reshape(pad, -1), x, after.reshape(pad, -1)])


def _rate(t: np.ndarray) -> float:
    dt = np.diff(t)
    if dt.size == 0 or np.any(dt <= 0.0):
        raise ValueError('t: expected strictly increasing sample times')
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > UNIFORM_TOLERANCE * step:
        raise ValueError(
            f't: sample intervals spread from {dt.min():.6g} to {dt.max():.6g} s; filtering and '
            'differences need uniform sampling (resample first)'
        )
    return 1.0 / step


def prepare(t, q, effort, qd=None, qdd=None, *, cutoff: float | None = None) -> Samples:
    """
    :class:`Samples` from measurements (``t`` (N,), ``q`` and ``effort`` (N, n)).

    With ``qd`` and ``qdd`` given and ``cutoff=None`` the data are taken as they are.
    Otherwise (``cutoff`` defaults to :data:`DEFAULT_CUTOFF`) ``q``, the given ``qd`` and the
    effort are filtered, the missing derivatives come from central differences of the
    filtered signal (``qdd`` from ``qd``), and :func:`edge_samples` are dropped at each end.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    effort = np.asarray(effort, dtype=float)
    if qd is not None and qdd is not None and cutoff is None:
        return Samples(t, q, qd, qdd, effort)
    signal = optional('scipy.signal')

    cutoff = DEFAULT_CUTOFF if cutoff is None else float(cutoff)
    rate = _rate(t)
    if not 0.0 < cutoff < 0.5 * rate:
        raise ValueError(f'cutoff: expected 0 < cutoff < {0.5 * rate:g} Hz (half the rate)')
    edge = edge_samples(rate, cutoff)
    if t.size <= 2 * edge + 2:
        raise ValueError(f'{t.size} samples: fewer than the {2 * edge} the filter edges take')
    sos = signal.butter(FILTER_ORDER, cutoff, fs=rate, output='sos')
    pad = _periods(PAD_PERIODS, rate, cutoff)
    fit = max(4, min(_periods(1.0, rate, cutoff), t.size))

    def smooth(x):
        x = np.asarray(x, dtype=float).reshape(t.size, -1)
        out = signal.sosfiltfilt(sos, _continued(x, pad, fit), axis=0, padtype=None)
        return out[pad:pad + t.size]

    q_f = smooth(q)
    qd_f = smooth(qd) if qd is not None else np.gradient(q_f, t, axis=0)
    qdd_f = smooth(qdd) if qdd is not None else np.gradient(qd_f, t, axis=0)
    keep = slice(edge, t.size - edge)
    qd_k = qd_f[keep]
    weights = reversal_weights(qd_k, _periods(REVERSAL_PERIODS, rate, cutoff))
    return Samples(t[keep], q_f[keep], qd_k, qdd_f[keep], smooth(effort)[keep], weights)


def reversal_weights(qd: np.ndarray, half_width: int) -> np.ndarray:
    """(N, n) weights: 0 within ``half_width`` samples of a sign change of ``qd[:, j]``."""
    weights = np.ones(qd.shape)
    for j in range(qd.shape[1]):
        flips = np.flatnonzero(np.diff(np.sign(qd[:, j])) != 0)
        if flips.size == 0:
            continue
        # mark [flip - w, flip + w] with a difference array: O(N) whatever the flip count
        mark = np.zeros(qd.shape[0] + 1)
        np.add.at(mark, np.maximum(flips - half_width, 0), 1.0)
        np.add.at(mark, np.minimum(flips + half_width + 1, qd.shape[0]), -1.0)
        weights[np.cumsum(mark[:-1]) > 0.0, j] = 0.0
    return weights
