"""
The compiled batch loops: one kernel per row of ``(N, n)`` inputs.
"""

import numpy as np

from .coriolis_energy import coriolis
from .coriolis_energy import kinetic_energy
from .kinematics import forward_kinematics
from .kinematics import jacobian
from .kinematics import jacobian_to_tool
from .layout import FRAME_WIDTH
from .mass_matrix import crba
from .mass_matrix import forward_dynamics
from .newton_euler import rnea
from .regression import coulomb_signal
from .regression import joint_columns
from .regression import regressor


def rnea_batch(K, c, s, q, qd, qdd, ext, tau):
    """:func:`rnea` for every row of ``(N, n)`` inputs (the compiled batch loop), one ``ext``."""
    rnea_batch_rows(K, c, s, q, qd, qdd, ext.reshape((1, ext.shape[0])), tau)


def rnea_batch_rows(K, c, s, q, qd, qdd, ext, tau):
    """
    :func:`rnea` for every row of ``(N, n)`` inputs with ``ext`` rows ``(N | 1, EXT_WIDTH)``.

    Sample ``b`` takes ``ext[b]``, or the one row for all (a base moving per sample).
    """
    rows = ext.shape[0]
    for b in range(q.shape[0]):
        rnea(K, c[b], s[b], q[b], qd[b], qdd[b], ext[b % rows], tau[b])


def crba_batch(K, c, s, q, M):
    """:func:`crba` for every row of ``(N, n)`` inputs into ``M`` of shape ``(N, n, n)``."""
    for b in range(q.shape[0]):
        crba(K, c[b], s[b], q[b], M[b])


def regressor_batch(K, c, s, q, qd, qdd, ext, velocity_threshold, lookahead, Y):
    """
    Run :func:`regressor` and :func:`joint_columns` on a batch.

    The full regressor of every row of ``(N, n)`` inputs into zeroed ``Y`` (N, n, 13n).
    """
    coulomb = coulomb_signal(qd, qdd, velocity_threshold, lookahead)
    for b in range(q.shape[0]):
        regressor(K, c[b], s[b], q[b], qd[b], qdd[b], ext, Y[b])
        joint_columns(qd[b], qdd[b], coulomb[b], Y[b])


def forward_dynamics_batch(K, c, s, q, qd, tau, ext, qdd):
    """
    Run :func:`forward_dynamics` on a batch, one ``ext`` for all rows.

    :func:`forward_dynamics_batch_rows` with that one row; False if a mass matrix is not
    positive definite.
    """
    return forward_dynamics_batch_rows(K, c, s, q, qd, tau, ext.reshape((1, ext.shape[0])), qdd)


def forward_dynamics_batch_rows(K, c, s, q, qd, tau, ext, qdd):
    """
    Run :func:`forward_dynamics` on a batch, ``ext`` rows as :func:`rnea_batch_rows`.

    :func:`forward_dynamics` for every row of ``(N, n)`` inputs; False if a mass matrix
    is not positive definite.
    """
    n = q.shape[1]
    rows = ext.shape[0]
    zero = np.zeros(n)
    M = np.empty((n, n))
    for b in range(q.shape[0]):
        forward_dynamics(K, c[b], s[b], q[b], qd[b], zero, tau[b], ext[b % rows], M, qdd[b])
        for i in range(n):
            if not M[i, i] > 0.0:
                return False
    return True


def jacobian_batch(K, c, s, q, qd, tip, tool, J, Jdot):
    """
    Run :func:`jacobian` on a batch.

    :func:`jacobian` of tip ``tip`` (tool-frame components if ``tool``) for every row of
    ``(N, n)`` inputs into ``J``, ``Jdot`` of shape ``(N, 6, n)``.
    """
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    for b in range(q.shape[0]):
        forward_kinematics(K, c[b], s[b], q[b], frames)
        jacobian(K, c[b], s[b], q[b], qd[b], frames, tip, J[b], Jdot[b])
        if tool:
            jacobian_to_tool(frames, qd[b], tip, True, J[b], Jdot[b])


def coriolis_batch(K, c, s, q, qd, C):
    """:func:`coriolis` for every row of ``(N, n)`` inputs into ``C`` of shape ``(N, n, n)``."""
    frames = np.empty((K.shape[0], FRAME_WIDTH))
    for b in range(q.shape[0]):
        forward_kinematics(K, c[b], s[b], q[b], frames)
        coriolis(K, c[b], s[b], q[b], qd[b], frames, C[b])


def kinetic_energy_batch(K, c, s, q, qd, e):
    """:func:`kinetic_energy` for every row of ``(N, n)`` inputs into ``e[b]``."""
    for b in range(q.shape[0]):
        e[b] = kinetic_energy(K, c[b], s[b], q[b], qd[b])
