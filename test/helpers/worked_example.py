"""
Closed forms of the worked example (doc/equations.md §10), numerically.

The planar RR arm, point masses at the link tips: the one copy the tests compare the library
and the node against (the symbolic tests compare sympy expressions, ``test_symbolic.py``).

config/planar_rr.yaml: l1 = 1.0 m, l2 = 0.8 m, m1 = 2.0 kg, m2 = 1.5 kg, g = 9.81 m/s² along
−Y0, tool frame {3} at the tip of link 2 (orientation of {2}). Single states (shape (2,)).
"""

import numpy as np

L1, L2, M1, M2, G = 1.0, 0.8, 2.0, 1.5, 9.81


def trig(q):
    t1, t2 = q
    return np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.cos(t1 + t2), np.sin(t1 + t2)


def closed_tau(q, qd, qdd, m2=M2):
    """τ1, τ2 (doc/equations.md §10.3); ``m2`` for a node started with another mass."""
    c1, s1, c2, s2, c12, s12 = trig(q)
    d1, d2 = qd
    a1, a2 = qdd
    tau1 = (
        m2 * L2**2 * (a1 + a2)
        + m2 * L1 * L2 * c2 * (2 * a1 + a2)
        + (M1 + m2) * L1**2 * a1
        - m2 * L1 * L2 * s2 * d2**2
        - 2 * m2 * L1 * L2 * s2 * d1 * d2
        + m2 * L2 * G * c12
        + (M1 + m2) * L1 * G * c1
    )
    tau2 = (
        m2 * L1 * L2 * c2 * a1
        + m2 * L1 * L2 * s2 * d1**2
        + m2 * L2 * G * c12
        + m2 * L2**2 * (a1 + a2)
    )
    return np.array([tau1, tau2])


def closed_M(q, m2=M2):
    c2 = np.cos(q[1])
    return np.array(
        [
            [
                m2 * L2**2 + 2 * m2 * L1 * L2 * c2 + (M1 + m2) * L1**2,
                m2 * L2**2 + m2 * L1 * L2 * c2,
            ],
            [m2 * L2**2 + m2 * L1 * L2 * c2, m2 * L2**2],
        ]
    )


def closed_V(q, qd):
    s2 = np.sin(q[1])
    d1, d2 = qd
    return np.array(
        [-M2 * L1 * L2 * s2 * d2**2 - 2 * M2 * L1 * L2 * s2 * d1 * d2, M2 * L1 * L2 * s2 * d1**2]
    )


def closed_G(q, m2=M2):
    c1, s1, c2, s2, c12, s12 = trig(q)
    return np.array([m2 * L2 * G * c12 + (M1 + m2) * L1 * G * c1, m2 * L2 * G * c12])


def closed_B(q):
    s2 = np.sin(q[1])
    return np.array([[-2 * M2 * L1 * L2 * s2], [0.0]])


def closed_C(q):
    s2 = np.sin(q[1])
    return np.array([[0.0, -M2 * L1 * L2 * s2], [M2 * L1 * L2 * s2, 0.0]])


def closed_J(q):
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    return np.array([[L1 * s2, 0.0], [L1 * c2 + L2, L2]])


def closed_Jinv(q):
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    return np.array([[L2, 0.0], [-L1 * c2 - L2, L1 * s2]]) / (L1 * L2 * s2)


def closed_Jdot(q, qd):
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    return np.array([[L1 * c2 * qd[1], 0.0], [-L1 * s2 * qd[1], 0.0]])


def closed_force_form(q, qd):
    c1, s1, c2, s2, c12, s12 = trig(q)
    d1, d2 = qd
    mx = np.array([[M2 + M1 / s2**2, 0.0], [0.0, M2]])
    vx = np.array(
        [
            -(M2 * L1 * c2 + M2 * L2) * d1**2
            - M2 * L2 * d2**2
            - (2 * M2 * L2 + M2 * L1 * c2 + M1 * L1 * c2 / s2**2) * d1 * d2,
            M2 * L1 * s2 * d1**2 + M2 * L1 * s2 * d1 * d2,
        ]
    )
    gx = np.array([M1 * G * c1 / s2 + M2 * G * s12, M2 * G * c12])
    return mx, vx, gx
