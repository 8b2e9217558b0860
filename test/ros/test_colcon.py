"""
The ``ros2 run`` contract, through ``colcon build`` into a temporary folder.

The installed ``lib/newton_euler_ros/inverse_dynamics_node`` (what ``ros2 run`` execs) is
started with the installed ``share/newton_euler_ros/config/planar_rr.yaml``; it must publish
the library's torques from the *installed* copy of the package.
"""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys

from helpers.ros import joint_state
from helpers.ros import NodeProcess
from helpers.ros import Probe
from helpers.ros import ROOT
from helpers.ros import stamp_of
from helpers.ros import unique_name
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros


def _colcon():
    exe = Path(sys.prefix) / 'bin' / 'colcon'
    return str(exe) if exe.exists() else shutil.which('colcon')


@pytest.fixture(scope='module')
def installed(tmp_path_factory):
    colcon = _colcon()
    if colcon is None:
        pytest.skip('colcon not installed (requirements-dev.txt)')
    tmp = tmp_path_factory.mktemp('colcon')
    env = dict(
        os.environ,
        VIRTUAL_ENV=sys.prefix,
        PATH=f"{Path(sys.prefix) / 'bin'}{os.pathsep}{os.environ['PATH']}",
    )
    cmd = [
        colcon,
        '--log-base',
        str(tmp / 'log'),
        'build',
        '--base-paths',
        str(ROOT),
        '--build-base',
        str(tmp / 'build'),
        '--install-base',
        str(tmp / 'install'),
    ]
    res = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stdout + res.stderr
    return tmp / 'install'


def _env_after_sourcing(install: Path) -> dict:
    """Return the env after ``export AMENT_PREFIX_PATH=$VIRTUAL_ENV; . install/setup.sh``."""
    script = f'export AMENT_PREFIX_PATH="{sys.prefix}"; . "{install}/setup.sh" && env -0'
    env = dict(os.environ, VIRTUAL_ENV=sys.prefix)
    out = subprocess.run(
        ['bash', '-c', script], env=env, capture_output=True, check=True, timeout=30
    ).stdout
    return dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)


def test_colcon_install_layout(installed):
    pkg = installed / 'newton_euler_ros'
    exe = pkg / 'lib' / 'newton_euler_ros' / 'inverse_dynamics_node'
    assert exe.is_file() and os.access(exe, os.X_OK)
    assert (pkg / 'lib' / 'newton_euler_ros' / 'inverse_dynamics_lifecycle_node').is_file()
    assert (pkg / 'lib' / 'newton_euler_ros' / 'trajectory_demo').is_file()
    assert (
        pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'newton_euler_ros'
    ).is_file()
    assert (pkg / 'share' / 'newton_euler_ros' / 'package.xml').is_file()
    for robot in ('planar_rr', 'puma560', 'panda', 'stanford'):
        assert (pkg / 'share' / 'newton_euler_ros' / 'config' / f'{robot}.yaml').is_file()


def test_installed_executable_runs_like_ros2_run(installed):
    pkg = installed / 'newton_euler_ros'
    env = _env_after_sourcing(installed)
    # the installed copy is the one that runs, and it finds its installed configs
    where = subprocess.run(
        [
            sys.executable,
            '-c',
            'import newton_euler_ros.configs as c; ' 'print(c.__file__); print(c.config_dir())',
        ],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd='/',
    ).stdout.split()
    assert where[0].startswith(str(installed)), where
    assert where[1].startswith(str(installed)), where
    cfg = pkg / 'share' / 'newton_euler_ros' / 'config' / 'planar_rr.yaml'
    name = unique_name('idn_colcon')
    exe = pkg / 'lib' / 'newton_euler_ros' / 'inverse_dynamics_node'
    proc = NodeProcess(
        [
            str(exe),
            '--ros-args',
            '--params-file',
            str(cfg),
            '-r',
            f'__node:={name}',
            '-r',
            f'joint_states:=/{name}/joint_states',
        ],
        env=env,
        cwd='/',
    )
    probe = Probe(unique_name('colcon_probe'))
    try:
        # the installed copy compiles its JIT cache first (its own source paths): 20-45 s
        # on this 2-core machine, measured
        assert proc.wait_for_output('ready', 120), proc.output()
        probe.subscribe(f'/{name}/feedforward', JointState)
        assert probe.wait_connected(f'/{name}/joint_states', JointState)
        q, qd = [0.3, 1.1], [0.5, -0.2]

        def got():
            probe.publish(f'/{name}/joint_states', joint_state(['joint1', 'joint2'], q, qd, 7.0))
            probe.spin_for(0.1)
            return bool(probe.received[f'/{name}/feedforward'])

        assert probe.wait_for(got, 10), proc.output()
        ff = probe.received[f'/{name}/feedforward'][0]
        assert stamp_of(ff) == 7.0
        model = RobotModel.from_yaml(cfg)
        np.testing.assert_allclose(
            ff.effort, dynamics.inverse_dynamics(model, q, qd, [0, 0]), rtol=0, atol=1e-12
        )
    finally:
        probe.close()
        rc, out = proc.finish()
    assert rc == 0 and 'Traceback' not in out, out


def test_the_offline_cli_is_where_ros2_run_finds_it(installed):
    """``ros2 run newton_euler_ros newton_euler ...`` (README): lib/<package>/newton_euler."""
    exe = installed / 'newton_euler_ros' / 'lib' / 'newton_euler_ros' / 'newton_euler'
    assert exe.is_file() and os.access(exe, os.X_OK)
    env = _env_after_sourcing(installed)
    res = subprocess.run(
        [str(exe), 'info', '--config', 'planar_rr'], env=env, capture_output=True, text=True,
        timeout=120,
    )
    assert res.returncode == 0 and 'planar_rr' in res.stdout, res.stdout + res.stderr
    readme = (ROOT / 'README.md').read_text()
    assert 'ros2 run newton_euler_ros newton_euler' in readme
