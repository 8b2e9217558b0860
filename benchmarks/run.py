#!/usr/bin/env python3
"""
``make bench``: performance of newton_euler_ros against Pinocchio (and KDL).

Prints a markdown report and writes the same text to ``benchmarks/results.md``. Sections:
single calls on the Panda (ours, Pinocchio, KDL, ratio, target, pass/fail, and the plain
path without the JIT), batches of N = 10,000, growth with the number of joints (random
chains of 2..30 joints), startup (warm cache, cold cache, read-only install), what the JIT
costs, and the node latency (``benchmarks/node_latency.py``).

Times are interleaved (every round times each case once, ``--rounds`` rounds) and reported
as the median over rounds of a best-of-3 per round; ratios are the median of the per-round
ratios, so slow drifts of the machine load affect both sides alike. Never fails: a section
that cannot run says why, and the exit status is 0.

Options: ``--quick`` (fewer rounds, for a smoke test), ``--no-node``, ``--out PATH``,
``--ident-samples N`` (size of the identification benchmark), ``--workers-samples N`` (size of
the ``identify --workers`` measurement), ``--only SECTION`` (repeatable: just those sections,
keys of :data:`SECTIONS`; nothing is written unless ``--out`` is given).
Internal: ``--worker plain|startup|ident`` (run in subprocesses).

This file is the entry point and the section list; the timing helpers and one module per
section are the ``bench`` package next to it (``benchmarks/bench/``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
import traceback

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# test/helpers/reference.py (Pinocchio / KDL builders); node_latency.py, effort.py and the
# bench package sit next to this file (sys.path[0]). The package itself comes from the
# installed (editable) distribution or PYTHONPATH, never from a path added here (the read-only
# check runs a copy through PYTHONPATH)
for p in (str(ROOT / 'test'), str(HERE)):
    if p not in sys.path:
        sys.path.append(p)

from bench.batch import section_batch  # noqa: E402 (the paths above come first)
from bench.excitation import section_excitation  # noqa: E402
from bench.first_answer import section_first_answer  # noqa: E402
from bench.identify_workers import section_workers  # noqa: E402
from bench.identify_workers import WORKERS_SAMPLES  # noqa: E402
from bench.jit_cost import section_jit_cost  # noqa: E402
from bench.machine import section_machine  # noqa: E402
from bench.node import section_effort  # noqa: E402
from bench.node import section_no_node  # noqa: E402
from bench.node import section_node  # noqa: E402
from bench.node_cpu import section_node_cpu  # noqa: E402
from bench.other_functions import section_batch_ii  # noqa: E402
from bench.other_functions import section_single_ii  # noqa: E402
from bench.regressor import IDENT_SAMPLES  # noqa: E402
from bench.regressor import section_regressor  # noqa: E402
from bench.regressor import worker_ident  # noqa: E402
from bench.report import Report  # noqa: E402
from bench.report import table  # noqa: E402
from bench.scaling import section_scaling  # noqa: E402
from bench.sensors import section_sensors  # noqa: E402
from bench.single import section_single  # noqa: E402
from bench.startup import section_startup  # noqa: E402
from bench.timing import load_avg  # noqa: E402
from bench.timing import run_worker  # noqa: E402
from bench.trees import section_trees  # noqa: E402
from bench.urdf_chains import section_urdf_chains  # noqa: E402
from bench.workers import worker_plain  # noqa: E402
from bench.workers import worker_startup  # noqa: E402

#: the sections in report order: ``(key for --only, title, run(rep, args, plain))``; ``plain``
#: holds the plain-path worker's answer (``'v'``) for the single-call and batch tables
SECTIONS = (
    ('machine', 'machine', lambda rep, a, plain: section_machine(rep)),
    ('plain', 'plain path (subprocess)', lambda rep, a, plain: run_plain(rep, a, plain)),
    ('single', 'single calls', lambda rep, a, plain: section_single(
        rep, a.rounds, plain.get('v'))),
    ('batch', 'batch', lambda rep, a, plain: section_batch(rep, a.rounds, plain.get('v'))),
    ('urdf_chains', 'URDF chains', lambda rep, a, plain: section_urdf_chains(rep, a.rounds)),
    ('trees', 'kinematic trees', lambda rep, a, plain: section_trees(rep, a.rounds)),
    ('single_ii', 'single calls, other functions', lambda rep, a, plain: section_single_ii(
        rep, a.rounds)),
    ('batch_ii', 'batch, other functions', lambda rep, a, plain: section_batch_ii(rep, a.rounds)),
    ('regressor', 'regressor and identification', lambda rep, a, plain: section_regressor(
        rep, a.rounds, a.ident_samples)),
    ('workers', 'identification workers', lambda rep, a, plain: section_workers(
        rep, a.workers_samples)),
    ('scaling', 'growth with n', lambda rep, a, plain: section_scaling(
        rep, max(3, a.rounds // 2))),
    ('node', 'node latency', lambda rep, a, plain: section_node(rep, a.quick)),
    ('node_cpu', 'node CPU per message', lambda rep, a, plain: section_node_cpu(rep, a.quick)),
    ('effort', 'measured effort', lambda rep, a, plain: section_effort(rep, a.quick)),
    ('no_node', 'observer in the node', lambda rep, a, plain: section_no_node(rep)),
    ('sensors', 'sensors in the node', lambda rep, a, plain: section_sensors(rep, a.rounds)),
    ('startup', 'startup', lambda rep, a, plain: section_startup(rep)),
    ('jit_cost', 'jit cost', lambda rep, a, plain: section_jit_cost(rep)),
    ('first_answer', 'first answer', lambda rep, a, plain: section_first_answer(rep)),
    ('excitation', 'excitation', lambda rep, a, plain: section_excitation(rep)),
)
#: sections that need the node (``--no-node`` runs ``no_node`` instead)
NODE_SECTIONS = ('node', 'node_cpu', 'effort', 'first_answer')


def run_plain(rep: Report, args, plain: dict) -> None:
    """Run the plain-path worker (NEWTON_EULER_JIT=0); its answer goes to ``plain['v']``."""
    info, _, err = run_worker(
        'plain', {'NEWTON_EULER_JIT': '0'}, args=('--rounds', str(args.rounds))
    )
    if info is None:
        rep.add(f'(plain-path subprocess failed: {err[-300:]})', '')
    plain['v'] = info


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--worker', choices=('plain', 'startup', 'ident'))
    ap.add_argument('--scope', choices=('control', 'all'), default='control')
    ap.add_argument('--rounds', type=int, default=15)
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--no-node', action='store_true')
    ap.add_argument(
        '--only',
        action='append',
        choices=[key for key, _, _ in SECTIONS],
        help='run only this section (repeatable); the report is written only with --out',
    )
    ap.add_argument(
        '--ident-samples',
        type=int,
        default=IDENT_SAMPLES,
        help='samples of the identification benchmark (default 3.6 M; --quick: 200,000)',
    )
    ap.add_argument(
        '--workers-samples',
        type=int,
        default=WORKERS_SAMPLES,
        help='samples of the identify --workers measurement (default 3.6 M; --quick: 60,000)',
    )
    ap.add_argument('--out', help='report file (default benchmarks/results.md; --only: none)')
    args = ap.parse_args(argv)
    if args.quick:
        args.rounds = 4
        args.ident_samples = min(args.ident_samples, 200_000)
        args.workers_samples = min(args.workers_samples, 60_000)
    if args.out is None and not args.only:
        args.out = str(HERE / 'results.md')
    return args


def chosen_sections(args) -> list:
    """Return the ``(title, run)`` pairs this run executes, in report order."""
    skipped = NODE_SECTIONS if args.no_node else ('no_node',)
    return [
        (title, run)
        for key, title, run in SECTIONS
        if (key in args.only if args.only else key not in skipped)
    ]


def run_sections(rep: Report, args) -> None:
    """Run every chosen section; a failing one adds its traceback (never fails the build)."""
    plain: dict = {}
    for title, run in chosen_sections(args):
        try:
            run(rep, args, plain)
        except Exception:  # noqa: BLE001 - a benchmark never fails the build
            rep.add(
                f'**section {title} failed:**',
                '',
                '```',
                traceback.format_exc().rstrip(),
                '```',
                '',
            )


def write_report(rep: Report, args, t_start: float) -> None:
    """Print the targets table; write the report with the table after the title."""
    summary = (
        ['## Targets', '']
        + table(['target', 'measured', 'limit', 'result'], rep.targets)
        + [
            '',
            f'Load average at the end (1/5/15 min): {load_avg()}; the benchmark took '
            f'{time.time() - t_start:.0f} s.',
            '',
        ]
    )
    for line in summary:
        print(line)
    if args.out is None:
        return
    lines = rep.lines[:4] + summary + rep.lines[4:]
    try:
        Path(args.out).write_text('\n'.join(lines) + '\n')
        print(f'written to {args.out}')
    except OSError as exc:
        print(f'could not write {args.out}: {exc}')


WORKERS = {
    'plain': lambda args: worker_plain(max(3, args.rounds // 2)),
    'startup': lambda args: worker_startup(args.scope),
    'ident': lambda args: worker_ident(args.ident_samples),
}


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.worker:
        print(json.dumps(WORKERS[args.worker](args)))
        return 0
    rep = Report()
    t_start = time.time()
    rep.add(
        '# Benchmark results (`make bench`)',
        '',
        'Generated by `benchmarks/run.py`; reproduce with `make bench`. Ratios measured in '
        'one run on the machine below.',
        '',
    )
    run_sections(rep, args)
    write_report(rep, args, t_start)
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except SystemExit:
        raise
    except BaseException:  # noqa: BLE001
        traceback.print_exc()
        sys.exit(0)
