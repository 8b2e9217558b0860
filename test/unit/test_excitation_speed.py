"""
Excitation design: its work, its grid, its limits and its progress reports.

The design minimises ``cond(Y_b)`` over a grid of 20 samples per period of the highest
harmonic (doc/equations.md §11.7); the gradient comes from one batch regressor call.
"""

import io

from helpers import load
from newton_euler_ros.identification import base as base_module
from newton_euler_ros.identification import excitation
import numpy as np
import pytest

pytest.importorskip('scipy')

#: cond(Y_b) of the default Panda design (seed 0) with the search this file replaces, which
#: ran L-BFGS-B with finite differences in the free parameters
PREVIOUS_DEFAULT_CONDITION = 102.7


@pytest.fixture(scope='module')
def panda_and_base():
    model = load('panda')
    return model, excitation.base_parameters(model)


def _counting(monkeypatch):
    """Count the states every regressor call of the design evaluates."""
    count = {'calls': 0, 'states': 0}

    def wrap(function):
        def counted(model, q, qd, qdd):
            count['calls'] += 1
            count['states'] += int(np.prod(np.shape(q)[:-1])) or 1
            return function(model, q, qd, qdd)

        return counted

    monkeypatch.setattr(base_module, 'regressor', wrap(base_module.regressor))
    if hasattr(excitation, 'regressor'):  # the batch of stepped states
        monkeypatch.setattr(excitation, 'regressor', wrap(excitation.regressor))
    return count


def _assert_inside_limits(trajectory, rate, q_lim, qd_lim, qdd_lim):
    q, qd, qdd = trajectory.sample(trajectory.times(rate))
    margin = excitation.LIMIT_MARGIN * (1.0 + 1e-6)
    middle, half = q_lim.mean(axis=1), 0.5 * (q_lim[:, 1] - q_lim[:, 0])
    assert np.all(np.abs(q - middle) <= margin * half)
    assert np.all(np.abs(qd) <= margin * qd_lim)
    assert np.all(np.abs(qdd) <= margin * qdd_lim)
    for end in (0, -1):
        assert np.max(np.abs(qd[end])) <= 1e-12 and np.max(np.abs(qdd[end])) <= 1e-12


def test_default_design_is_better_conditioned_for_a_bounded_amount_of_work(
    panda_and_base, monkeypatch
):
    panda, base = panda_and_base
    count = _counting(monkeypatch)
    trajectory = excitation.excitation_trajectory(panda)
    # the search with finite differences in the free parameters evaluated 57 grids of 101
    # states per gradient, 1.49 million states for the default; this one 22 grids per
    # gradient and one per trial point: 0.30 million (measured)
    assert count['states'] <= 500_000
    assert trajectory.condition_number < 0.93 * PREVIOUS_DEFAULT_CONDITION
    grid = trajectory.times(excitation.SEARCH_RATE)  # the default design grid: 10 Hz
    assert grid.size == excitation.design_grid_size(5, 0.1, 10.0) == 101
    cond = excitation.stacked_condition(base, *trajectory.sample(grid))
    assert cond == pytest.approx(trajectory.condition_number, rel=1e-9)
    # the condition number of the design grid is that of the dense trajectory
    dense = excitation.stacked_condition(base, *trajectory.sample(trajectory.times(500.0)))
    assert dense == pytest.approx(cond, rel=0.02)


def test_long_design_uses_a_subsampled_grid_and_keeps_the_limits(panda_and_base):
    panda, base = panda_and_base
    duration = 60.0
    assert excitation.design_grid_size(5, 1.0 / duration, duration) == 101  # 1.7 Hz
    q_lim = np.tile([-2.0, 2.5], (panda.dof, 1))
    qd_lim, qdd_lim = np.full(panda.dof, 1.5), np.full(panda.dof, 4.0)
    trajectory = excitation.excitation_trajectory(
        panda, duration=duration, q_limits=q_lim, qd_limits=qd_lim, qdd_limits=qdd_lim,
        iterations=8, starts=1,
    )
    _assert_inside_limits(trajectory, 500.0, q_lim, qd_lim, qdd_lim)
    design = np.linspace(0.0, duration, 101)
    cond = excitation.stacked_condition(base, *trajectory.sample(design))
    assert cond == pytest.approx(trajectory.condition_number, rel=1e-9)
    full = excitation.stacked_condition(base, *trajectory.sample(trajectory.times(100.0)))
    assert full == pytest.approx(cond, rel=0.02)


def test_full_rate_design_keeps_the_limits_too(panda_and_base):
    panda = panda_and_base[0]
    q_lim = np.tile([-1.0, 2.0], (panda.dof, 1))
    qd_lim, qdd_lim = np.full(panda.dof, 0.8), np.full(panda.dof, 3.0)
    trajectory = excitation.excitation_trajectory(
        panda, duration=4.0, q_limits=q_lim, qd_limits=qd_lim, qdd_limits=qdd_lim,
        iterations=3, starts=1, design_samples=401,  # 100 Hz: the rate it is sampled at
    )
    _assert_inside_limits(trajectory, 100.0, q_lim, qd_lim, qdd_lim)
    _assert_inside_limits(trajectory, 1000.0, q_lim, qd_lim, qdd_lim)
    with pytest.raises(ValueError, match='design_samples'):
        excitation.excitation_trajectory(panda, design_samples=1)


def test_gradient_matches_central_differences(panda_and_base):
    panda, base = panda_and_base
    duration, harmonics = 10.0, 5
    limits = (
        np.tile([-np.pi / 2, np.pi / 2], (panda.dof, 1)),
        np.ones(panda.dof),
        np.full(panda.dof, 5.0),
    )
    basis = excitation._rest_basis(harmonics, 0.1, duration)
    problem = excitation._Problem(panda, basis, harmonics, 0.1, duration, limits, base, 101)
    x = np.random.default_rng(4).normal(size=panda.dof * basis.shape[1])
    cost, grad = problem.cost_and_gradient(x)
    assert cost == pytest.approx(problem.cost(x), rel=1e-12)
    step = 1e-6
    numeric = [
        (problem.cost(x + step * e) - problem.cost(x - step * e)) / (2 * step)
        for e in np.eye(x.size)
    ]
    # forward differences of the regressor in the states: O(step) off, 1e-4 relative here
    assert np.max(np.abs(grad - numeric)) <= 1e-3 * np.max(np.abs(grad))


def test_gradient_in_several_regressor_calls_is_the_one_in_one_call(panda_and_base, monkeypatch):
    panda, base = panda_and_base
    limits = (np.tile([-1.0, 1.0], (panda.dof, 1)), np.ones(panda.dof), np.full(panda.dof, 5.0))
    basis = excitation._rest_basis(5, 0.2, 5.0)
    problem = excitation._Problem(panda, basis, 5, 0.2, 5.0, limits, base, 101)
    x = np.random.default_rng(5).normal(size=panda.dof * basis.shape[1])
    whole = problem.cost_and_gradient(x)
    monkeypatch.setattr(excitation, 'STEP_BATCH', 250)  # 2 state sets per call
    parts = problem.cost_and_gradient(x)
    assert parts[0] == whole[0]
    np.testing.assert_allclose(parts[1], whole[1], rtol=0, atol=1e-12)
    assert excitation.design_grid_size(100, 1.0, 3600.0) == excitation.MAX_DESIGN_SAMPLES


def test_progress_is_reported_every_step_and_at_the_end():
    model = load('planar_rr')
    calls = []
    trajectory = excitation.excitation_trajectory(
        model, iterations=6, starts=2, progress=lambda *args: calls.append(args)
    )
    steps = [c[0] for c in calls]
    assert all(c[1] == 12 for c in calls)
    assert steps == sorted(steps) and steps[-1] == 12 and len(calls) >= 3
    assert calls[-1][2] == trajectory.condition_number
    assert all(np.isfinite(c[2]) and c[2] >= 1.0 for c in calls)


def test_progress_printer_is_silent_for_two_seconds_then_prints_once_a_second():
    now = [100.0]
    stream = io.StringIO()
    report = excitation.progress_printer(stream, clock=lambda: now[0])
    for clock, step in ((101.9, 1), (102.1, 2), (102.6, 3), (103.2, 4), (103.3, 5)):
        now[0] = clock
        report(step, 5, 42.0)
    lines = stream.getvalue().splitlines()
    assert lines == [
        'excitation: step 2/5, condition number 42 (2.1 s)',
        'excitation: step 4/5, condition number 42 (3.2 s)',
        'excitation: step 5/5, condition number 42 (3.3 s)',
    ]
    quiet = io.StringIO()
    excitation.progress_printer(quiet)(5, 5, 42.0)  # a design that took less than 2 s
    assert quiet.getvalue() == ''
