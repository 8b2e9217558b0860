"""
``newton_euler identify-tool``: a wrist F/T sensor's tool from held poses (CSV).

Readings generated independently of the library's RNEA (the weight turned into the sensor
frame by forward kinematics, test/helpers/ft_reference.py) plus a bias and a sensor's noise;
the printed ``payload.*`` (tool frame) against the tool; bad input exits 2 with one line.
"""

from __future__ import annotations

import csv

from helpers import load
from helpers.ft_reference import weight_wrench
from newton_euler_ros.cli import main
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest
import yaml

XYZ, RPY = [0.01, -0.02, 0.035], [0.3, -0.2, 1.1]
MASS, COM = 1.4, np.array([0.012, -0.025, 0.07])
BIAS = np.array([3.1, -1.7, 0.8, 0.12, -0.05, 0.21])


def _write(path, q, wrench, joints, columns=None):
    columns = columns or [f'q_{j}' for j in joints] + ['fx', 'fy', 'fz', 'tx', 'ty', 'tz']
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns)
        for qi, wi in zip(q, wrench):
            w.writerow([repr(float(x)) for x in [*qi, *wi]][:len(columns)])


def _poses(model, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.0, 2.0, (count, model.dof))


def test_identify_tool_prints_the_payload_in_the_tool_frame(tmp_path, capsys):
    model = load('panda')
    q = np.repeat(_poses(model, 8, 1), 25, axis=0)
    rng = np.random.default_rng(2)
    noise = np.array([0.05] * 3 + [0.002] * 3)
    wrench = np.array([BIAS + weight_wrench(model, qi, (XYZ, RPY), MASS, COM) for qi in q])
    wrench += rng.normal(0.0, noise, wrench.shape)
    data = tmp_path / 'poses.csv'
    _write(data, q, wrench, model.joint_names)
    rc = main(['identify-tool', '--config', 'panda', '--data', str(data),
               '--xyz', *map(str, XYZ), '--rpy', *map(str, RPY)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    payload = yaml.safe_load(out.out)['payload']
    assert payload['mass'] == pytest.approx(MASS, abs=0.01)
    expect = rpy_matrix(RPY) @ COM + np.array(XYZ)
    np.testing.assert_allclose(payload['com'], expect, atol=2e-3)
    assert 'bias (sensor frame' in out.err and '200 samples' in out.err


@pytest.mark.parametrize(
    'case, message',
    [
        ('missing', 'missing columns fx'),
        ('text', 'line 2: not a number'),
        ('nan', 'line 3: non-finite value'),
        ('empty', 'no samples'),
        ('one_pose', 'tool not determined'),
        ('absent', 'No such file'),
    ],
)
def test_identify_tool_bad_input_exits_2_with_one_line(tmp_path, capsys, case, message):
    model = load('panda')
    joints = model.joint_names
    data = tmp_path / 'poses.csv'
    q = np.repeat(_poses(model, 1 if case == 'one_pose' else 6, 3), 3, axis=0)
    wrench = np.array([BIAS + weight_wrench(model, qi, (XYZ, RPY), MASS, COM) for qi in q])
    if case == 'missing':
        _write(data, q, wrench, joints, [f'q_{j}' for j in joints] + ['fy'])
    elif case == 'empty':
        _write(data, [], [], joints)
    elif case != 'absent':
        _write(data, q, wrench, joints)
        lines = data.read_text().splitlines()
        if case == 'text':
            lines[1] = 'x' + lines[1]
        if case == 'nan':
            lines[2] = lines[2].rsplit(',', 1)[0] + ',nan'
        data.write_text('\n'.join(lines) + '\n')
    rc = main(['identify-tool', '--config', 'panda', '--data', str(data)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and message in err[0], err
