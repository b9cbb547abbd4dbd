"""COM estimation (dmgplan.estimation.kalman, ``dmgplan estimate``): WB eq. 12-14 (docs/theory.md#kalman-filter)."""

from __future__ import annotations

import dataclasses
import json
import math
import sys

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.core.jsonio import dumps
from dmgplan.errors import InputError
from dmgplan.estimation.com import FilterSettings, estimate, estimate_from_log
from dmgplan.estimation.ftlog import GripperSamples, make_log, write_log
from dmgplan.estimation.kalman import kalman_filter, noise_matrix
from dmgplan.estimation.noise import noise_preset
from dmgplan.estimation.observation import PAPER_OBSERVATION_NOISE, PAPER_PROCESS_NOISE, observations, skew
from dmgplan.estimation.simulate import (
    SensorModel,
    TrayMotion,
    evenly_spaced_slides,
    simulate_log,
    simulate_tray_log,
)

G = 9.80665
P1 = np.array([-0.126, 0.0, 0.0025])
P2 = np.array([0.154, 0.0, 0.0025])
PAPER_NOISE = dict(sensor=SensorModel(noise_force=0.05, noise_torque=0.005))  # the example sensor noise of docs/estimation.md
PAPER = FilterSettings(**noise_preset("paper").options())  # the paper's Q = 0.01 I and R = 0.1 I
FILTER_FIELDS = {f.name for f in dataclasses.fields(FilterSettings)}
CHI2_2_95 = 5.991  # 95 % quantile of chi-square with 2 degrees of freedom


def random_scenario(tray, i):
    """A COM on the paper tray: one object of 0.1-0.5 kg somewhere on the plate, 1-5 cm high."""
    r = np.random.default_rng(1000 + i)
    m_o = r.uniform(0.1, 0.5)
    p_o = np.array([r.uniform(-0.116, 0.144), r.uniform(-0.08, 0.08), r.uniform(0.01, 0.05)])
    m_t = tray.config.mass
    return (m_t * tray.com + m_o * p_o) / (m_t + m_o), m_o   # combined COM of tray + object


def nees_observed(est, truth) -> float:
    """Normalised estimation error squared in the observed plane (from the 2-sigma ellipse)."""
    e = est.ellipse_directions @ (est.p_com - truth)
    return float(np.sum((e / (est.ellipse_axes / 2.0)) ** 2))


# ---------------------------------------------------------------------------- observation model
def test_skew_is_the_cross_product():
    r = np.random.default_rng(0)
    a, b = r.normal(size=(5, 3)), r.normal(size=(5, 3))
    np.testing.assert_allclose(skew(a) @ b[..., None], np.cross(a, b)[..., None], atol=1e-15)
    np.testing.assert_array_equal(skew(a).transpose(0, 2, 1), -skew(a))


def test_observation_model_by_hand():
    # 1 kg, COM (0.05, 0.02, 0) between p1 = (-0.1, 0, 0), p2 = (0.1, 0, 0): f1 = -W/4 z, f2 = -3W/4 z,
    # tau = (-0.02 W, 0, 0). r1' = f2.n / f_com.n = 3/4, r2' = 1/4, r1' p2 + r2' p1 = (0.05, 0, 0).
    W = G
    log = make_log([0.0], GripperSamples([0, 0, -W / 4], [-0.02 * W, 0, 0], [-0.1, 0, 0]),
                   GripperSamples([0, 0, -3 * W / 4], [-0.02 * W, 0, 0], [0.1, 0, 0]))
    z, C = observations(log)
    # z = tau - f_com x (0.05, 0, 0) = (-0.02 W, 0, 0) - (0, -0.05 W, 0) = (-0.02 W, 0.05 W, 0)
    np.testing.assert_allclose(z[0], [-0.02 * W, 0.05 * W, 0], atol=1e-14)
    np.testing.assert_allclose(C[0] @ [0.05, 0.02, 0.0], z[0], atol=1e-14)  # z = C p_com (WB eq. 13)
    np.testing.assert_allclose(C[0] @ [0.05, 0.02, 0.7], z[0], atol=1e-14)  # the vertical is not seen


def test_noise_free_observations_satisfy_z_equals_c_p():
    r = np.random.default_rng(1)
    for _ in range(20):
        pc = r.uniform([-0.1, -0.08, 0], [0.15, 0.08, 0.05])
        log = simulate_log(pc, r.uniform(0.2, 0.7), P1 + [0, r.uniform(-0.05, 0.05), 0], P2, 3)
        z, C = observations(log)
        np.testing.assert_allclose(np.einsum("kij,j->ki", C, pc), z, atol=1e-14)


# ---------------------------------------------------------------------------- the Kalman filter
def test_kalman_filter_scalar_case_by_hand():
    # state x (1), observation z_x = x, R = I: prior 0 +- 1, two observations of 1
    H = np.zeros((2, 3, 1))
    H[:, 0, 0] = 1.0
    z = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    run = kalman_filter(z, H, np.array([0.0, 1.0]), np.zeros(1), np.eye(1), np.zeros((1, 1)), np.eye(3))
    np.testing.assert_allclose(run.means[:, 0], [1 / 2, 2 / 3])
    np.testing.assert_allclose(run.covs[:, 0, 0], [1 / 2, 1 / 3])
    # process noise 1 per second, dt = 1 before the second sample: P = 1 / (1 / 1.5 + 1) = 0.6
    run = kalman_filter(z, H, np.array([0.0, 1.0]), np.zeros(1), np.eye(1), np.eye(1), np.eye(3))
    np.testing.assert_allclose(run.covs[:, 0, 0], [0.5, 0.6])
    np.testing.assert_allclose(run.means[:, 0], [0.5, 0.8])
    np.testing.assert_allclose(run.innovation[:, 0], [1.0, 0.5])
    np.testing.assert_allclose(run.mahalanobis, [1 / math.sqrt(2), 0.5 / math.sqrt(2.5)])


def test_kalman_filter_matches_the_textbook_covariance_form():
    r = np.random.default_rng(2)
    N, d = 30, 2
    H = r.normal(size=(N, 3, d))
    z = r.normal(size=(N, 3))
    A = r.normal(size=(3, 3))
    R = A @ A.T + 0.5 * np.eye(3)
    Q = np.diag([0.3, 0.1])
    dt = r.uniform(0, 0.1, N)
    m, P = np.array([0.2, -0.1]), np.diag([2.0, 1.0])
    run = kalman_filter(z, H, dt, m, P, Q, R)
    for k in range(N):   # independent implementation: gain K = P H^T (H P H^T + R)^-1
        P = P + Q * dt[k]
        S = H[k] @ P @ H[k].T + R
        K = P @ H[k].T @ np.linalg.inv(S)
        nu = z[k] - H[k] @ m
        np.testing.assert_allclose(run.mahalanobis[k], math.sqrt(nu @ np.linalg.solve(S, nu)), rtol=1e-9)
        m = m + K @ nu
        P = (np.eye(d) - K @ H[k]) @ P
        np.testing.assert_allclose(run.means[k], m, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(run.covs[k], P, rtol=1e-9, atol=1e-12)


def test_without_process_noise_the_filter_is_the_batch_bayes_solution():
    log = simulate_log([0.03, -0.04, 0.0025], 0.5, P1, P2, 50, seed=4, **PAPER_NOISE)
    m0 = np.array([0.01, 0.01, 0.0025])
    est = estimate(log, m0, 0.01, FilterSettings(process_noise=0, observation_noise=0.1))
    z, C = observations(log)
    # z-axis unobservable: batch solution in x, y with z fixed at the prior
    Ri = np.eye(3) / 0.1
    Hxy, zz = C[:, :, :2], z - C[:, :, 2] * m0[2]
    info = np.eye(2) / 0.01 + np.einsum("kji,jl,klm->im", Hxy, Ri, Hxy)
    rhs = m0[:2] / 0.01 + np.einsum("kji,jl,kl->i", Hxy, Ri, zz)
    np.testing.assert_allclose(est.p_com[:2], np.linalg.solve(info, rhs), atol=2e-6)  # u tilts by noise ~1e-3


# ---------------------------------------------------------------------------- theory.md#kalman-filter and docs/estimation.md
def test_noise_free_log_gives_the_true_xy_and_keeps_z_from_the_prior(tray):
    r = np.random.default_rng(5)
    for i in range(10):
        pc, m_o = random_scenario(tray, i)
        log = simulate_tray_log(tray, pc, m_o, 200, seed=i)
        prior = np.array([r.uniform(-0.1, 0.1), r.uniform(-0.1, 0.1), r.uniform(0, 0.05)])
        est = estimate(log, prior, settings=PAPER)
        np.testing.assert_allclose(est.p_com[:2], pc[:2], rtol=0, atol=1e-9)
        assert est.p_com[2] == pytest.approx(prior[2], abs=1e-12)  # an isotropic prior: z uncorrelated with x, y
        assert est.rank == 2
        np.testing.assert_array_equal(np.abs(est.unobservable_direction), [0, 0, 1])
        assert est.unobservable_direction[2] == 1.0       # oriented with the tray normal
        # unobserved: the prior's variance grows by Q_zz over the log's duration (the first sample has dt = 0)
        assert est.covariance[2, 2] == pytest.approx(0.01 + 0.01 * (log.t[-1] - log.t[0]), rel=1e-9)


def test_noise_free_through_a_csv_file_and_a_slide(tmp_path, tray):
    pc = np.array([0.06, 0.05, 0.02])
    slides = evenly_spaced_slides([(1, [-0.12, -0.06, 0.0025]), (2, [0.15, 0.07, 0.0025])], 300)
    log = simulate_tray_log(tray, pc, 0.25, 300, motion=TrayMotion(slides=slides))
    est = estimate_from_log(write_log(tmp_path / "log.csv", log), tray)
    np.testing.assert_allclose(est.p_com, [0.06, 0.05, tray.com[2]], rtol=0, atol=1e-9)
    assert est.mass_total == pytest.approx(0.186 + 0.25, rel=1e-12)
    assert est.mass_objects == pytest.approx(0.25, rel=1e-9)
    np.testing.assert_allclose(est.residual, 0.0, atol=1e-12)


def test_paper_noise_50_random_coms(tray):
    """200 samples at 0.05 N / 0.005 N m: x, y error under 5 mm; covariance consistent with the errors."""
    errors, nees_paper, nees_matched, nees_auto = [], [], [], []
    for i in range(50):
        pc, m_o = random_scenario(tray, i)
        log = simulate_tray_log(tray, pc, m_o, 200, seed=i, **PAPER_NOISE)
        est = estimate(log, tray.com, settings=PAPER)              # the paper's Q and R
        errors.append(np.abs(est.p_com[:2] - pc[:2]))
        nees_paper.append(nees_observed(est, pc))
        # R from the simulated noise, computed independently of the estimator (truth known), Q = 0
        z, C = observations(log)
        R = np.cov((z - C @ pc).T)
        nees_matched.append(nees_observed(estimate(log, tray.com, settings=FilterSettings(0, R)), pc))
        nees_auto.append(nees_observed(estimate(log, tray.com, settings=FilterSettings(0, "auto")), pc))
    errors = np.array(errors)
    assert errors.max() < 0.005
    assert np.sqrt(np.mean(np.sum(errors**2, axis=1))) < 0.002
    # the paper's noise settings overstate the sensor noise: the reported ellipse is conservative
    assert max(nees_paper) < CHI2_2_95
    # with R matching the sensors: NEES ~ chi-square(2), mean 2 (std of the mean over 50 runs: 0.28)
    for nees in (nees_matched, nees_auto):
        assert 1.3 < np.mean(nees) < 2.9
        assert 0.75 <= np.mean(np.array(nees) < 4.0) <= 0.97   # inside the 2-sigma ellipse: expected 86.5 %


def test_tilted_tray_makes_all_three_observable():
    r = np.random.default_rng(6)
    ang = r.uniform(-0.35, 0.35, (120, 2))
    g = G * np.stack([np.sin(ang[:, 0]), np.sin(ang[:, 1]) * np.cos(ang[:, 0]),
                      -np.cos(ang[:, 0]) * np.cos(ang[:, 1])], axis=1)
    pc = np.array([0.03, -0.02, 0.035])
    log = simulate_log(pc, 0.5, P1, P2, 120, motion=TrayMotion(gravity=g))
    est = estimate(log, [0.014, 0, 0.0025], settings=FilterSettings(0, 1e-12))  # trust the data
    assert est.rank == 3 and est.unobservable_direction is None
    np.testing.assert_allclose(est.p_com, pc, rtol=0, atol=1e-9)
    # the paper's settings converge there too, z more slowly (it is seen only through the tilt)
    paper = estimate(log, [0.014, 0, 0.0025])
    np.testing.assert_allclose(paper.p_com, pc, rtol=0, atol=2e-4)
    assert len(est.ellipse_axes) == 3


def test_tray_normal_column_is_used():
    # normal tilted in the log (n = (0.2, 0, 1)/|.|): r1' = f2.n / f_com.n is unchanged for parallel forces
    pc = np.array([0.02, 0.03, 0.0025])
    log = simulate_log(pc, 0.5, P1, P2, 100, motion=TrayMotion(normal=[0.2, 0.0, 1.0]))
    assert log.has_normal
    np.testing.assert_allclose(estimate(log, [0, 0, 0.0025]).p_com, pc, atol=1e-9)


def test_not_horizontal_enough_is_a_clear_error():
    log = simulate_log([0.02, 0.03, 0.0025], 0.5, P1, P2, 10, motion=TrayMotion(normal=[1.0, 0.0, 0.05]))
    with pytest.raises(InputError, match="not horizontal enough"):
        estimate(log, [0, 0, 0])
    # a limit of 89.5 degrees lets it through, and the estimate is still exact in the observed plane
    # (parallel forces: r1' = f2.n / f_com.n does not depend on n); z, along f_com, stays at the prior's 0
    # (R tiny: a noise-free log, 10 samples, so that the prior does not pull)
    est = estimate(log, [0, 0, 0], settings=FilterSettings(observation_noise=1e-8, max_tilt=math.radians(89.5)))
    np.testing.assert_allclose(est.p_com[:2], [0.02, 0.03], rtol=0, atol=1e-7)
    assert est.p_com[2] == pytest.approx(0.0, abs=1e-12)


def test_no_load_is_a_clear_error():
    log = make_log([0.0, 0.01], GripperSamples(0, 0, P1), GripperSamples(0, 0, P2))
    with pytest.raises(InputError, match="no load"):
        estimate(log, [0, 0, 0])


def test_gate_rejects_outliers():
    pc = np.array([0.05, -0.04, 0.0025])
    log = simulate_log(pc, 0.5, P1, P2, 200, seed=9, **PAPER_NOISE)
    spikes = [40, 41, 90, 150, 151, 152]
    f1 = log.f1.copy()
    f1[spikes] += [0.0, 0.0, -1.5]   # a knock on sensor 1
    bad = make_log(log.t, GripperSamples(f1, log.tau1, log.p1), log.gripper(2))
    plain = estimate(bad, [0.014, 0, 0.0025], settings=FilterSettings(0, "auto"))
    gated = estimate(bad, [0.014, 0, 0.0025], settings=FilterSettings(0, "auto", gate=4.0))
    assert set(spikes) <= set(gated.rejected.tolist())
    assert len(gated.rejected) <= len(spikes) + 2
    err_plain, err_gated = (np.linalg.norm(e.p_com[:2] - pc[:2]) for e in (plain, gated))
    assert err_gated < 0.5e-3 < err_plain
    assert len(plain.rejected) == 0  # off by default


def reference_filter(z, C, dt, m0, P0, Q, R):
    """A textbook covariance-form Kalman filter (predict P + Q dt; K = P C^T (C P C^T + R)^-1;
    P = (I - K C) P), written here independently of dmgplan's Joseph-form one."""
    m, P = np.array(m0, float), np.array(P0, float)
    for k in range(len(z)):
        P = P + Q * dt[k]
        S = C[k] @ P @ C[k].T + R
        K = np.linalg.solve(S.T, (P @ C[k].T).T).T
        m = m + K @ (z[k] - C[k] @ m)
        P = (np.eye(3) - K @ C[k]) @ P
    return m, P


def test_prior_and_noise_options_are_used():
    log = simulate_log([0.05, -0.04, 0.0025], 0.5, P1, P2, 20, seed=3, **PAPER_NOISE)
    z, C = observations(log)
    dt = np.concatenate([[0.0], np.diff(log.t)])
    a = estimate(log, [0, 0, 0.01], settings=PAPER)
    m, P = reference_filter(z, C, dt, [0, 0, 0.01], 0.01 * np.eye(3), 0.01 * np.eye(3), 0.1 * np.eye(3))
    np.testing.assert_allclose(a.p_com, m, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.covariance, P, rtol=1e-8, atol=1e-14)
    np.testing.assert_array_equal(a.process_noise, PAPER_PROCESS_NOISE * np.eye(3))
    np.testing.assert_array_equal(a.observation_noise, PAPER_OBSERVATION_NOISE * np.eye(3))
    b = estimate(log, [0, 0, 0.01], prior_cov=[1e-2, 1e-2, 4e-4], settings=FilterSettings([0, 0, 0], 0.01))
    m, P = reference_filter(z, C, dt, [0, 0, 0.01], np.diag([1e-2, 1e-2, 4e-4]), np.zeros((3, 3)), 0.01 * np.eye(3))
    np.testing.assert_allclose(b.p_com, m, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.covariance, P, rtol=1e-8, atol=1e-14)
    assert b.std[0] < a.std[0]


@pytest.mark.parametrize("xz", [0.0, 0.008])
def test_full_filter_grows_and_correlates_the_unobserved_component(xz):
    """4 s at 100 Hz, the paper's Q and R: along f_com the variance grows with Q dt, and a prior x-z
    covariance carries what is learnt about x into z (the docs' case); against the reference filter."""
    log = simulate_log([0.05, -0.04, 0.0025], 0.5, P1, P2, 400, seed=8, **PAPER_NOISE)
    P0 = 0.01 * np.eye(3)
    P0[0, 2] = P0[2, 0] = xz
    est = estimate(log, [0.0, 0.0, 0.0], prior_cov=P0, settings=PAPER)
    z, C = observations(log)
    dt = np.concatenate([[0.0], np.diff(log.t)])
    m, P = reference_filter(z, C, dt, np.zeros(3), P0, 0.01 * np.eye(3), 0.1 * np.eye(3))
    np.testing.assert_allclose(est.p_com, m, rtol=0, atol=1e-9)
    np.testing.assert_allclose(est.covariance, P, rtol=1e-7, atol=1e-13)
    if xz == 0.0:
        # along z the variance grows past the prior's 0.01 (the rank-2 shortcut kept it at 0.01), by at
        # most Q dt over the 3.99 s (the noise tilts f_com a little, so z is weakly observed)
        assert 0.01 < est.covariance[2, 2] <= 0.01 + 0.01 * (log.t[-1] - log.t[0]) + 1e-12
    else:
        # x is learnt, and z moves with it through the prior's correlation: z != its prior mean 0
        assert abs(est.p_com[2]) > 1e-3


@pytest.mark.parametrize("kw, phrase", [
    (dict(gate=0.0), "gate"),
    (dict(process_noise=-1.0), "process noise"),
    (dict(observation_noise=0.0), "observation noise"),
    (dict(observation_noise="sometimes"), "observation noise"),
    (dict(prior_cov=np.ones((3, 3))), "prior covariance"),
    (dict(prior_mean=[0, 0]), "prior mean"),
])
def test_bad_options(kw, phrase):
    log = simulate_log([0.05, -0.04, 0.0025], 0.5, P1, P2, 5)
    args = dict(prior_mean=[0, 0, 0]) | {k: v for k, v in kw.items() if k not in FILTER_FIELDS}
    settings = FilterSettings(**{k: v for k, v in kw.items() if k in FILTER_FIELDS})
    with pytest.raises(InputError, match=phrase):
        estimate(log, settings=settings, **args)


def test_noise_matrix_forms():
    np.testing.assert_array_equal(noise_matrix(0.5, "x"), 0.5 * np.eye(3))
    np.testing.assert_array_equal(noise_matrix([1, 2, 3], "x"), np.diag([1.0, 2, 3]))
    with pytest.raises(InputError, match="symmetric"):
        noise_matrix([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], "x")


def test_ellipse_axes_are_two_sigma_of_the_observed_covariance(tray):
    pc, m_o = random_scenario(tray, 3)
    est = estimate(simulate_tray_log(tray, pc, m_o, 100, seed=3), tray.com, settings=FilterSettings(0, 1e-4))
    lam = np.linalg.eigvalsh(est.covariance[:2, :2])[::-1]   # noise-free: the unobservable direction is z exactly
    np.testing.assert_allclose(est.ellipse_axes, 2 * np.sqrt(lam), rtol=1e-9)
    np.testing.assert_allclose(np.abs(est.ellipse_directions @ [0, 0, 1]), 0, atol=1e-12)


def test_sensor_rotations(tray):
    log = simulate_tray_log(tray, [0.04, -0.03], 0.3, 100, seed=1, **PAPER_NOISE)
    c, s = math.cos(0.7), math.sin(0.7)
    R1 = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    R2 = np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1.0]])   # sensor 2 mounted upside down
    raw = make_log(log.t, GripperSamples(log.f1 @ R1, log.tau1 @ R1, log.p1), GripperSamples(log.f2 @ R2, log.tau2 @ R2, log.p2))
    ref = estimate_from_log(log, tray)
    got = estimate_from_log(raw, tray, sensor_rotations={1: R1, 2: R2})
    np.testing.assert_allclose(got.p_com, ref.p_com, atol=1e-12)


def test_to_dict_is_json_and_samples_optional(tray):
    est = estimate_from_log(simulate_tray_log(tray, [0.04, -0.03], 0.3, 30, seed=2, **PAPER_NOISE), tray)
    d = json.loads(dumps(est.to_dict()))
    assert d["schema"] == "dmgplan.estimate/1" and d["rank"] == 2 and d["tray"] == "paper_tray"
    assert len(d["samples"]["innovation"]) == 30 and len(d["ellipse_2sigma"]["semi_axes"]) == 2
    # the total mass is the mean |f_com| / g: its z noise is sqrt(2) x 0.05 N (two sensors) per sample,
    # over 30 samples; 4 sigma
    sigma = math.sqrt(2) * PAPER_NOISE["sensor"].noise_force / math.sqrt(30) / 9.80665
    assert d["mass"]["objects_kg"] == pytest.approx(0.3, abs=4 * sigma)
    assert "samples" not in est.to_dict(samples=False)


def test_json_validates_against_the_shipped_schema(tray):
    from importlib import resources

    import jsonschema

    schema = json.loads((resources.files("dmgplan") / "schemas" / "estimate.schema.json").read_text())
    est = estimate_from_log(simulate_tray_log(tray, [0.04, -0.03], 0.3, 20, seed=2, **PAPER_NOISE), tray, gate=3.0)
    jsonschema.validate(json.loads(dumps(est.to_dict())), schema)
    jsonschema.validate(json.loads(dumps(est.to_dict(samples=False))), schema)
    tilted = estimate(simulate_log([0, 0, 0.01], 0.5, P1, P2, 3, motion=TrayMotion(gravity=[[0, 0, -G], [0, -3, -9], [3, 0, -9]])), [0, 0, 0])
    jsonschema.validate(json.loads(dumps(tilted.to_dict())), schema)


def test_ten_thousand_samples(tmp_path, tray):
    # the time is measured in benchmarks/bench_estimate.py (wall clock does not belong in tests)
    path = write_log(tmp_path / "big.csv", simulate_tray_log(tray, [0.04, -0.03], 0.3, 10_000, seed=1, **PAPER_NOISE))
    est = estimate_from_log(path, tray)
    assert len(est.t) == 10_000
    assert np.linalg.norm(est.p_com[:2] - [0.04, -0.03]) < 3 * float(np.max(est.std[:2]))


@pytest.fixture(scope="module")
def planner(tray, dmg10):
    from dmgplan.planning.planner import Planner

    return Planner(tray, dmg10)


def test_estimate_then_balance_lands_the_same_targets(tray, planner):
    """Estimate -> balance on a simulated log (paper noise) against balance with the true COM.

    Torque balancing has a continuum of optimal pairs (every grasp line through the COM), so the
    node pair is decided among near-ties by the least-sliding rule and can move by one lattice
    step when the COM moves by a millimetre. What must hold: the plan made from the estimate
    balances the TRUE COM as well as needed -- torque error under 0.01 N m (the paper reached
    0.025 N m) in at least 95 % of cases -- and as well as the plan made from the true COM, to
    within the tie-break's torque slack (1 mN m) and the estimate's error (about 0.2 mm times
    5 N), in most cases.
    """
    from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force

    close = good = 0
    n = 40
    for i in range(n):
        truth, m_obj = random_scenario(tray, i)
        log = simulate_tray_log(tray, truth, m_obj, 200, seed=100 + i, **PAPER_NOISE)
        est = estimate_from_log(log, tray)
        f = gravity_force(tray.config.mass + m_obj, tray.config.gravity)
        want = planner.plan(truth, m_obj)["targets"]
        got = planner.plan(est.p_com, est.mass_objects)["targets"]
        t_want, t_got = (float(grasp_wrenches(np.array(x["1"]["grasp_point"]), np.array(x["2"]["grasp_point"]),
                                              truth, f).torque_error) for x in (want, got))
        close += t_got <= t_want + 0.002
        good += t_got < 0.01
    assert good >= 0.95 * n, f"only {good}/{n} estimate-based plans balance the true COM within 0.01 N m"
    assert close >= 0.9 * n, f"only {close}/{n} estimate-based plans balance within 2 mN m of the true-COM plan"


# ---------------------------------------------------------------------------- CLI
@pytest.fixture()
def log_csv(tmp_path, tray):
    return write_log(tmp_path / "log.csv", simulate_tray_log(tray, [0.04, -0.03], 0.3, 200, seed=1, **PAPER_NOISE))


def test_cli_estimate_json_on_stdout(log_csv):
    res = CliRunner().invoke(app, ["estimate", str(log_csv), "--series"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert np.linalg.norm(np.array(d["p_com"][:2]) - [0.04, -0.03]) < 0.005
    assert d["unobservable_direction"][2] > 0.999 and len(d["samples"]["t"]) == 200
    assert "COM" in res.stderr and "unobservable" in res.stderr


def test_cli_estimate_options(tmp_path, log_csv):
    out = tmp_path / "est.json"
    res = CliRunner().invoke(app, ["estimate", str(log_csv), "--observation-noise", "auto", "--process-noise", "0",
                                   "--gate", "4", "--prior", "0", "0", "0.01", "--prior-std", "0.05",
                                   "--sensor-frame", "1", "0", "0", "0", "--summary", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    assert res.stdout == ""
    d = json.loads(out.read_text())
    assert "samples" not in d and d["noise"]["gate"] == 4.0
    assert d["prior"]["mean"] == [0.0, 0.0, 0.01] and d["prior"]["covariance"][0][0] == pytest.approx(0.0025)
    assert d["noise"]["process"] == [[0.0] * 3] * 3


@pytest.mark.parametrize("args, phrase", [
    (["--observation-noise", "lots"], "--observation-noise"),
    (["--gate", "-1"], "gate"),
    (["--sensor-frame", "3", "0", "0", "0"], "arm must be 1 or 2"),
    (["--sensor-frame", "1", "0", "0"], "--sensor-frame expects"),
    (["--max-tilt", "95"], "--max-tilt"),
    (["--prior-std", "0"], "prior std"),
])
def test_cli_estimate_bad_options_exit_2(log_csv, args, phrase):
    res = CliRunner().invoke(app, ["estimate", str(log_csv), "-q"] + args)
    assert res.exit_code == 2, res.output
    assert phrase in res.stderr


def test_cli_missing_log_exit_2(tmp_path):
    res = CliRunner().invoke(app, ["estimate", str(tmp_path / "none.csv")])
    assert res.exit_code == 2 and "not found" in res.stderr


def test_cli_plot_without_matplotlib(monkeypatch, log_csv, tmp_path):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)   # import matplotlib -> ImportError
    res = CliRunner().invoke(app, ["estimate", str(log_csv), "--plot", str(tmp_path / "p.png")])
    assert res.exit_code == 2
    assert res.stderr.strip().count("\n") == 0 and "pip install dmgplan[viz]" in res.stderr
    assert res.stdout == "" and not (tmp_path / "p.png").exists()


def test_cli_plot(log_csv, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "est.png"
    res = CliRunner().invoke(app, ["estimate", str(log_csv), "--plot", str(png), "--summary", "-q"])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
