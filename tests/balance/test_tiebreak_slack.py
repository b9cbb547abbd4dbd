"""The tie-break's slack rule, against a brute force over all candidate pairs written here."""

from __future__ import annotations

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
