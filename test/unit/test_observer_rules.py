"""
The observer's rules, shared by the node and the CLI (newton_euler_ros.external_torque).

Samples without velocity, the idle state and its one ``~/collision: false``, damping 0 on the
per-message path, the offline replay with the node's bound and resets, payload estimates that
mean nothing. No ROS.
"""

from helpers import CONFIG_DIR
from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import sine_motion
from newton_euler_ros import cli
from newton_euler_ros import dynamics
from newton_euler_ros.external_torque import plausibility_bound
from newton_euler_ros.external_torque import replay
from newton_euler_ros.identification.payload import identify_payload
from newton_euler_ros.identification.payload import MAX_COM_STD
from newton_euler_ros.identification.payload import NoPayload
from newton_euler_ros.identification.payload import PayloadError
from newton_euler_ros.identification.sources import write_samples_csv
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node.effort import DISABLED
from newton_euler_ros.node.effort import WITHOUT_VELOCITY
from newton_euler_ros.observer import external_wrench
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
import numpy as np
import pytest

MODEL = load('panda')
NAMES = tuple(MODEL.joint_names)


def panda_logic(**changes):
    flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
    flat.update(changes)
    return InverseDynamicsLogic(flat)


def motion(t, t_step=np.inf):
    q, qd, qdd = sine_motion(CENTRES['panda'], t, amplitude=0.5)
    return q, qd, exact_effort(MODEL, q, qd, qdd, t, t_step)


def feed(logic, t, q, qd, effort, *, velocity=True, arrival=None):
    """One JointState per sample (stamp = t); the estimates and the idle clears asked for."""
    out, clears = [], 0
    for k, (ti, qi, qdi, ei) in enumerate(zip(t, q, qd, effort)):
        now = ti if arrival is None else arrival[k]
        logic.on_joint_state(NAMES, qi, qdi if velocity else (), ti, now, effort=ei)
        out.append(logic.effort_estimate)
        if logic.effort_estimate is None:
            clears += logic.effort.poll(now)
    return out, clears


# -- samples without velocity (the merger sets q̇ = 0 for them)
def test_samples_without_velocity_never_feed_the_observer():
    logic = panda_logic()
    t = np.arange(1.0, 2.0, 4e-3)
    q, qd, effort = motion(t)
    est, _ = feed(logic, t, q, qd, effort, velocity=False)
    # before: q̇ = 0 gave |r| up to 17 N·m on this motion and false collisions
    assert all(e is None for e in est)
    name, level, message, values = logic.effort.status()
    assert message == WITHOUT_VELOCITY and level == 0
    assert values['samples_without_velocity'] == str(len(t))
    assert values['collision'] == 'False'


def test_one_message_without_velocity_drops_the_next_sample_only():
    logic = panda_logic()
    t = np.arange(1.0, 1.2, 4e-3)
    q, qd, effort = motion(t)
    est, _ = feed(logic, t[:20], q[:20], qd[:20], effort[:20])
    logic.on_joint_state(NAMES, q[20], (), t[20], t[20])  # positions only: q̇ := 0 merged
    assert logic.effort_estimate is None
    est, _ = feed(logic, t[21:], q[21:], qd[21:], effort[21:])
    assert est[0] is None and all(e is not None for e in est[1:])
    assert max(np.abs(e.residual).max() for e in est[1:]) < 1e-3
    assert logic.effort.without_velocity == 1


def test_velocity_that_stops_makes_the_observer_idle_and_says_why():
    logic = panda_logic()
    t = np.arange(1.0, 2.2, 4e-3)
    q, qd, effort = motion(t)
    est, clears = feed(logic, t[:100], q[:100], qd[:100], effort[:100])
    assert est[-1] is not None and clears == 0
    est, clears = feed(logic, t[100:], q[100:], qd[100:], effort[100:], velocity=False)
    assert all(e is None for e in est) and clears == 1
    assert logic.effort.status()[2] == f'idle: {WITHOUT_VELOCITY}'


# -- the idle state: one ~/collision false when the observer stops
def _in_collision(logic, start=1.0, stop=1.4):
    t = np.arange(start, stop, 1e-3)
    q, qd, effort = motion(t, t_step=start + 0.1)
    est, _ = feed(logic, t, q, qd, effort)
    assert est[-1].collision
    return t, q, qd, effort


def test_disabling_the_observer_clears_the_collision_once():
    logic = panda_logic(**{'external_torque.gain': 100.0})
    t, q, *_ = _in_collision(logic)
    logic.apply(logic.propose({'external_torque.enabled': False}))
    assert logic.effort.poll(t[-1]) is True and logic.effort.poll(t[-1] + 1.0) is False
    name, level, message, values = logic.effort.status()
    assert (level, message, values['collision']) == (0, DISABLED, 'False')
    assert values['state'] == DISABLED


def test_effort_that_stops_while_positions_come_clears_the_collision_once():
    logic = panda_logic(**{'external_torque.gain': 100.0})
    t, q, qd, _ = _in_collision(logic)
    later = t[-1] + np.arange(1, 800) * 1e-3  # positions and velocities only, 0.8 s
    qs, qds, _ = motion(later)
    clears = 0
    for ti, qi, qdi in zip(later, qs, qds):
        logic.on_joint_state(NAMES, qi, qdi, ti, ti)
        clears += logic.effort.poll(ti)
    assert clears == 1
    _, level, message, values = logic.effort.status()
    assert level == 0 and message.startswith('idle: no joint state with effort')
    assert values['collision'] == 'False'


def test_input_that_stops_clears_the_collision_on_the_timer():
    logic = panda_logic(**{'external_torque.gain': 100.0})
    t, *_ = _in_collision(logic)
    timeout = logic.settings.state_timeout
    assert logic.effort.poll(t[-1] + 0.5 * timeout) is False  # not yet
    assert logic.effort.poll(t[-1] + 1.01 * timeout) is True
    assert logic.effort.poll(t[-1] + 5.0 * timeout) is False  # once
    assert logic.effort.status()[2].startswith('idle: ')


def test_a_stream_of_nan_effort_goes_idle_after_state_timeout():
    logic = panda_logic(**{'external_torque.gain': 100.0})
    t, q, qd, effort = _in_collision(logic)
    later = t[-1] + np.arange(1, 700) * 1e-3
    qs, qds, _ = motion(later)
    nan = np.full((len(later), MODEL.dof), np.nan)
    est, clears = feed(logic, later, qs, qds, nan)
    assert all(e is None for e in est) and clears == 1
    assert 'non-finite effort' in logic.effort.status()[2]


# -- damping 0: the per-message path stays one compiled call
def test_damping_zero_takes_the_compiled_step_with_the_pseudo_inverse(monkeypatch):
    logic = panda_logic(**{'external_torque.damping': 0.0})
    t = np.arange(1.0, 1.1, 1e-3)
    q, qd, effort = motion(t, t_step=1.05)
    feed(logic, t[:3], q[:3], qd[:3], effort[:3])
    calls = []
    checked = type(logic.effort)._checked_step
    monkeypatch.setattr(
        type(logic.effort), '_checked_step',
        lambda self, *a: calls.append(a) or checked(self, *a),
    )
    est, _ = feed(logic, t[3:], q[3:], qd[3:], effort[3:])
    if dynamics.jit_status().startswith('numba'):
        assert calls == []  # before: every message took the general path
    wrench = external_wrench(MODEL, q[-1], est[-1].residual, damping=0.0)
    np.testing.assert_allclose(est[-1].wrench, wrench, rtol=1e-9, atol=1e-9)


# -- offline: the node's rules
def _csv_with(tmp_path, value, k=100):
    t = np.arange(0.0, 1.0, 1e-3)
    q, qd, effort = motion(t)
    effort[k, 1] = value
    data = tmp_path / 'run.csv'
    write_samples_csv(data, NAMES, t, q, effort, qd=qd)
    return t, q, qd, effort, data


@pytest.mark.parametrize('value', [1e308, 1.7e308, -1e308])
def test_external_torque_cli_resets_on_an_implausible_effort_like_the_node(tmp_path, value):
    t, q, qd, effort, data = _csv_with(tmp_path, value)
    out = tmp_path / 'r.csv'
    argv = ['external-torque', '--config', 'panda', '--data', str(data), '--out', str(out)]
    assert cli.main(argv) == 0
    table = np.genfromtxt(out, delimiter=',', names=True)
    values = np.column_stack([table[c] for c in table.dtype.names])
    # before: r up to 1.65e307 and collision for the remaining 900 samples; nan, -inf
    assert np.isfinite(values).all()
    r = np.column_stack([table[f'r_{j}'] for j in NAMES])
    assert np.abs(r).max() < 1e-3 and not table['collision'].any()
    assert len(table) == len(t) - 3  # the first sample, the refused one, the restart


def test_replay_gives_what_the_node_publishes():
    t = np.arange(1.0, 1.6, 1e-3)
    q, qd, effort = motion(t, t_step=1.3)
    effort[200, 3] = np.nan
    effort[400, 0] = 1e9
    logic = panda_logic()
    est, _ = feed(logic, t, q, qd, effort)
    node = [e for e in est if e is not None]
    st = logic.settings
    run = replay(
        MODEL, t, q, qd, effort, gain=st.gain, thresholds=st.threshold, damping=st.damping,
        state_timeout=st.state_timeout, output_limit=st.output_limit,
    )
    assert run.resets == logic.effort.resets == 2
    np.testing.assert_allclose(run.time, [e.time for e in node], rtol=0, atol=0)
    np.testing.assert_allclose(run.residual, [e.residual for e in node], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(run.wrench, [e.wrench for e in node], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(run.collision, [e.collision for e in node])
    assert 'non-finite effort' in run.reasons[0] and 'above the bound' in run.reasons[1]
    assert plausibility_bound(MODEL, 0.0) == pytest.approx(87_000.0)


# -- payload estimates that mean nothing
def _static_no_payload(seed, noise=1e-4, poses=6, per_pose=200):
    rng = np.random.default_rng(seed)
    q = np.repeat(rng.uniform(-1.0, 1.0, (poses, MODEL.dof)), per_pose, axis=0)
    zero = np.zeros_like(q)
    effort = dynamics.inverse_dynamics(MODEL.with_payload(), q, zero, zero)
    effort = effort + rng.normal(0.0, noise, q.shape)
    t = np.arange(len(q)) * 1e-3
    return {'t': t, 'q': q, 'qd': zero, 'qdd': zero, 'effort': effort}


@pytest.mark.parametrize('seed', range(6))
def test_no_payload_is_reported_as_such_not_estimated(seed):
    # before: about half of these gave an estimate (a com up to a metre away), half 'not
    # positive'
    with pytest.raises(NoPayload, match='no payload detected'):
        identify_payload(MODEL, _static_no_payload(seed))


def test_a_centre_of_mass_that_is_not_determined_is_refused():
    samples = _static_no_payload(0, noise=0.05)
    truth = MODEL.with_payload(0.05, [0.0, 0.0, 0.05])
    zero = samples['qd']
    samples['effort'] = dynamics.inverse_dynamics(truth, samples['q'], zero, zero) + (
        np.random.default_rng(1).normal(0.0, 0.3, zero.shape)
    )
    with pytest.raises(PayloadError, match='centre of mass not determined') as info:
        identify_payload(MODEL, samples)
    assert f'at most {MAX_COM_STD * 1e3:g} mm' in info.value.reason


def test_identify_payload_cli_says_no_payload_detected(tmp_path, capsys):
    s = _static_no_payload(2, noise=0.0)
    data = tmp_path / 'poses.csv'
    write_samples_csv(data, NAMES, s['t'], s['q'], s['effort'], qd=s['qd'])
    assert cli.main(['identify-payload', '--config', 'panda', '--data', str(data)]) == 2
    captured = capsys.readouterr()
    assert 'no payload detected' in captured.err and captured.out == ''


def test_the_payload_service_refuses_a_zero_payload():
    logic = panda_logic()
    s = _static_no_payload(3, noise=0.0, per_pose=100)
    t = 1.0 + np.arange(len(s['t'])) * 4e-3
    feed(logic, t, s['q'], s['qd'], s['effort'])
    with pytest.raises(NoPayload, match='no payload detected'):
        logic.effort.estimate_payload()
