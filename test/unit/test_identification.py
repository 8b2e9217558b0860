"""Identification end to end on a simulated Panda, the normal-equation contract, data
preparation and excitation trajectories.

The "true" robot is the shipped Panda with every link's mass, com and inertia perturbed by up to
±30 %, armature and viscous + Coulomb friction, simulated at 1 kHz with the library's forward
dynamics while it tracks an excitation trajectory (test/helpers/simulation.py).
"""

from pathlib import Path

from helpers import load
from helpers.simulation import perturbed
from helpers.simulation import simulate
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import identification as ident
from newton_euler_ros import inertia
from newton_euler_ros.identification import excitation
from newton_euler_ros.identification import preparation
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

pytest.importorskip('scipy')

#: Franka Emika Panda joint limits (datasheet): position [rad], velocity [rad/s], acceleration
PANDA_Q = [
    [-2.8973, 2.8973],
    [-1.7628, 1.7628],
    [-2.8973, 2.8973],
    [-3.0718, -0.0698],
    [-2.8973, 2.8973],
    [-0.0175, 3.7525],
    [-2.8973, 2.8973],
]
PANDA_QD = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
PANDA_QDD = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
NOISE = 0.05  # N·m, effort noise of the synthetic measurement
HELD_OUT = 0.2


@pytest.fixture(scope='module')
def panda():
    return load('panda')


@pytest.fixture(scope='module')
def trajectory(panda):
    return ident.excitation_trajectory(
        panda,
        duration=10.0,
        harmonics=5,
        q_limits=PANDA_Q,
        qd_limits=PANDA_QD,
        qdd_limits=PANDA_QDD,
        iterations=3,
        seed=0,
    )


@pytest.fixture(scope='module')
def true_robot(panda):
    n = panda.dof
    return perturbed(
        panda,
        spread=0.3,
        armature=np.linspace(0.4, 0.1, n),
        viscous=np.linspace(0.6, 0.2, n),
        coulomb=np.linspace(0.8, 0.3, n),
    )


@pytest.fixture(scope='module')
def recording(panda, trajectory, true_robot):
    return simulate(true_robot, panda, trajectory)


@pytest.fixture(scope='module')
def noisy(recording):
    rng = np.random.default_rng(7)
    effort = recording.effort + rng.normal(0.0, NOISE, recording.effort.shape)
    return ident.prepare(recording.t, recording.q, effort)  # qd, qdd from the positions


def test_simulation_is_exact_inverse_dynamics(recording, true_robot):
    tau = dyn.inverse_dynamics(true_robot, recording.q, recording.qd, recording.qdd)
    assert np.max(np.abs(tau - recording.effort)) <= 1e-10


def test_noise_free_recovers_the_base_parameters(panda, true_robot, recording):
    result = ident.identify(panda, recording)
    beta = result.base_parameters.of(true_robot)
    assert np.linalg.norm(result.base - beta) <= 1e-8 * np.linalg.norm(beta)
    assert result.samples == len(recording) == 10001
    assert result.condition_number < 100.0
    assert np.max(result.nrmse) <= 1e-6


@pytest.mark.parametrize('method', ('ols', 'wls', 'consistent'))
def test_noisy_data_predicts_held_out_effort_within_one_percent(panda, noisy, method):
    fit, validation = noisy.split(HELD_OUT)
    result = ident.identify(panda, fit, method=method)
    held_out = ident.normal_equations(panda, validation, result.base_parameters)
    nrmse = held_out.nrmse(result.base)
    print(f'\n{method}: held-out NRMSE per joint {np.round(100 * nrmse, 3)} %')
    assert np.all(nrmse <= 0.01)
    assert np.all(result.std > 0.0) and np.all(np.isfinite(result.std))


def test_consistent_model_passes_the_physical_checks(panda, noisy, recording):
    fit, validation = noisy.split(HELD_OUT)
    result = ident.identify(panda, fit, method='consistent')
    model = result.model
    assert result.model_error is None and model is not None
    assert model.warnings == ()  # no triangle-inequality violation
    for joint in model.joints:
        assert joint.mass > 0.0
        assert np.linalg.eigvalsh(joint.inertia)[0] >= 0.0
        assert inertia.triangle_violations(joint.inertia) == []
    assert np.all(model.armature >= 0.0)
    assert np.all(model.friction.viscous >= 0.0) and np.all(model.friction.coulomb >= 0.0)
    # the model reproduces the estimate it reports
    assert np.allclose(result.base_parameters.of(model), result.base, rtol=0, atol=1e-9)
    # and predicts the noise-free effort of the true robot over the held-out time, on every
    # sample (reversals included), 5x below the noise (observed 0.002-0.004 N·m)
    held = recording.select(recording.t >= validation.t[0])
    tau = dyn.inverse_dynamics(model, held.q, held.qd, held.qdd)
    rms = np.sqrt(np.mean((tau - held.effort) ** 2, axis=0))
    assert np.all(rms <= NOISE / 5.0)


def test_prior_weight_keeps_unseen_directions_at_the_prior(panda, noisy):
    # link 1's mass never enters τ (vertical first axis): the data cannot move it, the prior can
    result = ident.identify(panda, noisy, method='consistent', prior_weight=1e-3)
    assert result.model.joints[0].mass == pytest.approx(panda.joints[0].mass, rel=1e-4)
    assert np.all(result.nrmse <= 0.01)


def test_ols_model_keeps_prior_dependent_entries(panda, recording):
    result = ident.identify(panda, recording, method='ols', friction=False, armature=False)
    base = result.base_parameters
    assert set(base.fixed) == set(range(70, 91))
    pi = result.pi
    assert np.array_equal(pi[base.dependent], ident.parameter_vector(panda)[base.dependent])
    assert np.allclose(base.matrix @ pi, result.base, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- the contract
def test_normal_equations_add_up_to_the_whole(panda, noisy):
    base = ident.base_parameters(panda)
    whole = ident.normal_equations(panda, noisy, base)
    thirds = np.array_split(np.arange(len(noisy)), 3)
    parts = [ident.normal_equations(panda, noisy.select(idx), base, chunk=1000) for idx in thirds]
    total = sum(parts)
    assert total.count == whole.count == len(noisy)
    for field in ('gram', 'moment', 'target_sq', 'weight_sum', 'effort_min', 'effort_max'):
        a, b = getattr(total, field), getattr(whole, field)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-9), field
    direct = ident.identify(panda, noisy)
    reduced = ident.identify_from_normal_equations(panda, total, base)
    assert np.allclose(reduced.base, direct.base, rtol=1e-9, atol=1e-10)
    other = ident.base_parameters(panda, friction=False)
    with pytest.raises(ValueError, match='different base parameters'):
        whole + ident.normal_equations(panda, noisy.select(slice(0, 50)), other)
    with pytest.raises(ValueError, match='other base parameters'):
        ident.identify_from_normal_equations(panda, whole, other)


def test_samples_validation():
    z = np.zeros((5, 2))
    with pytest.raises(ValueError, match='effort'):
        ident.Samples(np.arange(5.0), z, z, z, np.zeros((4, 2)))
    with pytest.raises(ValueError, match='missing'):
        ident.as_samples({'t': np.arange(5.0), 'q': z, 'effort': z})
    bad = z.copy()
    bad[1, 1] = np.inf
    with pytest.raises(ValueError, match='qdd: non-finite'):
        ident.Samples(np.arange(5.0), z, z, bad, z)


# ---------------------------------------------------------------------------- data preparation
def test_filtered_derivatives_of_a_parabola_are_exact():
    # q = ½ t² on every joint: q̇ = t, q̈ = 1 after the zero-phase filter and central differences
    rate, cutoff = 1000.0, 10.0
    t = np.arange(0.0, 4.0, 1.0 / rate)
    q = np.tile(0.5 * t[:, None] ** 2, (1, 3))
    effort = np.tile(2.0 + 0.1 * t[:, None], (1, 3))
    s = ident.prepare(t, q, effort, cutoff=cutoff)
    edge = preparation.edge_samples(rate, cutoff)
    assert edge == 200 and len(s) == t.size - 2 * edge
    assert s.t[0] == t[edge]
    assert np.max(np.abs(s.qdd - 1.0)) <= 1e-6
    assert np.max(np.abs(s.qd - s.t[:, None])) <= 1e-6
    assert np.max(np.abs(s.effort - (2.0 + 0.1 * s.t[:, None]))) <= 1e-9
    assert s.weights is not None and np.all(s.weights == 1.0)  # no velocity reversal


def test_filter_drops_noise_and_velocity_reversals():
    rate = 1000.0
    t = np.arange(0.0, 6.0, 1.0 / rate)
    q = np.sin(2.0 * np.pi * 0.5 * t)[:, None]
    rng = np.random.default_rng(1)
    s = ident.prepare(t, q + rng.normal(0, 1e-4, q.shape), np.zeros_like(q))
    truth = -((2.0 * np.pi * 0.5) ** 2) * np.sin(2.0 * np.pi * 0.5 * s.t)
    assert np.sqrt(np.mean((s.qdd[:, 0] - truth) ** 2)) <= 0.05
    # the velocity reverses at t = 0.5, 1.5, ...: 150 samples each side are weighted out
    zero = s.weights[:, 0] == 0.0
    assert np.all(np.abs(np.cos(np.pi * s.t[zero])) <= np.sin(np.pi * 0.151))
    assert 0.25 <= zero.mean() <= 0.35


def test_prepare_passes_complete_data_through_and_rejects_bad_timing():
    t = np.arange(0.0, 1.0, 0.001)
    q = np.zeros((t.size, 2))
    s = ident.prepare(t, q, q, qd=q, qdd=q)
    assert len(s) == t.size and s.weights is None
    jitter = t.copy()
    jitter[10] += 0.0007
    with pytest.raises(ValueError, match='uniform sampling'):
        ident.prepare(jitter, q, q)
    with pytest.raises(ValueError, match='cutoff'):
        ident.prepare(t, q, q, cutoff=600.0)


# ---------------------------------------------------------------------------- excitation
def test_excitation_rests_at_both_ends_inside_the_limits(panda, trajectory):
    t = trajectory.times(1000.0)
    q, qd, qdd = trajectory.sample(t)
    for k in (0, -1):
        assert np.max(np.abs(qd[k])) <= 1e-12 and np.max(np.abs(qdd[k])) <= 1e-12
    assert np.allclose(q[0], q[-1], rtol=0, atol=1e-12)
    lim = np.array(PANDA_Q)
    assert np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1])
    assert np.all(np.abs(qd) <= PANDA_QD) and np.all(np.abs(qdd) <= PANDA_QDD)
    # every joint uses its range: the scaling puts one limit at 95 % on each
    peaks = np.maximum.reduce(
        [
            np.abs(q - lim.mean(axis=1)).max(axis=0) / (0.5 * np.ptp(lim, axis=1)),
            np.abs(qd).max(axis=0) / PANDA_QD,
            np.abs(qdd).max(axis=0) / PANDA_QDD,
        ]
    )
    assert np.allclose(peaks, excitation.LIMIT_MARGIN, atol=1e-3)
    base = ident.base_parameters(panda)
    grid = trajectory.times(excitation.SEARCH_RATE)
    cond = excitation.stacked_condition(base, panda, *trajectory.sample(grid))
    assert cond == pytest.approx(trajectory.condition_number, rel=1e-9)
    assert trajectory.condition_number < 100.0


def test_excitation_search_lowers_the_condition_number():
    model = load('planar_rr')
    start = ident.excitation_trajectory(model, iterations=0, seed=3, starts=1)
    searched = ident.excitation_trajectory(model, iterations=30, seed=3, starts=1)
    assert searched.condition_number < start.condition_number
    with pytest.raises(ValueError, match='q_limits'):
        ident.excitation_trajectory(model, q_limits=[[1.0, 0.0], [0.0, 1.0]])


def test_urdf_limits_feed_the_excitation():
    pytest.importorskip('urdf_parser_py')
    xml = (Path(__file__).resolve().parents[1] / 'urdf' / 'arm_fixed.urdf').read_text()
    model = RobotModel.from_urdf(xml, 'base_link', 'tool0')
    assert model.joint_names == ('shoulder_pan', 'shoulder_lift', 'elbow', 'wrist')
    limits = excitation.urdf_limits(xml, model)
    assert limits == {
        'q_limits': [[-3.0, 3.0], [-2.0, 2.0], None, [-3.0, 3.0]],  # elbow: continuous
        'qd_limits': [2.0, 2.0, None, 3.0],
    }
    traj = ident.excitation_trajectory(model, iterations=0, starts=1, **limits)
    q, qd, _ = traj.sample(traj.times(1000.0))
    assert np.all(np.abs(q[:, [0, 3]]) <= 3.0) and np.all(np.abs(q[:, 1]) <= 2.0)
    assert np.all(np.abs(q[:, 2]) <= np.pi / 2)  # the default range for the continuous joint
    assert np.all(np.abs(qd) <= [2.0, 2.0, 1.0, 3.0])
