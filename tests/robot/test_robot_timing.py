"""Joint-space timing: hand-derived cases of the velocity and acceleration limits (one motion, the
join of two motions), and the main plan's joints within both limits by finite differences taken here."""

from __future__ import annotations

import numpy as np
import pytest

from dmgplan.robot.timing import retime


def _speed_and_accel(t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Finite-difference speeds (T-1, J) and accelerations (T-2, J), written out here."""
    v = np.array([(q[i + 1] - q[i]) / (t[i + 1] - t[i]) for i in range(len(t) - 1)])
    a = np.array([(v[i + 1] - v[i]) / ((t[i + 2] - t[i]) / 2) for i in range(len(t) - 2)])
    return v, a


def test_a_joint_too_fast_for_its_velocity_limit_is_slowed_to_it():
    # 1 rad/s for 1 s against a 0.5 rad/s limit: every 0.1 rad step lasts 0.2 s instead of 0.1 s
    q = (0.1 * np.arange(11))[:, None]
    t = retime(0.1 * np.arange(11), np.ones(11, int), q, np.array([0.5]), amax=10.0)
    assert t == pytest.approx(0.2 * np.arange(11), rel=1e-6)


def test_a_motion_too_hard_for_the_acceleration_limit_is_slowed_uniformly():
    # 1 rad in 1 s, then stop: -1 rad/s^2 at the middle sample; 0.25 rad/s^2 allows it at 2 s per interval
    q = np.array([[0.0], [1.0], [1.0]])
    t = retime(np.array([0.0, 1.0, 2.0]), np.array([1, 1, 1]), q, np.array([10.0]), amax=0.25)
    assert t == pytest.approx([0.0, 2.0, 4.0], rel=1e-5)
    _, a = _speed_and_accel(t, q)
    assert np.max(np.abs(a)) <= 0.25 + 1e-12


def test_the_join_of_two_motions_keeps_the_acceleration_limit():
    # arm 1's joint moves 1 rad in interval 0, then arm 2's in interval 1: at the join one stops as the other
    # starts, 1 rad/s^2 each; within either motion (two samples) there is no acceleration to see
    q = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    t = retime(np.array([0.0, 1.0, 2.0]), np.array([1, 1, 2]), q, np.array([10.0, 10.0]), amax=0.25)
    _, a = _speed_and_accel(t, q)
    assert np.max(np.abs(a)) <= 0.25 + 1e-9
    assert t == pytest.approx([0.0, 2.0, 4.0], rel=1e-4)


def test_main_plan_joints_are_within_the_speed_and_acceleration_limits(dmg5):
    pytest.importorskip("pinocchio")
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner
    from dmgplan.robot.joints import JointsOptions, plan_joints

    plan = Planner(Tray.load(), dmg5).plan((0.05, 0.02), 0.25)
    default = plan_joints(plan)
    assert default.to_dict()["robot"]["accel_limit"] == 2.0        # the documented default (docs/robot.md)
    slow = plan_joints(plan, options=JointsOptions(accel_limit=0.05))
    for res, amax in ((default, 2.0), (slow, 0.05)):
        q = np.hstack([res.q1, res.q2])
        keep = np.concatenate([[True], np.diff(res.t) > 0])        # a repeated instant carries no motion
        v, a = _speed_and_accel(res.t[keep], q[keep])
        vmax = np.concatenate([c.velocity for c in res.robot.chains])
        assert np.all(np.abs(v) <= vmax * (1 + 1e-9))
        assert np.max(np.abs(a)) <= amax * (1 + 1e-6)
    assert slow.t[-1] > 2 * default.t[-1]                             # 0.05 rad/s^2 does slow it down
    assert np.array_equal(slow.q1, default.q1) and np.array_equal(slow.q2, default.q2)   # the path is the same
