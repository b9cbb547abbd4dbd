"""Synthetic force-torque logs (dmgplan.estimation.simulate, ``dmgplan simulate``)."""

from __future__ import annotations

import logging
import subprocess

import numpy as np
import pytest
from dmgplan_cli.main import app
from support import DMGPLAN
from typer.testing import CliRunner

from dmgplan.errors import InputError
from dmgplan.estimation.ftlog import parse_log, read_log
from dmgplan.estimation.simulate import (
    SensorModel,
    Slide,
    TrayMotion,
    evenly_spaced_slides,
    grasp_tracks,
    simulate_log,
    simulate_tray_log,
)

G = 9.80665
P1 = np.array([-0.126, 0.0, 0.0025])
P2 = np.array([0.154, 0.0, 0.0025])


# ---------------------------------------------------------------------------- the wrench model
def test_com_midway_on_the_grasp_line_by_hand():
    # 1 kg, COM in the middle of p1 = (-0.1, 0, 0), p2 = (0.1, 0, 0): each arm carries half, no torque
    log = simulate_log([0, 0, 0], 1.0, [-0.1, 0, 0], [0.1, 0, 0], 3)
    np.testing.assert_allclose(log.f1, np.tile([0, 0, -G / 2], (3, 1)), atol=1e-15)
    np.testing.assert_allclose(log.f2, log.f1, atol=1e-15)
    np.testing.assert_allclose(log.tau1, 0.0, atol=1e-15)


def test_com_off_the_line_by_hand():
    # COM at x = 0.05 (3/4 of the way to p2), y = 0.02 off the line, 0.5 kg
    log = simulate_log([0.05, 0.02, 0], 0.5, [-0.1, 0, 0], [0.1, 0, 0], 1)
    W = 0.5 * G
    np.testing.assert_allclose(log.f1[0], [0, 0, -0.25 * W], atol=1e-14)   # (1 - r1') f_com, r1' = 3/4
    np.testing.assert_allclose(log.f2[0], [0, 0, -0.75 * W], atol=1e-14)
    # tau = r_a x f_com = (0, 0.02, 0) x (0, 0, -W) = (-0.02 W, 0, 0): the tray on the gripper
    np.testing.assert_allclose(log.tau1[0], [-0.02 * W, 0, 0], atol=1e-14)
    np.testing.assert_allclose(log.tau2[0], log.tau1[0], atol=1e-15)


def own_wrenches(p1, p2, pc, f):
    """WB eq. 2-6 written out here (not dmgplan's code): r1' = (pc - p1).p_r / |p_r|^2,
    f1 = (1 - r1') f, f2 = r1' f, tau = r_a x f with r_a = pc - (r1' p2 + (1 - r1') p1)."""
    p1, p2, pc, f = (np.asarray(a, float) for a in (p1, p2, pc, f))
    pr = p2 - p1
    r1 = np.sum((pc - p1) * pr, axis=-1) / np.sum(pr * pr, axis=-1)
    ra = pc - (r1[..., None] * p2 + (1 - r1)[..., None] * p1)
    return (1 - r1)[..., None] * f, r1[..., None] * f, np.cross(ra, f)


def test_lever_effect_com_outside_the_grasps():
    log = simulate_log([0.2, 0, 0], 1.0, [-0.1, 0, 0], [0.1, 0, 0], 1)
    assert log.f1[0, 2] > 0 and -log.f2[0, 2] > G   # one arm pushes up, the other carries more than all


def test_forces_sum_to_the_weight_and_match_the_wrench_model():
    r = np.random.default_rng(3)
    pc = r.uniform(-0.1, 0.1, 3)
    log = simulate_log(pc, 0.7, P1, P2, 4)
    np.testing.assert_allclose(log.f_com, np.tile([0, 0, -0.7 * G], (4, 1)), atol=1e-14)
    f1, f2, tau = own_wrenches(P1, P2, pc, [0, 0, -0.7 * G])
    np.testing.assert_allclose(log.f1[0], f1, atol=1e-14)
    np.testing.assert_allclose(log.f2[0], f2, atol=1e-14)
    np.testing.assert_allclose(log.tau2[0], tau, atol=1e-15)


def test_time_axis_follows_the_rate():
    log = simulate_log([0, 0, 0], 1.0, P1, P2, 5, sensor=SensorModel(rate=250.0))
    np.testing.assert_allclose(log.t, [0, 0.004, 0.008, 0.012, 0.016])


def test_per_sample_gravity_tilts_the_load():
    g = np.array([[0, 0, -G], [0, -G * np.sin(0.1), -G * np.cos(0.1)]])
    log = simulate_log([0, 0, 0], 1.0, P1, P2, 2, motion=TrayMotion(gravity=g))
    np.testing.assert_allclose(log.f_com, g, atol=1e-14)


# ---------------------------------------------------------------------------- noise, bias, seeds
def test_noise_statistics():
    n = 20000
    clean = simulate_log([0.02, 0.01, 0.0025], 0.5, P1, P2, n)
    noisy = simulate_log([0.02, 0.01, 0.0025], 0.5, P1, P2, n, sensor=SensorModel(noise_force=0.05, noise_torque=0.005), seed=11)
    ef, et = noisy.f1 - clean.f1, noisy.tau2 - clean.tau2
    np.testing.assert_allclose(ef.std(axis=0), 0.05, rtol=0.03)
    np.testing.assert_allclose(et.std(axis=0), 0.005, rtol=0.03)
    assert np.all(np.abs(ef.mean(axis=0)) < 4 * 0.05 / np.sqrt(n))
    # independent channels
    assert abs(np.corrcoef(ef[:, 2], (noisy.f2 - clean.f2)[:, 2])[0, 1]) < 0.05


def test_constant_bias_is_added_to_every_sample():
    bias = [[0.1, -0.2, 0.3, 0.01, 0.02, -0.03], [0, 0, -0.5, 0, 0, 0.004]]
    clean = simulate_log([0, 0, 0], 0.5, P1, P2, 3)
    biased = simulate_log([0, 0, 0], 0.5, P1, P2, 3, sensor=SensorModel(bias=bias))
    np.testing.assert_allclose(biased.f1 - clean.f1, np.tile(bias[0][:3], (3, 1)), atol=1e-15)
    np.testing.assert_allclose(biased.tau1 - clean.tau1, np.tile(bias[0][3:], (3, 1)), atol=1e-15)
    np.testing.assert_allclose(biased.f2 - clean.f2, np.tile(bias[1][:3], (3, 1)), atol=1e-15)
    np.testing.assert_allclose(biased.tau2 - clean.tau2, np.tile(bias[1][3:], (3, 1)), atol=1e-15)


def test_seeded_and_reproducible():
    kw = dict(sensor=SensorModel(noise_force=0.05, noise_torque=0.005))
    a = simulate_log([0, 0, 0], 0.5, P1, P2, 50, seed=7, **kw)
    b = simulate_log([0, 0, 0], 0.5, P1, P2, 50, seed=np.random.default_rng(7), **kw)
    c = simulate_log([0, 0, 0], 0.5, P1, P2, 50, seed=8, **kw)
    np.testing.assert_array_equal(a.f1, b.f1)
    np.testing.assert_array_equal(a.tau2, b.tau2)
    assert not np.array_equal(a.f1, c.f1)


# ---------------------------------------------------------------------------- slides
def test_grasp_tracks_slide_linearly():
    p1, p2 = grasp_tracks(P1, P2, 11, [Slide(2, np.array([0.154, 0.05, 0.0025]), 2, 6)])
    np.testing.assert_array_equal(p1, np.tile(P1, (11, 1)))
    np.testing.assert_allclose(p2[:3, 1], 0.0)
    np.testing.assert_allclose(p2[2:7, 1], [0, 0.0125, 0.025, 0.0375, 0.05])
    np.testing.assert_allclose(p2[6:, 1], 0.05)


def test_consecutive_slides_start_where_the_last_ended():
    slides = evenly_spaced_slides([(1, [-0.12, 0.04, 0.0025]), (1, [-0.11, -0.04, 0.0025])], 101)
    assert [(s.start, s.stop) for s in slides] == [(20, 40), (60, 80)]
    p1, _ = grasp_tracks(P1, P2, 101, slides)
    np.testing.assert_allclose(p1[50], [-0.12, 0.04, 0.0025])
    np.testing.assert_allclose(p1[-1], [-0.11, -0.04, 0.0025])


def test_wrench_model_holds_during_a_slide():
    pc = np.array([0.03, -0.02, 0.0025])
    slides = evenly_spaced_slides([(2, [0.14, 0.06, 0.0025])], 30)
    log = simulate_log(pc, 0.5, P1, P2, 30, motion=TrayMotion(slides=slides))
    _, _, tau = own_wrenches(log.p1, log.p2, pc, [0, 0, -0.5 * G])
    np.testing.assert_allclose(log.tau1, tau, atol=1e-15)
    assert len(np.unique(log.p2[:, 1])) > 5


@pytest.mark.parametrize("slide", [Slide(3, np.zeros(3), 1, 2), Slide(1, np.zeros(3), 5, 5), Slide(1, np.zeros(3), 2, 99)])
def test_bad_slides(slide):
    with pytest.raises(InputError):
        grasp_tracks(P1, P2, 10, [slide])


# ---------------------------------------------------------------------------- tray defaults
def test_simulate_tray_log_uses_the_tray(tray):
    log = simulate_tray_log(tray, [0.04, -0.03], 0.3, 4)
    np.testing.assert_allclose(log.p1[0], [-0.126, 0, 0.0025])
    np.testing.assert_allclose(log.p2[0], [0.154, 0, 0.0025])
    np.testing.assert_allclose(log.f_com[0], [0, 0, -0.486 * G], atol=1e-14)  # 0.186 kg tray + 0.3 kg
    _, _, tau = own_wrenches(log.p1[0], log.p2[0], [0.04, -0.03, 0.0025], [0, 0, -0.486 * G])
    np.testing.assert_allclose(log.tau1[0], tau, atol=1e-15)


def test_warnings_for_a_com_off_the_tray_or_without_mass(tray, caplog):
    log = logging.getLogger("dmgplan")   # the CLI's setup_logging stops propagation: listen here
    log.addHandler(caplog.handler)
    try:
        with caplog.at_level(logging.WARNING, logger="dmgplan"):
            simulate_tray_log(tray, [0.2, 0.0], 0.3, 2)         # an overhanging load
            simulate_tray_log(tray, [0.05, 0.0], 0.0, 2)        # a moved COM but no objects
    finally:
        log.removeHandler(caplog.handler)
    text = caplog.text
    assert "outside the tray's footprint" in text and "objects' mass is 0" in text
    with pytest.raises(InputError, match="far outside the tray"):
        simulate_tray_log(tray, [40.0, -30.0], 0.3, 2)          # millimetres by mistake: the planner's rule


@pytest.mark.parametrize("kw", [dict(n_samples=0), dict(sensor=SensorModel(noise_force=-1)),
                                dict(sensor=SensorModel(rate=0)), dict(mass=0)])
def test_bad_arguments(kw):
    args = dict(p_com=[0, 0, 0], mass=1.0, p1=P1, p2=P2, n_samples=3) | kw
    with pytest.raises(InputError):
        simulate_log(**args)


def test_coincident_grasps():
    with pytest.raises(InputError, match="coincide"):
        simulate_log([0, 0, 0], 1.0, P1, P1, 3)


# ---------------------------------------------------------------------------- CLI
def test_group_numbers_takes_negative_numbers_as_values():
    from dmgplan_cli.multivalue import group_numbers

    opts = {"--com": 3, "--slide": 4}
    assert group_numbers(["--com", "0.04", "-0.03", "-q"], opts) == ["--com", "0.04 -0.03", "-q"]
    assert group_numbers(["--com", "1", "-2", "-3e-3", "4"], opts) == ["--com", "1 -2 -3e-3", "4"]
    assert group_numbers(["--slide", "1", "0", "0", "0", "--slide", "2", "1", "1", "1"], opts) == [
        "--slide", "1 0 0 0", "--slide", "2 1 1 1"]
    assert group_numbers(["--", "--com", "1", "2"], opts) == ["--", "--com", "1", "2"]


def test_cli_simulate_writes_a_reproducible_log(tmp_path):
    args = ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "200", "--noise-force", "0.05",
            "--noise-torque", "0.005", "--seed", "1", "-q"]
    r1 = CliRunner().invoke(app, args + ["--out", str(tmp_path / "a.csv")])
    r2 = CliRunner().invoke(app, args + ["--out", str(tmp_path / "b.csv")])
    assert r1.exit_code == 0 and r2.exit_code == 0, r1.output
    a, b = (tmp_path / "a.csv").read_bytes(), (tmp_path / "b.csv").read_bytes()
    assert a == b
    log = read_log(tmp_path / "a.csv")
    assert len(log) == 200
    clean = simulate_log([0.04, -0.03, 0.0025], 0.486, P1, P2, 200)
    assert 0.03 < np.std(log.f1 - clean.f1) < 0.07


def test_cli_simulate_stdout_xyz_and_options():
    res = CliRunner().invoke(app, ["simulate", "--com", "0.04", "-0.03", "-0.01", "--mass", "0.3", "-n", "9",
                                   "--p1", "-0.12", "0.01", "0.0025", "--slide", "2", "0.15", "-0.05", "0.0025",
                                   "--bias2", "0", "0", "0.2", "0", "0", "0", "--rate", "50", "-q"])
    assert res.exit_code == 0, res.output
    log = parse_log(res.stdout)
    np.testing.assert_allclose(log.p1[0], [-0.12, 0.01, 0.0025])
    np.testing.assert_allclose(log.p2[-1], [0.15, -0.05, 0.0025])
    np.testing.assert_allclose(log.t[1], 0.02)
    np.testing.assert_allclose(log.f_com[:, 2], -0.486 * G + 0.2, atol=1e-12)
    assert "com [0.04, -0.03, -0.01]" in res.stdout.splitlines()[0]


@pytest.mark.parametrize("args, phrase", [
    (["--com", "0.04"], "--com expects X Y [Z]"),
    (["--com", "0.04", "0.01", "--mass", "-1"], "--mass must be a finite number >= 0 kg"),
    (["--com", "0.04", "0.01", "--slide", "3", "0", "0", "0"], "gripper must be 1 or 2"),
    (["--com", "0.04", "0.01", "--samples", "0"], "samples"),
    (["--com", "nan", "0.01"], "--com expects"),
])
def test_cli_simulate_bad_input_exit_2(args, phrase):
    res = CliRunner().invoke(app, ["simulate", "-q"] + args)
    assert res.exit_code == 2, res.output
    assert phrase in res.stderr


def test_cli_simulate_then_estimate_as_subprocesses(tmp_path):
    cmd = [DMGPLAN]
    log = tmp_path / "log.csv"
    sim = subprocess.run(cmd + ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "200",
                                "--seed", "1", "--out", str(log), "-q"], capture_output=True, text=True, timeout=60)
    assert sim.returncode == 0, sim.stderr
    est = subprocess.run(cmd + ["estimate", str(log), "--summary", "-q"], capture_output=True, text=True, timeout=60)
    assert est.returncode == 0, est.stderr
    import json

    out = json.loads(est.stdout)
    np.testing.assert_allclose(out["p_com"][:2], [0.04, -0.03], atol=1e-9)
    assert out["unobservable_direction"] == [0.0, 0.0, 1.0]
