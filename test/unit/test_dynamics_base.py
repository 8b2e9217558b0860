"""
The base motion of ``inverse_dynamics`` / ``forward_dynamics`` (``base=``): identities, checks.

* Free fall: a base accelerating at ``g`` (``linear_acceleration = g``) feels no gravity.
* Equivalence: a base accelerating up at ``|g|`` in zero gravity is the robot at rest in ``g``;
  a tilted mount is gravity rotated into the root frame.
* A base turning about joint 1's axis is joint 1 turning faster (the Panda's joint 1 is the
  root frame's z axis).
* ``forward_dynamics`` inverts ``inverse_dynamics`` with the same base.
* A base at rest given explicitly is ``base=None``, bit for bit.
* Bad ``base`` values raise ``ValueError`` naming the part.

Each runs compiled and plain (the plain path as ``NEWTON_EULER_JIT=0`` selects it).
"""

from helpers import load
from helpers.reference import random_states
from newton_euler_ros import _backend
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest

TOL = 1e-10
N = 6


@pytest.fixture(scope='module', params=('panda', 'stanford'))
def model(request):
    m = load(request.param)
    return m.with_friction(viscous=[0.0] * m.dof, coulomb=[0.0] * m.dof, static=[0.0] * m.dof)


def _state(model, tag):
    return random_states(model, f'{model.name}-{tag}', N)


def _base(seed, shape=(3,)):
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-3.0, 3.0, shape) for _ in range(3))


def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=TOL, atol=TOL)


def test_free_fall_feels_no_gravity(model, kernel_path):
    q, qd, qdd = _state(model, 'fall')
    falling = (np.zeros(3), np.zeros(3), model.gravity)
    expected = dyn.inverse_dynamics(model, q, qd, qdd, gravity=False)
    _close(dyn.inverse_dynamics(model, q, qd, qdd, base=falling), expected)
    for i in range(N):
        _close(dyn.inverse_dynamics(model, q[i], qd[i], qdd[i], base=falling), expected[i])


def test_accelerating_up_in_zero_gravity_is_gravity(model, kernel_path):
    """Einstein's lift: an upward ``|g|`` with no gravity is the robot standing in ``g``."""
    q, qd, qdd = _state(model, 'lift')
    weightless = model.with_gravity([0.0, 0.0, 0.0])
    up = (np.zeros(3), np.zeros(3), -model.gravity)
    standing = dyn.inverse_dynamics(model, q, qd, qdd)
    _close(dyn.inverse_dynamics(weightless, q, qd, qdd, base=up), standing)
    # gravity=False drops the model's gravity, never the base's acceleration
    _close(
        dyn.inverse_dynamics(model, q, qd, qdd, gravity=False, base=up),
        dyn.inverse_dynamics(model, q, qd, qdd),
    )


def test_tilted_mount_is_rotated_gravity(model, kernel_path):
    """
    A mount tilted by ``R`` (root frame in the world): gravity in root components is ``Rᵀg``.

    The same as a weightless model whose base accelerates up at ``−Rᵀg`` (the specific force
    an IMU on the base reads).
    """
    q, qd, qdd = _state(model, 'tilt')
    c, s = np.cos(0.7), np.sin(0.7)
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # 0.7 rad about x
    g_root = tilt.T @ np.array([0.0, 0.0, -9.81])
    tilted = model.with_gravity(g_root)
    specific_force = (np.zeros(3), np.zeros(3), -g_root)
    weightless = model.with_gravity([0.0, 0.0, 0.0])
    _close(
        dyn.inverse_dynamics(weightless, q, qd, qdd, base=specific_force),
        dyn.inverse_dynamics(tilted, q, qd, qdd),
    )
    tau = dyn.inverse_dynamics(tilted, q, qd, qdd)
    _close(dyn.forward_dynamics(weightless, q, qd, tau, base=specific_force), qdd)


def test_base_turning_about_joint_one_is_joint_one_turning(kernel_path):
    """
    ``ω_0``, ``ω̇_0`` about the root z axis add to ``θ̇_1``, ``θ̈_1``.

    The Panda's joint 1 turns about that axis and its origin is on it.
    """
    m = load('panda')
    m = m.with_friction(viscous=[0.0] * m.dof, coulomb=[0.0] * m.dof, static=[0.0] * m.dof)
    k = m.kernel_data()
    from newton_euler_ros import _kernels

    assert k[0, _kernels.PX] == 0.0 and k[0, _kernels.PY] == 0.0  # joint 1 on the root z axis
    np.testing.assert_array_equal(k[0, _kernels.R00:_kernels.R22 + 1], np.eye(3).reshape(9))
    q, qd, qdd = _state(m, 'turn')
    w, dw = 0.8, -2.5
    base = (np.array([0.0, 0.0, w]), np.array([0.0, 0.0, dw]), np.zeros(3))
    faster_qd, faster_qdd = qd.copy(), qdd.copy()
    faster_qd[:, 0] += w
    faster_qdd[:, 0] += dw
    _close(
        dyn.inverse_dynamics(m, q, qd, qdd, base=base),
        dyn.inverse_dynamics(m, q, faster_qd, faster_qdd),
    )


def test_forward_dynamics_inverts_inverse_dynamics(model, kernel_path):
    q, qd, qdd = _state(model, 'inverse')
    per_sample = _base(3, (N, 3))
    tau = dyn.inverse_dynamics(model, q, qd, qdd, base=per_sample)
    _close(dyn.forward_dynamics(model, q, qd, tau, base=per_sample), qdd)
    one = _base(4)
    for i in range(N):
        t = dyn.inverse_dynamics(model, q[i], qd[i], qdd[i], base=one)
        _close(dyn.forward_dynamics(model, q[i], qd[i], t, base=one), qdd[i])
        lists = (q[i].tolist(), qd[i].tolist(), t.tolist())
        _close(dyn.forward_dynamics(model, *lists, base=one), qdd[i])
    # a moving base changes the bias, never M: M Θ̈ = τ − RNEA(Θ, Θ̇, 0) of that base
    m = dyn.mass_matrix(model, q)
    bias = dyn.inverse_dynamics(model, q, qd, np.zeros_like(q), base=per_sample)
    moving = dyn.forward_dynamics(model, q, qd, tau, base=per_sample)
    _close(np.einsum('bij,bj->bi', m, moving), tau - bias)
    assert not np.allclose(dyn.forward_dynamics(model, q, qd, tau), qdd)  # the base matters


def test_mixed_per_sample_and_shared_parts(model, kernel_path):
    q, qd, qdd = _state(model, 'mixed')
    w, dw, a = _base(5, (N, 3))
    shared_dw = dw[2]
    tau = dyn.inverse_dynamics(model, q, qd, qdd, base=(w, shared_dw, a))
    for i in range(N):
        one = (w[i], shared_dw, a[i])
        _close(tau[i], dyn.inverse_dynamics(model, q[i], qd[i], qdd[i], base=one))


def test_base_at_rest_is_the_fixed_base_bit_for_bit(model, kernel_path):
    q, qd, qdd = _state(model, 'rest')
    rest = (np.zeros(3), np.zeros(3), np.zeros(3))
    for args in ((q, qd, qdd), (q[0], qd[0], qdd[0])):
        fixed = dyn.inverse_dynamics(model, *args)
        assert dyn.inverse_dynamics(model, *args, base=rest).tobytes() == fixed.tobytes()
        fixed = dyn.forward_dynamics(model, *args)
        assert dyn.forward_dynamics(model, *args, base=rest).tobytes() == fixed.tobytes()


Z3 = np.zeros(3)


@pytest.mark.parametrize(
    'base, message',
    [
        ((np.zeros(3), np.zeros(3)), r'base: expected \(angular_velocity, angular_acceleration'),
        (np.zeros(9), r'base: expected \(angular_velocity'),
        ((np.zeros(2), Z3, Z3), r'base\.angular_velocity: expected shape \(3,\)'),
        ((Z3, np.zeros((2, 3)), Z3), r'base\.angular_acceleration: expected shape'),
        ((Z3, Z3, ['a', 0, 0]), r'base\.linear_acceleration: expected 3 numbers'),
        ((Z3, [0.0, np.nan, 0.0], Z3), r'base\.angular_acceleration: non-finite .* y'),
        ((Z3, Z3, [0.0, 0.0, np.inf]), r'base\.linear_acceleration: non-finite .* z'),
    ],
)
def test_bad_base_names_the_part(model, kernel_path, base, message):
    n = model.dof
    with pytest.raises(ValueError, match=message):
        dyn.inverse_dynamics(model, np.zeros(n), np.zeros(n), np.zeros(n), base=base)
    with pytest.raises(ValueError, match=message):
        dyn.forward_dynamics(model, np.zeros(n), np.zeros(n), np.zeros(n), base=base)


def test_bad_batch_base_names_the_part_and_sample(model, kernel_path):
    z = np.zeros((N, model.dof))
    wrong_count = (np.zeros((N + 1, 3)), np.zeros(3), np.zeros(3))
    wanted = rf'base\.angular_velocity: expected shape \(3,\) or \({N}, 3\)'
    with pytest.raises(ValueError, match=wanted):
        dyn.inverse_dynamics(model, z, z, z, base=wrong_count)
    a = np.zeros((N, 3))
    a[4, 0] = np.nan
    wanted = r'base\.linear_acceleration: non-finite value in component x \(sample 4\)'
    with pytest.raises(ValueError, match=wanted):
        dyn.forward_dynamics(model, z, z, z, base=(np.zeros(3), np.zeros(3), a))


def test_moving_base_entry_is_the_general_path_bit_for_bit(monkeypatch):
    """The compiled single call of a moving base (``rnea_moving_entry``) changes no bit."""
    if _backend.compiled() is None:
        pytest.skip(f'numba path unavailable: {_backend.jit_status()}')
    from newton_euler_ros import joint_space

    m = load('panda').with_friction(viscous=[0.3] * 7, coulomb=[0.5] * 7, static=[0.6] * 7)
    q, qd, qdd = _state(m, 'entry')
    bases = [_base(7 + i) for i in range(N)]
    cases = [(g, i) for g in (True, False) for i in range(N)]
    fast = [
        dyn.inverse_dynamics(m, q[i], qd[i], qdd[i], gravity=g, base=bases[i]) for g, i in cases
    ]
    jit = _backend.compiled()
    assert joint_space.moving_base_rnea(jit, m, q[0], qd[0], qdd[0], True, bases[0]) is not None
    monkeypatch.setattr(joint_space, 'moving_base_rnea', lambda *args: None)
    for (g, i), tau in zip(cases, fast):
        general = dyn.inverse_dynamics(m, q[i], qd[i], qdd[i], gravity=g, base=bases[i])
        assert tau.tobytes() == general.tobytes()
