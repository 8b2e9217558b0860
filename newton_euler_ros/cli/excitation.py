"""``newton_euler excitation``: an excitation trajectory to record identification data with."""

from __future__ import annotations

import time

import numpy as np

from .common import CliError
from .common import config_arguments
from .common import model_of


def cmd_excitation(args) -> int:
    from ..identification.excitation import excitation_trajectory
    from ..trajectory_io import Trajectory
    from ..trajectory_io import write_trajectory

    model = model_of(args)
    if not (args.rate > 0.0 and np.isfinite(args.rate)):
        raise CliError(f'--rate: must be a positive sample rate in Hz, got {args.rate}')
    t0 = time.monotonic()
    try:
        excitation = excitation_trajectory(
            model,
            duration=args.duration,
            harmonics=args.harmonics,
            base_frequency=args.base_frequency,
            qd_limits=args.qd_limit,
            qdd_limits=args.qdd_limit,
            seed=args.seed,
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    t = excitation.times(args.rate)
    q, qd, qdd = excitation.sample(t)
    write_trajectory(args.out, Trajectory(model.joint_names, t, q, qd, qdd))
    print(
        f'wrote {args.out}: {len(t)} samples over {args.duration:g} s, '
        f'{args.harmonics} harmonics of {excitation.base_frequency:g} Hz; '
        f'condition number of the base regressor {excitation.condition_number:.4g} '
        f'({time.monotonic() - t0:.1f} s)'
    )
    return 0


def add_parser(sub) -> None:
    s = sub.add_parser(
        'excitation', help='an excitation trajectory CSV to record identification data with'
    )
    config_arguments(s)
    s.add_argument('--out', required=True, help='CSV to write (t, q_, qd_, qdd_<joint>)')
    s.add_argument('--duration', type=float, default=10.0, help='seconds (default 10)')
    s.add_argument('--rate', type=float, default=100.0, help='samples per second (default 100)')
    s.add_argument('--harmonics', type=int, default=5, help='Fourier harmonics (default 5)')
    s.add_argument(
        '--base-frequency', type=float, help='[Hz] lowest harmonic (default 1/duration)'
    )
    s.add_argument('--qd-limit', type=float, help='[rad/s | m/s] velocity limit, every joint')
    s.add_argument(
        '--qdd-limit', type=float, help='[rad/s² | m/s²] acceleration limit, every joint'
    )
    s.add_argument('--seed', type=int, default=0, help='random start of the search')
    s.set_defaults(func=cmd_excitation)
