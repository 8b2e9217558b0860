"""
Joint trajectories as CSV, and the feed-forward torque breakdown over a trajectory.

CSV format (one header row, comma separated; blank lines and lines starting with ``#`` are
skipped)::

    t, q_<joint>..., qd_<joint>..., qdd_<joint>...

* ``t``: time [s] (``time`` is accepted too), strictly increasing.
* ``q_<joint>`` (or the bare joint name ``<joint>``): position [rad | m] of each model joint,
  required for every joint.
* ``qd_<joint>``, ``qdd_<joint>``: velocity and acceleration, optional per joint. A missing
  one is differentiated numerically: ``numpy.gradient(x, t, edge_order=2)`` — second-order
  central differences on the (possibly non-uniform) time grid inside, second-order one-sided
  differences at the first and last sample. ``qd`` comes from ``q``; ``qdd`` from ``qd``
  (given or differentiated). This needs at least 3 rows; it amplifies measurement noise
  (filter measured positions first), and samples must be dense enough for the motion.

Every problem raises :class:`TrajectoryError` naming the column, the joint and/or the row
(data row number counted from 1, plus the file line): missing or duplicate columns, unknown
joint names, unparsable or non-finite numbers, ragged rows, non-increasing time.

Output (:func:`write_torques`): ``t``, then ``tau_<joint>`` (total feed-forward torque)
and its parts ``inertial_<joint>`` (M(Θ)Θ̈), ``velocity_<joint>`` (V(Θ,Θ̇): Coriolis +
centrifugal), ``gravity_<joint>`` (G(Θ)), ``friction_<joint>`` (F(Θ̇)) and, when the model
has a contact wrench, ``contact_<joint>`` (Jᵀ F); the parts add up to the total.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from dataclasses import field
import io
import math
from pathlib import Path
from typing import Callable

import numpy as np

from . import dynamics
from .model import RobotModel

__all__ = [
    'TrajectoryError',
    'Trajectory',
    'read_trajectory',
    'write_trajectory',
    'write_csv',
    'write_csv_rows',
    'differentiate',
    'torque_breakdown',
    'write_torques',
    'example_trajectory',
    'annotate_efforts',
    'annotate_trajectory_yaml',
    'annotate_trajectory_documents',
    'PARTS',
]

#: the parts of the feed-forward torque, in output and plot order
PARTS = ('inertial', 'velocity', 'gravity', 'friction', 'contact')
TIME_COLUMNS = ('t', 'time')


class TrajectoryError(ValueError):
    """A malformed trajectory file; the message names the column / joint / row."""


@dataclass
class Trajectory:
    """
    Samples of a joint trajectory.

    ``t`` (N,), ``q``, ``qd``, ``qdd`` (N, n) in model joint order.
    """

    joint_names: tuple
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    #: which columns were differentiated, e.g. ["qd_joint1", "qdd_joint1"]
    differentiated: list = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.t.shape[0])


def differentiate(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """
    Return ``dx/dt`` along axis 0.

    Second-order central differences inside, second-order one-sided differences at both ends
    (``numpy.gradient(..., edge_order=2)``; non-uniform ``t`` allowed).
    """
    return np.gradient(
        np.asarray(x, dtype=float), np.asarray(t, dtype=float), axis=0, edge_order=2
    )


def _classify(header: list[str], joints: tuple, allow_extra: bool):
    """Map header columns to ('t' | 'q' | 'qd' | 'qdd', joint) or None (ignored)."""
    out = []
    seen: dict = {}
    for col in header:
        if col == '':
            raise TrajectoryError(f'header: empty column name (column {len(out) + 1})')
        if col in TIME_COLUMNS:
            key = ('t', None)
        elif col in joints:
            key = ('q', col)
        else:
            key = None
            for prefix, kind in (('qdd_', 'qdd'), ('qd_', 'qd'), ('q_', 'q')):
                if col.startswith(prefix):
                    name = col[len(prefix):]
                    if name not in joints:
                        raise TrajectoryError(
                            f'column {col!r}: unknown joint {name!r} '
                            f'(model joints: {list(joints)})'
                        )
                    key = (kind, name)
                    break
            if key is None:
                if allow_extra:
                    out.append(None)
                    continue
                raise TrajectoryError(
                    f"column {col!r}: not 't', a joint name or q_/qd_/qdd_<joint> "
                    f'(model joints: {list(joints)}); unknown joint or extra column '
                    '(allow extra columns to ignore it)'
                )
        if key in seen:
            raise TrajectoryError(f'column {col!r}: duplicates column {seen[key]!r}')
        seen[key] = col
        out.append(key)
    if ('t', None) not in seen:
        raise TrajectoryError("missing column 't' (time in seconds)")
    missing = [j for j in joints if ('q', j) not in seen]
    if missing:
        raise TrajectoryError(
            'missing column(s) '
            + ', '.join(f"'q_{j}'" for j in missing)
            + f' (position of joint(s) {missing}; bare joint names are accepted too)'
        )
    return out


def read_trajectory(source, joint_names, *, allow_extra_columns: bool = False) -> Trajectory:
    """Read a trajectory CSV (path, or an open text file) for the given joints (model order)."""
    joints = tuple(joint_names)
    if isinstance(source, (str, Path)):
        try:
            text = Path(source).read_text()
        except OSError as exc:
            raise TrajectoryError(
                f'trajectory: cannot read {str(source)!r}: {exc.strerror or exc}'
            ) from None
    else:
        text = source.read()
    lines = [
        (i + 1, ln)
        for i, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith('#')
    ]
    if not lines:
        raise TrajectoryError('trajectory: empty file (expected a header row)')
    rows = list(csv.reader(io.StringIO('\n'.join(ln for _, ln in lines))))
    header = [h.strip() for h in rows[0]]
    keys = _classify(header, joints, allow_extra_columns)
    data = rows[1:]
    if not data:
        raise TrajectoryError('trajectory: no data rows after the header')
    arr = np.empty((len(data), len(header)))
    for r, row in enumerate(data):
        line = lines[r + 1][0]
        where = f'row {r + 1} (line {line})'
        if len(row) != len(header):
            raise TrajectoryError(f'{where}: expected {len(header)} fields, got {len(row)}')
        for c, cell in enumerate(row):
            if keys[c] is None:
                arr[r, c] = 0.0
                continue
            cell = cell.strip()
            try:
                v = float(cell)
            except ValueError:
                raise TrajectoryError(
                    f'{where}, column {header[c]!r}: not a number: {cell!r}'
                ) from None
            if not math.isfinite(v):
                raise TrajectoryError(f'{where}, column {header[c]!r}: non-finite value {cell!r}')
            arr[r, c] = v
    col = {k: i for i, k in enumerate(keys) if k is not None}
    t = arr[:, col[('t', None)]].copy()
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        r = int(bad[0]) + 1  # 0-based index of the offending row
        raise TrajectoryError(
            f"row {r + 1} (line {lines[r + 1][0]}), column {header[col[('t', None)]]!r}: "
            f"time {t[r]:g} is not after the previous row's {t[r - 1]:g} "
            '(time must increase strictly)'
        )
    n, N = len(joints), len(data)
    q = np.empty((N, n))
    qd = np.empty((N, n))
    qdd = np.empty((N, n))
    derived = []
    need = [j for j in joints if ('qd', j) not in col or ('qdd', j) not in col]
    if need and N < 3:
        raise TrajectoryError(
            f'trajectory: {N} row(s) are too few to differentiate q for joint(s) {need} '
            '(need at least 3 rows, or give qd_/qdd_ columns)'
        )
    for i, j in enumerate(joints):
        q[:, i] = arr[:, col[('q', j)]]
        if ('qd', j) in col:
            qd[:, i] = arr[:, col[('qd', j)]]
        else:
            qd[:, i] = differentiate(t, q[:, i])
            derived.append(f'qd_{j}')
        if ('qdd', j) in col:
            qdd[:, i] = arr[:, col[('qdd', j)]]
        else:
            qdd[:, i] = differentiate(t, qd[:, i])
            derived.append(f'qdd_{j}')
    return Trajectory(joints, t, q, qd, qdd, derived)


def write_csv(path, header: list[str], columns: np.ndarray) -> None:
    """Write ``header`` and the rows of ``columns`` (10 significant digits) to ``path``."""
    with open(path, 'w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        write_csv_rows(writer, columns)


def write_csv_rows(writer, rows: np.ndarray) -> None:
    """Write ``rows`` with a ``csv.writer`` as :func:`write_csv` does (streaming writers)."""
    for row in rows:
        writer.writerow([f'{v + 0.0:.10g}' for v in row])  # + 0.0: no "-0"


def write_trajectory(path, traj: Trajectory, *, derivatives: bool = True) -> None:
    """Write ``t, q_<joint>...`` (and ``qd_``, ``qdd_`` columns when ``derivatives``)."""
    header = ['t'] + [f'q_{j}' for j in traj.joint_names]
    cols = [traj.t[:, None], traj.q]
    if derivatives:
        header += [f'qd_{j}' for j in traj.joint_names] + [f'qdd_{j}' for j in traj.joint_names]
        cols += [traj.qd, traj.qdd]
    write_csv(path, header, np.hstack(cols))


def torque_breakdown(
    model: RobotModel,
    q,
    qd,
    qdd,
    *,
    chunk: int = 2000,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """
    Feed-forward torque over a trajectory and its parts (arrays of shape (N, n)).

    Keys: ``total`` (:func:`~newton_euler_ros.dynamics.inverse_dynamics`), ``inertial``
    (``M(Θ)Θ̈``, CRBA), ``velocity`` (``V(Θ,Θ̇)``), ``gravity`` (``G(Θ)``), ``friction``
    (``F(Θ̇)``, evaluated with ``Θ̈`` for the breakaway look-ahead) and ``contact``
    (``Jᵀ F`` of the model's contact wrench; zeros when there is none). Computed in
    batches of ``chunk`` samples; ``progress(done, total)`` is called after each.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    qdd = np.atleast_2d(np.asarray(qdd, dtype=float))
    N = q.shape[0]
    out = {k: np.zeros_like(q) for k in ('total',) + PARTS}
    has_contact = bool(np.any(model.contact.force) or np.any(model.contact.torque))
    for a in range(0, N, max(1, int(chunk))):
        b = min(N, a + chunk)
        s = slice(a, b)
        out['total'][s] = dynamics.inverse_dynamics(model, q[s], qd[s], qdd[s])
        m = dynamics.mass_matrix(model, q[s])
        out['inertial'][s] = np.einsum('bij,bj->bi', m, qdd[s])
        out['velocity'][s] = dynamics.velocity_torques(model, q[s], qd[s])
        out['gravity'][s] = dynamics.gravity_torques(model, q[s])
        out['friction'][s] = dynamics.friction_torques(model, q[s], qd[s], qdd[s])
        if has_contact:
            out['contact'][s] = dynamics.contact_torques(model, q[s])
        if progress is not None:
            progress(b, N)
    return out


def write_torques(path, t, joint_names, parts: dict) -> None:
    """Write the :func:`torque_breakdown` result (see the module docstring for the columns)."""
    names = list(joint_names)
    keys = ['total'] + [p for p in PARTS if p != 'contact' or np.any(parts.get('contact', 0.0))]
    header = ['t']
    cols = [np.asarray(t, dtype=float)[:, None]]
    for k in keys:
        header += [f"{'tau' if k == 'total' else k}_{j}" for j in names]
        cols.append(parts[k])
    write_csv(path, header, np.hstack(cols))


def _quintic(x: np.ndarray):
    """Minimum-jerk blend s(x), x in [0, 1], with its first and second derivatives."""
    s = 10 * x**3 - 15 * x**4 + 6 * x**5
    ds = 30 * x**2 - 60 * x**3 + 30 * x**4
    dds = 60 * x - 180 * x**2 + 120 * x**3
    return s, ds, dds


def example_trajectory(
    model: RobotModel,
    *,
    duration: float = 4.0,
    rate: float = 100.0,
    amplitude: float = 1.0,
    start=None,
) -> Trajectory:
    """
    Return a demo motion that starts and ends at rest at ``start`` (default all zeros).

    Every joint goes out and back with minimum-jerk (quintic) blends. Revolute joints move
    ``±amplitude`` rad (alternating sign, decreasing towards the wrist), prismatic joints
    ``±0.1·amplitude`` m. ``qd``, ``qdd`` are exact (analytic), not differentiated.
    """
    if not (duration > 0.0 and math.isfinite(duration)):
        raise ValueError(f'duration: must be a positive number of seconds, got {duration}')
    if not (rate > 0.0 and math.isfinite(rate)):
        raise ValueError(f'rate: must be a positive sample rate in Hz, got {rate}')
    n = model.dof
    N = max(3, int(round(duration * rate)) + 1)
    t = np.linspace(0.0, duration, N)
    q0 = np.zeros(n) if start is None else np.asarray(start, dtype=float).reshape(n)
    amp = np.array(
        [
            (0.1 if j.is_prismatic else 1.0)
            * amplitude
            * (1.0 - 0.5 * i / max(1, n - 1))
            * (1 if i % 2 == 0 else -1)
            for i, j in enumerate(model.joints)
        ]
    )
    half = duration / 2.0
    x = np.where(t <= half, t / half, (duration - t) / half)
    sign = np.where(t <= half, 1.0, -1.0)  # dx/dt
    s, ds, dds = _quintic(np.clip(x, 0.0, 1.0))
    q = q0 + s[:, None] * amp
    qd = (ds * sign / half)[:, None] * amp
    qdd = (dds / half**2)[:, None] * amp
    return Trajectory(model.joint_names, t, q, qd, qdd, [])


# ---------------------------------------------------------------------------- annotation
def annotate_efforts(model: RobotModel, joint_names, q, qd, qdd) -> np.ndarray:
    """
    Inverse dynamics at every point of a trajectory given in its own joint order.

    ``q``, ``qd``, ``qdd``: ``(N, k)`` in the order of ``joint_names``, which must name every
    model joint and nothing else (:class:`TrajectoryError` otherwise). Returns the efforts
    ``(N, k)`` [N·m | N] in that order: what a ``JointTrajectoryPoint.effort`` takes
    (friction, payload and contact as the model has them).
    """
    names = list(joint_names)
    model_index = {n: i for i, n in enumerate(model.joint_names)}
    unknown = [n for n in names if n not in model_index]
    if unknown:
        raise TrajectoryError(f'joint_names: {unknown[:8]} not in the model')
    column = {n: k for k, n in enumerate(names)}
    missing = [n for n in model.joint_names if n not in column]
    if missing:
        raise TrajectoryError(f'joint_names: model joints {missing[:8]} missing')
    order = np.fromiter((column[n] for n in model.joint_names), dtype=int, count=model.dof)
    q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    out = np.empty_like(q)
    out[:, order] = dynamics.inverse_dynamics(model, q[:, order], qd[:, order], qdd[:, order])
    return out


def annotate_trajectory_yaml(model: RobotModel, text: str) -> dict:
    """
    Annotate a ``trajectory_msgs/JointTrajectory`` given as YAML.

    The YAML is what ``ros2 topic echo --once`` prints and ``ros2 topic pub`` takes; every
    point's ``effort`` is set by :func:`annotate_efforts`; empty ``velocities`` /
    ``accelerations`` mean zero.
    """
    documents = annotate_trajectory_documents(model, text)
    if len(documents) != 1:
        raise TrajectoryError(
            f'expected one JointTrajectory, got {len(documents)} documents '
            '(annotate_trajectory_documents takes several)'
        )
    return documents[0]


def annotate_trajectory_documents(model: RobotModel, text: str) -> list[dict]:
    """
    Annotate every ``JointTrajectory`` of a YAML stream, in order.

    ``ros2 topic echo`` prints each message followed by a line ``---``: one or several
    documents, the empty ones (after the last ``---``) skipped.
    """
    import yaml

    try:
        documents = [d for d in yaml.safe_load_all(text) if d is not None]
    except yaml.YAMLError as exc:
        raise TrajectoryError(f'not valid YAML: {exc}') from None
    if not documents:
        raise TrajectoryError('expected a JointTrajectory mapping with joint_names and points')
    out = []
    for k, msg in enumerate(documents):
        where = f'document {k + 1}: ' if len(documents) > 1 else ''
        try:
            out.append(_annotated(model, msg))
        except TrajectoryError as exc:
            raise TrajectoryError(f'{where}{exc}') from None
    return out


def _annotated(model: RobotModel, msg) -> dict:
    if not isinstance(msg, dict) or not isinstance(msg.get('points'), list) or not msg['points']:
        raise TrajectoryError('expected a JointTrajectory mapping with joint_names and points')
    names = list(msg.get('joint_names') or [])
    k = len(names)
    arrays = []
    fields = (('positions', True), ('velocities', False), ('accelerations', False))
    for field_name, required in fields:
        rows = np.zeros((len(msg['points']), k))
        for i, point in enumerate(msg['points']):
            values = (point or {}).get(field_name) or []
            if not values and not required:
                continue
            if len(values) != k:
                raise TrajectoryError(
                    f'points[{i}].{field_name}: {len(values)} values for {k} joints'
                )
            rows[i] = values
        if not np.isfinite(rows).all():
            raise TrajectoryError(f'{field_name}: non-finite value')
        arrays.append(rows)
    efforts = annotate_efforts(model, names, *arrays)
    for point, effort in zip(msg['points'], efforts):
        point['effort'] = effort.tolist()
    return msg
