"""``newton_euler external-torque`` and ``identify-payload``: replays of recorded effort."""

from __future__ import annotations

import sys

import numpy as np

from .common import CliError
from .common import config_arguments
from .common import model_of
from .outputs import atomic_output


def _effort_data(args, model):
    """
    Load the measured effort data of ``--data``.

    ``(t, q, qd, effort)`` of ``--data`` (CSV with ``effort_<joint>`` or rosbag2), all
    chunks of :func:`_effort_stream` joined (its checks, its differentiated ``qd``).
    """
    parts = list(_effort_stream(args, model))
    return tuple(np.concatenate(arrays) for arrays in zip(*parts))


def _effort_stream(args, model, progress=None):
    """
    Yield the measured effort data of ``--data`` chunk by chunk: ``(t, q, qd, effort)``.

    ``qd`` differentiated from ``q`` when the data has none, with the same second-order
    differences as the whole array at once (the last sample held back to the next chunk,
    with two before it as context): memory of one chunk, whatever the length of the data.
    """
    from ..identification.sources import data_chunks
    from ..identification.sources import SourceError
    from ..identification.sources import time_span

    held, pending = None, 0  # the last samples (arrays), of which `pending` not given out
    read = 0
    try:
        if progress is not None:  # the span costs a read of the data's ends: only for progress
            first, last = time_span(args.data, model.joint_names, topic=args.topic)
        for chunk in data_chunks(args.data, model.joint_names, topic=args.topic):
            part = (chunk.t, chunk.q, chunk.qd, chunk.effort)
            read += len(chunk)
            held = part if held is None else _joined(held, part)
            pending += len(chunk)
            _check_time(args, held[0])
            ready = _with_velocity(held)
            if ready is not None and pending > 1:
                start = len(held[0]) - pending
                yield tuple(x[start:-1] for x in ready)
                pending = 1
            held = tuple(None if x is None else x[-(pending + 2):] for x in held)
            if progress is not None and last > first and len(chunk):
                progress(min((chunk.t[-1] - first) / (last - first), 1.0), read)
    except (SourceError, OSError) as exc:
        raise CliError(f'--data {args.data}: {exc}') from None
    if not pending:
        raise CliError(f'--data {args.data}: no samples with effort for every model joint')
    ready = _with_velocity(held)
    if ready is None:
        raise CliError(f'--data {args.data}: 3 samples or more are needed to differentiate q')
    yield tuple(x[-pending:] for x in ready)


def _joined(held, part):
    return tuple(
        None if a is None or b is None else np.concatenate([a, b]) for a, b in zip(held, part)
    )


def _check_time(args, t) -> None:
    if not np.all(np.diff(t) > 0.0):
        raise CliError(f'--data {args.data}: times must increase strictly')


def _with_velocity(samples):
    """``(t, q, qd, effort)`` with ``qd`` differentiated when missing; None below 3 samples."""
    from ..trajectory_io import differentiate

    t, q, qd, effort = samples
    if qd is None:
        if len(t) < 3:
            return None
        qd = differentiate(t, q)
    return t, q, qd, effort


def cmd_external_torque(args) -> int:
    """Replay recorded effort through the momentum observer, by the node's rules, streamed."""
    import csv

    from ..external_torque import ExternalTorqueMonitor
    from ..external_torque import plausibility_bound
    from ..external_torque import replay_chunk
    from ..external_torque import rows_as_arrays
    from ..identification.streaming import progress_printer
    from ..model import ModelError
    from ..node.settings import SETTINGS_DEFAULTS
    from ..trajectory_io import write_csv_rows

    model = model_of(args)
    _check_damping(args.damping)
    try:  # the node's rules: bound, resets, non-finite effort, hysteresis
        monitor = ExternalTorqueMonitor(
            model, args.gain, args.threshold or (), damping=args.damping,
            state_timeout=SETTINGS_DEFAULTS['state_timeout'],
        )
    except (ValueError, ModelError) as exc:
        raise CliError(str(exc)) from None
    bound = plausibility_bound(model, SETTINGS_DEFAULTS['output_limit'])
    names = list(model.joint_names)
    header = ['t'] + [f'r_{j}' for j in names]
    axes = ['f_x', 'f_y', 'f_z', 'n_x', 'n_y', 'n_z']
    if model.more_tips:  # a tree: every tip's wrench, <tip>.f_x ...
        axes = [f'{tip}.{a}' for tip in model.tips for a in axes]
    header += axes + ['collision']
    summary = _Summary(model.dof, keep=bool(args.plot))
    progress = progress_printer('external-torque: reading')
    reasons: list = []
    samples = collisions = 0
    with atomic_output('--out', args.out) as tmp, open(tmp, 'w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for t, q, qd, effort in _effort_stream(args, model, progress):
            samples += len(t)
            rows = replay_chunk(monitor, bound, t, q, qd, effort, reasons)
            if rows:
                t, r, wrench, collision = rows_as_arrays(rows, model.dof)
                write_csv_rows(writer, np.column_stack([t, r, wrench, collision]))
                summary.add(t, r)
                collisions += int(collision.sum())
        if not summary.count:
            raise CliError(
                f'--data {args.data}: no estimate ({monitor.resets} resets: {reasons})'
            )
    resets = f'; {monitor.resets} resets ({"; ".join(reasons)})' if monitor.resets else ''
    print(
        f'{samples} samples, {summary.count} estimates, {summary.last - summary.first:.3g} s; '
        'peak |r| ' + ', '.join(f'{j} {x:.3g}' for j, x in zip(names, summary.peak))
        + f'; collision in {collisions} samples{resets}; wrote {args.out}',
        file=sys.stderr,
    )
    if args.plot:
        _plot_r(args, model, summary, monitor.thresholds)
    return 0


def _check_damping(damping: float) -> None:
    if not (np.isfinite(damping) and damping >= 0.0):
        raise CliError(f'--damping: expected a finite value >= 0 [m], got {damping}')


class _Summary:
    """Samples, time span and peak ``|r|`` of a stream; with ``keep``, ``t`` and ``r``."""

    def __init__(self, n: int, *, keep: bool):
        self.count, self.first, self.last = 0, 0.0, 0.0
        self.peak = np.zeros(n)
        self.parts = [] if keep else None

    def add(self, t, r) -> None:
        if self.count == 0:
            self.first = float(t[0])
        self.count += len(t)
        self.last = float(t[-1])
        self.peak = np.maximum(self.peak, np.abs(r).max(axis=0))
        if self.parts is not None:
            self.parts.append((t, r))


def _plot_r(args, model, summary, thresholds) -> None:
    try:
        from .. import plotting
    except ImportError as exc:
        raise CliError(f'--plot: {exc}') from None
    t = np.concatenate([p[0] for p in summary.parts])
    r = np.concatenate([p[1] for p in summary.parts])
    fig = plotting.plot_torques(
        t,
        {'total': r},
        list(model.joint_names),
        joint_types=model.joint_types,
        limits=thresholds,
        title=f'{model.name}: external torque r (limits: collision thresholds)',
    )
    with atomic_output('--plot', args.plot) as tmp:
        plotting.save_figure(fig, tmp)
    print(f'wrote {args.plot}', file=sys.stderr)


def cmd_identify_payload(args) -> int:
    """Payload from recorded effort: the values, standard errors and ``payload.*`` YAML."""
    from ..identification.payload import identify_payload
    from ..identification.payload import PayloadError
    from ..identification.payload import payload_parameters
    from ..model import ModelError

    model = model_of(args)
    t, q, qd, effort = _effort_data(args, model)
    qdd = np.gradient(qd, t, axis=0)
    samples = {'t': t, 'q': q, 'qd': qd, 'qdd': qdd, 'effort': effort}
    inertia = {'auto': 'auto', 'yes': True, 'no': False}[args.inertia]
    try:
        est = identify_payload(model, samples, inertia=inertia, tip=args.payload_link)
    except ModelError as exc:  # a tree's tip not named, or not one of its tips
        raise CliError(f'--payload-link: {exc}') from None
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


def add_parser(sub) -> None:
    from ..external_torque import DEFAULT_DAMPING
    from ..external_torque import DEFAULT_GAIN
    from ..identification.sources import DEFAULT_TOPIC

    data = {
        'required': True,
        'help': 'CSV (t, q_<joint>[, qd_<joint>], effort_<joint>) or rosbag2 '
        '(folder, .mcap, .db3)',
    }
    topic = {'default': DEFAULT_TOPIC, 'help': f'JointState topic of bags ({DEFAULT_TOPIC})'}
    s = sub.add_parser(
        'external-torque', help='external torques, tip wrench and collision from recorded effort'
    )
    config_arguments(s)
    s.add_argument('--data', **data)
    s.add_argument('--topic', **topic)
    s.add_argument(
        '--out', required=True,
        help='CSV to write (t, r_<joint>, f_*, n_*, collision; a tree: <tip>.f_* ... per tip)',
    )
    s.add_argument('--plot', help='PNG of r per joint')
    s.add_argument(
        '--gain', type=float, default=DEFAULT_GAIN, help=f'[1/s] observer gain ({DEFAULT_GAIN:g})'
    )
    s.add_argument(
        '--threshold', type=float, nargs='+', help='collision thresholds per joint (model order)'
    )
    s.add_argument(
        '--damping', type=float, default=DEFAULT_DAMPING,
        help=f'[m] wrench damping ({DEFAULT_DAMPING:g})',
    )
    s.set_defaults(func=cmd_external_torque)
    s = sub.add_parser('identify-payload', help='payload mass, COM and inertia from effort')
    config_arguments(s)
    s.add_argument('--data', **data)
    s.add_argument('--topic', **topic)
    s.add_argument(
        '--inertia',
        choices=('auto', 'yes', 'no'),
        default='auto',
        help='estimate the inertia: auto (when the motion excites it), yes, no',
    )
    s.add_argument(
        '--payload-link', help='the tip carrying the payload (a tree: one of --tip; default: '
        'the only tip)',
    )
    s.set_defaults(func=cmd_identify_payload)
