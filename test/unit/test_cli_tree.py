"""
``newton_euler`` on a kinematic tree: ``--tip`` given more than once.

Two 7-joint arms on a prismatic torso lift (``test/urdf/tree_torso.urdf``): the model loads as
the tree, annotation and torques equal the library's, an excitation and synthetic data
identify the tree back (the params file written names ``robot.tip_links``), the external
torque gives each tip's wrench and the payload is estimated on the tip named.
"""

from __future__ import annotations

import argparse
import csv

from helpers import ROOT
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.cli.common import model_of
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest
import yaml

URDF = ROOT / 'test' / 'urdf' / 'tree_torso.urdf'
TIPS = ['left_tool', 'right_tool']
TREE = ['--config', str(URDF), '--root', 'base_link', '--tip', TIPS[0], '--tip', TIPS[1]]


@pytest.fixture(scope='module')
def tree():
    return RobotModel.from_urdf(URDF.read_text(), 'base_link', TIPS)


def run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def read_csv(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_the_model_loads_as_the_tree(tree):
    def loaded(*tips):
        return model_of(argparse.Namespace(
            config=str(URDF), root='base_link', tip=list(tips), xacro_arg=None
        ))

    model = loaded(*TIPS)
    assert model.tips == tuple(TIPS) and model.joint_names == tree.joint_names
    np.testing.assert_array_equal(model.kernel_data(), tree.kernel_data())
    assert not loaded('right_tool').is_tree  # one --tip: the chain


def test_annotate_a_tree_trajectory(capsys, tmp_path, tree):
    q = np.linspace(-0.5, 0.5, tree.dof)
    doc = {
        'joint_names': list(tree.joint_names)[::-1],
        'points': [{'positions': q[::-1].tolist(), 'velocities': [0.1] * tree.dof,
                    'accelerations': [0.2] * tree.dof,
                    'time_from_start': {'sec': 1, 'nanosec': 0}}],
    }
    path = tmp_path / 'traj.yaml'
    path.write_text(yaml.safe_dump(doc))
    rc, out, err = run(capsys, 'annotate', *TREE, '--trajectory', str(path))
    assert rc == 0, err
    got = yaml.safe_load(out)['points'][0]['effort'][::-1]
    want = dynamics.inverse_dynamics(tree, q, [0.1] * tree.dof, [0.2] * tree.dof)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_excitation_synthetic_data_and_identification_of_a_tree(capsys, tmp_path, tree):
    exc, data, out = (tmp_path / n for n in ('exc.csv', 'data.csv', 'ident.yaml'))
    rc, _, err = run(capsys, 'excitation', *TREE, '--duration', '2', '--harmonics', '3',
                     '--out', str(exc))
    assert rc == 0, err
    rc, _, err = run(capsys, 'synthetic-data', *TREE, '--trajectory', str(exc),
                     '--out', str(data))
    assert rc == 0, err
    rc, _, err = run(capsys, 'identify', *TREE, '--data', str(data), '--out', str(out),
                     '--quiet')
    assert rc == 0, err
    params = yaml.safe_load(out.read_text())['/**']['ros__parameters']
    assert params['robot']['tip_links'] == TIPS and 'tip_link' not in params['robot']
    identified = RobotModel.from_yaml(out)
    assert identified.tips == tuple(TIPS)
    q = np.linspace(-1.0, 1.0, tree.dof)
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(identified, q, q, q), dynamics.inverse_dynamics(tree, q, q, q),
        atol=1e-8,
    )


def _effort_csv(path, model, effort_model, speed=1.0):
    t = np.arange(0.0, 3.0, 0.005)
    w = speed * (0.3 + 0.1 * np.arange(model.dof))
    phase = np.outer(t, w) + np.arange(model.dof)
    q, qd, qdd = 0.8 * np.sin(phase), 0.8 * w * np.cos(phase), -0.8 * w * w * np.sin(phase)
    effort = dynamics.inverse_dynamics(effort_model, q, qd, qdd)
    names = model.joint_names
    with open(path, 'w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(['t'] + [f'q_{j}' for j in names] + [f'qd_{j}' for j in names]
                        + [f'effort_{j}' for j in names])
        for k in range(len(t)):
            writer.writerow([t[k], *q[k], *qd[k], *effort[k]])


def test_external_torque_gives_each_tips_wrench(capsys, tmp_path, tree):
    force, torque = (2.0, -1.0, 3.0), (0.1, 0.2, -0.1)
    data, out = tmp_path / 'eff.csv', tmp_path / 'ext.csv'
    # held still (speed 0): τ_ext is constant, the observer converges to it exactly
    _effort_csv(data, tree, tree.with_contact(force, torque, tip='right_tool'), speed=0.0)
    rc, _, err = run(capsys, 'external-torque', *TREE, '--data', str(data), '--out', str(out),
                     '--damping', '0')
    assert rc == 0, err
    header, rows = read_csv(out)
    right = [header.index(f'right_tool.{a}') for a in ('f_x', 'f_y', 'f_z', 'n_x', 'n_y', 'n_z')]
    left = [header.index(f'left_tool.{a}') for a in ('f_x', 'f_y', 'f_z', 'n_x', 'n_y', 'n_z')]
    # τ_meas = τ + Jᵀ F: the robot pushes with F; the observer, settled, returns it
    np.testing.assert_allclose(rows[-1, right], [*force, *torque], atol=1e-6)
    np.testing.assert_allclose(rows[-1, left], np.zeros(6), atol=1e-6)


def test_identify_payload_on_the_named_tip(capsys, tmp_path, tree):
    data = tmp_path / 'eff.csv'
    _effort_csv(data, tree, tree.with_payload(1.5, com=(0.0, 0.01, 0.04), tip='left_tool'))
    rc, _, err = run(capsys, 'identify-payload', *TREE, '--data', str(data))
    assert rc == 2 and '--payload-link' in err and 'several tips' in err
    rc, out, err = run(capsys, 'identify-payload', *TREE, '--data', str(data),
                       '--payload-link', 'left_tool')
    assert rc == 0, err
    payload = yaml.safe_load(out)['payload']
    assert payload['mass'] == pytest.approx(1.5, abs=1e-4)
    # q̈ differentiated from q̇ (numpy.gradient, 5 ms): about 0.1 mm off
    np.testing.assert_allclose(payload['com'], [0.0, 0.01, 0.04], atol=5e-4)
