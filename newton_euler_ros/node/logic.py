"""
What the inverse-dynamics node does, without ROS: :class:`InverseDynamicsLogic`.

The rclpy nodes (:mod:`newton_euler_ros.node.ros`) only convert messages and parameters into
calls of :class:`InverseDynamicsLogic` and its results back into messages. Everything that
decides something lives in this package and is tested without ROS
(``test/unit/test_node_logic.py``):

* :mod:`.settings` -- the settings table and its validation;
* :mod:`.inputs` -- the joint-state merger and the validation of every input message, with a
  reason for every rejection (counted by ``<input>.<reason>``);
* this module -- the state machine: inputs in, outputs out; parameter sets -> a new model and
  new settings, validated first and swapped as one object (:meth:`InverseDynamicsLogic.
  propose` / :meth:`InverseDynamicsLogic.apply`); the model itself is built by
  :func:`newton_euler_ros.parameters.model_from_node_parameters`;
* :mod:`.diagnostics` -- statistics and ``/diagnostics``.

Times: ``now`` arguments are monotonic seconds (freshness, rates); ``stamp`` arguments are
message header stamps in seconds (``0`` = not stamped).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Mapping, NamedTuple

import numpy as np

from .diagnostics import diagnostics
from .diagnostics import mass_matrix_stats
from .diagnostics import MassMatrixStats
from .diagnostics import RateCounter
from .diagnostics import RateLimiter
from .effort import EffortEstimate
from .effort import EffortPipeline
from .inputs import check_stamp_future
from .inputs import JointStateMerger
from .inputs import Rejected
from .inputs import stamp_ok
from .inputs import validate_accelerations
from .inputs import validate_reference
from .inputs import validate_wrench
from .reference_cdr import reference_of
from .settings import check_parameter
from .settings import check_parameters
from .settings import closest_parameter
from .settings import READONLY_SETTINGS
from .settings import ROS_PARAMETERS
from .settings import Settings
from .settings import settings_from_parameters
from .settings import WRITABLE_SECTIONS
from .settings import WRITABLE_SETTINGS
from .settings import WRITABLE_VALUES
from .stack import command_order
from .trajectory import annotate_serialized
from .trajectory import trajectory_efforts
from .. import _backend
from .. import _kernels
from .. import dynamics
from ..external_torque import plausibility_bound
from ..model import ModelError
from ..model import RobotModel
from ..parameters import check_urdf_source
from ..parameters import description_from_file
from ..parameters import model_from_node_parameters
from ..parameters import MODEL_SECTIONS

__all__ = ['InverseDynamicsLogic', 'Outputs', 'Proposal']


_NO_MASS = np.zeros((0, 0))
#: the ``robot.*`` parameters a running node accepts: gravity (the model rebuilt with it, as
#: for payload.*) and the internal gravity of feedforward_gravity difference (a setting)
RUNTIME_ROBOT_PARAMETERS = ('robot.gravity', 'robot.internal_gravity')


class _PerModel(NamedTuple):
    """What the per-message path derives from the model and the settings, once."""

    model: RobotModel | None
    zeros: np.ndarray | None  #: q̈ = 0 (never written)
    settings: Settings | None  #: derived for these settings (a parameter set makes new ones)
    bound: float | None  #: :func:`output_bound`
    inverse_limits: np.ndarray | None  #: :func:`_inverse_limits` of the effort limits
    friction: bool  #: the model has friction (added to the observer step's feedforward)
    internal: _Internal  #: feedforward_gravity difference: the robot's own gravity model


class _Internal(NamedTuple):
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


_NO_INTERNAL = _Internal(None, '', (), None)


@dataclass(frozen=True)
class Outputs:
    """Everything published for one joint_states message (all finite)."""

    tau: np.ndarray  # feed-forward as published (feedforward_gravity), model order [N·m | N]
    gravity: np.ndarray  # G(q) measured, payload included
    mass_matrix: np.ndarray | None  # M(q) measured (every mass_matrix_decimation-th message)
    mode: str  # "measured" | "reference"
    contact: str  # "parameters" | "topic"


@dataclass(frozen=True)
class Proposal:
    """A validated parameter set: the complete new state, swapped in one assignment."""

    flat: dict
    settings: Settings
    model: RobotModel | None
    description: str | None
    internal: _Internal = _NO_INTERNAL  #: the robot's gravity model of ``model``, ``settings``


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
                tau, grav, _NO_MASS if mass is None else mass, mass is not None, bound, limits,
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


def _inverse_limits(limits: np.ndarray) -> np.ndarray:
    """``1 / limit`` per joint (0 for an unknown, infinite, limit)."""
    values = limits.tolist()
    return np.array([0.0 if x == math.inf else (1.0 / x if x > 0.0 else math.inf) for x in values])


def _internal_model(model: RobotModel | None, st: Settings) -> _Internal:
    """
    Derive :class:`_Internal` of ``model`` and ``st``.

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
    return _Internal(
        model, st.feedforward_gravity, g, model.with_gravity(np.array(g)) if other else None
    )


def _per_model(model: RobotModel, st: Settings, internal: _Internal) -> _PerModel:
    """Derive :class:`_PerModel` of ``model`` and ``st`` (``internal``: if it fits)."""
    return _PerModel(
        model,
        np.zeros(model.dof),  # never written
        st,
        output_bound(model, st.output_limit),
        _inverse_limits(model.effort_limits),
        model.kernel_pack.has_friction,
        internal if internal.fits(model, st) else _internal_model(model, st),
    )


class InverseDynamicsLogic:
    """The node's state machine: inputs in, outputs and diagnostics out (no ROS)."""

    INPUTS = (
        'joint_states',
        'desired_accelerations',
        'reference',
        'contact_wrench',
        'robot_description',
        'trajectory',
    )

    def __init__(self, flat: Mapping[str, Any], *, description: str | None = None):
        """
        Build from flat parameters; raises :class:`ModelError` for a bad configuration.

        With ``robot.source: urdf`` and no description yet, the logic starts without a model
        (:attr:`model` is ``None``) and waits for :meth:`on_description`.
        """
        self.flat = dict(flat)
        check_parameters(self.flat)  # types, lengths, ranges of every known parameter
        self.settings = settings_from_parameters(self.flat)
        check_urdf_source(self.flat)
        st = self.settings
        if description is None and st.source == 'urdf' and st.description_file:
            description = description_from_file(self.flat)  # read once, at startup
        self.description = description
        self.model: RobotModel | None = None
        self.merger: JointStateMerger | None = None
        self.command_index = None  # model indices of ~/effort_command (None: model order)
        try:
            self.model = self._build(self.flat, description, self.settings)
        except ModelError as exc:
            if not (
                self.settings.source == 'urdf'
                and exc.key == 'robot_description'
                and not (description or self.flat.get('robot_description'))
            ):
                raise
        if self.model is not None:
            self.merger = JointStateMerger(self.model.joint_names)
            self.command_index = command_order(self.model.joint_names, st.command_joints)
        self.rejections: dict[str, int] = {}
        self.last_rejection: dict[str, str] = {}
        self.rates = {k: RateCounter() for k in self.INPUTS + ('outputs',)}
        self.accel: tuple[np.ndarray, float] | None = None
        self.reference: tuple[tuple, float] | None = None
        self.wrench: tuple[tuple, float, float] | None = None  # (f, t), now, stamp
        self.last: Outputs | None = None
        self._last_mass: np.ndarray | None = None  # last computed M(q)
        self._mass_stats: MassMatrixStats | None = None  # its statistics, computed when asked
        self._per_model = _PerModel(None, None, None, None, None, False, _NO_INTERNAL)
        self._internal = _internal_model(self.model, self.settings)  # of the next model
        self._annotation = None  # (model, settings, annotation_model of them)
        self.exceed_counts = None
        self.max_effort_ratio = None
        self.outputs = 0
        self.model_generation = 1 if self.model is not None else 0
        self._mass_counter = 0
        self.limiter = RateLimiter(1.0)
        self._reset_effort_stats()
        self.effort = EffortPipeline(self.model, self.settings)  # measured effort (effort.py)
        self.effort_estimate: EffortEstimate | None = None  # of the last joint state

    @property
    def last_mass_stats(self) -> MassMatrixStats | None:
        """
        Return statistics of the last computed M(q).

        Computed when read (diagnostics), not per message.
        """
        if self._mass_stats is None and self._last_mass is not None:
            self._mass_stats = mass_matrix_stats(self._last_mass)
        return self._mass_stats

    # -- bookkeeping
    def _reset_effort_stats(self):
        n = self.model.dof if self.model is not None else 0
        self.exceed_counts = np.zeros(n, dtype=np.int64)
        self.max_effort_ratio = np.zeros(n)

    def reject(self, exc: Rejected) -> None:
        self.rejections[exc.reason] = self.rejections.get(exc.reason, 0) + 1
        self.last_rejection[exc.reason] = exc.detail

    @property
    def rejected_total(self) -> int:
        return sum(self.rejections.values())

    @staticmethod
    def _build(flat, description, settings) -> RobotModel:
        """Build the model of ``flat`` and check it against ``command_joints``."""
        model = model_from_node_parameters(flat, description)
        command_order(model.joint_names, settings.command_joints)
        return model

    def _set_model(self, model: RobotModel) -> None:
        """
        Swap in ``model``.

        Other joints (names or count): everything sized or ordered by the joints starts over
        -- merger, held inputs, last outputs and M(q), statistics -- built first and assigned
        together, so no reader sees old and new lengths mixed.
        """
        self.effort.set_model(model)
        old = self.model
        command_index = command_order(model.joint_names, self.settings.command_joints)
        if old is not None and old.joint_names == model.joint_names:
            self.model, self.command_index = model, command_index
            self.model_generation += 1
            return
        n = model.dof
        merger = JointStateMerger(model.joint_names)
        exceed, ratio = np.zeros(n, dtype=np.int64), np.zeros(n)
        (
            self.model,
            self.command_index,
            self.merger,
            self.exceed_counts,
            self.max_effort_ratio,
            self.accel,
            self.reference,
            self.last,
            self._last_mass,
            self._mass_stats,
            self._mass_counter,
        ) = (model, command_index, merger, exceed, ratio, None, None, None, None, None, 0)
        self.model_generation += 1

    # -- inputs (each raises Rejected after counting it)
    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except Rejected as exc:
            self.reject(exc)
            raise

    def on_accelerations(self, data, now: float) -> None:
        self.rates['desired_accelerations'].tick()
        if self.model is None:
            return
        a = self._guard(validate_accelerations, data, self.model.dof)
        self.accel = (a, now)

    def on_serialized_reference(self, raw: bytes, deserialize, now: float) -> None:
        """Take a serialized JointTrajectory (:func:`~.reference_cdr.reference_of`)."""
        keep = None if self.model is None else self.model.dof
        names, points, total = self._guard(reference_of, raw, deserialize, keep)
        self.on_reference(names, points, now, total)

    def on_reference(self, joint_names, points, now: float, total: int | None = None) -> None:
        """Take a reference; ``total``: see :func:`~.inputs.validate_reference`."""
        self.rates['reference'].tick()
        if self.model is None:
            return
        ref = self._guard(
            validate_reference, joint_names, points, self.model.joint_names, total
        )
        self.reference = (ref, now)

    def on_wrench(
        self, force, torque, frame_id: str, stamp: float, now: float, clock: float | None = None
    ) -> None:
        """``clock``: the node's ROS clock [s], as in :meth:`on_joint_state`."""
        self.rates['contact_wrench'].tick()
        f, t = self._guard(
            validate_wrench, force, torque, frame_id, self.settings.effective_contact_frame
        )
        tolerance = self.settings.stamp_future_tolerance
        self._guard(check_stamp_future, 'contact_wrench', stamp, clock, tolerance)
        if (
            self.wrench is not None
            and stamp_ok(stamp)
            and now - self.wrench[1] <= self.settings.state_timeout
            and self.wrench[2] > stamp
        ):
            exc = Rejected(
                'contact_wrench.stamp_backwards',
                f'header.stamp {stamp:.9f} s is older than the last accepted '
                f'{self.wrench[2]:.9f} s',
            )
            self.reject(exc)
            raise exc
        self.wrench = ((f, t), now, stamp)

    def on_description(self, xml: str) -> RobotModel:
        """
        Take a new URDF (topic): rebuild and swap.

        Raises :class:`Rejected` keeping the old model.
        """
        model = self.build_description(xml)
        if model is not None:
            self.use_description(xml, model)
        return model

    def build_description(self, xml: str) -> RobotModel | None:
        """
        Build the model of a new URDF; change nothing (None: the running description).

        The slow half of :meth:`on_description` (a large URDF takes seconds), safe to run
        while joint states are handled: it reads only what parameter changes write.
        Raises :class:`Rejected`.
        """
        self.rates['robot_description'].tick()
        if xml == self.description and self.model is not None:
            return None  # re-published unchanged (e.g. latched, 1 Hz): nothing to rebuild
        try:
            return self._build(self.flat, xml, self.settings)
        except ModelError as exc:
            rej = Rejected('robot_description.invalid', str(exc))
            self.reject(rej)
            raise rej from None

    def use_description(self, xml: str, model: RobotModel) -> None:
        """Swap in a model from :meth:`build_description`."""
        self.description = xml
        self._set_model(model)

    def fresh(self, item, now) -> bool:
        """Return True if the (value, received) pair ``item`` is younger than ``state_timeout``."""
        return item is not None and now - item[1] <= self.settings.state_timeout

    def on_joint_state(
        self,
        names,
        position,
        velocity,
        stamp: float,
        now: float,
        clock: float | None = None,
        effort=(),
    ) -> Outputs | None:
        """
        Merge a JointState; return the outputs to publish, or ``None``.

        ``None``: state incomplete, stale or no model yet. Raises :class:`Rejected` for a bad
        message, and for outputs not published (``output.*``). ``clock``: the node's ROS clock
        [s] (``None``: stamps are not checked against it). ``effort``: the message's effort
        array, merged by joint name like the positions; once every model joint has a new
        one, the estimate of :class:`~.effort.EffortPipeline` goes to :attr:`effort_estimate`.
        """
        self.rates['joint_states'].tick()
        self.effort_estimate = None
        if self.model is None:
            return None
        st = self.settings
        self._guard(check_stamp_future, 'joint_states', stamp, clock, st.stamp_future_tolerance)
        eff = self.effort
        self._guard(
            self.merger.update, names, position, velocity, stamp, now, st.state_timeout,
            effort if eff.enabled else (),
        )
        if not len(velocity) and eff.enabled:  # q̇ = 0 merged: no sample for the observer
            eff.velocity_missing()
        m = self.merger
        if not m.complete or m.is_stale(now, st.state_timeout):
            return None
        model = self.model
        pm = self._per_model
        if pm.model is not model or pm.settings is not st:  # two identity tests per message
            pm = self._per_model = _per_model(model, st, self._internal)
        q, qd = m.q, m.qd  # read only below (the dynamics functions do not keep them)
        mode = 'measured'
        if self.fresh(self.reference, now):
            qf, qdf, qddf = self.reference[0]
            mode = 'reference'
        else:
            qf, qdf = q, qd
            qddf = self.accel[0] if self.fresh(self.accel, now) else pm.zeros
        contact, csrc = None, 'parameters'
        if self.fresh(self.wrench, now):
            contact, csrc = self.wrench[0], 'topic'
        mass_due = self._mass_counter + 1 >= st.mass_matrix_decimation or self._last_mass is None
        measured = m.take_effort(now, st.state_timeout) if eff.enabled else None
        if measured is not None:  # NaN/Inf effort is checked without numpy warnings
            self.effort_estimate = eff.update(
                measured, q, qd, stamp, now, pm.bound,
                self._outputs(pm, qf, qdf, qddf, mass_due) if contact is None else None,
            )
        # the observer's step computed M(q), G(q), the rigid-body feedforward and its checks:
        # one compiled call fewer each (a call whose code is not in the cache costs ~10 us in
        # the node)
        terms = eff.terms if measured is not None else None
        mass, grav, tau, checked = (None, None, None, None) if terms is None else terms
        # absurd but finite inputs overflow inside the kernels: no numpy warning on stderr, the
        # result is checked below
        with np.errstate(all='ignore'):
            if grav is None:
                grav = dynamics.gravity_torques(model, q)
                mass = dynamics.mass_matrix(model, q) if mass_due else None
            if tau is None:
                tau = dynamics.inverse_dynamics(model, qf, qdf, qddf, contact=contact)
            mass = mass if mass_due else None
            if checked is None:
                checked = output_checks(
                    tau, grav, mass, pm.bound, pm.inverse_limits, self.max_effort_ratio,
                    self.exceed_counts,
                )
        self._guard(check_outputs, *checked, pm.bound, mode, csrc)
        if st.feedforward_gravity != 'include':
            tau = self._without_gravity(pm, tau, grav, q, qf, mode, csrc)
        self._mass_counter = 0 if mass_due else self._mass_counter + 1
        if mass is not None:
            self._last_mass, self._mass_stats = mass, None
        out = Outputs(tau, grav, mass if st.publish_mass_matrix else None, mode, csrc)
        self.last = out
        self.outputs += 1
        self.rates['outputs'].tick()
        return out

    def _without_gravity(self, pm: _PerModel, tau, grav, q, qf, mode: str, csrc: str):
        """
        Return ``tau`` minus the gravity torques the robot adds itself (feedforward_gravity).

        ``exclude``: G(qf) of the model's gravity -- ``grav`` (G at the measured q, computed
        for ~/gravity_compensation) when ``qf`` is ``q``, else one gravity call;
        ``difference``: G(qf) of ``robot.internal_gravity``, one gravity call (none more
        when it equals the model's gravity: as ``exclude``). The difference is checked like
        every output (|tau - G| may reach twice the bound).
        """
        # no errstate needed: tau and grav are finite and below the bound (checked), G for
        # the internal gravity is bounded by its magnitude (<= 100 m/s^2); the peak on Python
        # floats: 2.5 us for 7 joints where np.max(np.abs(.)) costs 10 us (loaded machine)
        if pm.internal.internal is not None:  # difference, another gravity than the model's
            removed = dynamics.gravity_torques(pm.internal.internal, qf)
        elif qf is q:
            removed = grav
        else:
            removed = dynamics.gravity_torques(pm.model, qf)
        ff = tau - removed
        values = ff.tolist()
        peak = max(map(abs, values), default=0.0)
        if not math.isfinite(sum(values)):  # NaN or Inf anywhere makes the sum so
            outcome = _kernels.OUTPUT_TAU_NON_FINITE
        else:
            outcome = _kernels.OUTPUT_OK if peak <= pm.bound else _kernels.OUTPUT_IMPLAUSIBLE
        self._guard(check_outputs, outcome, peak, pm.bound, mode, csrc)
        return ff

    def _outputs(self, pm: _PerModel, qf, qdf, qddf, mass_due: bool) -> tuple:
        """
        Return the outputs the observer's step computes too (``None``: none).

        The feedforward torques (friction included, as ``inverse_dynamics`` adds it) when the
        inputs are float arrays, and their checks.
        """
        if not type(qf) is type(qdf) is type(qddf) is np.ndarray:
            return None
        return (
            dynamics.FRICTION_ID_ROW, qf, qdf, qddf, np.empty(qf.shape[0]), True, mass_due,
            pm.inverse_limits, self.max_effort_ratio, self.exceed_counts,
        )

    # -- parameters
    def propose(
        self, changes: Mapping[str, Any], *, structure_writable: bool = False,
        lifecycle: bool = False,
    ) -> Proposal:
        """
        Validate a set of parameter changes; the new model is built before anything changes.

        Raises :class:`ModelError` naming the parameter. ``structure_writable``: allow
        ``robot.*`` (an unconfigured lifecycle node). ``lifecycle``: a refused ``robot.*``
        says how to change it on the lifecycle node (cleanup, set, configure).
        """
        for name, value in changes.items():
            section = name.split('.', 1)[0]
            if value is None:
                raise ModelError(name, 'parameters cannot be undeclared')
            if name in ROS_PARAMETERS:
                continue
            check_parameter(name, value)
            if section == 'robot':
                if not structure_writable and name not in RUNTIME_ROBOT_PARAMETERS:
                    raise ModelError(
                        name,
                        'read-only at runtime: the robot structure is fixed while the node '
                        + (
                            'is configured (cleanup, set it, configure again); '
                            if lifecycle
                            else 'runs (restart it with another params file); '
                        )
                        + 'friction.*, payload.*, contact.*, armature, '
                        + ', '.join(RUNTIME_ROBOT_PARAMETERS)
                        + ' are writable',
                    )
            elif section in WRITABLE_SECTIONS:
                if '.' not in name and name not in WRITABLE_VALUES:
                    raise ModelError(name, 'expected a key like friction.viscous')
            elif name in READONLY_SETTINGS:
                raise ModelError(name, 'read-only at runtime (fixed when the node starts)')
            elif name not in WRITABLE_SETTINGS:
                close = closest_parameter(name)
                raise ModelError(
                    name,
                    'unknown parameter (not a node setting nor in robot/friction/payload/contact)'
                    + (f"; did you mean '{close}'?" if close else ''),
                )
        flat = dict(self.flat)
        flat.update(
            {
                k: (list(v) if isinstance(v, (list, tuple)) or hasattr(v, 'typecode') else v)
                for k, v in changes.items()
            }
        )
        settings = settings_from_parameters(flat)
        description = self.description
        if 'robot_description' in changes and settings.source == 'urdf':
            description = changes['robot_description'] or description
        model_changed = any(
            (k.split('.', 1)[0] in MODEL_SECTIONS and k not in WRITABLE_SETTINGS)
            or k == 'robot_description'
            for k in changes
        )
        model = self.model
        if model_changed:
            try:
                model = self._build(flat, description, settings)
            except ModelError as exc:
                if not (
                    settings.source == 'urdf'
                    and exc.key == 'robot_description'
                    and not description
                ):
                    raise
                model = None
        EffortPipeline.check(model, settings)
        return Proposal(flat, settings, model, description, _internal_model(model, settings))

    @staticmethod
    def parameter_reason(key: str) -> str:
        """
        Return the rate-limiter key of a rejected parameter set.

        The rate-limiter key of a rejected parameter set naming ``key``: its section or
        setting (a bounded set, whatever names the rejected sets carry).
        """
        section = key.split('.', 1)[0]
        if section in MODEL_SECTIONS or key in WRITABLE_SETTINGS or key in READONLY_SETTINGS:
            return f'parameters.{section}'
        return 'parameters.other'

    def apply(self, p: Proposal) -> None:
        self._internal = p.internal
        self.flat = p.flat
        self.settings = p.settings
        self.description = p.description
        if p.model is not None and p.model is not self.model:
            self._set_model(p.model)
        self.effort.configure(self.model, p.settings)

    # -- control stack
    def command_expired(self, now: float) -> bool:
        """Tell whether no torque can be computed (no model, incomplete or stale state)."""
        m = self.merger
        return (
            self.model is None
            or m is None
            or not m.complete
            or m.is_stale(now, self.settings.state_timeout)
        )

    def command(self, tau: np.ndarray) -> np.ndarray:
        """``tau`` (model order) in the order of ``command_joints``."""
        return tau if self.command_index is None else tau[self.command_index]

    def zero_command(self) -> list[float]:
        n = self.model.dof if self.command_index is None else len(self.command_index)
        return [0.0] * n

    def annotate(self, joint_names, points) -> np.ndarray | None:
        """
        Compute the efforts of every point of a JointTrajectory.

        ``None``: no model yet; raises :class:`Rejected` (counted) for a bad trajectory.
        """
        self.rates['trajectory'].tick()
        if self.model is None:
            return None
        model = self.annotation_model(self.model, self.settings)
        return self._guard(trajectory_efforts, model, joint_names, points)

    def annotate_serialized(self, raw: bytes, going=lambda: True) -> bytes | None:
        """
        Annotate a serialized JointTrajectory; return the serialized result.

        ``None``: no model yet, or ``going()`` turned False (the work stopped between two
        slices). Raises :class:`Rejected` (counted) for a bad trajectory. Reads the model once:
        a model swapped in meanwhile is used from the next trajectory on.
        """
        self.rates['trajectory'].tick()
        model = self.model
        if model is None:
            return None
        st = self.settings
        model = self.annotation_model(model, st)
        return self._guard(annotate_serialized, model, raw, st.max_points, going)

    def annotation_model(self, model: RobotModel, st: Settings) -> RobotModel:
        """
        Return the model whose inverse dynamics is ``feedforward_gravity``'s feed-forward.

        Inverse dynamics is affine in gravity, τ(g) = τ(0) + G(g) with G linear in g, so
        τ(g) − G(g') = τ(g − g'): ``exclude`` is the model without gravity, ``difference``
        the model with ``robot.gravity − robot.internal_gravity``; each trajectory point costs
        nothing more than in ``include``. Derived once per model and settings.
        """
        how = st.feedforward_gravity
        if how == 'include':
            return model
        cached = self._annotation
        if cached is not None and cached[0] is model and cached[1] is st:
            return cached[2]
        removed = model.gravity if how == 'exclude' else np.array(st.internal_gravity)
        derived = model.with_gravity(model.gravity - removed)
        self._annotation = (model, st, derived)
        return derived

    # -- diagnostics
    def diagnostics(self, now: float) -> list[tuple[str, int, str, dict]]:
        """``[(name, level, message, {key: value-string})]`` for a DiagnosticArray."""
        return diagnostics(self, now)
