"""The generated fast paths (newton_euler_ros.fast_paths): the table's functions, their inputs."""

import inspect

from helpers import load
from newton_euler_ros import _backend
from newton_euler_ros import dynamics as dyn
from newton_euler_ros import fast_paths
from newton_euler_ros import joint_space
import numpy as np
import pytest

#: each function of the table on ``(q, qd, third)`` states
CALLS = {
    'inverse_dynamics': lambda m, q, qd, x: dyn.inverse_dynamics(m, q, qd, x),
    'gravity_torques': lambda m, q, qd, x: dyn.gravity_torques(m, q),
    'velocity_torques': lambda m, q, qd, x: dyn.velocity_torques(m, q, qd),
    'mass_matrix': lambda m, q, qd, x: dyn.mass_matrix(m, q),
    'coriolis_matrix': lambda m, q, qd, x: dyn.coriolis_matrix(m, q, qd),
    'forward_dynamics': lambda m, q, qd, x: dyn.forward_dynamics(m, q, qd, x),
    'kinetic_energy': lambda m, q, qd, x: dyn.kinetic_energy(m, q, qd),
}


def test_every_row_makes_the_public_function_with_its_signature_and_doc():
    assert set(CALLS) == set(fast_paths.FAST_PATHS)
    for name in fast_paths.FAST_PATHS:
        public = getattr(dyn, name)
        assert public is getattr(joint_space, name)
        general = public.__wrapped__
        assert inspect.signature(public) == inspect.signature(general)
        assert public.__doc__ == general.__doc__ and public.__name__ == name


@pytest.mark.parametrize('name', CALLS)
def test_arrays_the_direct_call_must_not_take_give_the_general_paths_values(name):
    """
    Only exact float64 1-D arrays reach the compiled function without numba's type checks.

    Integer, float32, 2-D, strided, reversed, read-only and subclassed arrays give the values
    of the same numbers as plain float64 arrays (the general path converts or batches them).
    """
    m = load('puma560')
    rng = np.random.default_rng(4)
    q, qd, x = (rng.integers(-2, 3, m.dof).astype(float) for _ in range(3))
    f = CALLS[name]
    want = f(m, q, qd, x)
    wide = np.zeros((3, 2 * m.dof))
    wide[1, ::2] = q
    readonly = q.copy()
    readonly.setflags(write=False)
    for variant in (
        q.astype(np.int64), q.astype(np.float32), wide[1, ::2], q[::-1][::-1], readonly,
        q.view(np.matrix).A1, q.astype('>f8'),
    ):
        np.testing.assert_allclose(f(m, variant, qd, x), want, rtol=1e-6, atol=1e-9)
    batch = f(m, q[None, :], qd[None, :], x[None, :])
    np.testing.assert_allclose(np.reshape(batch, np.shape(want)), want, rtol=1e-12, atol=1e-12)


@pytest.mark.skipif(_backend.compiled() is None, reason='numba not installed')
def test_the_direct_call_is_the_entrys_compiled_function():
    jit = _backend.compiled()
    direct = fast_paths.direct_entry(jit.gravity_entry)
    m = load('panda')
    q, out = np.linspace(-1.0, 1.0, m.dof), np.empty(m.dof)
    assert direct(m.kernel_pack.data, q, out)
    np.testing.assert_array_equal(out, dyn.gravity_torques(m, q))

    def spy(*args):
        return True

    assert fast_paths.direct_entry(spy) is spy
