"""
Inertia tools (doc/equations.md §2).

Box and box-corner example, parallel-axis theorem and its inverse, principal axes,
combine(), entry/sign convention and validation.
"""

from newton_euler_ros import inertia
from newton_euler_ros.transforms import rot_x
from newton_euler_ros.transforms import rot_y
from newton_euler_ros.transforms import rot_z
import numpy as np
import pytest

RNG = np.random.default_rng(11)
M, W, L, H = 3.0, 0.4, 0.25, 0.1  # kg, m (w along x, l along y, h along z)


def test_box_about_centre_is_the_closed_form():
    np.testing.assert_allclose(
        inertia.box(M, W, L, H),
        np.diag([M / 12 * (H**2 + L**2), M / 12 * (W**2 + H**2), M / 12 * (L**2 + W**2)]),
        rtol=0,
        atol=1e-15,
    )


def test_box_corner_is_the_worked_example():
    expected = np.array(
        [
            [M / 3 * (L**2 + H**2), -M / 4 * W * L, -M / 4 * H * W],
            [-M / 4 * W * L, M / 3 * (W**2 + H**2), -M / 4 * H * L],
            [-M / 4 * H * W, -M / 4 * H * L, M / 3 * (L**2 + W**2)],
        ]
    )
    np.testing.assert_allclose(inertia.box_corner(M, W, L, H), expected, rtol=0, atol=1e-15)


def test_box_corner_by_integration():
    """Independent check of the corner tensor: midpoint-rule integral of ∫(y²+z²)ρ dv etc."""
    k = 40
    xs = (np.arange(k) + 0.5) / k
    x, y, z = np.meshgrid(xs * W, xs * L, xs * H, indexing='ij')
    dm = M / k**3
    num = (
        np.array(
            [
                [np.sum(y**2 + z**2), -np.sum(x * y), -np.sum(x * z)],
                [-np.sum(x * y), np.sum(x**2 + z**2), -np.sum(y * z)],
                [-np.sum(x * z), -np.sum(y * z), np.sum(x**2 + y**2)],
            ]
        )
        * dm
    )
    # midpoint rule: exact for the products, O(1/k²) for the squares
    np.testing.assert_allclose(inertia.box_corner(M, W, L, H), num, rtol=0, atol=1e-4)


def test_parallel_axis_centre_to_corner_and_back():
    p = np.array([W / 2, L / 2, H / 2])  # centre of mass in the corner frame {A}
    corner = inertia.parallel_axis(inertia.box(M, W, L, H), M, p)
    np.testing.assert_allclose(corner, inertia.box_corner(M, W, L, H), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        inertia.parallel_axis_inverse(corner, M, p), inertia.box(M, W, L, H), rtol=0, atol=1e-15
    )


def test_parallel_axis_formula_random():
    for _ in range(20):
        m = RNG.uniform(0.1, 10)
        p = RNG.normal(size=3)
        ic = _random_tensor()
        expected = ic + m * (p @ p * np.eye(3) - np.outer(p, p))
        np.testing.assert_allclose(
            inertia.parallel_axis(ic, m, p), expected, rtol=1e-14, atol=1e-14
        )
        np.testing.assert_allclose(
            inertia.parallel_axis_inverse(expected, m, p), ic, rtol=0, atol=1e-12
        )
        # six entries work as well as a 3x3 tensor
        np.testing.assert_allclose(
            inertia.parallel_axis(inertia.entries(ic), m, p), expected, rtol=1e-14, atol=1e-14
        )


def _random_tensor(scale=1.0):
    a, b = RNG.uniform(0.1, 1.0, 2) * scale
    c = RNG.uniform(abs(a - b), a + b)  # triangle inequality holds
    r = rot_z(RNG.uniform(-3, 3)) @ rot_y(RNG.uniform(-3, 3)) @ rot_x(RNG.uniform(-3, 3))
    return r @ np.diag([a, b, c]) @ r.T


def test_principal_axes_recover_moments_and_axes():
    for _ in range(20):
        moments = np.sort(RNG.uniform(0.1, 2.0, 3))
        r = rot_z(RNG.uniform(-3, 3)) @ rot_y(RNG.uniform(-3, 3)) @ rot_x(RNG.uniform(-3, 3))
        i = r @ np.diag(moments) @ r.T
        got, axes = inertia.principal_axes(i)
        np.testing.assert_allclose(got, moments, rtol=0, atol=1e-13)
        np.testing.assert_allclose(axes.T @ i @ axes, np.diag(moments), rtol=0, atol=1e-13)
        np.testing.assert_allclose(axes.T @ axes, np.eye(3), rtol=0, atol=1e-13)
        assert np.linalg.det(axes) == pytest.approx(1.0)  # right-handed
        # each principal axis is ± the rotated coordinate axis
        np.testing.assert_allclose(np.abs(np.sum(axes * r, axis=0)), 1.0, rtol=0, atol=1e-9)
        # trace is invariant under rotation
        assert np.trace(i) == pytest.approx(moments.sum(), abs=1e-13)


def test_principal_axes_of_box_corner():
    moments, axes = inertia.principal_axes(inertia.box_corner(M, W, L, H))
    corner = inertia.box_corner(M, W, L, H)
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(corner)), moments, rtol=0, atol=1e-14)
    np.testing.assert_allclose(corner @ axes, axes * moments, rtol=0, atol=1e-14)


def test_combine_two_half_boxes_is_the_whole_box():
    half = inertia.box(M / 2, W / 2, L, H)
    mass, com, ic = inertia.combine(
        [(M / 2, [-W / 4, 0.0, 0.0], half), (M / 2, [W / 4, 0.0, 0.0], half)]
    )
    assert mass == pytest.approx(M)
    np.testing.assert_allclose(com, 0.0, atol=1e-16)
    np.testing.assert_allclose(ic, inertia.box(M, W, L, H), rtol=0, atol=1e-15)


def test_combine_off_centre_matches_hand_computation():
    b1 = (1.0, np.array([0.1, 0.2, 0.3]), _random_tensor(0.1))
    b2 = (3.0, np.array([-0.4, 0.0, 0.5]), _random_tensor(0.1))
    mass, com, ic = inertia.combine([b1, b2])
    assert mass == 4.0
    np.testing.assert_allclose(com, (1.0 * b1[1] + 3.0 * b2[1]) / 4.0, rtol=0, atol=1e-15)
    # about the base origin, the tensors add; shift that back to the combined com
    about_origin = sum(inertia.parallel_axis(b[2], b[0], b[1]) for b in (b1, b2))
    np.testing.assert_allclose(
        inertia.parallel_axis(ic, mass, com), about_origin, rtol=0, atol=1e-14
    )
    # zero total mass: zero body at the origin
    m0, c0, i0 = inertia.combine([(0.0, [1.0, 2.0, 3.0], np.zeros((3, 3)))])
    assert m0 == 0.0 and not np.any(c0) and not np.any(i0)


def test_entries_and_sign_convention():
    six = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]  # Ixx Iyy Izz Ixy Ixz Iyz as matrix entries (URDF)
    t = inertia.tensor(six)
    np.testing.assert_array_equal(t, [[1.0, 0.1, 0.2], [0.1, 2.0, 0.3], [0.2, 0.3, 3.0]])
    assert inertia.entries(t) == six
    # the box corner's off-diagonal entries are minus the products ∫xy ρ dv > 0
    assert inertia.box_corner(M, W, L, H)[0, 1] < 0


def test_rotate_keeps_moments():
    i = _random_tensor()
    r = rot_x(0.3) @ rot_z(-1.2)
    np.testing.assert_allclose(
        np.linalg.eigvalsh(inertia.rotate(i, r)), np.linalg.eigvalsh(i), rtol=0, atol=1e-14
    )


def test_check_rejects_bad_tensors_and_warns_on_triangle():
    with pytest.raises(ValueError, match='link.inertia: not positive semi-definite'):
        inertia.check([1.0, 1.0, -0.5, 0.0, 0.0, 0.0], name='link.inertia')
    with pytest.raises(ValueError, match='not symmetric'):
        inertia.check(np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    with pytest.raises(ValueError, match='non-finite'):
        inertia.check([np.nan, 1.0, 1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match='6 entries'):
        inertia.tensor([1.0, 2.0])
    _, warnings = inertia.check([0.066, 0.086, 0.0125, 0.0, 0.0, 0.0], name='puma3')  # Puma link 3
    assert len(warnings) == 1 and 'triangle' in warnings[0]
    assert inertia.triangle_violations(inertia.box(M, W, L, H)) == []
