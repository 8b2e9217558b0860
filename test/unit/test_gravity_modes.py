"""
Gravity at runtime and ``feedforward_gravity``, without ROS (newton_euler_ros.node.logic).

Each mode against the library computed independently (``dynamics.inverse_dynamics``,
``dynamics.gravity_torques`` on a model with the other gravity); ``robot.gravity`` changed
at runtime and swapped whole; bad gravity values refused with the field named and the last
good model kept.
"""

from __future__ import annotations

import threading
from types import SimpleNamespace

from helpers import CONFIG_DIR
from newton_euler_ros import dynamics
from newton_euler_ros.model import DEFAULT_GRAVITY
from newton_euler_ros.model import ModelError
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.node import Rejected
from newton_euler_ros.parameters import flatten
from newton_euler_ros.parameters import load_params_file
import numpy as np
import pytest

Q, QD = [0.7, -0.4], [0.3, -0.2]
#: a wall mount of the planar arm: its gravity along -x instead of -y
TILTED = [-9.81, 0.0, 0.0]


def _logic(**changes) -> InverseDynamicsLogic:
    flat = flatten(load_params_file(CONFIG_DIR / 'planar_rr.yaml'))  # gravity -y
    flat.update(state_timeout=100.0, **changes)
    return InverseDynamicsLogic(flat)


def _outputs(lg, now=0.0):
    return lg.on_joint_state(list(lg.model.joint_names), Q, QD, 0.0, now=now)


def _point(p, v=(), a=()):
    return SimpleNamespace(positions=list(p), velocities=list(v), accelerations=list(a))


def _full(model, q=Q, qd=QD):
    return dynamics.inverse_dynamics(model, np.array(q), np.array(qd), np.zeros(2))


def test_include_is_the_full_torque():
    lg = _logic()
    out = _outputs(lg)
    np.testing.assert_allclose(out.tau, _full(lg.model), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(lg.model, np.array(Q)), rtol=0, atol=1e-12
    )


def test_exclude_removes_the_models_gravity_torques():
    lg = _logic(feedforward_gravity='exclude')
    out = _outputs(lg)
    g = dynamics.gravity_torques(lg.model, np.array(Q))
    np.testing.assert_allclose(out.tau, _full(lg.model) - g, rtol=0, atol=1e-12)
    # what is left is the gravity-free torque: inverse dynamics with zero gravity
    free = _full(lg.model.with_gravity([0.0, 0.0, 0.0]))
    np.testing.assert_allclose(out.tau, free, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.gravity, g, rtol=0, atol=1e-12)  # always the full G


def test_exclude_on_a_reference_removes_g_at_the_reference_position():
    lg = _logic(feedforward_gravity='exclude')
    names = list(lg.model.joint_names)
    qr, qdr, qddr = [0.1, 1.2], [0.5, 0.4], [1.0, -2.0]
    lg.on_reference(names, [_point(qr, qdr, qddr)], now=0.0)
    out = _outputs(lg)
    assert out.mode == 'reference'
    free = dynamics.inverse_dynamics(
        lg.model.with_gravity([0.0, 0.0, 0.0]), np.array(qr), np.array(qdr), np.array(qddr)
    )
    np.testing.assert_allclose(out.tau, free, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(lg.model, np.array(Q)), rtol=0, atol=1e-12
    )


def test_difference_removes_the_robots_own_gravity_assumption():
    # the arm's controller assumes upright gravity -y; the arm is mounted with gravity -x
    lg = _logic(
        feedforward_gravity='difference',
        **{'robot.gravity': TILTED, 'robot.internal_gravity': [0.0, -9.81, 0.0]},
    )
    out = _outputs(lg)
    internal = lg.model.with_gravity([0.0, -9.81, 0.0])
    expected = _full(lg.model) - dynamics.gravity_torques(internal, np.array(Q))
    np.testing.assert_allclose(out.tau, expected, rtol=0, atol=1e-12)
    # the robot adds its G(internal): what it applies is the full torque for the real gravity
    np.testing.assert_allclose(
        out.tau + dynamics.gravity_torques(internal, np.array(Q)), _full(lg.model), atol=1e-12
    )
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(lg.model, np.array(Q)), rtol=0, atol=1e-12
    )


def test_difference_with_the_same_gravity_is_exclude():
    grav = [0.0, -9.81, 0.0]
    diff = _logic(feedforward_gravity='difference', **{'robot.internal_gravity': grav})
    excl = _logic(feedforward_gravity='exclude')
    assert diff._per_model.internal.internal is None  # no extra model, no extra gravity call
    assert _outputs(diff).tau.tobytes() == _outputs(excl).tau.tobytes()


def test_internal_gravity_default_is_the_model_default():
    assert _logic().settings.internal_gravity == tuple(DEFAULT_GRAVITY)


def test_modes_switch_at_runtime():
    lg = _logic()
    include = _outputs(lg).tau
    lg.apply(lg.propose({'feedforward_gravity': 'exclude'}))
    g = dynamics.gravity_torques(lg.model, np.array(Q))
    np.testing.assert_allclose(_outputs(lg, 0.1).tau, include - g, rtol=0, atol=1e-12)
    lg.apply(lg.propose({'robot.internal_gravity': TILTED, 'feedforward_gravity': 'difference'}))
    internal = lg.model.with_gravity(TILTED)
    np.testing.assert_allclose(
        _outputs(lg, 0.2).tau,
        include - dynamics.gravity_torques(internal, np.array(Q)),
        rtol=0,
        atol=1e-12,
    )


def test_gravity_set_at_runtime_rebuilds_the_model():
    lg = _logic()
    old = lg.model
    p = lg.propose({'robot.gravity': TILTED})
    assert lg.model is old  # nothing changes before apply
    lg.apply(p)
    assert lg.model is not old
    np.testing.assert_array_equal(lg.model.gravity, TILTED)
    out = _outputs(lg)
    tilted = old.with_gravity(TILTED)
    np.testing.assert_allclose(
        out.gravity, dynamics.gravity_torques(tilted, np.array(Q)), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(out.tau, _full(tilted), rtol=0, atol=1e-12)


def test_gravity_accepts_an_integer_list():
    lg = _logic()
    lg.apply(lg.propose({'robot.gravity': [-10, 0, 0]}))
    np.testing.assert_array_equal(lg.model.gravity, [-10.0, 0.0, 0.0])


@pytest.mark.parametrize(
    'name, value, words',
    [
        ('robot.gravity', [0.0, -9.81], 'expected an array of 3 numbers'),
        ('robot.gravity', [0.0, float('nan'), 0.0], 'nan'),
        ('robot.gravity', [0.0, float('inf'), 0.0], 'inf'),
        ('robot.gravity', [0.0, -981.0, 0.0], '-981'),  # cm/s^2
        ('robot.gravity', [80.0, 80.0, 0.0], 'magnitude 113.137'),  # each item in range
        ('robot.gravity', 'down', 'expected an array of 3 numbers'),
        ('robot.internal_gravity', [0.0, 0.0, 200.0], '200'),
        ('robot.internal_gravity', [70.0, 0.0, -80.0], 'magnitude'),
        ('feedforward_gravity', 'half', 'expected include or exclude or difference'),
    ],
)
def test_bad_gravity_values_are_refused_keeping_the_model(name, value, words):
    lg = _logic()
    before = _outputs(lg).tau
    model, settings = lg.model, lg.settings
    with pytest.raises(ModelError) as exc:
        lg.propose({name: value})
    assert exc.value.key == name
    assert words in str(exc.value)
    assert lg.model is model and lg.settings is settings
    assert _outputs(lg, 0.1).tau.tobytes() == before.tobytes()


def test_bad_gravity_at_startup_names_the_field():
    with pytest.raises(ModelError) as exc:
        _logic(**{'robot.gravity': [0.0, 0.0, -1e3]})
    assert exc.value.key == 'robot.gravity'


def test_gravity_change_is_atomic_under_concurrent_messages():
    """
    Messages handled while another thread applies gravity changes see one model whole.

    Every output equals the library's values for one of the two gravities: tau, G and the
    exclude-mode difference all for the same one, never a mix.
    """
    lg = _logic(feedforward_gravity='exclude')
    upright = lg.model
    tilted = upright.with_gravity(TILTED)
    q = np.array(Q)
    expected = {
        name: (dynamics.gravity_torques(m, q), _full(m) - dynamics.gravity_torques(m, q))
        for name, m in (('upright', upright), ('tilted', tilted))
    }
    proposals = [
        lg.propose({'robot.gravity': TILTED}),
        lg.propose({'robot.gravity': [0, -9.81, 0]}),
    ]
    stop = threading.Event()

    def flip():
        i = 0
        while not stop.is_set():
            lg.apply(proposals[i % 2])
            i += 1

    worker = threading.Thread(target=flip)
    worker.start()
    seen = set()
    try:
        for k in range(2000):
            out = _outputs(lg, now=k * 1e-3)
            match = [
                name
                for name, (g, ff) in expected.items()
                if np.allclose(out.gravity, g, atol=1e-9) and np.allclose(out.tau, ff, atol=1e-9)
            ]
            assert len(match) == 1, (out.gravity, out.tau)
            seen.add(match[0])
    finally:
        stop.set()
        worker.join()
    assert seen  # at least one gravity seen (usually both)


def test_difference_output_checked_against_the_bound():
    # |tau - G(internal)| above output_limit although |tau| and |G| are below it
    lg = _logic(
        feedforward_gravity='difference',
        output_limit=60.0,
        **{'robot.internal_gravity': [0.0, 9.81, 0.0]},  # the opposite of the model's
    )
    with pytest.raises(Rejected) as exc:
        _outputs(lg)
    assert exc.value.reason == 'output.implausible'
    assert lg.rejections['output.implausible'] == 1


@pytest.mark.parametrize('mode', ['include', 'exclude', 'difference'])
def test_trajectory_annotation_follows_the_mode(mode):
    internal = [0.0, 0.0, -9.81]
    lg = _logic(
        feedforward_gravity=mode, **{'robot.gravity': TILTED, 'robot.internal_gravity': internal}
    )
    model = lg.model
    states = [([0.1, 0.2], [0.3, -0.4], [1.0, 2.0]), ([-1.2, 0.9], [0.0, 0.5], [-0.5, 0.0])]
    points = [_point(*s) for s in states]
    got = lg.annotate(list(model.joint_names), points)
    for row, (q, qd, qdd) in zip(got, states):
        tau = dynamics.inverse_dynamics(model, np.array(q), np.array(qd), np.array(qdd))
        removed = {
            'include': np.zeros(2),
            'exclude': dynamics.gravity_torques(model, np.array(q)),
            'difference': dynamics.gravity_torques(model.with_gravity(internal), np.array(q)),
        }[mode]
        np.testing.assert_allclose(row, tau - removed, rtol=0, atol=1e-12)


def test_gravity_writable_on_the_configured_lifecycle_node():
    lg = _logic()
    lg.apply(lg.propose({'robot.gravity': TILTED}, lifecycle=True))
    np.testing.assert_array_equal(lg.model.gravity, TILTED)
    with pytest.raises(ModelError) as exc:  # the structure stays read-only
        lg.propose({'robot.joint1.mass': 3.0}, lifecycle=True)
    assert 'robot.gravity, robot.internal_gravity are writable' in str(exc.value)


def test_the_internal_model_is_built_when_proposed_not_per_message():
    lg = _logic()
    assert lg._internal.internal is None  # include: no model with another gravity
    p = lg.propose({'feedforward_gravity': 'difference', 'robot.internal_gravity': TILTED})
    np.testing.assert_array_equal(p.internal.internal.gravity, TILTED)
    lg.apply(p)
    _outputs(lg)
    assert lg._per_model.internal is p.internal  # taken over, not built again


def test_gravity_set_at_runtime_with_the_urdf_source():
    pytest.importorskip('urdf_parser_py')
    from helpers.urdfs import planar_chain

    flat = {'robot.source': 'urdf', 'robot.root_link': 'base', 'robot.tip_link': 'tip',
            'state_timeout': 100.0}
    lg = InverseDynamicsLogic(flat, description=planar_chain(2))
    upright = lg.model  # joints about z, gravity -z: G = 0
    assert not np.any(_outputs(lg).gravity)
    lg.apply(lg.propose({'robot.gravity': TILTED}))
    np.testing.assert_array_equal(lg.model.gravity, TILTED)
    out = _outputs(lg, now=0.1)
    expect = dynamics.gravity_torques(upright.with_gravity(TILTED), np.array(Q))
    assert np.all(np.abs(expect) > 1.0)
    np.testing.assert_allclose(out.gravity, expect, rtol=0, atol=1e-12)
