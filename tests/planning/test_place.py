"""Where to place an object (dmgplan.planning.place), against a brute force written here.

The oracle evaluates every grid centre itself: the footprint against the paper tray's top
rectangle, the box against each gripper box and each object by the separating-axis test, the
combined COM and the wrenches from WB eq. 2, 3, 5, 9, the limits, then the least torque error with
ties to the most margin.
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

from dmgplan.dmg.objects import object_obstacle
from dmgplan.errors import InfeasibleError
from dmgplan.geometry.frames import gripper_rotation
from dmgplan.io.validate import validate_document
from dmgplan.model.objects import box_object
from dmgplan.model.tray import Tray
from dmgplan.planning.place import PlaceProblem, on_face, place, top_face

SIZE = (0.06, 0.05, 0.08)


def separation(a_c, a_R, a_h, b_c, b_R, b_h) -> float:
    """Largest separating distance of two oriented boxes over the 15 SAT axes (< 0: they overlap)."""
    axes = [a_R[:, i] for i in range(3)] + [b_R[:, i] for i in range(3)]
    axes += [np.cross(a_R[:, i], b_R[:, j]) for i in range(3) for j in range(3)]
    best = -math.inf
    d = b_c - a_c
    for L in axes:
        n = np.linalg.norm(L)
        if n < 1e-9:
            continue
        L = L / n
        ra = sum(a_h[i] * abs(L @ a_R[:, i]) for i in range(3))
        rb = sum(b_h[i] * abs(L @ b_R[:, i]) for i in range(3))
        best = max(best, abs(L @ d) - ra - rb)
    return best


def brute_force(tray, dmg, nodes, angles, size, mass, objects, step):
    lo, hi = tray.mesh.bounds
    top = hi[2]
    grip = []
    for n, a in zip(nodes, angles):
        R = gripper_rotation(dmg.normals[n], a)
        for _, c, s in tray.config.gripper.boxes_at(dmg.widths[n]):
            grip.append((R @ np.asarray(c) + dmg.positions[n], R, np.asarray(s) / 2))
    lim = tray.config.limits
    m0 = tray.config.mass + sum(o.mass for o in objects)
    c0 = tray.config.mass * tray.com + sum(o.mass * o.com for o in objects)
    M = m0 + mass
    f = M * np.asarray(tray.config.gravity)
    p1, p2 = dmg.grasp_points[nodes[0]], dmg.grasp_points[nodes[1]]
    half = np.asarray(size) / 2
    out, near_touch = [], 0
    xs = np.arange(math.ceil(lo[0] / step - 1e-9), math.floor(hi[0] / step + 1e-9) + 1) * step
    ys = np.arange(math.ceil(lo[1] / step - 1e-9), math.floor(hi[1] / step + 1e-9) + 1) * step
    for y in ys:
        for x in xs:
            if x - half[0] < lo[0] - 1e-12 or x + half[0] > hi[0] + 1e-12 or y - half[1] < lo[1] - 1e-12 \
                    or y + half[1] > hi[1] + 1e-12:
                continue
            c = np.array([x, y, top + half[2]])
            seps = [separation(c, np.eye(3), half, gc, gR, gh) for gc, gR, gh in grip]
            seps += [separation(c, np.eye(3), half, np.asarray(object_obstacle(o).spec["center"]), np.eye(3),
                                np.asarray(object_obstacle(o).spec["size"]) / 2) for o in objects]
            if any(abs(s) < 1e-7 for s in seps):
                near_touch += 1
                continue
            if min(seps) < 0:
                continue
            pc = (c0 + mass * c) / M
            pr = p2 - p1
            r1 = (pc - p1) @ pr / (pr @ pr)
            ra = pc - (r1 * p2 + (1 - r1) * p1)
            tau = float(np.linalg.norm(np.cross(ra, f)))
            W = np.linalg.norm(f)
            f1, f2 = abs(1 - r1) * W, abs(r1) * W
            if max(f1, f2) > lim.force or tau > lim.torque:
                continue
            margin = min(1 - f1 / lim.force, 1 - f2 / lim.force, 1 - tau / lim.torque)
            out.append((tau, -margin, (round(x, 9), round(y, 9))))
    return out, near_touch


@pytest.fixture(scope="module")
def dmg(dmg10):
    return dmg10


@pytest.mark.parametrize("objects", [[], [box_object((0.08, 0.04, 0.03), (0.05, 0.04, 0.05), 0.15, "cup")]])
def test_best_is_the_brute_force_best(tray, dmg, objects):
    p = PlaceProblem.create(tray, dmg, SIZE, 0.3, objects, step=0.01)
    doc = place(p)
    validate_document(doc)
    ref, near = brute_force(tray, dmg, p.start, p.angles, SIZE, 0.3, objects, 0.01)
    got = {(round(r["center"][0], 9), round(r["center"][1], 9)) for r in doc["placements"]}
    want = {k for _, _, k in ref}
    assert want <= got and len(got - want) <= near  # only cells the oracle cannot call (touching) may differ
    ref.sort()
    tau0 = ref[0][0]
    tied = sorted((m, k) for t, m, k in ref if t <= tau0 + 1e-9)
    b = doc["best"]
    assert b["torque_error_Nm"] == pytest.approx(tau0, abs=1e-9)
    assert (round(b["center"][0], 9), round(b["center"][1], 9)) == tied[0][1]
    assert b["margin"] == pytest.approx(-tied[0][0], abs=1e-12)
    if objects:
        assert doc["counts"]["hits an object"] > 0
    assert doc["counts"]["hits a gripper"] > 0


def test_zero_torque_line_carries_no_torque(tray, dmg):
    p = PlaceProblem.create(tray, dmg, SIZE, 0.3, [], step=0.01)
    doc = place(p)
    line = doc["zero_torque_line"]
    assert line is not None
    f = (tray.config.mass + 0.3) * np.asarray(tray.config.gravity)
    p1, p2 = dmg.grasp_points[p.start[0]], dmg.grasp_points[p.start[1]]
    for t in (0.0, 0.3, 0.7, 1.0):
        xy = (1 - t) * np.asarray(line["segment"][0]) + t * np.asarray(line["segment"][1])
        pc = (tray.config.mass * tray.com + 0.3 * np.array([xy[0], xy[1], doc["grid"]["z"]])) / (tray.config.mass + 0.3)
        pr = p2 - p1
        r1 = (pc - p1) @ pr / (pr @ pr)
        ra = pc - (r1 * p2 + (1 - r1) * p1)
        assert np.linalg.norm(np.cross(ra, f)) < 1e-9


def test_infeasible_names_the_binding_constraint(tray, dmg):
    with pytest.raises(InfeasibleError, match="payload limit"):
        place(PlaceProblem.create(tray, dmg, SIZE, 5.0, [], step=0.01))
    with pytest.raises(InfeasibleError, match="fits on the top face nowhere"):
        place(PlaceProblem.create(tray, dmg, (0.5, 0.05, 0.05), 0.1, [], step=0.01))


def test_footprint_on_an_l_shaped_face():
    t = Tray.load("l_plate")
    tris, _ = top_face(t)
    rng = np.random.default_rng(0)
    lo, hi = tris.reshape(-1, 2).min(axis=0), tris.reshape(-1, 2).max(axis=0)

    def cross2(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    def all_inside(pts):  # every point in some triangle, by barycentric signs
        a, b, c = (tris[None, :, k, :] for k in range(3))
        q = pts[:, None, :]
        d = np.stack([cross2(b - a, q - a), cross2(c - b, q - b), cross2(a - c, q - c)], -1)
        hit = (d.min(-1) >= -1e-15) | (d.max(-1) <= 1e-15)
        return bool(hit.any(axis=1).all())

    checked = {True: 0, False: 0}
    for _ in range(150):
        c = rng.uniform(lo, hi)
        h = rng.uniform(0.005, 0.04, 2)
        g = np.stack(np.meshgrid(np.linspace(c[0] - h[0], c[0] + h[0], 15), np.linspace(c[1] - h[1], c[1] + h[1], 15)), -1)
        want = all_inside(g.reshape(-1, 2))
        got = on_face(tris, c - h, c + h)
        if got:
            assert want
        checked[got] += 1
        if not got and want:  # sampling missed a sliver: must be near the boundary
            pytest.fail(f"on_face says off the face, every sample inside: {c}, {h}")
    assert checked[True] > 10 and checked[False] > 10


# ---------------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def dmg_file(tmp_path_factory, dmg) -> Path:
    p = tmp_path_factory.mktemp("place") / "d10.json"
    dmg.save(p)
    return p


def test_cli_place_and_show(dmg_file, tmp_path):
    out = tmp_path / "place.json"
    r = CliRunner().invoke(app, ["place", "--size", "0.06", "0.05", "0.08", "--mass", "0.3", "--dmg", str(dmg_file),
                                 "--object-box", "0.08", "0.04", "0.03", "0.05", "0.04", "0.05", "--object-mass", "0.15",
                                 "--step", "10", "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    validate_document(doc)
    assert doc["best"] in doc["placements"] and "placements feasible" in r.stderr
    pytest.importorskip("matplotlib")
    png = tmp_path / "place.png"
    r = CliRunner().invoke(app, ["show", str(out), "--out", str(png)])
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_place_exit_codes(dmg_file):
    r = CliRunner().invoke(app, ["place", "--size", "0.06", "0.05", "0.08", "--mass", "9", "--dmg", str(dmg_file), "--grid-step", "10"])
    assert r.exit_code == 1 and "payload limit" in r.stderr and "Traceback" not in r.output
    r = CliRunner().invoke(app, ["place", "--size", "0.06", "-0.05", "0.08", "--mass", "1", "--dmg", str(dmg_file)])
    assert r.exit_code == 2 and "size" in r.stderr


def test_cli_place_as_a_subprocess(dmg_file, tmp_path):
    exe = DMGPLAN
    out = tmp_path / "p.json"
    r = subprocess.run([str(exe), "place", "--size", "0.06", "0.05", "0.08", "--mass", "0.3", "--dmg", str(dmg_file),
                        "--step", "10", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["schema"] == "dmgplan.place/1"


def test_vectorised_footprint_test_matches_the_exact_one(tray):
    from dmgplan.planning.place import on_face_all

    tris, _ = top_face(tray)
    rng = np.random.default_rng(3)
    c = rng.uniform([-0.2, -0.15], [0.2, 0.15], (300, 2))
    h = rng.uniform(0.005, 0.1, (300, 2))
    fast = on_face_all(tris, c - h, c + h)
    exact = np.array([on_face(tris, a, b) for a, b in zip(c - h, c + h)])
    assert fast.sum() > 30 and (~fast).sum() > 30
    assert np.array_equal(fast, exact)
