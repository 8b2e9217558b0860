"""``newton_euler external-torque`` and ``newton_euler identify-payload`` on CSV and rosbag2."""

from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import sine_motion
from helpers.effort import STEP_FORCE
from helpers.effort import STEP_TORQUE
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.identification.sources import write_joint_state_bag
from newton_euler_ros.identification.sources import write_samples_csv
import numpy as np
import pytest
import yaml

MODEL = load('panda')


def test_external_torque_replays_a_csv_like_the_node(tmp_path, capsys):
    t = np.arange(0.0, 1.0, 1e-3)
    q, qd, qdd = sine_motion(CENTRES['panda'], t)
    effort = exact_effort(MODEL, q, qd, qdd, t, t_step=0.5)
    data, out = tmp_path / 'run.csv', tmp_path / 'r.csv'
    write_samples_csv(data, MODEL.joint_names, t, q, effort, qd=qd)
    argv = ['external-torque', '--config', 'panda', '--data', str(data), '--out', str(out)]
    assert cli.main(argv + ['--gain', '100']) == 0
    table = np.genfromtxt(out, delimiter=',', names=True)
    # one row per estimate, as the node publishes them: every sample but the first
    np.testing.assert_allclose(table['t'], t[1:], rtol=0.0, atol=1e-9)
    t = table['t']
    r = np.column_stack([table[f'r_{j}'] for j in MODEL.joint_names])
    ext = -dynamics.jacobian(MODEL, q[-1]).T @ np.concatenate([STEP_FORCE, STEP_TORQUE])
    assert np.abs(r[-1] - ext).max() <= 0.01 * np.abs(ext).max()
    assert np.abs(r[t < 0.5]).max() < 1e-3
    force = np.array([table['f_x'][-1], table['f_y'][-1], table['f_z'][-1]])
    assert np.linalg.norm(force - STEP_FORCE) <= 0.2
    # 10 % of the effort limits (8.7, 1.2 N·m): the wrist crosses, before the step nothing
    assert table['collision'][-1] == 1.0 and not table['collision'][t < 0.5].any()
    assert 'collision in' in capsys.readouterr().err


def _static(seed=3, poses=6, per_pose=300):
    rng = np.random.default_rng(seed)
    q = np.repeat(rng.uniform(-1.0, 1.0, (poses, MODEL.dof)), per_pose, axis=0)
    zero = np.zeros_like(q)
    truth = MODEL.with_payload(2.2, [0.01, 0.04, 0.07])
    effort = dynamics.inverse_dynamics(truth, q, zero, zero) + rng.normal(0.0, 0.05, q.shape)
    return np.arange(len(q)) * 1e-3, q, zero, effort


def test_identify_payload_from_a_rosbag(tmp_path, capsys):
    pytest.importorskip('rosbags')
    t, q, qd, effort = _static()
    bag = tmp_path / 'poses'
    write_joint_state_bag(bag, MODEL.joint_names, t, q, effort, qd=qd)
    assert cli.main(['identify-payload', '--config', 'panda', '--data', str(bag)]) == 0
    captured = capsys.readouterr()
    payload = yaml.safe_load(captured.out)['payload']
    assert abs(payload['mass'] - 2.2) <= 0.022
    assert np.abs(np.array(payload['com']) - [0.01, 0.04, 0.07]).max() <= 5e-3
    assert payload['inertia'] == [0.0] * 6
    assert 'mass and centre of mass only' in captured.err


def test_identify_payload_refuses_with_the_reason(tmp_path, capsys):
    t, q, qd, effort = _static(poses=2)
    data = tmp_path / 'two.csv'
    write_samples_csv(data, MODEL.joint_names, t, q, effort, qd=qd)
    assert cli.main(['identify-payload', '--config', 'panda', '--data', str(data)]) == 2
    err = capsys.readouterr().err
    assert '2 distinct tool orientation' in err and 'condition number' in err
