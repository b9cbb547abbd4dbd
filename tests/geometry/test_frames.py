"""Gripper frame and orientation-angle convention (dmgplan.geometry.frames).

Convention (docs/dmg.md): z = outward normal n, x = from the contact towards the palm,
y = z x x, and x = cos(theta) t1 + sin(theta) (n x t1) with t1 = tray +x projected on the tangent
plane (tray +y when n is along x). Every expected value below is written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dmgplan.geometry.frames import (
    angle_of_direction,
    approach_direction,
    gripper_rotation,
    quaternion_from_matrix,
    reference_tangent,
    tangent_basis,
)

RNG_SEED = 20240611


def _random_normals(n, rng):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# ---------------------------------------------------------------------- rotation properties
def test_gripper_rotation_is_a_proper_rotation_with_z_along_the_normal():
    rng = np.random.default_rng(RNG_SEED)
    n = _random_normals(500, rng)
    # include the special directions (t1 switches to +y near the x axis)
    n = np.concatenate([n, [[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]])
    th = rng.uniform(-4 * np.pi, 4 * np.pi, size=len(n))
    R = gripper_rotation(n, th)
    assert R.shape == (len(n), 3, 3)
    eye = np.broadcast_to(np.eye(3), R.shape)
    assert np.allclose(np.einsum("nji,njk->nik", R, R), eye, atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-12)
    assert np.allclose(R[:, :, 2], n, atol=1e-12)  # z column = normal
    # x lies in the tangent plane, y = z x x
    assert np.allclose(np.einsum("ni,ni->n", R[:, :, 0], n), 0.0, atol=1e-12)
    assert np.allclose(R[:, :, 1], np.cross(R[:, :, 2], R[:, :, 0]), atol=1e-12)


def test_single_pose_shapes():
    R = gripper_rotation([0.0, 0.0, 1.0], 0.3)
    assert R.shape == (3, 3)
    assert approach_direction([0.0, 0.0, 1.0], 0.3).shape == (3,)
    assert np.ndim(angle_of_direction([0.0, 0.0, 1.0], [1.0, 0.0, 0.0])) == 0


# ---------------------------------------------------------------------- the theta convention
@pytest.mark.parametrize(
    "deg, x",
    [(0, (1, 0, 0)), (90, (0, 1, 0)), (180, (-1, 0, 0)), (270, (0, -1, 0)), (45, (1 / math.sqrt(2), 1 / math.sqrt(2), 0))],
)
def test_theta_about_plus_z(deg, x):
    """n = +z: theta counter-clockwise seen from above, from tray +x."""
    R = gripper_rotation([0.0, 0.0, 1.0], math.radians(deg))
    assert np.allclose(R[:, 0], x, atol=1e-12)
    # y = z x x, worked out: z x (cos, sin, 0) = (-sin, cos, 0)
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    assert np.allclose(R[:, 1], (-s, c, 0.0), atol=1e-12)


@pytest.mark.parametrize(
    "deg, x",
    [(0, (1, 0, 0)), (90, (0, -1, 0)), (180, (-1, 0, 0)), (270, (0, 1, 0))],
)
def test_theta_about_minus_z(deg, x):
    """n = -z: t1 = +x still, but n x t1 = -z x x = -y, so 90 degrees points along tray -y."""
    R = gripper_rotation([0.0, 0.0, -1.0], math.radians(deg))
    assert np.allclose(R[:, 0], x, atol=1e-12)
    assert np.allclose(R[:, 2], (0, 0, -1), atol=1e-12)
    assert np.isclose(np.linalg.det(R), 1.0)


def test_reference_tangent_special_and_tilted_normals():
    assert np.allclose(reference_tangent([0, 0, 1]), [1, 0, 0])
    assert np.allclose(reference_tangent([0, 0, -1]), [1, 0, 0])
    assert np.allclose(reference_tangent([0, 1, 0]), [1, 0, 0])
    # normal along +-x: +x has no tangent part, t1 = +y
    assert np.allclose(reference_tangent([1, 0, 0]), [0, 1, 0])
    assert np.allclose(reference_tangent([-1, 0, 0]), [0, 1, 0])
    # normal tilted by 30 degrees about y: n = (sin 30, 0, cos 30); +x minus its normal part
    # = (1 - s^2, 0, -s c) = c (c, 0, -s)  ->  t1 = (cos 30, 0, -sin 30)
    s, c = math.sin(math.radians(30)), math.cos(math.radians(30))
    t1, t2 = tangent_basis([s, 0.0, c])
    assert np.allclose(t1, [c, 0.0, -s], atol=1e-12)
    # t2 = n x t1 = (s,0,c) x (c,0,-s) = (0*(-s) - c*0, c*c - s*(-s), s*0 - 0*c) = (0, 1, 0)
    assert np.allclose(t2, [0.0, 1.0, 0.0], atol=1e-12)
    # theta = 90 deg then points along +y, theta = 0 down the slope along t1
    assert np.allclose(approach_direction([s, 0.0, c], math.pi / 2), [0, 1, 0], atol=1e-12)
    assert np.allclose(approach_direction([s, 0.0, c], 0.0), [c, 0.0, -s], atol=1e-12)


def test_tilted_normal_about_x():
    """n tilted by 40 degrees about x: n = (0, -sin 40, cos 40); +x is already tangent."""
    s, c = math.sin(math.radians(40)), math.cos(math.radians(40))
    n = np.array([0.0, -s, c])
    t1, t2 = tangent_basis(n)
    assert np.allclose(t1, [1, 0, 0], atol=1e-12)
    # n x x = (0, -s, c) x (1, 0, 0) = (0, c, s)
    assert np.allclose(t2, [0.0, c, s], atol=1e-12)
    R = gripper_rotation(n, math.radians(90))
    assert np.allclose(R[:, 0], [0.0, c, s], atol=1e-12)
    # y = n x x = (0,-s,c) x (0,c,s) = (-s*s - c*c, 0, 0) = (-1, 0, 0)
    assert np.allclose(R[:, 1], [-1.0, 0.0, 0.0], atol=1e-12)


def test_theta_is_periodic_and_counter_clockwise_about_n():
    rng = np.random.default_rng(RNG_SEED + 1)
    n = _random_normals(200, rng)
    th = rng.uniform(0, 2 * np.pi, 200)
    a = approach_direction(n, th)
    assert np.allclose(a, approach_direction(n, th + 2 * np.pi), atol=1e-12)
    assert np.allclose(a, approach_direction(n, th - 6 * np.pi), atol=1e-12)
    # a small positive increment rotates x counter-clockwise about n: (x0 x x1) . n > 0
    b = approach_direction(n, th + 1e-3)
    assert np.all(np.einsum("ni,ni->n", np.cross(a, b), n) > 0)
    # a quarter turn equals the right-hand rotation of x about n by 90 degrees: n x x
    q = approach_direction(n, th + np.pi / 2)
    assert np.allclose(q, np.cross(n, a), atol=1e-12)


# ---------------------------------------------------------------------- inverse
def test_angle_of_direction_inverts_approach_direction():
    rng = np.random.default_rng(RNG_SEED + 2)
    n = np.concatenate([_random_normals(300, rng), [[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]]])
    th = rng.uniform(0, 2 * np.pi, len(n))
    got = angle_of_direction(n, approach_direction(n, th))
    assert np.all((got >= 0) & (got < 2 * np.pi))
    diff = np.abs((got - th + np.pi) % (2 * np.pi) - np.pi)
    assert diff.max() < 1e-9
    # a direction with a normal component reads the angle of its tangent part only
    d = approach_direction(n, th) * 0.3 + 5.0 * n
    diff = np.abs((angle_of_direction(n, d) - th + np.pi) % (2 * np.pi) - np.pi)
    assert diff.max() < 1e-9


@pytest.mark.parametrize("d, deg", [((1, 0, 0), 0), ((0, 1, 0), 90), ((-1, 0, 0), 180), ((0, -1, 0), 270), ((1, 1, 0), 45)])
def test_angle_of_direction_by_hand(d, deg):
    assert math.degrees(float(angle_of_direction([0, 0, 1], d))) == pytest.approx(deg, abs=1e-9)
    # about -z the sense is reversed: 90 -> 270
    assert math.degrees(float(angle_of_direction([0, 0, -1], d))) == pytest.approx((-deg) % 360, abs=1e-9)


# ---------------------------------------------------------------------- quaternions
def test_quaternions_by_hand():
    # identity frame: n = +z, theta = 0 -> x, y, z = tray axes
    assert np.allclose(quaternion_from_matrix(gripper_rotation([0, 0, 1], 0.0)), [0, 0, 0, 1], atol=1e-12)
    # theta = 90 about +z: rotation by 90 deg about z -> (0, 0, sin 45, cos 45)
    h = math.sqrt(0.5)
    assert np.allclose(quaternion_from_matrix(gripper_rotation([0, 0, 1], math.pi / 2)), [0, 0, h, h], atol=1e-12)
    # n = -z, theta = 0: x = +x, z = -z, y = z x x = -y: rotation by 180 about x -> (1, 0, 0, 0)
    q = quaternion_from_matrix(gripper_rotation([0, 0, -1], 0.0))
    assert np.allclose(np.abs(q), [1, 0, 0, 0], atol=1e-12)


def test_quaternions_round_trip_and_sign():
    rng = np.random.default_rng(RNG_SEED + 3)
    n = _random_normals(100, rng)
    R = gripper_rotation(n, rng.uniform(0, 2 * np.pi, 100))
    q = quaternion_from_matrix(R)
    assert q.shape == (100, 4)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)
    assert np.all(q[:, 3] >= 0)
    assert np.allclose(Rotation.from_quat(q).as_matrix(), R, atol=1e-10)
    # batched shape is kept
    assert quaternion_from_matrix(R.reshape(10, 10, 3, 3)).shape == (10, 10, 4)
