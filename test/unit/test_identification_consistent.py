"""
The physically consistent fit on clean and noisy data, 2 to 7 joints, DH and URDF models.

Noise-free efforts of a physical robot are the easy case: the consistent estimate must reach
the least-squares residual (the robot itself is a consistent solution with zero residual) and
never give NaN/Inf; on noisy data it is finite, physical and close to the WLS fit. (The shipped
puma560 and stanford and test/urdf/arm_fixed.urdf have links whose pseudo-inertia is
indefinite: no consistent model reaches their least-squares residual, so they are not here.)
"""

from helpers import ROOT
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import identification as ident
from newton_euler_ros.cli import load_model
from newton_euler_ros.identification.consistent import is_consistent
from newton_euler_ros.identification.consistent import projected
from newton_euler_ros.identification.regressor import armature_columns
import numpy as np
import pytest

pytest.importorskip('scipy')
pytest.importorskip('cvxpy')

XACRO_ARM = ROOT / 'test' / 'urdf' / 'xacro_arm' / 'arm.urdf.xacro'
ROBOTS = {
    'planar_rr (DH, 2 joints)': lambda: load_model('planar_rr'),
    'xacro arm (URDF, 2 joints)': lambda: load_model(
        str(XACRO_ARM), root='base_link', tip='tool0'
    ),
    'panda (DH, 7 joints)': lambda: load_model('panda'),
}


def _samples(model, noise=0.0):
    exc = ident.excitation_trajectory(model, duration=10.0, harmonics=5, seed=0, iterations=3)
    t = exc.times(100.0)
    q, qd, qdd = exc.sample(t)
    effort = dyn.inverse_dynamics(model, q, qd, qdd)
    if noise:
        effort = effort + np.random.default_rng(3).normal(0.0, noise, effort.shape)
    return {'t': t, 'q': q, 'qd': qd, 'qdd': qdd, 'effort': effort}


@pytest.mark.parametrize('robot', list(ROBOTS))
def test_noise_free_consistent_fit_reaches_the_least_squares_residual(robot):
    model = ROBOTS[robot]()
    samples = _samples(model)
    with np.errstate(all='raise'):  # no RuntimeWarning on the way (they came before the NaN)
        consistent = ident.identify(model, samples, method='consistent')
    wls = ident.identify(model, samples, method='wls')
    assert np.isfinite(consistent.pi).all() and consistent.model is not None
    assert np.max(consistent.nrmse) <= 1e-6, consistent.nrmse
    assert np.max(consistent.rms) <= np.max(wls.rms) + 1e-6 * np.ptp(samples['effort'])
    assert 'least-squares' in consistent.route


@pytest.mark.parametrize('robot', ['xacro arm (URDF, 2 joints)', 'panda (DH, 7 joints)'])
def test_noisy_consistent_fit_is_physical_and_near_wls(robot):
    model = ROBOTS[robot]()
    samples = _samples(model, noise=0.05)
    consistent = ident.identify(model, samples, method='consistent')
    wls = ident.identify(model, samples, method='wls')
    assert consistent.model is not None and np.isfinite(consistent.pi).all()
    assert is_consistent(consistent.pi, model.dof)
    # WLS is the unconstrained optimum: the consistent fit costs at most a few % of its RMS
    assert np.all(consistent.rms >= 0.999 * wls.rms)
    assert np.all(consistent.rms <= 1.05 * wls.rms + 1e-3), (consistent.rms, wls.rms)


def test_projection_clips_a_rounding_armature_and_keeps_a_physical_vector():
    model = load_model('panda')
    pi = ident.parameter_vector(model)
    pi[armature_columns(model.dof)] = -1e-12  # what least squares gives a robot without any
    assert not is_consistent(pi, model.dof)
    moved = projected(pi, model.dof)
    assert is_consistent(moved, model.dof)
    assert np.max(np.abs(moved - pi)) <= 1e-12


def test_overflowing_sums_are_refused_with_the_reason():
    model = load_model('planar_rr')
    samples = _samples(model)
    samples['effort'][5, 1] = 1e308  # finite, but its square is not
    for method in ident.solve.METHODS:
        with pytest.raises(ValueError, match='too large to square'):
            ident.identify(model, samples, method=method)
