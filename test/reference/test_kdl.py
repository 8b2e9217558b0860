"""
Cross-check against Orocos KDL (PyKDL) on every shipped config.

With and without a payload and a contact wrench: ChainIdSolver_RNE torques, ChainDynParam
mass matrix / gravity / Coriolis, the Jacobian and the forward kinematics. Tolerance 1e-9
(observed ~1e-13).

The KDL chain is built from ``model.joints`` (test/reference.py). KDL's external wrenches are
wrenches ON the segments in their tip frames: the contact enters as ``-(f, n)`` on the last
segment, whose tip frame is the tool frame. Gravity is given to the solvers as a vector.
"""

from helpers import load
from helpers import SHIPPED
from helpers.reference import kdl_array
from helpers.reference import kdl_chain
from helpers.reference import kdl_to_numpy
from helpers.reference import MaxDiff
from helpers.reference import random_states
from newton_euler_ros import dynamics as dyn
import numpy as np
import pytest

try:
    import PyKDL as kdl
except ImportError as exc:  # pragma: no cover - the venv links Debian's python3-pykdl
    pytest.skip(f'PyKDL not importable ({exc}); run `make kdl`', allow_module_level=True)

TOL = 1e-9
PAYLOAD = {
    'mass': 2.2,
    'com': [0.03, -0.01, 0.06],
    'inertia': [0.012, 0.018, 0.01, 0.001, -0.002, 0.0015],
}
CONTACT = ([4.0, -3.0, 7.5], [0.6, 0.2, -0.9])
DIFFS = MaxDiff('KDL', TOL)


@pytest.fixture(
    scope='module',
    params=[(n, v) for n in SHIPPED for v in ('bare', 'loaded')],
    ids=lambda p: f'{p[0]}-{p[1]}',
)
def case(request):
    name, variant = request.param
    model = load(name)
    model = model.with_friction(
        viscous=[0.0] * model.dof, coulomb=[0.0] * model.dof, static=[0.0] * model.dof
    )
    if variant == 'loaded':
        model = model.with_payload(**PAYLOAD).with_contact(*CONTACT)
    chain = kdl_chain(model)
    assert chain.getNrOfJoints() == model.dof and chain.getNrOfSegments() == model.dof + 1
    q, qd, qdd = random_states(model, f'kdl-{name}-{variant}', 10)
    return model, chain, q, qd, qdd, f'{name}-{variant}'


@pytest.fixture(scope='module', autouse=True)
def report():
    yield
    DIFFS.report()


_check = DIFFS.check


def _gravity(model):
    return kdl.Vector(*np.asarray(model.gravity, dtype=float).tolist())


def test_rne_inverse_dynamics_with_contact(case):
    model, chain, q, qd, qdd, tag = case
    solver = kdl.ChainIdSolver_RNE(chain, _gravity(model))
    wrenches = [kdl.Wrench() for _ in range(chain.getNrOfSegments())]
    f, n = model.contact.force, model.contact.torque
    wrenches[-1] = kdl.Wrench(
        kdl.Vector(*(-f).tolist()), kdl.Vector(*(-n).tolist())
    )  # ON the robot
    out = kdl.JntArray(model.dof)
    for x, v, a in zip(q, qd, qdd):
        assert solver.CartToJnt(kdl_array(x), kdl_array(v), kdl_array(a), wrenches, out) >= 0
        _check(f'{tag} ChainIdSolver_RNE', dyn.inverse_dynamics(model, x, v, a), kdl_to_numpy(out))


def test_dynparam_mass_gravity_coriolis(case):
    model, chain, q, qd, qdd, tag = case
    n = model.dof
    param = kdl.ChainDynParam(chain, _gravity(model))
    h = kdl.JntSpaceInertiaMatrix(n)
    g = kdl.JntArray(n)
    c = kdl.JntArray(n)
    for x, v in zip(q, qd):
        assert param.JntToMass(kdl_array(x), h) >= 0
        _check(f'{tag} ChainDynParam mass', dyn.mass_matrix(model, x), kdl_to_numpy(h, n, n))
        assert param.JntToGravity(kdl_array(x), g) >= 0
        _check(f'{tag} ChainDynParam gravity', dyn.gravity_torques(model, x), kdl_to_numpy(g))
        assert param.JntToCoriolis(kdl_array(x), kdl_array(v), c) >= 0
        _check(f'{tag} ChainDynParam coriolis', dyn.velocity_torques(model, x, v), kdl_to_numpy(c))


def test_jacobian_and_forward_kinematics(case):
    """
    Compare with KDL's ChainJntToJacSolver.

    Reference point at the end effector, base-frame components, rows [v; ω] -- our
    ``frame="base"`` Jacobian.
    """
    model, chain, q, qd, qdd, tag = case
    n = model.dof
    jac_solver = kdl.ChainJntToJacSolver(chain)
    fk = kdl.ChainFkSolverPos_recursive(chain)
    jac = kdl.Jacobian(n)
    frame = kdl.Frame()
    for x in q:
        assert jac_solver.JntToJac(kdl_array(x), jac) >= 0
        _check(
            f'{tag} jacobian (base)', dyn.jacobian(model, x, frame='base'), kdl_to_numpy(jac, 6, n)
        )
        assert fk.JntToCart(kdl_array(x), frame) >= 0
        t = np.array([[frame.M[r, c] for c in range(3)] + [frame.p[r]] for r in range(3)])
        _check(f'{tag} tool pose', dyn.forward_kinematics(model, x)[-1][:3], t)
