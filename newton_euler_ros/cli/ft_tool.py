"""
``newton_euler identify-tool``: a wrist F/T sensor's tool (mass, centre of mass) and bias.

From held poses, nothing touching the tool: a CSV with the joint positions ``q_<joint>`` (every
model joint) and the sensor's reading ``fx, fy, fz, tx, ty, tz`` [N, N·m] (sensor frame, what
the tool side exerts on the sensor) per row; ``--xyz``/``--rpy`` the sensor frame in the tool
frame (the node's ``ft_sensor.xyz``/``rpy``). Fitted by
:func:`newton_euler_ros.ft_sensor.identify_tool`; prints the ``payload.*`` parameters (tool
frame, for the node's params file) on stdout and the estimate with its standard errors and
the bias on stderr.
"""

from __future__ import annotations

import csv
import math
import sys

import numpy as np

from .common import CliError
from .common import load_model
from ..bounded_text import clip

#: the reading's columns, in the order of ``geometry_msgs/Wrench``
WRENCH_COLUMNS = ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')


def _read(path: str, joints) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(q, wrench)`` of the CSV ``path``; :class:`CliError` naming what is wrong."""
    wanted = [f'q_{j}' for j in joints] + list(WRENCH_COLUMNS)
    try:
        with open(path, newline='') as f:
            rows = csv.reader(f)
            header = next(rows, None)
            if header is None:
                raise CliError(f'--data {clip(path)}: empty file')
            missing = [c for c in wanted if c not in header]
            if missing:
                raise CliError(f'--data {clip(path)}: missing columns {clip(", ".join(missing))}')
            where = [header.index(c) for c in wanted]
            values = []
            for line, row in enumerate(rows, start=2):
                try:
                    numbers = [float(row[i]) for i in where]
                except (IndexError, ValueError):
                    raise CliError(f'--data {clip(path)}: line {line}: not a number in a '
                                   'q_<joint> or wrench column') from None
                if not all(math.isfinite(x) for x in numbers):
                    raise CliError(f'--data {clip(path)}: line {line}: non-finite value')
                values.append(numbers)
    except OSError as exc:
        raise CliError(f'--data {clip(path)}: {exc.strerror or exc}') from None
    if not values:
        raise CliError(f'--data {clip(path)}: no samples')
    data = np.array(values)
    return data[:, :len(joints)], data[:, len(joints):]


def cmd_identify_tool(args) -> int:
    """Tool and bias from static poses: the estimate, and ``payload.*`` YAML on stdout."""
    from ..ft_sensor import identify_tool
    from ..ft_sensor import SensorMount
    from ..identification.payload import PayloadError
    from ..model import ModelError

    model = load_model(args.config)
    q, wrench = _read(args.data, model.joint_names)
    try:
        mount = SensorMount.from_xyz_rpy(args.xyz, args.rpy)
        est = identify_tool(model, mount, q, wrench)
    except ModelError as exc:
        raise CliError(str(exc)) from None
    except PayloadError as exc:
        raise CliError(f'tool not determined: {exc}') from None
    print(est.summary(), file=sys.stderr)
    bias = ', '.join(f'{x:.6g}' for x in est.bias.tolist())
    print(f'bias (sensor frame, N and N·m): [{bias}]', file=sys.stderr)
    com = mount.rotation @ est.com + mount.translation  # the payload is given in the tool frame
    print('payload:')
    print(f'  mass: {est.mass!r}')
    print(f'  com: {[float(x) for x in com]!r}')
    return 0


def add_parser(sub) -> None:
    s = sub.add_parser(
        'identify-tool', help="a wrist F/T sensor's tool (mass, centre of mass) and bias"
    )
    s.add_argument('--config', required=True, help='params file path or shipped robot name')
    s.add_argument(
        '--data', required=True,
        help='CSV of held poses: q_<joint> per model joint, fx, fy, fz, tx, ty, tz',
    )
    for name, unit in (('xyz', 'm'), ('rpy', 'rad')):
        s.add_argument(
            f'--{name}', type=float, nargs=3, default=(0.0, 0.0, 0.0),
            help=f'[{unit}] the sensor frame in the tool frame (ft_sensor.{name}; zeros)',
        )
    s.set_defaults(func=cmd_identify_tool)
