"""Timed poses and wrenches along a plan (dmgplan.planning.trajectory, docs/theory.md#along-the-plan).

Trapezoids against values derived by hand; segments from node paths; trajectories of real plans on
the paper tray (10 mm / 10 deg DMG): contacts stay on the plate's top face, orientations inside the
arcs, arms move one at a time, speeds within limits; the wrench profile against dmgplan.mechanics.wrench
evaluated pose by pose and against the equations written out here; limit violations exactly where
a force or the torque exceeds its limit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dmgplan.dmg.search import PathSearch
from dmgplan.errors import InputError, LimitExceededError
from dmgplan.geometry.arcs import arc_contains, wrap
from dmgplan.mechanics.wrench import grasp_wrenches, gravity_force
from dmgplan.model.tray import Tray
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner
from dmgplan.planning.trajectory import (
    MotionLimits,
    path_segments,
    time_plan,
    trapezoid_duration,
    trapezoid_progress,
    wrench_profile,
)

TOP_Z = 0.005  # the plate's top face (m)
ARC_TOL = 1e-6  # rad


@pytest.fixture(scope="module")
def planner(tray, dmg10) -> Planner:
    return Planner(tray, dmg10)


def node_at(dmg, x, y) -> int:
    idx = np.flatnonzero(np.linalg.norm(dmg.positions[:, :2] - [x, y], axis=1) < 1e-6)
    assert len(idx) == 1
    return int(idx[0])


# ---------------------------------------------------------------------------- trapezoids
V, A = 0.02, 0.05  # the default limits: d_acc = V^2 / A = 8 mm


@pytest.mark.parametrize("d, T", [
    (0.1, 0.1 / 0.02 + 0.02 / 0.05),   # trapezoid: d / v + v / a = 5.4 s
    (0.05, 2.5 + 0.4),
    (0.008, 0.8),                      # boundary: 2 sqrt(d / a) = d / v + v / a = 0.8 s
    (0.002, 2 * math.sqrt(0.002 / 0.05)),  # triangular: 0.4 s
    (0.0005, 0.2),
    (0.0, 0.0),
])
def test_trapezoid_duration_by_hand(d, T):
    assert trapezoid_duration(d, V, A) == pytest.approx(T, rel=1e-12, abs=1e-15)
    assert trapezoid_duration(-d, V, A) == pytest.approx(T, rel=1e-12, abs=1e-15)


def test_trapezoid_progress_by_hand():
    # 0.1 m: accelerate 0.4 s (4 mm), cruise 4.6 s at 0.02 m/s, decelerate 0.4 s
    t = np.array([0.0, 0.2, 0.4, 1.4, 2.7, 5.0, 5.2, 5.4, 6.0])
    s = trapezoid_progress(t, 0.1, V, A)
    ref = [0.0, 0.5 * A * 0.2**2, 0.004, 0.004 + 0.02, 0.05, 0.096, 0.1 - 0.5 * A * 0.2**2, 0.1, 0.1]
    assert s == pytest.approx(ref, abs=1e-15)
    # triangular 2 mm: peak speed sqrt(d a) = 0.01 m/s at T/2 = 0.2 s, half the distance there
    s = trapezoid_progress([0.1, 0.2, 0.3, 0.4], 0.002, V, A)
    assert s == pytest.approx([0.5 * A * 0.01, 0.001, 0.002 - 0.5 * A * 0.01, 0.002], abs=1e-15)
    assert np.all(trapezoid_progress([0.0, 1.0], 0.0, V, A) == 0.0)


@pytest.mark.parametrize("d", [0.0003, 0.002, 0.0079, 0.008, 0.0081, 0.03, 0.25])
def test_trapezoid_profile_numerically(d):
    T = trapezoid_duration(d, V, A)
    t = np.linspace(0.0, T, 20001)
    s = trapezoid_progress(t, d, V, A)
    dt = t[1] - t[0]
    assert s[0] == 0.0 and s[-1] == pytest.approx(d, rel=1e-12)
    # symmetric: s(t) + s(T - t) = d
    assert s + s[::-1] == pytest.approx(np.full_like(s, d), abs=1e-12)
    # continuous and monotone
    ds = np.diff(s)
    assert ds.min() >= -1e-15
    v = ds / dt
    assert v.max() <= V * (1 + 1e-9)
    assert np.abs(np.diff(v) / dt).max() <= A * (1 + 1e-3)
    # starts and ends at rest; reaches the max speed only when long enough
    assert v[0] < 2 * A * dt and v[-1] < 2 * A * dt
    assert (v.max() > V * 0.999) == (d >= V * V / A)
    # as fast as the limits allow: the duration cannot be shortened (bang-bang bound)
    assert T == pytest.approx(max(2 * math.sqrt(d / A), d / V + V / A) if d >= V * V / A else 2 * math.sqrt(d / A))


def test_trapezoid_duration_is_continuous_in_the_distance():
    d = np.linspace(0.001, 0.03, 2901)  # 10 um steps across the 8 mm boundary
    T = np.array([trapezoid_duration(x, V, A) for x in d])
    assert np.all(np.diff(T) > 0)
    # slope dT/dd: 1 / sqrt(d a) below 8 mm, 1 / v above; equal (50 s/m) at the boundary
    slope = np.diff(T) / np.diff(d)
    assert slope.max() <= 1 / math.sqrt(0.001 * A) * (1 + 1e-6)
    assert slope.min() == pytest.approx(1 / V, rel=1e-6)
    eps = 1e-9
    assert trapezoid_duration(0.008 - eps, V, A) == pytest.approx(trapezoid_duration(0.008 + eps, V, A), abs=1e-6)


def test_motion_limits_are_validated():
    for bad in ({"vmax": 0.0}, {"amax": -1.0}, {"wmax": math.nan}, {"alpha_max": math.inf}):
        with pytest.raises(InputError):
            MotionLimits(**bad)


# ---------------------------------------------------------------------------- segments
def test_collinear_edges_merge_into_one_slide(dmg10):
    d = dmg10
    nodes = [node_at(d, x, -0.095) for x in np.arange(-0.061, 0.0691, 0.01)]  # 13 edges along the rim
    ang = d.edge_angles[d.path_edges(nodes)]
    assert np.allclose(ang, ang[0]), "these edges share one slide angle"
    segs = path_segments(d, 1, nodes, ang[0], ang[0], d.edge_angles)
    assert len(segs) == 1 and segs[0].kind == "slide"
    assert np.allclose(segs[0].p0, d.positions[nodes[0]]) and np.allclose(segs[0].p1, d.positions[nodes[-1]])
    assert segs[0].theta0 == pytest.approx(ang[0])
    # reversed: one slide too
    segs = path_segments(d, 2, nodes[::-1], ang[0], ang[0], d.edge_angles)
    assert [s.kind for s in segs] == ["slide"] and np.allclose(segs[0].p1, d.positions[nodes[0]])
    # start and goal angles elsewhere on the arcs: a rotation before and after the slide
    a0 = float(wrap(ang[0] - math.radians(20)))
    a1 = float(wrap(ang[0] + math.radians(30)))
    assert arc_contains(d.arc_start[nodes[0]], d.arc_end[nodes[0]], a0)
    assert arc_contains(d.arc_start[nodes[-1]], d.arc_end[nodes[-1]], a1)
    segs = path_segments(d, 1, nodes, a0, a1, d.edge_angles)
    assert [s.kind for s in segs] == ["rotate", "slide", "rotate"]
    assert segs[0].dtheta == pytest.approx(math.radians(20)) and segs[2].dtheta == pytest.approx(math.radians(30))


def test_a_turn_splits_the_slides(dmg10):
    d = dmg10
    # along the bottom rim to the corner, then up the right short edge
    nodes, _ = PathSearch(d).shortest_path(node_at(d, 0.049, -0.095), node_at(d, 0.159, -0.005))
    turn = np.diff(d.positions[nodes], axis=0)
    assert (np.abs(turn[:, 0]) > 1e-9).any() and (np.abs(turn[:, 1]) > 1e-9).any()
    segs = path_segments(d, 1, nodes, d.edge_angles[d.edge_index(nodes[0], nodes[1])],
                         d.edge_angles[d.edge_index(nodes[-2], nodes[-1])], d.edge_angles)
    slides = [s for s in segs if s.kind == "slide"]
    assert 2 <= len(slides) < len(nodes) - 1
    # the slides chain from the first node to the last
    assert np.allclose(slides[0].p0, d.positions[nodes[0]]) and np.allclose(slides[-1].p1, d.positions[nodes[-1]])
    for a, b in zip(slides[:-1], slides[1:]):
        assert np.allclose(a.p1, b.p0)


def test_null_path_has_only_the_rotation(dmg10):
    d = dmg10
    n = node_at(d, -0.131, 0.005)
    mid = float(wrap(d.arc_start[n] + 0.5 * wrap(d.arc_end[n] - d.arc_start[n])))
    assert path_segments(d, 1, [n], mid, mid, d.edge_angles) == []
    segs = path_segments(d, 1, [n], d.arc_start[n], d.arc_end[n], d.edge_angles)
    assert [s.kind for s in segs] == ["rotate"]
    assert segs[0].dtheta == pytest.approx(float(wrap(d.arc_end[n] - d.arc_start[n])))  # inside the arc, ccw


# ---------------------------------------------------------------------------- trajectories of plans
def rebuild(planner: Planner, plan: dict, motion: MotionLimits | None = None, spacing: float = 0.002):
    """The plan's trajectory, rebuilt from its paths with the library's segment/timing functions,
    plus each gripper's path."""
    d = planner.dmg
    starts = {int(g): v for g, v in plan["start"].items()}
    targets = {int(g): v for g, v in plan["targets"].items()}
    segs = [(p["gripper"], path_segments(d, p["gripper"], p["nodes"], starts[p["gripper"]]["angle"],
                                         targets[p["gripper"]]["angle"], planner.obstacles.samples.angles))
            for p in plan["paths"]]
    pose = {g: (d.positions[s["node"]], d.normals[s["node"]], d.widths[s["node"]], s["angle"]) for g, s in starts.items()}
    traj = time_plan(d, segs, pose, motion or planner.options.motion, spacing)
    return traj, segs


@pytest.fixture(scope="module")
def plans(planner):
    rng = np.random.default_rng(2024)
    out = []
    for _ in range(12):
        com = (rng.uniform(-0.12, 0.15), rng.uniform(-0.09, 0.09))
        plan = planner.plan(com, float(rng.uniform(0.05, 0.45)))
        traj, segs = rebuild(planner, plan)
        out.append((plan, traj, segs))
    return out


def test_plan_samples_are_the_rebuilt_trajectory(plans):
    for plan, traj, _ in plans:
        s = plan["trajectory"]["samples"]
        assert len(s) == len(traj.t) >= 1
        assert [x["t"] for x in s] == pytest.approx(traj.t.tolist(), abs=1e-12)
        assert [x["gripper"] for x in s] == traj.gripper.tolist()
        for i, x in enumerate(s):
            g = x["gripper"] - 1
            assert x["position"] == pytest.approx(traj.positions[i, g].tolist(), abs=1e-12)
            assert x["angle"] == pytest.approx(float(traj.angles[i, g]), abs=1e-12)
        assert plan["trajectory"]["duration_s"] == pytest.approx(traj.duration)
        assert plan["wrench_profile"]["t"] == pytest.approx(traj.t.tolist(), abs=1e-12)


def test_arms_move_one_at_a_time(plans):
    for plan, traj, _ in plans:
        order = plan["order"]
        for i in range(1, len(traj.t)):
            dp = np.abs(traj.positions[i] - traj.positions[i - 1]).max(axis=1)
            da = np.abs(wrap(traj.angles[i] - traj.angles[i - 1] + math.pi) - math.pi)
            changed = [g for g in (0, 1) if dp[g] > 1e-12 or da[g] > 1e-12]
            assert len(changed) <= 1, f"both arms move at sample {i}"
            if changed:
                assert changed[0] + 1 == traj.gripper[i]
        # the first mover finishes before the second starts
        g = traj.gripper[1:]
        if len(set(g.tolist())) == 2:
            first_block = np.flatnonzero(g == order[1])
            assert np.all(g[first_block[0]:] == order[1]), "the arms alternate more than once"
        # each arm ends at its target pose
        for gi in (1, 2):
            tg = plan["targets"][str(gi)]
            assert traj.positions[-1, gi - 1] == pytest.approx(tg["position"], abs=1e-12)
            assert float(traj.angles[-1, gi - 1]) == pytest.approx(tg["angle"], abs=1e-9)


def test_contacts_stay_on_the_top_face_along_the_paths(plans, dmg10):
    d = dmg10
    for plan, traj, _ in plans:
        assert np.allclose(traj.positions[..., 2], TOP_Z, atol=1e-12)
        assert np.allclose(traj.normals, [0.0, 0.0, 1.0], atol=1e-12)
        assert np.allclose(traj.grasp_points[..., 2], TOP_Z / 2, atol=1e-12)  # mid-plane of the 5 mm plate
        lo, hi = d.meta["tray"]["bounds_m"]
        assert np.all(traj.positions[..., :2] >= np.array(lo[:2]) - 1e-12)
        assert np.all(traj.positions[..., :2] <= np.array(hi[:2]) + 1e-12)
        # every pose lies on its gripper's node polyline (the contact slides along DMG edges)
        for p in plan["paths"]:
            g = p["gripper"] - 1
            P = d.positions[p["nodes"]]
            for x in traj.positions[:, g]:
                assert _dist_to_polyline(x, P) < 1e-9


def _dist_to_polyline(x, P) -> float:
    if len(P) == 1:
        return float(np.linalg.norm(x - P[0]))
    a, b = P[:-1], P[1:]
    ab = b - a
    s = np.clip(np.sum((x - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-30), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - x, axis=1)))


def _edge_under(d, nodes, x) -> tuple[int, int]:
    """The edge of a node path on which contact point x lies (the first such)."""
    for a, b in zip(nodes[:-1], nodes[1:]):
        pa, pb = d.positions[a], d.positions[b]
        ab = pb - pa
        s = float(np.dot(x - pa, ab) / np.dot(ab, ab))
        if -1e-9 <= s <= 1 + 1e-9 and np.linalg.norm(pa + s * ab - x) < 1e-9:
            return a, b
    raise AssertionError(f"{x} is on no edge of the path")


def test_orientations_stay_inside_the_arcs(plans, dmg10):
    """Rotations happen at a node, inside its arc; slides at the edge's angle, inside both end
    nodes' arcs (so the whole motion keeps a feasible grasp)."""
    d = dmg10
    n_rot = n_slide = 0
    for plan, traj, segs in plans:
        paths = {p["gripper"]: p["nodes"] for p in plan["paths"]}
        all_segs = [s for _, ss in segs for s in ss]
        for i in range(1, len(traj.t)):
            g = int(traj.gripper[i])
            k = int(traj.segment[i])
            seg = all_segs[k]
            assert seg.gripper == g
            x, th = traj.positions[i, g - 1], float(traj.angles[i, g - 1])
            nodes = paths[g]
            if seg.kind == "rotate":
                n_rot += 1
                at = [n for n in nodes if np.allclose(d.positions[n], x, atol=1e-12)]
                assert at, "a rotation away from the path's nodes"
                assert any(arc_contains(d.arc_start[n], d.arc_end[n], th, ARC_TOL) for n in at), \
                    f"angle {math.degrees(th):.1f} deg outside the arc of node {at}"
            else:
                n_slide += 1
                assert th == pytest.approx(seg.theta0)
                a, b = _edge_under(d, nodes, x)
                assert th == pytest.approx(float(d.edge_angles[d.edge_index(a, b)]), abs=1e-12)
                for n in (a, b):
                    assert arc_contains(d.arc_start[n], d.arc_end[n], th, ARC_TOL)
        # the start and target angles lie in their nodes' arcs
        for key in ("start", "targets"):
            for gi in ("1", "2"):
                v = plan[key][gi]
                assert arc_contains(d.arc_start[v["node"]], d.arc_end[v["node"]], v["angle"], ARC_TOL)
    assert n_rot > 0 and n_slide > 0


def test_speeds_and_accelerations_respect_the_limits(plans, planner):
    lim = planner.options.motion
    for _, traj, segs in plans:
        all_segs = [s for _, ss in segs for s in ss]
        assert traj.duration == pytest.approx(sum(s.duration for s in all_segs))
        for k, s in enumerate(all_segs):
            dist = float(np.linalg.norm(s.p1 - s.p0)) if s.kind == "slide" else abs(s.dtheta)
            vm, am = (lim.vmax, lim.amax) if s.kind == "slide" else (lim.wmax, lim.alpha_max)
            assert s.duration == pytest.approx(trapezoid_duration(dist, vm, am))
            idx = np.flatnonzero(traj.segment == k)
            g = s.gripper - 1
            prev = np.r_[idx[0] - 1, idx[:-1]]
            dt = traj.t[idx] - traj.t[prev]
            if s.kind == "slide":
                step = np.linalg.norm(traj.positions[idx, g] - traj.positions[prev, g], axis=1)
            else:
                step = np.abs(wrap(traj.angles[idx, g] - traj.angles[prev, g] + math.pi) - math.pi)
            assert np.all(step / dt <= vm * (1 + 1e-9))


def test_time_plan_samples_every_few_mm(dmg10):
    d = dmg10
    nodes = [node_at(d, x, -0.095) for x in np.arange(-0.061, 0.0691, 0.01)]
    ang = float(d.edge_angles[d.edge_index(nodes[0], nodes[1])])
    segs = path_segments(d, 1, nodes, ang, ang, d.edge_angles)
    other = node_at(d, 0.159, 0.005)
    pose = {1: (d.positions[nodes[0]], d.normals[nodes[0]], d.widths[nodes[0]], ang),
            2: (d.positions[other], d.normals[other], d.widths[other], 0.0)}
    traj = time_plan(d, [(1, segs)], pose, MotionLimits(), spacing=0.002)
    assert len(traj.t) == 1 + math.ceil(0.13 / 0.002)  # start + 65 samples for 130 mm
    assert traj.duration == pytest.approx(0.13 / 0.02 + 0.02 / 0.05)  # 6.9 s
    assert np.all(traj.positions[:, 1] == d.positions[other])
    # progress follows the trapezoid (samples uniform in time)
    s = np.linalg.norm(traj.positions[:, 0] - d.positions[nodes[0]], axis=1)
    assert s == pytest.approx(trapezoid_progress(traj.t, 0.13, 0.02, 0.05), abs=1e-12)


# ---------------------------------------------------------------------------- wrenches
def _hand_wrench(p1, p2, pc, fc):
    """WB eq. 1-7 written out for one pair (plain floats)."""
    pr = [p2[k] - p1[k] for k in range(3)]
    nn = sum(v * v for v in pr)
    r1 = sum((pc[k] - p1[k]) * pr[k] for k in range(3)) / nn
    r2 = sum((p2[k] - pc[k]) * pr[k] for k in range(3)) / nn
    f1 = [(1 - r1) * f for f in fc]
    f2 = [(1 - r2) * f for f in fc]
    ra = [pc[k] - (r1 * p2[k] + r2 * p1[k]) for k in range(3)]
    tau = [ra[1] * fc[2] - ra[2] * fc[1], ra[2] * fc[0] - ra[0] * fc[2], ra[0] * fc[1] - ra[1] * fc[0]]
    norm = lambda v: math.sqrt(sum(x * x for x in v))  # noqa: E731
    return norm(f1), norm(f2), norm(tau), norm([b - a for a, b in zip(f1, f2)])


def test_wrench_profile_equals_the_wrench_model_pose_by_pose(plans, tray):
    for plan, traj, _ in plans:
        wp = plan["wrench_profile"]
        pc = np.array(plan["com"])
        fc = np.array(plan["f_com_N"])
        assert fc == pytest.approx(gravity_force(plan["mass"]["total_kg"], tray.config.gravity))
        for i in range(len(traj.t)):
            # grasp points from the poses: contact minus half the pinch along the normal
            p1 = traj.positions[i, 0] - traj.normals[i, 0] * traj.widths[i, 0] / 2
            p2 = traj.positions[i, 1] - traj.normals[i, 1] * traj.widths[i, 1] / 2
            w = grasp_wrenches(p1, p2, pc, fc)
            assert wp["force_N"][i] == pytest.approx([float(w.force1), float(w.force2)], rel=1e-9, abs=1e-12)
            assert wp["torque_Nm"][i] == pytest.approx(float(w.torque), rel=1e-9, abs=1e-12)
            assert wp["force_error_N"][i] == pytest.approx(float(w.force_error), rel=1e-9, abs=1e-12)
            assert wp["torque_error_Nm"][i] == pytest.approx(float(w.torque_error), rel=1e-9, abs=1e-12)
            h = _hand_wrench(p1.tolist(), p2.tolist(), pc.tolist(), fc.tolist())
            assert wp["force_N"][i] + [wp["torque_Nm"][i], wp["force_error_N"][i]] == pytest.approx(list(h), rel=1e-9, abs=1e-12)
        # the profile starts at the start grasps' wrenches and ends at the targets'
        b, a = plan["balance"]["before"], plan["balance"]["after"]
        assert wp["force_N"][0] == pytest.approx([b["force1_N"], b["force2_N"]], rel=1e-9)
        assert wp["force_N"][-1] == pytest.approx([a["force1_N"], a["force2_N"]], rel=1e-9)
        assert wp["torque_error_Nm"][-1] == pytest.approx(a["torque_error_Nm"], rel=1e-6, abs=1e-12)
        assert wp["peak"]["force_N"] == pytest.approx(np.max(wp["force_N"], axis=0).tolist())
        assert wp["peak"]["torque_Nm"] == pytest.approx(max(wp["torque_Nm"]))


def test_limit_violations_are_flagged_exactly(plans):
    plan, traj, _ = max(plans, key=lambda x: len(x[1].t))
    pc, fc = np.array(plan["com"]), np.array(plan["f_com_N"])
    full = wrench_profile(traj, pc, fc, 1e9, 1e9)
    assert full.violations == []
    fmax = full.force.max(axis=1)
    cases = [
        (1e9, float(np.median(full.torque))),   # torque only: the poses above the median torque
        (float(np.median(fmax)), 1e9),           # force only: the poses whose heavier arm is above the median
        (float(np.quantile(fmax, 0.8)), float(np.quantile(full.torque, 0.8))),
    ]
    for k, (fl, tl) in enumerate(cases):
        prof = wrench_profile(traj, pc, fc, fl, tl)
        f_over = full.force > fl
        t_over = full.torque > tl
        expect = np.flatnonzero(f_over.any(axis=1) | t_over)
        if k < 2:
            assert 0 < len(expect) < len(traj.t)
        assert [v["index"] for v in prof.violations] == expect.tolist()
        for v in prof.violations:
            i = v["index"]
            assert v["t"] == pytest.approx(traj.t[i]) and v["moving_gripper"] == traj.gripper[i]
            ex = ({"force"} if f_over[i].any() else set()) | ({"torque"} if t_over[i] else set())
            assert set(v["exceeds"]) == ex
            assert v["arms"] == [a + 1 for a in range(2) if f_over[i, a] or t_over[i]]
            assert v["force_N"] == pytest.approx(full.force[i].tolist()) and v["torque_Nm"] == pytest.approx(full.torque[i])
    # a value exactly at the limit is not a violation
    at = wrench_profile(traj, pc, fc, float(full.force.max()), float(full.torque.max()))
    assert at.violations == []


def _low_limit_tray(tmp_path: Path, torque: float, payload: float = 0.5) -> Path:
    from dmgplan.model.tray import Tray as _T

    src = Path(_T.load().config.source)
    text = src.read_text()
    mesh = (src.parent / "meshes" / "dmg_tray.stl").resolve()
    text = text.replace("mesh: meshes/dmg_tray.stl", f"mesh: {mesh}")
    text = text.replace("torque: 0.3 ", f"torque: {torque} ").replace("payload_kg: 0.5", f"payload_kg: {payload}")
    p = tmp_path / "low_limits.yaml"
    p.write_text(text)
    return p


def test_plan_flags_poses_over_low_limits_and_strict_refuses(tmp_path, dmg10):
    t = Tray.load(_low_limit_tray(tmp_path, 0.02, 0.3))
    assert t.config.limits.torque == 0.02 and t.config.limits.force == pytest.approx(0.3 * 9.80665)
    com, mass = (0.08, 0.06), 0.3
    plan = Planner(t, dmg10).plan(com, mass)
    wp = plan["wrench_profile"]
    assert wp["limits"] == {"force_N": pytest.approx(0.3 * 9.80665), "torque_Nm": 0.02}
    F, Tq = np.array(wp["force_N"]), np.array(wp["torque_Nm"])
    expect = np.flatnonzero((F > t.config.limits.force).any(axis=1) | (Tq > 0.02))
    assert len(expect) > 0
    assert [v["index"] for v in plan["limit_violations"]] == expect.tolist()
    with pytest.raises(LimitExceededError, match="exceeds arm limits"):
        Planner(t, dmg10, options=PlanOptions(strict=True)).plan(com, mass)
