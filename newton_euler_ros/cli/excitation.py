"""``newton_euler excitation``: an excitation trajectory to record identification data with."""

from __future__ import annotations

import sys
import time

import numpy as np

from .common import CliError
from .common import config_arguments
from .common import model_of
from .outputs import atomic_output


#: samples of the written trajectory at most (a CSV of about 3 GB for 7 joints); sampled and
#: written CHUNK samples at a time, so memory does not grow with it
MAX_SAMPLES = 10_000_000
CHUNK = 10_000


def cmd_excitation(args) -> int:
    """Search an excitation trajectory and write it sampled at ``--rate``."""
    from ..identification.excitation import excitation_trajectory
    from ..identification.excitation import progress_printer

    model = model_of(args)
    if not (args.rate > 0.0 and np.isfinite(args.rate)):
        raise CliError(f'--rate: must be a positive sample rate in Hz, got {args.rate}')
    if not (args.duration > 0.0 and args.duration * args.rate < MAX_SAMPLES):
        raise CliError(
            f'--rate {args.rate:g} over --duration {args.duration:g} s: '
            f'{args.duration * args.rate:.3g} samples, expected > 0 and at most {MAX_SAMPLES}'
        )
    t0 = time.monotonic()
    print(
        f'excitation: searching {args.harmonics} harmonics for {model.dof} joints '
        '(a few seconds; progress below after 2 s)...',
        file=sys.stderr,
        flush=True,
    )
    try:
        excitation = excitation_trajectory(
            model,
            duration=args.duration,
            harmonics=args.harmonics,
            base_frequency=args.base_frequency,
            qd_limits=args.qd_limit,
            qdd_limits=args.qdd_limit,
            seed=args.seed,
            progress=progress_printer(sys.stderr, start=t0),
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    t = excitation.times(args.rate)
    with atomic_output('--out', args.out) as tmp:
        _write_sampled(tmp, model.joint_names, excitation, t)
    print(
        f'wrote {args.out}: {len(t)} samples over {args.duration:g} s, '
        f'{args.harmonics} harmonics of {excitation.base_frequency:g} Hz; '
        f'condition number of the base regressor {excitation.condition_number:.4g} '
        f'({time.monotonic() - t0:.1f} s)'
    )
    return 0


def _write_sampled(path, joint_names, excitation, t) -> None:
    import csv

    from ..trajectory_io import write_csv_rows

    header = ['t'] + [f'{kind}_{j}' for kind in ('q', 'qd', 'qdd') for j in joint_names]
    with open(path, 'w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for start in range(0, len(t), CHUNK):
            part = t[start:start + CHUNK]
            write_csv_rows(writer, np.column_stack([part, *excitation.sample(part)]))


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
