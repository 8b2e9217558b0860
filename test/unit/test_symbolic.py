"""
Closed form (newton_euler_ros.symbolic) against its references.

The worked example of doc/equations.md §10 reproduced symbolically, and the generated
Python functions against the numeric library on every shipped config.

Cost cap: trig simplification only for dof <= 3 (planar_rr here); the 6/7-joint configs are
generated unsimplified with config numbers (each ~3-6 s) and exported through cse; B and C
are generated for dof <= 6 only (the Panda's 28 extra RNEA runs are skipped here).
"""

import subprocess
import sys

from helpers import load
from helpers import ROOT
from helpers import SHIPPED
from newton_euler_ros import dynamics
from newton_euler_ros.model import RobotModel
import numpy as np
import pytest

sp = pytest.importorskip('sympy')
symbolic = pytest.importorskip('newton_euler_ros.symbolic')  # needs sympy: after the skip


def _zero(expr) -> bool:
    return sp.simplify(sp.trigsimp(sp.expand(expr))) == 0


@pytest.fixture(scope='module')
def planar():
    return symbolic.closed_form(load('planar_rr'))


@pytest.fixture(scope='module')
def ref(planar):
    """Return the worked example of doc/equations.md §10 in the closed form's own symbols."""
    sym = {s.name: s for s in planar.values}
    assert set(sym) == {'l1', 'l2', 'm1', 'm2', 'g'}
    l1, l2, m1, m2, g = (sym[k] for k in ('l1', 'l2', 'm1', 'm2', 'g'))
    t1, t2 = planar.q
    d1, d2 = planar.qd
    a1, a2 = planar.qdd
    c1, c2, s2 = sp.cos(t1), sp.cos(t2), sp.sin(t2)
    c12, s12 = sp.cos(t1 + t2), sp.sin(t1 + t2)
    r = {}
    r['tau'] = sp.Matrix(
        [
            m2 * l2**2 * (a1 + a2)
            + m2 * l1 * l2 * c2 * (2 * a1 + a2)
            + (m1 + m2) * l1**2 * a1
            - m2 * l1 * l2 * s2 * d2**2
            - 2 * m2 * l1 * l2 * s2 * d1 * d2
            + m2 * l2 * g * c12
            + (m1 + m2) * l1 * g * c1,
            m2 * l1 * l2 * c2 * a1
            + m2 * l1 * l2 * s2 * d1**2
            + m2 * l2 * g * c12
            + m2 * l2**2 * (a1 + a2),
        ]
    )
    r['M'] = sp.Matrix(
        [
            [
                m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + (m1 + m2) * l1**2,
                m2 * l2**2 + m2 * l1 * l2 * c2,
            ],
            [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2],
        ]
    )
    r['V'] = sp.Matrix(
        [-m2 * l1 * l2 * s2 * d2**2 - 2 * m2 * l1 * l2 * s2 * d1 * d2, m2 * l1 * l2 * s2 * d1**2]
    )
    r['G'] = sp.Matrix([m2 * l2 * g * c12 + (m1 + m2) * l1 * g * c1, m2 * l2 * g * c12])
    r['B'] = sp.Matrix([[-2 * m2 * l1 * l2 * s2], [0]])
    r['C'] = sp.Matrix([[0, -m2 * l1 * l2 * s2], [m2 * l1 * l2 * s2, 0]])
    r['J'] = sp.Matrix([[l1 * s2, 0], [l1 * c2 + l2, l2]])
    r['Jdot'] = sp.Matrix([[l1 * c2 * d2, 0], [-l1 * s2 * d2, 0]])
    r['MX'] = sp.Matrix([[m2 + m1 / s2**2, 0], [0, m2]])
    r['VX'] = sp.Matrix(
        [
            -(m2 * l1 * c2 + m2 * l2) * d1**2
            - m2 * l2 * d2**2
            - (2 * m2 * l2 + m2 * l1 * c2 + m1 * l1 * c2 / s2**2) * d1 * d2,
            m2 * l1 * s2 * d1**2 + m2 * l1 * s2 * d1 * d2,
        ]
    )
    r['GX'] = sp.Matrix([m1 * g * c1 / s2 + m2 * g * s12, m2 * g * c12])
    return r


def test_planar_parameters_are_the_config_numbers(planar):
    assert {s.name: v for s, v in planar.values.items()} == {
        'm1': 2.0,
        'l1': 1.0,
        'm2': 1.5,
        'l2': 0.8,
        'g': 9.81,
    }
    assert planar.simplified


@pytest.mark.parametrize('name', ['tau', 'M', 'V', 'G', 'B', 'C'])
def test_worked_example_joint_space_identity(planar, ref, name):
    ours = planar.quantity(name)
    assert ours.shape == ref[name].shape
    for a, b in zip(ours, ref[name]):
        assert _zero(a - b), (name, a, b)


def test_worked_example_is_not_trivially_satisfied(planar, ref):
    # a wrong closed form must fail the identity: swap l1 and l2 in tau2
    sym = {s.name: s for s in planar.values}
    wrong = ref['tau'][1].xreplace({sym['l1']: sym['l2'], sym['l2']: sym['l1']})
    assert not _zero(planar.tau[1] - wrong)


def test_simplified_form_uses_combined_angles(planar):
    # the simplifier combines c1 c2 - s1 s2 into cos(q1 + q2) (printed c12): no products left
    q1, q2 = planar.q
    assert planar.G[1].has(sp.cos(q1 + q2))
    assert not planar.G[1].has(sp.sin(q1))
    text = planar.text(['G'])
    assert 'G[2] = g*l2*m2*c12' in text
    assert 'G[1] = g*(l1*m1*c1 + l1*m2*c1 + l2*m2*c12)' in text


def test_worked_example_cartesian_identity(planar, ref):
    J, Jd = planar.jacobians('tool')
    for a, b in zip(J[:2, :], ref['J']):
        assert _zero(a - b)
    for a, b in zip(Jd[:2, :], ref['Jdot']):
        assert _zero(a - b)
    mx, vx, gx = planar.cartesian(form='force', frame='tool', rows=(0, 1))
    for ours, key in ((mx, 'MX'), (vx, 'VX'), (gx, 'GX')):
        for a, b in zip(ours, ref[key]):
            assert _zero(a - b), (key, a, b)
    # and the simplifier returns the reference's own shape for M_X and G_X
    s2 = sp.sin(planar.q[1])
    sym = {s.name: s for s in planar.values}
    assert sp.expand(mx[0, 0] - (sym['m2'] + sym['m1'] / s2**2)) == 0


def test_cartesian_matches_numeric_library(planar):
    mx, vx, gx = planar.cartesian(form='torque', rows=(0, 1))
    model = load('planar_rr')
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.3, 2.8)])
        qd = rng.uniform(-2, 2, 2)
        sub = {
            **{s: float(v) for s, v in planar.values.items()},
            **dict(zip(planar.q, q)),
            **dict(zip(planar.qd, qd)),
        }
        want = dynamics.cartesian_dynamics(model, q, qd, form='torque', rows=(0, 1))
        for ours, w in zip((mx, vx, gx), want):
            got = np.array(ours.xreplace(sub).evalf(), dtype=float).reshape(np.shape(w))
            np.testing.assert_allclose(got, w, rtol=1e-10, atol=1e-10)


def test_crba_equals_rnea_columns_symbolically(planar):
    # column j of M = RNEA with qd = 0, gravity off, qdd = e_j (both run on symbols)
    for j in range(2):
        e = [sp.Integer(0)] * 2
        e[j] = sp.Integer(1)
        col = planar._rnea(planar._zero, e, False, False)
        for i in range(2):
            assert _zero((col[i] - planar._raw_M[i, j]).xreplace(planar.trig))


# ---------------------------------------------------------------------------- generated code
def _cf(name):
    model = load(name)
    params = 'symbols' if model.dof <= symbolic.SIMPLIFY_MAX_DOF else 'numeric'
    quantities = ['tau', 'M', 'V', 'G', 'F'] + (['B', 'C'] if model.dof <= 6 else [])
    cf = symbolic.closed_form(model, parameters=params)
    return model, cf, cf.compile(quantities), quantities


@pytest.mark.parametrize('name', SHIPPED)
def test_generated_functions_agree_with_numeric_library(name):
    model, cf, fn, quantities = _cf(name)
    assert cf.simplified == (model.dof <= 3)
    rng = np.random.default_rng(11)
    for _ in range(4):
        q = rng.uniform(-2.0, 2.0, model.dof)
        # |qd| well above the friction velocity threshold: the closed form models the moving branch
        qd = rng.uniform(0.2, 2.0, model.dof) * rng.choice([-1.0, 1.0], model.dof)
        qdd = rng.uniform(-3.0, 3.0, model.dof)
        tau = dynamics.inverse_dynamics(model, q, qd, qdd)
        scale = 1.0 + np.max(np.abs(tau))
        np.testing.assert_allclose(fn.tau(q, qd, qdd), tau, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(
            fn.mass_matrix(q), dynamics.mass_matrix(model, q), rtol=0, atol=1e-11
        )
        np.testing.assert_allclose(
            fn.velocity(q, qd), dynamics.velocity_torques(model, q, qd), rtol=0, atol=1e-10 * scale
        )
        np.testing.assert_allclose(
            fn.gravity(q), dynamics.gravity_torques(model, q), rtol=0, atol=1e-10 * scale
        )
        np.testing.assert_allclose(
            fn.friction(qd), dynamics.friction_torques(model, q, qd), rtol=0, atol=1e-10
        )
        if 'B' in quantities:
            b, c = dynamics.coriolis_centrifugal(model, q)
            np.testing.assert_allclose(
                np.array(fn.coriolis(q)).reshape(b.shape), b, rtol=0, atol=1e-10
            )
            np.testing.assert_allclose(fn.centrifugal(q), c, rtol=0, atol=1e-10)


def test_generated_parameters_are_live_arguments():
    # tau(..., m2=2.5, l1=1.3) equals the numeric library on a model with those numbers
    model = load('planar_rr')
    cf = symbolic.closed_form(model)
    fn = cf.compile(['tau'])
    j1, j2 = model.joints
    other = RobotModel(
        [j1.replace(com=[1.3, 0, 0]), j2.replace(translation=[1.3, 0, 0], mass=2.5)],
        name='planar_rr_b',
        tool_translation=model.tool_translation,
        gravity=model.gravity,
    )
    q, qd, qdd = [0.4, -1.1], [0.7, 1.9], [-2.0, 0.5]
    np.testing.assert_allclose(
        fn.tau(q, qd, qdd, m2=2.5, l1=1.3),
        dynamics.inverse_dynamics(other, q, qd, qdd),
        rtol=1e-12,
    )
    assert not np.allclose(fn.tau(q, qd, qdd), dynamics.inverse_dynamics(other, q, qd, qdd))


def test_symbol_mode_on_a_prismatic_arm_agrees_numerically():
    # stanford (joint 3 prismatic) with link parameters as symbols, unsimplified (dof 6 > cap)
    model = load('stanford')
    cf = symbolic.closed_form(model, parameters='symbols')
    assert not cf.simplified and any(s.name.startswith('m') for s in cf.values)
    fn = cf.compile(['tau'])
    q, qd, qdd = (
        np.array([0.3, -0.8, 0.45, 1.1, -0.4, 0.9]),
        np.linspace(-1, 1, 6),
        np.linspace(2, -1, 6),
    )
    np.testing.assert_allclose(
        fn.tau(q, qd, qdd), dynamics.inverse_dynamics(model, q, qd, qdd), rtol=1e-10, atol=1e-10
    )


def test_exports(planar):
    latex = planar.latex(['tau', 'M'])
    assert latex.startswith('\\begin{align*}') and latex.rstrip().endswith('\\end{align*}')
    assert (
        r'c_{12}' in latex and r'\ddot{\theta}_{1}' in latex and r'\dot{\theta}_{2}^{2}' in latex
    )
    src = planar.python_source(['tau'])
    assert (
        'import math' in src
        and 'def tau(q, qd, qdd, m1=2.0, l1=1.0, m2=1.5, l2=0.8, g=9.81):' in src
    )
    compile(src, 'generated', 'exec')


def test_caps_are_enforced():
    panda = load('panda')
    with pytest.raises(ValueError, match='dof <= 3'):
        symbolic.closed_form(panda, simplify=True)
    with pytest.raises(ValueError, match='dof <= 3'):
        symbolic.closed_form(panda, parameters='numeric').cartesian(rows=(0, 1, 2, 3, 4, 5))
    with pytest.raises(ValueError, match='parameters'):
        symbolic.closed_form(panda, parameters='bogus')


def test_import_without_sympy_names_the_extra():
    code = (
        "import sys; sys.modules['sympy'] = None\n"
        'try:\n    import newton_euler_ros.symbolic\nexcept ImportError as e:\n    print(e)\n'
    )
    out = subprocess.run(
        [sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert "optional extra 'symbolic'" in out.stdout and 'sympy' in out.stdout
