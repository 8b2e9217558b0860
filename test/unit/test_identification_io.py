"""
Tests of the identification data and scale.

Identification data and scale: CSV/rosbag2 sources, halo windows, per-joint sums, the
map-reduce (local processes, Dask) and the params file of an identified model.

Data are simulated with the library's inverse dynamics of the shipped models; bags are
written with ``rosbags`` (sqlite3 and mcap) as partial, reordered JointState messages and
must give exactly the samples of the same data written as CSV.
"""

import dataclasses

from helpers import load
from helpers import ROOT
from helpers.recordings import write_simulated_csv
from newton_euler_ros import dynamics
from newton_euler_ros.identification import sources
from newton_euler_ros.identification.params_file import write_params_file
from newton_euler_ros.model import RobotModel
from newton_euler_ros.trajectory_io import example_trajectory
import numpy as np
import pytest

COLUMNS = ('t', 'q', 'qd', 'qdd', 'effort')


def simulated(model, seconds=1.0, rate=1000.0, noise=0.05, seed=0):
    """
    Return simulated samples of ``model``.

    ``(t, q, qd, qdd, effort)``: the example motion and its inverse dynamics + noise;
    ``t = k / rate`` so that nanosecond stamps hold it exactly.
    """
    traj = example_trajectory(model, duration=seconds, rate=rate)
    t = np.arange(1, len(traj) + 1) / rate
    tau = dynamics.inverse_dynamics(model, traj.q, traj.qd, traj.qdd)
    tau = tau + np.random.default_rng(seed).normal(0.0, noise, tau.shape)
    return t, traj.q, traj.qd, traj.qdd, tau


def concat(chunks):
    chunks = list(chunks)
    out = {}
    for k in COLUMNS:
        parts = [getattr(c, k) for c in chunks]
        out[k] = None if parts[0] is None else np.concatenate(parts)
    return out, [len(c) for c in chunks]


# ---------------------------------------------------------------------------- sources
@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_bag_of_partial_reordered_messages_equals_csv(tmp_path, storage):
    pytest.importorskip('rosbags')
    model = load('panda')
    t, q, qd, _, tau = simulated(model, seconds=0.5)
    names = model.joint_names
    sources.write_samples_csv(tmp_path / 'd.csv', names, t, q, tau, qd=qd)
    bag = tmp_path / 'bag'
    # two messages per sample, joints out of order, plus a joint the model does not have
    sources.write_joint_state_bag(
        bag, names, t, q, tau, qd=qd, storage=storage, groups=[[6, 2, 4, 0], [5, 1, 3]]
    )
    stats = sources.BagStats()
    from_bag, sizes = concat(sources.data_chunks(bag, names, chunk_size=128, stats=stats))
    from_csv, csv_sizes = concat(sources.data_chunks(tmp_path / 'd.csv', names, chunk_size=128))
    assert stats.messages == 2 * len(t) and stats.samples == len(t) and not stats.rejected
    assert sizes == csv_sizes and sizes[:-1] == [128] * (len(sizes) - 1)
    for k in ('t', 'q', 'qd', 'effort'):
        np.testing.assert_array_equal(from_bag[k], from_csv[k], err_msg=k)
    np.testing.assert_array_equal(from_csv['t'], t)
    np.testing.assert_array_equal(from_csv['effort'], tau)
    assert from_bag['qdd'] is None and from_csv['qdd'] is None
    storage_file = next(bag.glob('*.mcap' if storage == 'mcap' else '*.db3'))
    single, _ = concat(sources.data_chunks(storage_file, names, chunk_size=128))
    np.testing.assert_array_equal(single['q'], from_csv['q'])


def test_bag_rejects_like_the_node_and_waits_for_every_joint(tmp_path):
    pytest.importorskip('rosbags')
    from rosbags.rosbag2 import Writer

    store = sources.typestore()
    js = store.types['sensor_msgs/msg/JointState']
    header, stamp = store.types['std_msgs/msg/Header'], store.types['builtin_interfaces/msg/Time']

    def msg(k, names, pos, eff):
        return js(
            header=header(stamp=stamp(sec=k, nanosec=0), frame_id=''),
            name=names,
            position=np.array(pos, dtype=float),
            velocity=np.zeros(len(names)),
            effort=np.array(eff, dtype=float),
        )

    messages = [
        msg(1, ['joint1'], [0.1], [1.0]),  # joint2 not seen yet: no sample
        msg(2, ['joint2', 'other'], [0.2, 9.0], [2.0, 9.0]),  # first complete state
        msg(3, ['joint1'], [np.nan], [1.0]),  # rejected: non-finite position
        msg(3, ['joint1', 'joint2'], [0.3, 0.4], [np.inf, 4.0]),  # rejected: effort not finite
        msg(4, ['joint1', 'joint1'], [0.3, 0.4], [3.0, 4.0]),  # rejected: duplicate
        msg(5, ['joint1', 'joint2'], [0.5, 0.6], [5.0]),  # rejected: effort length
        msg(5, ['joint2'], [0.5], []),  # rejected: no effort
        msg(6, ['joint1'], [0.7], [7.0]),
    ]
    bag = tmp_path / 'bag'
    with Writer(bag, version=9) as writer:
        conn = writer.add_connection('/js', js.__msgtype__, typestore=store)
        for k, m in enumerate(messages):
            writer.write(conn, k + 1, store.serialize_cdr(m, js.__msgtype__))
    stats = sources.BagStats()
    data, _ = concat(sources.bag_chunks(bag, ['joint1', 'joint2'], topic='/js', stats=stats))
    np.testing.assert_array_equal(data['t'], [2.0, 6.0])
    np.testing.assert_array_equal(data['q'], [[0.1, 0.2], [0.7, 0.2]])
    np.testing.assert_array_equal(data['effort'], [[1.0, 2.0], [7.0, 2.0]])
    assert stats.rejected == {
        'joint_states.non_finite': 2,
        'joint_states.duplicate_name': 1,
        'joint_states.length_mismatch': 1,
        'joint_states.no_effort': 1,
    }
    with pytest.raises(sources.SourceError, match=r"no topic '/joint_states' \(topics: \['/js'\]"):
        list(sources.bag_chunks(bag, ['joint1', 'joint2']))


@pytest.mark.parametrize(
    'text, match',
    [
        ('t,q_joint1,effort_joint1,extra\n', "column 'extra' is not"),
        ('t,q_joint1,q_joint2\n0,1,2\n', r"missing column\(s\) 'effort_joint1', 'effort_joint2'$"),
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2,qd_joint1\n', "qd_joint2'.*for none"),
        ('t,q_joint1,joint1\n', 'duplicates column 2'),
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n# c\n0,1,2,3,4\n0,1,2,3,4\n',
         'line 4: time 0 is not after'),
        (
            't,q_joint1,q_joint2,effort_joint1,effort_joint2\n0,1,2,3,x\n',
            "line 2, field 5: not a number: 'x'",
        ),
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n0,1,2,3,nan\n', 'line 2, field 5'),
        ('t,q_joint1,q_joint2,effort_joint1,effort_joint2\n', 'no data rows'),
    ],
)
def test_csv_errors_name_the_column_or_line(tmp_path, text, match):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(sources.SourceError, match=match):
        list(sources.csv_chunks(path, ['joint1', 'joint2']))


# ---------------------------------------------------------------------------- windows
@pytest.mark.parametrize('size, halo', [(100, 7), (7, 7), (5, 7), (2000, 7)])
def test_windows_give_every_chunk_its_neighbours(size, halo):
    """
    Check that windows give every chunk its neighbours.

    Windows own every sample once, and a centred moving sum over ``halo`` neighbours
    gives, window by window on the own samples, the moving sum of the whole recording.
    """
    n = 1003
    x = np.random.default_rng(1).normal(size=(n, 1))
    chunks = []
    for a in range(0, n, size):
        part = slice(a, a + size)
        t = np.arange(n)[part] * 1.0
        chunks.append(sources.SampleChunk(t, x[part], None, None, x[part], a))
    width = 2 * halo + 1

    def moving_sum(v):
        c = np.concatenate([[0.0], np.cumsum(v[:, 0])])
        return c[width:] - c[:-width]

    if size < halo:
        with pytest.raises(ValueError, match='at least the halo'):
            list(sources.windows(iter(chunks), halo))
        return
    parts, owned = [], []
    for w in sources.windows(iter(chunks), halo):
        np.testing.assert_array_equal(w.t, np.arange(w.start, w.start + len(w)))
        owned.append(w.t[w.own])
        # the sum is valid from halo to len - halo; keep the valid ones of the window's own
        valid = np.arange(halo, len(w) - halo)
        keep = (valid >= w.own.start) & (valid < w.own.stop)
        parts.append(moving_sum(w.q)[keep])
    np.testing.assert_array_equal(np.concatenate(owned), np.arange(n))  # each sample once
    np.testing.assert_allclose(np.concatenate(parts), moving_sum(x), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- CSV ranges
def _layout_csv(path, rows, *, comments, trailing_newline, newline='\n'):
    """
    Write ``rows`` samples of two joints as CSV, optionally with comments and blank lines.

    Return the samples ``(t, q, effort)``.
    """
    t = np.arange(1, rows + 1) / 1000.0
    q = np.column_stack([np.sin(7.0 * t), np.cos(3.0 * t)])
    effort = np.column_stack([np.cos(5.0 * t), t * t])
    lines = ['# recorded by a test', '', 't,q_joint1,q_joint2,effort_joint1,effort_joint2']
    for k in range(rows):
        if comments and k % 97 == 13:
            lines += ['# a comment inside the data', '   ', '']
        lines.append(','.join(f'{v:.17g}' for v in (t[k], *q[k], *effort[k])))
    text = newline.join(lines) + (newline if trailing_newline else '')
    path.write_bytes(text.encode())
    return t, q, effort


@pytest.mark.parametrize('rows', [1, 499, 500, 1001, 1234])
@pytest.mark.parametrize('comments', [False, True])
@pytest.mark.parametrize('trailing_newline', [True, False])
@pytest.mark.parametrize('halo', [0, 120])
@pytest.mark.parametrize('newline', ['\n', '\r\n'])
def test_csv_ranges_are_the_windows_of_the_csv_chunks(
    tmp_path, rows, comments, trailing_newline, halo, newline
):
    """
    Check that each CSV range reads the window the one-process reader makes.

    The ranges of a file read in another process each (a header, comments and blank lines
    in the data, a row count not divisible by the chunk size, with and without a final
    newline, LF and CRLF) hold every row once, in order, and equal the windows of
    ``csv_chunks``.
    """
    from newton_euler_ros.identification.csv_ranges import csv_ranges

    path = tmp_path / 'd.csv'
    t, q, effort = _layout_csv(
        path, rows, comments=comments, trailing_newline=trailing_newline, newline=newline
    )
    names = ['joint1', 'joint2']
    ranges = list(csv_ranges(path, names, chunk_size=250, halo=halo))
    expected = list(sources.windows(sources.csv_chunks(path, names, chunk_size=250), halo))
    assert len(ranges) == len(expected)
    got = [r.read() for r in ranges]
    for a, b in zip(got, expected):
        assert (a.start, a.own, len(a)) == (b.start, b.own, len(b))
        for k in COLUMNS:
            x, y = getattr(a, k), getattr(b, k)
            assert x is None if y is None else np.array_equal(x, y)
    own = np.concatenate([g.t if g.own is None else g.t[g.own] for g in got])
    np.testing.assert_array_equal(own, t)  # every row once, exactly as written
    assert sum(r.count for r in ranges) == rows and ranges[-1].fraction == 1.0


def test_csv_range_reports_the_line_of_a_time_step_back(tmp_path):
    from newton_euler_ros.identification.csv_ranges import csv_ranges

    path = tmp_path / 'd.csv'
    rows = ['t,q_a,effort_a'] + [f'{0.001 * k:.3f},0,0' for k in range(1, 601)]
    rows[301] = '0.1,0,0'  # line 302: the first row of the second range goes back in time
    path.write_text('\n'.join(rows) + '\n')
    first, second = csv_ranges(path, ['a'], chunk_size=300, halo=0)
    first.read()
    with pytest.raises(sources.SourceError, match='line 302: time 0.1 is not after'):
        second.read()


# ---------------------------------------------------------------------------- params file
def _changed(model, seed=0):
    """``model`` with other inertias, armature and friction (what an identification returns)."""
    rng = np.random.default_rng(seed)
    joints = tuple(
        j.replace(
            mass=j.mass * rng.uniform(0.7, 1.3) + 0.1,
            com=np.asarray(j.com) + rng.uniform(-0.02, 0.02, 3),
            inertia=np.asarray(j.inertia) * rng.uniform(0.7, 1.3) + 0.01 * np.eye(3),
        )
        for j in model.joints
    )
    n = model.dof
    changed = dataclasses.replace(model, joints=joints).with_armature(rng.uniform(0.0, 0.3, n))
    return changed.with_friction(
        viscous=rng.uniform(0.0, 0.5, n),
        coulomb=rng.uniform(0.0, 0.5, n),
        static=rng.uniform(0.5, 0.8, n),
    )


def _states(n, count=20, seed=1):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, (3, count, n))


@pytest.mark.parametrize('name', ['planar_rr', 'puma560', 'panda', 'stanford'])
def test_params_file_of_a_dh_model_loads_back(tmp_path, name):
    model = _changed(load(name))
    path = tmp_path / 'identified.yaml'
    write_params_file(path, model, header='identified\nfrom test data')
    assert path.read_text().startswith('# identified\n# from test data\n/**:\n')
    again = RobotModel.from_yaml(path)
    assert again.description['convention'] == model.description['convention']
    np.testing.assert_array_equal(again.armature, model.armature)
    q, qd, qdd = _states(model.dof)
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(again, q, qd, qdd),
        dynamics.inverse_dynamics(model, q, qd, qdd),
        rtol=1e-12,
        atol=1e-12,
    )
    assert RobotModel.from_yaml(path, 'inverse_dynamics').dof == model.dof


def test_params_file_of_a_urdf_model_carries_the_chain(tmp_path):
    pytest.importorskip('urdf_parser_py')
    xml = (ROOT / 'test' / 'urdf' / 'arm_fixed.urdf').read_text()
    model = _changed(RobotModel.from_urdf(xml, 'base_link', 'tool0'))
    path = tmp_path / 'identified.yaml'
    write_params_file(path, model)
    import yaml

    params = yaml.safe_load(path.read_text())['/**']['ros__parameters']
    assert params['robot']['source'] == 'urdf' and '<robot' in params['robot_description']
    again = RobotModel.from_yaml(path)
    np.testing.assert_array_equal(again.armature, model.armature)
    np.testing.assert_array_equal(again.friction.static, model.friction.static)
    q, qd, qdd = _states(model.dof)
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(again, q, qd, qdd),
        dynamics.inverse_dynamics(model, q, qd, qdd),
        rtol=1e-12,
        atol=1e-12,
    )


# ---------------------------------------------------------------------------- reduction
@pytest.fixture(scope='module')
def panda_setup():
    from newton_euler_ros.identification import base_parameters

    prior = load('panda')
    return prior, base_parameters(prior)


def test_noise_free_reduction_recovers_the_base_parameters(tmp_path, panda_setup):
    from newton_euler_ros.identification import identify_from_normal_equations
    from newton_euler_ros.identification.streaming import reduce_recordings

    prior, base = panda_setup
    truth = write_simulated_csv(tmp_path / 'd.csv', prior, noise=0.0)
    paths = [tmp_path / 'd.csv']
    red, recs, _ = reduce_recordings(prior, base, paths, validate=0.25, chunk_size=700)
    assert red.fit.count == 2250 and red.held_out.count == 750
    assert (recs[0].first, recs[0].last) == (0.001, 3.0)
    assert recs[0].split == pytest.approx(3.0 - 0.25 * 2.999)  # last quarter of the time span
    result = identify_from_normal_equations(prior, red.fit, base)
    expected = base.of(truth)
    np.testing.assert_allclose(result.base, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    # from the sums: RMS = sqrt(τᵀτ − 2βᵀYᵀτ + βᵀYᵀYβ) has a round-off floor of ~1e-8 |τ|
    assert np.all(red.held_out.rms(result.base) < 1e-6)


def test_two_workers_and_dask_equal_this_process(tmp_path, panda_setup):
    from newton_euler_ros.identification.streaming import reduce_recordings

    prior, base = panda_setup
    write_simulated_csv(tmp_path / 'a.csv', prior, seconds=1.5)
    write_simulated_csv(tmp_path / 'b.csv', prior, seconds=1.0)
    paths = [tmp_path / 'a.csv', tmp_path / 'b.csv']
    kw = {'validate': 0.2, 'chunk_size': 400}
    one, _, _ = reduce_recordings(prior, base, paths, workers=0, **kw)  # this process
    two, _, _ = reduce_recordings(prior, base, paths, workers=2, **kw)
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:  # by address, as --scheduler gives it
        on_dask, _, _ = reduce_recordings(
            prior, base, paths, scheduler=cluster.scheduler_address, **kw
        )
    assert one.fit.count == 2000 and one.held_out.count == 500
    for other in (two, on_dask):  # the same additions in the same order: round-off only
        for part in ('fit', 'held_out'):
            a, b = getattr(one, part), getattr(other, part)
            assert a.count == b.count
            for name in ('gram', 'moment', 'target_sq'):
                x, y = getattr(a, name), getattr(b, name)
                np.testing.assert_allclose(y, x, rtol=0, atol=1e-12 * np.abs(x).max())


@pytest.mark.parametrize('derivatives', [True, False])
def test_two_workers_identify_what_one_worker_does(tmp_path, panda_setup, derivatives):
    """
    Check that two workers, each reading its own share of the CSV, identify what one does.

    With the derivatives in the file (no filter) and without them (filtered and
    differentiated window by window, each range with its neighbours' rows): the same normal
    equations up to round-off and the same identified parameters.
    """
    pytest.importorskip('scipy')
    from newton_euler_ros.identification import identify_from_normal_equations
    from newton_euler_ros.identification.streaming import reduce_recordings

    prior, base = panda_setup
    truth = write_simulated_csv(tmp_path / 'd.csv', prior, derivatives=derivatives)
    kw = {'validate': 0.2, 'chunk_size': 700, 'cutoff': None if derivatives else 15.0}
    one, _, _ = reduce_recordings(prior, base, [tmp_path / 'd.csv'], workers=1, **kw)
    two, _, _ = reduce_recordings(prior, base, [tmp_path / 'd.csv'], workers=2, **kw)
    edge = 0 if derivatives else 134  # 2 periods of the 15 Hz cutoff at 1 kHz, each end
    assert one.count == two.count == 3000 - 2 * edge
    for part in ('fit', 'held_out'):
        a, b = getattr(one, part), getattr(two, part)
        for name in ('gram', 'moment', 'target_sq', 'weight_sum'):
            np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=0)
    results = [
        identify_from_normal_equations(prior, r.fit, base, method='wls') for r in (one, two)
    ]
    np.testing.assert_allclose(results[1].base, results[0].base, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(results[0].base, base.of(truth), rtol=0.05, atol=0.05)


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_identification_from_a_bag_equals_the_csv_of_the_same_samples(tmp_path, storage):
    """
    Check that a bag and the CSV of the same samples identify the same parameters.

    No qdd in either (JointState has none): both go through the same filter, window by
    window, and give the same normal equations and the same identified parameters.
    """
    pytest.importorskip('rosbags')
    pytest.importorskip('scipy')
    from helpers.recordings import fourier_motion
    from helpers.recordings import measured_effort
    from helpers.recordings import true_robot
    from newton_euler_ros.identification import base_parameters
    from newton_euler_ros.identification import identify_from_normal_equations
    from newton_euler_ros.identification.streaming import reduce_recordings

    prior = load('planar_rr')
    base = base_parameters(prior)
    t, q, qd, qdd = fourier_motion(prior.dof, 4.0)
    effort = measured_effort(true_robot(prior), q, qd, qdd, noise=0.05)
    names = prior.joint_names
    sources.write_samples_csv(tmp_path / 'd.csv', names, t, q, effort, qd=qd)
    bag = tmp_path / 'bag'
    sources.write_joint_state_bag(bag, names, t, q, effort, qd, storage=storage, groups=[[1], [0]])
    kw = {'validate': 0.25, 'chunk_size': 900, 'cutoff': 15.0}
    from_csv, _, _ = reduce_recordings(prior, base, [tmp_path / 'd.csv'], **kw)
    from_bag, _, stats = reduce_recordings(prior, base, [bag], **kw)
    assert stats[str(bag)].samples == len(t) and stats[str(bag)].messages == 2 * len(t)
    edge = 134  # 2 periods of the 15 Hz cutoff at 1 kHz, dropped at both ends
    assert from_csv.count == len(t) - 2 * edge
    for part in ('fit', 'held_out'):
        a, b = getattr(from_csv, part), getattr(from_bag, part)
        np.testing.assert_array_equal(a.gram, b.gram)
        np.testing.assert_array_equal(a.moment, b.moment)
    csv_result = identify_from_normal_equations(prior, from_csv.fit, base, method='wls')
    bag_result = identify_from_normal_equations(prior, from_bag.fit, base, method='wls')
    np.testing.assert_array_equal(csv_result.base, bag_result.base)
    np.testing.assert_allclose(csv_result.base, base.of(true_robot(prior)), rtol=0.05, atol=0.02)
