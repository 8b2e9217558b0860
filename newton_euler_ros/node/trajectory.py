"""
Trajectory annotation, without ROS: a JointTrajectory's points -> inverse-dynamics efforts.

:func:`trajectory_efforts` validates a ``trajectory_msgs/JointTrajectory`` (its
``joint_names`` and ``points``) and returns ``effort`` for every point, in the trajectory's
own joint order, from :func:`newton_euler_ros.trajectory_io.annotate_efforts` (the library
function the CLI ``newton_euler annotate`` uses too). Rejections carry a key of
:data:`TRAJECTORY_REJECTIONS`. Cost: linear in the number of values.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .inputs import Rejected
from .stack import short_names
from ..model import RobotModel
from ..trajectory_io import annotate_efforts

__all__ = ['TRAJECTORY_REJECTIONS', 'trajectory_efforts']

#: rejections of ``~/trajectory_in`` (nothing is published for a rejected trajectory)
TRAJECTORY_REJECTIONS = {
    'trajectory.no_points': 'JointTrajectory without points',
    'trajectory.duplicate_name': 'a joint name appears twice',
    'trajectory.unknown_name': 'a joint the model does not have',
    'trajectory.missing_joints': 'not every model joint named',
    'trajectory.length_mismatch': 'positions/velocities/accelerations of a point do not match '
    'joint_names',
    'trajectory.non_finite': 'NaN/Inf in a point',
}


def _field(points: Sequence[Any], name: str, k: int, required: bool) -> np.ndarray:
    """``(N, k)`` values of ``points[*].<name>``; empty velocities/accelerations are zeros."""
    rows = np.zeros((len(points), k))
    for i, p in enumerate(points):
        values = getattr(p, name)
        if len(values) == 0 and not required:
            continue
        if len(values) != k:
            raise Rejected(
                'trajectory.length_mismatch',
                f'points[{i}].{name}: {len(values)} values for {k} joint_names',
            )
        rows[i] = values
    return rows


def trajectory_efforts(model: RobotModel, joint_names: Sequence[str], points) -> np.ndarray:
    """``(len(points), len(joint_names))`` efforts [N m or N], trajectory joint order."""
    names = list(joint_names)
    if not points:
        raise Rejected('trajectory.no_points', 'points: empty')
    if len(set(names)) != len(names):
        seen, dup = set(), []
        for n in names:
            if n in seen:
                dup.append(n)
            seen.add(n)
        raise Rejected('trajectory.duplicate_name', f'joint_names: {short_names(dup)} given twice')
    index = set(model.joint_names)
    unknown = [n for n in names if n not in index]
    if unknown:
        raise Rejected(
            'trajectory.unknown_name', f'joint_names: {short_names(unknown)} not in the model'
        )
    given = set(names)
    missing = [n for n in model.joint_names if n not in given]
    if missing:
        raise Rejected('trajectory.missing_joints', f'joint_names: {short_names(missing)} missing')
    q = _field(points, 'positions', len(names), True)
    qd = _field(points, 'velocities', len(names), False)
    qdd = _field(points, 'accelerations', len(names), False)
    for name, arr in (('positions', q), ('velocities', qd), ('accelerations', qdd)):
        if not np.isfinite(arr).all():
            i, j = np.argwhere(~np.isfinite(arr))[0]
            raise Rejected('trajectory.non_finite', f'points[{i}].{name}[{j}] is not finite')
    with np.errstate(all='ignore'):  # an overflow is reported as a rejection, not on stderr
        efforts = annotate_efforts(model, names, q, qd, qdd)
    if not np.isfinite(efforts).all():
        i, j = np.argwhere(~np.isfinite(efforts))[0]
        raise Rejected('trajectory.non_finite', f'effort of points[{i}][{j}] is not finite')
    return efforts
