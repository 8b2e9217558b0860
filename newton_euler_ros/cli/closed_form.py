"""``newton_euler closed-form``: closed-form equations of motion (sympy)."""

from __future__ import annotations

from pathlib import Path
import sys
import time

from .common import CliError
from .common import config_arguments
from .common import model_of
from .outputs import atomic_output

_AXES = {'x': 0, 'y': 1, 'z': 2, 'rx': 3, 'ry': 4, 'rz': 5}


def add_parser(sub) -> None:
    """Add ``closed-form``."""
    s = sub.add_parser('closed-form', help='closed-form equations of motion (sympy)')
    config_arguments(s)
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
        from .. import symbolic
    except ImportError as exc:
        raise CliError(f'closed-form: {exc}') from None
    model = model_of(args)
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
        with atomic_output('--out', args.out) as tmp:
            Path(tmp).write_text(text)
        print(f'wrote {args.out} ({time.monotonic() - t0:.1f} s)', file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
