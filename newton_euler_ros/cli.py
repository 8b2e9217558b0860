"""
``newton_euler``: offline dynamics tools (ROS-free).

Subcommands::

    newton_euler info --config panda       # dof, masses, limits, warnings, M at home, JIT
    newton_euler example-trajectory --config panda --out traj.csv
    newton_euler torques --config panda --trajectory traj.csv --out torques.csv --plot torques.png
    newton_euler closed-form --config planar_rr [--latex | --python] [--cartesian x,y]
    newton_euler annotate --config arm.urdf.xacro --root base_link --tip tool0 \
        --trajectory traj.yaml --out traj_with_effort.yaml
    newton_euler excitation --config panda --duration 10 --out excitation.csv
    newton_euler identify --config panda --data recording.mcap [--method consistent] \
        [--validate 0.2] --out identified.yaml [--plot fit.png] [--workers N]
    newton_euler external-torque --config panda --data run.csv --out r.csv [--plot r.png]
    newton_euler identify-payload --config panda --data poses.mcap [--inertia auto]

``--config`` takes a params-file path, a shipped robot name (``planar_rr``, ``puma560``,
``panda``, ``stanford``) or a ``.urdf`` / ``.xacro`` file with ``--root`` and ``--tip``
(``--xacro-arg name:=value``, repeatable). Trajectory CSV format and the differentiation of
missing ``qd``/``qdd``: :mod:`newton_euler_ros.trajectory_io`.

Exit codes: 0 success; 1 ``torques --strict`` and an effort limit is exceeded; 2 bad
input (unreadable config, malformed CSV, missing optional extra), with the reason on stderr.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time

import numpy as np

from . import __version__

EXIT_LIMIT = 1
EXIT_INPUT = 2
_AXES = {'x': 0, 'y': 1, 'z': 2, 'rx': 3, 'ry': 4, 'rz': 5}


class CliError(Exception):
    """Bad input: printed as ``newton_euler: error: ...``, exit code 2."""


def _err(msg: str) -> None:
    print(f'newton_euler: error: {msg}', file=sys.stderr)


def load_model(config: str, *, root: str | None = None, tip: str | None = None, xacro_args=()):
    """
    Load a RobotModel from a params file, a shipped robot name, or a URDF/xacro file.

    URDF/xacro: the chain ``root`` -> ``tip``; ``xacro_args``: ``name:=value`` items.
    """
    from .configs import config_path
    from .model import ModelError
    from .model import RobotModel

    p = Path(config)
    if p.suffix in ('.urdf', '.xacro'):
        return _description_model(p, root, tip, xacro_args)
    if not p.is_file():
        if p.suffix == '.yaml' and (p.parent != Path('.') or p.exists()):
            raise CliError(f'--config: no such file {config!r}')
        try:
            p = config_path(config)
        except FileNotFoundError as exc:
            raise CliError(
                f'--config: {config!r} is neither a file nor a shipped robot ({exc})'
            ) from None
    try:
        return RobotModel.from_yaml(p)
    except ModelError as exc:
        raise CliError(f'--config {p}: {exc}') from None
    except (OSError, ValueError) as exc:
        raise CliError(f'--config {p}: {exc}') from None


def _description_model(path: Path, root, tip, xacro_args):
    from .model import ModelError
    from .model import RobotModel
    from .urdf import parse_xacro_args

    if not root or not tip:
        raise CliError(f'--config {path}: a URDF/xacro file needs --root and --tip')
    try:
        return RobotModel.from_description_file(
            path, root, tip, xacro_args=parse_xacro_args(xacro_args)
        )
    except ModelError as exc:
        raise CliError(f'--config {path}: {exc}') from None


def _config_arguments(parser) -> None:
    """Add ``--config`` (params file, shipped name, URDF/xacro) and its URDF options."""
    parser.add_argument(
        '--config',
        required=True,
        help='params file path, shipped robot name (planar_rr, puma560, panda, stanford) '
        'or .urdf/.xacro file (with --root, --tip); a .xacro file is code: it runs like a '
        'script with your rights, so give only files you trust',
    )
    parser.add_argument('--root', help='URDF/xacro --config: first link of the chain')
    parser.add_argument('--tip', help='URDF/xacro --config: last link (tool frame)')
    parser.add_argument(
        '--xacro-arg', action='append', metavar='NAME:=VALUE', help='xacro argument'
    )


def _model_of(args):
    return load_model(
        args.config, root=args.root, tip=args.tip, xacro_args=args.xacro_arg or ()
    )


# ---------------------------------------------------------------------------- info
def cmd_info(args) -> int:
    from . import dynamics

    model = _model_of(args)
    n = model.dof
    home = np.zeros(n)
    m = dynamics.mass_matrix(model, home)
    g = dynamics.gravity_torques(model, home)
    jit = dynamics.jit_status()
    if args.json:
        out = model.summary()
        out.update(mass_matrix_home=m.tolist(), gravity_home=g.tolist(), jit=jit)
        print(json.dumps(out, indent=2))
        return 0
    print(
        f'robot: {model.name} ({n} joints), total mass {model.total_mass:.4g} kg '
        f'(payload {model.payload.mass:g} kg)'
    )
    print(f'gravity [m/s²] (base frame): {model.gravity.tolist()}')
    print(f"{'joint':<16} {'type':<10} {'mass [kg]':>10} {'effort limit':>14}")
    for j in model.joints:
        unit = 'N' if j.is_prismatic else 'N·m'
        lim = f'{j.effort_limit:g} {unit}' if j.effort_limit > 0 else 'unknown'
        print(f'{j.name:<16} {j.type:<10} {j.mass:>10.4g} {lim:>14}')
    fr = model.friction
    print(
        'friction: '
        + (
            'none'
            if fr.is_zero
            else (
                f'viscous {fr.viscous.tolist()}, coulomb {fr.coulomb.tolist()}, '
                f'static {fr.static.tolist()}'
            )
        )
    )
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        print('M(q = 0) [kg·m² | kg]:')
        print(m)
        print(f'G(q = 0) [N·m | N]: {g}')
        ev = np.linalg.eigvalsh(m)
        print(f'M(q = 0) eigenvalues: {ev} (condition number {ev[-1] / ev[0]:.3g})')
    print('warnings: ' + ('none' if not model.warnings else ''))
    for w in model.warnings:
        print(f'  - {w}')
    for note in model.notes:
        print(f'note: {note}')
    print(f'kernels: {jit}')
    return 0


# ---------------------------------------------------------------------------- example-trajectory
def cmd_example(args) -> int:
    from .trajectory_io import example_trajectory
    from .trajectory_io import write_trajectory

    model = _model_of(args)
    try:
        traj = example_trajectory(
            model, duration=args.duration, rate=args.rate, amplitude=args.amplitude
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    write_trajectory(args.out, traj, derivatives=not args.positions_only)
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
    from .trajectory_io import read_trajectory
    from .trajectory_io import torque_breakdown
    from .trajectory_io import TrajectoryError
    from .trajectory_io import write_torques

    model = _model_of(args)
    if args.plot:
        try:
            from . import plotting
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
        write_torques(args.out, traj.t, model.joint_names, parts)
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
        plotting.save_figure(fig, args.plot)
        if not args.quiet:
            print(f'wrote {args.plot}', file=sys.stderr)
    if exceeded:
        if not args.quiet:
            print(f"effort limit exceeded on: {', '.join(exceeded)}", file=sys.stderr)
        if args.strict:
            return EXIT_LIMIT
    return 0


def cmd_annotate(args) -> int:
    import yaml

    from .trajectory_io import annotate_trajectory_yaml
    from .trajectory_io import TrajectoryError

    model = _model_of(args)
    try:
        text = Path(args.trajectory).read_text()
    except OSError as exc:
        raise CliError(f'--trajectory {args.trajectory}: {exc.strerror}') from None
    try:
        msg = annotate_trajectory_yaml(model, text)
    except TrajectoryError as exc:
        raise CliError(f'--trajectory {args.trajectory}: {exc}') from None
    out = yaml.safe_dump(msg, sort_keys=False, default_flow_style=None)
    if args.out:
        Path(args.out).write_text(out)
    else:
        sys.stdout.write(out)
    return 0


# ---------------------------------------------------------------------------- closed-form
def _rows(spec: str):
    try:
        rows = [_AXES[x.strip()] for x in spec.split(',') if x.strip()]
    except KeyError as exc:
        raise CliError(
            f'--cartesian: unknown task axis {exc.args[0]!r} (use x, y, z, rx, ry, rz)'
        ) from None
    if not rows:
        raise CliError('--cartesian: no task axes given (e.g. x,y)')
    return rows


def cmd_closed_form(args) -> int:
    try:
        from . import symbolic
    except ImportError as exc:
        raise CliError(f'closed-form: {exc}') from None
    model = _model_of(args)
    quantities = [q.strip() for q in args.quantities.split(',') if q.strip()]
    bad = [q for q in quantities if q not in symbolic.QUANTITIES]
    if bad:
        raise CliError(f'--quantities: unknown {bad} (choose from {list(symbolic.QUANTITIES)})')
    simplify = None if args.simplify == 'auto' else args.simplify == 'yes'
    t0 = time.monotonic()
    try:
        cf = symbolic.closed_form(
            model, parameters='numeric' if args.numeric else 'symbols', simplify=simplify
        )
        extra = []
        if args.cartesian:
            mx, vx, gx = cf.cartesian(form=args.form, frame=args.frame, rows=_rows(args.cartesian))
            extra = [('M_X', 'M_X', mx), ('V_X', 'V_X', vx), ('G_X', 'G_X', gx)]
        if args.python:
            if args.cartesian:
                raise CliError(
                    '--python: exports the joint-space functions only; drop --cartesian'
                )
            text = cf.python_source(quantities)
        elif args.latex:
            text = cf.latex(quantities, extra)
        else:
            text = cf.text(quantities, extra)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.out:
        Path(args.out).write_text(text)
        print(f'wrote {args.out} ({time.monotonic() - t0:.1f} s)', file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


# ---------------------------------------------------------------------------- excitation
def cmd_excitation(args) -> int:
    from .identification.excitation import excitation_trajectory
    from .trajectory_io import Trajectory
    from .trajectory_io import write_trajectory

    model = _model_of(args)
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


def _add_excitation(sub) -> None:
    s = sub.add_parser(
        'excitation', help='an excitation trajectory CSV to record identification data with'
    )
    _config_arguments(s)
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


# ---------------------------------------------------------------------------- identify
def _fit_table(model, result, held, validate: float) -> str:
    """Per joint: RMS and NRMSE on the fit part and on the held-out part."""
    beta = result.base
    head = f"{'joint':<16} {'RMS fit':>10} {'NRMSE fit':>10}"
    if held.count:
        head += f" {'RMS held-out':>13} {'NRMSE held-out':>15}"
    lines = [head]
    held_rms, held_nrmse = (held.rms(beta), held.nrmse(beta)) if held.count else (None, None)
    for i, name in enumerate(model.joint_names):
        unit = 'N' if model.joints[i].is_prismatic else 'N·m'
        row = f'{name:<16} {result.rms[i]:>10.4g} {100 * result.nrmse[i]:>8.3f} %'
        if held.count:
            row += f' {held_rms[i]:>13.4g} {100 * held_nrmse[i]:>13.3f} %'
        lines.append(f'{row}  [{unit}]')
    held_text = f', {held.count} held out (last {100 * validate:g} % of each recording)'
    lines.append(
        f'{result.samples} samples fitted'
        + (held_text if held.count else '')
        + '; NRMSE = RMS residual / range of the measured effort'
    )
    return '\n'.join(lines)


def _parameter_table(result) -> str:
    """Each base parameter: value, standard error, relative error, then its full name."""
    lines = [f"{'value':>13} {'std. error':>11} {'rel.':>8}  base parameter"]
    for name, value, std in zip(result.names, result.base, result.std):
        rel = f'{100 * std / abs(value):.2g} %' if value != 0.0 else '-'
        lines.append(f'{value:>13.6g} {std:>11.3g} {rel:>8}  {name}')
    return '\n'.join(lines)


def _identified_header(args, result, held) -> str:
    data = ', '.join(Path(d).name for d in args.data)
    text = (
        f'identified by newton_euler identify ({result.method}) from {data}: '
        f'{result.samples} samples, cond(Y_b) {result.condition_number:.4g}'
    )
    if held.count:
        nrmse = ', '.join(f'{100 * v:.2f}' for v in held.nrmse(result.base))
        text += f'\nheld-out NRMSE per joint [%]: {nrmse}'
    return text


def _identified(args, prior):
    """
    Identify the model of the data for ``prior``.

    ``(base, reduction, recordings, bag statistics, result)`` of the data for ``prior``.
    """
    from .identification import base_parameters
    from .identification import identify_from_normal_equations
    from .identification import streaming
    from .identification.mapreduce import MapReduceError
    from .identification.mapreduce import start_workers
    from .identification.sources import SourceError

    progress = None if args.quiet else streaming.progress_printer('identify: reading')
    if args.workers > 0 and args.scheduler is None:
        start_workers()  # warms up while this process computes the base parameters
    try:
        base = base_parameters(
            prior, friction=not args.no_friction, armature=not args.no_armature
        )
        reduction, recordings, stats = streaming.reduce_recordings(
            prior,
            base,
            args.data,
            validate=args.validate,
            topic=args.topic,
            cutoff=args.cutoff,
            chunk_size=args.chunk,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=progress,
        )
        result = identify_from_normal_equations(
            prior, reduction.fit, base, method=args.method, prior_weight=args.prior_weight
        )
    except ImportError as exc:
        raise CliError(
            f"identify needs the optional extra 'identification' (scipy, cvxpy, clarabel): {exc}"
        ) from None
    except (SourceError, MapReduceError, ValueError) as exc:
        raise CliError(str(exc)) from None
    return base, reduction, recordings, stats, result


def _report_bags(stats) -> None:
    for path, bag in stats.items():
        if bag.rejected or bag.out_of_order:
            print(
                f'{Path(path).name}: {bag.messages} messages, rejected {dict(bag.rejected)}, '
                f'{bag.out_of_order} samples out of time order dropped',
                file=sys.stderr,
            )


def cmd_identify(args) -> int:
    from .identification.params_file import write_params_file

    prior = _model_of(args)
    if args.plot:
        if not args.validate > 0.0:
            raise CliError('--plot shows the held-out part: give --validate > 0')
        try:
            from . import plotting
        except ImportError as exc:
            raise CliError(f'--plot: {exc}') from None
    base, reduction, recordings, stats, result = _identified(args, prior)
    _report_bags(stats)
    print(_fit_table(prior, result, reduction.held_out, args.validate))
    print(f'condition number of the base regressor: {result.condition_number:.4g}')
    print(_parameter_table(result))
    if result.model is None:
        raise CliError(
            f'the estimate has no physical model ({result.model_error}); try --method consistent'
        )
    header = _identified_header(args, result, reduction.held_out)
    write_params_file(args.out, result.model, header=header)
    print(f'wrote {args.out}', file=sys.stderr)
    if args.plot:
        _plot_held_out(args, prior, base, result, recordings, reduction.held_out, plotting)
    return 0


def _plot_held_out(args, prior, base, result, recordings, held, plotting) -> None:
    from .identification import streaming

    t, measured, predicted = streaming.held_out_prediction(
        prior,
        base,
        result.base,
        recordings,
        held.count,
        topic=args.topic,
        cutoff=args.cutoff,
        chunk_size=args.chunk,
    )
    fig = plotting.plot_fit(
        t,
        measured,
        predicted,
        prior.joint_names,
        joint_types=prior.joint_types,
        nrmse=held.nrmse(result.base),
        title=f'{prior.name}: identified ({result.method}) on the held-out data',
    )
    plotting.save_figure(fig, args.plot)
    print(f'wrote {args.plot}', file=sys.stderr)


def _add_identify(sub) -> None:
    from .identification.sources import DEFAULT_CHUNK
    from .identification.sources import DEFAULT_TOPIC

    s = sub.add_parser(
        'identify', help="identify the model's dynamic parameters from measured effort"
    )
    _config_arguments(s)
    s.add_argument(
        '--data',
        required=True,
        nargs='+',
        help='CSV (t, q_/qd_/qdd_/effort_<joint>) or rosbag2 (folder, .mcap, .db3) files',
    )
    s.add_argument(
        '--topic', default=DEFAULT_TOPIC, help=f'JointState topic of bags ({DEFAULT_TOPIC})'
    )
    s.add_argument(
        '--method',
        choices=('ols', 'wls', 'consistent'),
        default='consistent',
        help='consistent (default: every link a physical body, so the params file loads), '
        'ols or wls (their estimate may have no physical model)',
    )
    s.add_argument(
        '--validate',
        type=float,
        default=0.2,
        help='held-out last fraction of each recording (default 0.2; 0: none)',
    )
    s.add_argument('--out', required=True, help='params file of the identified model to write')
    s.add_argument('--plot', help='PNG: measured vs predicted effort on the held-out part')
    # one worker process by default, not this process: a worker has one BLAS thread, and the
    # reduction of 1 h of 1 kHz Panda data took 159 s (203 s CPU) with OpenBLAS's default
    # threads in one process against 70 s (69 s CPU) with one thread (2 shared cores)
    s.add_argument(
        '--workers',
        type=int,
        default=1,
        help='worker processes, one BLAS thread each (default 1; 0: in this process)',
    )
    s.add_argument('--scheduler', help='Dask scheduler address (runs the chunks on the cluster)')
    s.add_argument(
        '--cutoff', type=float, help='[Hz] low-pass cutoff for data without qd/qdd columns'
    )
    s.add_argument(
        '--prior-weight', type=float, default=0.0, help='consistent: pull towards the prior'
    )
    s.add_argument('--no-friction', action='store_true', help='keep the prior friction')
    s.add_argument('--no-armature', action='store_true', help='keep the prior armature')
    s.add_argument(
        '--chunk', type=int, default=DEFAULT_CHUNK, help=f'samples per chunk ({DEFAULT_CHUNK})'
    )
    s.add_argument('--quiet', action='store_true', help='no progress on stderr')
    s.set_defaults(func=cmd_identify)


# ---------------------------------------------------------------------------- measured effort
def _effort_data(args, model):
    """
    Load the measured effort data of ``--data``.

    ``(t, q, qd, effort)`` of ``--data`` (CSV with ``effort_<joint>`` or rosbag2), all
    chunks joined; ``qd`` differentiated from ``q`` when the data has none.
    """
    from .identification.sources import data_chunks
    from .identification.sources import SourceError
    from .trajectory_io import differentiate

    try:
        chunks = list(data_chunks(args.data, model.joint_names, topic=args.topic))
    except (SourceError, OSError) as exc:
        raise CliError(f'--data {args.data}: {exc}') from None
    if not chunks or not sum(len(c) for c in chunks):
        raise CliError(f'--data {args.data}: no samples with effort for every model joint')
    t = np.concatenate([c.t for c in chunks])
    q = np.concatenate([c.q for c in chunks])
    effort = np.concatenate([c.effort for c in chunks])
    if any(c.qd is None for c in chunks):
        qd = differentiate(t, q)
    else:
        qd = np.concatenate([c.qd for c in chunks])
    if not np.all(np.diff(t) > 0.0):
        raise CliError(f'--data {args.data}: times must increase strictly')
    return t, q, qd, effort


def cmd_external_torque(args) -> int:
    """Replay recorded effort through the momentum observer (what the node publishes)."""
    from .external_torque import effort_thresholds
    from .external_torque import replay
    from .node.settings import SETTINGS_DEFAULTS
    from .trajectory_io import _write_csv

    model = load_model(args.config)
    t, q, qd, effort = _effort_data(args, model)
    try:  # the node's rules: bound, resets, hysteresis (external_torque.replay)
        run = replay(
            model, t, q, qd, effort, gain=args.gain, thresholds=args.threshold or (),
            damping=args.damping, state_timeout=SETTINGS_DEFAULTS['state_timeout'],
            output_limit=SETTINGS_DEFAULTS['output_limit'],
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if not len(run.time):
        raise CliError(f'--data {args.data}: no estimate ({run.resets} resets: {run.reasons})')
    t, r, wrench, collision = run.time, run.residual, run.wrench, run.collision
    thresholds = effort_thresholds(model, args.threshold or ())
    names = list(model.joint_names)
    header = ['t'] + [f'r_{j}' for j in names]
    header += ['f_x', 'f_y', 'f_z', 'n_x', 'n_y', 'n_z', 'collision']
    _write_csv(args.out, header, np.column_stack([t, r, wrench, collision]))
    peak = np.abs(r).max(axis=0)
    resets = f'; {run.resets} resets ({"; ".join(run.reasons)})' if run.resets else ''
    print(
        f'{run.samples} samples, {len(t)} estimates, {t[-1] - t[0]:.3g} s; peak |r| '
        + ', '.join(f'{j} {x:.3g}' for j, x in zip(names, peak))
        + f'; collision in {int(collision.sum())} samples{resets}; wrote {args.out}',
        file=sys.stderr,
    )
    if args.plot:
        try:
            from . import plotting
        except ImportError as exc:
            raise CliError(f'--plot: {exc}') from None
        fig = plotting.plot_torques(
            t,
            {'total': r},
            names,
            joint_types=model.joint_types,
            limits=thresholds,
            title=f'{model.name}: external torque r (limits: collision thresholds)',
        )
        plotting.save_figure(fig, args.plot)
        print(f'wrote {args.plot}', file=sys.stderr)
    return 0


def cmd_identify_payload(args) -> int:
    """Payload from recorded effort: the values, standard errors and ``payload.*`` YAML."""
    from .identification.payload import identify_payload
    from .identification.payload import PayloadError
    from .identification.payload import payload_parameters

    model = load_model(args.config)
    t, q, qd, effort = _effort_data(args, model)
    qdd = np.gradient(qd, t, axis=0)
    samples = {'t': t, 'q': q, 'qd': qd, 'qdd': qdd, 'effort': effort}
    inertia = {'auto': 'auto', 'yes': True, 'no': False}[args.inertia]
    try:
        est = identify_payload(model, samples, inertia=inertia)
    except PayloadError as exc:
        cond = exc.condition_number
        raise CliError(f'payload not determined: {exc} (condition number {cond:.3g})') from None
    print(est.summary(), file=sys.stderr)
    params = payload_parameters(est)
    print('payload:')
    print(f"  mass: {params['payload.mass']!r}")
    print(f"  com: {params['payload.com']!r}")
    print(f"  inertia: {params['payload.inertia']!r}")
    return 0


def _add_effort(sub) -> None:
    from .identification.sources import DEFAULT_TOPIC

    data = {
        'required': True,
        'help': 'CSV (t, q_<joint>[, qd_<joint>], effort_<joint>) or rosbag2 '
        '(folder, .mcap, .db3)',
    }
    topic = {'default': DEFAULT_TOPIC, 'help': f'JointState topic of bags ({DEFAULT_TOPIC})'}
    s = sub.add_parser(
        'external-torque', help='external torques, tip wrench and collision from recorded effort'
    )
    s.add_argument('--config', required=True, help='params file path or shipped robot name')
    s.add_argument('--data', **data)
    s.add_argument('--topic', **topic)
    s.add_argument('--out', required=True, help='CSV to write (t, r_<joint>, f_*, n_*, collision)')
    s.add_argument('--plot', help='PNG of r per joint')
    s.add_argument('--gain', type=float, default=50.0, help='[1/s] observer gain (default 50)')
    s.add_argument(
        '--threshold', type=float, nargs='+', help='collision thresholds per joint (model order)'
    )
    s.add_argument(
        '--damping', type=float, default=0.005, help='[m] wrench damping (default 0.005)'
    )
    s.set_defaults(func=cmd_external_torque)
    s = sub.add_parser('identify-payload', help='payload mass, COM and inertia from effort')
    s.add_argument('--config', required=True, help='params file path or shipped robot name')
    s.add_argument('--data', **data)
    s.add_argument('--topic', **topic)
    s.add_argument(
        '--inertia',
        choices=('auto', 'yes', 'no'),
        default='auto',
        help='estimate the inertia: auto (when the motion excites it), yes, no',
    )
    s.set_defaults(func=cmd_identify_payload)


# ---------------------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='newton_euler', description='Offline Newton-Euler dynamics tools (ROS-free).'
    )
    p.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = p.add_subparsers(dest='command', required=True, metavar='COMMAND')

    s = sub.add_parser('info', help='dof, masses, limits, warnings, M at home, JIT status')
    _config_arguments(s)
    s.add_argument('--json', action='store_true', help='machine-readable output')
    s.set_defaults(func=cmd_info)

    s = sub.add_parser(
        'example-trajectory', help='write a demo trajectory CSV (out-and-back minimum-jerk)'
    )
    _config_arguments(s)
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
    _config_arguments(s)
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
    _config_arguments(s)
    s.add_argument('--trajectory', required=True, help='JointTrajectory YAML')
    s.add_argument('--out', help='YAML to write (default: stdout)')
    s.set_defaults(func=cmd_annotate)

    s = sub.add_parser('closed-form', help='closed-form equations of motion (sympy)')
    _config_arguments(s)
    fmt = s.add_mutually_exclusive_group()
    fmt.add_argument('--latex', action='store_true', help='LaTeX align* output')
    fmt.add_argument(
        '--python', action='store_true', help='a Python module evaluating the closed form'
    )
    s.add_argument(
        '--quantities',
        default='tau,M,V,G,B,C',
        help='comma-separated subset of tau,M,V,G,B,C,F (default tau,M,V,G,B,C)',
    )
    s.add_argument(
        '--numeric',
        action='store_true',
        help="keep the config's numbers instead of parameter symbols",
    )
    s.add_argument(
        '--simplify',
        choices=('auto', 'yes', 'no'),
        default='auto',
        help='trig simplification (auto: only for dof <= 3)',
    )
    s.add_argument(
        '--cartesian', metavar='AXES', help='also M_X, V_X, G_X for task axes, e.g. x,y (dof <= 3)'
    )
    s.add_argument(
        '--form',
        choices=('force', 'torque'),
        default='force',
        help='Cartesian form (default force)',
    )
    s.add_argument(
        '--frame', choices=('tool', 'base'), default='tool', help='Cartesian frame (default tool)'
    )
    s.add_argument('--out', help='file to write instead of stdout')
    s.set_defaults(func=cmd_closed_form)
    _add_excitation(sub)
    _add_identify(sub)
    _add_effort(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except CliError as exc:
        _err(str(exc))
        return EXIT_INPUT
    except KeyboardInterrupt:
        _err('interrupted')
        return 130


if __name__ == '__main__':
    sys.exit(main())
