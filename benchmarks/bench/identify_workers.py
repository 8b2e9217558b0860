"""Section "identify --workers": two workers against one."""

from __future__ import annotations

from pathlib import Path
import tempfile
import time

from .models import panda
from .report import Report


#: samples of the ``--workers`` measurement: the target's 1 h of 1 kHz Panda data (writing the
#: CSV takes ~55 s, ``newton_euler identify`` ~66 s with one worker); at 360,000 samples the
#: ~2.4 s that stay serial (start, imports, solve, exit) hold the ratio at ~1.5x
WORKERS_SAMPLES = 3_600_000
WORKERS_TARGET = 1.6


def measure_workers(samples: int, rounds: int = 2) -> dict:
    """
    Time ``newton_euler identify --workers 1`` and ``--workers 2`` end to end.

    ``benchmarks/identify_scale.py``'s measurement: a CSV recording of ``samples`` samples
    written to a temporary folder (removed afterwards), then the command as a user runs it, in
    alternating runs (1, 2, 1, 2, ...). Wall seconds of every run per worker count.
    """
    import identify_scale  # benchmarks/identify_scale.py

    walls = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix='newton_euler_workers_') as tmp:
        folder = Path(tmp)
        data = folder / 'panda.csv'
        start = time.monotonic()
        identify_scale.write_csv(data, samples, 1000.0)
        written = time.monotonic() - start
        for _ in range(rounds if samples < 1_000_000 else 1):  # 1 h: one run each (~100 s)
            for workers in walls:
                walls[workers].append(identify_scale.run(data, workers, folder, [])[0])
        read = reading_time(data) if samples < 1_000_000 else None
    return {'walls': walls, 'written': written, 'read': read}


def reading_time(data: Path) -> float:
    """Seconds to read and parse ``data`` into sample chunks (what the command's reader does)."""
    from newton_euler_ros.identification import sources

    names = panda().joint_names
    start = time.monotonic()
    for _ in sources.data_chunks(data, names):
        pass
    return time.monotonic() - start


def section_workers(rep: Report, samples: int):
    """Report ``identify --workers 2`` against ``--workers 1`` (:func:`measure_workers`)."""
    name = 'identification with `--workers 2` / 1 worker'
    try:
        info = measure_workers(samples)
    except SystemExit as exc:  # identify_scale.run: the command failed
        rep.target(name, 'error', f'>= {WORKERS_TARGET:g}x', None)
        rep.add('## Identification with worker processes', '', f'`identify` failed: {exc}', '')
        return
    one, two = min(info['walls'][1]), min(info['walls'][2])
    r = one / two
    rep.target(
        f'{name} ({samples:,} samples, end to end)',
        f'{r:.2f}x ({one:.1f} s vs {two:.1f} s)',
        f'>= {WORKERS_TARGET:g}x',
        r >= WORKERS_TARGET,
    )
    runs = ', '.join(
        f"--workers {w}: {' / '.join(f'{x:.1f}' for x in xs)} s" for w, xs in info['walls'].items()
    )
    rep.add(
        '## Identification with worker processes (Panda, CSV)',
        '',
        f'`newton_euler identify --config panda --data <csv> --workers W --quiet` on '
        f'{samples:,} samples of 1 kHz data ({samples / 3.6e6:.2f} h; written in '
        f"{info['written']:.0f} s by `benchmarks/identify_scale.py`, which also runs the 1 h "
        f'case), wall time of the whole command in alternating runs ({runs}); the ratio of '
        f'the best of each: {r:.2f}x (target >= {WORKERS_TARGET:g}x). The command only scans '
        'the CSV for where its chunks start; each worker reads, parses and reduces its own '
        'chunks, forked from a process that loaded the compiled kernels once. '
        + (
            'Reading and parsing the whole file in one process (`sources.data_chunks`) took '
            f"{info['read']:.1f} s, the share the workers now split; on top of both: the "
            'fixed costs (imports, the base parameters, the final solve).'
            if info['read'] is not None
            else 'On top of the reduction, about 2.4 s stay serial (process start, imports, '
            'the base parameters, the final solve, exit).'
        ),
        '',
    )
