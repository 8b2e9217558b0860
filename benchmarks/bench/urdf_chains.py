"""Section "URDF chains": friction-on inverse dynamics and the single calls on real URDFs."""

from __future__ import annotations

import numpy as np

from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import ratio
from .timing import us

#: (name, URDF under test/urdf, root link, tip link) of each chain
CHAINS = (
    ('Panda URDF', 'panda.urdf', 'panda_link0', 'panda_link8'),
    ('Baxter right arm', 'baxter_right_arm.urdf', 'right_arm_mount', 'right_gripper'),
    ('UR10', 'ur10.urdf', 'base_link', 'tool0'),
    ('Allegro index finger', 'allegro_right_hand.urdf', 'palm_link', 'link_3.0_tip'),
    ('test arm_fixed', 'arm_fixed.urdf', 'base_link', 'tool0'),
)
#: the chains whose URDF friction is timed (``inverse_dynamics`` with friction on)
FRICTION_CHAINS = ('Panda URDF', 'Baxter right arm')
#: friction-on ``inverse_dynamics`` / ``pin.rnea``
FRICTION_TARGET = 2.5
#: (our function, Pinocchio's case, our compiled entry, target ours / Pinocchio)
COMPARED = (
    ('inverse_dynamics', 'rnea', 'rnea_entry', 2.0),
    ('gravity_torques', 'computeGeneralizedGravity', 'gravity_entry', 2.0),
    ('mass_matrix', 'crba', 'crba_entry', 3.0),
)


def chain(file: str, root: str, tip: str):
    from pathlib import Path

    from newton_euler_ros.model import RobotModel

    urdf = Path(__file__).resolve().parents[2] / 'test' / 'urdf' / file
    return RobotModel.from_description_file(urdf, root, tip)


def _cases(m, q, qd, qdd) -> dict:
    """Ours (friction off and, when the URDF has some, on), Pinocchio, our bare entries."""
    from newton_euler_ros import _backend
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin
    from helpers.reference import pinocchio_model

    pm, pd, _ = pinocchio_model(m)
    jit = _backend.compiled()
    pack = m.kernel_pack.data
    out, mout = np.empty(m.dof), np.empty((m.dof, m.dof))
    rigid = dyn.inverse_dynamics(m, q, qd, qdd, friction=False)
    assert np.allclose(rigid, pin.rnea(pm, pd, q, qd, qdd), atol=1e-9)
    cases = {
        'ours inverse_dynamics': lambda: dyn.inverse_dynamics(m, q, qd, qdd, friction=False),
        'ours inverse_dynamics friction': lambda: dyn.inverse_dynamics(m, q, qd, qdd),
        'ours gravity_torques': lambda: dyn.gravity_torques(m, q),
        'ours mass_matrix': lambda: dyn.mass_matrix(m, q),
        'pin rnea': lambda: pin.rnea(pm, pd, q, qd, qdd),
        'pin computeGeneralizedGravity': lambda: pin.computeGeneralizedGravity(pm, pd, q),
        'pin crba': lambda: pin.crba(pm, pd, q),
    }
    if jit is not None:
        from newton_euler_ros.fast_paths import direct_entry

        rnea, gravity, crba = (
            direct_entry(getattr(jit, e)) for e in ('rnea_entry', 'gravity_entry', 'crba_entry')
        )
        cases.update({
            'entry rnea_entry': lambda: jit.rnea_entry(pack, dyn.ID_ROW, q, qd, qdd, out),
            'entry gravity_entry': lambda: jit.gravity_entry(pack, q, out),
            'entry crba_entry': lambda: jit.crba_entry(pack, q, mout),
            'bare rnea_entry': lambda: rnea(pack, dyn.ID_ROW, q, qd, qdd, out),
            'bare gravity_entry': lambda: gravity(pack, q, out),
            'bare crba_entry': lambda: crba(pack, q, mout),
        })
    return cases


def _friction_rows(rep: Report, times: dict, models: dict) -> list:
    rows = []
    for name in FRICTION_CHAINS:
        t, m = times[name], models[name]
        r = ratio(t['ours inverse_dynamics friction'], t['pin rnea'])
        ok = r <= FRICTION_TARGET
        rows.append([
            name, str(m.dof), us(med(t['ours inverse_dynamics friction'])),
            us(med(t['ours inverse_dynamics'])), us(med(t['pin rnea'])), f'{r:.2f}x',
            f'<= {FRICTION_TARGET:g}x', 'PASS' if ok else 'FAIL',
        ])
        rep.target(
            f'`inverse_dynamics` with the URDF friction, {name} / `rnea`', f'{r:.2f}x',
            f'<= {FRICTION_TARGET:g}x', ok,
        )
    return rows


def _single_rows(rep: Report, times: dict, models: dict) -> list:
    rows = []
    for name, t in times.items():
        for ours, ref, entry, limit in COMPARED:
            a, b = t[f'ours {ours}'], t[f'pin {ref}']
            r = ratio(a, b)
            e, bare = t.get(f'entry {entry}'), t.get(f'bare {entry}')
            share = 'n/a' if bare is None else f'{(med(a) - med(bare)) / med(a):.0%}'
            rows.append([
                name, str(models[name].dof), f'`{ours}`', us(med(a)), f'{us(med(b))} (`{ref}`)',
                'n/a' if e is None else us(med(e)), 'n/a' if bare is None else us(med(bare)),
                share, f'{r:.2f}x', f'<= {limit:g}x', 'PASS' if r <= limit else 'FAIL',
            ])
            rep.target(
                f'`{ours}` single call, {name} / `{ref}`', f'{r:.2f}x', f'<= {limit:g}x',
                r <= limit,
            )
    return rows


#: the node's message with friction / without (the same within noise)
NODE_FRICTION_TARGET = 1.1
#: friction of the node rows (viscous, Coulomb, static per joint of the Panda config)
NODE_FRICTION = {
    'friction.viscous': [0.3] * 7, 'friction.coulomb': [0.2] * 7, 'friction.static': [0.25] * 7
}


def _node_messages(rounds: int) -> dict:
    """
    Return the node logic's seconds per joint state with effort, without and with friction.

    ``InverseDynamicsLogic.on_joint_state`` on the Panda config (feedforward, observer, payload
    window: the fused step), 200 messages a round, velocities partly inside the friction band.
    """
    from newton_euler_ros import configs
    from newton_euler_ros.node import InverseDynamicsLogic
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file

    flat = flatten(load_params_file(configs.config_path('panda')))
    logics = {
        'no friction': InverseDynamicsLogic(flat),
        'friction': InverseDynamicsLogic({**flat, **NODE_FRICTION}),
    }
    names = list(logics['friction'].model.joint_names)
    rng = np.random.default_rng(0)
    count = 200
    q, qd, effort = rng.uniform(-1.0, 1.0, (3, count, 7))
    qd *= rng.choice([1.0, 1e-4], (count, 7))
    clock = {name: [1.0] for name in logics}

    def messages(name):
        logic, t = logics[name], clock[name]

        def run():
            for i in range(count):
                t[0] += 1e-3
                logic.on_joint_state(names, q[i], qd[i], t[0], t[0], effort=effort[i])

        return run

    times = interleaved({name: messages(name) for name in logics}, rounds, 0.0)
    return {name: [x / count for x in v] for name, v in times.items()}


def _node_rows(rep: Report, t: dict) -> list:
    r = ratio(t['friction'], t['no friction'])
    ok = r <= NODE_FRICTION_TARGET
    rep.target(
        "the node's joint state with friction / without (fused step)", f'{r:.2f}x',
        f'<= {NODE_FRICTION_TARGET:g}x', ok,
    )
    return [[
        us(med(t['no friction'])), us(med(t['friction'])), f'{r:.2f}x',
        f'<= {NODE_FRICTION_TARGET:g}x', 'PASS' if ok else 'FAIL',
    ]]


def section_urdf_chains(rep: Report, rounds: int):
    from newton_euler_ros import dynamics as dyn

    dyn.warmup()
    models = {name: chain(*spec) for name, *spec in CHAINS}
    times = {}
    for name, m in models.items():
        q, qd, qdd = state(m.dof)
        times[name] = interleaved(_cases(m, q, qd, qdd), rounds)
    rep.add(
        f'## URDF chains, microseconds per call ({rounds} interleaved rounds, median)', '',
        'The chains of real URDFs (example-robot-data, test/urdf) and of the tests; Pinocchio '
        "runs the same chain (helpers.reference.pinocchio_model). Friction: the URDF's "
        '`<dynamics damping friction>` (viscous, Coulomb, static = Coulomb), on by default in '
        "`inverse_dynamics`; without: `friction=False`, which Pinocchio's `rnea` matches.", '',
    )
    rep.add(*table(
        ['chain', 'n', 'ours, friction on', 'ours, friction off', '`pin.rnea`',
         'friction on / rnea', 'target', 'result'],
        _friction_rows(rep, times, models),
    ), '')
    rep.add(
        "Single calls on float64 arrays. The compiled entry point called through numba's "
        'dispatcher, and bare: its compiled function called directly, as the public '
        'function does (`fast_paths.direct_entry`; the argument unboxing, the checks, cos/sin '
        "and the kernel). Wrapper share: the part of the public function's time outside the "
        "bare call (the Python wrapper: type guards, the model's constants, the output "
        'allocation).', '',
    )
    rep.add(*table(
        ['chain', 'n', 'function', 'ours [us]', 'Pinocchio [us]', 'entry, dispatched [us]',
         'entry, bare [us]', 'wrapper share', 'ours / Pinocchio', 'target', 'result'],
        _single_rows(rep, times, models),
    ), '')
    rep.add(
        "The node's cost of friction: `InverseDynamicsLogic.on_joint_state` per joint state "
        'with effort on the Panda config (feedforward, observer and payload window in one '
        'compiled step), without friction and with viscous, Coulomb and static friction on '
        'every joint.', '',
    )
    rep.add(*table(
        ['without friction [us]', 'with friction [us]', 'with / without', 'target', 'result'],
        _node_rows(rep, _node_messages(rounds)),
    ), '')
    return times
