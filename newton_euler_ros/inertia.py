"""
Inertia tensors: the reference's mass-distribution tools (doc/equations.md §2).

Conventions used throughout the package:

* An inertia *tensor* is the 3x3 matrix ``^AI`` of doc/equations.md §2.1::

      ^AI = [[ Ixx, -Ixy, -Ixz],
             [-Ixy,  Iyy, -Iyz],
             [-Ixz, -Iyz,  Izz]]

  with the *products* of inertia ``Ixy = ∫xy ρdv`` (and so on) entering with a minus sign.
* The six numbers of a parameter file (``inertia: [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``) are the
  tensor's *entries* (URDF convention: ``ixy`` is the (0, 1) entry of the matrix, i.e. minus
  the reference's product of inertia). :func:`tensor` and :func:`entries` convert.
* Units: kg·m².
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

__all__ = [
    'tensor',
    'entries',
    'parallel_axis',
    'parallel_axis_inverse',
    'rotate',
    'principal_axes',
    'box',
    'box_corner',
    'combine',
    'check',
    'triangle_violations',
]


def tensor(six: Sequence[float]) -> np.ndarray:
    """
    3x3 inertia tensor from its six entries ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``.

    The entries are matrix elements (URDF sign convention): ``tensor(e)[0, 1] == e[3]``.
    A 3x3 input is returned (as a float array) unchanged.
    """
    a = np.asarray(six, dtype=float)
    if a.shape == (3, 3):
        return a.copy()
    if a.shape != (6,):
        raise ValueError(
            f'inertia: expected 6 entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], got shape {a.shape}'
        )
    xx, yy, zz, xy, xz, yz = a
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def entries(inertia: np.ndarray) -> list[float]:
    """
    Return the six entries ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` of a 3x3 tensor.

    The inverse of :func:`tensor`.
    """
    i = np.asarray(inertia, dtype=float)
    return [
        float(i[0, 0]),
        float(i[1, 1]),
        float(i[2, 2]),
        float(i[0, 1]),
        float(i[0, 2]),
        float(i[1, 2]),
    ]


def _shift(mass: float, p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=float).reshape(3)
    return float(mass) * (float(p @ p) * np.eye(3) - np.outer(p, p))


def parallel_axis(inertia_com, mass: float, p) -> np.ndarray:
    """
    Parallel-axis theorem: ``^AI = ^CI + m (PᵀP·I₃ − P Pᵀ)`` (doc/equations.md §2.2).

    ``inertia_com`` is the tensor about the centre of mass (3x3 or six entries), ``p`` the
    centre of mass expressed in {A}, whose axes are parallel to those of {C}.
    """
    return tensor(inertia_com) + _shift(mass, p)


def parallel_axis_inverse(inertia_a, mass: float, p) -> np.ndarray:
    """Inverse of :func:`parallel_axis`: ``^CI = ^AI − m (PᵀP·I₃ − P Pᵀ)``."""
    return tensor(inertia_a) - _shift(mass, p)


def rotate(inertia, rotation) -> np.ndarray:
    """Tensor in rotated axes: ``^AI = ^AR_B ^BI ^AR_Bᵀ`` (same point, axes of {A})."""
    r = np.asarray(rotation, dtype=float)
    return r @ tensor(inertia) @ r.T


def principal_axes(inertia) -> tuple[np.ndarray, np.ndarray]:
    """
    Principal moments (ascending) and principal axes (columns, right-handed) of a tensor.

    ``axes.T @ I @ axes == diag(moments)``: the eigen-decomposition the reference describes.
    """
    i = tensor(inertia)
    moments, axes = np.linalg.eigh(0.5 * (i + i.T))
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] = -axes[:, 2]
    return moments, axes


def box(mass: float, width: float, length: float, height: float) -> np.ndarray:
    """
    Uniform box about its centre: ``diag(m/12 (l²+h²), m/12 (w²+h²), m/12 (l²+w²))``.

    Width ``w`` along x, length ``l`` along y, height ``h`` along z (doc/equations.md §2.4).
    """
    m = float(mass)
    w2, l2, h2 = width * width, length * length, height * height
    return np.diag([m / 12.0 * (l2 + h2), m / 12.0 * (w2 + h2), m / 12.0 * (l2 + w2)])


def box_corner(mass: float, width: float, length: float, height: float) -> np.ndarray:
    """
    Uniform box about a corner at the origin, edges along +x, +y, +z.

    With width ``w``, length ``l``, height ``h``, the tensor is (doc/equations.md §2.4)::

    [[ m/3 (l²+h²), -m/4 w l,    -m/4 h w   ],
     [ -m/4 w l,    m/3 (w²+h²), -m/4 h l   ],
     [ -m/4 h w,    -m/4 h l,    m/3 (l²+w²)]]
    """
    m = float(mass)
    w, h = width, height
    return np.array(
        [
            [m / 3.0 * (length * length + h * h), -m / 4.0 * w * length, -m / 4.0 * h * w],
            [-m / 4.0 * w * length, m / 3.0 * (w * w + h * h), -m / 4.0 * h * length],
            [-m / 4.0 * h * w, -m / 4.0 * h * length, m / 3.0 * (length * length + w * w)],
        ]
    )


def combine(
    bodies: Iterable[tuple[float, Sequence[float], np.ndarray]],
) -> tuple[float, np.ndarray, np.ndarray]:
    """
    Merge rigid bodies ``(mass, com, inertia_about_com)`` given in one frame into one body.

    Returns ``(mass, com, inertia_about_com)`` of the union, exact by the parallel-axis theorem.
    A union of zero total mass returns a zero body at the origin.
    """
    bodies = [(float(m), np.asarray(c, dtype=float).reshape(3), tensor(i)) for m, c, i in bodies]
    total = sum(m for m, _, _ in bodies)
    if total <= 0.0:
        return 0.0, np.zeros(3), sum((i for _, _, i in bodies), np.zeros((3, 3)))
    com = sum(m * c for m, c, _ in bodies) / total
    about_com = np.zeros((3, 3))
    for m, c, i in bodies:
        about_com += parallel_axis(i, m, c - com)
    return total, com, 0.5 * (about_com + about_com.T)


def triangle_violations(inertia, tol: float = 1e-12) -> list[str]:
    """
    Return the triangle inequalities that the principal moments break.

    ``Ixx+Iyy ≥ Izz`` and permutations.
    """
    moments, _ = principal_axes(inertia)
    a, b, c = moments
    scale = max(1.0, abs(a) + abs(b) + abs(c))
    bad = []
    for x, y, z, name in ((a, b, c, 'I1+I2<I3'), (b, c, a, 'I2+I3<I1'), (a, c, b, 'I1+I3<I2')):
        if x + y < z - tol * scale:
            bad.append(f'{name} (principal moments {a:.6g}, {b:.6g}, {c:.6g})')
    return bad


def check(inertia, *, name: str = 'inertia', tol: float = 1e-10) -> tuple[np.ndarray, list[str]]:
    """
    Validate a tensor: finite, symmetric, positive semi-definite.

    Returns ``(tensor, warnings)``; triangle-inequality violations (found in some published
    tables) are warnings, not errors. Raises ``ValueError`` naming ``name`` otherwise.
    """
    i = tensor(inertia)
    if not np.all(np.isfinite(i)):
        raise ValueError(f'{name}: non-finite entry')
    scale = max(1.0, float(np.max(np.abs(i))))
    if np.max(np.abs(i - i.T)) > tol * scale:
        raise ValueError(f'{name}: not symmetric')
    moments = np.linalg.eigvalsh(i)
    if moments[0] < -tol * scale:
        raise ValueError(
            f'{name}: not positive semi-definite (principal moments {moments.tolist()})'
        )
    return i, [f'{name}: triangle inequality violated: {v}' for v in triangle_violations(i, tol)]
