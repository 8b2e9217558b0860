"""
The node's measured-effort pipeline without ROS (newton_euler_ros.node.effort via the logic).

Observer per message, collision hysteresis, reset rules, settings, payload service logic.
"""

from types import SimpleNamespace
import warnings

from helpers import CONFIG_DIR
from helpers import load
from helpers.effort import CENTRES
from helpers.effort import exact_effort
from helpers.effort import sine_motion
from helpers.effort import STEP_FORCE
from helpers.effort import STEP_TORQUE
from newton_euler_ros import dynamics
from newton_euler_ros.model import ModelError
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node.effort import effort_thresholds
from newton_euler_ros.node.effort import payload_parameters
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
import numpy as np
import pytest

NAMES = tuple(load('panda').joint_names)


def panda_logic(**changes):
    flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
    flat.update(changes)
    return InverseDynamicsLogic(flat)


def feed(logic, t, q, qd, effort, names=NAMES):
    """One JointState per sample (stamp = t, arrival = t); the estimates."""
    out = []
    for ti, qi, qdi, ei in zip(t, q, qd, effort):
        logic.on_joint_state(names, qi, qdi, ti, ti, effort=ei)
        out.append(logic.effort_estimate)
    return out


def motion(t, t_step=np.inf):
    model = load('panda')
    q, qd, qdd = sine_motion(CENTRES['panda'], t)
    return q, qd, exact_effort(model, q, qd, qdd, t, t_step)


def test_step_gives_external_torque_wrench_and_collision_with_hysteresis():
    logic = panda_logic(**{'external_torque.gain': 100.0})
    t = np.arange(1.0, 2.0, 1e-3)
    q, qd, effort = motion(t, t_step=1.5)
    est = feed(logic, t, q, qd, effort)
    assert est[0] is None and est[1] is not None  # the first sample starts the integral
    before = [e for e, ti in zip(est, t) if ti < 1.5]
    assert not any(e.collision for e in before[1:])
    assert max(np.abs(e.residual).max() for e in before[1:]) < 1e-3
    last = est[-1]
    model = logic.model
    ext = -dynamics.jacobian(model, q[-1]).T @ np.concatenate([STEP_FORCE, STEP_TORQUE])
    assert np.abs(last.residual - ext).max() <= 0.01 * np.abs(ext).max()
    assert np.linalg.norm(last.wrench[:3] - STEP_FORCE) <= 0.01 * 20.0
    assert np.linalg.norm(last.wrench[3:] - STEP_TORQUE) <= 0.01 * 2.0
    # the joint with the largest |τ_ext| / threshold: 10 % of 87 or 12 N·m
    thresholds = effort_thresholds(model, ())
    assert np.abs(ext / thresholds).max() > 1.0
    first = next(k for k, e in enumerate(est) if e is not None and e.collision)
    ratio = np.abs(est[first].residual / thresholds).max()
    assert ratio > 1.0 and np.abs(est[first - 1].residual / thresholds).max() <= 1.0
    assert logic.effort.collisions == 1 and logic.effort.last_collision == pytest.approx(t[first])
    # the wrench goes away: collision stays true above half the threshold, then clears
    t2 = np.arange(2.0, 2.3, 1e-3)
    q2, qd2, e2 = motion(t2)
    est2 = feed(logic, t2, q2, qd2, e2)
    ratios = np.array([np.abs(e.residual / thresholds).max() for e in est2])
    flags = np.array([e.collision for e in est2])
    assert np.array_equal(flags, np.minimum.accumulate(ratios >= 0.5))
    assert flags[0] and not flags[-1]
    assert logic.effort.collisions == 1
    values = dict(logic.diagnostics(3.0)[-1][3])
    assert values['collisions'] == '1' and values['collision'] == 'False'


def test_reset_rules():
    logic = panda_logic(state_timeout=0.5)
    t = np.arange(1.0, 1.2, 1e-3)
    q, qd, effort = motion(t, t_step=0.0)
    feed(logic, t, q, qd, effort)
    eff = logic.effort
    assert np.abs(eff.last.residual).max() > 1.0
    # a gap longer than state_timeout: the next sample starts again
    later = t[-1] + 0.6
    q1, qd1, e1 = motion([later], t_step=0.0)
    assert feed(logic, [later], q1, qd1, e1) == [None]
    assert 'gap' in eff.note and eff.resets == 1
    # NaN effort of a model joint: reset, nothing published
    bad = e1[0].copy()
    bad[3] = np.nan
    logic.on_joint_state(NAMES, q1[0], qd1[0], later + 0.001, later + 0.001, effort=bad)
    assert logic.effort_estimate is None and 'panda_joint4' in eff.note
    # the same stamp again: nothing to integrate; an earlier one (unstamped now): reset
    eff.update(e1[0], q1[0], qd1[0], later + 0.002, 0.0)
    eff.update(e1[0], q1[0], qd1[0], later + 0.003, 0.0)
    assert eff.update(e1[0], q1[0], qd1[0], later + 0.003, 0.0) is None
    assert eff.observer.samples == 2
    eff.update(e1[0], q1[0], qd1[0], later + 0.001, 0.0)
    assert 'time went back' in eff.note and not eff.observer.samples > 1
    # an absurd but finite effort (above output_limit's bound): reset, nothing published
    absurd = e1[0] * 1e9
    assert eff.update(absurd, q1[0], qd1[0], later + 0.004, 0.0, bound=87e3) is None
    assert 'above the bound' in eff.note
    # the service keeps the payload window, a model change starts everything over
    feed(logic, t + 2.0, q, qd, effort)
    kept = len(eff.window)
    eff.reset('service')
    assert len(eff.window) == kept and not eff.observer.started
    logic.apply(logic.propose({'payload.mass': 1.0}))
    assert eff.note == 'reset: model changed' and len(eff.window) == 0
    assert eff.model is logic.model and eff.model.payload.mass == 1.0


def test_messages_without_effort_for_every_model_joint_are_skipped():
    logic = panda_logic()
    t = np.arange(1.0, 1.01, 1e-3)
    q, qd, effort = motion(t)
    assert feed(logic, t, q, qd, [()] * len(t)) == [None] * len(t)
    short = [e[:-1] for e in effort]
    assert feed(logic, t + 1, q, qd, short) == [None] * len(t)  # effort length != names
    assert not logic.effort.observer.started
    assert logic.outputs == 2 * len(t)  # the feed-forward is unaffected


def test_disabled_and_settings():
    logic = panda_logic(**{'external_torque.enabled': False})
    t = np.arange(1.0, 1.01, 1e-3)
    q, qd, effort = motion(t)
    assert feed(logic, t, q, qd, effort) == [None] * len(t)
    model = logic.model
    np.testing.assert_allclose(effort_thresholds(model, ()), [8.7] * 4 + [1.2] * 3)
    np.testing.assert_allclose(effort_thresholds(load('puma560'), ()), [2.0] * 6)
    with pytest.raises(ModelError, match='external_torque.threshold'):
        logic.propose({'external_torque.threshold': [1.0, 2.0]})
    with pytest.raises(ModelError, match='external_torque.gain'):
        logic.propose({'external_torque.gain': 0.0})
    logic.apply(logic.propose({'external_torque.threshold': [3.0] * 7}))
    assert list(logic.effort.thresholds) == [3.0] * 7


def test_payload_from_the_window_and_refusals():
    truth_mass, truth_com = 1.7, np.array([0.02, -0.03, 0.06])
    logic = panda_logic(**{'payload_estimation.window': 6.0})
    with pytest.raises(ValueError, match='no joint states with effort'):
        logic.effort.estimate_payload()
    truth = logic.model.with_payload(truth_mass, truth_com)
    rng = np.random.default_rng(5)
    poses = rng.uniform(-1.0, 1.0, (6, 7))
    t = np.arange(0.0, 6.0, 2e-3) + 10.0
    q = np.repeat(poses, len(t) // 6, axis=0)
    zero = np.zeros_like(q)
    effort = dynamics.inverse_dynamics(truth, q, zero, zero) + rng.normal(0.0, 0.05, q.shape)
    feed(logic, t, q, zero, effort)
    est = logic.effort.estimate_payload()
    assert abs(est.mass - truth_mass) <= 0.01 * truth_mass
    assert np.abs(est.com - truth_com).max() <= 5e-3
    params = payload_parameters(est)
    assert params['payload.inertia'] == [0.0] * 6
    logic.apply(logic.propose(params))
    assert logic.model.payload.mass == pytest.approx(est.mass)
    # one pose only: refused, with the reason
    logic2 = panda_logic()
    feed(logic2, t, np.repeat(poses[:1], len(t), axis=0), zero, effort)
    with pytest.raises(ValueError, match='1 distinct tool orientation'):
        logic2.effort.estimate_payload()


def test_joint_states_split_across_messages_give_the_same_estimates():
    """A driver publishing the joints in two messages (same stamp): the merged effort."""
    t = np.arange(1.0, 1.6, 1e-3)
    q, qd, effort = motion(t, t_step=1.3)
    whole = feed(panda_logic(), t, q, qd, effort)
    logic = panda_logic()
    head, tail = list(range(4)), list(range(4, 7))
    split = []
    for ti, qi, qdi, ei in zip(t, q, qd, effort):
        for part in (tail, head):  # the message with the first joints completes the set
            names = [NAMES[k] for k in part]
            logic.on_joint_state(names, qi[part], qdi[part], ti, ti, effort=ei[part])
            if part is tail:
                assert logic.effort_estimate is None  # the tail alone: not every joint new
        split.append(logic.effort_estimate)
    assert (whole[0], split[0]) == (None, None)
    for a, b in zip(whole[1:], split[1:]):
        np.testing.assert_allclose(b.residual, a.residual, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.wrench, a.wrench, rtol=0, atol=1e-9)
        assert b.collision == a.collision
    assert any(e.collision for e in split[1:])
    assert len(logic.effort.window) == len(t)


def test_per_joint_messages_run_the_observer_once_per_set():
    """Unstamped per-joint messages: one sample per complete set, never a partial one."""
    t = np.arange(1.0, 1.2, 1e-3)
    q, qd, effort = motion(t)
    logic = panda_logic()
    for k, (qi, qdi, ei) in enumerate(zip(q, qd, effort)):
        for j in range(7):
            one = slice(j, j + 1)
            now = t[k] + 1e-5 * j  # arrival times, no stamps
            logic.on_joint_state([NAMES[j]], qi[one], qdi[one], 0.0, now, effort=ei[one])
    assert logic.effort.observer.samples == len(t)
    assert np.abs(logic.effort.last.residual).max() < 0.05  # free motion: r stays small


def test_non_finite_and_huge_effort_reset_without_numpy_warnings():
    logic = panda_logic()
    t = np.arange(1.0, 1.01, 1e-3)
    q, qd, effort = motion(t)
    bad = effort.copy()
    bad[3, 2], bad[5, 1], bad[6, 4] = np.inf, -np.inf, np.nan
    bad[7] = [np.inf, -np.inf] + [0.0] * 5  # inf - inf in any sum
    bad[8] *= 1e300
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        feed(logic, t[:9], q[:9], qd[:9], bad[:9])
    assert logic.effort.resets == 5
    assert 'above the bound' in logic.effort.note


def _inputs(logic, case: str, k: int) -> None:
    """Give ``logic`` the case's other inputs (accelerations, a reference, a contact wrench)."""
    rng = np.random.default_rng(k)
    if case == 'accelerations':
        logic.on_accelerations(rng.uniform(-2.0, 2.0, 7).tolist(), now=1.0)
    elif case == 'reference':
        a, b, c = rng.uniform(-1.0, 1.0, (3, 7)).tolist()
        point = SimpleNamespace(positions=a, velocities=b, accelerations=c)
        logic.on_reference(list(NAMES), [point], now=1.0)
    elif case == 'contact':
        logic.on_wrench((1.0, -2.0, 3.0), (0.1, 0.2, -0.3), '', 0.0, now=1.0)


CASES = {
    'measured': {},
    'accelerations': {},
    'reference': {},
    'contact': {},
    'friction': {
        'friction.viscous': [0.3] * 7,
        'friction.coulomb': [0.2] * 7,
        'friction.static': [0.25] * 7,
    },
    'parameter contact': {'contact.force': [1.0, 2.0, -3.0]},
}


@pytest.mark.parametrize('case', list(CASES))
@pytest.mark.parametrize('jit', [True, False])
def test_outputs_with_the_observer_on_are_those_with_it_off(jit, case, monkeypatch):
    """
    The observer's step gives M(q), G(q) and the feedforward: bitwise the dynamics calls'.

    In every input mode (the step computes the feedforward torques unless a contact wrench
    arrives on the topic), with friction and with a contact wrench in the parameters.
    """
    from newton_euler_ros import _backend

    if not jit:
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    changes = CASES[case]
    on = panda_logic(**changes)
    off = panda_logic(**changes, **{'external_torque.enabled': False})
    t = np.arange(1.0, 1.05, 1e-3)
    q, qd, effort = motion(t)
    model = on.model
    for k in range(len(t)):
        for logic in (on, off):
            _inputs(logic, case, k)
        outs = [
            logic.on_joint_state(NAMES, q[k], qd[k], t[k], t[k], effort=effort[k])
            for logic in (on, off)
        ]
        assert (on.effort_estimate is not None) == (k > 0) and off.effort_estimate is None
        assert (on.effort.terms is not None) == jit
        fused = jit and k > 0 and case != 'contact'  # the first sample starts the integral
        assert (on.effort.terms is not None and on.effort.terms[2] is not None) == fused
        for field in ('tau', 'gravity', 'mass_matrix', 'mode', 'contact'):
            np.testing.assert_array_equal(getattr(outs[0], field), getattr(outs[1], field))
        np.testing.assert_array_equal(outs[0].gravity, dynamics.gravity_torques(model, q[k]))
        np.testing.assert_array_equal(outs[0].mass_matrix, dynamics.mass_matrix(model, q[k]))
    assert outs[0].mode == ('reference' if case == 'reference' else 'measured')
    assert outs[0].contact == ('topic' if case == 'contact' else 'parameters')


@pytest.mark.parametrize('jit', [True, False])
def test_output_checks_in_the_observer_step_are_those_without_it(jit, monkeypatch):
    """
    Rejections, their details and the effort-limit statistics are the same with effort.

    With effort the checks run in the observer's compiled step; without, on their own:
    accelerations that exceed effort limits, that make |τ| implausible, and that overflow.
    """
    from newton_euler_ros import _backend
    from newton_euler_ros.node import Rejected

    if not jit:
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    on, off = (panda_logic(output_limit=300.0) for _ in range(2))
    t = np.arange(1.0, 1.2, 1e-3)
    q, qd, effort = motion(t)
    rng = np.random.default_rng(5)
    fused = 0
    for k in range(len(t)):
        acc = rng.normal(0.0, 250.0, 7)
        if k % 50 == 7:
            acc[:] = 1e308  # torques overflow
        results = []
        for logic, eff in ((on, effort[k]), (off, ())):
            logic.on_accelerations(acc.tolist(), now=t[k])
            try:
                out = logic.on_joint_state(NAMES, q[k], qd[k], t[k], t[k], effort=eff)
                results.append(('published', out.tau.tolist(), out.gravity.tolist()))
            except Rejected as exc:
                results.append((exc.reason, exc.detail))
        assert results[0] == results[1]
        terms = on.effort.terms
        fused += terms is not None and terms[3] is not None
    np.testing.assert_array_equal(on.exceed_counts, off.exceed_counts)
    np.testing.assert_array_equal(on.max_effort_ratio, off.max_effort_ratio)
    assert on.rejections == off.rejections
    assert set(on.rejections) == {'output.implausible', 'output.non_finite'}
    assert 0 < off.exceed_counts.sum() and off.max_effort_ratio.max() > 1.0
    assert fused > 150 if jit else fused == 0
