"""
Description files: a ``.urdf`` file's text, or a ``.xacro`` file expanded in a bounded child.

The node and the CLI read their robot's file through :func:`read_description_file`; errors
are ``ModelError("robot.description_file", ...)`` naming the file.
"""

from __future__ import annotations

from dataclasses import dataclass
import importlib.util
import math
from pathlib import Path
from typing import Mapping

from .model import ModelError

#: bytes of the child's stderr kept for the error message
_MESSAGE_BYTES = 2000
_FILE_KEY = 'robot.description_file'


def parse_xacro_args(items) -> dict[str, str]:
    """
    Turn ``['name:=value', ...]`` into ``{name: value}``.

    The xacro command-line form, as the node's ``robot.xacro_args``; :class:`ModelError` for
    a malformed item.
    """
    args = {}
    for item in items:
        name, sep, value = str(item).partition(':=')
        if not sep or not name.strip():
            raise ModelError('robot.xacro_args', f'expected name:=value, got {item!r}')
        args[name.strip()] = value
    return args


def read_description_file(
    path,
    xacro_args: Mapping[str, str] | None = None,
    *,
    limits: XacroLimits | None = None,
) -> str:
    """
    Read the URDF text of a ``.urdf`` file, or of an expanded ``.xacro`` file.

    A ``.xacro`` (``.urdf.xacro``) file is expanded by the ``xacro`` package with
    ``xacro_args`` (``$(arg name)``, literal strings) in a child process
    (:func:`expand_xacro`, bounded by ``limits``). Errors are
    ``ModelError("robot.description_file", ...)`` naming the file.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(_FILE_KEY, f'no such file: {str(p)!r}')
    if p.suffix != '.xacro':
        if xacro_args:
            raise ModelError('robot.xacro_args', f'given for {p.name}, which is not a .xacro file')
        try:
            return p.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(_FILE_KEY, f'cannot read {str(p)!r}: {exc}') from None
    return expand_xacro(p, xacro_args, limits or XacroLimits())


@dataclass(frozen=True)
class XacroLimits:
    """What one xacro expansion may cost before it is refused (:func:`expand_xacro`)."""

    #: [s] wall time of the child process; the 2-joint test arm takes 0.34-0.44 s (Python
    #: start and the xacro import included) on the shared 2-core test machine at load 10
    timeout: float = 30.0
    #: [bytes] address space of the child: an interpreter with xacro uses about 40 MB
    memory: int = 1 << 30
    #: [bytes] the expanded URDF (and the child's messages); 64 MiB is about 500,000 links
    output: int = 64 << 20
    #: macro expansions: a real arm's xacro expands a few hundred; xacro's cost per expansion
    #: grows with the document, 20,000 took 5.3 s on the shared 2-core test machine
    macro_calls: int = 20_000


def expand_xacro(path, xacro_args: Mapping[str, str] | None, limits: XacroLimits) -> str:
    """
    Expand a xacro file in a child process (``newton_euler_ros/xacro_child.py``).

    A xacro file is code, run with the rights of this process: only a file the operator
    chose may be given (the node takes it from its command line or params file only). The
    child keeps a runaway file from taking the caller with it: it is killed after
    ``limits.timeout``, its memory and output are bounded, and it refuses includes from
    outside the file's folder (and the ROS packages' share folders), recursive includes and
    more than ``limits.macro_calls`` macro expansions. ``xacro_args`` values are handed to
    xacro as literal strings. Raises ``ModelError("robot.description_file", ...)``.
    """
    import subprocess
    import sys
    import tempfile

    p = Path(path)
    where = str(p)
    if importlib.util.find_spec('xacro') is None:  # the child needs it: say so in one line
        raise ModelError(_FILE_KEY, f'{p.name}: install the xacro package to expand it')
    items = [f'{k}:={v}' for k, v in (xacro_args or {}).items()]
    with tempfile.TemporaryDirectory(prefix='xacro-') as tmp:
        out, err = Path(tmp) / 'urdf', Path(tmp) / 'stderr'
        # -P (3.11+): the package folder does not go on the child's sys.path (its model.py,
        # urdf.py, ... would shadow modules of the same name)
        isolated = ['-P'] if sys.version_info >= (3, 11) else []
        command = [sys.executable, *isolated, str(Path(__file__).with_name('xacro_child.py')),
                   str(p.resolve()), str(out), str(limits.macro_calls), str(limits.output),
                   str(limits.memory), str(math.ceil(limits.timeout) + 1), *items]
        with open(err, 'wb') as stderr:
            try:
                done = subprocess.run(
                    command, stdin=subprocess.DEVNULL, stdout=stderr, stderr=stderr,
                    timeout=limits.timeout, start_new_session=True, check=False,
                )
            except subprocess.TimeoutExpired:
                raise ModelError(
                    _FILE_KEY,
                    f'{where!r}: xacro expansion took longer than {limits.timeout:g} s: refused '
                    '(a macro that expands without bound?)',
                ) from None
        if done.returncode != 0:
            raise ModelError(_FILE_KEY, f'{where!r}: {child_failure(err, done.returncode)}')
        if out.stat().st_size > limits.output:  # the child checks it: a second guard
            raise ModelError(
                _FILE_KEY, f'{where!r}: the expanded URDF exceeds {limits.output} bytes: refused'
            )
        return out.read_text(encoding='utf-8')


def child_failure(err: Path, returncode: int) -> str:
    """Say why the child failed: its last message (bounded), or what killed it."""
    import signal

    with open(err, 'rb') as f:
        f.seek(max(0, err.stat().st_size - _MESSAGE_BYTES))
        lines = f.read().decode('utf-8', 'replace').strip().splitlines()
    if returncode < 0:
        name = signal.Signals(-returncode).name
        why = {'SIGXCPU': 'CPU time limit', 'SIGXFSZ': 'output size limit',
               'SIGKILL': 'killed'}.get(name, name)
        return f'xacro expansion stopped ({why}): refused'
    if lines and 'MemoryError' in lines[-1]:
        return 'xacro expansion ran out of its memory limit: refused'
    return lines[-1] if lines else f'xacro exited with code {returncode}'
