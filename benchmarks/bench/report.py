"""The report being written: lines, the targets table, and how paths are shown."""

from __future__ import annotations

from pathlib import Path

from . import ROOT


class Report:

    def __init__(self):
        self.lines: list[str] = []
        self.targets: list[tuple] = []  # (target, measured, limit, pass)

    def add(self, *lines):
        for line in lines:
            self.lines.append(line)
            print(line, flush=True)

    def target(self, name, measured, limit, ok):
        self.targets.append(
            (name, measured, limit, 'PASS' if ok else ('n/a' if ok is None else 'FAIL'))
        )


def table(header, rows) -> list[str]:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '|'.join('---' for _ in header) + '|']
    lines += ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows]
    return lines


def shown_path(path) -> str:
    """
    Return ``path`` as shown in the report.

    ``path`` for the report: relative to the repository, else only the NUMBA_CACHE_DIR
    variable (no absolute path of this machine in the committed results).
    """
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return '$NUMBA_CACHE_DIR'
