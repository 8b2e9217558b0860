"""
Output files of the ``newton_euler`` commands: checked before any work, written atomically.

Before a command starts, every output (``--out``, ``--plot``) is refused, with the option and
the reason, when it is also an input (``--data``, ``--trajectory``), exists and ``--force`` is
not given, is not a regular file (a directory, ``/dev/full``), or its folder is missing, is a
file, or is not writable. An output is written to a temporary file in its own folder and
renamed over the target only once complete, so a full disk, an error or a kill never leaves
a truncated or partial file at the target's name (nor replaces the old one).
"""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
import tempfile

from .common import CliError

__all__ = ['add_force_options', 'atomic_output', 'check_outputs', 'OUTPUT_OPTIONS']

#: ``(argparse dest, option)`` of the outputs
OUTPUT_OPTIONS = (('out', '--out'), ('plot', '--plot'))
#: ``(argparse dest, option)`` of the inputs an output must not replace
INPUT_OPTIONS = (('data', '--data'), ('trajectory', '--trajectory'))


def add_force_options(subparsers) -> None:
    """Give every subcommand with an output a ``--force`` (replace an existing file)."""
    for parser in subparsers.choices.values():
        dests = {action.dest for action in parser._actions}
        if dests & {dest for dest, _ in OUTPUT_OPTIONS}:
            parser.add_argument(
                '--force', action='store_true', help='replace an existing output file'
            )


def _inputs(args) -> list[tuple[str, str]]:
    found = []
    for dest, option in INPUT_OPTIONS:
        value = getattr(args, dest, None)
        for path in [value] if isinstance(value, str) else value or ():
            found.append((option, path))
    return found


def check_outputs(args) -> None:
    """Raise :class:`CliError` for an output of ``args`` that must not be written (see above)."""
    force = bool(getattr(args, 'force', False))
    for dest, option in OUTPUT_OPTIONS:
        path = getattr(args, dest, None)
        if path:
            check_output(option, path, _inputs(args), force=force)


def check_output(option: str, path: str, inputs, *, force: bool) -> None:
    """Refuse ``path`` as the output of ``option`` (module docstring), before any work."""
    target = Path(path)
    for input_option, source in inputs:
        if _same_file(target, Path(source)):
            raise CliError(f'{option} {path}: is also the input {input_option}; write elsewhere')
    if target.is_dir():
        raise CliError(f'{option} {path}: is a directory')
    if target.exists() or target.is_symlink():
        if not target.is_file():
            raise CliError(f'{option} {path}: not a regular file')
        if not force:
            raise CliError(f'{option} {path}: exists; add --force to replace it')
    parent = target.parent
    for folder in [parent, *parent.parents]:
        if folder.exists() and not folder.is_dir():
            raise CliError(f'{option} {path}: {folder} is a file, not a folder')
    if not parent.is_dir():
        raise CliError(f'{option} {path}: no such folder {parent}')
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CliError(f'{option} {path}: folder {parent} is not writable')


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


@contextmanager
def atomic_output(option: str, path: str):
    """
    Yield a temporary path beside ``path``; rename it to ``path`` when the block completes.

    The temporary name keeps the suffix (matplotlib picks the format from it). An ``OSError``
    while writing (e.g. a full disk) becomes a :class:`CliError` naming ``option``; on any
    failure the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(
            dir=target.parent, prefix=f'.{target.name}.', suffix=target.suffix or '.tmp'
        )
    except OSError as exc:
        raise CliError(f'{option} {path}: {exc.strerror or exc}') from None
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would hide the result from others
        os.replace(tmp, target)
    except OSError as exc:
        raise CliError(f'{option} {path}: {exc.strerror or exc}') from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
