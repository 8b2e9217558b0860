"""
Input messages of the node, without ROS: validation with a reason, and the joint-state merger.

* :class:`JointStateMerger` -- JointState (by *name*) -> q, qd in model order; partial and
  reordered messages are merged; the state is complete once every model joint was seen.
* ``validate_*`` -- one function per input topic; each raises :class:`Rejected` with a key of
  :data:`REJECTION_REASONS` (``<input>.<reason>``) and a detail naming the field.

Times: ``now`` arguments are monotonic seconds (freshness); ``stamp`` arguments are message
header stamps in seconds (``0`` = not stamped; only used to reject stamps going backwards).
"""

from __future__ import annotations

from itertools import islice
import math
from typing import Any, Sequence

import numpy as np

from .report import clip
from .report import clip_items
from .report import MAX_ITEMS

__all__ = [
    'Rejected',
    'REJECTION_REASONS',
    'JointStateMerger',
    'validate_accelerations',
    'validate_reference',
    'validate_wrench',
    'stamp_ok',
    'check_stamp_future',
]

#: every rejection the node counts, ``<input>.<reason>`` -> what it means
#: (README "Failure behaviour")
REJECTION_REASONS = {
    'joint_states.empty': 'no names in the message',
    'joint_states.length_mismatch': (
        'position (or non-empty velocity) length differs from name length'
    ),
    'joint_states.duplicate_name': 'a model joint named twice',
    'joint_states.no_model_joints': "none of the model's joints in the message",
    'joint_states.non_finite': 'NaN/Inf in position or velocity of a model joint',
    'joint_states.stamp_backwards': 'header stamp older than the last accepted one for a joint',
    'joint_states.stamp_future': 'header stamp ahead of the node clock by more than '
    'stamp_future_tolerance',
    'desired_accelerations.wrong_length': "length differs from the model's dof",
    'desired_accelerations.non_finite': 'NaN/Inf value',
    'reference.no_points': 'JointTrajectory without points',
    'reference.duplicate_name': 'a joint name appears twice',
    'reference.unknown_name': 'a joint the model does not have',
    'reference.missing_joints': 'not every model joint named',
    'reference.length_mismatch': (
        'positions/velocities/accelerations of points[0] do not match joint_names'
    ),
    'reference.non_finite': 'NaN/Inf in points[0]',
    'reference.malformed': 'bytes that are not a serialized JointTrajectory',
    'contact_wrench.non_finite': 'NaN/Inf in force or torque',
    'contact_wrench.wrong_frame': 'header.frame_id is neither empty nor the contact frame',
    'contact_wrench.stamp_backwards': 'header stamp older than the last accepted wrench',
    'contact_wrench.stamp_future': 'header stamp ahead of the node clock by more than '
    'stamp_future_tolerance',
    'robot_description.invalid': (
        'URDF could not be turned into a model (the old model keeps running)'
    ),
    'output.non_finite': 'a computed output was not finite (nothing published)',
    'output.implausible': 'a computed torque above output_limit (nothing published)',
}


class Rejected(Exception):
    """An input message is rejected as a whole. ``reason``: key of :data:`REJECTION_REASONS`."""

    def __init__(self, reason: str, detail: str):
        self.reason = reason
        self.detail = clip(detail)  # names and values in it come from the sender
        super().__init__(f'{reason}: {detail}')


def stamp_ok(stamp: float) -> bool:
    return stamp > 0.0


def check_stamp_future(topic: str, stamp: float, clock: float | None, tolerance: float) -> None:
    """
    Reject a stamp too far ahead of the node clock.

    :class:`Rejected` (``<topic>.stamp_future``) if ``stamp`` is more than ``tolerance``
    seconds ahead of ``clock`` (the node's ROS clock [s]; ``None``: not checked). Such a stamp
    would otherwise become the newest one, and every real message after it "goes backwards".
    """
    if clock is not None and stamp_ok(stamp) and stamp - clock > tolerance:
        raise Rejected(
            f'{topic}.stamp_future',
            f'header.stamp {stamp:.9f} s is {stamp - clock:.3f} s ahead of the node clock '
            f'(tolerance {tolerance:g} s)',
        )


def _sum_finite(values) -> bool:
    """
    Return True only if every value is finite (a finite sum has no NaN/Inf terms).

    False means "do the exact check" (the sum of finite values may overflow; values numpy
    converts).
    """
    try:
        return math.isfinite(sum(values))
    except (TypeError, ValueError, OverflowError):
        return False


def _model_entries(values, field: str, key: tuple, src, n: int) -> np.ndarray:
    """
    Return the message's ``field`` values of the model joints it carries.

    ``src`` selects them (``None``: all, in order); :class:`Rejected` naming the joint if one
    of those is not finite.
    """
    # a copy: the merger keeps it as its q or qd when the message holds every model joint
    arr = np.array(values, dtype=float) if src is None else np.asarray(values, dtype=float)[src]
    # sum() finite => every value finite; else the exact check (NaN among unknown joints is fine)
    if not _sum_finite(values) and not np.isfinite(arr).all():
        bad = key[int(_msg_rows(src, n)[np.argmax(~np.isfinite(arr))])]
        raise Rejected('joint_states.non_finite', f'{field} of {clip_items([bad])} is not finite')
    return arr


def _effort_entries(values, src) -> np.ndarray | None:
    """Return the message's effort of the model joints it carries (``None``: not numbers)."""
    try:  # a copy when it is all of them: the merger keeps it
        arr = np.array(values, dtype=float) if src is None else np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 1:
        return None
    return arr if src is None else arr[src]


def _msg_rows(src, n: int) -> np.ndarray:
    """Message rows of the selected values (``src`` ``None``: all ``n`` rows in order)."""
    return np.arange(n) if src is None else src


#: bytes the merger's plan cache may hold (keys included): the name lists of real sources are
#: a few hundred bytes, so this keeps thousands of them; 64 name lists of 10^5 names (about
#: 6 MB each) kept before grew the node by 250 MB
PLAN_CACHE_BYTES = 1 << 20


#: name lists longer than this are searched as one joined string (:func:`_long_list_rows`)
#: instead of a dict of every name: for 10^5 names a dict (or a set) costs 6-20 ms here,
#: nearly all of it hashing 10^5 fresh strings; the node's whole callback with the joined
#: search 4-6 ms (measured, ``benchmarks/attacks.py``)
LISTED_NAMES = 4096
#: models of more joints than this use the dict for long lists too: the joined search scans
#: the list once per model joint (about 0.25 ms per joint for 10^5 names)
SEARCHED_JOINTS = 16


def _repeated(names: Sequence[str], row_of: dict, wanted) -> list:
    """Return the ``wanted`` names that ``names`` repeats (``row_of``: name -> last row)."""
    first = dict(zip(reversed(names), range(len(names) - 1, -1, -1)))
    return [nm for nm in wanted if nm in row_of and first[nm] != row_of[nm]]


def _long_list_rows(names: Sequence[str], wanted) -> tuple[dict, list] | None:
    """
    Return ``(rows of the wanted names, the repeated ones)`` of a long list, or None.

    The list joined with NUL between (and around) the names: a wanted name's row is the
    number of NULs before it, and a second match means it repeats. No hashing of the
    names. None when the join cannot be trusted (a name that is not a str, or contains a NUL).
    """
    try:
        text = '\0' + '\0'.join(names) + '\0'
    except TypeError:
        return None
    if text.count('\0') != len(names) + 1:
        return None
    rows, repeated = {}, []
    for nm in wanted:
        needle = f'\0{nm}\0'
        at = text.find(needle)
        if at < 0:
            continue
        if text.find(needle, at + 1) >= 0:
            repeated.append(nm)
        rows[nm] = text.count('\0', 0, at)
    return rows, repeated


def _name_rows(names: Sequence[str], wanted, field: str, reason: str) -> dict:
    """
    Map each of ``wanted`` that ``names`` holds to its row.

    :class:`Rejected` (``reason``, naming ``field``) if one of the ``wanted`` names repeats;
    other names are not looked at (a source's other joints are ignored, repeated or not).
    O(len(names)) at C speed: a dict of every name for short lists, a search in the joined
    list for long ones (over :data:`LISTED_NAMES`, for up to :data:`SEARCHED_JOINTS`).
    """
    n = len(names)
    searched = n > LISTED_NAMES and len(wanted) <= SEARCHED_JOINTS
    found = _long_list_rows(names, wanted) if searched else None
    if found is not None:
        rows, repeated = found
    else:
        row_of = dict(zip(names, range(n)))
        repeated = _repeated(names, row_of, wanted) if len(row_of) != n else []
        rows = {nm: row_of[nm] for nm in wanted if nm in row_of}
    if repeated:
        raise Rejected(reason, f'{field}: {clip_items(repeated)} given twice (of {n} names)')
    return rows


#: bytes a cached plan keeps alive per name besides its characters (:func:`_plan_bytes`)
_PLAN_BYTES_PER_NAME = 90
#: the longest name list whose plan can be cached (:func:`_plan_bytes` within the budget)
_CACHED_NAMES = PLAN_CACHE_BYTES // _PLAN_BYTES_PER_NAME


def _plan_bytes(key: tuple) -> int:
    """
    Estimate the bytes a cached plan keeps alive.

    Estimated bytes a cached plan for ``key`` keeps alive: per name its characters plus the
    str object, the tuple slot and two int64 index entries (about 90 bytes).
    """
    return sum(map(len, key)) + _PLAN_BYTES_PER_NAME * len(key) + 512


class JointStateMerger:
    """
    Merges JointState messages into q, qd in the model's joint order, by name.

    * names not in the model are ignored, repeated or not (other sources share
      ``joint_states``), but a message with none of the model's joints is rejected
      (``no_model_joints``) and so is one naming a model joint twice;
    * an empty ``velocity`` array means qd = 0 for the joints of that message (position-only
      publishers); a non-empty one must match ``name`` in length;
    * ``effort`` is merged the same way when it matches ``name`` in length (else it is
      ignored, never a rejection; ``NaN`` there is the effort pipeline's to report):
      :meth:`take_effort` gives the merged vector once every model joint has a new effort;
    * the message is validated completely before anything is merged (never half-applied).
    """

    def __init__(self, joint_names: Sequence[str]):
        self.names = tuple(joint_names)
        self.index = {n: i for i, n in enumerate(self.names)}
        n = len(self.names)
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.seen = np.zeros(n, dtype=bool)
        self.received = np.full(n, -np.inf)  # monotonic receive time per joint
        self.stamp = np.zeros(n)  # last accepted header stamp per joint
        self.without_velocity = 0  # accepted messages that had no velocity array
        # per-message fast path (same results): the name checks and index mapping are cached
        # per name tuple; upper bound of every stamp in self.stamp; min(self.received)
        self._plans: dict[tuple, tuple] = {}
        self._plans_bytes = 0  # estimated size of the cached keys and plans
        self._max_stamp = 0.0
        self._oldest = -math.inf
        self._complete = n == 0
        # measured effort per joint, and which joints got one since the last take_effort()
        self.effort = np.full(n, np.nan)
        self._effort_new = np.zeros(n, dtype=bool)
        self._effort_received = np.full(n, -np.inf)
        self._effort_ready = False
        self._effort_oldest = -math.inf
        self._effort_whole = False  # the last merge held every joint (the arrays are stale)

    def update(
        self,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        stamp: float,
        now: float,
        state_timeout: float = math.inf,
        effort: Sequence[float] = (),
    ) -> None:
        key = tuple(names)
        n = len(key)
        # a list too long for the cache is not looked up there (hashing the tuple: ~2 ms for
        # 10^5 names, measured)
        plan = self._plans.get(key) if n <= _CACHED_NAMES else None
        if plan is None and not n:
            raise Rejected('joint_states.empty', 'name: empty')
        if len(position) != n:
            raise Rejected(
                'joint_states.length_mismatch', f'position: {len(position)} values for {n} names'
            )
        if len(velocity) not in (0, n):
            raise Rejected(
                'joint_states.length_mismatch', f'velocity: {len(velocity)} values for {n} names'
            )
        if plan is None:
            plan = self._plan(key)
        idx, src, sel, covers_all = plan
        pos = _model_entries(position, 'position', key, src, n)
        vel = _model_entries(velocity, 'velocity', key, src, n) if len(velocity) else 0.0
        eff = _effort_entries(effort, src) if len(effort) == n else None
        stamped = stamp_ok(stamp)
        if stamped and stamp < self._max_stamp:  # else no joint has a newer stamp
            # a joint that went stale forgets its last stamp (a restarted source recovers)
            fresh = (now - self.received[idx]) <= state_timeout
            back = fresh & (self.stamp[idx] > stamp)
            if back.any():
                j = self.names[int(idx[np.argmax(back)])]
                raise Rejected(
                    'joint_states.stamp_backwards',
                    f'header.stamp {stamp:.9f} s is older than '
                    f'{self.stamp[idx][back].max():.9f} s accepted for {j!r}',
                )
        if type(sel) is slice and type(vel) is np.ndarray:  # every joint, in order
            self.q, self.qd = pos, vel  # fresh copies: one numpy call each fewer (cold ~2 us)
        else:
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
        if eff is not None:
            self._merge_effort(eff, sel, covers_all, now)

    def _merge_effort(self, eff: np.ndarray, sel, covers_all: bool, now: float) -> None:
        if covers_all:
            # the common case, one message with every joint: the per-joint times and flags
            # would all be ``now`` and True; they are filled only when a message with some of
            # the joints follows (each numpy call whose code is not in the cache costs the
            # node ~1.5 us)
            if type(sel) is slice:
                self.effort = eff  # a fresh array (_effort_entries)
            else:
                self.effort[sel] = eff
            self._effort_whole = True
            self._effort_ready, self._effort_oldest = True, now
            return
        if self._effort_whole:
            self._effort_received.fill(self._effort_oldest)
            self._effort_new.fill(self._effort_ready)
            self._effort_whole = False
        self.effort[sel] = eff
        self._effort_received[sel] = now
        self._effort_new[sel] = True
        self._effort_ready = bool(self._effort_new.all())
        self._effort_oldest = float(self._effort_received.min())

    def take_effort(self, now: float, timeout: float) -> np.ndarray | None:
        """
        Return the merged effort (model order) once every model joint has a new one.

        New: merged since the last call; ``None`` before that, or when one of them is older
        than ``timeout`` [s] (then every joint needs a new one again). The array is the
        merger's own (read it before the next :meth:`update`).
        """
        if not self._effort_ready:
            return None
        self._effort_ready = False
        if not self._effort_whole:
            self._effort_new.fill(False)
        if now - self._effort_oldest > timeout:
            return None
        return self.effort

    def _plan(self, key: tuple) -> tuple:
        """
        Run the checks that depend on the names only; return the mapping.

        Cached per name tuple: ``(model indices, message rows or None when they are 0..n-1,
        target index, all joints?)``.
        """
        # O(n) at C speed; every check below is O(dof)
        row_of = _name_rows(key, self.index, 'name', 'joint_states.duplicate_name')
        rows = sorted((row_of[nm], i) for i, nm in enumerate(self.names) if nm in row_of)
        rows = [(i, k) for k, i in rows]  # (model index, message row), in message order
        if not rows:
            raise Rejected(
                'joint_states.no_model_joints',
                f'name: none of the model joints {clip_items(self.names, len(self.names))} '
                f'in {clip_items(key, len(key))}',
            )
        idx = np.fromiter((i for i, _ in rows), dtype=int, count=len(rows))
        src = np.fromiter((k for _, k in rows), dtype=int, count=len(rows))
        if len(rows) == len(key):
            src = None  # every name is a model joint: rows are 0..n-1
        in_order = len(rows) == len(self.names) and src is None and key == self.names
        sel = slice(None) if in_order else idx
        plan = (idx, src, sel, len(rows) == len(self.names))
        self._cache_plan(key, plan)
        return plan

    def _cache_plan(self, key: tuple, plan: tuple) -> None:
        """
        Cache ``plan`` within the byte budget.

        Keep ``plan`` unless the cache would exceed :data:`PLAN_CACHE_BYTES` (then it starts
        over); a name list larger than the whole budget is planned per message (O(n) anyway).
        """
        cost = _plan_bytes(key)
        if cost > PLAN_CACHE_BYTES:
            return
        if self._plans_bytes + cost > PLAN_CACHE_BYTES:  # many name lists (fuzzing, attacks)
            self._plans.clear()
            self._plans_bytes = 0
        self._plans[key] = plan
        self._plans_bytes += cost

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
        raise Rejected(
            'desired_accelerations.wrong_length',
            f'data: {a.size} values, the model has {n} joints (model order)',
        )
    if not np.isfinite(a).all():
        raise Rejected(
            'desired_accelerations.non_finite',
            f'data[{int(np.argmax(~np.isfinite(a)))}] is not finite',
        )
    return a


def _too_many_names(head: Sequence[str], total: int, model_names: Sequence[str]) -> Rejected:
    """
    Return why a list of ``total`` > dof joint names cannot be a reference.

    ``head``: its first dof + 1 names. Among them is a name the model does not have or, if
    every one is a model joint, a repeat (dof + 1 names of dof joints): O(dof) whatever
    ``total`` is.
    """
    known = set(model_names)
    of = f'({total} names for {len(model_names)} joints)'
    unknown = [nm for nm in head if nm not in known]
    if unknown:
        return Rejected(
            'reference.unknown_name',
            f'joint_names: {clip_items(unknown)} not in the model {of}',
        )
    repeated = _repeated(head, dict(zip(head, range(len(head)))), model_names)
    detail = f'joint_names: {clip_items(repeated)} given twice {of}'
    return Rejected('reference.duplicate_name', detail)


def validate_reference(
    joint_names: Sequence[str],
    points: Sequence[Any] | None,
    model_names: Sequence[str],
    total: int | None = None,
):
    """
    ``(q_d, qd_d, qdd_d)`` in model order from a JointTrajectory's ``points[0]``.

    ``points`` items need ``positions``, ``velocities``, ``accelerations`` (empty velocity or
    acceleration arrays mean zero). ``total``: the length of the message's name list when
    ``joint_names`` is only its head (:func:`~.reference_cdr.reference_of`; ``points`` is
    then None): more names than the model has joints is rejected from the head alone.
    """
    total = len(joint_names) if total is None else total
    if total > len(model_names):
        raise _too_many_names(joint_names[: len(model_names) + 1], total, model_names)
    names = list(joint_names)
    if not points:
        raise Rejected('reference.no_points', 'points: empty')
    wanted = dict.fromkeys(model_names)
    position = _name_rows(names, wanted, 'joint_names', 'reference.duplicate_name')
    missing = [nm for nm in model_names if nm not in position]
    unknown = len(names) - (len(model_names) - len(missing))
    if unknown:
        index = set(model_names)
        first = islice((nm for nm in names if nm not in index), MAX_ITEMS)
        raise Rejected(
            'reference.unknown_name',
            f'joint_names: {clip_items(first, unknown)} not in the model',
        )
    if missing:
        raise Rejected(
            'reference.missing_joints', f'joint_names: {clip_items(missing, len(missing))} missing'
        )
    p = points[0]
    order = [position[nm] for nm in model_names]
    out = []
    for fld, required in (('positions', True), ('velocities', False), ('accelerations', False)):
        v = np.asarray(getattr(p, fld), dtype=float).reshape(-1)
        if v.size == 0 and not required:
            out.append(np.zeros(len(model_names)))
            continue
        if v.size != len(names):
            raise Rejected(
                'reference.length_mismatch',
                f'points[0].{fld}: {v.size} values for {len(names)} joint_names',
            )
        if not np.isfinite(v).all():
            raise Rejected(
                'reference.non_finite',
                f'points[0].{fld}[{int(np.argmax(~np.isfinite(v)))}] is not finite',
            )
        out.append(v[order])
    return tuple(out)


def validate_wrench(
    force: Sequence[float], torque: Sequence[float], frame_id: str, contact_frame: str
):
    f = np.asarray(force, dtype=float).reshape(3)
    t = np.asarray(torque, dtype=float).reshape(3)
    if not (np.isfinite(f).all() and np.isfinite(t).all()):
        raise Rejected('contact_wrench.non_finite', 'wrench.force/torque: non-finite value')
    if frame_id not in ('', contact_frame):
        raise Rejected(
            'contact_wrench.wrong_frame',
            f'header.frame_id {clip_items([frame_id])}: expected {clip_items([contact_frame])} '
            '(the tool frame) or empty',
        )
    return f, t
