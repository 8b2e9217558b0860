"""
Reference-library builders: a :class:`RobotModel` as a Pinocchio model and as a KDL chain.

Both builders read ``model.joints`` (fixed placement ``(R, p)`` of joint frame {i} in {i-1},
then a rotation about / translation along the local ``Ẑ``), never the DH rows, so a
cross-check against them does not depend on the DH conversion. Used by the dynamics tests,
the URDF tests and the benchmarks.

Conventions of the reference libraries (and how ours map onto them)
------------------------------------------------------------------
* Pinocchio joint frames coincide with our joint frames {i}; the tool frame {n+1} is an
  ``OP_FRAME`` on the last joint. Our ``jacobian(frame="tool")`` is Pinocchio's frame
  Jacobian in ``LOCAL``; ``frame="base"`` (tool-origin velocity, base-frame components) is
  ``LOCAL_WORLD_ALIGNED``.
* Pinocchio's ``fext[i]`` is the wrench applied ON the body of joint i, expressed in joint
  frame i about its origin. Craig's ``f_{n+1}``, ``n_{n+1}`` are what the robot exerts ON the
  environment, in the tool frame about the tool origin: negate, then transform tool -> joint n
  (:func:`pinocchio_fext`).
* KDL: a segment is "joint about/along the z axis of its root frame, then the fixed tip
  frame"; a segment's inertia and external wrench are expressed in its tip frame. Segment i's
  tip is joint frame {i+1} before its motion (the tool frame for the last segment), so link
  inertias are moved into it and the contact wrench acts on the last segment directly. KDL's
  ``ChainIdSolver_RNE`` external wrenches are, like Pinocchio's, wrenches ON the segments.
"""

from __future__ import annotations

import numpy as np

TOOL_FRAME = 'tool'


# ---------------------------------------------------------------------------- Pinocchio
def pinocchio_model(model):
    """
    ``(pin.Model, pin.Data, tool_frame_id)`` of ``model`` (payload and gravity included).

    Joint i: ``JointModelRZ`` / ``JointModelPZ`` at ``SE3(joint.rotation, joint.translation)``
    with ``pin.Inertia(mass, com, inertia)`` (inertia about the com, joint-frame axes). The
    payload is a second body on the last joint, placed at the tool frame; the tool frame is an
    ``OP_FRAME`` named ``"tool"``. ``model.contact`` is *not* included: pass
    :func:`pinocchio_fext` to ``pin.rnea``/``pin.aba``.
    """
    import pinocchio as pin

    pm = pin.Model()
    pm.name = model.name
    parent = 0
    for j in model.joints:
        jm = pin.JointModelPZ() if j.is_prismatic else pin.JointModelRZ()
        jid = pm.addJoint(
            parent, jm, pin.SE3(np.array(j.rotation), np.array(j.translation)), j.name
        )
        pm.appendBodyToJoint(
            jid, pin.Inertia(j.mass, np.array(j.com), np.array(j.inertia)), pin.SE3.Identity()
        )
        parent = jid
    tool = pin.SE3(np.array(model.tool_rotation), np.array(model.tool_translation))
    pay = model.payload
    if pay.mass > 0.0 or np.any(pay.inertia):
        pm.appendBodyToJoint(
            parent, pin.Inertia(pay.mass, np.array(pay.com), np.array(pay.inertia)), tool
        )
    frame_id = pm.addFrame(
        pin.Frame(
            TOOL_FRAME, parent, pm.getFrameId(model.joints[-1].name), tool, pin.FrameType.OP_FRAME
        )
    )
    pm.gravity = pin.Motion(np.concatenate([np.asarray(model.gravity, dtype=float), np.zeros(3)]))
    return pm, pm.createData(), frame_id


def pinocchio_fext(model, pin_model, force, torque):
    """
    Pinocchio ``fext`` (one ``pin.Force`` per joint, universe first) for a Craig contact.

    ``force``, ``torque``: ``f_{n+1}``, ``n_{n+1}`` exerted BY the end effector ON the
    environment, tool frame, moment about the tool origin. Returns the reaction on the last
    body, ``-(f, n)``, moved into joint frame n.
    """
    import pinocchio as pin

    fext = [pin.Force.Zero() for _ in range(pin_model.njoints)]
    tool = pin.SE3(np.array(model.tool_rotation), np.array(model.tool_translation))
    on_robot = pin.Force(-np.asarray(force, dtype=float), -np.asarray(torque, dtype=float))
    fext[pin_model.njoints - 1] = tool.act(on_robot)
    return fext


def pinocchio_cartesian(pm, pd, fid, q, qd):
    """
    Return the Cartesian-space terms ``(M_X, V_X, G_X)`` from Pinocchio.

    Force form, tool frame (``fid``): crba, the frame Jacobian and its rate, nonLinearEffects,
    gravity, one inverse of J. The recipe a Pinocchio user writes, checked against ours by
    ``test/reference/test_pinocchio.py`` and timed by ``make bench``.
    """
    import pinocchio as pin

    mm = pin.crba(pm, pd, q)
    mm = np.triu(mm) + np.triu(mm, 1).T
    pin.computeJointJacobiansTimeVariation(pm, pd, q, qd)
    pin.updateFramePlacements(pm, pd)
    j = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL)
    jd = pin.getFrameJacobianTimeVariation(pm, pd, fid, pin.LOCAL)
    g = pin.computeGeneralizedGravity(pm, pd, q)
    v = pin.nonLinearEffects(pm, pd, q, qd) - g
    j_inv = np.linalg.inv(j)
    m_jinv = mm @ j_inv
    return j_inv.T @ m_jinv, j_inv.T @ (v - m_jinv @ (jd @ qd)), j_inv.T @ g


# ---------------------------------------------------------------------------- KDL
def _kdl_frame(rotation, translation):
    import PyKDL as kdl

    r = np.asarray(rotation, dtype=float)
    return kdl.Frame(
        kdl.Rotation(*r.reshape(9).tolist()),
        kdl.Vector(*np.asarray(translation, dtype=float).tolist()),
    )


def _kdl_inertia(mass, com, inertia):
    """``KDL.RigidBodyInertia`` about the frame origin, from (mass, com, tensor about the com)."""
    import PyKDL as kdl

    i = np.asarray(inertia, dtype=float)
    rot = kdl.RotationalInertia(i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    return kdl.RigidBodyInertia(
        float(mass), kdl.Vector(*np.asarray(com, dtype=float).tolist()), rot
    )


def kdl_chain(model):
    """
    Build a ``PyKDL.Chain`` of ``model`` (payload included; gravity is given to the solvers).

    Segment 0: fixed joint, tip = placement of joint frame {1}. Segment i (joint i):
    ``Joint.RotZ`` / ``Joint.TransZ`` about/along the z axis of joint frame {i}, tip = placement
    of joint frame {i+1} in {i}, or the tool frame for the last joint; the link inertia, given
    in {i}, is moved into that tip frame (``tip⁻¹ * I``). The payload (tool frame) is added to
    the last segment. So the chain has ``n + 1`` segments and ``n`` joints, and the last
    segment's tip frame is the tool frame (where the contact wrench acts).
    """
    import PyKDL as kdl

    chain = kdl.Chain()
    joints = model.joints
    chain.addSegment(
        kdl.Segment(
            'base',
            kdl.Joint('base_fixed', kdl.Joint.Fixed),
            _kdl_frame(joints[0].rotation, joints[0].translation),
        )
    )
    n = len(joints)
    for i, j in enumerate(joints):
        if i + 1 < n:
            tip = _kdl_frame(joints[i + 1].rotation, joints[i + 1].translation)
        else:
            tip = _kdl_frame(model.tool_rotation, model.tool_translation)
        link = tip.Inverse() * _kdl_inertia(j.mass, j.com, j.inertia)
        if i + 1 == n:
            pay = model.payload
            link = link + _kdl_inertia(pay.mass, pay.com, pay.inertia)
        jtype = kdl.Joint.TransZ if j.is_prismatic else kdl.Joint.RotZ
        chain.addSegment(kdl.Segment(j.name, kdl.Joint(j.name, jtype), tip, link))
    return chain


def kdl_array(values):
    """``PyKDL.JntArray`` from a sequence of floats."""
    import PyKDL as kdl

    values = np.asarray(values, dtype=float).reshape(-1)
    a = kdl.JntArray(values.size)
    for k, v in enumerate(values):
        a[k] = float(v)
    return a


def kdl_to_numpy(x, rows=None, cols=None):
    """``JntArray`` -> 1-D array, ``JntSpaceInertiaMatrix``/``Jacobian`` -> 2-D array."""
    if cols is None:
        return np.array([x[k] for k in range(x.rows())])
    return np.array([[x[r, c] for c in range(cols)] for r in range(rows)])


class PinocchioTree:
    """
    Pinocchio's model of a URDF as ``model`` spans it, and our joints' places in its q, v.

    ``pin.buildModelFromXML`` of the same text, reduced (``pin.buildReducedModel``) by the
    joints ``model`` locks, at its positions (``model.description["locked_joints"]``, else
    0); joints are matched by name, a continuous joint being ``(cos, sin)`` in Pinocchio's q.
    """

    def __init__(self, xml: str, model):
        import pinocchio as pin

        full = pin.buildModelFromXML(xml)
        locked = model.description['locked_joints']
        q_ref = pin.neutral(full)
        lock_ids = []
        for jid in range(1, full.njoints):
            name = full.names[jid]
            if name in model.joint_names:
                continue
            lock_ids.append(jid)
            _set_q(full, jid, q_ref, locked.get(name, 0.0))
        self.pm = pin.buildReducedModel(full, lock_ids, q_ref)
        self.pd = self.pm.createData()
        self.model = model
        self.jids = [self.pm.getJointId(name) for name in model.joint_names]
        self.v_index = np.array([self.pm.joints[j].idx_v for j in self.jids])
        self.frames = [self.pm.getFrameId(tip) for tip in model.tips]

    def q(self, x):
        import pinocchio as pin

        out = pin.neutral(self.pm)
        for jid, value in zip(self.jids, x):
            _set_q(self.pm, jid, out, value)
        return out

    def v(self, x):
        out = np.zeros(self.pm.nv)
        out[self.v_index] = x
        return out

    def ours(self, y):
        """Return a Pinocchio vector (or matrix columns / both axes) in our joint order."""
        y = np.asarray(y)
        return y[self.v_index] if y.ndim == 1 else y[np.ix_(self.v_index, self.v_index)]

    def fext(self, contacts):
        """Our per-tip contact wrenches (what each tip exerts) as Pinocchio's ``fext``."""
        import pinocchio as pin

        fext = [pin.Force.Zero() for _ in range(self.pm.njoints)]
        for tip, (force, torque) in contacts.items():
            frame = self.pm.frames[self.pm.getFrameId(tip)]
            on_body = pin.Force(-np.asarray(force, float), -np.asarray(torque, float))
            fext[frame.parentJoint] += frame.placement.act(on_body)
        return fext

    def add_payload(self, tip, mass, com, inertia):
        """Add a payload (``inertia``: 6 entries about the com) at tip ``tip``'s frame."""
        import pinocchio as pin

        frame = self.pm.frames[self.pm.getFrameId(tip)]
        xx, yy, zz, xy, xz, yz = inertia
        tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        body = pin.Inertia(mass, np.asarray(com, float), tensor)
        self.pm.inertias[frame.parentJoint] += frame.placement.act(body)
        self.pd = self.pm.createData()


def _set_q(pm, jid, q, value):
    joint = pm.joints[jid]
    if joint.nq == 2:  # continuous: (cos, sin)
        q[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
    else:
        q[joint.idx_q] = value


def random_states(model, seed: str, count: int):
    """
    Return ``count`` random states ``(q, qd, qdd)``, each ``(count, n)``.

    Seeded by the text ``seed``: angles in [−π, π] rad, prismatic extensions in [0.3, 1.2] m,
    velocities in [−2, 2], accelerations in [−5, 5] (rad or m, per s and s²).
    """
    import zlib

    rng = np.random.default_rng(zlib.crc32(seed.encode()))
    n = model.dof
    q = rng.uniform(-np.pi, np.pi, (count, n))
    qd = rng.uniform(-2.0, 2.0, (count, n))
    qdd = rng.uniform(-5.0, 5.0, (count, n))
    for k, j in enumerate(model.joints):
        if j.is_prismatic:
            q[:, k] = rng.uniform(0.3, 1.2, count)
    return q, qd, qdd


class MaxDiff:
    """
    Assert ``max |ours - ref| <= tol`` per check and remember the worst value per label.

    Labels are ``"<robot> <quantity>"``, for the summary the cross-check modules print.
    """

    def __init__(self, library: str, tol: float = 1e-9):
        self.library = library
        self.tol = tol
        self.worst: dict = {}

    def check(self, label: str, ours, ref) -> None:
        diff = float(np.max(np.abs(np.asarray(ours) - np.asarray(ref))))
        self.worst[label] = max(diff, self.worst.get(label, 0.0))
        assert diff <= self.tol, f'{label}: max abs difference {diff:.3g}'

    def report(self) -> None:
        worst = {}
        for key, value in self.worst.items():
            robot, quantity = key.split(' ', 1)
            if value >= worst.get(quantity, (-1.0, ''))[0]:
                worst[quantity] = (value, robot)
        print(f'\nmax abs difference vs {self.library} (worst robot):')
        for quantity, (value, robot) in sorted(worst.items()):
            print(f'  {quantity:38s} {value:.3g}  ({robot})')
