"""
``make demo`` in short: the node on the default robot fed by the trajectory source.

The demo runs as a process of its own (stopped whatever happens: it stops its two children
on SIGTERM); its table, its summary and the exit codes it reports are checked.
"""

from __future__ import annotations

import sys

from helpers.ros import NodeProcess
import pytest

pytestmark = pytest.mark.ros


def test_demo_runs_and_summarizes():
    """
    ``make demo`` in short: node on the default robot + trajectory source.

    Says what it waits for, prints a table without 'nan', a summary, exit 0.
    """
    demo = NodeProcess(
        [
            sys.executable,
            '-m',
            'newton_euler_ros.node.ros.demo',
            '--duration',
            '1.5',
            '--rate',
            '100',
            '--print-hz',
            '2',
        ]
    )
    rc, out = demo.run_to_end(60)
    assert rc == 0, out
    assert 'panda_joint7' in out and 'cond(M)' in out and 'tau_ff' in out
    assert 'end-to-end latency' in out and 'feedforward received' in out
    assert 'inverse_dynamics_node (exit 0)' in out and 'trajectory_demo (exit 0)' in out
    assert 'waiting for the node' in out and 'waiting for the first torques' in out, out
    assert 'nan' not in out.split('summary over')[0], out
