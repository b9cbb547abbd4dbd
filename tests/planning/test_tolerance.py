"""Sliding only as much as needed (dmgplan.planning.tolerance) and the robust plan, against brute force.

The oracle of the least-sliding choice runs Algorithm 1 (find_in_hand_paths) on every candidate
pair within the tolerances, with the errors and limits computed here from WB eq. 2, 3, 5, 9 pair
by pair; the CLI is checked through CliRunner and once as a subprocess.
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from support import DMGPLAN
from typer.testing import CliRunner

from dmgplan.errors import InfeasibleError, InputError
from dmgplan.io.validate import validate_document
from dmgplan.planning.ordering import find_in_hand_paths
from dmgplan.planning.planner import Planner, PlanOptions
from dmgplan.planning.tolerance import Tolerances, least_sliding_pair

MASS = 0.25


def errors_here(p1, p2, pc, f):
    """|tau_e| (N m), |f_e| (N), |f1|, |f2| (N) of one pair (WB eq. 2, 3, 5, 9), written out."""
    pr = p2 - p1
    r1 = (pc - p1) @ pr / (pr @ pr)
    ra = pc - (r1 * p2 + (1 - r1) * p1)
    W = np.linalg.norm(f)
    return float(np.linalg.norm(np.cross(ra, f))), abs(2 * r1 - 1) * W, abs(1 - r1) * W, abs(r1) * W


@pytest.fixture(scope="module")
def planner(tray, dmg10):
    return Planner(tray, dmg10, [], PlanOptions())


def brute_force(planner, prob, tol):
    lim = planner.tray.config.limits
    gp = planner.dmg.grasp_points
    s = dict(prob.start)
    best = (math.inf, None)
    within = 0
    for a in prob.candidates[1]:
        for b in prob.candidates[2]:
            if a == b:
                continue
            if np.linalg.norm(gp[b] - gp[a]) < prob.weights.d_min:  # Problem 1 penalises closer pairs
                continue
            t, fe, f1, f2 = errors_here(gp[a], gp[b], prob.p_com, prob.f_com)
            if t > tol.torque or max(f1, f2) > lim.force or t > lim.torque:
                continue
            within += 1
            angles = {(g, n): planner.angle(n)[0] for g in (1, 2) for n in (s[1], s[2], a, b)}
            alt, _ = find_in_hand_paths(planner.finder, s, (int(a), int(b)), angles, "cost", prob.regions)
            if alt.feasible and alt.total_cost < best[0] - 1e-12:
                best = (alt.total_cost, (int(a), int(b)))
    return best, within


def test_least_sliding_matches_brute_force_algorithm_1(planner):
    com, m_obj, m_tot = planner.total_com([0.05, 0.02], MASS)
    prob = planner.problem(com, m_tot)
    tol = Tolerances(torque=0.004)
    ch = least_sliding_pair(prob, planner.finder, lambda n: planner.angle(n)[0], tol, planner.tray.config.limits)
    (cost, pair), within = brute_force(planner, prob, tol)
    assert 0 < within < 400  # a real selection, not one pair
    assert ch.cost == pytest.approx(cost, abs=1e-9)
    assert ch.exhaustive and not ch.zero_sliding
    assert ch.pairs_within == within
    gp = planner.dmg.grasp_points
    assert errors_here(gp[ch.nodes[0]], gp[ch.nodes[1]], prob.p_com, prob.f_com)[0] <= 0.004


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_least_sliding_is_exact_with_overlapping_regions(tray, dmg10, seed):
    """Regions that overlap at a corner and starts on one side (the other gripper is in the way):
    the search has no budget and its choice is Algorithm 1's least cost over every qualifying pair."""
    from dmgplan.geometry.polygons import Region

    regions = {1: Region.rectangle(-0.136, 0.02, 0.164, 0.1), 2: Region.rectangle(-0.136, -0.1, -0.06, 0.1)}
    rng = np.random.default_rng(seed)
    pl = Planner(tray, dmg10, [], PlanOptions(regions=regions))
    com, _, m_tot = pl.total_com([rng.uniform(-0.08, 0.0), rng.uniform(-0.02, 0.06)], 0.3)
    prob = pl.problem(com, m_tot)
    gp = dmg10.grasp_points
    t_start = errors_here(gp[prob.start[1]], gp[prob.start[2]], prob.p_com, prob.f_com)[0]
    tol = Tolerances(torque=min(float(rng.uniform(0.01, 0.03)), 0.9 * t_start))  # the start does not qualify
    ch = least_sliding_pair(prob, pl.finder, lambda n: pl.angle(n)[0], tol, tray.config.limits)
    (cost, pair), within = brute_force(pl, prob, tol)
    assert ch.exhaustive and ch.pairs_within == within > 0
    assert ch.cost == pytest.approx(cost, abs=1e-9)
    assert np.linalg.norm(gp[ch.nodes[1]] - gp[ch.nodes[0]]) >= prob.weights.d_min


def test_a_time_limit_says_the_choice_is_not_proven(planner):
    com, _, m_tot = planner.total_com([0.05, 0.02], MASS)
    prob = planner.problem(com, m_tot)
    with pytest.raises(InfeasibleError, match=r"before the search's 0 s time limit \(0 of [1-9]\d* checked with it: "
                                              r"not exhaustive\); allow more time"):
        least_sliding_pair(prob, planner.finder, lambda n: planner.angle(n)[0], Tolerances(torque=0.004),
                           planner.tray.config.limits, time_limit=0.0)


def test_zero_sliding_when_the_start_is_good_enough(planner):
    com, _, m_tot = planner.total_com([0.05, 0.02], MASS)
    prob = planner.problem(com, m_tot)
    gp = planner.dmg.grasp_points
    t0 = errors_here(gp[prob.start[1]], gp[prob.start[2]], prob.p_com, prob.f_com)[0]
    ch = least_sliding_pair(prob, planner.finder, lambda n: planner.angle(n)[0], Tolerances(t0 * 1.001),
                            planner.tray.config.limits)
    assert ch.zero_sliding and ch.cost == 0 and ch.nodes == (prob.start[1], prob.start[2])
    ch = least_sliding_pair(prob, planner.finder, lambda n: planner.angle(n)[0], Tolerances(t0 * 0.999),
                            planner.tray.config.limits)
    assert not ch.zero_sliding and ch.cost > 0


def test_infeasible_reports_the_best_reachable_errors(planner):
    import re

    com, _, m_tot = planner.total_com([0.0537, 0.0213], MASS)
    prob = planner.problem(com, m_tot)
    gp = planner.dmg.grasp_points
    lim = planner.tray.config.limits
    errs = [errors_here(gp[a], gp[b], prob.p_com, prob.f_com)
            for a in prob.candidates[1] for b in prob.candidates[2] if a != b]
    best_t = min(e[0] for e in errs if max(e[2], e[3]) <= lim.force and e[0] <= lim.torque)
    assert best_t > 1e-6
    with pytest.raises(InfeasibleError, match="best reachable torque error is") as ei:
        least_sliding_pair(prob, planner.finder, lambda n: planner.angle(n)[0], Tolerances(best_t * 0.5),
                           planner.tray.config.limits)
    reported = float(re.search(r"torque error is ([0-9.e+-]+) N m", str(ei.value)).group(1))
    assert reported == pytest.approx(best_t, rel=1e-3)


def test_tolerances_check_their_values():
    with pytest.raises(InputError):
        Tolerances()
    with pytest.raises(InputError):
        Tolerances(torque=-1.0)


def test_tolerance_under_uncertainty_applies_to_the_95_bound(tray, dmg10):
    S = np.zeros((3, 3))
    S[:2, :2] = [[1e-4, 0.9e-4], [0.9e-4, 1e-4]]
    pl = Planner(tray, dmg10, [], PlanOptions(com_cov=S, tolerances=Tolerances(torque=0.04)))
    plan = pl.plan([0.05, 0.02], MASS)
    validate_document(plan)
    n1, n2 = plan["tolerance"]["nodes"]
    assert plan["tolerance"]["applies_to"].startswith("95%")
    gp = dmg10.grasp_points
    rng = np.random.default_rng(7)
    com = np.asarray(plan["com"])
    X = rng.multivariate_normal(com, S, size=20000)
    tau = [errors_here(gp[n1], gp[n2], x, np.asarray(plan["f_com_N"]))[0] for x in X[:4000]]
    assert np.quantile(tau, 0.95) <= 0.04 * 1.02
    assert plan["robust"]["targets"]["torque_error_bound_Nm"] <= 0.04


# ---------------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def dmg_file(tmp_path_factory, dmg10) -> Path:
    p = tmp_path_factory.mktemp("tol") / "d10.json"
    dmg10.save(p)
    return p


def run(*args):
    return CliRunner().invoke(app, list(map(str, args)))


def test_cli_com_cov_reports_rms_and_bounds(dmg_file):
    r = run("balance", "--com", 0.05, 0.02, "--mass", MASS, "--dmg", dmg_file, "--com-cov", 4e-4, 3.9e-4, 4e-4)
    assert r.exit_code == 0, r.output
    plan = json.loads(r.stdout)
    validate_document(plan)
    rb = plan["robust"]
    assert rb["targets"]["torque_error_rms_Nm"] <= rb["mean_only_targets"]["torque_error_rms_Nm"]
    assert rb["start"]["bound"] == "exact quantile"
    assert "expected |tau_e| rms" in r.stderr
    bad = run("balance", "--com", 0.05, 0.02, "--dmg", dmg_file, "--com-cov", 1e-4, 2e-4, 1e-4)
    assert bad.exit_code == 2 and "--com-cov" in bad.stderr and "Traceback" not in bad.output


def test_cli_ft_log_uses_the_covariance_unless_no_robust(dmg_file, tmp_path):
    log = tmp_path / "log.csv"
    r = run("simulate", "--com", 0.04, -0.03, "--mass", 0.3, "--samples", 100, "--noise-force", 0.05,
            "--noise-torque", 0.005, "--seed", 1, "--out", log)
    assert r.exit_code == 0, r.output
    r = run("balance", "--ft-log", log, "--dmg", dmg_file)
    assert r.exit_code == 0, r.output
    plan = json.loads(r.stdout)
    assert plan["robust"]["covariance"] == plan["estimate"]["covariance"]
    r = run("balance", "--ft-log", log, "--dmg", dmg_file, "--no-robust")
    assert r.exit_code == 0 and "robust" not in json.loads(r.stdout)


def test_cli_tolerance_exit_codes(dmg_file):
    r = run("balance", "--com", 0.05, 0.02, "--mass", MASS, "--dmg", dmg_file, "--torque-tolerance", 5)
    assert r.exit_code == 0, r.output
    plan = json.loads(r.stdout)
    assert plan["tolerance"]["zero_sliding"] and all(p["length_m"] == 0 for p in plan["paths"])
    assert "zero sliding" in r.stderr
    r = run("balance", "--com", 0.05, 0.02, "--mass", MASS, "--dmg", dmg_file, "--torque-tolerance", 0.02,
            "--force-tolerance", 2)
    assert r.exit_code == 0, r.output
    plan = json.loads(r.stdout)
    assert plan["balance"]["after"]["torque_error_Nm"] <= 0.02 and plan["balance"]["after"]["force_error_N"] <= 2
    r = run("balance", "--com", 0.0537, 0.0213, "--mass", MASS, "--dmg", dmg_file, "--torque-tolerance", 1e-7)
    assert r.exit_code == 1 and "best reachable torque error" in r.stderr and "Traceback" not in r.output


def test_cli_gait_tolerance_goal(dmg_file):
    r = run("gait", "--com", -0.03, 0.03, "--mass", 0.35, "--dmg", dmg_file, "--torque-tolerance", 0.03)
    assert r.exit_code == 0, r.output
    g = json.loads(r.stdout)
    validate_document(g)
    assert g["goal"]["kind"] == "tolerance"
    assert g["balance"]["after"]["torque_error_Nm"] <= 0.03


def test_cli_tolerance_as_a_subprocess(dmg_file, tmp_path):
    out = tmp_path / "p.json"
    exe = DMGPLAN
    r = subprocess.run([str(exe), "balance", "--com", "0.05", "0.02", "--mass", str(MASS), "--dmg", str(dmg_file),
                        "--torque-tolerance", "0.02", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["tolerance"]["torque_error_Nm"] <= 0.02


def test_overlapping_regions_raise_no_numpy_warning(tray, dmg10):
    """Both grippers' regions the whole plate: candidate pairs include a node with itself (zero
    grasp separation); tolerance mode, with and without a COM covariance, must not warn (warnings
    turned into errors here)."""
    import warnings

    from dmgplan.geometry.polygons import Region

    whole = Region.rectangle(-0.15, -0.1, 0.15, 0.1)
    pl = Planner(tray, dmg10, [], PlanOptions(regions={1: whole, 2: whole}))
    com, _, m_tot = pl.total_com([-0.05, 0.05], 0.3)
    prob = pl.problem(com, m_tot)
    assert np.intersect1d(prob.candidates[1], prob.candidates[2]).size > 0  # the regions do overlap
    for cov in (None, np.diag([4e-4, 2.25e-6, 0.0])):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ch = least_sliding_pair(prob, pl.finder, lambda n: pl.angle(n)[0], Tolerances(torque=0.02),
                                    tray.config.limits, cov)
        assert ch.nodes[0] != ch.nodes[1] and math.isfinite(ch.torque_error_Nm)


def test_cli_quiet_overlapping_regions_leave_stderr_empty(dmg_file):
    box = ["-0.15", "-0.1", "0.15", "0.1"]
    for extra in ([], ["--com-cov", "4e-4", "0", "2.25e-6"]):
        r = subprocess.run([str(DMGPLAN), "balance", "--com", "-0.05", "0.05", "--mass", "0.3", "--dmg", str(dmg_file),
                            "--region1", *box, "--region2", *box, "--torque-tolerance", "0.02", "--quiet", *extra],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and r.stderr == "", r.stderr
