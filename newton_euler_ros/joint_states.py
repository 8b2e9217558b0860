"""
Joint-state merging rules, without ROS: what the node and identification accept of a JointState.

* :class:`JointStateMerger` -- JointState (by *name*) -> q, qd in model order; partial and
  reordered messages are merged; the state is complete once every model joint was seen.
* :class:`Rejected` -- a message rejected as a whole, with a key of
  :data:`JOINT_STATE_REASONS` (the node's table, ``node.inputs.REJECTION_REASONS``, adds the
  reasons of its other inputs) and a detail naming the field.
* :func:`name_rows`, :func:`model_entries` -- the name and value checks the merger is built
  of, shared with the node's reference validation and identification's bag reader.

This module is below both the node (:mod:`newton_euler_ros.node`) and identification
(:mod:`newton_euler_ros.identification`): a recorded bag is merged exactly as the running node
merges its topic. Times: ``now`` arguments are monotonic seconds (freshness); ``stamp``
arguments are message header stamps in seconds (``0`` = not stamped; only used to reject
stamps going backwards).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .bounded_text import clip
from .bounded_text import clip_items

__all__ = [
    'Rejected',
    'JOINT_STATE_REASONS',
    'JointStateMerger',
    'stamp_ok',
    'model_entries',
    'name_rows',
    'repeated_names',
    'PLAN_CACHE_BYTES',
    'LISTED_NAMES',
    'SEARCHED_JOINTS',
]

#: every rejection of a ``joint_states`` message, ``<input>.<reason>`` -> what it means
#: (``doc/failure_behaviour.md``)
JOINT_STATE_REASONS = {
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
}


class Rejected(Exception):
    """
    An input message is rejected as a whole.

    ``reason``: a key of :data:`JOINT_STATE_REASONS` or of the node's ``REJECTION_REASONS``.
    """

    def __init__(self, reason: str, detail: str):
        self.reason = reason
        self.detail = clip(detail)  # names and values in it come from the sender
        super().__init__(f'{reason}: {detail}')


def stamp_ok(stamp: float) -> bool:
    return stamp > 0.0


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


def model_entries(values, field: str, key: tuple, src, n: int) -> np.ndarray:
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


def repeated_names(names: Sequence[str], row_of: dict, wanted) -> list:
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


def name_rows(names: Sequence[str], wanted, field: str, reason: str) -> dict:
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
        repeated = repeated_names(names, row_of, wanted) if len(row_of) != n else []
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
        pos = model_entries(position, 'position', key, src, n)
        vel = model_entries(velocity, 'velocity', key, src, n) if len(velocity) else 0.0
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
        row_of = name_rows(key, self.index, 'name', 'joint_states.duplicate_name')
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
