"""
What the inverse-dynamics node does, without ROS: :class:`InverseDynamicsLogic`.

The rclpy nodes (:mod:`newton_euler_ros.node.ros`) only convert messages and parameters into
calls of :class:`InverseDynamicsLogic` and its results back into messages. Everything that
decides something lives in this package and is tested without ROS
(``test/unit/test_node_logic.py``):

* :mod:`.settings` -- the settings table and its validation;
* :mod:`.inputs` -- the joint-state merger and the validation of every input message, with a
  reason for every rejection (counted by ``<input>.<reason>``);
* this module -- the state machine: inputs in, outputs out;
* :mod:`.output_rules` -- what is derived once per model, the checks of every output,
  ``feedforward_gravity``;
* :mod:`.proposal` -- parameter sets -> a new model and new settings, validated first and
  swapped as one object (:meth:`InverseDynamicsLogic.propose` / :meth:`InverseDynamicsLogic.
  apply`); the model itself is built by
  :func:`newton_euler_ros.parameters.model_from_node_parameters`;
* :mod:`.base_imu`, :mod:`.ft_input` -- the base IMU and the wrist force/torque sensor;
* :mod:`.diagnostics` -- statistics and ``/diagnostics``.

Times: ``now`` arguments are monotonic seconds (freshness, rates); ``stamp`` arguments are
message header stamps in seconds (``0`` = not stamped).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .base_imu import BaseImuInput
from .diagnostics import diagnostics
from .diagnostics import mass_matrix_stats
from .diagnostics import MassMatrixStats
from .diagnostics import RateCounter
from .diagnostics import RateLimiter
from .effort import EffortEstimate
from .effort import EffortPipeline
from .ft_input import FtSensorInput
from .inputs import check_stamp_future
from .inputs import check_wrench_stamp
from .inputs import JointStateMerger
from .inputs import Rejected
from .inputs import stamp_ok
from .inputs import validate_accelerations
from .inputs import validate_reference
from .inputs import validate_wrench
from .output_rules import base_terms
from .output_rules import check_outputs
from .output_rules import held_still
from .output_rules import internal_model
from .output_rules import MessageInputs
from .output_rules import NO_INTERNAL
from .output_rules import on_base
from .output_rules import output_bound
from .output_rules import output_checks
from .output_rules import Outputs
from .output_rules import per_model
from .output_rules import PerModel
from .output_rules import without_gravity
from .proposal import parameter_reason
from .proposal import Proposal
from .proposal import propose
from .proposal import RUNTIME_ROBOT_PARAMETERS
from .reference_cdr import reference_of
from .sensor_inputs import SensorInputs
from .settings import check_parameters
from .settings import Settings
from .settings import settings_from_parameters
from .stack import command_order
from .trajectory import annotate_serialized
from .trajectory import trajectory_efforts
from .. import dynamics
from ..model import ModelError
from ..model import RobotModel
from ..parameters import check_urdf_source
from ..parameters import description_from_file
from ..parameters import model_from_node_parameters

__all__ = [
    'InverseDynamicsLogic',
    'Outputs',
    'Proposal',
    'RUNTIME_ROBOT_PARAMETERS',
    'output_bound',
]


class InverseDynamicsLogic(SensorInputs):
    """The node's state machine: inputs in, outputs and diagnostics out (no ROS)."""

    INPUTS = (
        'joint_states',
        'desired_accelerations',
        'reference',
        'contact_wrench',
        'robot_description',
        'trajectory',
        'base_imu',
        'wrench_in',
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
        self.tip_wrenches: dict[str, tuple] = {}  # a tree's: tip -> the last (f, t), now, stamp
        self.last: Outputs | None = None
        self._last_mass: np.ndarray | None = None  # last computed M(q)
        self._mass_stats: MassMatrixStats | None = None  # its statistics, computed when asked
        self._per_model = PerModel(None, None, None, None, None, False, NO_INTERNAL)
        self._internal = internal_model(self.model, self.settings)  # of the next model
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
        self.imu = BaseImuInput(self.settings)  # ~/base_imu (base_imu.py)
        self.ft = FtSensorInput(self.model, self.settings)  # ~/wrench_in (ft_input.py)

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
        self.ft.configure(model, self.settings)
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
        """
        Take a contact wrench (``clock``: as in :meth:`on_joint_state`).

        A tree's ``frame_id`` names its tip; each tip keeps its own last wrench and stamp.
        """
        self.rates['contact_wrench'].tick()
        st, tips = self.settings, (self.model.tips if self.model is not None else ())
        frame = st.effective_contact_frame
        f, t = self._guard(validate_wrench, force, torque, frame_id, frame, tips)
        self._guard(check_stamp_future, 'contact_wrench', stamp, clock, st.stamp_future_tolerance)
        last = self.tip_wrenches.get(frame_id) if len(tips) > 1 else self.wrench
        self._guard(check_wrench_stamp, last, stamp, now, st.state_timeout)
        self.wrench = ((f, t), now, stamp)
        if len(tips) > 1:
            self.tip_wrenches[frame_id] = self.wrench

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
        if self.ft.enabled:  # q̈ for the F/T sensor's tool load, when none is desired
            self.ft.joint_state(m.qd, stamp if stamp_ok(stamp) else now, now)
        pm = self._per_model
        if pm.model is not self.model or pm.settings is not st:  # two identity tests a message
            pm = self._per_model = per_model(self.model, st, self._internal)
        used = self._inputs_now(pm, now)
        mass_due = self._mass_counter + 1 >= st.mass_matrix_decimation or self._last_mass is None
        measured = m.take_effort(now, st.state_timeout) if eff.enabled else None
        base_terms = None
        if measured is not None:  # NaN/Inf effort is checked without numpy warnings
            self.effort_estimate, base_terms = self._observe(
                pm, used, measured, stamp, now, mass_due
            )
        # the observer's step computed M(q), G(q), the rigid-body feedforward and its checks:
        # one compiled call fewer each (a call whose code is not in the cache costs ~10 us in
        # the node)
        terms = eff.terms if measured is not None else None
        terms = (None,) * 4 if terms is None else terms
        if used.base is not None:
            terms = self._base_terms(terms, base_terms, used)
        tau, grav, mass = self._torques(pm, used, terms, mass_due)
        return self._finish(pm, used, tau, grav, mass, mass_due)

    def _inputs_now(self, pm: PerModel, now: float) -> MessageInputs:
        """Pick the feed-forward's state, the contact wrench and the base motion for ``now``."""
        m = self.merger
        if self.fresh(self.reference, now):
            qf, qdf, qddf = self.reference[0]
            mode = 'reference'
        else:
            qf, qdf = m.q, m.qd  # read only (the dynamics functions do not keep them)
            qddf = self.accel[0] if self.fresh(self.accel, now) else pm.zeros
            mode = 'measured'
        contact, csrc = None, 'parameters'
        if self.fresh(self.wrench, now):
            contact, csrc = self.wrench[0], 'topic'
            if self.tip_wrenches:  # a tree: the fresh tips' wrenches (the others exert none)
                contact = self._tip_contact(pm.model, now)
        base = self.imu.base(now) if self.imu.enabled else None
        return MessageInputs(qf, qdf, qddf, mode, contact, csrc, base)

    def _tip_contact(self, model: RobotModel, now: float) -> dict:
        """Return the fresh per-tip wrenches of a tree's tips (``{tip: (f, t)}``)."""
        held = self.tip_wrenches.items()
        return {k: v[0] for k, v in held if k in model.tips and self.fresh(v, now)}

    def _observe(self, pm: PerModel, used: MessageInputs, measured, stamp, now, mass_due: bool):
        """
        Feed the observer (and the payload window) one sample: ``(estimate, base terms)``.

        On a base IMU's moving base the measured effort enters with the base's own torques
        taken out, ``τ − (h(q, q̇; base) − h(q, q̇))`` (``h``: RNEA at ``q̈ = 0``, friction
        off): exactly the fixed-base arm the observer models (the payload window's rows too,
        with the model's payload in that correction); the base terms are
        :func:`~.output_rules.base_terms`' ``(held, delta)`` (None on a fixed base).
        """
        q, qd = self.merger.q, self.merger.qd
        terms = None
        if used.base is not None:
            with np.errstate(all='ignore'):  # absurd effort: checked by the observer's rules
                terms = base_terms(pm, q, qd, used.base, True)
                measured = measured - terms[1]
        feedforward = None
        if used.contact is None:
            feedforward = self._outputs(pm, used.qf, used.qdf, used.qddf, mass_due)
        estimate = self.effort.update(measured, q, qd, stamp, now, pm.bound, feedforward)
        return estimate, terms

    def _base_terms(self, terms: tuple, base: tuple | None, used: MessageInputs) -> tuple:
        """
        Return the observer step's ``(M, G, τ, checked)`` for a moving base.

        ``base``: :func:`~.output_rules.base_terms`' ``(held, delta)`` of the observer's
        sample (None: none). M(q) as it is; G the torques holding the arm still on the base;
        the step's fixed-base feed-forward plus ``delta`` (the base's own torques at the
        measured q, q̇, which do not depend on q̈: τ(q̈; base) − τ(q̈) = h(base) − h) when it
        was computed at the measured state, else none; the checks again. A moving-base τ of
        its own would be one more compiled call.
        """
        mass, _, tau, _ = terms
        if base is None:
            return mass, None, None, None
        held, delta = base
        if tau is None or used.qf is not self.merger.q:
            return mass, held, None, None
        return mass, held, tau + delta, None

    def _torques(self, pm: PerModel, used: MessageInputs, terms: tuple, mass_due: bool) -> tuple:
        """
        ``(τ, G, M or None)`` of this message and their checks (``output.*`` raised).

        ``terms``: the observer step's ``(M, G, τ, checked)`` (``None`` where not computed).
        """
        mass, grav, tau, checked = terms
        model, q = pm.model, self.merger.q
        # absurd but finite inputs overflow inside the kernels: no numpy warning on stderr, the
        # result is checked below
        with np.errstate(all='ignore'):
            if grav is None:
                base = used.base
                grav = dynamics.gravity_torques(model, q) if base is None else held_still(
                    pm, q, base
                )
            if mass is None and mass_due:
                mass = dynamics.mass_matrix(model, q)
            if tau is None:
                if used.base is None or used.contact is not None:
                    tau = dynamics.inverse_dynamics(
                        model, used.qf, used.qdf, used.qddf, contact=used.contact,
                        **({} if used.base is None else {'gravity': False, 'base': used.base}),
                    )
                else:  # friction added below, as inverse_dynamics adds it
                    tau = on_base(pm, used.qf, used.qdf, used.qddf, used.base)
                    if pm.friction:
                        tau += dynamics.friction_of(model, used.qdf, used.qddf)
            mass = mass if mass_due else None
            if checked is None:
                checked = output_checks(
                    tau, grav, mass, pm.bound, pm.inverse_limits, self.max_effort_ratio,
                    self.exceed_counts,
                )
        self._guard(check_outputs, *checked, pm.bound, used.mode, used.csrc)
        return tau, grav, mass

    def _finish(
        self, pm: PerModel, used: MessageInputs, tau, grav, mass, mass_due: bool
    ) -> Outputs:
        """Apply ``feedforward_gravity``, keep M(q) and the statistics; the outputs."""
        st = self.settings
        if st.feedforward_gravity != 'include':
            tau = self._guard(
                without_gravity, pm, tau, grav, self.merger.q, used.qf, used.mode, used.csrc,
                used.base,
            )
        self._mass_counter = 0 if mass_due else self._mass_counter + 1
        if mass is not None:
            self._last_mass, self._mass_stats = mass, None
        out = Outputs(tau, grav, mass if st.publish_mass_matrix else None, used.mode, used.csrc)
        self.last = out
        self.outputs += 1
        self.rates['outputs'].tick()
        return out

    def _outputs(self, pm: PerModel, qf, qdf, qddf, mass_due: bool) -> tuple:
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
        """Validate a set of parameter changes (:func:`.proposal.propose`)."""
        return propose(
            self, changes, self._build, structure_writable=structure_writable,
            lifecycle=lifecycle,
        )

    #: the rate-limiter key of a rejected parameter set (:func:`.proposal.parameter_reason`)
    parameter_reason = staticmethod(parameter_reason)

    def apply(self, p: Proposal) -> None:
        self._internal = p.internal
        self.flat = p.flat
        self.settings = p.settings
        self.description = p.description
        if p.model is not None and p.model is not self.model:
            self._set_model(p.model)
        self.effort.configure(self.model, p.settings)
        self.imu.configure(p.settings)
        self.ft.configure(self.model, p.settings)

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
