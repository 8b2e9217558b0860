"""
Statistics and ``/diagnostics`` of the node, without ROS.

:func:`diagnostics` turns the state of an :class:`~newton_euler_ros.node.logic.
InverseDynamicsLogic` into ``[(name, level, message, {key: value})]`` statuses; the rclpy
adapter only wraps them in a DiagnosticArray.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .report import clip
from .report import clip_items
from .report import ITEM_CHARS
from .. import _backend
from .. import dynamics

__all__ = [
    'OK',
    'WARN',
    'ERROR',
    'MassMatrixStats',
    'mass_matrix_stats',
    'RateLimiter',
    'RateCounter',
    'diagnostics',
]

OK, WARN, ERROR = 0, 1, 2
#: model warnings / notes reported at most (their number is in ``warnings``)
MODEL_TEXTS = 20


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


class RateCounter:
    """Messages received in total and per sampling window (the rate since the last sample)."""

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


def diagnostics(logic, now: float) -> list[tuple[str, int, str, dict]]:
    """``[(name, level, message, {key: value-string})]`` for a DiagnosticArray."""
    rates = {k: r.sample(now) for k, r in logic.rates.items()}
    if logic.model is None:
        last = logic.last_rejection.get('robot_description.invalid')
        message = 'no model yet: waiting for robot_description'
        values = {
            'source': logic.settings.source,
            'rejected.robot_description.invalid': str(
                logic.rejections.get('robot_description.invalid', 0)
            ),
        }
        if last is not None:
            message = f'no model: the last robot_description was rejected: {last[:200]}'
            values['last_rejection.robot_description.invalid'] = last
        return [('model', ERROR, message, values)]
    return [
        input_status(logic, now, rates),
        mass_matrix_status(logic.last_mass_stats),
        model_status(logic),
        effort_limit_status(logic),
        logic.imu.status(now),
        logic.ft.status(now),
        logic.effort.status(),
    ]


def input_status(logic, now: float, rates: dict) -> tuple:
    """Health of every input: rates, missing and stale joints, rejections."""
    st = logic.settings
    values = {f'{k}.rate_hz': f'{rates[k]:.1f}' for k in logic.INPUTS}
    values.update({f'{k}.received': str(logic.rates[k].total) for k in logic.INPUTS})
    values['outputs.rate_hz'] = f"{rates['outputs']:.1f}"
    values['outputs.total'] = str(logic.outputs)
    values['state_timeout_s'] = repr(st.state_timeout)
    m = logic.merger
    missing = m.missing()
    stale = [j for j in m.stale(now, st.state_timeout) if j not in missing]
    values['joint_states.missing'] = clip(','.join(missing))
    values['joint_states.stale'] = clip(','.join(stale))
    values['joint_states.without_velocity'] = str(m.without_velocity)
    values['desired_accelerations.active'] = str(logic.fresh(logic.accel, now))
    values['reference.active'] = str(logic.fresh(logic.reference, now))
    values['contact_wrench.active'] = str(logic.fresh(logic.wrench, now))
    values['base_imu.active'] = str(logic.imu.enabled and logic.imu.fresh(now))
    values['rejected.total'] = str(logic.rejected_total)
    for k in sorted(logic.rejections):
        values[f'rejected.{k}'] = str(logic.rejections[k])
        values[f'last_rejection.{k}'] = logic.last_rejection[k]
    if stale:
        level, msg = ERROR, (
            f'stale joint_states (> {st.state_timeout} s) for {clip_items(stale, len(stale))}: '
            'not publishing torques'
        )
    elif missing and m.seen.any():
        level, msg = WARN, f'waiting for joints {clip_items(missing, len(missing))}'
    elif missing:
        level, msg = WARN, 'waiting for joint_states'
    elif logic.rejections:
        level, msg = OK, f'ok ({logic.rejected_total} messages rejected so far)'
    else:
        level, msg = OK, 'ok'
    return 'input', level, msg, values


def mass_matrix_status(s: MassMatrixStats | None) -> tuple:
    """Conditioning of the last M(q)."""
    if s is None:
        return 'mass_matrix', WARN, 'not computed yet', {}
    values = {
        'condition_number': f'{s.condition_number:.6g}',
        'min_eigenvalue': f'{s.min_eigenvalue:.6g}',
        'max_eigenvalue': f'{s.max_eigenvalue:.6g}',
        'positive_definite': str(s.positive_definite),
    }
    if s.positive_definite:
        return 'mass_matrix', OK, 'positive definite', values
    return 'mass_matrix', ERROR, 'NOT positive definite', values


def model_status(logic) -> tuple:
    """Report the running model: name, joints, masses, generation, warnings and notes."""
    model = logic.model
    values = {
        'name': clip(model.name, ITEM_CHARS),
        'source': logic.settings.source,
        'dof': str(model.dof),
        'joints': clip(','.join(model.joint_names)),
        'total_mass_kg': f'{model.total_mass:.6g}',
        'payload_mass_kg': f'{model.payload.mass:.6g}',
        'tips': clip(','.join(model.tips)),
        'generation': str(logic.model_generation),
        'jit': dynamics.jit_status(),
        'dynamics_backend': _backend.backend_state(),  # plain, compiling or compiled
        'warnings': str(len(model.warnings)),
    }
    if len(model.tips) > 1:  # a tree: each tip's payload (the first's is payload_mass_kg)
        for tip, frame in zip(model.tips, model.tip_frames()):
            values[f'{clip(tip, ITEM_CHARS)}.payload_mass_kg'] = f'{frame[3].mass:.6g}'
    for i, w in enumerate(model.warnings[:MODEL_TEXTS]):
        values[f'warning.{i}'] = clip(w)
    for i, nt in enumerate(model.notes[:MODEL_TEXTS]):
        values[f'note.{i}'] = clip(nt)
    return (
        'model',
        WARN if model.warnings else OK,
        f'{values["name"]}: {model.dof} joints, {model.total_mass:.3f} kg',
        values,
    )


def effort_limit_status(logic) -> tuple:
    """Per joint with a known limit: the limit, the largest |tau_ff|/limit, exceedances."""
    model = logic.model
    limits = model.effort_limits
    known = np.isfinite(limits)
    if not known.any():
        return 'effort_limits', OK, 'no effort limits known', {}
    values = {}
    for i, j in enumerate(model.joint_names):
        j = clip(j, ITEM_CHARS)
        if known[i]:
            values[f'{j}.limit'] = f'{limits[i]:.6g}'
            values[f'{j}.max_ratio'] = f'{logic.max_effort_ratio[i]:.4g}'
            values[f'{j}.exceeded'] = str(int(logic.exceed_counts[i]))
    cur = logic.last.tau if logic.last is not None else None
    over = [
        j
        for i, j in enumerate(model.joint_names)
        if cur is not None and known[i] and abs(cur[i]) > limits[i]
    ]
    if over:
        text = clip_items(over, len(over))
        return 'effort_limits', WARN, f'feed-forward above the effort limit for {text}', values
    return 'effort_limits', OK, 'within limits', values
