"""Section "Machine": CPU, library versions, load at the start."""

from __future__ import annotations

import os
from pathlib import Path
import platform
import time

import numpy as np

from .report import Report
from .timing import load_avg


def section_machine(rep: Report):
    import numba
    import pinocchio as pin

    cpu = 'unknown'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import PyKDL  # noqa: F401

        kdl = 'PyKDL (Debian python3-pykdl)'
    except ImportError:
        kdl = 'not available'
    rep.add(
        '## Machine',
        '',
        f'- CPU: {cpu}, {os.cpu_count()} logical cores; {platform.system()} {platform.release()}',
        f'- Python {platform.python_version()}, numpy {np.__version__}, numba '
        f'{numba.__version__}, '
        f'Pinocchio {pin.__version__}, KDL: {kdl}',
        f"- OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}; "
        f'load average at start (1/5/15 min): {load_avg()}',
        f"- date: {time.strftime('%Y-%m-%d %H:%M:%S %Z')}",
        '',
    )
