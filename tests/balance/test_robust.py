"""Targets robust to COM uncertainty (dmgplan.balance.robust), against sampling and brute force.

The oracles: Monte-Carlo averages and quantiles of the torque and force errors computed here from
WB eq. 3, 5, 9 for COMs drawn from N(mean, Sigma) (fixed seeds), scipy's folded normal, and a
brute-force minimum of the sampled expected cost over every candidate pair.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from dmgplan.balance.problem import BalanceProblem
from dmgplan.balance.robust import (
    as_covariance,
    folded_normal_quantile,
    pair_moments,
    pair_spread,
    robust_pair_cost_matrix,
    solve_robust,
)
from dmgplan.balance.weights import BalanceWeights
from dmgplan.errors import InputError


def sampled_errors(p1, p2, X, f):
    """|tau_e| (N m) and |f_e| (N) of one pair for COM samples X (K, 3), from WB eq. 3, 5, 9."""
    pr = p2 - p1
    r1 = (X - p1) @ pr / (pr @ pr)
    ra = (X - p1) - r1[:, None] * pr
    tau = np.linalg.norm(np.cross(ra, f), axis=1)
    fe = np.abs(r1 - (1 - r1)) * np.linalg.norm(f)
    return tau, fe


def diagonal_cov(long_m: float, across_m: float, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return R @ np.diag([long_m ** 2, across_m ** 2]) @ R.T


def test_folded_normal_quantile_matches_scipy():
    m = np.array([0.0, 0.3, -1.2, 2.0, 5.0])
    s = np.array([1.0, 0.5, 0.7, 0.1, 2.0])
    for level in (0.5, 0.95, 0.99):
        ref = stats.foldnorm.ppf(level, np.abs(m) / s, scale=s)
        assert np.allclose(folded_normal_quantile(m, s, level), ref, rtol=1e-9, atol=1e-12)
    assert folded_normal_quantile(-0.4, 0.0) == pytest.approx(0.4)


def test_moments_against_sampling_tilted_gravity_off_plane_grasps():
    rng = np.random.default_rng(1)
    P1 = rng.normal(size=(3, 3)) * 0.1
    P2 = rng.normal(size=(2, 3)) * 0.1
    mu = np.array([0.01, 0.02, 0.005])
    A = rng.normal(size=(3, 3)) * 0.01
    S = A @ A.T
    f = np.array([0.5, -1.0, -9.0])
    m = pair_moments(P1, P2, mu, S, f)
    X = rng.multivariate_normal(mu, S, size=100_000)
    for i in range(3):
        for j in range(2):
            tau, fe = sampled_errors(P1[i], P2[j], X, f)
            assert math.sqrt(np.mean(tau ** 2)) == pytest.approx(m.torque_rms[i, j], rel=0.01)
            assert math.sqrt(np.mean(fe ** 2)) == pytest.approx(m.force_rms[i, j], rel=0.01)
            assert np.mean(fe <= m.force_bound[i, j]) == pytest.approx(0.95, abs=0.005)
            # rank-2 torque spread: a conservative bound
            assert not m.exact[i, j]
            assert np.mean(tau <= m.torque_bound[i, j]) >= 0.95


def test_exact_95_bound_in_the_papers_setting():
    """Gravity along -z, grasps in the plane, Sigma in the plane: |tau_e| is a folded normal."""
    rng = np.random.default_rng(2)
    P1 = np.c_[rng.uniform(-0.15, -0.05, (4, 2)), np.zeros(4)]
    P2 = np.c_[rng.uniform(0.05, 0.15, (3, 2)), np.zeros(3)]
    mu = np.array([0.01, -0.02, 0.0])
    S2 = diagonal_cov(0.02, 0.0015, math.pi / 4)
    f = np.array([0.0, 0.0, -4.0])
    m = pair_moments(P1, P2, mu, S2, f)
    S3 = np.zeros((3, 3))
    S3[:2, :2] = S2
    X = rng.multivariate_normal(mu, S3, size=100_000)
    assert m.exact.all()
    for i in range(4):
        for j in range(3):
            tau, _ = sampled_errors(P1[i], P2[j], X, f)
            assert np.mean(tau <= m.torque_bound[i, j]) == pytest.approx(0.95, abs=0.004)
            assert np.quantile(tau, 0.95) == pytest.approx(m.torque_bound[i, j], rel=0.02)


def test_expected_cost_is_the_theory_closed_form():
    """J_E - J(mean) = beta (trace Sigma - p_r^T Sigma p_r / |p_r|^2) + alpha 4 p_r^T Sigma p_r / |p_r|^4."""
    rng = np.random.default_rng(3)
    P1 = np.c_[rng.uniform(-0.1, 0, (5, 2)), np.zeros(5)]
    P2 = np.c_[rng.uniform(0, 0.1, (4, 2)), np.zeros(4)]
    mu = np.array([0.02, 0.01, 0.0])
    S = as_covariance([3e-4, 1e-4, 1e-4])
    f = np.array([0, 0, -5.0])
    w = BalanceWeights(alpha=10.0, beta=100.0, gamma=0.0)
    JE = robust_pair_cost_matrix(P1, P2, mu, S, f, w)
    X = rng.multivariate_normal(mu, S, size=200_000)
    for i in range(5):
        for j in range(4):
            pr = P2[j] - P1[i]
            n = pr @ pr
            r1 = (X - P1[i]) @ pr / n
            ra = (X - P1[i]) - r1[:, None] * pr
            sampled = np.mean(w.alpha * (2 * r1 - 1) ** 2 + w.beta * np.sum(ra * ra, axis=1))
            assert JE[i, j] == pytest.approx(sampled, rel=0.01)
            r1m = (mu - P1[i]) @ pr / n
            ram = (mu - P1[i]) - r1m * pr
            closed = (w.alpha * ((2 * r1m - 1) ** 2 + 4 * pr @ S @ pr / n ** 2)
                      + w.beta * (ram @ ram + np.trace(S) - pr @ S @ pr / n))
            assert JE[i, j] == pytest.approx(closed, rel=1e-9)


def test_as_covariance_rejects_bad_input():
    assert as_covariance([1e-4, 0, 2e-4]).shape == (3, 3)
    with pytest.raises(InputError, match="positive semi-definite"):
        as_covariance([1e-4, 2e-4, 1e-4])
    with pytest.raises(InputError, match="symmetric"):
        as_covariance([[1, 0.5], [0, 1]])
    with pytest.raises(InputError, match="shape"):
        as_covariance([1, 2])


def _problem(tray, dmg, com):
    return BalanceProblem.create(dmg, tray, com, mass_total=0.186 + 0.25, weights=BalanceWeights.preset("torque"))


def test_robust_grid_is_the_brute_force_minimum_of_the_sampled_expected_cost(tray, dmg10):
    prob = _problem(tray, dmg10, [0.05, 0.02])
    S = diagonal_cov(0.02, 0.0015, math.pi / 4)
    res = solve_robust(prob, S)
    gp = dmg10.grasp_points
    c1, c2 = prob.candidates[1], prob.candidates[2]
    rng = np.random.default_rng(4)
    S3 = np.zeros((3, 3))
    S3[:2, :2] = S
    X = rng.multivariate_normal(prob.p_com, S3, size=400)
    # brute force: the expected |r_a|^2 (+ the penalty) over every pair, averaged over the samples
    best, arg = math.inf, None
    for a in c1:
        pr = gp[c2] - gp[a]
        n = np.sum(pr * pr, axis=1)
        d = X[:, None, :] - gp[a]
        r1 = np.einsum("kjc,jc->kj", d, pr) / n
        ra2 = np.sum((d - r1[..., None] * pr) ** 2, axis=2).mean(axis=0)
        J = prob.weights.beta * ra2 + prob.weights.gamma * np.where(np.sqrt(n) < prob.weights.d_min,
                                                                       (prob.weights.d_min - np.sqrt(n)) ** 2, 0.0)
        k = int(np.argmin(J))
        if J[k] < best:
            best, arg = float(J[k]), (int(a), int(c2[k]))
    # the sampled minimum and the closed-form minimum agree within the sampling error
    pr = gp[res.node2] - gp[res.node1]
    d = X - gp[res.node1]
    r1 = d @ pr / (pr @ pr)
    mine = prob.weights.beta * np.mean(np.sum((d - r1[:, None] * pr) ** 2, axis=1))
    assert mine <= best * 1.05 + 1e-9
    assert res.J == pytest.approx(float(robust_pair_cost_matrix(gp[[arg[0]]], gp[[arg[1]]], prob.p_com, S, prob.f_com,
                                                                  prob.weights)[0, 0]), rel=0.1)


def test_robust_targets_beat_mean_only_under_a_diagonal_uncertainty(tray, dmg10):
    """A COM known to 20 mm along a diagonal and 1.5 mm across (sampled truth).

    Mean-only targets: the grid optimum, and what ``balance`` plans (optimum + least-sliding tie-break).
    """
    from dmgplan.balance.solvers import solve
    from dmgplan.balance.tiebreak import least_sliding_within_slack

    prob = _problem(tray, dmg10, [0.05, 0.02])
    S = diagonal_cov(0.02, 0.0015, math.pi / 4)
    rob = solve_robust(prob, S)
    grid = solve(prob, "grid")
    planned = least_sliding_within_slack(prob, (grid.node1, grid.node2)).nodes
    rng = np.random.default_rng(5)
    S3 = np.zeros((3, 3))
    S3[:2, :2] = S
    X = rng.multivariate_normal(prob.p_com, S3, size=4000)
    gp = dmg10.grasp_points

    def rms(n1, n2):
        tau, _ = sampled_errors(gp[n1], gp[n2], X, prob.f_com)
        return math.sqrt(np.mean(tau ** 2)), tau

    rms_rob, t_rob = rms(rob.node1, rob.node2)
    assert rms_rob <= rms(grid.node1, grid.node2)[0]
    assert rms_rob < 0.5 * rms(*planned)[0]
    spread = pair_spread(prob, rob.node1, rob.node2, S)
    assert spread["torque_error_rms_Nm"] == pytest.approx(rms_rob, rel=0.05)
    assert spread["bound"] == "exact quantile"
    assert np.mean(t_rob <= spread["torque_error_bound_Nm"]) == pytest.approx(0.95, abs=0.015)
