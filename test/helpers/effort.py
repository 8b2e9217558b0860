"""
Measured-effort test data: our own exact dynamics and a MuJoCo simulation of the same arm.

* :func:`sine_motion` -- a smooth joint motion with its exact derivatives; with
  :func:`exact_effort` the effort of that motion from our inverse dynamics (optionally with a
  tip wrench switched on at ``t_step``).
* :func:`simulate` -- MuJoCo (test-only dependency) integrates the arm under computed-torque
  tracking of :func:`sine_motion`; a tip wrench is applied to the tool body through
  ``xfrc_applied`` from ``t_step`` on, and the controller adds MuJoCo's own ``Jᵀ`` of it so
  the motion goes on. The measured effort is the joint torque MuJoCo applied. No damping,
  friction loss, armature or contacts; the simulator never calls this library.

Wrenches follow Craig's contact convention: what the END EFFECTOR EXERTS on the environment, tool
frame, moment about the tool origin; the environment acts on the robot with its negative.
"""

from __future__ import annotations

import dataclasses

from newton_euler_ros import dynamics
import numpy as np

#: the tip wrench of the step tests: 20 N and 2 N·m in tool axes
STEP_FORCE = np.array([16.0, -9.6, 6.4]) * (20.0 / np.linalg.norm([16.0, -9.6, 6.4]))
STEP_TORQUE = np.array([1.6, -0.8, 1.2]) * (2.0 / np.linalg.norm([1.6, -0.8, 1.2]))
#: configurations away from singularities (smallest singular value of J > 0.17 along the motion)
CENTRES = {
    'puma560': np.array([0.2, -0.6, 0.4, 0.3, 0.9, 0.2]),
    'panda': np.array([0.1, -0.3, 0.2, -1.8, 0.2, 1.6, 0.5]),
}


def sine_motion(centre: np.ndarray, t, amplitude: float = 0.2):
    """``(q, qd, qdd)`` of ``q = centre + a sin(ω t + φ)`` (per joint ω in 0.5..1 rad/s)."""
    n = centre.size
    t = np.asarray(t, dtype=float)[..., None]
    w = np.linspace(0.5, 1.0, n)
    phase = np.arange(n, dtype=float)
    s, c = np.sin(w * t + phase), np.cos(w * t + phase)
    return centre + amplitude * s, amplitude * w * c, -amplitude * w * w * s


def exact_effort(model, q, qd, qdd, t, t_step=np.inf, force=STEP_FORCE, torque=STEP_TORQUE):
    """Effort of the motion (batch), with the tip wrench exerted from ``t_step`` on."""
    tau = np.array(
        [
            dynamics.inverse_dynamics(
                model, qi, qdi, qddi, contact=(force, torque) if ti >= t_step else None
            )
            for ti, qi, qdi, qddi in zip(t, q, qd, qdd)
        ]
    )
    return tau


def mujoco_ready(model):
    """
    Return ``model`` as MuJoCo accepts it, still the same robot for both.

    Every inertia made positive definite and satisfying the triangle inequality (shipped
    tables violate it, e.g. puma560 link 3), massless links 1 µg, no friction.
    """
    joints = []
    for j in model.joints:
        w, v = np.linalg.eigh(j.inertia)
        w = np.maximum(w, 1e-6)
        w[0] = max(w[0], w[2] - w[1] + 1e-9)
        joints.append(j.replace(mass=max(j.mass, 1e-6), inertia=(v * w) @ v.T))
    zero = np.zeros(model.dof)
    return dataclasses.replace(model, joints=tuple(joints)).with_friction(zero, zero, zero)


def _quat(r) -> np.ndarray:
    import mujoco

    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(r, dtype=float).reshape(9))
    return q


def _fmt(values) -> str:
    return ' '.join(repr(float(x)) for x in values)


def mjcf(model, timestep: float) -> str:
    """MJCF text of the chain: one body per joint frame, the tool frame as body ``tool``."""
    opened, closed = [], []
    for j in model.joints:
        i = j.inertia
        kind = 'slide' if j.is_prismatic else 'hinge'
        full = _fmt([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])
        opened.append(
            f'<body name="{j.name}" pos="{_fmt(j.translation)}" quat="{_fmt(_quat(j.rotation))}">'
            f'<joint name="{j.name}" type="{kind}" axis="0 0 1"/>'
            f'<inertial pos="{_fmt(j.com)}" mass="{j.mass!r}" fullinertia="{full}"/>'
        )
        closed.append('</body>')
    tool = (
        f'<body name="tool" pos="{_fmt(model.tool_translation)}" '
        f'quat="{_fmt(_quat(model.tool_rotation))}"/>'
    )
    return (
        f'<mujoco><option timestep="{timestep!r}" integrator="RK4" '
        f'gravity="{_fmt(model.gravity)}"/><worldbody>'
        + ''.join(opened)
        + tool
        + ''.join(closed)
        + '</worldbody></mujoco>'
    )


def simulate(
    model,
    centre,
    duration,
    *,
    rate=1000.0,
    substeps=10,
    t_step=np.inf,
    force=STEP_FORCE,
    torque=STEP_TORQUE,
):
    """
    Run MuJoCo (see the module docstring); samples at ``rate`` [Hz]: ``(t, q, qd, effort)`` arrays.

    ``model`` must be :func:`mujoco_ready`.
    """
    import mujoco

    mm = mujoco.MjModel.from_xml_string(mjcf(model, 1.0 / (rate * substeps)))
    d = mujoco.MjData(mm)
    n = model.dof
    q0, qd0, _ = sine_motion(centre, 0.0)
    d.qpos[:], d.qvel[:] = q0, qd0
    tool = mm.body('tool').id
    mass = np.zeros((n, n))
    jp, jr = np.zeros((3, n)), np.zeros((3, n))
    out = []
    for k in range(int(round(duration * rate * substeps))):
        mujoco.mj_forward(mm, d)
        t = d.time
        qr, qdr, qddr = sine_motion(centre, t)
        mujoco.mj_fullM(mm, d, mass)
        tau = d.qfrc_bias + mass @ (qddr + 100.0 * (qr - d.qpos) + 20.0 * (qdr - d.qvel))
        if t >= t_step - 1e-12:
            rot = d.xmat[tool].reshape(3, 3)
            f_on, n_on = -rot @ force, -rot @ torque  # the environment's wrench on the tool
            d.xfrc_applied[tool, :3] = f_on
            # xfrc_applied acts at xipos: move the moment from the tool origin there
            d.xfrc_applied[tool, 3:] = n_on - np.cross(d.xipos[tool] - d.xpos[tool], f_on)
            mujoco.mj_jac(mm, d, jp, jr, d.xpos[tool], tool)
            tau = tau - jp.T @ f_on - jr.T @ n_on
        d.qfrc_applied[:] = tau
        if k % substeps == 0:
            out.append((t, d.qpos.copy(), d.qvel.copy(), tau.copy()))
        mujoco.mj_step(mm, d)
    t, q, qd, effort = (np.array(x) for x in zip(*out))
    return t, q, qd, effort
