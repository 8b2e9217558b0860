"""
Joint friction (doc/equations.md §9): viscous, Coulomb and static with the velocity band.

One rule, :func:`joint_friction`, for every path: :func:`add_friction` adds it to ``τ`` inside
:func:`~newton_euler_ros._kernels.newton_euler.rnea` when an ``ext`` row carries a velocity
band (FRICTION_BAND > 0: the single calls, the batches, the node's fused step), and the
dynamics functions evaluate it on whole numpy arrays of joints (``friction_torques``).
"""

import numpy as np

from .layout import COULOMB
from .layout import FRICTION_BAND
from .layout import FRICTION_LOOKAHEAD
from .layout import STATIC
from .layout import VISCOUS
from .signature import inline


@inline
def unit_clip(x):
    """``clip(x, −1, 1)`` of a float or a numpy array (``np.clip`` is arrays only in numba)."""
    return np.minimum(np.maximum(x, -1.0), 1.0)


@inline
def joint_friction(k, qd, qdd, band, lookahead):
    """
    Return the friction torque ``τ_f`` of a joint (doc/equations.md §9).

    ``k``: the joint's kernel row (VISCOUS, COULOMB, STATIC), ``qd``, ``qdd`` its rate and
    acceleration, ``band`` the velocity threshold ε > 0, ``lookahead`` λ ≥ 0:

    * ``|θ̇| > ε``: ``c·sgn(θ̇) + v·θ̇``;
    * ``|θ̇| ≤ ε``: ``s·clip((θ̇ + λ θ̈) / ε, −1, 1) + v·θ̇`` (``θ̈ = 0``: no look-ahead).

    Written without a branch on the velocity so that the same source takes floats (the plain
    and compiled kernels) and numpy arrays (the vectorized batch, or every joint at once:
    ``k`` then holds the coefficient columns). The two branches are selected by a factor of
    1.0 or 0.0, which adds an exact zero: the values are those of the branches bit for bit
    (the sign of a zero aside), and ``clip(θ̇/ε) = sgn(θ̇)`` exactly outside the band
    (``|θ̇| > ε`` rounds to ``|θ̇/ε| ≥ 1``).
    """
    moving = (abs(qd) > band) * 1.0
    sliding = k[COULOMB] * unit_clip(qd / band)
    sticking = k[STATIC] * unit_clip((qd + lookahead * qdd) / band)
    return moving * sliding + (1.0 - moving) * sticking + k[VISCOUS] * qd


def add_friction(K, qd, qdd, ext, tau):
    """
    Add every joint's :func:`joint_friction` to ``tau[i]``, with the band of ``ext``.

    ``ext``'s FRICTION_BAND (> 0) and FRICTION_LOOKAHEAD; the coefficients of ``K``'s joint
    rows.
    """
    band = ext[FRICTION_BAND]
    lookahead = ext[FRICTION_LOOKAHEAD]
    for i in range(len(qd)):
        tau[i] = tau[i] + joint_friction(K[i], qd[i], qdd[i], band, lookahead)


def minus_friction(K, qd, ext, tau, out):
    """
    Write ``tau[i]`` minus joint i's :func:`joint_friction` at ``θ̈ = 0`` into ``out[i]``.

    The observer's effort net of friction (no look-ahead: the measured motion, §9); with no
    band in ``ext`` (FRICTION_BAND 0.0) a copy of ``tau``.
    """
    band = ext[FRICTION_BAND]
    if not band > 0.0:
        for i in range(len(tau)):
            out[i] = tau[i]
        return
    lookahead = ext[FRICTION_LOOKAHEAD]
    for i in range(len(tau)):
        out[i] = tau[i] - joint_friction(K[i], qd[i], 0.0, band, lookahead)
