"""``newton_euler external-torque`` and ``identify-payload``: replays of recorded effort."""

from __future__ import annotations

import sys

import numpy as np

from .common import CliError
from .common import load_model


def _effort_data(args, model):
    """
    Load the measured effort data of ``--data``.

    ``(t, q, qd, effort)`` of ``--data`` (CSV with ``effort_<joint>`` or rosbag2), all
    chunks joined; ``qd`` differentiated from ``q`` when the data has none.
    """
    from ..identification.sources import data_chunks
    from ..identification.sources import SourceError
    from ..trajectory_io import differentiate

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
    from ..node.effort import effort_thresholds
    from ..observer import external_wrench
    from ..observer import MomentumObserver
    from ..trajectory_io import _write_csv

    model = load_model(args.config)
    t, q, qd, effort = _effort_data(args, model)
    try:
        obs = MomentumObserver(model, args.gain)
        thresholds = effort_thresholds(model, args.threshold or ())
    except ValueError as exc:
        raise CliError(str(exc)) from None
    r = np.array([obs.update(*row).copy() for row in zip(t, q, qd, effort)])
    damping = args.damping
    wrench = np.array([external_wrench(model, qi, ri, damping=damping) for qi, ri in zip(q, r)])
    ratio = np.abs(r / thresholds).max(axis=1)
    collision = np.zeros(len(t))
    on = False
    for k, x in enumerate(ratio):  # the node's hysteresis: on above 1, off below 1/2
        on = x >= 0.5 if on else x > 1.0
        collision[k] = on
    names = list(model.joint_names)
    header = ['t'] + [f'r_{j}' for j in names]
    header += ['f_x', 'f_y', 'f_z', 'n_x', 'n_y', 'n_z', 'collision']
    _write_csv(args.out, header, np.column_stack([t, r, wrench, collision]))
    peak = np.abs(r).max(axis=0)
    print(
        f'{len(t)} samples, {t[-1] - t[0]:.3g} s; peak |r| '
        + ', '.join(f'{j} {x:.3g}' for j, x in zip(names, peak))
        + f'; collision in {int(collision.sum())} samples; wrote {args.out}',
        file=sys.stderr,
    )
    if args.plot:
        try:
            from .. import plotting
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
    from ..identification.payload import identify_payload
    from ..identification.payload import PayloadError
    from ..node.effort import payload_parameters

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


def add_parser(sub) -> None:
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
