"""
The offline CLI against bad input and hostile outputs.

Every case: exit code 2, one stderr line naming the input and the reason, no traceback, and
the files involved untouched (an output never replaces an input, an existing file needs
``--force``, a write that fails leaves neither a partial file nor a temporary one).
"""

import errno
import os
from pathlib import Path

from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros import trajectory_io
from newton_euler_ros.identification import sources
import numpy as np
import pytest

NAMES = ('joint1', 'joint2')  # planar_rr


def run(capsys, *argv):
    rc = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def refused(capsys, *argv, match):
    rc, _, err = run(capsys, *argv)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert 'Traceback' not in err
    assert lines[-1].startswith('newton_euler: error: '), err
    assert match in lines[-1], lines[-1]
    return lines[-1]


def samples(n=400, rate=100.0):
    t = np.arange(n) / rate
    q = np.column_stack([0.8 * np.sin(1.3 * t), 0.6 * np.sin(2.1 * t + 0.4)])
    qd = trajectory_io.differentiate(t, q)
    qdd = trajectory_io.differentiate(t, qd)
    model = cli.load_model('planar_rr')
    return t, q, qd, qdd, dynamics.inverse_dynamics(model, q, qd, qdd)


@pytest.fixture
def data_csv(tmp_path):
    t, q, qd, _, effort = samples()
    path = tmp_path / 'data.csv'
    sources.write_samples_csv(path, NAMES, t, q, effort, qd)
    return path


# ---------------------------------------------------------------------------- outputs
@pytest.mark.parametrize(
    'argv',
    [
        ['external-torque', '--config', 'planar_rr', '--data', '{x}', '--out', '{x}'],
        ['identify', '--config', 'planar_rr', '--data', '{x}', '--out', '{x}', '--force'],
        ['annotate', '--config', 'planar_rr', '--trajectory', '{x}', '--out', '{x}', '--force'],
    ],
)
def test_an_output_that_is_an_input_is_refused(capsys, data_csv, argv):
    before = data_csv.read_bytes()
    line = refused(capsys, *[a.format(x=data_csv) for a in argv], match='is also the input')
    assert str(data_csv) in line
    assert data_csv.read_bytes() == before


def test_an_existing_output_needs_force(capsys, tmp_path):
    out = tmp_path / 'traj.csv'
    out.write_text('keep me\n')
    argv = ['example-trajectory', '--config', 'planar_rr', '--out', out]
    refused(capsys, *argv, match='exists; add --force')
    assert out.read_text() == 'keep me\n'
    rc, _, err = run(capsys, *argv, '--force')
    assert rc == 0, err
    assert out.read_text().startswith('t,q_joint1')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['traj.csv']


@pytest.mark.parametrize(
    'where, match',
    [
        (lambda d: d, 'is a directory'),
        (lambda d: d / 'missing' / 'x.csv', 'no such folder'),
        (lambda d: d / 'file.txt' / 'x.csv', 'is a file, not a folder'),
        (lambda d: Path('/dev/full'), 'not a regular file'),
    ],
)
def test_an_unwritable_output_is_refused_before_any_work(capsys, tmp_path, where, match):
    (tmp_path / 'file.txt').write_text('x')
    out = where(tmp_path)
    refused(capsys, 'example-trajectory', '--config', 'planar_rr', '--out', out, '--force',
            match=match)
    assert (tmp_path / 'file.txt').read_text() == 'x'


@pytest.mark.skipif(os.geteuid() == 0, reason='root writes into read-only folders')
def test_a_read_only_folder_is_refused(capsys, tmp_path):
    folder = tmp_path / 'ro'
    folder.mkdir()
    folder.chmod(0o500)
    try:
        refused(capsys, 'example-trajectory', '--config', 'planar_rr', '--out',
                folder / 'x.csv', match='is not writable')
    finally:
        folder.chmod(0o700)


def test_a_full_disk_leaves_the_old_file_and_no_partial_one(capsys, tmp_path, monkeypatch):
    out = tmp_path / 'r.csv'
    out.write_text('the old result\n')
    real = trajectory_io.write_csv_rows

    def full_disk(writer, rows):
        real(writer, rows[:10])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(trajectory_io, 'write_csv_rows', full_disk)
    refused(capsys, 'example-trajectory', '--config', 'planar_rr', '--out', out, '--force',
            match=f'--out {out}: No space left on device')
    assert out.read_text() == 'the old result\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r.csv']


# ---------------------------------------------------------------------------- numbers
@pytest.mark.parametrize('damping', ['-1', 'nan', 'inf'])
def test_external_torque_damping_out_of_range(capsys, tmp_path, data_csv, damping):
    out = tmp_path / 'r.csv'
    refused(capsys, 'external-torque', '--config', 'planar_rr', '--data', data_csv, '--out',
            out, '--damping', damping, match='--damping: expected a finite value >= 0')
    assert not out.exists()


@pytest.mark.parametrize(
    'extra, match',
    [
        (['--rate', '1e9'], 'samples, expected > 0 and at most'),
        (['--harmonics', '1000000'], 'harmonics: expected 3'),
        (['--duration', '1e9', '--rate', '0.001'], 'duration: expected 0 < duration'),
    ],
)
def test_excitation_sizes_are_bounded_before_allocating(capsys, tmp_path, extra, match):
    out = tmp_path / 'e.csv'
    refused(capsys, 'excitation', '--config', 'planar_rr', '--out', out, *extra, match=match)
    assert not out.exists()


def test_identify_with_an_effort_of_1e308(capsys, tmp_path):
    pytest.importorskip('cvxpy')
    t, q, qd, qdd, effort = samples()
    effort[7, 1] = 1e308
    data = tmp_path / 'data.csv'
    sources.write_samples_csv(data, NAMES, t, q, effort, qd, qdd)
    refused(capsys, 'identify', '--config', 'planar_rr', '--data', data, '--out',
            tmp_path / 'id.yaml', '--workers', '0', '--quiet', match='too large to square')
    assert not (tmp_path / 'id.yaml').exists()


# ---------------------------------------------------------------------------- bags, CSV
def _bag(tmp_path, storage):
    pytest.importorskip('rosbags')
    t, q, qd, _, effort = samples()
    bag = tmp_path / f'bag_{storage}'
    sources.write_joint_state_bag(bag, NAMES, t, q, effort, qd, storage=storage)
    return bag, next(bag.glob('*.mcap' if storage == 'mcap' else '*.db3'))


def _truncate_sqlite(path):
    size = path.stat().st_size
    with open(path, 'r+b') as fh:
        fh.truncate(size // 2)


def _corrupt_bytes(path):
    raw = bytearray(path.read_bytes())
    middle = len(raw) // 2
    raw[middle:middle + 64] = b'\xff' * 64
    path.write_bytes(bytes(raw))


COMMANDS = {
    'identify': ['identify', '--config', 'planar_rr', '--workers', '0', '--quiet', '--out'],
    'identify-payload': ['identify-payload', '--config', 'planar_rr'],
    'external-torque': ['external-torque', '--config', 'planar_rr', '--out'],
}


@pytest.mark.parametrize('command', list(COMMANDS))
@pytest.mark.parametrize(
    'storage, damage', [('sqlite3', _truncate_sqlite), ('mcap', _corrupt_bytes)]
)
def test_a_damaged_bag_is_refused_with_its_name(capsys, tmp_path, command, storage, damage):
    bag, storage_file = _bag(tmp_path, storage)
    damage(storage_file)
    argv = list(COMMANDS[command])
    if argv[-1] == '--out':
        argv.append(tmp_path / 'out.file')
    rc, _, err = run(capsys, *argv, '--data', storage_file)
    assert 'Traceback' not in err
    assert rc == 2, err
    assert str(storage_file) in err.strip().splitlines()[-1]
    assert not (tmp_path / 'out.file').exists()


@pytest.mark.parametrize(
    'text, match',
    [
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n0,0,0,1,1\n0.01,0,zero,1,1\n',
         'not a number'),
        (
            't,q_joint1,q_joint2,effort_joint1,effort_joint2\n0,0,0,1,1\n0.01,0,0,1\n',
            '4 fields, the header has 5',
        ),
        ('t,q_joint1,q_joint2\n0,0,0\n', 'effort_joint1'),
        ('\x00\x01\x02garbage', 'data.csv'),
        # one gigantic line is refused after MAX_LINE_CHARS, not read whole into memory
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n' + '0,' * (1 << 20) + '0\n',
         'line 2: longer than 1048576 characters'),
    ],
)
@pytest.mark.parametrize('command', list(COMMANDS))
def test_a_malformed_or_truncated_csv_is_refused(capsys, tmp_path, text, match, command):
    data = tmp_path / 'data.csv'
    data.write_text(text)
    argv = list(COMMANDS[command])
    if argv[-1] == '--out':
        argv.append(tmp_path / 'out.file')
    rc, _, err = run(capsys, *argv, '--data', data)
    assert 'Traceback' not in err and rc == 2, err
    assert match in err.strip().splitlines()[-1], err
    assert not (tmp_path / 'out.file').exists()


# ---------------------------------------------------------------------------- annotate
ECHO = """\
header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ''
joint_names:
- joint1
- joint2
points:
- positions:
  - 0.0
  - 0.5
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 0
- positions:
  - 0.2
  - 0.7
  velocities:
  - 0.1
  - 0.1
  accelerations: []
  effort: []
  time_from_start:
    sec: 1
    nanosec: 500000000
---
"""


@pytest.mark.parametrize('copies', [1, 2])
def test_annotate_takes_what_ros2_topic_echo_prints(capsys, tmp_path, copies):
    import yaml

    path = tmp_path / 'echo.yaml'
    path.write_text(ECHO * copies)
    rc, out, err = run(capsys, 'annotate', '--config', 'planar_rr', '--trajectory', path)
    assert rc == 0, err
    documents = [d for d in yaml.safe_load_all(out) if d is not None]
    assert len(documents) == copies
    model = cli.load_model('planar_rr')
    for doc in documents:
        first = doc['points'][0]
        want = dynamics.inverse_dynamics(model, [0.0, 0.5], [0.0, 0.0], [0.0, 0.0])
        np.testing.assert_allclose(first['effort'], want, rtol=1e-12)
        assert doc['points'][1]['time_from_start'] == {'sec': 1, 'nanosec': 500000000}


# ---------------------------------------------------------------------------- synthetic data
def test_the_synthetic_data_recipe_identifies_the_model(capsys, tmp_path):
    """doc/identification_data.md's recipe: excitation, synthetic-data with noise, identify."""
    pytest.importorskip('cvxpy')
    excitation, data = tmp_path / 'excitation.csv', tmp_path / 'data.csv'
    out = tmp_path / 'id.yaml'
    rc, _, err = run(capsys, 'excitation', '--config', 'planar_rr', '--duration', '10',
                     '--rate', '100', '--out', excitation)
    assert rc == 0, err
    assert err.startswith('excitation: searching')  # the wait says what it does
    rc, _, err = run(capsys, 'synthetic-data', '--config', 'planar_rr', '--trajectory',
                     excitation, '--noise', '0.05', '--seed', '1', '--out', data)
    assert rc == 0, err
    t, q, effort = (np.loadtxt(data, delimiter=',', skiprows=1, usecols=c)
                    for c in (0, (1, 2), (7, 8)))
    qd = np.loadtxt(data, delimiter=',', skiprows=1, usecols=(3, 4))
    qdd = np.loadtxt(data, delimiter=',', skiprows=1, usecols=(5, 6))
    exact = dynamics.inverse_dynamics(cli.load_model('planar_rr'), q, qd, qdd)
    assert 0.04 < np.std(effort - exact) < 0.06  # the noise asked for, nothing else
    rc, stdout, err = run(capsys, 'identify', '--config', 'planar_rr', '--data', data,
                          '--out', out, '--workers', '0', '--quiet')
    assert rc == 0, err
    assert out.is_file() and len(t) == 1001
    rows = [line.split() for line in stdout.splitlines() if line.startswith(NAMES)]
    rms = [float(row[1]) for row in rows]
    assert len(rms) == 2 and all(0.04 < x < 0.06 for x in rms), stdout  # fit to the noise


def test_the_closed_form_doc_links_resolve_and_its_example_writes_no_tracked_file():
    import re

    from helpers import ROOT

    doc = ROOT / 'doc' / 'closed_form.md'
    text = doc.read_text()
    for target in re.findall(r'!\[[^\]]*\]\(([^)]+)\)', text):
        assert (doc.parent / target).is_file(), target  # relative to doc/, as renderers read it
    assert '--plot doc/' not in text  # the example would overwrite doc/panda_torques.png


# ---------------------------------------------------------------------------- streaming
def test_external_torque_streams_the_same_as_the_whole_recording(capsys, tmp_path):
    """Chunks of 5000 samples: qd differentiated across their edges as over the whole array."""
    from newton_euler_ros.observer import MomentumObserver

    model = cli.load_model('planar_rr')
    t = np.arange(12001) / 1000.0  # three chunks
    q = np.column_stack([0.8 * np.sin(1.3 * t), 0.6 * np.sin(2.1 * t + 0.4)])
    qd = trajectory_io.differentiate(t, q)
    effort = dynamics.inverse_dynamics(model, q, qd, trajectory_io.differentiate(t, qd))
    data, out = tmp_path / 'data.csv', tmp_path / 'r.csv'
    sources.write_samples_csv(data, NAMES, t, q, effort)  # no qd: the command differentiates
    rc, _, err = run(capsys, 'external-torque', '--config', 'planar_rr', '--data', data,
                     '--out', out)
    assert rc == 0, err
    assert 'external-torque: reading: 100 %' in err
    written = np.loadtxt(out, delimiter=',', skiprows=1)
    observer = MomentumObserver(model, 50.0)
    want = np.array([observer.update(*row).copy() for row in zip(t, q, qd, effort)])
    # one row per estimate the node would publish: none for the first sample of a run
    np.testing.assert_allclose(written[:, 0], t[1:], atol=1e-12)
    np.testing.assert_allclose(written[:, 1:3], want[1:], rtol=1e-8, atol=1e-12)
