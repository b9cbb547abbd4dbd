"""Potentials of the control basis against hand-derived values (MG eq. 1-2, section 3)."""

import numpy as np
import pytest

from dmgplan.control.potentials import (
    ContactPotential,
    GraspPotential,
    GravityContact,
    KinematicPotential,
    MotionPotential,
    SphereContacts,
    nullspace_projector,
    numerical_jacobian,
    wrench,
)
from dmgplan.errors import DmgplanError, InputError


def unit(t):
    return np.array([np.cos(t), np.sin(t)])


def circle_angles(radius=1.0):
    """Contacts at angles q on a circle, unit forces along the inward normal."""

    def cmap(q):
        p = np.array([radius * unit(t) for t in q])
        return p, -p / radius

    return cmap


def fd_gradient(fn, x, h=1e-6):
    return np.array([(fn(x + h * e) - fn(x - h * e)) / (2 * h) for e in np.eye(x.size)])


# -- nullspace projector ----------------------------------------------------------------------------
def test_nullspace_projector_properties():
    rng = np.random.default_rng(1)
    jac = rng.normal(size=(2, 5))
    n = nullspace_projector(jac)
    assert np.allclose(jac @ n, 0.0, atol=1e-12)
    assert np.allclose(n @ n, n)
    assert np.allclose(n, n.T)
    assert np.isclose(np.trace(n), 3.0)  # rank 5 - 2


def test_nullspace_projector_of_a_row_and_of_zero():
    g = np.array([3.0, 4.0])
    expected = np.eye(2) - np.outer(g, g) / 25.0
    assert np.allclose(nullspace_projector(g), expected)
    assert np.allclose(nullspace_projector(np.zeros(3)), np.eye(3))
    assert np.allclose(nullspace_projector(np.zeros((0, 3))), np.eye(3))


def test_numerical_jacobian_of_linear_map():
    a = np.array([[1.0, 2.0], [3.0, -1.0], [0.5, 0.0]])
    assert np.allclose(numerical_jacobian(lambda x: a @ x, np.array([0.3, -0.7])), a)


# -- wrench (MG eq. 1) -------------------------------------------------------------------------------
def test_wrench_planar_and_spatial_by_hand():
    # planar: f = (0, 2) at (1, 0): m_z = 1 * 2 - 0 * 0 = 2
    assert np.allclose(wrench([[1.0, 0.0]], [[0.0, 2.0]]), [0.0, 2.0, 2.0])
    # spatial: f = x at p = z: p x f = z x x = y
    assert np.allclose(wrench([[0, 0, 1.0]], [[1.0, 0, 0]]), [1, 0, 0, 0, 1, 0])
    # moments about a reference: the same force at p - ref
    assert np.allclose(wrench([[2.0, 0.0]], [[0.0, 1.0]], reference=[1.0, 0.0]), [0.0, 1.0, 1.0])
    with pytest.raises(InputError):
        wrench([[0.0, 0.0]], [[0.0, 0.0, 1.0]])


# -- grasp potential (MG eq. 1, 2) -------------------------------------------------------------------
def test_grasp_two_contacts_on_circle_hand_derived():
    # f = -(u1 + u2): eps = |u1 + u2|^2 = 2 + 2 cos(t1 - t2); normals through the centre: m = 0
    pot = GraspPotential([circle_angles(0.2)])
    for t1, t2 in [(0.3, 2.0), (0.0, np.pi), (1.0, -2.5)]:
        q = np.array([t1, t2])
        d = t1 - t2
        assert np.isclose(pot.value(q), 2 + 2 * np.cos(d))
        assert np.isclose(pot.moment_error(q), 0.0, atol=1e-24)
        expected = np.array([-2 * np.sin(d), 2 * np.sin(d)])
        assert np.allclose(pot.gradient(q), expected, atol=1e-7)
    assert pot.holds(np.array([0.0, np.pi]))
    assert not pot.holds(np.array([0.0, 2.0]))


def test_grasp_moment_error_of_opposite_faces_hand_derived():
    # contact 1 on the face x = a at height q0 pushing -x, contact 2 on x = -a at height q1 pushing +x:
    # f = 0 and m_z = q0 - q1
    a = 0.1

    def faces(q):
        return np.array([[a, q[0]], [-a, q[1]]]), np.array([[-1.0, 0.0], [1.0, 0.0]])

    pot = GraspPotential([faces])
    q = np.array([0.03, -0.02])
    assert np.isclose(pot.force_error(q), 0.0)
    assert np.isclose(pot.value(q), 0.05**2)
    assert np.allclose(pot.gradient(q), [0.1, -0.1], atol=1e-7)


def test_gravity_contact_hand_derived():
    # one contact at angle t on a circle about the COM; gravity -y at the COM with |f| = 1:
    # f_net = -u(t) + (0, -1), eps = 2 + 2 sin t, zero with the hand right below the COM
    grav = GravityContact([0.0, 0.0])
    pot = GraspPotential([circle_angles(0.18)], gravity=grav)
    for t in (0.2, -1.0, 2.5):
        q = np.array([t])
        assert np.isclose(pot.value(q), 2 + 2 * np.sin(t))
        assert np.allclose(pot.value_gradient(q), [2 * np.cos(t)], atol=1e-7)
    assert pot.value(np.array([-np.pi / 2])) < 1e-20
    with pytest.raises(InputError):
        GravityContact([0.0, 0.0], direction=[0.0, 0.0])


def ellipse_contacts(q, a=0.3, b=0.1):
    """Independent contact map: two contacts on an ellipse at parameters q, inward unit normals."""
    p = np.stack([a * np.cos(q), b * np.sin(q)], axis=1)
    n = -np.stack([np.cos(q) / a, np.sin(q) / b], axis=1)
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def test_mg_eq2_matches_an_independent_computation():
    pot = GraspPotential([ellipse_contacts])
    q = np.array([0.4, 2.9])

    def force(x):
        return ellipse_contacts(x)[1].sum(axis=0)

    def moment(x):
        p, n = ellipse_contacts(x)
        return np.sum(p[:, 0] * n[:, 1] - p[:, 1] * n[:, 0])

    g_f = fd_gradient(lambda x: force(x) @ force(x), q)
    g_m = fd_gradient(lambda x: moment(x) ** 2, q)
    assert np.linalg.norm(g_f) > 1e-2 and np.linalg.norm(g_m) > 1e-3  # both parts really act
    n_f = np.eye(2) - np.outer(g_f, g_f) / (g_f @ g_f)
    assert np.allclose(pot.force_gradient(q), g_f, atol=1e-6)
    assert np.allclose(pot.moment_gradient(q), g_m, atol=1e-6)
    assert np.allclose(pot.gradient(q), g_f + n_f @ g_m, atol=1e-6)
    # the moment part is orthogonal to the force gradient: to first order it leaves eps_f alone
    own_g_f = pot.force_gradient(q)
    assert np.isclose((pot.gradient(q) - own_g_f) @ own_g_f, 0.0, atol=1e-9)
    # the exact gradient differs from the MG eq. 2 direction, and matches finite differences of eps_w
    assert not np.allclose(pot.gradient(q), pot.value_gradient(q), atol=1e-4)
    assert np.allclose(pot.value_gradient(q), fd_gradient(pot.value, q), atol=1e-6)
    assert np.allclose(GraspPotential([ellipse_contacts], split=False).gradient(q), g_f + g_m, atol=1e-6)


def test_grasp_residual_jacobian_shapes_and_modes():
    pot = GraspPotential([SphereContacts([0.0, 0.0], [[0, 1], [2, 3]])])
    q = np.array([1.0, 0.1, -0.9, 0.3])
    assert pot.constraint_jacobian(q, "residual").shape == (3, 4)
    assert np.allclose(pot.constraint_jacobian(q, "gradient"), pot.value_gradient(q)[None, :])
    with pytest.raises(InputError):
        pot.constraint_jacobian(q, "bogus")


def test_sphere_contacts_push_towards_the_centre():
    cmap = SphereContacts([1.0, 0.0, 0.0], [[0, 1, 2]])
    p, f = cmap(np.array([1.0, 0.0, 2.0]))
    assert np.allclose(p, [[1.0, 0.0, 2.0]]) and np.allclose(f, [[0.0, 0.0, -1.0]])
    with pytest.raises(InputError):
        SphereContacts([0.0, 0.0], [[0, 1, 2]])
    with pytest.raises(InputError):
        cmap(np.array([1.0, 0.0]))  # index outside q


# -- contact, motion, kinematic ---------------------------------------------------------------------
def test_contact_on_sphere_hand_derived():
    pot = ContactPotential.on_sphere([0.0, 0.0], 1.0, [[0, 1]])
    q = np.array([2.0, 0.0])
    assert np.isclose(pot.value(q), 1.0)  # d = |p| - R = 1
    assert np.allclose(pot.gradient(q), [2.0, 0.0])  # 2 d p / |p|
    q = np.array([0.6, 0.8])
    assert pot.value(q) < 1e-24


def test_contact_in_box_is_zero_inside_and_quadratic_outside():
    pot = ContactPotential.in_box([0.0, -1.0], [1.0, 1.0], [0, 2])
    assert pot.value(np.array([0.5, 9.0, 0.0])) == 0.0
    q = np.array([1.5, 0.0, -3.0])  # 0.5 above on x0, 2 below on x2
    assert np.isclose(pot.value(q), 0.25 + 4.0)
    assert np.allclose(pot.gradient(q), [1.0, 0.0, -4.0])
    assert np.allclose(pot.gradient(q), fd_gradient(pot.value, q), atol=1e-6)


def test_motion_potential_index_and_forward():
    pot = MotionPotential([1.0, 2.0], index=[0, 1])
    q = np.array([0.0, 0.0, 5.0])
    assert np.isclose(pot.value(q), 5.0)
    assert np.allclose(pot.gradient(q), [-2.0, -4.0, 0.0])
    # forward kinematics of a unit link: x = (cos q0, sin q0), goal (0, 1): eps = 2 - 2 sin q0
    arm = MotionPotential([0.0, 1.0], forward=lambda q: np.array([np.cos(q[0]), np.sin(q[0])]))
    for t in (0.1, 1.2):
        assert np.isclose(arm.value(np.array([t])), 2 - 2 * np.sin(t))
        assert np.allclose(arm.gradient(np.array([t])), [-2 * np.cos(t)], atol=1e-6)
    with pytest.raises(InputError):
        MotionPotential([1.0], index=[0], forward=lambda q: q)


def test_kinematic_potential_centres_joints():
    pot = KinematicPotential.from_limits([-1.0, 0.0], [1.0, 2.0], [1, 2])
    assert np.allclose(pot.center, [0.0, 1.0])
    q = np.array([7.0, 1.0, 1.0])
    assert np.isclose(pot.value(q), 1.0)
    assert np.allclose(pot.gradient(q), [0.0, 2.0, 0.0])
    with pytest.raises(InputError):
        KinematicPotential.from_limits([1.0], [0.0], [0])


def test_errors_are_dmgplan_errors():
    pot = MotionPotential([0.0], index=[3])
    with pytest.raises(DmgplanError):
        pot.value(np.zeros(2))
    with pytest.raises(InputError):
        pot.value(np.zeros((2, 2)))
