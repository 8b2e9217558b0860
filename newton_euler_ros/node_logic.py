"""What the inverse-dynamics node does, without ROS.

The rclpy nodes (:mod:`newton_euler_ros.inverse_dynamics_node`,
:mod:`newton_euler_ros.lifecycle_node`) only convert messages and parameters into calls of
:class:`InverseDynamicsLogic` and its results back into messages. Everything that decides
something lives here and is tested without ROS (``test/test_node_logic.py``):

* :class:`JointStateMerger` — JointState (by *name*) -> q, qd in model order; partial and
  reordered messages are merged; the state is complete once every model joint was seen.
* input validation with a reason for every rejection (:class:`Rejected`), counted by
  ``<input>.<reason>`` (:class:`InverseDynamicsLogic.rejections`);
* parameter sets -> a new model and new settings, validated first and swapped as one object
  (:meth:`InverseDynamicsLogic.propose` / :meth:`InverseDynamicsLogic.apply`);
* output assembly (tau_ff, G(q), M(q) and its statistics) with the dynamics library;
* statistics for ``/diagnostics``.

Times: ``now`` arguments are monotonic seconds (freshness, rates); ``stamp`` arguments are
message header stamps in seconds (``0`` = not stamped; only used to reject stamps going
backwards).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from . import dynamics
from .model import ModelError, RobotModel
from .parameters import MODEL_SECTIONS, flatten, load_params_file, model_from_parameters

__all__ = [
    "Rejected", "Settings", "SETTINGS_DEFAULTS", "WRITABLE_SETTINGS", "READONLY_SETTINGS",
    "settings_from_parameters", "build_model", "default_robot_parameters", "JointStateMerger",
    "Outputs", "MassMatrixStats", "mass_matrix_stats", "InverseDynamicsLogic", "Proposal",
    "RateLimiter", "REJECTION_REASONS", "OK", "WARN", "ERROR",
]

OK, WARN, ERROR = 0, 1, 2

#: every rejection the node counts, ``<input>.<reason>`` -> what it means (README "Failure behaviour")
REJECTION_REASONS = {
    "joint_states.empty": "no names in the message",
    "joint_states.length_mismatch": "position (or non-empty velocity) length differs from name length",
    "joint_states.duplicate_name": "a joint name appears twice",
    "joint_states.no_model_joints": "none of the model's joints in the message",
    "joint_states.non_finite": "NaN/Inf in position or velocity of a model joint",
    "joint_states.stamp_backwards": "header stamp older than the last accepted one for a joint",
    "desired_accelerations.wrong_length": "length differs from the model's dof",
    "desired_accelerations.non_finite": "NaN/Inf value",
    "reference.no_points": "JointTrajectory without points",
    "reference.duplicate_name": "a joint name appears twice",
    "reference.unknown_name": "a joint the model does not have",
    "reference.missing_joints": "not every model joint named",
    "reference.length_mismatch": "positions/velocities/accelerations of points[0] do not match joint_names",
    "reference.non_finite": "NaN/Inf in points[0]",
    "contact_wrench.non_finite": "NaN/Inf in force or torque",
    "contact_wrench.wrong_frame": "header.frame_id is neither empty nor the contact frame",
    "contact_wrench.stamp_backwards": "header stamp older than the last accepted wrench",
    "robot_description.invalid": "URDF could not be turned into a model (the old model keeps running)",
    "output.non_finite": "a computed output was not finite (nothing published)",
}


class Rejected(Exception):
    """An input message is rejected as a whole. ``reason``: key of :data:`REJECTION_REASONS`."""

    def __init__(self, reason: str, detail: str):
        self.reason = reason
        self.detail = detail
        super().__init__(f"{reason}: {detail}")


# ----------------------------------------------------------------------------- settings
SETTINGS_DEFAULTS: dict[str, Any] = {
    "state_timeout": 0.5,                 # [s]
    "publish_feedforward": True,
    "publish_effort_command": True,
    "publish_gravity_compensation": True,
    "publish_mass_matrix": True,
    "mass_matrix_decimation": 1,          # publish M every k-th joint_states message
    "diagnostics_period": 1.0,            # [s]
    "joint_states_qos": "sensor_data",    # sensor_data | reliable
    "contact_frame": "",                  # "" -> tip_link (urdf) or "tool"
    "robot_description": "",              # URDF text (robot.source: urdf)
}
#: node settings a running node accepts through SetParameters
WRITABLE_SETTINGS = {"state_timeout", "publish_feedforward", "publish_effort_command",
                     "publish_gravity_compensation", "publish_mass_matrix", "mass_matrix_decimation",
                     "contact_frame", "robot_description"}
#: node settings fixed at start (they shape subscriptions and timers)
READONLY_SETTINGS = {"joint_states_qos", "diagnostics_period"}
#: parameters rclpy itself declares
ROS_PARAMETERS = {"use_sim_time", "start_type_description_service"}
WRITABLE_SECTIONS = ("friction", "payload", "contact")


@dataclass(frozen=True)
class Settings:
    state_timeout: float = 0.5
    publish_feedforward: bool = True
    publish_effort_command: bool = True
    publish_gravity_compensation: bool = True
    publish_mass_matrix: bool = True
    mass_matrix_decimation: int = 1
    diagnostics_period: float = 1.0
    joint_states_qos: str = "sensor_data"
    contact_frame: str = ""
    robot_description: str = ""
    source: str = "parameters"
    root_link: str = ""
    tip_link: str = ""
    locked_joints: Mapping[str, float] = field(default_factory=dict)

    @property
    def effective_contact_frame(self) -> str:
        if self.contact_frame:
            return self.contact_frame
        return self.tip_link if (self.source == "urdf" and self.tip_link) else "tool"


def _bool(key, v) -> bool:
    if isinstance(v, bool):
        return v
    raise ModelError(key, f"expected true or false, got {v!r}")


def _positive(key, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) or float(v) <= 0.0:
        raise ModelError(key, f"expected a finite number > 0, got {v!r}")
    return float(v)


def _str(key, v) -> str:
    if not isinstance(v, str):
        raise ModelError(key, f"expected a string, got {v!r}")
    return v


def settings_from_parameters(flat: Mapping[str, Any]) -> Settings:
    """Node settings from flat (dotted) parameters; raises :class:`ModelError` naming the key."""
    g = lambda k: flat.get(k, SETTINGS_DEFAULTS.get(k))  # noqa: E731
    dec = g("mass_matrix_decimation")
    if isinstance(dec, bool) or not isinstance(dec, int) or dec < 1:
        raise ModelError("mass_matrix_decimation", f"expected an integer >= 1, got {dec!r}")
    qos = g("joint_states_qos")
    if qos not in ("sensor_data", "reliable"):
        raise ModelError("joint_states_qos", f"expected sensor_data or reliable, got {qos!r}")
    source = flat.get("robot.source", "parameters")
    if source not in ("parameters", "urdf"):
        raise ModelError("robot.source", f"expected parameters or urdf, got {source!r}")
    locked = {}
    for k, v in flat.items():
        if k.startswith("robot.locked_joints."):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise ModelError(k, f"expected a finite joint position, got {v!r}")
            locked[k[len("robot.locked_joints."):]] = float(v)
    return Settings(
        state_timeout=_positive("state_timeout", g("state_timeout")),
        publish_feedforward=_bool("publish_feedforward", g("publish_feedforward")),
        publish_effort_command=_bool("publish_effort_command", g("publish_effort_command")),
        publish_gravity_compensation=_bool("publish_gravity_compensation", g("publish_gravity_compensation")),
        publish_mass_matrix=_bool("publish_mass_matrix", g("publish_mass_matrix")),
        mass_matrix_decimation=dec,
        diagnostics_period=_positive("diagnostics_period", g("diagnostics_period")),
        joint_states_qos=qos,
        contact_frame=_str("contact_frame", g("contact_frame")),
        robot_description=_str("robot_description", g("robot_description")),
        source=source,
        root_link=_str("robot.root_link", flat.get("robot.root_link", "")),
        tip_link=_str("robot.tip_link", flat.get("robot.tip_link", "")),
        locked_joints=locked,
    )


def default_robot_parameters() -> tuple[dict[str, Any], str]:
    """Flat parameters of the embedded default robot (the shipped Panda config) and its path."""
    from .configs import DEFAULT_ROBOT, config_path

    path = config_path(DEFAULT_ROBOT)
    return flatten(load_params_file(path)), str(path)


def _model_keys(flat: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in flat.items() if k.split(".", 1)[0] in MODEL_SECTIONS}


def _vec(v):
    return list(v) if not isinstance(v, (str, bytes)) else v


def build_model(flat: Mapping[str, Any], description: str | None = None) -> RobotModel:
    """The model the parameters describe (``robot.source: parameters`` or ``urdf``).

    ``description``: URDF text (for ``urdf``; else the ``robot_description`` parameter).
    Raises :class:`ModelError` naming the parameter; for ``urdf`` without any description yet,
    ``ModelError("robot_description", "not set ...")``.
    """
    params = _model_keys(flat)
    source = flat.get("robot.source", "parameters")
    if source != "urdf":
        return model_from_parameters(params)
    xml = description if description else flat.get("robot_description", "")
    if not xml:
        raise ModelError("robot_description", "not set (waiting for the robot_description topic)")
    root, tip = flat.get("robot.root_link", ""), flat.get("robot.tip_link", "")
    if not isinstance(root, str) or not root:
        raise ModelError("robot.root_link", "required with robot.source: urdf")
    if not isinstance(tip, str) or not tip:
        raise ModelError("robot.tip_link", "required with robot.source: urdf")
    locked = settings_from_parameters(flat).locked_joints
    gravity = flat.get("robot.gravity", [0.0, 0.0, -9.81])
    try:
        model = RobotModel.from_urdf(xml, root, tip, locked_joints=dict(locked) or None, gravity=_vec(gravity))
    except ModelError:
        raise
    except Exception as exc:  # a loader bug or an unexpected parse error: still a clear rejection
        raise ModelError("robot_description", f"{type(exc).__name__}: {exc}") from None
    # explicit friction/payload/contact parameters override the URDF's values
    fr = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("friction.")}
    allowed_fr = {"viscous", "coulomb", "static", "velocity_threshold", "breakaway_lookahead"}
    for k in fr:
        if k not in allowed_fr:
            raise ModelError(f"friction.{k}", f"unknown key (allowed: {', '.join(sorted(allowed_fr))})")
    if fr:
        model = model.with_friction(**{k: (_vec(v) if k in ("viscous", "coulomb", "static") else v)
                                       for k, v in fr.items()})
    pay = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("payload.")}
    for k in pay:
        if k not in ("mass", "com", "inertia"):
            raise ModelError(f"payload.{k}", "unknown key (allowed: com, inertia, mass)")
    if pay:
        p = model.payload
        model = model.with_payload(pay.get("mass", p.mass), _vec(pay.get("com", p.com)),
                                   _vec(pay.get("inertia", _six(p.inertia))))
    con = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("contact.")}
    for k in con:
        if k not in ("force", "torque"):
            raise ModelError(f"contact.{k}", "unknown key (allowed: force, torque)")
    if con:
        model = model.with_contact(_vec(con.get("force", model.contact.force)),
                                   _vec(con.get("torque", model.contact.torque)))
    return model


def _six(i):
    i = np.asarray(i)
    return [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


# ----------------------------------------------------------------------------- inputs
def _stamp_ok(stamp: float) -> bool:
    return stamp > 0.0


def _sum_finite(values) -> bool:
    """True only if every value is finite (a finite sum has no NaN/Inf terms); False means
    "do the exact check" (the sum of finite values may overflow; values numpy converts)."""
    try:
        return math.isfinite(sum(values))
    except (TypeError, ValueError, OverflowError):
        return False


def _model_entries(values, field: str, key: tuple, src, n: int) -> np.ndarray:
    """The message's ``field`` values of the model joints it carries (``src`` selects them;
    ``None``: all, in order); :class:`Rejected` naming the joint if one of those is not finite."""
    arr = np.asarray(values, dtype=float)
    if src is not None:
        arr = arr[src]
    # sum() finite => every value finite; else the exact check (NaN among unknown joints is fine)
    if not _sum_finite(values) and not np.isfinite(arr).all():
        bad = key[int(_msg_rows(src, n)[np.argmax(~np.isfinite(arr))])]
        raise Rejected("joint_states.non_finite", f"{field} of {bad!r} is not finite")
    return arr


def _msg_rows(src, n: int) -> np.ndarray:
    """Message rows of the selected values (``src`` ``None``: all ``n`` rows in order)."""
    return np.arange(n) if src is None else src


class JointStateMerger:
    """Merges JointState messages into q, qd in the model's joint order, by name.

    * names not in the model are ignored (other sources share ``joint_states``), but a message
      with none of the model's joints is rejected (``no_model_joints``);
    * an empty ``velocity`` array means qd = 0 for the joints of that message (position-only
      publishers); a non-empty one must match ``name`` in length;
    * ``effort`` is never read (``NaN`` there is fine);
    * the message is validated completely before anything is merged (never half-applied).
    """

    def __init__(self, joint_names: Sequence[str]):
        self.names = tuple(joint_names)
        self.index = {n: i for i, n in enumerate(self.names)}
        n = len(self.names)
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.seen = np.zeros(n, dtype=bool)
        self.received = np.full(n, -np.inf)   # monotonic receive time per joint
        self.stamp = np.zeros(n)              # last accepted header stamp per joint
        self.without_velocity = 0             # accepted messages that had no velocity array
        # per-message fast path (same results): the name checks and index mapping are cached
        # per name tuple; upper bound of every stamp in self.stamp; min(self.received)
        self._plans: dict[tuple, tuple] = {}
        self._max_stamp = 0.0
        self._oldest = -math.inf
        self._complete = n == 0

    def update(self, names: Sequence[str], position: Sequence[float], velocity: Sequence[float],
               stamp: float, now: float, state_timeout: float = math.inf) -> None:
        key = tuple(names)
        n = len(key)
        plan = self._plans.get(key)
        if plan is None and not n:
            raise Rejected("joint_states.empty", "name: empty")
        if len(position) != n:
            raise Rejected("joint_states.length_mismatch",
                           f"position: {len(position)} values for {n} names")
        if len(velocity) not in (0, n):
            raise Rejected("joint_states.length_mismatch",
                           f"velocity: {len(velocity)} values for {n} names")
        if plan is None:
            plan = self._plan(key)
        idx, src, sel, covers_all = plan
        pos = _model_entries(position, "position", key, src, n)
        vel = _model_entries(velocity, "velocity", key, src, n) if len(velocity) else 0.0
        stamped = _stamp_ok(stamp)
        if stamped and stamp < self._max_stamp:  # else no joint has a newer stamp
            # a joint that went stale forgets its last stamp (a restarted source recovers)
            fresh = (now - self.received[idx]) <= state_timeout
            back = fresh & (self.stamp[idx] > stamp)
            if back.any():
                j = self.names[int(idx[np.argmax(back)])]
                raise Rejected("joint_states.stamp_backwards",
                               f"header.stamp {stamp:.9f} s is older than {self.stamp[idx][back].max():.9f} s "
                               f"accepted for {j!r}")
        self.q[sel] = pos
        self.qd[sel] = vel
        if not self._complete:
            self.seen[sel] = True
            self._complete = bool(self.seen.all())
        self.received[sel] = now
        self._oldest = now if covers_all else float(self.received.min())
        if stamped:
            self.stamp[sel] = stamp
            if stamp > self._max_stamp:
                self._max_stamp = stamp
        if not len(velocity):
            self.without_velocity += 1

    def _plan(self, key: tuple) -> tuple:
        """The checks that depend on the names only, and the mapping (cached per name tuple):
        ``(model indices, message rows or None when they are 0..n-1, target index, all joints?)``."""
        names = list(key)
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise Rejected("joint_states.duplicate_name", f"name: {dup} given twice")
        rows = [(self.index[nm], k) for k, nm in enumerate(names) if nm in self.index]
        if not rows:
            raise Rejected("joint_states.no_model_joints",
                           f"name: none of the model joints {list(self.names)} in {names[:8]}")
        idx = np.fromiter((i for i, _ in rows), dtype=int, count=len(rows))
        src = np.fromiter((k for _, k in rows), dtype=int, count=len(rows))
        if len(rows) == len(names):
            src = None  # every name is a model joint: rows are 0..n-1
        in_order = len(rows) == len(self.names) and src is None and key == self.names
        sel = slice(None) if in_order else idx
        plan = (idx, src, sel, len(rows) == len(self.names))
        if len(self._plans) >= 64:  # many different name lists (fuzzing): do not grow without bound
            self._plans.clear()
        self._plans[key] = plan
        return plan

    def is_stale(self, now: float, timeout: float) -> bool:
        """``bool(self.stale(now, timeout))``, without building the list."""
        return now - self._oldest > timeout

    @property
    def complete(self) -> bool:
        return self._complete

    def missing(self) -> list[str]:
        return [n for n, s in zip(self.names, self.seen) if not s]

    def stale(self, now: float, timeout: float) -> list[str]:
        """Model joints not updated within ``timeout`` (never-seen joints included)."""
        return [n for n, t in zip(self.names, self.received) if now - t > timeout]


def validate_accelerations(data: Sequence[float], n: int) -> np.ndarray:
    a = np.asarray(data, dtype=float).reshape(-1)
    if a.size != n:
        raise Rejected("desired_accelerations.wrong_length",
                       f"data: {a.size} values, the model has {n} joints (model order)")
    if not np.isfinite(a).all():
        raise Rejected("desired_accelerations.non_finite", f"data[{int(np.argmax(~np.isfinite(a)))}] is not finite")
    return a


def validate_reference(joint_names: Sequence[str], points: Sequence[Any], model_names: Sequence[str]):
    """``(q_d, qd_d, qdd_d)`` in model order from a JointTrajectory's ``points[0]``.

    ``points`` items need ``positions``, ``velocities``, ``accelerations`` (empty velocity or
    acceleration arrays mean zero).
    """
    names = list(joint_names)
    if not points:
        raise Rejected("reference.no_points", "points: empty")
    if len(set(names)) != len(names):
        raise Rejected("reference.duplicate_name", f"joint_names: {sorted({x for x in names if names.count(x) > 1})}")
    index = {nm: i for i, nm in enumerate(model_names)}
    unknown = [nm for nm in names if nm not in index]
    if unknown:
        raise Rejected("reference.unknown_name", f"joint_names: {unknown} not in the model")
    missing = [nm for nm in model_names if nm not in set(names)]
    if missing:
        raise Rejected("reference.missing_joints", f"joint_names: {missing} missing")
    p = points[0]
    order = [names.index(nm) for nm in model_names]
    out = []
    for fld, required in (("positions", True), ("velocities", False), ("accelerations", False)):
        v = np.asarray(getattr(p, fld), dtype=float).reshape(-1)
        if v.size == 0 and not required:
            out.append(np.zeros(len(model_names)))
            continue
        if v.size != len(names):
            raise Rejected("reference.length_mismatch", f"points[0].{fld}: {v.size} values for {len(names)} joint_names")
        if not np.isfinite(v).all():
            raise Rejected("reference.non_finite", f"points[0].{fld}[{int(np.argmax(~np.isfinite(v)))}] is not finite")
        out.append(v[order])
    return tuple(out)


def validate_wrench(force: Sequence[float], torque: Sequence[float], frame_id: str, contact_frame: str):
    f = np.asarray(force, dtype=float).reshape(3)
    t = np.asarray(torque, dtype=float).reshape(3)
    if not (np.isfinite(f).all() and np.isfinite(t).all()):
        raise Rejected("contact_wrench.non_finite", "wrench.force/torque: non-finite value")
    if frame_id not in ("", contact_frame):
        raise Rejected("contact_wrench.wrong_frame",
                       f"header.frame_id {frame_id!r}: expected {contact_frame!r} (the tool frame) or empty")
    return f, t


# ----------------------------------------------------------------------------- outputs
@dataclass(frozen=True)
class MassMatrixStats:
    condition_number: float
    min_eigenvalue: float
    max_eigenvalue: float
    positive_definite: bool


def mass_matrix_stats(m: np.ndarray) -> MassMatrixStats:
    ev = np.linalg.eigvalsh(0.5 * (m + m.T))
    lo, hi = float(ev[0]), float(ev[-1])
    cond = hi / lo if lo > 0.0 else math.inf
    return MassMatrixStats(cond, lo, hi, lo > 0.0)


@dataclass(frozen=True)
class Outputs:
    """Everything published for one joint_states message (all finite)."""

    tau: np.ndarray                 # feed-forward, model order [N·m | N]
    gravity: np.ndarray             # G(q) measured, payload included
    mass_matrix: np.ndarray | None  # M(q) measured (every mass_matrix_decimation-th message)
    mode: str                       # "measured" | "reference"
    contact: str                    # "parameters" | "topic"


@dataclass(frozen=True)
class Proposal:
    """A validated parameter set: the complete new state, swapped in one assignment."""

    flat: dict
    settings: Settings
    model: RobotModel | None
    description: str | None


class RateLimiter:
    """At most one log line per key and ``period`` seconds; says how many were suppressed."""

    def __init__(self, period: float = 1.0):
        self.period = period
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def allow(self, key: str, now: float) -> tuple[bool, int]:
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return False, 0
        self._last[key] = now
        return True, self._suppressed.pop(key, 0)


class _Rate:
    def __init__(self):
        self.total = 0
        self._window = 0
        self._since = None
        self.rate = 0.0

    def tick(self):
        self.total += 1
        self._window += 1

    def sample(self, now: float) -> float:
        if self._since is not None and now > self._since:
            self.rate = self._window / (now - self._since)
        self._since = now
        self._window = 0
        return self.rate


class InverseDynamicsLogic:
    """The node's state machine: inputs in, outputs and diagnostics out (no ROS)."""

    INPUTS = ("joint_states", "desired_accelerations", "reference", "contact_wrench", "robot_description")

    def __init__(self, flat: Mapping[str, Any], *, description: str | None = None):
        """Build from flat parameters; raises :class:`ModelError` for a bad configuration.

        With ``robot.source: urdf`` and no description yet, the logic starts without a model
        (:attr:`model` is ``None``) and waits for :meth:`on_description`.
        """
        self.flat = dict(flat)
        self.settings = settings_from_parameters(self.flat)
        self.description = description
        self.model: RobotModel | None = None
        self.merger: JointStateMerger | None = None
        try:
            self.model = build_model(self.flat, description)
        except ModelError as exc:
            if not (self.settings.source == "urdf" and exc.key == "robot_description"
                    and not (description or self.flat.get("robot_description"))):
                raise
        if self.model is not None:
            self.merger = JointStateMerger(self.model.joint_names)
        self.rejections: dict[str, int] = {}
        self.last_rejection: dict[str, str] = {}
        self.rates = {k: _Rate() for k in self.INPUTS + ("outputs",)}
        self.accel: tuple[np.ndarray, float] | None = None
        self.reference: tuple[tuple, float] | None = None
        self.wrench: tuple[tuple, float, float] | None = None  # (f, t), now, stamp
        self.last: Outputs | None = None
        self._last_mass: np.ndarray | None = None          # last computed M(q)
        self._mass_stats: MassMatrixStats | None = None    # its statistics, computed when asked
        self._per_model = (None, None, None)               # (model, effort limits, zeros(dof))
        self.exceed_counts = None
        self.max_effort_ratio = None
        self.outputs = 0
        self.model_generation = 1 if self.model is not None else 0
        self._mass_counter = 0
        self.limiter = RateLimiter(1.0)
        self._reset_effort_stats()

    @property
    def last_mass_stats(self) -> MassMatrixStats | None:
        """Statistics of the last computed M(q); computed when read (diagnostics), not per message."""
        if self._mass_stats is None and self._last_mass is not None:
            self._mass_stats = mass_matrix_stats(self._last_mass)
        return self._mass_stats

    # -- bookkeeping
    def _reset_effort_stats(self):
        n = self.model.dof if self.model is not None else 0
        self.exceed_counts = np.zeros(n, dtype=int)
        self.max_effort_ratio = np.zeros(n)

    def reject(self, exc: Rejected) -> None:
        self.rejections[exc.reason] = self.rejections.get(exc.reason, 0) + 1
        self.last_rejection[exc.reason] = exc.detail

    @property
    def rejected_total(self) -> int:
        return sum(self.rejections.values())

    def _set_model(self, model: RobotModel) -> None:
        old = self.model
        self.model = model
        self.model_generation += 1
        if old is None or old.joint_names != model.joint_names:
            self.merger = JointStateMerger(model.joint_names)
            self.accel = None
            self.reference = None
            self._reset_effort_stats()

    # -- inputs (each raises Rejected after counting it)
    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except Rejected as exc:
            self.reject(exc)
            raise

    def on_accelerations(self, data, now: float) -> None:
        self.rates["desired_accelerations"].tick()
        if self.model is None:
            return
        a = self._guard(validate_accelerations, data, self.model.dof)
        self.accel = (a, now)

    def on_reference(self, joint_names, points, now: float) -> None:
        self.rates["reference"].tick()
        if self.model is None:
            return
        ref = self._guard(validate_reference, joint_names, points, self.model.joint_names)
        self.reference = (ref, now)

    def on_wrench(self, force, torque, frame_id: str, stamp: float, now: float) -> None:
        self.rates["contact_wrench"].tick()
        f, t = self._guard(validate_wrench, force, torque, frame_id, self.settings.effective_contact_frame)
        if self.wrench is not None and _stamp_ok(stamp) and now - self.wrench[1] <= self.settings.state_timeout \
                and self.wrench[2] > stamp:
            exc = Rejected("contact_wrench.stamp_backwards",
                           f"header.stamp {stamp:.9f} s is older than the last accepted {self.wrench[2]:.9f} s")
            self.reject(exc)
            raise exc
        self.wrench = ((f, t), now, stamp)

    def on_description(self, xml: str) -> RobotModel:
        """A new URDF (topic): rebuild and swap, or raise :class:`Rejected` keeping the old model."""
        self.rates["robot_description"].tick()
        try:
            model = build_model(self.flat, xml)
        except ModelError as exc:
            rej = Rejected("robot_description.invalid", str(exc))
            self.reject(rej)
            raise rej from None
        self.description = xml
        self._set_model(model)
        return model

    def _fresh(self, item, now):
        return item is not None and now - item[1] <= self.settings.state_timeout

    def on_joint_state(self, names, position, velocity, stamp: float, now: float) -> Outputs | None:
        """Merge a JointState; return the outputs to publish, or ``None`` (state incomplete,
        stale or no model yet). Raises :class:`Rejected` for a bad message."""
        self.rates["joint_states"].tick()
        if self.model is None:
            return None
        st = self.settings
        self._guard(self.merger.update, names, position, velocity, stamp, now, st.state_timeout)
        m = self.merger
        if not m.complete or m.is_stale(now, st.state_timeout):
            return None
        model = self.model
        pm = self._per_model
        if pm[0] is not model:
            pm = self._per_model = (model, model.effort_limits, np.zeros(model.dof))  # zeros: never written
        q, qd = m.q, m.qd  # read only below (the dynamics functions do not keep them)
        mode = "measured"
        if self._fresh(self.reference, now):
            qf, qdf, qddf = self.reference[0]
            mode = "reference"
        else:
            qf, qdf = q, qd
            qddf = self.accel[0] if self._fresh(self.accel, now) else pm[2]
        contact, csrc = None, "parameters"
        if self._fresh(self.wrench, now):
            contact, csrc = self.wrench[0], "topic"
        tau = dynamics.inverse_dynamics(model, qf, qdf, qddf, contact=contact)
        grav = dynamics.gravity_torques(model, q)
        mass = None
        self._mass_counter += 1
        if self._mass_counter >= st.mass_matrix_decimation or self._last_mass is None:
            self._mass_counter = 0
            mass = dynamics.mass_matrix(model, q)
        # a finite sum => all finite; else the exact check (the sum may overflow)
        total = tau.sum() + grav.sum() + (0.0 if mass is None else mass.sum())
        if not math.isfinite(total) and not (np.isfinite(tau).all() and np.isfinite(grav).all()
                                             and (mass is None or np.isfinite(mass).all())):
            self.reject(Rejected("output.non_finite", "computed torques not finite (not published)"))
            return None
        if mass is not None:
            self._last_mass, self._mass_stats = mass, None
        ratio = np.abs(tau) / pm[1]
        self.exceed_counts += ratio > 1.0
        np.maximum(self.max_effort_ratio, ratio, out=self.max_effort_ratio)
        out = Outputs(tau, grav, mass if st.publish_mass_matrix else None, mode, csrc)
        self.last = out
        self.outputs += 1
        self.rates["outputs"].tick()
        return out

    # -- parameters
    def propose(self, changes: Mapping[str, Any], *, structure_writable: bool = False) -> Proposal:
        """Validate a set of parameter changes; the new model is built before anything changes.

        Raises :class:`ModelError` naming the parameter. ``structure_writable``: allow
        ``robot.*`` (an unconfigured lifecycle node).
        """
        for name, value in changes.items():
            section = name.split(".", 1)[0]
            if value is None:
                raise ModelError(name, "parameters cannot be undeclared")
            if name in ROS_PARAMETERS:
                continue
            if section == "robot":
                if not structure_writable:
                    raise ModelError(name, "read-only at runtime: the robot structure is fixed while the node "
                                           "runs (restart it with another params file); friction.*, payload.*, "
                                           "contact.* are writable")
            elif section in WRITABLE_SECTIONS:
                if "." not in name:
                    raise ModelError(name, "expected a key like friction.viscous")
            elif name in READONLY_SETTINGS:
                raise ModelError(name, "read-only at runtime (fixed when the node starts)")
            elif name not in WRITABLE_SETTINGS:
                raise ModelError(name, "unknown parameter (not a node setting nor in robot/friction/payload/contact)")
        flat = dict(self.flat)
        flat.update({k: (list(v) if isinstance(v, (list, tuple)) or hasattr(v, "typecode") else v)
                     for k, v in changes.items()})
        settings = settings_from_parameters(flat)
        description = self.description
        if "robot_description" in changes and settings.source == "urdf":
            description = changes["robot_description"] or description
        model_changed = any(k.split(".", 1)[0] in MODEL_SECTIONS or k == "robot_description" for k in changes)
        model = self.model
        if model_changed:
            try:
                model = build_model(flat, description)
            except ModelError as exc:
                if not (settings.source == "urdf" and exc.key == "robot_description" and not description):
                    raise
                model = None
        return Proposal(flat, settings, model, description)

    def apply(self, p: Proposal) -> None:
        self.flat = p.flat
        self.settings = p.settings
        self.description = p.description
        if p.model is not None and p.model is not self.model:
            self._set_model(p.model)

    # -- diagnostics
    def diagnostics(self, now: float) -> list[tuple[str, int, str, dict]]:
        """``[(name, level, message, {key: value-string})]`` for a DiagnosticArray."""
        st = self.settings
        out = []
        rates = {k: r.sample(now) for k, r in self.rates.items()}
        model = self.model
        if model is None:
            out.append(("model", ERROR, "no model yet: waiting for robot_description",
                        {"source": st.source, "rejected.robot_description.invalid":
                         str(self.rejections.get("robot_description.invalid", 0))}))
            return out
        # input health
        values = {f"{k}.rate_hz": f"{rates[k]:.1f}" for k in self.INPUTS}
        values.update({f"{k}.received": str(self.rates[k].total) for k in self.INPUTS})
        values["outputs.rate_hz"] = f"{rates['outputs']:.1f}"
        values["outputs.total"] = str(self.outputs)
        values["state_timeout_s"] = repr(st.state_timeout)
        m = self.merger
        missing = m.missing()
        stale = [j for j in m.stale(now, st.state_timeout) if j not in missing]
        values["joint_states.missing"] = ",".join(missing)
        values["joint_states.stale"] = ",".join(stale)
        values["joint_states.without_velocity"] = str(m.without_velocity)
        values["desired_accelerations.active"] = str(self._fresh(self.accel, now))
        values["reference.active"] = str(self._fresh(self.reference, now))
        values["contact_wrench.active"] = str(self._fresh(self.wrench, now))
        values["rejected.total"] = str(self.rejected_total)
        for k in sorted(self.rejections):
            values[f"rejected.{k}"] = str(self.rejections[k])
            values[f"last_rejection.{k}"] = self.last_rejection[k]
        if stale:
            level, msg = ERROR, f"stale joint_states (> {st.state_timeout} s) for {stale}: not publishing torques"
        elif missing and m.seen.any():
            level, msg = WARN, f"waiting for joints {missing}"
        elif missing:
            level, msg = WARN, "waiting for joint_states"
        elif self.rejections:
            level, msg = OK, f"ok ({self.rejected_total} messages rejected so far)"
        else:
            level, msg = OK, "ok"
        out.append(("input", level, msg, values))
        # mass matrix
        s = self.last_mass_stats
        if s is None:
            out.append(("mass_matrix", WARN, "not computed yet", {}))
        else:
            out.append(("mass_matrix", OK if s.positive_definite else ERROR,
                        "positive definite" if s.positive_definite else "NOT positive definite",
                        {"condition_number": f"{s.condition_number:.6g}", "min_eigenvalue": f"{s.min_eigenvalue:.6g}",
                         "max_eigenvalue": f"{s.max_eigenvalue:.6g}", "positive_definite": str(s.positive_definite)}))
        # model
        summ = model.summary()
        mv = {"name": summ["name"], "source": st.source, "dof": str(model.dof),
              "joints": ",".join(model.joint_names), "total_mass_kg": f"{model.total_mass:.6g}",
              "payload_mass_kg": f"{model.payload.mass:.6g}", "generation": str(self.model_generation),
              "jit": dynamics.jit_status(), "warnings": str(len(model.warnings))}
        for i, w in enumerate(model.warnings):
            mv[f"warning.{i}"] = w
        for i, nt in enumerate(model.notes):
            mv[f"note.{i}"] = nt
        out.append(("model", WARN if model.warnings else OK,
                    f"{summ['name']}: {model.dof} joints, {model.total_mass:.3f} kg", mv))
        # effort limits
        limits = model.effort_limits
        known = np.isfinite(limits)
        if known.any():
            ev = {}
            for i, j in enumerate(model.joint_names):
                if known[i]:
                    ev[f"{j}.limit"] = f"{limits[i]:.6g}"
                    ev[f"{j}.max_ratio"] = f"{self.max_effort_ratio[i]:.4g}"
                    ev[f"{j}.exceeded"] = str(int(self.exceed_counts[i]))
            cur = self.last.tau if self.last is not None else None
            now_over = [j for i, j in enumerate(model.joint_names)
                        if cur is not None and known[i] and abs(cur[i]) > limits[i]]
            level = WARN if now_over else OK
            msg = f"feed-forward above the effort limit for {now_over}" if now_over else "within limits"
            out.append(("effort_limits", level, msg, ev))
        else:
            out.append(("effort_limits", OK, "no effort limits known", {}))
        return out
