"""Re-sampling a plan whose gripper turns its normal and angle together: at most 1 mm of travel and
1 deg of gripper-frame rotation between neighbours, measured here on the frames built here."""

from __future__ import annotations

import math

import numpy as np

from dmgplan.robot.path import resample_plan


def _frame(n, theta):
    """The plan's gripper frame (docs/dmg.md): x = tray +x projected on the tangent plane, turned by theta."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    t1 = np.array([1.0, 0, 0]) - n[0] * n
    t1 /= np.linalg.norm(t1)
    x = math.cos(theta) * t1 + math.sin(theta) * np.cross(n, t1)
    return np.column_stack([x, np.cross(n, x), n])


def _angle(Ra, Rb):
    return math.acos(max(-1.0, min(1.0, (np.trace(Ra.T @ Rb) - 1) / 2)))


def test_a_turning_normal_and_angle_are_resampled_within_1_mm_and_1_degree():
    # gripper 1 rolls over a rounded edge: the normal turns 90 deg (from +z to +y) while the angle turns 40 deg
    start = {"1": {"position": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "angle": 0.3},
             "2": {"position": [0.1, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "angle": 0.0}}
    n_end = [0.0, 1.0, 0.0]
    samples = [{"t": 0.0, "gripper": 1, "position": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "angle": 0.3},
               {"t": 2.0, "gripper": 1, "position": [0.0, 0.02, -0.02], "normal": n_end, "angle": 0.3 + math.radians(40)}]
    path = resample_plan({"start": start, "trajectory": {"samples": samples}})
    P = path.poses[:, 0]
    steps = [_angle(P[i, :3, :3], P[i + 1, :3, :3]) for i in range(len(P) - 1)]
    assert max(steps) <= math.radians(1) + 1e-9
    assert np.max(np.linalg.norm(np.diff(P[:, :3, 3], axis=0), axis=1)) <= 1e-3 + 1e-12
    # the ends are the plan's poses, the normal stays unit and turns in the plane of its two ends
    assert np.allclose(P[-1, :3, :3], _frame(n_end, 0.3 + math.radians(40)), atol=1e-12)
    assert np.allclose(P[-1, :3, 3], samples[-1]["position"], atol=1e-12)
    assert np.allclose(P[:, 0, 2], 0.0, atol=1e-12)
    # along the great circle: the normal's angle from +z grows by the same amount every step
    tilt = np.arctan2(P[:, 1, 2], P[:, 2, 2])
    assert np.allclose(np.diff(tilt), tilt[-1] / (len(tilt) - 1) * np.ones(len(tilt) - 1), atol=1e-9)
    assert np.all(np.diff(path.t) >= 0) and path.t[-1] == 2.0
    assert np.all(path.moving == 1) and np.allclose(path.poses[:, 1, :3, 3], [0.1, 0, 0])


def test_rotations_computed_together_are_the_bits_of_one_at_a_time():
    """Re-sampling takes each step's rotation from one call over its segment: the same bits as a call per
    step (the pose a robot must reach), for random normals and angles and the normals along the tray's
    axes where the tangent basis switches."""
    from dmgplan.geometry.frames import gripper_rotation

    rng = np.random.default_rng(11)
    for trial in range(300):
        k = int(rng.integers(1, 120))
        n = rng.normal(size=(k, 3))
        if trial % 3 == 0:
            n[:] = (0.0, 0.0, 1.0)
        elif trial % 3 == 1:
            n[:, 0] = 1.0
            n[:, 1:] *= 1e-4
        n /= np.linalg.norm(n, axis=1)[:, None]
        a = rng.uniform(-2 * math.pi, 4 * math.pi, k)
        R = gripper_rotation(n, a)
        for i in range(k):
            assert R[i].tobytes() == gripper_rotation(n[i], a[i]).tobytes()
