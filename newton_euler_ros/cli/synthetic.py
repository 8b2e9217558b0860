r"""
``newton_euler synthetic-data``: an identification data set from a trajectory and a model.

The recipe to try identification without a robot (``doc/identification_data.md``)::

    newton_euler excitation --config panda --duration 10 --rate 200 --out excitation.csv
    newton_euler synthetic-data --config panda --trajectory excitation.csv --noise 0.05 \
        --out data.csv
    newton_euler identify --config panda --data data.csv --out identified.yaml

The effort is the model's inverse dynamics (what ``torques`` calls ``total``: friction,
armature and contact included) plus independent Gaussian noise of ``--noise`` [N·m | N] per
sample and joint (``--seed``); the CSV has ``t, q_, qd_, qdd_, effort_<joint>``, exact
(``%.17g``). ``--config`` may be another model than the prior given to ``identify``.
"""

from __future__ import annotations

import sys

import numpy as np

from .common import CliError
from .common import config_arguments
from .common import model_of
from .outputs import atomic_output


def add_parser(sub) -> None:
    """Add ``synthetic-data``."""
    s = sub.add_parser(
        'synthetic-data',
        help='identification data (t, q, qd, qdd, effort CSV): inverse dynamics of a '
        'trajectory CSV plus Gaussian noise',
    )
    config_arguments(s)
    s.add_argument(
        '--trajectory', required=True, help='CSV: t, q_<joint>[, qd_<joint>, qdd_<joint>]'
    )
    s.add_argument('--out', required=True, help='CSV to write (t, q_, qd_, qdd_, effort_)')
    s.add_argument(
        '--noise', type=float, default=0.0, help='[N·m | N] effort noise std. dev. (default 0)'
    )
    s.add_argument('--seed', type=int, default=0, help='seed of the noise (default 0)')
    s.set_defaults(func=cmd_synthetic_data)


def cmd_synthetic_data(args) -> int:
    """Write the inverse-dynamics effort of ``--trajectory`` with noise as identification data."""
    from ..identification.sources import write_samples_csv
    from ..trajectory_io import read_trajectory
    from ..trajectory_io import torque_breakdown
    from ..trajectory_io import TrajectoryError

    if not (np.isfinite(args.noise) and args.noise >= 0.0):
        raise CliError(f'--noise: expected a finite value >= 0, got {args.noise}')
    model = model_of(args)
    try:
        traj = read_trajectory(args.trajectory, model.joint_names)
    except TrajectoryError as exc:
        raise CliError(f'--trajectory {args.trajectory}: {exc}') from None
    effort = torque_breakdown(model, traj.q, traj.qd, traj.qdd)['total']
    if args.noise > 0.0:
        effort = effort + np.random.default_rng(args.seed).normal(0.0, args.noise, effort.shape)
    with atomic_output('--out', args.out) as tmp:
        write_samples_csv(tmp, model.joint_names, traj.t, traj.q, effort, traj.qd, traj.qdd)
    print(
        f'wrote {args.out}: {len(traj)} samples, effort noise {args.noise:g} (seed {args.seed})',
        file=sys.stderr,
    )
    return 0
