"""Payload estimation from measured effort (noise σ = 0.05 N·m), static poses and excitation."""

import dataclasses

from helpers import load
from newton_euler_ros import dynamics
from newton_euler_ros.identification import identify_payload
from newton_euler_ros.identification import PayloadError
from newton_euler_ros.identification.payload import tool_to_link
from newton_euler_ros.identification.regressor import link_parameters
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

SIGMA = 0.05
RATE = 1000.0


def _payload(seed):
    """0.5-3 kg, centre of mass up to 10 cm off the flange, the inertia of a 12x16x20 cm box."""
    rng = np.random.default_rng(seed)
    mass = rng.uniform(0.5, 3.0)
    com = rng.normal(size=3)
    com *= rng.uniform(0.02, 0.1) / np.linalg.norm(com)
    a, b, c = 0.12, 0.16, 0.2
    inertia = mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b, 0, 0, 0])
    return mass, com, inertia


def _static_samples(arm, truth, seed, poses=6, hold=0.5):
    rng = np.random.default_rng(100 + seed)
    q = np.repeat(rng.uniform(-1.2, 1.2, (poses, arm.dof)), int(hold * RATE), axis=0)
    zero = np.zeros_like(q)
    effort = dynamics.inverse_dynamics(truth, q, zero, zero)
    effort += rng.normal(0.0, SIGMA, q.shape)
    return {'t': np.arange(len(q)) / RATE, 'q': q, 'qd': zero, 'qdd': zero, 'effort': effort}


def _excitation(arm, truth, seed, duration=10.0):
    """
    Return samples of five harmonics of 0.1 Hz per joint.

    The accelerations differentiated from qd (as the node does), the effort from the exact
    ones.
    """
    rng = np.random.default_rng(7)
    t = np.arange(0.0, duration, 1.0 / RATE)[:, None]
    q = np.zeros((t.size, arm.dof)) + rng.uniform(-0.5, 0.5, arm.dof)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    for h in range(1, 6):
        w = 2.0 * np.pi * 0.1 * h
        a, b = rng.uniform(-0.8, 0.8, (2, arm.dof)) / h
        q += (a * np.sin(w * t) - b * np.cos(w * t)) / w
        qd += a * np.cos(w * t) + b * np.sin(w * t)
        qdd += w * (b * np.cos(w * t) - a * np.sin(w * t))
    effort = dynamics.inverse_dynamics(truth, q, qd, qdd)
    effort += np.random.default_rng(200 + seed).normal(0.0, SIGMA, q.shape)
    t = t[:, 0]
    return {'t': t, 'q': q, 'qd': qd, 'qdd': np.gradient(qd, t, axis=0), 'effort': effort}


def test_tool_to_link_is_the_payload_seen_from_the_last_joint_frame():
    model = load('panda')
    model = dataclasses.replace(
        model, tool_rotation=rpy_matrix([0.3, -0.5, 1.0]), tool_translation=[0.01, 0.02, 0.1]
    )
    mass, com, inertia = _payload(1)
    with_payload = model.with_payload(mass, com, inertia)
    p = with_payload.payload
    tool = link_parameters(p.mass, p.com, p.inertia)
    r, o = model.tool_rotation, model.tool_translation
    frame_n = link_parameters(p.mass, r @ p.com + o, r @ p.inertia @ r.T)
    assert np.allclose(tool_to_link(model) @ tool, frame_n, atol=1e-15)


@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_mass_and_com_from_six_static_poses(name):
    arm = load(name)
    for seed in range(10):
        mass, com, inertia = _payload(seed)
        truth = arm.with_payload(mass, com, inertia)
        est = identify_payload(arm, _static_samples(arm, truth, seed))
        assert not est.inertia_estimated and 'mass and centre of mass only' in est.note
        assert np.all(est.inertia == 0.0)
        assert abs(est.mass - mass) <= 0.01 * mass
        assert np.abs(est.com - com).max() <= 5e-3
        assert est.mass_std < 0.01 * mass and (est.com_std < 5e-3).all()
    # the same payload, 10 noise seeds: run-to-run spread
    mass, com, inertia = _payload(0)
    truth = arm.with_payload(mass, com, inertia)
    runs = []
    for seed in range(10):
        samples = _static_samples(arm, truth, 0)
        samples['effort'] = dynamics.inverse_dynamics(
            truth, samples['q'], samples['qd'], samples['qdd']
        ) + np.random.default_rng(500 + seed).normal(0.0, SIGMA, samples['q'].shape)
        runs.append(identify_payload(arm, samples).mass)
    assert (max(runs) - min(runs)) / mass < 0.02


def test_full_parameters_from_a_ten_second_excitation():
    arm = load('panda')
    masses, inertias = [], []
    mass, com, inertia = _payload(4)
    truth = arm.with_payload(mass, com, inertia)
    for seed in range(10):
        est = identify_payload(arm, _excitation(arm, truth, seed))
        assert est.inertia_estimated
        err = np.linalg.norm(est.inertia - truth.payload.inertia)
        assert err <= 0.1 * np.linalg.norm(truth.payload.inertia)
        assert abs(est.mass - mass) <= 0.01 * mass
        assert np.abs(est.com - com).max() <= 5e-3
        masses.append(est.mass)
        inertias.append(np.trace(est.inertia))
    assert (max(masses) - min(masses)) / mass < 0.02
    assert (max(inertias) - min(inertias)) / np.trace(truth.payload.inertia) < 0.1


def test_too_few_orientations_and_non_exciting_data_are_refused_with_a_reason():
    arm = load('panda')
    truth = arm.with_payload(*_payload(2))
    few = _static_samples(arm, truth, 2, poses=3)
    with pytest.raises(PayloadError, match='3 distinct tool orientation'):
        identify_payload(arm, few)
    one = _static_samples(arm, truth, 2, poses=1)
    with pytest.raises(PayloadError) as info:
        identify_payload(arm, one, inertia=True)
    assert info.value.condition_number == np.inf
    assert 'condition number' in str(info.value)


def _window_samples(window, horizon):
    """Return the samples a window of ``horizon`` seconds keeps, as identify_payload reads them."""
    t = window['t']
    keep = t >= t[-1] - horizon
    qd = window['qd'][keep]
    return {
        't': t[keep],
        'q': window['q'][keep],
        'qd': qd,
        'qdd': np.gradient(qd, t[keep], axis=0),
        'effort': window['effort'][keep],
    }


@pytest.mark.parametrize('jit', [True, False])
@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_node_window_gives_identify_payload_of_its_samples(name, jit, monkeypatch):
    """
    The node's window (rows stored as samples arrive) equals identify_payload on its samples.

    Irregular stamps, a ring that grows, wraps and drops the oldest samples; puma560 with its
    viscous friction; without the JIT the service computes every row.
    """
    from newton_euler_ros import _backend
    from newton_euler_ros.node.payload_window import PayloadWindow

    if not jit:
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    arm = load(name)
    mass, com, inertia = _payload(3)
    data = _excitation(arm, arm.with_payload(mass, com, inertia), 3, duration=11.0)
    rng = np.random.default_rng(4)
    data['t'] = data['t'] + rng.uniform(-1e-6, 1e-6, data['t'].shape)  # uneven stamps
    window, horizon = PayloadWindow(arm, capacity=256), 6.0
    for k in range(len(data['t'])):
        row = [data[f][k] for f in ('t', 'q', 'qd', 'effort')]
        window.append(*row, horizon=row[0] - horizon)
    expected = identify_payload(arm, _window_samples(data, horizon))
    got = window.estimate()
    assert len(window) == got.samples == expected.samples
    assert window.capacity == 8192 and window.start + len(window) > 8192  # grown, wrapped
    assert got.inertia_estimated == expected.inertia_estimated == (name == 'panda')
    assert got.orientations == expected.orientations
    assert got.mass == pytest.approx(expected.mass, rel=1e-9)
    np.testing.assert_allclose(got.com, expected.com, rtol=0, atol=1e-10)
    np.testing.assert_allclose(got.inertia, expected.inertia, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.com_std, expected.com_std, rtol=1e-6)
    assert got.condition_number == pytest.approx(expected.condition_number, rel=1e-9)
    assert abs(got.mass - mass) <= 1e-3 * mass


@pytest.mark.parametrize('name', ['puma560', 'panda'])
def test_node_step_fills_the_window_as_append_does(name):
    """
    The node's one-call effort step (observer, ring, payload rows) keeps the window append does.

    The same samples through ``EffortPipeline.update`` (the compiled step reserves the ring's
    rows itself, grows it, wraps it, takes puma560's friction out) and through
    ``PayloadWindow.append``: the same rows, so the same estimate.
    """
    from types import SimpleNamespace

    from newton_euler_ros.node.effort import EffortPipeline
    from newton_euler_ros.node.payload_window import PayloadWindow

    arm = load(name)
    data = _excitation(arm, arm.with_payload(*_payload(3)), 3, duration=11.0)
    horizon = 6.0
    settings = SimpleNamespace(
        enabled=True, gain=50.0, threshold=(), damping=0.005, window=horizon, state_timeout=0.5
    )
    pipeline, window = EffortPipeline(arm, settings), PayloadWindow(arm)
    for k in range(len(data['t'])):
        t, q, qd, tau = (data[f][k] for f in ('t', 'q', 'qd', 'effort'))
        t += 1.0  # a stamp (0 would be unstamped)
        pipeline.update(tau, q, qd, t, t)
        window.append(t, q, qd, tau, t - horizon)
    node = pipeline.window
    assert node.capacity == window.capacity == 8192 and node.start + len(node) > 8192
    assert (len(node), node.start) == (len(window), window.start)
    order = window._order()
    np.testing.assert_array_equal(node.data[order], window.data[order])
    expected, got = window.estimate(), pipeline.estimate_payload()
    assert got.mass == expected.mass
    np.testing.assert_array_equal(got.inertia, expected.inertia)
    assert pipeline.observer.samples == len(data['t'])


def test_distinct_directions_is_the_greedy_count_in_order():
    """Each direction counts when more than 10° from every one counted before it."""
    from newton_euler_ros.identification.payload import distinct_directions
    from newton_euler_ros.identification.payload import ORIENTATION_SEPARATION

    rng = np.random.default_rng(8)
    random = rng.normal(size=(400, 3))
    clusters = np.repeat(rng.normal(size=(12, 3)), 30, axis=0) + rng.normal(0.0, 0.05, (360, 3))
    # pairs just inside and just outside the separation
    a = ORIENTATION_SEPARATION * np.array([1.0 - 1e-6, 1.0 + 1e-6, 2.5, 0.5])
    edge = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    edge = np.vstack([[1.0, 0.0, 0.0], edge])
    for d in (random, clusters, edge):
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        seen = []
        for x in d:
            if all(np.arccos(np.clip(x @ s, -1.0, 1.0)) > ORIENTATION_SEPARATION for s in seen):
                seen.append(x)
        assert distinct_directions(d) == len(seen)
    assert distinct_directions(edge) == 3  # [1, 0, 0], 10°+, 25° (10°- and 5° are near)
