"""
URDF loading and writing: exact against Pinocchio, round trips, error paths.

Pinocchio is the reference: ``pin.buildModelFromXML`` parses the same URDF (it also merges
fixed-joint bodies into their parent joint), ``pin.buildReducedModel`` locks the off-chain
joints at the positions our loader reports. Conventions bridged here:

* tool frame = the Pinocchio frame of ``tip_link``; Jacobians in ``pin.LOCAL`` are our
  tool-frame Jacobian (linear rows first);
* Craig's contact ``(f, n)`` is what the robot exerts on the environment (tool frame), so the
  wrench applied ON the robot is ``(-f, -n)``; Pinocchio's ``fext[i]`` is that wrench in the
  local frame of joint i (``jMf.act``);
* the payload is a body appended to the tool frame's joint at ``jMf``;
* continuous joints have ``nq = 2`` (cos, sin) in Pinocchio;
* our gravity is expressed in ``root_link``; Pinocchio's in the URDF root (``world``).
"""

from pathlib import Path

from helpers import load
from helpers import SHIPPED
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.model import ModelError
from newton_euler_ros.model import RobotModel
from newton_euler_ros.transforms import rpy_matrix
import numpy as np
import pytest

pin = pytest.importorskip('pinocchio')

HERE = Path(__file__).resolve().parents[1] / 'urdf'
TOL = 1e-9
PAYLOAD = {
    'mass': 0.8,
    'com': [0.01, -0.02, 0.05],
    'inertia': [0.004, 0.005, 0.003, 0.0004, -0.0002, 0.0001],
}
CONTACT = {'force': [3.0, -5.0, 12.0], 'torque': [0.4, 0.7, -0.3]}


def text(name):
    return (HERE / name).read_text()


# ---------------------------------------------------------------------------- Pinocchio reference
def _pin_q(pm, values: dict) -> np.ndarray:
    """Pinocchio configuration from joint positions by name (continuous: cos, sin)."""
    q = pin.neutral(pm)
    for jid in range(1, pm.njoints):
        name = pm.names[jid]
        if name not in values:
            continue
        j = pm.joints[jid]
        if j.nq == 1:
            q[j.idx_q] = values[name]
        elif j.nq == 2:
            q[j.idx_q] = np.cos(values[name])
            q[j.idx_q + 1] = np.sin(values[name])
        else:  # pragma: no cover - test URDFs have no such joints
            raise AssertionError(name)
    return q


class PinChain:
    """Pinocchio model of ``model``'s chain from ``urdf``: off-chain joints locked."""

    def __init__(self, urdf, model, root_link, tip_link, payload=None, locked=None):
        full = pin.buildModelFromXML(urdf)
        chain = set(model.joint_names)
        locked = dict(locked if locked is not None else model.description.get('locked_joints', {}))
        lock_ids = [j for j in range(1, full.njoints) if full.names[j] not in chain]
        if lock_ids:
            pm = pin.buildReducedModel(full, lock_ids, _pin_q(full, locked))
        else:
            pm = full
        assert list(pm.names)[1:] == list(model.joint_names)
        fid = pm.getFrameId(tip_link)
        self.frame = pm.frames[fid]
        self.parent = self.frame.parentJoint
        if payload is not None:
            pm.appendBodyToJoint(
                self.parent,
                pin.Inertia(
                    payload['mass'], np.array(payload['com'], float), _tensor(payload['inertia'])
                ),
                self.frame.placement,
            )
        self.pm, self.pd, self.fid = pm, pm.createData(), fid
        # our gravity lives in root_link; Pinocchio's in the URDF root
        # (joints above root_link are locked at 0 like the off-chain ones: root is then fixed)
        base = pm.frames[pm.getFrameId(root_link)]
        assert base.parentJoint == 0
        self.base = base.placement
        self.gravity = base.placement.rotation.T @ np.array([0.0, 0.0, -9.81])

    def q(self, model, qv):
        return _pin_q(self.pm, dict(zip(model.joint_names, qv)))

    def rnea(self, model, q, qd, qdd, force=None, torque=None):
        fext = [pin.Force.Zero() for _ in range(self.pm.njoints)]
        if force is not None:
            fext[self.parent] = self.frame.placement.act(
                pin.Force(-np.asarray(force, float), -np.asarray(torque, float))
            )
        return pin.rnea(
            self.pm, self.pd, self.q(model, q), np.asarray(qd, float), np.asarray(qdd, float), fext
        )

    def gravity_torques(self, model, q):
        return pin.computeGeneralizedGravity(self.pm, self.pd, self.q(model, q))

    def mass_matrix(self, model, q):
        m = pin.crba(self.pm, self.pd, self.q(model, q)).copy()
        return np.triu(m) + np.triu(m, 1).T

    def jacobian(self, model, q):
        return pin.computeFrameJacobian(self.pm, self.pd, self.q(model, q), self.fid, pin.LOCAL)

    def tool_pose(self, model, q):
        pin.framesForwardKinematics(self.pm, self.pd, self.q(model, q))
        t = self.base.inverse() * self.pd.oMf[self.fid]
        return t.homogeneous


def _tensor(six):
    xx, yy, zz, xy, xz, yz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _random_states(model, rng, count=6):
    n = model.dof
    for _ in range(count):
        yield rng.uniform(-2.5, 2.5, n) * np.where(
            np.array(model.joint_types) == 'prismatic', 0.1, 1.0
        ), rng.uniform(-2.0, 2.0, n), rng.uniform(-3.0, 3.0, n)


def assert_matches_pinocchio(model, ref, rng, payload=True):
    """Check tau (payload + contact), G, M, tool-frame J and tool pose against Pinocchio."""
    m = model.with_payload(**PAYLOAD).with_contact(**CONTACT) if payload else model
    worst = 0.0
    for q, qd, qdd in _random_states(model, rng):
        checks = [
            (
                dyn.inverse_dynamics(m, q, qd, qdd, friction=False),
                ref.rnea(
                    model, q, qd, qdd, CONTACT['force'] if payload else None, CONTACT['torque']
                ),
            ),
            (dyn.gravity_torques(m, q), ref.gravity_torques(model, q)),
            (dyn.mass_matrix(m, q), ref.mass_matrix(model, q)),
            (dyn.jacobian(m, q, 'tool'), ref.jacobian(model, q)),
            (dyn.forward_kinematics(m, q)[-1], ref.tool_pose(model, q)),
        ]
        for ours, theirs in checks:
            err = float(np.max(np.abs(np.asarray(ours) - np.asarray(theirs))))
            worst = max(worst, err)
            assert err <= TOL, (ours, theirs)
        # the contact wrench really enters: dropping it changes tau
        assert (
            np.max(
                np.abs(
                    dyn.inverse_dynamics(m, q, qd, qdd, friction=False, contact=([0] * 3, [0] * 3))
                    - checks[0][1]
                )
            )
            > 1e-3
        )
    return worst


# ---------------------------------------------------------------------------- against Pinocchio
CASES = [
    # file, root, tip, locked_joints
    ('arm_fixed.urdf', 'base_link', 'tool0', None),
    ('arm_fixed.urdf', 'world', 'link4', None),
    ('arm_fixed.urdf', 'base_link', 'link3', {'wrist': 0.4}),
    ('arm_fixed.urdf', 'pedestal', 'camera', None),
    ('gripper_arm.urdf', 'base', 'tcp', {'finger_left_joint': 0.02, 'thumb_joint': 0.3}),
    ('gripper_arm.urdf', 'base', 'hand', None),
    ('gripper_arm.urdf', 'column', 'thumb_tip', {'finger_left_joint': 0.01}),
]


@pytest.mark.parametrize(
    'fname,root,tip,locked', CASES, ids=[f'{c[0]}:{c[1]}-{c[2]}' for c in CASES]
)
def test_matches_pinocchio(fname, root, tip, locked):
    xml = text(fname)
    ref_model = RobotModel.from_urdf(xml, root, tip, locked_joints=locked)
    ref = PinChain(xml, ref_model, root, tip, payload=PAYLOAD)
    model = RobotModel.from_urdf(xml, root, tip, locked_joints=locked, gravity=ref.gravity)
    worst = assert_matches_pinocchio(model, ref, np.random.default_rng(4))
    assert worst < TOL


def test_arm_fixed_structure():
    """Chain order, joint types, merged masses, effort limits, friction, notes."""
    m = RobotModel.from_urdf(text('arm_fixed.urdf'), 'base_link', 'tool0')
    assert m.joint_names == ('shoulder_pan', 'shoulder_lift', 'elbow', 'wrist')
    assert m.joint_types == ('revolute',) * 4
    masses = [j.mass for j in m.joints]
    # link1 + bracket; link2; link3; link4 + flange + tool0 + camera (beyond the tip)
    np.testing.assert_allclose(masses, [4.8, 3.0, 2.0, 0.7 + 0.4 + 0.3 + 0.25], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(
        m.effort_limits, [150.0, 120.0, np.inf, 30.0]
    )  # continuous: no limit
    np.testing.assert_array_equal(m.friction.viscous, [0.7, 0.4, 0.0, 0.0])
    np.testing.assert_array_equal(m.friction.coulomb, [1.5, 0.0, 0.9, 0.0])
    np.testing.assert_array_equal(m.friction.static, m.friction.coulomb)
    notes = '\n'.join(m.notes)
    assert "'base_link' is the fixed base" in notes and '28 kg' in notes and "'pedestal'" in notes
    assert "'camera'" in notes and "'flange'" in notes and "'bracket'" in notes
    d = m.description
    assert d['source'] == 'urdf' and d['root_link'] == 'base_link' and d['tip_link'] == 'tool0'
    assert d['fixed_joints'] == [
        'base_to_pedestal',
        'link1_to_bracket',
        'flange_joint',
        'tool_joint',
    ]
    assert any('ros2_control' in msg for msg in d['parser_messages'])


def test_link_inertia_exact_by_hand():
    """One link, inertial origin with rpy, oblique axis: com/inertia in the joint frame by hand."""
    axis = np.array([0.0, 0.6, 0.8])
    rpy = (0.3, -0.5, 0.9)
    xml = f"""<robot name="one">
      <link name="b"/>
      <joint name="j" type="revolute"><parent link="b"/><child link="l"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.2 0 0"/><axis xyz="0 0.6 0.8"/>
        <limit effort="7" lower="-1" upper="1" velocity="1"/></joint>
      <link name="l"><inertial><origin xyz="0.1 -0.2 0.3" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>
        <mass value="2"/><inertia ixx="0.3" iyy="0.2" izz="0.1" ixy="0.01" ixz="0" iyz="0"/></inertial></link>
    </robot>"""  # noqa: E501 (URDF elements kept on one line)
    m = RobotModel.from_urdf(xml, 'b', 'l')
    j = m.joints[0]
    # joint z axis = <axis> in the parent frame (after the origin rotation)
    np.testing.assert_allclose(j.rotation @ [0, 0, 1], rpy_matrix((0.2, 0, 0)) @ axis, atol=1e-15)
    np.testing.assert_allclose(j.translation, [0.1, 0.2, 0.3], atol=1e-15)
    link_in_joint = j.rotation.T @ rpy_matrix((0.2, 0, 0))  # link frame axes in {1} at q = 0
    np.testing.assert_allclose(j.com, link_in_joint @ [0.1, -0.2, 0.3], atol=1e-15)
    r = link_in_joint @ rpy_matrix(rpy)
    inertia = np.array([[0.3, 0.01, 0.0], [0.01, 0.2, 0.0], [0.0, 0.0, 0.1]])
    np.testing.assert_allclose(j.inertia, r @ inertia @ r.T, atol=1e-15)
    assert j.mass == 2.0 and j.effort_limit == 7.0
    np.testing.assert_allclose(m.tool_rotation, link_in_joint, atol=1e-15)


def test_missing_axis_defaults_to_x():
    xml = """<robot name="x"><link name="b"/><link name="l"/>
      <joint name="j" type="continuous"><parent link="b"/><child link="l"/></joint></robot>"""
    m = RobotModel.from_urdf(xml, 'b', 'l')
    np.testing.assert_allclose(m.joints[0].rotation @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    # tool = the child link frame: the link turns about base x
    t = dyn.forward_kinematics(m, [0.7])[-1]
    np.testing.assert_allclose(
        t[:3, :3],
        [[1, 0, 0], [0, np.cos(0.7), -np.sin(0.7)], [0, np.sin(0.7), np.cos(0.7)]],
        atol=1e-15,
    )


def test_gripper_locks_and_mimic():
    xml = text('gripper_arm.urdf')
    m = RobotModel.from_urdf(xml, 'base', 'tcp', locked_joints={'finger_left_joint': 0.02})
    assert m.joint_names == ('turret', 'lift', 'reach', 'wrist_pitch')
    assert m.joint_types == ('revolute', 'prismatic', 'prismatic', 'revolute')
    # off-chain mimic follows its locked leader: multiplier -1
    assert m.description['locked_joints'] == {
        'finger_left_joint': 0.02,
        'finger_right_joint': -0.02,
        'thumb_joint': 0.0,
    }
    # hand + two fingers + thumb + thumb tip
    assert m.joints[-1].mass == pytest.approx(0.6 + 0.1 + 0.1 + 0.15 + 0.05, abs=1e-15)
    assert "'base' is the fixed base" in m.notes[0] and '10.5 kg' in m.notes[0]
    # an explicit position for the mimic joint wins
    m2 = RobotModel.from_urdf(xml, 'base', 'tcp', locked_joints={'finger_right_joint': -0.01})
    assert m2.description['locked_joints']['finger_right_joint'] == -0.01
    # a different lock really moves the hand's centre of mass
    assert np.max(np.abs(m.joints[-1].com - m2.joints[-1].com)) > 1e-4
    # a mimic joint whose leader is on the chain cannot follow it: locked at 0, with a note
    m3 = RobotModel.from_urdf(xml, 'base', 'finger_left')
    assert m3.joint_names[-1] == 'finger_left_joint'
    assert m3.description['locked_joints']['finger_right_joint'] == 0.0
    assert any("mimics chain joint 'finger_left_joint'" in n for n in m3.notes)


def test_parser_chatter_silenced(capfd):
    RobotModel.from_urdf(text('arm_fixed.urdf'), 'base_link', 'tool0')
    out, err = capfd.readouterr()
    assert out == '' and err == ''


# ---------------------------------------------------------------------------- to_urdf round trips
@pytest.mark.parametrize('name', SHIPPED)
def test_to_urdf_round_trip(name):
    model = load(name)
    xml = model.to_urdf()
    back = RobotModel.from_urdf(xml, 'base_link', 'tool0', gravity=model.gravity)
    assert back.joint_names == model.joint_names and back.joint_types == model.joint_types
    np.testing.assert_array_equal(back.effort_limits, model.effort_limits)
    np.testing.assert_allclose(back.friction.viscous, model.friction.viscous, rtol=0, atol=0)
    np.testing.assert_allclose(back.friction.coulomb, model.friction.coulomb, rtol=0, atol=0)
    rng = np.random.default_rng(11)
    for q, qd, qdd in _random_states(model, rng):
        qd = np.where(np.abs(qd) < 0.1, 0.5, qd)  # outside the static band: friction is identical
        for a, b in [
            (dyn.inverse_dynamics(model, q, qd, qdd), dyn.inverse_dynamics(back, q, qd, qdd)),
            (dyn.gravity_torques(model, q), dyn.gravity_torques(back, q)),
            (dyn.mass_matrix(model, q), dyn.mass_matrix(back, q)),
            (dyn.jacobian(model, q, 'tool'), dyn.jacobian(back, q, 'tool')),
            (dyn.jacobian(model, q, 'base'), dyn.jacobian(back, q, 'base')),
            (dyn.forward_kinematics(model, q), dyn.forward_kinematics(back, q)),
        ]:
            assert np.max(np.abs(a - b)) <= 1e-12
    # ... and Pinocchio loading the written URDF agrees with the original model
    ref = PinChain(xml, back, 'base_link', 'tool0', payload=PAYLOAD)
    np.testing.assert_allclose(ref.gravity, [0, 0, -9.81], atol=0)
    assert_matches_pinocchio(model.with_gravity(ref.gravity), ref, np.random.default_rng(12))


def test_to_urdf_of_urdf_model_round_trip():
    model = RobotModel.from_urdf(
        text('gripper_arm.urdf'), 'base', 'tcp', locked_joints={'thumb_joint': 0.2}
    )
    back = RobotModel.from_urdf(model.to_urdf(), 'base_link', 'tool0')
    q = np.array([0.3, 0.1, 0.2, -0.7])
    qd = np.array([0.5, -0.4, 0.3, 1.1])
    qdd = np.array([1.0, 2.0, -1.0, 0.5])
    assert (
        np.max(
            np.abs(
                dyn.inverse_dynamics(model, q, qd, qdd) - dyn.inverse_dynamics(back, q, qd, qdd)
            )
        )
        <= 1e-12
    )
    assert np.max(np.abs(dyn.mass_matrix(model, q) - dyn.mass_matrix(back, q))) <= 1e-12


# ---------------------------------------------------------------------------- error paths
def _err(xml, root, tip, **kw):
    with pytest.raises(ModelError) as exc:
        RobotModel.from_urdf(xml, root, tip, **kw)
    return exc.value


def test_mimic_on_chain_is_an_error():
    e = _err(text('gripper_arm.urdf'), 'base', 'finger_right')
    assert e.key == 'urdf.joint.finger_right_joint'
    assert (
        'finger_right_joint' in str(e) and 'mimic' in e.reason and 'finger_left_joint' in e.reason
    )


def test_closed_loop_is_an_error():
    xml = text('arm_fixed.urdf').replace(
        '</robot>',
        """<joint name="loop" type="fixed">
      <parent link="link3"/><child link="link1"/></joint></robot>""",
    )
    e = _err(xml, 'base_link', 'tool0')
    assert e.key == 'urdf.joint.loop' and 'closed loop' in e.reason and "'link1'" in e.reason


def test_cycle_without_root_is_an_error():
    xml = """<robot name="c"><link name="a"/><link name="b"/>
      <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><limit effort="1" velocity="1"/></joint>
      <joint name="ba" type="revolute"><parent link="b"/><child link="a"/><limit effort="1" velocity="1"/></joint>
      </robot>"""  # noqa: E501 (URDF elements kept on one line)
    e = _err(xml, 'a', 'b')
    assert e.key.startswith('urdf.joint.') and 'closed loop' in e.reason


@pytest.mark.parametrize(
    'root,tip,key,word',
    [
        ('nope', 'tool0', 'robot.root_link', "'nope'"),
        ('base_link', 'nowhere', 'robot.tip_link', "'nowhere'"),
        ('link2', 'link1', 'robot.tip_link', "not below root link 'link2'"),
        ('link4', 'camera', 'robot.tip_link', 'no movable joint'),
        ('tool0', 'tool0', 'robot.tip_link', 'no movable joint'),
    ],
)
def test_bad_root_or_tip(root, tip, key, word):
    e = _err(text('arm_fixed.urdf'), root, tip)
    assert e.key == key and word in str(e)


@pytest.mark.parametrize(
    'locked,key,word',
    [
        ({'elbow': 0.3}, 'robot.locked_joints.elbow', 'on the chain'),
        ({'ghost': 0.3}, 'robot.locked_joints.ghost', 'not in the URDF'),
        ({'flange_joint': 0.3}, 'robot.locked_joints.flange_joint', 'fixed'),
        ({'wrist': float('nan')}, 'robot.locked_joints.wrist', 'finite'),
    ],
)
def test_bad_locked_joints(locked, key, word):
    e = _err(text('arm_fixed.urdf'), 'base_link', 'link3', locked_joints=locked)
    assert e.key == key and word in e.reason


def test_bad_urdf_contents():
    base = text('arm_fixed.urdf')
    e = _err(
        base.replace('ixx="0.05" iyy="0.04" izz="0.03"', 'ixx="-0.05" iyy="0.04" izz="0.03"'),
        'base_link',
        'tool0',
    )
    assert e.key == 'urdf.link.link1.inertia' and 'link1' in e.reason
    e = _err(
        base.replace('<child link="link2"/>', '<child link="link_two"/>'), 'base_link', 'tool0'
    )
    assert e.key == 'urdf.joint.shoulder_lift' and "'link_two'" in e.reason
    e = _err(base.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 0"/>'), 'base_link', 'tool0')
    assert e.key == 'urdf.joint.elbow' and 'zero' in e.reason
    e = _err(
        base.replace('name="elbow" type="continuous"', 'name="elbow" type="floating"'),
        'base_link',
        'tool0',
    )
    assert e.key == 'urdf.joint.elbow' and 'floating' in e.reason
    e = _err(
        base.replace(
            '<mass value="3.0"/>\n      <inertia ixx="0.08"',
            '<mass value="-3.0"/>\n      ' '<inertia ixx="0.08"',
        ),
        'base_link',
        'tool0',
    )
    assert e.key == 'urdf.link.link2.mass'
    e = _err("<robot name='x'><link name='a'/", 'a', 'a')
    assert e.key == 'robot_description' and 'cannot parse' in e.reason
    e = _err('', 'a', 'b')
    assert e.key == 'robot_description'
