"""
The rules of the node's outputs, without ROS.

What is derived once per model and settings, the plausibility and finiteness checks of every
published torque, and ``feedforward_gravity``.

:class:`Outputs` is what one joint state publishes, :class:`MessageInputs` what it is answered
with; :class:`PerModel` holds what the per-message path derives from the model and the
settings once (:func:`per_model`); :func:`output_checks` / :func:`check_outputs` refuse a
non-finite or implausible output (``output.*``); :func:`without_gravity` takes out the gravity
torques a robot adds itself (``feedforward_gravity``); :func:`on_base` is the torque on a base
IMU's moving base. Used by :mod:`.logic`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, NamedTuple

import numpy as np

from .inputs import Rejected
from .settings import Settings
from .. import _backend
from .. import _kernels
from .. import dynamics
from ..external_torque import plausibility_bound
from ..kernel_inputs import NO_GRAVITY_ROW
from ..model import RobotModel

__all__ = [
    'Internal',
    'MessageInputs',
    'NO_INTERNAL',
    'Outputs',
    'PerModel',
    'base_terms',
    'check_outputs',
    'held_still',
    'internal_model',
    'output_bound',
    'on_base',
    'output_checks',
    'per_model',
    'without_gravity',
]

NO_MASS = np.zeros((0, 0))


@dataclass(frozen=True)
class Outputs:
    """Everything published for one joint_states message (all finite)."""

    tau: np.ndarray  # feed-forward as published (feedforward_gravity), model order [N·m | N]
    gravity: np.ndarray  # G(q) measured, payload included (a fresh base IMU: on its base)
    mass_matrix: np.ndarray | None  # M(q) measured (every mass_matrix_decimation-th message)
    mode: str  # "measured" | "reference"
    contact: str  # "parameters" | "topic"


class MessageInputs(NamedTuple):
    """What one joint state is answered with (``InverseDynamicsLogic._inputs_now``)."""

    qf: Any  #: the feed-forward's q, q̇, q̈ (measured or the reference's)
    qdf: Any
    qddf: Any
    mode: str  #: "measured" | "reference"
    contact: Any  #: the contact wrench of the topic, or None (the parameters')
    csrc: str  #: "parameters" | "topic"
    base: tuple | None  #: a fresh base IMU's (ω₀, ω̇₀, v̇₀), or None (robot.gravity)


class PerModel(NamedTuple):
    """What the per-message path derives from the model and the settings, once."""

    model: RobotModel | None
    zeros: np.ndarray | None  #: q̈ = 0 (never written)
    settings: Settings | None  #: derived for these settings (a parameter set makes new ones)
    bound: float | None  #: :func:`output_bound`
    inverse_limits: np.ndarray | None  #: :func:`inverse_limits` of the effort limits
    friction: bool  #: the model has friction (added to the observer step's feedforward)
    internal: Internal  #: feedforward_gravity difference: the robot's own gravity model


class Internal(NamedTuple):
    """The model with ``robot.internal_gravity`` (``feedforward_gravity`` difference)."""

    model: RobotModel | None  #: derived from this model
    how: str  #: for this feedforward_gravity
    gravity: tuple  #: and this robot.internal_gravity
    internal: RobotModel | None  #: None: not difference, or the same gravity as the model's

    def fits(self, model: RobotModel | None, st: Settings) -> bool:
        """Tell whether it was derived from ``model`` and the settings ``st``."""
        return (
            self.model is model
            and self.how == st.feedforward_gravity
            and self.gravity == st.internal_gravity
        )


NO_INTERNAL = Internal(None, '', (), None)


#: the node's plausibility bound (``output_limit``), the offline tools' too
output_bound = plausibility_bound


def output_checks(tau, grav, mass, bound: float, limits, top, exceed) -> tuple[int, float]:
    """
    Run ``_kernels.output_checks``: ``(outcome, peak)``; the statistics when published.

    ``mass`` ``None``: not checked (not published). ``limits``: the inverse effort limits;
    ``top``, ``exceed``: the running maximum of ``|τ| / limit`` and the exceedance counts,
    updated in place. Compiled on the arrays; else the same kernel on Python floats (no
    numpy warning either way). In the node a call whose code is not in the cache costs
    microseconds: 15 us per message for this check on Python floats, 7 us compiled (measured
    in the node on a loaded machine).
    """
    jit = _backend.compiled()
    if jit is not None:
        try:
            found = jit.output_checks_entry(
                tau, grav, NO_MASS if mass is None else mass, mass is not None, bound, limits,
                top, exceed,
            )
        except TypeError:  # not float arrays: the plain path below
            found = (-1, math.nan)
        if found[0] >= 0:
            return found
    m = [] if mass is None else mass.tolist()
    return _kernels.output_checks(
        tau.tolist(), grav.tolist(), m, mass is not None, bound, limits, top, exceed
    )


def check_outputs(outcome: int, peak: float, bound: float, mode: str, contact: str) -> None:
    """
    Raise :class:`Rejected` for what :func:`output_checks` found.

    ``output.non_finite`` / ``output.implausible`` (|τ| or |G| above ``bound``): such outputs
    are never published. ``mode``/``contact`` name the inputs used.
    """
    if outcome == _kernels.OUTPUT_OK:
        return
    if outcome == _kernels.OUTPUT_IMPLAUSIBLE:
        raise Rejected(
            'output.implausible',
            f'computed |torque| {peak:.6g} above the bound {bound:.6g} (output_limit) '
            f'{_inputs(mode, contact)}',
        )
    what = 'torques' if outcome == _kernels.OUTPUT_TAU_NON_FINITE else 'gravity torques or M(q)'
    raise Rejected('output.non_finite', f'computed {what} not finite {_inputs(mode, contact)}')


def _inputs(mode: str, contact: str) -> str:
    return f'(mode {mode}, contact from {contact}; nothing published)'


def inverse_limits(limits: np.ndarray) -> np.ndarray:
    """``1 / limit`` per joint (0 for an unknown, infinite, limit)."""
    values = limits.tolist()
    return np.array([0.0 if x == math.inf else (1.0 / x if x > 0.0 else math.inf) for x in values])


def internal_model(model: RobotModel | None, st: Settings) -> Internal:
    """
    Derive :class:`Internal` of ``model`` and ``st``.

    Building a model with another gravity takes about 1 ms (7 joints): done when a parameter
    set is proposed, off the per-message path, and only for ``difference`` with another
    gravity than the model's.
    """
    g = st.internal_gravity
    other = (
        model is not None
        and st.feedforward_gravity == 'difference'
        and g != tuple(model.gravity.tolist())
    )
    return Internal(
        model, st.feedforward_gravity, g, model.with_gravity(np.array(g)) if other else None
    )


def per_model(model: RobotModel, st: Settings, internal: Internal) -> PerModel:
    """Derive :class:`PerModel` of ``model`` and ``st`` (``internal``: if it fits)."""
    return PerModel(
        model,
        np.zeros(model.dof),  # never written
        st,
        output_bound(model, st.output_limit),
        inverse_limits(model.effort_limits),
        model.kernel_pack.has_friction,
        internal if internal.fits(model, st) else internal_model(model, st),
    )


def without_gravity(pm: PerModel, tau, grav, q, qf, mode: str, csrc: str, base=None):
    """
    Return ``tau`` minus the gravity torques the robot adds itself (feedforward_gravity).

    ``exclude``: G(qf) of the model's gravity -- ``grav`` (G at the measured q, computed
    for ~/gravity_compensation) when ``qf`` is ``q``, else one gravity call (with a base
    IMU's ``base``: the torques holding the arm still on that base, as ``grav``);
    ``difference``: G(qf) of ``robot.internal_gravity``, one gravity call (none more
    when it equals the model's gravity: as ``exclude``). The difference is checked like
    every output (|tau - G| may reach twice the bound): :class:`Rejected` ``output.*``.
    """
    # no errstate needed: tau and grav are finite and below the bound (checked), G for
    # the internal gravity is bounded by its magnitude (<= 100 m/s^2); the peak on Python
    # floats: 2.5 us for 7 joints where np.max(np.abs(.)) costs 10 us (loaded machine)
    if pm.internal.internal is not None:  # difference, another gravity than the model's
        removed = dynamics.gravity_torques(pm.internal.internal, qf)
    elif qf is q:
        removed = grav
    elif base is not None:
        removed = held_still(pm, qf, base)
    else:
        removed = dynamics.gravity_torques(pm.model, qf)
    ff = tau - removed
    values = ff.tolist()
    peak = max(map(abs, values), default=0.0)
    if not math.isfinite(sum(values)):  # NaN or Inf anywhere makes the sum so
        outcome = _kernels.OUTPUT_TAU_NON_FINITE
    else:
        outcome = _kernels.OUTPUT_OK if peak <= pm.bound else _kernels.OUTPUT_IMPLAUSIBLE
    check_outputs(outcome, peak, pm.bound, mode, csrc)
    return ff


def held_still(pm: PerModel, q, base) -> np.ndarray:
    """
    Return the torques that hold the arm still at ``q`` on a base moving by ``base``.

    ``base``: Craig's ``(ω₀, ω̇₀, v̇₀)`` of a base IMU (gravity in ``v̇₀``): the node's
    gravity compensation while the IMU is fresh (the base's rotation included; no contact
    wrench, as the gravity torques).
    """
    return base_terms(pm, q, pm.zeros, base, False)[0]


def base_terms(pm: PerModel, q, qd, base, with_delta: bool) -> tuple:
    """
    Return ``(held, delta)`` on a base IMU's base: :func:`held_still` and the base's torques.

    ``delta = h(q, q̇; base) − h(q, q̇)`` (RNEA at ``q̈ = 0``, no friction; ``None`` unless
    ``with_delta``): what a moving base adds to the arm's torques at any ``q̈``. One compiled
    call (``base_terms_entry``) for float arrays: 16 us added per message with effort
    against 23.5 us for three calls through the wrappers (Panda, make bench's sensors
    section, loaded machine); else the general path.
    """
    jit = _backend.compiled()
    n = pm.zeros.shape[0]
    if jit is not None:
        held, delta = np.empty(n), np.empty(n)
        w, dw, a = base
        try:
            if jit.base_terms_entry(
                pm.model.kernel_pack.data, q, qd, w, dw, a, with_delta, held, delta
            ):
                return held, (delta if with_delta else None)
        except TypeError:  # not float arrays: the general path
            pass
    model, zeros = pm.model, pm.zeros
    held = dynamics.inverse_dynamics(
        model, q, zeros, zeros, gravity=False, friction=False, base=base,
        contact={},  # no tip exerts a wrench (a chain's or a tree's)
    )
    if not with_delta:
        return held, None
    moving = on_base(pm, q, qd, zeros, base)
    return held, moving - dynamics.inverse_dynamics(model, q, qd, zeros, friction=False)


def on_base(pm: PerModel, q, qd, qdd, base) -> np.ndarray:
    """
    Return the rigid-body ``τ`` (no friction) on a base IMU's base ``(ω₀, ω̇₀, v̇₀)``.

    The compiled entry called directly for float arrays (the general wrapper's checks of
    ``base`` cost as much as the kernel, 3.3 us on the Panda), else
    :func:`~newton_euler_ros.dynamics.inverse_dynamics` with ``gravity=False``.
    """
    jit = _backend.compiled()
    if jit is not None:
        w, dw, a = base
        tau = np.empty(pm.zeros.shape[0])
        try:
            if jit.rnea_moving_entry(
                pm.model.kernel_pack.data, NO_GRAVITY_ROW, q, qd, qdd, w, dw, a, tau
            ):
                return tau
        except TypeError:  # not float arrays: the general path
            pass
    return dynamics.inverse_dynamics(
        pm.model, q, qd, qdd, gravity=False, friction=False, base=base
    )
