"""``newton_euler example-trajectory``, ``torques`` and ``annotate``: trajectories in and out."""

from __future__ import annotations

from pathlib import Path
import sys
import time

import numpy as np

from .common import CliError
from .common import config_arguments
from .common import EXIT_LIMIT
from .common import model_of
from .outputs import atomic_output


def add_parser(sub) -> None:
    """Add ``example-trajectory``, ``torques`` and ``annotate``."""
    s = sub.add_parser(
        'example-trajectory', help='write a demo trajectory CSV (out-and-back minimum-jerk)'
    )
    config_arguments(s)
    s.add_argument('--out', required=True, help='CSV to write')
    s.add_argument('--duration', type=float, default=4.0, help='seconds (default 4)')
    s.add_argument('--rate', type=float, default=100.0, help='samples per second (default 100)')
    s.add_argument(
        '--amplitude', type=float, default=1.0, help='joint excursion [rad] (default 1)'
    )
    s.add_argument('--positions-only', action='store_true', help='omit qd_/qdd_ columns')
    s.set_defaults(func=cmd_example)

    s = sub.add_parser(
        'torques', help='feed-forward torques over a trajectory CSV, split into parts'
    )
    config_arguments(s)
    s.add_argument(
        '--trajectory', required=True, help='CSV: t, q_<joint>[, qd_<joint>, qdd_<joint>]'
    )
    s.add_argument('--out', help='torques CSV to write')
    s.add_argument('--plot', help='PNG (or any matplotlib format) to write')
    s.add_argument(
        '--allow-extra-columns', action='store_true', help='ignore columns that are not t/q/qd/qdd'
    )
    s.add_argument('--strict', action='store_true', help='exit 1 when an effort limit is exceeded')
    s.add_argument(
        '--quiet',
        action='store_true',
        help='nothing on stderr (no summary, progress or limit warning)',
    )
    s.set_defaults(func=cmd_torques)

    s = sub.add_parser(
        'annotate',
        help='a JointTrajectory (YAML, as ros2 topic echo prints it) with effort = inverse '
        'dynamics at every point',
    )
    config_arguments(s)
    s.add_argument('--trajectory', required=True, help='JointTrajectory YAML')
    s.add_argument('--out', help='YAML to write (default: stdout)')
    s.set_defaults(func=cmd_annotate)


def cmd_example(args) -> int:
    from ..trajectory_io import example_trajectory
    from ..trajectory_io import write_trajectory

    model = model_of(args)
    try:
        traj = example_trajectory(
            model, duration=args.duration, rate=args.rate, amplitude=args.amplitude
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    with atomic_output('--out', args.out) as tmp:
        write_trajectory(tmp, traj, derivatives=not args.positions_only)
    print(
        f'wrote {args.out}: {len(traj)} samples over {traj.t[-1]:g} s for joints '
        f'{list(model.joint_names)}'
        + (' (positions only)' if args.positions_only else ''),
        file=sys.stderr,
    )
    return 0


# ---------------------------------------------------------------------------- torques
def _progress(quiet: bool, total: int):
    if quiet or total <= 5000:
        return None
    t0 = time.monotonic()

    def report(done, n):
        print(
            f'torques: {done}/{n} samples ({100.0 * done / n:.0f} %), '
            f'{time.monotonic() - t0:.1f} s',
            file=sys.stderr,
            flush=True,
        )

    return report


def cmd_torques(args) -> int:
    from ..trajectory_io import read_trajectory
    from ..trajectory_io import torque_breakdown
    from ..trajectory_io import TrajectoryError
    from ..trajectory_io import write_torques

    model = model_of(args)
    if args.plot:
        try:
            from .. import plotting
        except ImportError as exc:
            raise CliError(f'--plot: {exc}') from None
    try:
        traj = read_trajectory(
            args.trajectory, model.joint_names, allow_extra_columns=args.allow_extra_columns
        )
    except TrajectoryError as exc:
        raise CliError(f'--trajectory {args.trajectory}: {exc}') from None
    if traj.differentiated and not args.quiet:
        print(
            'differentiated numerically (np.gradient, 2nd order): '
            f"{', '.join(traj.differentiated)}",
            file=sys.stderr,
        )
    parts = torque_breakdown(
        model, traj.q, traj.qd, traj.qdd, progress=_progress(args.quiet, len(traj))
    )
    if args.out:
        with atomic_output('--out', args.out) as tmp:
            write_torques(tmp, traj.t, model.joint_names, parts)
    limits = model.effort_limits
    tot = parts['total']
    peak = np.max(np.abs(tot), axis=0)
    exceeded = []
    lines = [f"{'joint':<16} {'peak |tau|':>12} {'limit':>10} {'use':>7}  samples over limit"]
    for i, j in enumerate(model.joint_names):
        over = int(np.sum(np.abs(tot[:, i]) > limits[i]))
        if over:
            exceeded.append(j)
        lim = f'{limits[i]:g}' if np.isfinite(limits[i]) else '-'
        use = f'{100 * peak[i] / limits[i]:.0f} %' if np.isfinite(limits[i]) else '-'
        lines.append(f'{j:<16} {peak[i]:>12.4g} {lim:>10} {use:>7}  {over}')
    if not args.quiet:
        print('\n'.join(lines), file=sys.stderr)
    if args.plot:
        title = (
            f'{model.name}: feed-forward torques over {Path(args.trajectory).name} '
            f'({len(traj)} samples, {traj.t[-1] - traj.t[0]:.3g} s)'
        )
        fig = plotting.plot_torques(
            traj.t,
            parts,
            model.joint_names,
            joint_types=model.joint_types,
            limits=limits,
            title=title,
        )
        with atomic_output('--plot', args.plot) as tmp:
            plotting.save_figure(fig, tmp)
        if not args.quiet:
            print(f'wrote {args.plot}', file=sys.stderr)
    if exceeded:
        if not args.quiet:
            print(f"effort limit exceeded on: {', '.join(exceeded)}", file=sys.stderr)
        if args.strict:
            return EXIT_LIMIT
    return 0


#: the largest JointTrajectory YAML ``annotate`` reads (it is parsed whole): about 10⁶ points
#: of a 7-joint arm as ``ros2 topic echo`` prints them
MAX_ANNOTATE_BYTES = 512 * 2**20


def cmd_annotate(args) -> int:
    """Annotate the JointTrajectory YAML (one or several ``---`` documents) with effort."""
    import yaml

    from ..trajectory_io import annotate_trajectory_documents
    from ..trajectory_io import TrajectoryError

    model = model_of(args)
    try:
        size = Path(args.trajectory).stat().st_size
        if size > MAX_ANNOTATE_BYTES:
            raise CliError(
                f'--trajectory {args.trajectory}: {size / 2**20:.0f} MiB, more than the '
                f'{MAX_ANNOTATE_BYTES / 2**20:.0f} MiB annotate reads'
            )
        text = Path(args.trajectory).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, 'strerror', None) or str(exc)
        raise CliError(f'--trajectory {args.trajectory}: {reason}') from None
    try:
        documents = annotate_trajectory_documents(model, text)
    except TrajectoryError as exc:
        raise CliError(f'--trajectory {args.trajectory}: {exc}') from None
    if len(documents) == 1:
        out = yaml.safe_dump(documents[0], sort_keys=False, default_flow_style=None)
    else:
        out = yaml.safe_dump_all(documents, sort_keys=False, default_flow_style=None)
    if args.out:
        with atomic_output('--out', args.out) as tmp:
            Path(tmp).write_text(out)
    else:
        sys.stdout.write(out)
    return 0
