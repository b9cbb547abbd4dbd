"""The tie-break's slack rule, against a brute force over all candidate pairs written here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.solvers import solve
from dmgplan.balance.tiebreak import TieSlack, least_sliding_within_slack
from dmgplan.errors import InputError


def _errors(p1, p2, c, f):
    """|tau_e| and |f_e| of one pair from the lever arms directly: the forces that hold a rigid
    stick at p1, p2 under f at c (moment balance along the stick), and the moment left over."""
    d = p2 - p1
    s = float(np.dot(c - p1, d) / np.dot(d, d))  # where the load acts along the stick
    foot = p1 + s * d
    tau = np.cross(c - foot, f)
    return float(np.linalg.norm(tau)), float(abs(2 * s - 1) * np.linalg.norm(f))


def _brute(prob, opt, slack):
    gp = prob.dmg.grasp_points
    s1, s2 = gp[prob.start[1]], gp[prob.start[2]]
    t0, f0 = _errors(gp[opt[0]], gp[opt[1]], prob.p_com, prob.f_com)
    w = prob.weights
    sep0 = np.linalg.norm(gp[opt[1]] - gp[opt[0]])
    best = None
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            p1, p2 = gp[a], gp[b]
            sep = np.linalg.norm(p2 - p1)
            if sep == 0:
                continue
            t, f = _errors(p1, p2, prob.p_com, prob.f_com)
            if t > t0 + slack.torque or f > f0 + slack.force:
                continue
            if w.gamma and sep < w.d_min and sep < sep0:  # continuous penalty grows as the pair closes
                continue
            slide = min(np.linalg.norm(p1 - s1) + np.linalg.norm(p2 - s2), np.linalg.norm(p1 - s2) + np.linalg.norm(p2 - s1))
            key = (round(slide, 9), t)
            if best is None or key < best[0]:
                best = (key, (int(a), int(b)), t, f)
    return best, t0, f0


@pytest.mark.parametrize("slack", [TieSlack(), TieSlack(0.003, 0.5), TieSlack(0.0, 0.0)])
def test_the_kept_pair_is_the_least_sliding_within_the_slacks(dmg10, tray, slack):
    rng = np.random.default_rng(3)
    for _ in range(4):
        com = [rng.uniform(-0.1, 0.12), rng.uniform(-0.07, 0.07), tray.mid_plane_z]
        prob = BalanceProblem.create(dmg10, tray, com, mass_total=0.5, mode="torque")
        res = solve(prob, "grid")
        kept = least_sliding_within_slack(prob, (res.node1, res.node2), slack)
        best, t0, f0 = _brute(prob, (res.node1, res.node2), slack)
        assert kept.torque_error_Nm <= t0 + slack.torque + 1e-12
        assert kept.force_error_N <= f0 + slack.force + 1e-12
        assert kept.sliding_m == pytest.approx(best[0][0], abs=1e-9)
        t, f = _errors(*(dmg10.grasp_points[n] for n in kept.nodes), prob.p_com, prob.f_com)
        assert (t, f) == pytest.approx((kept.torque_error_Nm, kept.force_error_N), abs=1e-9)
        assert kept.optimum_torque_error_Nm == pytest.approx(t0, abs=1e-12)


def test_zero_slack_keeps_an_equally_balanced_pair(dmg10, tray):
    prob = BalanceProblem.create(dmg10, tray, [0.05, 0.02], mass_total=0.436, mode="torque")
    res = solve(prob, "grid")
    kept = least_sliding_within_slack(prob, (res.node1, res.node2), TieSlack(0.0, 0.0))
    assert kept.torque_error_Nm <= kept.optimum_torque_error_Nm + 1e-12
    assert kept.sliding_m <= kept.solver_sliding_m


def test_the_slacks_are_checked():
    for bad in (-1e-3, float("nan"), float("inf")):
        with pytest.raises(InputError):
            TieSlack(torque=bad)
        with pytest.raises(InputError):
            TieSlack(force=bad)


def _rms_errors(p1, p2, mu, S, f):
    """rms |tau_e| (N m) and rms |f_e| (N) of one pair for a COM ~ N(mu, S), in closed form.

    For a fixed pair both errors are affine in the COM c: the lever arm is r_a = M (c - p1) with M
    the projection off the stick d = p2 - p1, so tau_e = r_a x f = A c + b (A = -[f]x M); and
    f_e = W (2 s - 1) with s = (c - p1).d / |d|^2. For an affine error e = A c + b,
    E|e|^2 = |A mu + b|^2 + tr(A S A^T)."""
    d = p2 - p1
    M = np.eye(3) - np.outer(d, d) / (d @ d)
    fx = np.array([[0, -f[2], f[1]], [f[2], 0, -f[0]], [-f[1], f[0], 0]])
    A = -fx @ M
    mean_t = A @ (mu - p1)
    t2 = float(mean_t @ mean_t + np.trace(A @ S @ A.T))
    W = float(np.linalg.norm(f))
    g = 2 * W * d / (d @ d)
    mean_f = float(g @ (mu - p1) - W)
    f2 = mean_f ** 2 + float(g @ S @ g)
    return math.sqrt(t2), math.sqrt(f2)


@pytest.mark.parametrize("slack", [TieSlack(), TieSlack(0.003, 0.2)])
def test_under_a_com_covariance_the_slacks_apply_to_the_rms_errors(dmg10, tray, slack):
    """With a COM covariance the optimum is the robust one and the slacks bound the rms errors
    (computed here in closed form): the kept pair is the least sliding of the brute force over all
    candidate pairs within the slacks of the optimum's rms errors."""
    from dmgplan.balance.robust import solve_robust

    S2 = np.array([[4e-4, 0.0], [0.0, 2.25e-6]])  # the 20 mm x 1.5 mm uncertainty of a --com-cov example
    S = np.zeros((3, 3))
    S[:2, :2] = S2
    prob = BalanceProblem.create(dmg10, tray, [-0.03, 0.04], mass_total=tray.config.mass + 0.3, mode="torque")
    res = solve_robust(prob, S2)
    opt = (res.node1, res.node2)
    kept = least_sliding_within_slack(prob, opt, slack, cov=S2)
    gp = dmg10.grasp_points
    t0, f0 = _rms_errors(gp[opt[0]], gp[opt[1]], prob.p_com, S, prob.f_com)
    assert (kept.optimum_torque_error_Nm, kept.optimum_force_error_N) == pytest.approx((t0, f0), rel=1e-9, abs=1e-12)
    s1, s2 = gp[prob.start[1]], gp[prob.start[2]]
    w = prob.weights
    sep0 = np.linalg.norm(gp[opt[1]] - gp[opt[0]])
    best = None
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            p1, p2 = gp[a], gp[b]
            sep = np.linalg.norm(p2 - p1)
            if sep == 0 or (w.gamma and sep < w.d_min and sep < sep0):
                continue
            t, f = _rms_errors(p1, p2, prob.p_com, S, prob.f_com)
            if t > t0 + slack.torque or f > f0 + slack.force:
                continue
            slide = min(np.linalg.norm(p1 - s1) + np.linalg.norm(p2 - s2), np.linalg.norm(p1 - s2) + np.linalg.norm(p2 - s1))
            if best is None or (round(slide, 9), t) < best[0]:
                best = ((round(slide, 9), t), (int(a), int(b)))
    assert kept.sliding_m == pytest.approx(best[0][0], abs=1e-9)
    t, f = _rms_errors(*(gp[n] for n in kept.nodes), prob.p_com, S, prob.f_com)
    assert t <= t0 + slack.torque + 1e-12 and f <= f0 + slack.force + 1e-12
    assert (t, f) == pytest.approx((kept.torque_error_Nm, kept.force_error_N), rel=1e-9, abs=1e-12)
    assert kept.applies_to == "rms error under the COM covariance"

