"""Honest uncertainty: the calibrated estimate's 95 % ellipse holds the true COM about 95 % of the time.

NEES (normalised estimation error squared, ``e^T P^-1 e`` in the observed plane) is computed here
from the known truth of simulated logs; for an honest covariance it is chi-square with 2 degrees
of freedom (mean 2, P(NEES <= 5.99) = 0.95). The paper's preset is kept, and is conservative.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.estimation.com import estimate_from_log
from dmgplan.estimation.ftlog import GripperSamples, make_log, write_log
from dmgplan.estimation.noise import load_change, noise_preset
from dmgplan.estimation.observation import observations
from dmgplan.estimation.simulate import SensorModel, simulate_tray_log

CHI2_2_95 = 5.991464547107979
NOISE = dict(sensor=SensorModel(noise_force=0.05, noise_torque=0.005))


def _nees(tray, n, seed, **options):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        com = np.array([rng.uniform(-0.1, 0.12), rng.uniform(-0.07, 0.07), tray.mid_plane_z])
        log = simulate_tray_log(tray, com, float(rng.uniform(0.05, 0.4)), 300, seed=int(rng.integers(1 << 30)), **NOISE)
        est = estimate_from_log(log, tray, **options)
        e = (est.p_com - com)[:2]
        out.append(float(e @ np.linalg.solve(est.covariance[:2, :2], e)))
    return np.array(out)


@pytest.mark.slow
def test_the_calibrated_95_ellipse_holds_the_truth_95_percent_of_the_time(tray):
    nees = _nees(tray, 200, seed=22)
    coverage = float(np.mean(nees <= CHI2_2_95))
    # 200 logs: the binomial standard deviation of a 95 % coverage is 1.5 %
    assert 0.91 <= coverage <= 0.99, coverage
    assert 1.6 < float(np.mean(nees)) < 2.6  # the mean of chi-square(2) is 2 (std of the mean 0.14)


def test_the_paper_preset_overstates_the_uncertainty(tray):
    nees = _nees(tray, 20, seed=5, **noise_preset("paper").options())
    assert np.all(nees <= CHI2_2_95) and float(np.mean(nees)) < 0.05  # a 25x-inflated ellipse, and more
    calibrated = _nees(tray, 20, seed=5)
    assert 0.5 < float(np.mean(calibrated)) < 4.0


def spliced_log(a, b, at: int):
    """``a``'s first ``at`` samples, then ``b``'s (the load moved at sample ``at``)."""
    halves = (GripperSamples(*(np.vstack([getattr(a, f"{c}{g}")[:at], getattr(b, f"{c}{g}")[at:]]) for c in ("f", "tau", "p")))
              for g in (1, 2))
    return make_log(a.t, *halves)


def _moved_log(tray, com1, com2, n=300, at=150, seed=3):
    a = simulate_tray_log(tray, com1, 0.3, n, seed=seed, **NOISE)
    b = simulate_tray_log(tray, com2, 0.3, n, seed=seed + 1, **NOISE)
    return spliced_log(a, b, at)


def test_a_moved_load_is_found_and_the_estimate_is_the_new_com(tray):
    com1, com2 = np.array([0.02, 0.01, tray.mid_plane_z]), np.array([0.05, -0.01, tray.mid_plane_z])
    est = estimate_from_log(_moved_log(tray, com1, com2), tray)
    assert est.load_change is not None and 1.5 <= est.load_change["t_s"] <= 1.6  # moved at t = 1.5 s
    assert np.linalg.norm(est.p_com[:2] - com2[:2]) < 1e-3
    still = estimate_from_log(simulate_tray_log(tray, com1, 0.3, 300, seed=3, **NOISE), tray)
    assert still.load_change is None


@pytest.mark.parametrize("case", [
    ([-0.016924783238928584, 0.0075309025320585005], 0.3903944282588391, 391915222,
     [-0.0048806167650209415, -0.04547904563979488], 293570841),
    ([-0.06607204061653874, 0.06456692580033341], 0.3765307307177658, 1058252427,
     [-0.009803377239872027, 0.08276019459730599], 503768517),
])
def test_no_sample_of_the_old_load_is_used(tray, case):
    """Moves of 5.4 and 6.0 cm at sample 150 that a median split places early: the estimate must
    start after the change, and its 95 % ellipse (NEES computed here) hold the new COM."""
    c1, m, s1, c2, s2 = case
    z = tray.mid_plane_z
    a = simulate_tray_log(tray, [*c1, z], m, 300, seed=s1, **NOISE)
    b = simulate_tray_log(tray, [*c2, z], m, 300, seed=s2, **NOISE)
    log = spliced_log(a, b, 150)
    est = estimate_from_log(log, tray)
    assert 150 <= est.load_change["samples_dropped"] <= 165
    e = est.p_com[:2] - np.asarray(c2)
    assert float(e @ np.linalg.solve(est.covariance[:2, :2], e)) <= CHI2_2_95


def test_a_knock_on_a_sensor_is_no_load_change(tray):
    log = simulate_tray_log(tray, [0.03, 0.02], 0.3, 300, seed=4, **NOISE)
    f1 = log.f1.copy()
    f1[[60, 61, 200]] += [0.0, 0.0, -1.5]
    z, C = observations(make_log(log.t, GripperSamples(f1, log.tau1, log.p1), log.gripper(2)))
    R = np.cov((z - z.mean(axis=0)).T) + 1e-12 * np.eye(3)
    assert load_change(z, C[:, :, :2], R) is None


def test_balance_takes_an_estimate_document(tray, tmp_path):
    log = simulate_tray_log(tray, [0.04, -0.03], 0.3, 200, seed=1, **NOISE)
    path = write_log(tmp_path / "log.csv", log)
    runner = CliRunner()
    est_path = tmp_path / "est.json"
    r = runner.invoke(app, ["estimate", str(path), "--summary", "--out", str(est_path), "-q"])
    assert r.exit_code == 0, r.output
    est = json.loads(est_path.read_text())
    plans = []
    for src in (est_path, path):
        out = tmp_path / f"plan-{src.stem}.json"
        r = runner.invoke(app, ["balance", "--ft-log", str(src), "--step", "10", "--angle-step", "10", "--out", str(out), "-q"])
        assert r.exit_code == 0, r.output
        plans.append(json.loads(out.read_text()))
    assert plans[0]["estimate"]["p_com"] == pytest.approx(est["p_com"], abs=1e-12)
    assert [p["targets"]["1"]["node"] for p in plans] == [plans[1]["targets"]["1"]["node"]] * 2
    assert plans[0]["robust"]["targets"]["torque_error_bound_Nm"] < 0.01  # an honest bound, far below 0.3 N m
    r = runner.invoke(app, ["balance", "--ft-log", str(tmp_path / "plan-est.json"), "--step", "10", "-q"])
    assert r.exit_code == 2 and "not a COM estimate" in r.output


def test_estimate_noise_presets_on_the_command_line(tray, tmp_path):
    """``estimate --noise paper`` runs the paper's filter (R = 0.1 I (N m)^2, Q = 0.01 I m^2/s, WB IV)
    and states a 2-sigma ellipse tens of times the calibrated default's, whose R is near the sensors'
    noise (0.005 N m per torque component here, so R of order 1e-4 (N m)^2 after the observation's
    sums) and whose Q is 0; the calibrated estimate is within 1 mm of the truth (the paper's, whose random walk forgets
    early samples, within 5 mm); an unknown preset is exit 2."""
    truth = np.array([0.04, -0.03])
    path = write_log(tmp_path / "log.csv", simulate_tray_log(tray, truth, 0.3, 200, seed=1, **NOISE))
    runner = CliRunner()
    docs = {}
    for name, extra in {"paper": ["--noise", "paper"], "default": []}.items():
        out = tmp_path / f"{name}.json"
        r = runner.invoke(app, ["estimate", str(path), "--summary", "--out", str(out), "-q", *extra])
        assert r.exit_code == 0, r.output
        docs[name] = json.loads(out.read_text())
    paper, cal = docs["paper"], docs["default"]
    np.testing.assert_allclose(paper["noise"]["observation"], 0.1 * np.eye(3))
    np.testing.assert_allclose(paper["noise"]["process"], 0.01 * np.eye(3))
    np.testing.assert_allclose(cal["noise"]["process"], np.zeros((3, 3)))
    assert 1e-6 < float(np.max(np.diag(cal["noise"]["observation"]))) < 1e-3
    err = {k: float(np.linalg.norm(np.asarray(d["p_com"][:2]) - truth)) for k, d in docs.items()}
    assert err["default"] < 1e-3 and err["paper"] < 5e-3, err
    assert max(paper["ellipse_2sigma"]["semi_axes"]) > 20 * max(cal["ellipse_2sigma"]["semi_axes"])
    r = runner.invoke(app, ["estimate", str(path), "--noise", "optimistic", "-q"])
    assert r.exit_code == 2 and "noise preset" in r.output
