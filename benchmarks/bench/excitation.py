"""Section "excitation": ``newton_euler excitation --config panda`` with its defaults."""

from __future__ import annotations

import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile
import time

from .report import Report

#: the target [s] (on a 2-core machine)
LIMIT_S = 10.0
ROW = 'excitation --config panda (defaults: 10 s at 100 Hz), CPU time'
#: the cases: label, and whether the kernel cache starts empty
CASES = (('warm kernel cache', False), ('empty kernel cache (first run after an install)', True))


def run_excitation(cold: bool) -> dict:
    """Run the CLI in a fresh interpreter; its CPU and wall seconds and condition number."""
    out_dir = Path(tempfile.mkdtemp(prefix='ne_exc_'))
    env = dict(os.environ)
    if cold:
        env['NUMBA_CACHE_DIR'] = str(out_dir / 'numba')
    cmd = [sys.executable, '-m', 'newton_euler_ros.cli', 'excitation', '--config', 'panda',
           '--out', str(out_dir / 'excitation.csv')]
    try:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                cwd=str(out_dir), text=True, env=env)
        text = proc.stdout.read()
        _, status, usage = os.wait4(proc.pid, 0)  # this child's own CPU time
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
    m = re.search(r'condition number of the base regressor ([0-9.e+]+)', text)
    return {
        'rc': proc.returncode,
        'cpu': usage.ru_utime + usage.ru_stime,
        'wall': wall,
        'cond': float(m.group(1)) if m else None,
        'tail': text.strip().splitlines()[-1][:200] if text.strip() else '',
    }


def section_excitation(rep: Report) -> None:
    rep.add('## Excitation design (`newton_euler excitation --config panda`, defaults)', '')
    for label, cold in CASES:
        r = run_excitation(cold)
        row = f'{ROW}, {label}'
        if r['rc'] != 0 or r['cond'] is None:
            rep.add(f"{label}: failed (exit {r['rc']}): {r['tail']}", '')
            rep.target(row, 'error', f'<= {LIMIT_S:g} s', None)
            continue
        rep.add(
            f"{label}: CPU time {r['cpu']:.1f} s (user + system of the process, `wait4`), "
            f"wall {r['wall']:.1f} s, condition number of the base regressor {r['cond']:.2f}.",
            '',
        )
        rep.target(row, f"{r['cpu']:.1f} s (wall {r['wall']:.1f} s; condition number "
                   f"{r['cond']:.2f})", f'<= {LIMIT_S:g} s', r['cpu'] <= LIMIT_S)
    rep.add('The target is judged on CPU time: on this shared machine the wall time is mostly '
            'waiting for a core.', '')
