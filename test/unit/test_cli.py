"""
The ``newton_euler`` CLI, trajectory CSV I/O and the torque plot.

Round trips run in-process through ``cli.main(argv)`` on small generated trajectories; the
planar arm's torques are checked against the worked example of doc/equations.md §10 (an independent
closed form), not only against the library.
"""

import csv
import subprocess
import sys

from helpers import load
from helpers import ROOT
from helpers.worked_example import closed_tau
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.trajectory_io import differentiate
from newton_euler_ros.trajectory_io import example_trajectory
from newton_euler_ros.trajectory_io import read_trajectory
from newton_euler_ros.trajectory_io import torque_breakdown
from newton_euler_ros.trajectory_io import TrajectoryError
import numpy as np
import pytest


def worked_example_tau(q, qd, qdd):
    """Return τ1 and τ2 of doc/equations.md §10.3 for each sample of (N, 2) arrays."""
    return np.array([closed_tau(*s) for s in zip(q, qd, qdd)])


def read_csv(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def run(capsys, *argv):
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


# ---------------------------------------------------------------------------- info
def test_info_planar(capsys):
    rc, out, err = run(capsys, 'info', '--config', 'planar_rr')
    assert rc == 0, err
    assert 'planar_rr (2 joints)' in out and 'total mass 3.5 kg' in out
    # M11(q=0) = m2 l2² + 2 m2 l1 l2 + (m1+m2) l1² = 6.86, M22 = m2 l2² = 0.96
    assert '6.86' in out and '0.96' in out
    assert 'kernels:' in out and 'warnings: none' in out


def test_info_json_by_path(capsys, config_dir):
    rc, out, _ = run(capsys, 'info', '--config', str(config_dir / 'stanford.yaml'), '--json')
    import json

    data = json.loads(out)
    assert rc == 0 and data['dof'] == 6 and data['types'][2] == 'prismatic'
    np.testing.assert_allclose(
        data['mass_matrix_home'], dynamics.mass_matrix(load('stanford'), np.zeros(6))
    )


def test_bad_config(capsys):
    rc, _, err = run(capsys, 'info', '--config', 'no_such_robot')
    assert rc == 2 and 'no_such_robot' in err and 'panda' in err


def test_non_plot_commands_work_without_matplotlib_and_sympy(tmp_path):
    code = (
        "import sys; sys.modules['matplotlib'] = None; sys.modules['sympy'] = None\n"
        'from newton_euler_ros.cli import main\n'
        "rc = main(['example-trajectory', '--config', 'planar_rr',"
        f" '--out', {str(tmp_path / 't.csv')!r}, '--rate', '20'])\n"
        "rc += main(['torques', '--config', 'planar_rr',"
        f" '--trajectory', {str(tmp_path / 't.csv')!r},"
        f" '--out', {str(tmp_path / 'o.csv')!r}])\n"
        "rc += main(['info', '--config', 'planar_rr'])\n"
        "rc2 = main(['torques', '--config', 'planar_rr',"
        f" '--trajectory', {str(tmp_path / 't.csv')!r},"
        f" '--plot', {str(tmp_path / 'p.png')!r}])\n"
        "rc3 = main(['closed-form', '--config', 'planar_rr'])\n"
        "print('RC', rc, rc2, rc3)\n"
    )
    p = subprocess.run(
        [sys.executable, '-c', code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={'NEWTON_EULER_JIT': '0', 'PATH': '/usr/bin:/bin'},
    )
    assert 'RC 0 2 2' in p.stdout, p.stdout + p.stderr
    assert "optional extra 'plot'" in p.stderr and "optional extra 'symbolic'" in p.stderr
    assert (tmp_path / 'o.csv').is_file() and not (tmp_path / 'p.png').exists()


# ---------------------------------------------------------------------------- torques round trips
def test_torques_round_trip_matches_worked_example(capsys, tmp_path):
    traj, out = tmp_path / 'traj.csv', tmp_path / 'tau.csv'
    rc, _, err = run(
        capsys, 'example-trajectory', '--config', 'planar_rr', '--out', str(traj), '--rate', '50'
    )
    assert rc == 0, err
    rc, _, err = run(
        capsys, 'torques', '--config', 'planar_rr', '--trajectory', str(traj), '--out', str(out)
    )
    assert rc == 0, err
    th, td = read_csv(traj)
    oh, od = read_csv(out)
    assert oh[:3] == ['t', 'tau_joint1', 'tau_joint2']
    assert oh == ['t'] + [
        f'{p}_{j}'
        for p in ('tau', 'inertial', 'velocity', 'gravity', 'friction')
        for j in ('joint1', 'joint2')
    ]
    np.testing.assert_array_equal(od[:, 0], td[:, 0])
    q, qd, qdd = td[:, 1:3], td[:, 3:5], td[:, 5:7]
    assert np.ptp(q) > 1.0 and np.max(np.abs(qd)) > 0.5  # a real motion
    np.testing.assert_allclose(od[:, 1:3], worked_example_tau(q, qd, qdd), rtol=1e-8, atol=1e-8)
    # parts: inertial + velocity + gravity + friction = total; gravity part = G alone
    np.testing.assert_allclose(
        od[:, 3:5] + od[:, 5:7] + od[:, 7:9] + od[:, 9:11], od[:, 1:3], atol=1e-8
    )
    np.testing.assert_allclose(
        od[:, 7:9], dynamics.gravity_torques(load('planar_rr'), q), atol=1e-8
    )
    assert 'samples over limit' in err


def test_missing_derivatives_are_differentiated(capsys, tmp_path):
    traj, out = tmp_path / 'traj.csv', tmp_path / 'tau.csv'
    run(
        capsys,
        'example-trajectory',
        '--config',
        'planar_rr',
        '--out',
        str(traj),
        '--rate',
        '400',
        '--positions-only',
    )
    h, _ = read_csv(traj)
    assert h == ['t', 'q_joint1', 'q_joint2']
    rc, _, err = run(
        capsys, 'torques', '--config', 'planar_rr', '--trajectory', str(traj), '--out', str(out)
    )
    assert rc == 0 and 'differentiated numerically' in err and 'qdd_joint2' in err
    exact = example_trajectory(load('planar_rr'), rate=400.0)
    _, od = read_csv(out)
    want = worked_example_tau(exact.q, exact.qd, exact.qdd)
    # second-order differences at h = 2.5 ms: agreement to ~1e-3 of the torque range
    err_max = np.max(np.abs(od[:, 1:3] - want))
    assert err_max < 2e-3 * np.ptp(want), err_max


def test_differentiate_is_second_order_including_edges():
    # non-uniform grid; error must shrink ~4x when the spacing halves (2nd order), edges included
    errs = []
    for n in (41, 81):
        u = np.linspace(0.0, 1.0, n)
        t = u + 0.05 * np.sin(3 * u)  # monotonic, non-uniform
        d = differentiate(t, np.sin(2 * t))
        errs.append(np.abs(d - 2 * np.cos(2 * t)))
    assert errs[0].max() < 5e-3
    assert errs[0][[0, -1]].max() / errs[1][[0, -1]].max() > 3.0
    assert errs[0].max() / errs[1].max() > 3.0


def test_bare_joint_names_and_extra_columns(tmp_path):
    p = tmp_path / 't.csv'
    p.write_text(
        '# comment line\ntime,joint1,joint2,qd_joint1,qd_joint2,qdd_joint1,qdd_joint2,note\n'
        '0.0,0.1,0.2,0,0,0,0,1\n0.5,0.1,0.2,0,0,0,0,2\n'
    )
    with pytest.raises(TrajectoryError, match="'note'"):
        read_trajectory(p, ('joint1', 'joint2'))
    tr = read_trajectory(p, ('joint1', 'joint2'), allow_extra_columns=True)
    np.testing.assert_array_equal(tr.q, [[0.1, 0.2], [0.1, 0.2]])
    assert tr.differentiated == [] and len(tr) == 2


BAD = {
    'missing': ('t,q_joint1\n0,0\n0.1,0\n0.2,0\n', ["'q_joint2'", 'missing']),
    'no_time': ('q_joint1,q_joint2\n0,0\n', ["missing column 't'"]),
    'unknown_joint': (
        't,q_joint1,q_joint2,qd_elbow\n0,0,0,0\n',
        ["'qd_elbow'", "unknown joint 'elbow'"],
    ),
    'non_monotonic': (
        't,q_joint1,q_joint2\n0,0,0\n0.1,0,0\n0.1,0,0\n0.3,0,0\n',
        ['row 3 (line 4)', 'not after', "'t'"],
    ),
    'nan': (
        't,q_joint1,q_joint2\n0,0,0\n0.1,nan,0\n0.2,0,0\n',
        ['row 2 (line 3)', "'q_joint1'", 'non-finite'],
    ),
    'text': (
        't,q_joint1,q_joint2\n0,0,0\n0.1,0,abc\n0.2,0,0\n',
        ['row 2', "'q_joint2'", 'not a number'],
    ),
    'ragged': (
        't,q_joint1,q_joint2\n0,0,0\n0.1,0\n',
        ['row 2 (line 3)', 'expected 3 fields, got 2'],
    ),
    'duplicate': ('t,q_joint1,joint1,q_joint2\n0,0,0,0\n', ["'joint1'", 'duplicates']),
    'empty': ('', ['empty file']),
    'header_only': ('t,q_joint1,q_joint2\n', ['no data rows']),
    'too_short': ('t,q_joint1,q_joint2\n0,0,0\n0.1,0,0\n', ['too few', 'at least 3']),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_malformed_csv_exit_2_with_reason(capsys, tmp_path, case):
    text, needles = BAD[case]
    p = tmp_path / f'{case}.csv'
    p.write_text(text)
    out = tmp_path / 'out.csv'
    rc, _, err = run(
        capsys, 'torques', '--config', 'planar_rr', '--trajectory', str(p), '--out', str(out)
    )
    assert rc == 2
    assert err.startswith('newton_euler: error: --trajectory')
    for needle in needles:
        assert needle in err, (needle, err)
    assert not out.exists()


def test_progress_on_long_trajectory_and_strict_limits(capsys, tmp_path):
    traj = tmp_path / 'long.csv'
    run(
        capsys,
        'example-trajectory',
        '--config',
        'panda',
        '--out',
        str(traj),
        '--duration',
        '1.2',
        '--amplitude',
        '1.3',
        '--rate',
        '5000',
    )
    rc, _, err = run(capsys, 'torques', '--config', 'panda', '--trajectory', str(traj), '--strict')
    assert 'torques: 2000/6001 samples' in err and 'torques: 6001/6001 samples (100 %)' in err
    # this fast motion needs > 87 N·m on panda_joint2: --strict turns the exceedance into exit 1
    assert rc == 1 and 'effort limit exceeded on: panda_joint2' in err
    rc, _, err = run(capsys, 'torques', '--config', 'panda', '--trajectory', str(traj), '--quiet')
    assert rc == 0 and err == ''


def test_breakdown_with_contact_and_friction_adds_up():
    model = load('puma560').with_contact(force=[5.0, -3.0, 10.0], torque=[0.2, 0.0, -0.5])
    tr = example_trajectory(model, duration=1.0, rate=30.0)
    parts = torque_breakdown(model, tr.q, tr.qd, tr.qdd, chunk=7)
    assert np.any(parts['contact']) and np.any(parts['friction'])
    total = sum(parts[k] for k in ('inertial', 'velocity', 'gravity', 'friction', 'contact'))
    np.testing.assert_allclose(total, parts['total'], atol=1e-9)
    np.testing.assert_allclose(
        parts['total'], dynamics.inverse_dynamics(model, tr.q, tr.qd, tr.qdd), atol=1e-12
    )


# ---------------------------------------------------------------------------- plot
def test_plot_panels_and_exceedances(tmp_path):
    plotting = pytest.importorskip('newton_euler_ros.plotting')
    model = load('panda')
    tr = example_trajectory(model, duration=1.2, amplitude=1.3, rate=50.0)
    parts = torque_breakdown(model, tr.q, tr.qd, tr.qdd)
    fig = plotting.plot_torques(
        tr.t,
        parts,
        model.joint_names,
        joint_types=model.joint_types,
        limits=model.effort_limits,
        title='panda test',
    )
    assert len(fig.axes) == 7
    titles = [ax.get_title(loc='left') for ax in fig.axes]
    assert all(t.startswith(j) for t, j in zip(titles, model.joint_names))
    assert 'EXCEEDED' in titles[1] and not any('EXCEEDED' in t for t in titles[2:])
    assert fig.axes[0].get_ylabel() == 'τ [N·m]' and fig.axes[-1].get_xlabel() == 'time [s]'
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend[0] == 'total feed-forward τ' and 'effort limit ±τ_max' in legend
    assert any(x.startswith('inertial') for x in legend) and any(
        x.startswith('gravity') for x in legend
    )
    assert any(x.startswith('velocity') for x in legend) and any(
        x.startswith('friction') for x in legend
    )
    png = tmp_path / 'p.png'
    plotting.save_figure(fig, png)
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 30_000


def test_cli_plot_prismatic_units(capsys, tmp_path):
    pytest.importorskip('matplotlib')
    traj, png = tmp_path / 't.csv', tmp_path / 's.png'
    run(capsys, 'example-trajectory', '--config', 'stanford', '--out', str(traj), '--rate', '20')
    rc, _, err = run(
        capsys, 'torques', '--config', 'stanford', '--trajectory', str(traj), '--plot', str(png)
    )
    assert rc == 0, err
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[0] > 500 and img.shape[1] > 1000 and img.std() > 0.05


# ---------------------------------------------------------------------------- closed-form
def test_closed_form_text_latex_python(capsys, tmp_path):
    pytest.importorskip('sympy')
    rc, out, _ = run(capsys, 'closed-form', '--config', 'planar_rr')
    assert rc == 0
    assert (
        'tau[2] = g*l2*m2*c12 + l1*l2*m2*qd1**2*s2 + l2**2*m2*qdd2 + l2*m2*qdd1*(l1*c2 + l2)'
        in out
    )
    assert 'B[1,1] = -2*l1*l2*m2*s2' in out and 'C[2,1] = l1*l2*m2*s2' in out
    rc, out, _ = run(
        capsys, 'closed-form', '--config', 'planar_rr', '--cartesian', 'x,y', '--quantities', 'G'
    )
    assert (
        rc == 0 and 'M_X[1,1] = m1/s2**2 + m2' in out and 'G_X[1] = g*m1*c1/s2 + g*m2*s12' in out
    )
    rc, out, _ = run(
        capsys, 'closed-form', '--config', 'planar_rr', '--latex', '--quantities', 'tau'
    )
    assert rc == 0 and out.startswith('\\begin{align*}') and 'c_{12}' in out
    gen = tmp_path / 'planar_closed_form.py'
    rc, _, _ = run(capsys, 'closed-form', '--config', 'planar_rr', '--python', '--out', str(gen))
    ns = {}
    exec(gen.read_text(), ns)
    q, qd, qdd = np.array([[0.3, -1.2]]), np.array([[1.1, -0.4]]), np.array([[2.0, 0.7]])
    np.testing.assert_allclose(
        ns['tau'](q[0], qd[0], qdd[0]), worked_example_tau(q, qd, qdd)[0], rtol=1e-12
    )
    rc, _, err = run(capsys, 'closed-form', '--config', 'planar_rr', '--quantities', 'tau,X')
    assert rc == 2 and "'X'" in err
    rc, _, err = run(capsys, 'closed-form', '--config', 'planar_rr', '--cartesian', 'x,w')
    assert rc == 2 and "'w'" in err


# ---------------------------------------------------------------------------- identify
def test_identify_from_csv_writes_a_model_that_predicts_the_robot(capsys, tmp_path):
    from helpers.recordings import fourier_motion
    from helpers.recordings import write_simulated_csv
    from newton_euler_ros.model import RobotModel

    pytest.importorskip('scipy')
    prior = load('panda')
    truth = write_simulated_csv(tmp_path / 'data.csv', prior, seconds=6.0, noise=0.05)
    out_file, png = tmp_path / 'identified.yaml', tmp_path / 'fit.png'
    argv = ['identify', '--config', 'panda', '--data', str(tmp_path / 'data.csv')]
    argv += ['--out', str(out_file), '--plot', str(png)]  # --method consistent (default)
    rc, out, err = run(capsys, *argv)
    assert rc == 0, err
    table = out.splitlines()
    assert 'NRMSE held-out' in table[0]
    assert [line.split()[0] for line in table[1:8]] == list(prior.joint_names)
    assert '4800 samples fitted, 1200 held out (last 20 % of each recording)' in out
    assert 'condition number of the base regressor: ' in out
    assert 'panda_joint7.coulomb' in out and f'wrote {out_file}' in err
    assert png.stat().st_size > 20000
    identified = RobotModel.from_yaml(out_file)
    # on other states of the same kind, the identified model predicts the true robot's
    # torque to well below the 0.05 N·m noise of the data it was fitted to
    _, q, qd, qdd = fourier_motion(prior.dof, 2.0, seed=5)
    robot = dynamics.inverse_dynamics(truth, q, qd, qdd)
    rms = np.sqrt(np.mean((dynamics.inverse_dynamics(identified, q, qd, qdd) - robot) ** 2, 0))
    assert np.all(rms < 0.02), rms
    prior_rms = np.sqrt(np.mean((dynamics.inverse_dynamics(prior, q, qd, qdd) - robot) ** 2, 0))
    assert np.all(prior_rms > 10 * rms)  # the prior was far off: the fit did the work


@pytest.mark.parametrize(
    'extra, message',
    [
        (['--data', 'missing.csv'], 'missing.csv: cannot read'),
        (['--data', 'x.csv', '--validate', '1.5'], 'validate: expected a fraction'),
        (['--config', 'arm.urdf.xacro', '--data', 'x.csv'], 'needs --root and --tip'),
        (['--config', 'arm.urdf', '--data', 'x.csv'], 'needs --root and --tip'),
    ],
)
def test_identify_bad_input_exit_2(capsys, tmp_path, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / 'x.csv').write_text('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n0,0,0,0,0\n')
    argv = ['identify', '--config', 'planar_rr', '--out', 'o.yaml'] + extra
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and message in err, err


def test_excitation_writes_a_trajectory_starting_and_ending_at_rest(capsys, tmp_path):
    pytest.importorskip('scipy')
    out = tmp_path / 'excitation.csv'
    argv = ['excitation', '--config', 'planar_rr', '--duration', '4', '--rate', '250']
    rc, text, err = run(capsys, *argv, '--out', str(out))
    assert rc == 0, err
    traj = read_trajectory(out, ('joint1', 'joint2'))
    assert len(traj) == 1001 and traj.t[-1] == 4.0 and not traj.differentiated
    np.testing.assert_allclose(traj.qd[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(traj.qdd[[0, -1]], 0.0, atol=1e-9)
    # the printed condition number (of the design grid) is that of the base regressor over the
    # written samples, within 5 %
    from newton_euler_ros.identification import base_parameters

    model = load('planar_rr')
    base = base_parameters(model)
    y = base.regressor(traj.q, traj.qd, traj.qdd).reshape(-1, base.size)
    printed = float(text.split('condition number of the base regressor ')[1].split()[0])
    sv = np.linalg.svd(y, compute_uv=False)
    assert printed == pytest.approx(sv[0] / sv[-1], rel=0.05)


def test_identify_a_urdf_robot_writes_its_chain_as_robot_description(capsys, tmp_path):
    from helpers.recordings import fourier_motion
    from helpers.recordings import write_simulated_csv
    from newton_euler_ros.model import RobotModel

    pytest.importorskip('scipy')
    pytest.importorskip('urdf_parser_py')
    urdf = ROOT / 'test' / 'urdf' / 'arm_fixed.urdf'
    prior = RobotModel.from_urdf(urdf.read_text(), 'base_link', 'tool0')
    truth = write_simulated_csv(tmp_path / 'data.csv', prior, seconds=5.0, noise=0.02)
    out_file = tmp_path / 'identified.yaml'
    argv = ['identify', '--config', str(urdf), '--root', 'base_link', '--tip', 'tool0']
    argv += ['--data', str(tmp_path / 'data.csv'), '--out', str(out_file), '--quiet']
    rc, out, err = run(capsys, *argv)
    assert rc == 0, err
    assert 'shoulder_pan' in out and 'wrist.coulomb' in out
    text = out_file.read_text()
    assert 'source: urdf' in text and 'robot_description:' in text and 'armature:' in text
    identified = RobotModel.from_yaml(out_file)
    assert identified.joint_names == prior.joint_names
    _, q, qd, qdd = fourier_motion(prior.dof, 2.0, seed=5)
    error = dynamics.inverse_dynamics(identified, q, qd, qdd) - dynamics.inverse_dynamics(
        truth, q, qd, qdd
    )
    assert np.all(np.sqrt(np.mean(error**2, axis=0)) < 0.01)
