"""
Input messages of the node, without ROS: validation with a reason.

* :class:`JointStateMerger` -- JointState (by *name*) -> q, qd in model order; it lives in
  :mod:`newton_euler_ros.joint_states` (below the node: identification merges bags with it)
  and is importable from here, like :class:`Rejected` and :func:`stamp_ok`.
* ``validate_*`` -- one function per input topic; each raises :class:`Rejected` with a key of
  :data:`REJECTION_REASONS` (``<input>.<reason>``) and a detail naming the field.

Times: ``now`` arguments are monotonic seconds (freshness); ``stamp`` arguments are message
header stamps in seconds (``0`` = not stamped; only used to reject stamps going backwards).
"""

from __future__ import annotations

from itertools import islice
from typing import Any, Sequence

import numpy as np

from .report import clip_items
from .report import MAX_ITEMS
# the joint-state rules live below the node (identification shares them); their names stay
# importable from here
from ..joint_states import JOINT_STATE_REASONS
from ..joint_states import JointStateMerger
from ..joint_states import LISTED_NAMES
from ..joint_states import name_rows
from ..joint_states import PLAN_CACHE_BYTES
from ..joint_states import Rejected
from ..joint_states import repeated_names
from ..joint_states import SEARCHED_JOINTS
from ..joint_states import stamp_ok

__all__ = [
    'Rejected',
    'REJECTION_REASONS',
    'JointStateMerger',
    'validate_accelerations',
    'validate_reference',
    'validate_wrench',
    'stamp_ok',
    'check_stamp_future',
    'PLAN_CACHE_BYTES',
    'LISTED_NAMES',
    'SEARCHED_JOINTS',
]

#: every rejection the node counts, ``<input>.<reason>`` -> what it means
#: (README "Failure behaviour"): the joint-state rules' reasons first, then the other inputs'
REJECTION_REASONS = {
    **JOINT_STATE_REASONS,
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
    'contact_wrench.wrong_frame': 'header.frame_id is neither empty nor the contact frame '
    '(a tree: not one of its tips)',
    'contact_wrench.stamp_backwards': 'header stamp older than the last accepted wrench',
    'contact_wrench.stamp_future': 'header stamp ahead of the node clock by more than '
    'stamp_future_tolerance',
    'robot_description.invalid': (
        'URDF could not be turned into a model (the old model keeps running)'
    ),
    'output.non_finite': 'a computed output was not finite (nothing published)',
    'output.implausible': 'a computed torque above output_limit (nothing published)',
}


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
    repeated = repeated_names(head, dict(zip(head, range(len(head)))), model_names)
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
    position = name_rows(names, wanted, 'joint_names', 'reference.duplicate_name')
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
    force: Sequence[float], torque: Sequence[float], frame_id: str, contact_frame: str,
    tips: Sequence[str] = (),
):
    """
    Return the wrench as float arrays ``(f, t)``; :class:`Rejected` naming the reason.

    ``tips``: a tree's tip links (several): ``frame_id`` must then name one of them (the tip
    the wrench acts at); else ``frame_id`` is empty or ``contact_frame``.
    """
    f = np.asarray(force, dtype=float).reshape(3)
    t = np.asarray(torque, dtype=float).reshape(3)
    if not (np.isfinite(f).all() and np.isfinite(t).all()):
        raise Rejected('contact_wrench.non_finite', 'wrench.force/torque: non-finite value')
    if len(tips) > 1:
        if frame_id not in tips:
            raise Rejected(
                'contact_wrench.wrong_frame',
                f'header.frame_id {clip_items([frame_id])}: expected one of the tips '
                f'{clip_items(list(tips))} (a tree: the frame names the tip)',
            )
        return f, t
    if frame_id not in ('', contact_frame):
        raise Rejected(
            'contact_wrench.wrong_frame',
            f'header.frame_id {clip_items([frame_id])}: expected {clip_items([contact_frame])} '
            '(the tool frame) or empty',
        )
    return f, t


def check_wrench_stamp(last, stamp: float, now: float, timeout: float) -> None:
    """
    Refuse a contact wrench stamped before ``last``, the fresh one it would replace.

    ``last``: ``((f, t), received, stamp)`` or None; :class:`Rejected`
    ``contact_wrench.stamp_backwards``.
    """
    if last is not None and stamp_ok(stamp) and now - last[1] <= timeout and last[2] > stamp:
        raise Rejected(
            'contact_wrench.stamp_backwards',
            f'header.stamp {stamp:.9f} s is older than the last accepted {last[2]:.9f} s',
        )
