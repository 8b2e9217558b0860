"""
Kinematic trees against Pinocchio's own URDF parser.

Four tree fixtures of ``test/urdf``: a two-arm torso on a prismatic lift (a head off the tree,
locked), a hand with four fingers off a palm, a tree with continuous joints (one without
``<axis>``), and two grippers whose mimic fingers hang beyond the tips (locked and merged).
Pinocchio loads the same URDF text (``pin.buildModelFromXML``) and locks what our model
locks (``pin.buildReducedModel`` at the positions of ``model.description["locked_joints"]``);
joints are matched by name (a continuous joint is ``(cos, sin)`` in Pinocchio's ``q``).
Tolerance: 1e-9 relative (``max |ours − ref| / max(1, max |ref|)``; run with ``-s`` for the
worst values).
"""

from pathlib import Path
import zlib

from helpers.reference import MaxDiff
from helpers.reference import PinocchioTree
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.identification.regressor import parameter_vector
from newton_euler_ros.identification.regressor import regressor
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

pin = pytest.importorskip('pinocchio')

URDF = Path(__file__).resolve().parents[1] / 'urdf'
TREES = {
    'torso': ('tree_torso.urdf', ['left_tool', 'right_tool'], {'head_pan': 0.3}),
    'hand': ('tree_hand.urdf', [f'finger{k}_tip' for k in range(4)], None),
    'continuous': ('tree_continuous.urdf', ['a_tip', 'b_tip', 'c_tip'], None),
    'mimic': ('tree_mimic.urdf', ['left_tip', 'right_tip'], {'left_finger_a_joint': 0.02}),
}
PAYLOAD = {'mass': 0.7, 'com': [0.01, -0.02, 0.03], 'inertia': [0.002, 0.003, 0.001, 0, 0, 0]}
DIFFS = MaxDiff('Pinocchio (relative)', 1e-9)


def _check(label, ours, ref):
    ref = np.asarray(ref)
    scale = max(1.0, float(np.abs(ref).max()))
    DIFFS.check(label, np.asarray(ours) / scale, ref / scale)


def _contacts(model, seed):
    rng = np.random.default_rng(seed)
    return {tip: (rng.uniform(-5, 5, 3), rng.uniform(-1, 1, 3)) for tip in model.tips}


@pytest.fixture(scope='module', params=sorted(TREES))
def case(request):
    name = request.param
    file, tips, locked = TREES[name]
    xml = (URDF / file).read_text()
    model = RobotModel.from_urdf(xml, 'base_link', tips, locked_joints=locked)
    model = model.with_payload(**PAYLOAD, tip=tips[-1])
    ref = PinocchioTree(xml, model)
    ref.add_payload(tips[-1], PAYLOAD['mass'], PAYLOAD['com'], PAYLOAD['inertia'])
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    n = model.dof
    states = rng.uniform(-np.pi, np.pi, (6, n)), rng.uniform(-2, 2, (6, n)), rng.uniform(
        -5, 5, (6, n))
    return name, model, ref, states


@pytest.fixture(scope='module', autouse=True)
def report():
    yield
    DIFFS.report()


def test_tree_shape_matches_pinocchio(case):
    name, model, ref, _ = case
    assert ref.pm.nv == model.dof
    moving = list(ref.pm.inertias)[1:]  # [0]: the universe, holding the fixed base_link
    assert sum(i.mass for i in moving) == pytest.approx(model.total_mass, abs=1e-12)
    for i, jid in enumerate(ref.jids):  # the same parent joints
        parent = ref.pm.parents[jid]
        want = -1 if parent == 0 else ref.jids.index(parent)
        assert model.parents[i] == want, model.joint_names[i]


def test_inverse_dynamics_gravity_and_contacts(case):
    name, model, ref, (q, qd, qdd) = case
    pm, pd = ref.pm, ref.pd
    for k, (x, v, a) in enumerate(zip(q, qd, qdd)):
        contacts = _contacts(model, k)
        px, pv, pa = ref.q(x), ref.v(v), ref.v(a)
        _check(f'{name} rnea', dyn.inverse_dynamics(model, x, v, a), ref.ours(
            pin.rnea(pm, pd, px, pv, pa)))
        _check(
            f'{name} rnea with per-tip contact',
            dyn.inverse_dynamics(model, x, v, a, contact=contacts),
            ref.ours(pin.rnea(pm, pd, px, pv, pa, ref.fext(contacts))),
        )
        g = pin.computeGeneralizedGravity(pm, pd, px)
        _check(f'{name} gravity', dyn.gravity_torques(model, x), ref.ours(g))
        _check(f'{name} velocity', dyn.velocity_torques(model, x, v),
               ref.ours(pin.nonLinearEffects(pm, pd, px, pv) - g))
    contacts = _contacts(model, 99)
    batch = dyn.inverse_dynamics(model, q, qd, qdd, contact=contacts)
    want = [ref.ours(pin.rnea(pm, pd, ref.q(x), ref.v(v), ref.v(a), ref.fext(contacts)))
            for x, v, a in zip(q, qd, qdd)]
    _check(f'{name} rnea batch', batch, want)


def test_mass_and_coriolis_matrices(case):
    name, model, ref, (q, qd, _) = case
    pm, pd = ref.pm, ref.pd
    for x, v in zip(q, qd):
        m = pin.crba(pm, pd, ref.q(x))
        m = np.triu(m) + np.triu(m, 1).T
        _check(f'{name} mass matrix', dyn.mass_matrix(model, x), ref.ours(m))
        c = pin.computeCoriolisMatrix(pm, pd, ref.q(x), ref.v(v))
        _check(f'{name} coriolis matrix', dyn.coriolis_matrix(model, x, v), ref.ours(c))
        _check(f'{name} kinetic energy', dyn.kinetic_energy(model, x, v),
               pin.computeKineticEnergy(pm, pd, ref.q(x), ref.v(v)))
    _check(f'{name} mass matrix batch', dyn.mass_matrix(model, q),
           [dyn.mass_matrix(model, x) for x in q])


def test_forward_dynamics_with_contacts(case):
    name, model, ref, (q, qd, qdd) = case
    pm, pd = ref.pm, ref.pd
    for k, (x, v, a) in enumerate(zip(q, qd, qdd)):
        contacts = _contacts(model, k)
        fext = ref.fext(contacts)
        tau = pin.rnea(pm, pd, ref.q(x), ref.v(v), ref.v(a), fext).copy()
        ours = dyn.forward_dynamics(model, x, v, ref.ours(tau), contact=contacts)
        _check(f'{name} aba', ours, ref.ours(pin.aba(pm, pd, ref.q(x), ref.v(v), tau, fext)))
        _check(f'{name} forward(pin.rnea) = qdd', ours, a)


def test_tip_jacobians_both_frames(case):
    name, model, ref, (q, qd, _) = case
    pm, pd = ref.pm, ref.pd
    cols = ref.v_index
    for x, v in zip(q, qd):
        pin.computeJointJacobiansTimeVariation(pm, pd, ref.q(x), ref.v(v))
        pin.updateFramePlacements(pm, pd)
        for tip, fid in zip(model.tips, ref.frames):
            for frame, rf in (('tool', pin.LOCAL), ('base', pin.LOCAL_WORLD_ALIGNED)):
                _check(f'{name} jacobian {frame}', dyn.jacobian(model, x, frame=frame, tip=tip),
                       pin.getFrameJacobian(pm, pd, fid, rf)[:, cols])
                _check(
                    f'{name} jacobian dot {frame}',
                    dyn.jacobian_derivative(model, x, v, frame=frame, tip=tip),
                    pin.getFrameJacobianTimeVariation(pm, pd, fid, rf)[:, cols],
                )
    for tip, fid in zip(model.tips, ref.frames):
        want = []
        for x in q:
            pin.computeJointJacobians(pm, pd, ref.q(x))
            pin.updateFramePlacements(pm, pd)
            want.append(pin.getFrameJacobian(pm, pd, fid, pin.LOCAL)[:, cols])
        _check(f'{name} jacobian batch', dyn.jacobian(model, q, tip=tip), want)


def test_regressor_identity(case):
    """``Y π = τ`` (gravity, no contact, no friction) and τ against Pinocchio."""
    name, model, ref, (q, qd, qdd) = case
    pi = parameter_vector(model)
    for x, v, a in zip(q, qd, qdd):
        tau = ref.ours(pin.rnea(ref.pm, ref.pd, ref.q(x), ref.v(v), ref.v(a)))
        _check(f'{name} regressor Y pi', regressor(model, x, v, a) @ pi, tau)
    _check(f'{name} regressor batch', regressor(model, q, qd, qdd) @ pi,
           dyn.inverse_dynamics(model, q, qd, qdd))


def test_chain_loaded_both_ways_is_identical():
    """A chain as ``tip_link`` text and as a one-element list: the same model, bit for bit."""
    xml = (URDF / 'tree_torso.urdf').read_text()
    one = RobotModel.from_urdf(xml, 'base_link', 'left_tool')
    listed = RobotModel.from_urdf(xml, 'base_link', ['left_tool'])
    assert one.parents == listed.parents == tuple(range(-1, one.dof - 1))
    assert one.tips == listed.tips == ('left_tool',)
    assert not one.is_tree
    np.testing.assert_array_equal(one.kernel_data(), listed.kernel_data())
    x = np.linspace(-1.0, 1.0, one.dof)
    for f in (dyn.inverse_dynamics, dyn.mass_matrix, dyn.jacobian):
        args = (x, x, x) if f is dyn.inverse_dynamics else (x,)
        np.testing.assert_array_equal(f(one, *args), f(listed, *args))


def test_bad_tips_are_refused_by_name():
    xml = (URDF / 'tree_torso.urdf').read_text()
    with pytest.raises(ModelError, match=r"robot.tip_link: link 'nope' is not in the URDF"):
        RobotModel.from_urdf(xml, 'base_link', ['left_tool', 'nope'])
    with pytest.raises(ModelError, match='robot.tip_link: tip links given twice'):
        RobotModel.from_urdf(xml, 'base_link', ['left_tool', 'left_tool'])
    with pytest.raises(ModelError, match='robot.tip_link: expected a link name or a list'):
        RobotModel.from_urdf(xml, 'base_link', [])
    with pytest.raises(ModelError, match='robot.tip_link: no movable joint'):
        RobotModel.from_urdf(xml, 'base_link', ['left_tool', 'base_link'])
    # names an attacker may choose (a lifecycle node's parameters): clipped details
    for tips in (['x' * 100_000], ['left_tool'] + [f'l{i % 5000}' for i in range(20_000)]):
        with pytest.raises(ModelError, match='robot.tip_link') as exc:
            RobotModel.from_urdf(xml, 'base_link', tips)
        assert len(str(exc.value)) < 1500
    tree = RobotModel.from_urdf(xml, 'base_link', ['left_tool', 'right_tool'])
    x = np.zeros(tree.dof)
    with pytest.raises(ModelError, match=r'tip: the model has several tips'):
        dyn.jacobian(tree, x)
    with pytest.raises(ModelError, match=r"tip: 'head' is not a tip"):
        tree.with_payload(1.0, tip='head')
    with pytest.raises(ModelError, match=r'tip: the model has several tips'):
        tree.with_contact((1, 0, 0))
    with pytest.raises(ValueError, match=r'contact: the model has several tips'):
        dyn.inverse_dynamics(tree, x, x, x, contact=((1, 0, 0), (0, 0, 0)))
    with pytest.raises(ValueError, match=r"contact: 'head' is not a tip"):
        dyn.inverse_dynamics(tree, x, x, x, contact={'head': ((1, 0, 0), (0, 0, 0))})


def test_tree_written_as_urdf_reads_back_the_same():
    """``to_urdf()`` of a tree: its tips as tool links, the same dynamics when read back."""
    xml = (URDF / 'tree_hand.urdf').read_text()
    tips = [f'finger{k}_tip' for k in range(4)]
    model = RobotModel.from_urdf(xml, 'base_link', tips)
    back = RobotModel.from_urdf(model.to_urdf(), 'base_link', tips)
    assert back.parents == model.parents and back.tips == model.tips
    x = np.linspace(-1.0, 1.0, model.dof)
    _check('hand to_urdf rnea', dyn.inverse_dynamics(back, x, x, x),
           dyn.inverse_dynamics(model, x, x, x))
    _check('hand to_urdf jacobian', dyn.jacobian(back, x, tip=tips[2]),
           dyn.jacobian(model, x, tip=tips[2]))
