"""Timing helpers: interleaved best-of rounds, medians, ratios, and a worker subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np

from . import HERE


def best_of(f, number: int, repeat: int = 3) -> float:
    """Seconds per call: best of ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def calibrate(f, target_s: float = 2e-3) -> int:
    """Return the calls per measurement so that one measurement takes about ``target_s``."""
    f()
    t = best_of(f, 10, 2)
    return max(1, int(target_s / max(t, 1e-9)))


def interleaved(cases: dict, rounds: int, target_s: float = 2e-3) -> dict:
    """``{name: [seconds per call, one per round]}``, the cases timed in turn every round."""
    numbers = {k: calibrate(f, target_s) for k, f in cases.items()}
    out = {k: [] for k in cases}
    for _ in range(rounds):
        for k, f in cases.items():
            out[k].append(best_of(f, numbers[k]))
    return out


def med(xs) -> float:
    return float(np.median(np.asarray(xs, dtype=float)))


def ratio(a, b) -> float:
    """Median of the per-round ratios ``a[i] / b[i]``."""
    return med(np.asarray(a) / np.asarray(b))


def us(x) -> str:
    return 'n/a' if x is None else f'{1e6 * x:.2f}'


def load_avg() -> str:
    try:
        return ' / '.join(f'{x:.2f}' for x in os.getloadavg())
    except OSError:
        return 'n/a'


def run_worker(
    mode: str,
    env_extra: dict | None = None,
    env_drop=(),
    timeout: float = 300.0,
    python_path=None,
    prefix=(),
    args=(),
) -> tuple[dict | None, float, str]:
    """
    Run ``run.py --worker mode`` in a fresh interpreter.

    Returns (its JSON, wall seconds to its output, stderr).
    """
    env = dict(os.environ)
    for k in env_drop:
        env.pop(k, None)
    env.update(env_extra or {})
    if python_path is not None:
        env['PYTHONPATH'] = python_path + os.pathsep + env.get('PYTHONPATH', '')
    cmd = [*prefix, sys.executable, str(HERE / 'run.py'), '--worker', mode, *args]
    errf = tempfile.TemporaryFile(mode='w+')
    t0 = time.perf_counter()
    # cwd: a neutral folder, so that the package is imported from the install (or PYTHONPATH)
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=errf, text=True, cwd=tempfile.gettempdir()
    )
    info, wall, other = None, None, []
    try:
        for line in proc.stdout:  # the time of the JSON line: "first output" of the process
            if line.startswith('{') and info is None:
                wall = time.perf_counter() - t0
                try:
                    info = json.loads(line)
                except ValueError:
                    other.append(line)
            else:
                other.append(line)
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    errf.seek(0)
    err = errf.read()[-2000:] + ''.join(other)[-500:]
    errf.close()
    return info, (wall if wall is not None else time.perf_counter() - t0), err
