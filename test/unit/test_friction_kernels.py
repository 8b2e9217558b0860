"""
Friction inside the kernels (doc/equations.md §9): the single calls, the batches, the plain path.

The reference is the rule written with numpy's own ``where``/``sign``/``clip`` (what the
dynamics functions computed after the kernel before the friction moved into it): the kernels
must give the same values bit for bit, inside the velocity band too.
"""

from pathlib import Path

from newton_euler_ros import _backend
from newton_euler_ros import _kernels
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.kernel_inputs import ext_row
from newton_euler_ros.kernel_inputs import FRICTION_ID_ROW
from newton_euler_ros.kernel_inputs import FRICTION_NO_GRAVITY_ROW
from newton_euler_ros.kernel_inputs import ID_ROW
from newton_euler_ros.kernel_inputs import NO_GRAVITY_ROW
from newton_euler_ros.kernel_inputs import plain_args
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

URDF = Path(__file__).resolve().parents[1] / 'urdf'


def reference_friction(friction, qd, qdd):
    """Return the §9 rule by numpy's ``where``, ``sign`` and ``clip`` (``qdd`` None: λ unused)."""
    vt, la = friction.velocity_threshold, friction.breakaway_lookahead
    u = qd if (qdd is None or la == 0.0) else qd + la * qdd
    moving = np.abs(qd) > vt
    coulomb = np.where(
        moving, friction.coulomb * np.sign(qd), friction.static * np.clip(u / vt, -1.0, 1.0)
    )
    return coulomb + friction.viscous * qd


def allegro_finger(**friction) -> RobotModel:
    """Return the Allegro hand's index finger (4 joints, URDF damping, friction), ``friction``."""
    m = RobotModel.from_description_file(
        URDF / 'allegro_right_hand.urdf', 'palm_link', 'link_3.0_tip'
    )
    return m.with_friction(**friction) if friction else m


def states(n: int, count: int, seed: int = 0):
    """``(q, qd, qdd)`` of ``count`` samples: a third moving, a third in the band, a third at 0."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.5, 1.5, (count, n))
    qd = rng.uniform(-1.0, 1.0, (count, n)) * rng.choice([1.0, 1e-3, 0.0], (count, n))
    qdd = rng.uniform(-3.0, 3.0, (count, n))
    return q, qd, qdd


LOOKAHEAD = {'static': [12.0, 6.0, 11.0, 13.0], 'velocity_threshold': 2e-3,
             'breakaway_lookahead': 0.05}


def test_the_kernel_row_and_pack_carry_the_friction():
    m = allegro_finger(**LOOKAHEAD)
    k, p, n = m.kernel_data(), m.kernel_pack.data, m.dof
    f = m.friction
    assert k.shape[1] == _kernels.KERNEL_WIDTH == 28  # then the PARENT column
    np.testing.assert_array_equal(k[:n, _kernels.VISCOUS], f.viscous)
    np.testing.assert_array_equal(k[:n, _kernels.COULOMB], f.coulomb)
    np.testing.assert_array_equal(k[:n, _kernels.STATIC], f.static)
    for row in (FRICTION_ID_ROW, FRICTION_NO_GRAVITY_ROW):
        assert p[n + row, _kernels.FRICTION_BAND] == 2e-3
        assert p[n + row, _kernels.FRICTION_LOOKAHEAD] == 0.05
    for row in (ID_ROW, NO_GRAVITY_ROW, _kernels.PACK_GRAVITY):
        assert p[n + row, _kernels.FRICTION_BAND] == 0.0  # the rigid body alone
    bare = m.with_friction(viscous=[0.0] * n, coulomb=[0.0] * n, static=[0.0] * n)
    assert not bare.kernel_pack.data[n + FRICTION_ID_ROW, _kernels.FRICTION_BAND]


@pytest.mark.skipif(_backend.compiled() is None, reason='numba not installed')
def test_the_compiled_entry_adds_the_friction_itself():
    """``rnea_entry`` on a friction row: the rigid-body torques plus §9, in the one call."""
    jit = _backend.compiled()
    m = allegro_finger(**LOOKAHEAD)
    p, n = m.kernel_pack.data, m.dof
    for q, qd, qdd in zip(*states(n, 30)):
        rigid, rubbing = np.empty(n), np.empty(n)
        assert jit.rnea_entry(p, ID_ROW, q, qd, qdd, rigid)
        assert jit.rnea_entry(p, FRICTION_ID_ROW, q, qd, qdd, rubbing)
        np.testing.assert_array_equal(rubbing, rigid + reference_friction(m.friction, qd, qdd))
        assert jit.rnea_entry(p, FRICTION_NO_GRAVITY_ROW, q, qd, qdd, rubbing)
        assert jit.rnea_entry(p, NO_GRAVITY_ROW, q, qd, qdd, rigid)
        np.testing.assert_array_equal(rubbing, rigid + reference_friction(m.friction, qd, qdd))


def test_the_plain_kernel_adds_the_friction_of_an_ext_with_a_band():
    m = allegro_finger(**LOOKAHEAD)
    n = m.dof
    for q, qd, qdd in zip(*states(n, 20, seed=1)):
        tau, rigid = [0.0] * n, [0.0] * n
        args = plain_args(m, q, qd, qdd)
        with_band = ext_row(m.gravity, (0, 0, 0), (0, 0, 0), friction=m.friction)
        _kernels.rnea(*args, with_band.tolist(), tau)
        _kernels.rnea(*args, ext_row(m.gravity, (0, 0, 0), (0, 0, 0)).tolist(), rigid)
        np.testing.assert_array_equal(
            tau, np.array(rigid) + reference_friction(m.friction, qd, qdd)
        )


@pytest.mark.parametrize('friction', ({}, LOOKAHEAD))
def test_inverse_dynamics_with_friction_on_every_path(kernel_path, friction):
    """Single arrays, lists, batches, a moving base: the rigid body plus the §9 friction."""
    m = allegro_finger(**friction)
    q, qd, qdd = states(m.dof, 40, seed=2)
    ref = reference_friction(m.friction, qd, qdd)
    rigid = dyn.inverse_dynamics(m, q, qd, qdd, friction=False)
    np.testing.assert_array_equal(dyn.inverse_dynamics(m, q, qd, qdd), rigid + ref)
    np.testing.assert_array_equal(dyn.friction_torques(m, q, qd, qdd), ref)
    np.testing.assert_array_equal(
        dyn.friction_torques(m, q, qd), reference_friction(m.friction, qd, None)
    )
    base = ([0.1, -0.2, 0.3], [0.0, 0.5, 0.0], [0.2, 0.0, -1.0])
    for i in range(0, 40, 7):
        one = (q[i], qd[i], qdd[i])
        np.testing.assert_array_equal(dyn.inverse_dynamics(m, *one), rigid[i] + ref[i])
        lists = [x.tolist() for x in one]
        np.testing.assert_array_equal(dyn.inverse_dynamics(m, *lists), rigid[i] + ref[i])
        np.testing.assert_array_equal(
            dyn.inverse_dynamics(m, *one, gravity=False),
            dyn.inverse_dynamics(m, *one, gravity=False, friction=False) + ref[i],
        )
        np.testing.assert_array_equal(
            dyn.inverse_dynamics(m, *one, base=base),
            dyn.inverse_dynamics(m, *one, base=base, friction=False) + ref[i],
        )
    rows = [np.tile(x, (40, 1)) for x in base]
    np.testing.assert_allclose(
        dyn.inverse_dynamics(m, q, qd, qdd, base=rows),
        dyn.inverse_dynamics(m, q, qd, qdd, base=rows, friction=False) + ref,
        rtol=1e-15, atol=1e-15,
    )


def test_the_urdf_friction_is_the_damping_and_the_friction_tags():
    """The Panda and Baxter URDFs' ``damping`` (viscous) reaches ``inverse_dynamics``."""
    for file, root, tip, viscous in (
        ('panda.urdf', 'panda_link0', 'panda_link8', 0.003),
        ('baxter_right_arm.urdf', 'right_arm_mount', 'right_gripper', 0.7),
    ):
        m = RobotModel.from_description_file(URDF / file, root, tip)
        assert m.dof == 7 and m.kernel_pack.has_friction
        np.testing.assert_array_equal(m.friction.viscous, [viscous] * 7)
        q, qd, qdd = states(7, 5, seed=3)
        np.testing.assert_allclose(
            dyn.inverse_dynamics(m, q, qd, qdd) - dyn.inverse_dynamics(m, q, qd, qdd,
                                                                       friction=False),
            viscous * qd, rtol=1e-12, atol=1e-12,
        )
