"""
Payload estimation from measured effort: mass, centre of mass and inertia of a tool load.

The payload is a rigid body fixed to the tool frame. Its torque is linear in its 10 parameters
``π_T = [m, m·c, I_T]`` (centre of mass ``c`` and inertia ``I_T`` about the tool origin, tool
axes): it is the last link's block of :func:`~.regressor.regressor` (parameters in frame {n}) times
the fixed map :func:`tool_to_link` from ``π_T`` to frame {n}. With the arm's own model (links,
friction, armature; no payload, no contact) taken out of the measured effort, a least-squares fit
gives ``π_T``; doc/effort.md, "Payload".

Static poses only excite gravity, so they give the mass and the centre of mass (4 parameters) and
need at least :data:`MIN_ORIENTATIONS` distinct directions of gravity in the tool frame; a motion
that also excites the rotational inertia gives all 10.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from .normal import as_samples
from .normal import CHUNK
from .regressor import link_columns
from .regressor import regressor
from .. import dynamics
from .. import inertia as _inertia
from ..model import RobotModel

__all__ = [
    'PayloadEstimate',
    'PayloadError',
    'NoPayload',
    'identify_payload',
    'payload_parameters',
    'significance',
    'payload_from_sums',
    'payload_rows',
    'tool_to_link',
    'MIN_ORIENTATIONS',
]

#: distinct directions of gravity in the tool frame needed without inertia excitation
MIN_ORIENTATIONS = 4
#: two gravity directions closer than this [rad] count as one orientation
ORIENTATION_SEPARATION = np.radians(10.0)
_SEPARATION = float(ORIENTATION_SEPARATION)
_COS_SEPARATION = float(np.cos(ORIENTATION_SEPARATION))
#: condition number of the column-scaled regressor above which parameters are not determined
MAX_CONDITION = 1e4
#: ``inertia='auto'`` keeps the inertia when the standard error of its trace is below this
#: fraction of the trace (a 10 s excitation of test/unit/test_payload.py: 0.02-0.05)
INERTIA_RELATIVE_ERROR = 0.2
#: a mass is significant when it exceeds this many standard errors ...
MASS_SIGNIFICANCE = 3.0
#: ... and this [kg]: 1 g at 1 m is 0.01 N·m of gravity torque, below the noise of joint
#: torque sensors, so a smaller mass is never a payload worth applying
MIN_MASS = 1e-3
#: largest standard error of a centre-of-mass coordinate [m] for an estimate to be applied:
#: an error of 2 cm is a gravity torque error of 0.2 N·m per kg at the flange, about the size
#: of the tools whose centre of mass is estimated (6 static poses with 0.05 N·m effort noise
#: give 0.2 mm); beyond it the centre of mass is not determined, only guessed
MAX_COM_STD = 0.02
_MASS_COM = slice(0, 4)
_INERTIA_NAMES = ('xx', 'xy', 'yy', 'xz', 'yz', 'zz')


class PayloadError(ValueError):
    """The samples cannot determine the payload; ``reason`` says why."""

    def __init__(self, reason: str, condition_number: float = float('inf')):
        self.reason = reason
        self.condition_number = condition_number
        super().__init__(reason)


class NoPayload(PayloadError):
    """The estimated mass is not significant: no payload detected (``reason`` has the figures)."""


@dataclass(frozen=True, eq=False)
class PayloadEstimate:
    """
    An estimated payload (tool frame) with standard errors.

    ``inertia`` is about the centre of mass (zeros: a point mass, when ``inertia_estimated``
    is False); ``inertia_std`` has the entries ``xx, xy, yy, xz, yz, zz`` (``None`` then).
    ``condition_number``: of the column-scaled regressor of the estimated parameters.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    mass_std: float
    com_std: np.ndarray
    inertia_std: np.ndarray | None
    inertia_estimated: bool
    condition_number: float
    samples: int
    orientations: int
    rms: float
    note: str

    def summary(self) -> str:
        """One line with the values and their standard errors."""
        c, cs = self.com * 1e3, self.com_std * 1e3
        text = (
            f'mass {self.mass:.4g} ± {self.mass_std:.2g} kg, com [{c[0]:.1f}, {c[1]:.1f}, '
            f'{c[2]:.1f}] ± [{cs[0]:.1f}, {cs[1]:.1f}, {cs[2]:.1f}] mm'
        )
        if self.inertia_estimated:
            six = _six(self.inertia)
            text += ', inertia about the com [' + ', '.join(
                f'{k} {v:.3g} ± {s:.2g}' for k, v, s in zip(_INERTIA_NAMES, six, self.inertia_std)
            )
            text += '] kg·m²'
        return f'{text}; {self.note} (cond {self.condition_number:.3g})'


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _six(i: np.ndarray) -> np.ndarray:
    return np.array([i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2]])


def _tensor(six) -> np.ndarray:
    xx, xy, yy, xz, yz, zz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def tip_frame(model: RobotModel, tip=None) -> tuple[int, np.ndarray, np.ndarray]:
    """
    Return tip ``tip``'s ``(joint, R, p)``: the joint it hangs from and its tool frame there.

    ``tip``: a name of ``model.tips`` (None: the only tip; :class:`ModelError` naming the tips
    on a tree).
    """
    joint, r, p, _, _ = model.tip_frames()[model.tip_index(tip)]
    return joint, r, p


def _tool_to_link_vector(frame: tuple, pi_tool: np.ndarray) -> np.ndarray:
    """
    Return ``π`` in frame {n} about its origin of a body with ``π_T`` in the tool frame.

    ``h = R h_T + m p``, ``I_O = R I_T Rᵀ − m [p]×² − [p]×[R h_T]× − [R h_T]×[p]×``.
    """
    _, r, p = frame
    m = pi_tool[0]
    rh = r @ pi_tool[1:4]
    px, rhx = _skew(p), _skew(rh)
    i_o = r @ _tensor(pi_tool[4:]) @ r.T - m * px @ px - px @ rhx - rhx @ px
    return np.concatenate([[m], rh + m * p, _six(i_o)])


def tool_to_link(model: RobotModel, tip=None) -> np.ndarray:
    """
    Return the 10×10 matrix ``A`` with ``π_n = A π_T`` (the map is linear in ``π_T``).

    ``π_n``: about the origin of the frame of the joint tip ``tip`` hangs from (:func:`tip_frame`).
    """
    frame = tip_frame(model, tip)
    return np.column_stack([_tool_to_link_vector(frame, e) for e in np.eye(10)])


def arm_model(model: RobotModel) -> RobotModel:
    """Return ``model`` without payload and contact (the arm the payload is measured on)."""
    for tip in model.tips:  # every tip's (a tree's too)
        model = model.with_payload(tip=tip).with_contact(tip=tip)
    return model


def payload_rows(model: RobotModel, samples, arm=None, link_map=None, tip=None):
    """
    Return the payload regressor ``Y`` (N, n, 10) and the target ``effort − τ_arm`` (N, n).

    ``Y π_T`` is the payload's joint torque (tool-frame parameters ``π_T``); ``τ_arm``: the
    inverse dynamics of the arm without payload and contact (friction included). ``arm``,
    ``link_map``: that arm model and :func:`tool_to_link` when the caller keeps them (each
    costs about 1 ms to build). ``tip``: the tip carrying the payload (None: the only tip).
    """
    arm = arm_model(model) if arm is None else arm
    link_map = tool_to_link(model, tip) if link_map is None else link_map
    joint = tip_frame(model, tip)[0]
    q, qd, qdd = samples.q, samples.qd, samples.qdd
    y = regressor(arm, q, qd, qdd)[..., link_columns(model.dof, joint)] @ link_map
    return y, samples.effort - dynamics.inverse_dynamics(arm, q, qd, qdd)


def _payload_rows(model: RobotModel, samples, tip=None) -> tuple:
    """Sum the normal equations ``(YᵀY, Yᵀy, yᵀy)`` of the payload parameters."""
    gram, moment, square = np.zeros((10, 10)), np.zeros(10), 0.0
    for start in range(0, len(samples), CHUNK):
        y, target = payload_rows(model, samples.select(slice(start, start + CHUNK)), tip=tip)
        y, target = y.reshape(-1, 10), target.reshape(-1)
        gram += y.T @ y
        moment += y.T @ target
        square += float(target @ target)
    return gram, moment, square


def _scaled_condition(gram: np.ndarray) -> float:
    d = np.sqrt(np.diag(gram))
    if not (d > 0.0).all():
        return float('inf')
    ev = np.linalg.eigvalsh(gram / np.outer(d, d))
    return float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0.0 else float('inf')


def gravity_directions(model: RobotModel, q: np.ndarray, tip=None) -> np.ndarray:
    """Return the unit direction of gravity in tip ``tip``'s tool frame at every ``q`` (N, 3)."""
    g = model.gravity / max(np.linalg.norm(model.gravity), 1e-300)
    row = model.dof + model.tip_index(tip)  # forward_kinematics: the joints', then the tips'
    return np.array([dynamics.forward_kinematics(model, qi)[row, :3, :3].T @ g for qi in q])


def distinct_directions(directions: np.ndarray) -> int:
    """
    Count the distinct directions (unit vectors, N × 3) among ``directions``, in order.

    A direction is new when it is more than :data:`ORIENTATION_SEPARATION` from every one
    counted before it. All pairs at once: an angle is above the separation when the cosine is
    below ``cos(separation)`` (``arccos`` only near the boundary, where rounding could differ);
    400 directions in about 1 ms, against about 40 ms comparing each with the counted ones
    in turn (measured).
    """
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    cosine = np.clip(d @ d.T, -1.0, 1.0)
    far = cosine < _COS_SEPARATION
    near_boundary = np.abs(cosine - _COS_SEPARATION) < 1e-9
    far[near_boundary] = np.arccos(cosine[near_boundary]) > _SEPARATION
    # in order: the next counted one is the first far from all counted so far (one step each)
    new = np.ones(len(d), dtype=bool)
    count, start = 0, 0
    while start < len(d) and new[start:].any():
        i = start + int(np.argmax(new[start:]))
        new &= far[i]
        count, start = count + 1, i + 1
    return count


def orientation_subsample(count: int, limit: int = 400) -> slice:
    """Return the samples :func:`orientations` uses of ``count`` (every k-th, <= ``limit``)."""
    return slice(None, None, max(1, count // limit))


def orientations(model: RobotModel, q: np.ndarray, limit: int = 400, tip=None) -> int:
    """Distinct directions of gravity in the tool frame among (at most ``limit``) samples."""
    sub = q[orientation_subsample(len(q), limit)]
    return distinct_directions(gravity_directions(model, sub, tip))


def _body(pi: np.ndarray) -> np.ndarray:
    """``[m, c, six(I_C)]`` from ``π_T`` (inertia moved to the centre of mass)."""
    m, h = pi[0], pi[1:4]
    c = h / m
    i_c = _tensor(pi[4:]) - (h @ h * np.eye(3) - np.outer(h, h)) / m
    return np.concatenate([[m], c, _six(i_c)])


def _propagate(pi: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """Return the standard errors of :func:`_body` (first order, central differences)."""
    k = pi.size
    jac = np.zeros((10, k))
    for j in range(k):
        step = 1e-6 * max(abs(pi[j]), 1e-3)
        e = np.zeros(10)
        e[j] = step
        jac[:, j] = (_body(_full(pi) + e) - _body(_full(pi) - e)) / (2.0 * step)
    return np.sqrt(np.maximum(np.diag(jac @ cov @ jac.T), 0.0))


def _full(pi: np.ndarray) -> np.ndarray:
    out = np.zeros(10)
    out[: pi.size] = pi
    return out


def _fit(gram, moment, square, rows: int, k: int) -> tuple[np.ndarray, np.ndarray, float]:
    """
    Fit the first ``k`` parameters.

    Returns ``(π, its standard errors as [m, c, six(I_C)], residual sum of squares)``.
    """
    g, b = gram[:k, :k], moment[:k]
    pi = np.linalg.solve(g, b)
    residual = max(square - 2.0 * b @ pi + pi @ g @ pi, 0.0)
    cov = residual / max(rows - k, 1) * np.linalg.inv(g)
    significance(float(pi[0]), float(np.sqrt(max(cov[0, 0], 0.0))), _scaled_condition(g))
    std = _propagate(pi, cov)
    return pi, std, residual


def significance(mass: float, mass_std: float, condition_number: float) -> None:
    """
    Refuse a mass that is not a payload: :class:`NoPayload` or :class:`PayloadError`.

    ``NoPayload`` when ``|mass|`` is within :data:`MASS_SIGNIFICANCE` standard errors of zero
    or below :data:`MIN_MASS`; ``PayloadError`` when it is significantly negative (the arm's
    model is heavier than the arm).
    """
    if not (math.isfinite(mass) and math.isfinite(mass_std)):
        raise PayloadError(f'estimated mass {mass!r} ± {mass_std!r} kg', condition_number)
    if abs(mass) <= MASS_SIGNIFICANCE * mass_std or abs(mass) < MIN_MASS:
        raise NoPayload(
            f'no payload detected: mass {mass + 0.0:.3g} ± {mass_std:.2g} kg is not above '
            f'{MASS_SIGNIFICANCE:g} standard errors and {MIN_MASS:g} kg',
            condition_number,
        )
    if mass < 0.0:
        raise PayloadError(
            f'estimated mass {mass:.3g} ± {mass_std:.2g} kg is negative (the arm model is '
            'heavier than the measured effort says)',
            condition_number,
        )


def _com_determined(body: np.ndarray, std: np.ndarray, condition_number: float) -> None:
    """Refuse a centre of mass whose standard error exceeds :data:`MAX_COM_STD`."""
    worst = float(np.max(std[1:4]))
    if not worst <= MAX_COM_STD:
        c = body[1:4] * 1e3
        raise PayloadError(
            f'centre of mass not determined: [{c[0]:.1f}, {c[1]:.1f}, {c[2]:.1f}] mm with a '
            f'standard error of {worst * 1e3:.3g} mm (at most {MAX_COM_STD * 1e3:g} mm; mass '
            f'{body[0]:.3g} ± {std[0]:.2g} kg)',
            condition_number,
        )


def _inertia_determined(pi: np.ndarray, std: np.ndarray) -> bool:
    trace = float(np.trace(_tensor(_body(pi)[4:])))
    spread = float(std[4] + std[6] + std[9])
    return trace > 0.0 and spread <= INERTIA_RELATIVE_ERROR * trace


def identify_payload(
    model: RobotModel, samples, *, inertia='auto', tip=None
) -> PayloadEstimate:
    """
    Estimate the payload from ``samples``.

    ``samples``: :class:`~.normal.Samples` or a mapping with ``t, q, qd, qdd, effort``
    (static poses: ``qd = qdd = 0``).

    ``model``: the arm (its payload and contact wrench are ignored; its friction and armature
    are used). ``inertia``: ``'auto'`` (estimate it when the motion excites it), ``True`` or
    ``False`` (mass and centre of mass only, the inertia left at a point mass). Raises
    :class:`PayloadError` (with the condition number) when the samples cannot determine the
    estimate. ``tip``: the tip carrying the payload, in whose tool frame it is estimated
    (None: the only tip; a tree names one).
    """
    samples = as_samples(samples)
    if len(samples) == 0:
        raise PayloadError('no samples')
    if inertia not in ('auto', True, False):
        raise ValueError(f"inertia: expected 'auto', True or False, got {inertia!r}")
    sums = _payload_rows(model, samples, tip)
    return payload_from_sums(
        model, sums, len(samples), lambda: orientations(model, samples.q, tip=tip), inertia=inertia
    )


def payload_from_sums(model: RobotModel, sums, count: int, seen, *, inertia='auto'):
    """
    :func:`identify_payload` from the sums of its normal equations.

    ``sums``: ``(YᵀY, Yᵀy, yᵀy)`` of the payload regressor ``Y`` (:func:`payload_rows`'
    rows, tool-frame parameters) and ``y = effort − τ_arm`` over ``count`` samples;
    ``seen()``: the number of distinct tool orientations (:func:`orientations`), called when
    needed. The node accumulates the sums as the samples arrive.
    """
    gram, moment, square = sums
    rows = count * model.dof
    full = _scaled_condition(gram)
    with_inertia = inertia is True or (inertia == 'auto' and full <= MAX_CONDITION)
    if inertia is True and full > MAX_CONDITION:
        raise PayloadError(
            f'the motion does not excite the payload inertia (condition number {full:.3g})', full
        )
    if with_inertia:
        pi, std, residual = _fit(gram, moment, square, rows, 10)
        with_inertia = inertia is True or _inertia_determined(pi, std)
    cond = full if with_inertia else _scaled_condition(gram[_MASS_COM, _MASS_COM])
    seen = seen()
    if not with_inertia and seen < MIN_ORIENTATIONS:
        raise PayloadError(
            f'{seen} distinct tool orientation(s): mass and centre of mass need at least '
            f'{MIN_ORIENTATIONS} (gravity directions {np.degrees(ORIENTATION_SEPARATION):.0f}° '
            'apart in the tool frame)',
            cond,
        )
    if cond > MAX_CONDITION:
        raise PayloadError(
            f'the samples do not determine the payload (condition number {cond:.3g})', cond
        )
    if not with_inertia:
        pi, std, residual = _fit(gram, moment, square, rows, 4)
    body = _body(_full(pi))
    _com_determined(body, std, cond)
    note = (
        'mass, centre of mass and inertia'
        if with_inertia
        else 'mass and centre of mass only (inertia not excited: left at a point mass)'
    )
    return PayloadEstimate(
        mass=float(body[0]),
        com=body[1:4],
        inertia=_tensor(body[4:]) if with_inertia else np.zeros((3, 3)),
        mass_std=float(std[0]),
        com_std=std[1:4],
        inertia_std=std[4:] if with_inertia else None,
        inertia_estimated=with_inertia,
        condition_number=cond,
        samples=count,
        orientations=seen,
        rms=float(np.sqrt(residual / rows)),
        note=note,
    )


def payload_parameters(estimate: PayloadEstimate) -> dict[str, Any]:
    """
    Return the ``payload.*`` parameters of an estimate.

    Inertia entries ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``; a point mass when the inertia was not
    estimated.
    """
    return {
        'payload.mass': float(estimate.mass),
        'payload.com': [float(x) for x in estimate.com],
        'payload.inertia': [float(x) for x in _inertia.entries(estimate.inertia)],
    }
