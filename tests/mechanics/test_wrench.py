"""The wrench model of two rigid grasps (dmgplan.mechanics.wrench, WB eq. 1-9) on cases worked by hand.

Grasps 0.2 m apart on the x axis, ``p1 = (-0.1, 0, 0)``, ``p2 = (0.1, 0, 0)``; 1 kg, so that
``W = |f_com| = 9.80665 N``. By hand (WB eq. 1-7): ``r1' = (p_com - p1) . p_r / |p_r|^2``,
``f1 = (1 - r1') f_com``, ``f2 = r1' f_com``, ``r_a`` the COM's offset from the grasp line,
``tau = r_a x f_com``, ``f_e = f2 - f1``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dmgplan.errors import InputError
from dmgplan.mechanics.wrench import (
    com_offset,
    grasp_wrenches,
    gravity_force,
    pair_distances2,
    pair_geometry,
    refined_peak,
    stick_projections,
    unit_direction,
    wrench_norms,
)

G = 9.80665
P1 = np.array([-0.1, 0.0, 0.0])
P2 = np.array([0.1, 0.0, 0.0])
DOWN = np.array([0.0, 0.0, -G])  # 1 kg under gravity along -z


def test_gravity_force_is_mass_times_g_and_broadcasts():
    assert gravity_force(2.0).tolist() == [0.0, 0.0, -2 * G]
    f = gravity_force([0.5, 1.0], gravity=(0.0, -1.0, -2.0))
    assert f.shape == (2, 3) and f.tolist() == [[0.0, -0.5, -1.0], [0.0, -1.0, -2.0]]


def test_com_midway_splits_the_load_evenly():
    w = grasp_wrenches(P1, P2, [0.0, 0.0, 0.0], DOWN)
    assert (float(w.r1p), float(w.r2p)) == (0.5, 0.5)
    np.testing.assert_allclose(w.f1, [0, 0, -G / 2], atol=1e-15)
    np.testing.assert_allclose(w.f2, [0, 0, -G / 2], atol=1e-15)
    np.testing.assert_allclose(w.tau, 0.0, atol=1e-15)
    assert float(w.force_error) == 0.0 and float(w.torque_error) == 0.0


def test_com_nearer_grasp_2_puts_three_quarters_on_it():
    """COM at x = 0.05: r1' = 0.15 * 0.2 / 0.04 = 0.75, r2' = 0.25; gripper 2 carries 3/4 of the weight."""
    w = grasp_wrenches(P1, P2, [0.05, 0.0, 0.0], DOWN)
    assert float(w.r1p) == pytest.approx(0.75, abs=1e-15) and float(w.r2p) == pytest.approx(0.25, abs=1e-15)
    assert float(w.force1) == pytest.approx(0.25 * G, rel=1e-14)
    assert float(w.force2) == pytest.approx(0.75 * G, rel=1e-14)
    np.testing.assert_allclose(w.f1 + w.f2, DOWN, rtol=1e-14)  # the arms carry the whole weight
    assert float(w.force_error) == pytest.approx(0.5 * G, rel=1e-14)  # |f2 - f1|
    assert float(w.torque) == pytest.approx(0.0, abs=1e-15)  # on the grasp line


def test_com_beside_the_grasp_line_twists_both_grippers():
    """COM 30 mm beside the line: r_a = (0, 0.03, 0), tau = r_a x (0, 0, -W) = (-0.03 W, 0, 0)."""
    w = grasp_wrenches(P1, P2, [0.0, 0.03, 0.0], DOWN)
    np.testing.assert_allclose(w.r_a, [0.0, 0.03, 0.0], atol=1e-16)
    np.testing.assert_allclose(w.tau, [-0.03 * G, 0.0, 0.0], rtol=1e-14)
    assert float(w.torque) == pytest.approx(0.03 * G, rel=1e-14)
    assert float(w.torque_error) == float(w.torque)  # tau_e = (tau1 + tau2) / 2 = tau (WB eq. 7)
    np.testing.assert_allclose(com_offset(P1, P2, [0.0, 0.03, 0.0]), w.r_a, atol=0)


def test_com_above_the_line_twists_only_under_tilted_gravity():
    """COM 20 mm above the line: r_a = (0, 0, 0.02) is parallel to vertical gravity (no torque); with the
    tray tilted 15 deg about x, f = W (0, -sin 15, -cos 15) and tau = r_a x f = (0.02 W sin 15, 0, 0)."""
    com = [0.0, 0.0, 0.02]
    assert float(grasp_wrenches(P1, P2, com, DOWN).torque) == pytest.approx(0.0, abs=1e-15)
    s, c = math.sin(math.radians(15)), math.cos(math.radians(15))
    tilted = G * np.array([0.0, -s, -c])
    w = grasp_wrenches(P1, P2, com, tilted)
    np.testing.assert_allclose(w.tau, [0.02 * G * s, 0.0, 0.0], rtol=1e-14, atol=1e-16)


def test_stick_projections_sum_to_one_and_are_nan_for_one_point():
    r1p, r2p = stick_projections(P1, P2, [0.03, 0.07, -0.01])
    assert float(r1p + r2p) == pytest.approx(1.0, abs=1e-15)
    assert float(r1p) == pytest.approx(0.13 * 0.2 / 0.04, rel=1e-14)  # the COM's x only counts
    r1p, r2p = stick_projections(P1, P1, [0.0, 0.0, 0.0])
    assert math.isnan(float(r1p)) and math.isnan(float(r2p))


def test_vectorised_over_many_pairs_equals_one_at_a_time():
    rng = np.random.default_rng(7)
    a, b, com = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.normal(size=(5, 3)) * 0.1
    many = grasp_wrenches(a, b, com, DOWN)
    for i in range(5):
        one = grasp_wrenches(a[i], b[i], com[i], DOWN)
        np.testing.assert_allclose(many.tau[i], one.tau, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(many.f1[i], one.f1, rtol=1e-13, atol=1e-15)


def test_wrench_norms_match_the_hand_values():
    f1, f2, tau = wrench_norms(np.array([P1]), np.array([P2]), np.array([0.05, 0.03, 0.0]), DOWN)
    assert float(f1[0]) == pytest.approx(0.25 * G, rel=1e-14)
    assert float(f2[0]) == pytest.approx(0.75 * G, rel=1e-14)
    assert float(tau[0]) == pytest.approx(0.03 * G, rel=1e-12)


def test_pair_geometry_of_every_pair():
    """Two grasps for gripper 1 against one for gripper 2: |p_r|^2, r1' and |r_a|^2 by hand."""
    A = np.array([P1, [-0.1, 0.04, 0.0]])
    B = np.array([P2])
    com = np.array([0.0, 0.03, 0.0])
    g = pair_geometry(A, B, com, f_dir=[0.0, 0.0, -1.0])
    np.testing.assert_allclose(g.pr2, [[0.04], [0.04 + 0.0016]], rtol=1e-14)
    np.testing.assert_allclose(pair_distances2(A, B), g.pr2, rtol=0)
    assert float(g.r1p[0, 0]) == pytest.approx(0.5, abs=1e-15)
    assert float(g.ra2[0, 0]) == pytest.approx(0.03 ** 2, rel=1e-12)
    # second pair: the line from (-0.1, 0.04) to (0.1, 0) passes y = 0.02 at x = 0, the COM is off
    # it by 0.01 in y, i.e. 0.01 * cos(atan(0.2)) = 0.01 / sqrt(1.04) perpendicular to it
    assert float(g.ra2[1, 0]) == pytest.approx(0.01 ** 2 / 1.04, rel=1e-10)
    # r_a lies in the tray plane: all of it is perpendicular to vertical gravity
    np.testing.assert_allclose(g.ra2_perp, g.ra2, rtol=1e-12)
    assert pair_geometry(A, B, com).ra2_perp is None


def test_unit_direction_rejects_a_zero_or_infinite_direction():
    np.testing.assert_allclose(unit_direction([0.0, 3.0, -4.0]), [0.0, 0.6, -0.8], rtol=1e-15)
    for bad in ([0.0, 0.0, 0.0], [math.inf, 0.0, 0.0]):
        with pytest.raises(InputError, match="non-zero finite"):
            unit_direction(bad)


def test_refined_peak_recovers_a_parabola_between_samples():
    """Samples of 5 - (x - 1.4)^2 at x = 0..3: the largest sample is 4.84 at x = 1; the parabola
    through it and its neighbours is the function itself, whose top is 5."""
    x = np.arange(4.0)
    q = np.array([5.0 - (x - 1.4) ** 2, [1.0, 2.0, 3.0, 4.0]])
    out = refined_peak(q)
    assert out[0] == pytest.approx(5.0, rel=1e-14)
    assert out[1] == 4.0  # the peak is the last sample: nothing to refine
