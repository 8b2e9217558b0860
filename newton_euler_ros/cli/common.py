"""Shared parts of the ``newton_euler`` commands: exit codes, errors, ``--config``."""

from __future__ import annotations

from pathlib import Path
import sys

EXIT_LIMIT = 1
EXIT_INPUT = 2


class CliError(Exception):
    """Bad input: printed as ``newton_euler: error: ...``, exit code 2."""


def error(msg: str) -> None:
    print(f'newton_euler: error: {msg}', file=sys.stderr)


def load_model(config: str, *, root: str | None = None, tip=None, xacro_args=()):
    """
    Load a RobotModel from a params file, a shipped robot name, or a URDF/xacro file.

    URDF/xacro: the chain ``root`` -> ``tip``, or the tree to each tip of a list;
    ``xacro_args``: ``name:=value`` items.
    """
    from ..configs import config_path
    from ..model import ModelError
    from ..model import RobotModel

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
    from ..model import ModelError
    from ..model import RobotModel
    from ..urdf import parse_xacro_args

    if not root or not tip:
        raise CliError(f'--config {path}: a URDF/xacro file needs --root and --tip')
    try:
        return RobotModel.from_description_file(
            path, root, tip, xacro_args=parse_xacro_args(xacro_args)
        )
    except ModelError as exc:
        raise CliError(f'--config {path}: {exc}') from None


def config_arguments(parser) -> None:
    """Add ``--config`` (params file, shipped name, URDF/xacro) and its URDF options."""
    parser.add_argument(
        '--config',
        required=True,
        help='params file path, shipped robot name (planar_rr, puma560, panda, stanford) '
        'or .urdf/.xacro file (with --root, --tip); a .xacro file is code: it runs like a '
        'script with your rights, so give only files you trust',
    )
    parser.add_argument('--root', help='URDF/xacro --config: first link of the chain')
    parser.add_argument(
        '--tip', action='append',
        help='URDF/xacro --config: last link (tool frame); again for a tree (each tip link)',
    )
    parser.add_argument(
        '--xacro-arg', action='append', metavar='NAME:=VALUE', help='xacro argument'
    )


def model_of(args):
    tips = args.tip or []  # one --tip: a chain; several: the tree to each
    return load_model(
        args.config, root=args.root, tip=tips[0] if len(tips) == 1 else tips,
        xacro_args=args.xacro_arg or (),
    )
