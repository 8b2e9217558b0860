"""``newton_euler identify``: the model's dynamic parameters from measured effort."""

from __future__ import annotations

from pathlib import Path
import sys

from .common import CliError
from .common import config_arguments
from .common import model_of
from .outputs import atomic_output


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
    from ..identification import base_parameters
    from ..identification import identify_from_normal_equations
    from ..identification import streaming
    from ..identification.mapreduce import MapReduceError
    from ..identification.mapreduce import start_workers
    from ..identification.sources import SourceError

    progress = None if args.quiet else streaming.progress_printer('identify: reading')
    if not args.quiet:  # the first progress line can take seconds (workers, compiled kernels)
        where = 'this process' if args.workers == 0 else f'{args.workers} worker process(es)'
        print(
            f'identify: reading {len(args.data)} recording(s) in chunks of {args.chunk} '
            f'samples in {where}; progress every 2 s',
            file=sys.stderr,
            flush=True,
        )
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
    from ..identification.params_file import write_params_file

    prior = model_of(args)
    if args.plot:
        if not args.validate > 0.0:
            raise CliError('--plot shows the held-out part: give --validate > 0')
        try:
            from .. import plotting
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
    with atomic_output('--out', args.out) as tmp:
        write_params_file(tmp, result.model, header=header)
    print(f'wrote {args.out}', file=sys.stderr)
    if args.plot:
        _plot_held_out(args, prior, base, result, recordings, reduction.held_out, plotting)
    return 0


def _plot_held_out(args, prior, base, result, recordings, held, plotting) -> None:
    from ..identification import streaming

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
    with atomic_output('--plot', args.plot) as tmp:
        plotting.save_figure(fig, tmp)
    print(f'wrote {args.plot}', file=sys.stderr)


def add_parser(sub) -> None:
    from ..identification.sources import DEFAULT_CHUNK
    from ..identification.sources import DEFAULT_TOPIC

    s = sub.add_parser(
        'identify', help="identify the model's dynamic parameters from measured effort"
    )
    config_arguments(s)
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
