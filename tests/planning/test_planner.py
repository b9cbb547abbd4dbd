"""The balance plan (dmgplan.planning.planner.Planner) and its JSON (dmgplan.plan/1, dmgplan/schemas/plan.schema.json).

The fields of docs/plan.md and validation against the shipped JSON Schema; errors
before and after balancing over random COMs on the paper tray (torque and force modes, WB IV);
byte-identical output for the same inputs (timing fields aside); objects from a YAML file as mass
and obstacle. Most tests use a 10 mm / 10 deg DMG built once for the module; one uses the default
5 mm / 5 deg DMG through the disk cache.
"""

from __future__ import annotations

import copy
import json
import math
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from dmgplan.balance.problem import BalanceProblem, combined_com
from dmgplan.balance.solvers import solve
from dmgplan.core.jsonio import dumps
from dmgplan.dmg.cache import load_or_build
from dmgplan.dmg.obstacles import Obstacle
from dmgplan.dmg.overlay import ObstacleSet
from dmgplan.errors import UnreachableError
from dmgplan.model.objects import box_object, load_object
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.ordering import find_in_hand_paths
from dmgplan.planning.paths import PathFinder
from dmgplan.planning.planner import Planner

PAPER_TOTAL_KG = 0.6  # tray + grippers + sensors (WB IV; docs/theory.md#paper-figures)
N_COMS = 40
SEED = 20240613


@pytest.fixture(scope="module")
def schema() -> dict:
    return json.loads(resources.files("dmgplan").joinpath("schemas/plan.schema.json").read_text())


@pytest.fixture(scope="module")
def error_schema() -> dict:
    return json.loads(resources.files("dmgplan").joinpath("schemas/plan-error.schema.json").read_text())


def validate(plan: dict, schema: dict) -> dict:
    """Validate the plan as written (through dmgplan.core.jsonio.dumps); returns the parsed JSON."""
    doc = json.loads(dumps(plan))
    jsonschema.Draft202012Validator(schema).validate(doc)
    return doc


def random_coms(tray, n: int, seed: int = SEED) -> np.ndarray:
    """COMs over the plate, 10 mm inside its outline, z from the mid-plane up to 5 cm above."""
    rng = np.random.default_rng(seed)
    (x0, y0, _), (x1, y1, _) = tray.mesh.bounds
    return np.stack([rng.uniform(x0 + 0.01, x1 - 0.01, n), rng.uniform(y0 + 0.01, y1 - 0.01, n),
                     tray.mid_plane_z + rng.uniform(0.0, 0.05, n)], axis=1)


def strip_timing(plan: dict) -> dict:
    """The plan without its run-to-run timing fields (compute_time_s, the solver's time_s)."""
    p = copy.deepcopy(dict(plan))
    p.pop("compute_time_s")
    p["solver"]["result"].pop("time_s")
    return p


# ---------------------------------------------------------------------------- JSON fields and schema
def test_schemas_are_valid_draft_2020_12(schema, error_schema):
    for s in (schema, error_schema):
        assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        jsonschema.Draft202012Validator.check_schema(s)
    assert schema["properties"]["schema"]["const"] == "dmgplan.plan/1"
    assert error_schema["properties"]["schema"]["const"] == "dmgplan.plan-error/1"


def test_plan_has_the_fields_of_the_issue(tray, dmg10, schema):
    plan = Planner(tray, dmg10).plan((0.05, 0.02), 0.25)
    doc = validate(plan, schema)
    assert doc["schema"] == "dmgplan.plan/1"
    # tray and DMG identity
    assert doc["tray"]["name"] == "paper_tray" and len(doc["tray"]["mesh_sha256"]) == 64
    assert doc["dmg"]["identity"] == dmg10.identity() and doc["dmg"]["nodes"] == dmg10.n_nodes
    assert doc["dmg"]["step_m"] == 0.01
    # com [x, y, z] (z defaults to the mid-plane), mass, weights
    assert doc["com"] == [0.05, 0.02, tray.mid_plane_z]
    assert doc["mass"] == {"tray_kg": 0.186, "objects_kg": 0.25, "total_kg": pytest.approx(0.436)}
    assert doc["f_com_N"] == pytest.approx([0.0, 0.0, -0.436 * 9.80665])
    assert {"alpha", "beta", "gamma", "d_min", "penalty"} <= set(doc["weights"])
    assert (doc["weights"]["alpha"], doc["weights"]["beta"], doc["weights"]["gamma"], doc["weights"]["d_min"]) == (0, 100, 1000, 0.15)
    assert set(doc["regions"]) == {"1", "2"}
    for key in ("start", "targets"):
        for g in ("1", "2"):
            assert {"node", "position", "angle"} <= set(doc[key][g])
            n = doc[key][g]["node"]
            assert doc[key][g]["position"] == pytest.approx(dmg10.positions[n].tolist())
    r = doc["solver"]["result"]
    assert {"J", "force_error_N", "torque_error_Nm", "iterations", "time_s"} <= set(r)
    for k in ("before", "after"):
        assert {"force_error_N", "torque_error_Nm", "force1_N", "force2_N", "torque1_Nm", "torque2_Nm"} <= set(doc["balance"][k])
    assert sorted(doc["order"]) == [1, 2]
    assert [p["gripper"] for p in doc["paths"]] == doc["order"]
    for p in doc["paths"]:
        assert {"gripper", "nodes", "positions", "length_m", "penalised_edges"} <= set(p)
    samples = doc["trajectory"]["samples"]
    assert samples and all({"t", "gripper", "position", "angle"} <= set(s) for s in samples)
    assert len(doc["wrench_profile"]["force_N"]) == len(samples)
    assert doc["limit_violations"] == []
    assert len(doc["alternatives"]) == 4
    assert all({"order", "targets", "total_cost", "total_length_m", "feasible"} <= set(a) for a in doc["alternatives"])


def test_schema_is_strict(tray, dmg10, schema):
    doc = json.loads(dumps(Planner(tray, dmg10).plan((0.0, -0.03), 0.1)))
    v = jsonschema.Draft202012Validator(schema)
    bad = [
        ("unknown top-level field", lambda d: d.update(extra=1)),
        ("missing trajectory", lambda d: d.pop("trajectory")),
        ("angle in degrees", lambda d: d["targets"]["1"].update(angle=270.0)),
        ("order of one", lambda d: d.update(order=[1])),
        ("negative force", lambda d: d["wrench_profile"]["force_N"].__setitem__(0, [-1.0, 1.0])),
        ("three alternatives", lambda d: d["alternatives"].pop()),
        ("bad schema tag", lambda d: d.update(schema="dmgplan.plan/2")),
    ]
    for what, edit in bad:
        d = copy.deepcopy(doc)
        edit(d)
        assert not v.is_valid(d), what


def test_plans_of_many_kinds_validate(tray, dmg10, schema, tmp_path):
    """Random COMs with every solver and mode, objects, penalised paths, limit violations, no
    tie-break, infeasible alternatives ("inf" costs): all valid plans."""
    coms = random_coms(tray, 9, seed=5)
    kinds = [PlanOptions(solver=s, mode=m) for s in ("grid", "slsqp", "grid+slsqp") for m in ("torque", "force", "both")]
    for com, opt in zip(coms, kinds):
        validate(Planner(tray, dmg10, options=opt).plan(com, 0.3), schema)
    validate(Planner(tray, dmg10, options=PlanOptions(tie_tol=None, compare="size")).plan((0.1, 0.05), 0.2), schema)
    # an object that covers the tray, grippers at rest included: no motion is collision-free (exit 1)
    cover = box_object([0.014, 0.0, 0.02], [0.4, 0.3, 0.06], 0.1, name="cover")
    with pytest.raises(UnreachableError, match="cover"):
        Planner(tray, dmg10, [cover]).plan((0.05, 0.04), 0.2)
    # a wall across gripper 1's only way to its target: a penalised slide, reported as not collision-free
    s1, s2 = dmg10.nearest_node([-0.126, -0.05, tray.mid_plane_z]), dmg10.nearest_node([0.154, 0.0, tray.mid_plane_z])
    wall = box_object((-0.12, 0.0, 0.02), (0.06, 0.004, 0.03), 0.0, name="wall")
    doc = validate(Planner(tray, dmg10, [wall], start=[s1, s2]).plan((0.0, 0.09), 0.3), schema)
    assert doc["collision_free"] is False and doc["paths"][0]["penalised_edges"][0]["obstacles"] == ["wall"]
    assert [h["obstacle"] for h in doc["collision_check"]["hits"]] == ["wall"]
    mug = tmp_path / "mug.yaml"
    import trimesh

    trimesh.creation.cylinder(radius=0.04, height=0.1).export(tmp_path / "mug.stl")
    mug.write_text("name: mug\nmass: 0.25\nmesh: mug.stl\npose: {xyz: [0.02, 0.0, 0.055]}\n")
    doc = validate(Planner(tray, dmg10, [load_object(mug)]).plan(None), schema)
    assert doc["objects"][0]["geometry"]["type"] == "mesh"
    # limits exceeded
    doc = validate(Planner(tray, dmg10).plan((0.16, 0.09), 2.0), schema)
    assert doc["limit_violations"] and {"force"} <= set(doc["limit_violations"][0]["exceeds"])
    # an infeasible alternative, as Algorithm 1 reports it, in a plan's alternatives
    obs = ObstacleSet(dmg10, tray.config.gripper, block=True)
    obs.add(Obstacle.box([0.014, 0.0, 0.02], [0.4, 0.3, 0.06], name="cover"))
    _, alts = find_in_hand_paths(PathFinder(obs), {1: 9, 2: 257}, (13, 250), {(g, n): 0.0 for g in (1, 2) for n in (9, 257, 13, 250)})
    assert not alts[0].feasible
    doc["alternatives"][0] = alts[0].to_dict(obs.dmg)
    out = validate(doc, schema)
    assert out["alternatives"][0]["total_cost"] == "inf" and out["alternatives"][0]["paths"] == []


# ---------------------------------------------------------------------------- errors before / after
def _errors(planner, coms, mass_obj):
    before, after = [], []
    for c in coms:
        p = planner.plan(c, mass_obj)
        b, a = p["balance"]["before"], p["balance"]["after"]
        before.append((b["force_error_N"], b["torque_error_Nm"]))
        after.append((a["force_error_N"], a["torque_error_Nm"]))
        assert a["J"] <= b["J"] + 1e-12
    return np.array(before), np.array(after)


@pytest.fixture(scope="module")
def torque_mode(tray, dmg10):
    coms = random_coms(tray, N_COMS)
    return _errors(Planner(tray, dmg10), coms, PAPER_TOTAL_KG - tray.config.mass)


@pytest.fixture(scope="module")
def force_mode(tray, dmg10):
    coms = random_coms(tray, N_COMS)
    return _errors(Planner(tray, dmg10, options=PlanOptions(mode="force")), coms, PAPER_TOTAL_KG - tray.config.mass)


def test_torque_balancing_reduces_the_torque_error(torque_mode):
    """Torque mode (alpha = 0, beta = 100): |tau_e| after << before, at every COM. The paper
    (WB IV; docs/theory.md#paper-figures) saw the force error rise meanwhile (about 1 N -> 2 N): it is not balanced here."""
    before, after = torque_mode
    tb, ta = before[:, 1], after[:, 1]
    fb, fa = before[:, 0], after[:, 0]
    print(f"\ntorque mode, {len(tb)} COMs, 0.6 kg: |tau_e| {tb.mean():.4f} -> {ta.mean():.5f} N m (max after "
          f"{ta.max():.5f}); |f_e| {fb.mean():.3f} -> {fa.mean():.3f} N")
    assert np.all(ta <= tb + 1e-12)
    assert ta.mean() < 0.05 * tb.mean()
    # the DMG's 10 mm grid and the least-sliding tie-break leave at most |r_a| ~ 1.5 mm
    assert ta.max() < 0.0015 * PAPER_TOTAL_KG * 9.80665 + 1e-9
    # the paper's figure: torque error down to about 0.025 N m on average (force balancing there);
    # torque balancing does at least as well
    assert ta.mean() < 0.025


def test_force_balancing_reduces_the_force_error(force_mode):
    """Force mode (alpha = 10, beta = 0): |f_e| after <= before at every COM, and much smaller where
    the regions allow balancing (COM x between the regions' middles' reach)."""
    before, after = force_mode
    fb, fa = before[:, 0], after[:, 0]
    tb, ta = before[:, 1], after[:, 1]
    print(f"\nforce mode, {len(fb)} COMs, 0.6 kg: |f_e| {fb.mean():.3f} -> {fa.mean():.3f} N; "
          f"|tau_e| {tb.mean():.4f} -> {ta.mean():.4f} N m")
    assert np.all(fa <= fb + 1e-9)
    assert fa.mean() < 0.8 * fb.mean()


def test_force_balancing_is_exact_when_the_com_allows_it(tray, dmg10):
    """A COM whose x lies midway between two reachable grasp lines' ends: |f_e| ~ 0."""
    pl = Planner(tray, dmg10, options=PlanOptions(mode="force"))
    rng = np.random.default_rng(9)
    for _ in range(8):
        com = (rng.uniform(0.0, 0.025), rng.uniform(-0.08, 0.08))
        p = pl.plan(com, 0.414)
        # the optimum within the 10 mm grid (|f_e| < 0.02 N) plus the tie-break's force slack (0.05 N)
        assert p["balance"]["after"]["force_error_N"] < 0.02 + 0.05
        assert p["balance"]["after"]["force_error_N"] < p["balance"]["before"]["force_error_N"] + 1e-9


def test_balancing_at_the_default_5mm_dmg(tray, dmg5_built_and_cached):
    """The default DMG (5 mm / 5 deg, through the disk cache)."""
    _, dmg2 = dmg5_built_and_cached
    assert dmg2.meta["resolution"]["step_m"] == 0.005
    coms = random_coms(tray, 12, seed=SEED + 1)
    pl = Planner(tray, dmg2)
    before, after = _errors(pl, coms, PAPER_TOTAL_KG - tray.config.mass)
    print(f"\n5 mm DMG, torque mode: |tau_e| {before[:, 1].mean():.4f} -> {after[:, 1].mean():.5f} N m")
    assert np.all(after[:, 1] <= before[:, 1] + 1e-12)
    assert after[:, 1].mean() < 0.05 * before[:, 1].mean()
    assert after[:, 1].max() < 0.01


def test_targets_are_the_grid_optimum_or_a_near_tie(tray, dmg10):
    """The plan's balanced pair costs no more than the discrete optimum plus the tie-break's slack."""
    pl = Planner(tray, dmg10)
    for c in random_coms(tray, 10, seed=77):
        p = pl.plan(c, 0.3)
        prob = BalanceProblem.create(dmg10, tray, c, mass_total=0.486)
        g = solve(prob, "grid")
        t = {int(k): v["node"] for k, v in p["targets"].items()}
        J = min(prob.evaluate(t[1], t[2])["J"], prob.evaluate(t[2], t[1])["J"])
        assert J <= g.J + 1e-6 * 100 + 1e-12


# ---------------------------------------------------------------------------- determinism
def test_same_inputs_give_byte_identical_plans(tray, dmg10):
    coms = random_coms(tray, 6, seed=3)
    a = Planner(tray, dmg10)
    b = Planner(tray, dmg10)
    for c in coms:
        pa, pb = a.plan(c, 0.2), b.plan(c, 0.2)
        assert dumps(strip_timing(pa)) == dumps(strip_timing(pb))
        # the same planner again (its caches warm) too
        assert dumps(strip_timing(a.plan(c, 0.2))) == dumps(strip_timing(pa))
    # the timing fields are the only difference
    pa, pb = a.plan(coms[0], 0.2), b.plan(coms[0], 0.2)
    assert set(pa) == set(pb) and all(pa[k] == pb[k] for k in pa if k not in ("compute_time_s", "solver"))


def test_a_plan_does_not_depend_on_the_planner_s_history(tray, dmg10):
    """Planning other COMs and masses first (a batch, a shard starting elsewhere) changes nothing,
    not even the last bit of a float."""
    coms = random_coms(tray, 8, seed=4)
    masses = np.linspace(0.05, 0.45, 8)
    warm = Planner(tray, dmg10)
    # first a mass whose m g / m is not g to the last bit (0.186 + 0.2419 kg), then the others
    warm.plan(coms[-1], 0.2419)
    for c, m in zip(coms[::-1], masses):
        warm.plan(c, float(m))
    for c, m in zip(coms, masses):
        fresh = strip_timing(Planner(tray, dmg10).plan(c, float(m)))
        again = strip_timing(warm.plan(c, float(m)))
        assert again == fresh  # exact floats, not only the 12 printed digits
        assert dumps(again) == dumps(fresh)


@pytest.fixture(scope="module")
def dmg5_built_and_cached(tray, tmp_path_factory):
    """The default DMG (5 mm / 5 deg) as the first run gets it (built) and as later runs get it
    (from the disk cache), in a temporary cache folder."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("DMGPLAN_CACHE", str(tmp_path_factory.mktemp("cache5")))
        built, hit1 = load_or_build(tray)
        cached, hit2 = load_or_build(tray)
    assert (hit1, hit2) == (False, True)
    return built, cached


@pytest.mark.parametrize("step_mm", [10, 5])
def test_first_and_cached_runs_give_the_same_plan(tray, dmg5_built_and_cached, step_mm):
    """The run that builds the DMG and the runs that load it from the cache plan identically. (The
    JSON round trip changes coordinates by round-off, and the default start grasps lie exactly
    midway between nodes, at 5 and at 10 mm: nothing may be decided by round-off.)"""
    if step_mm == 5:
        built, cached = dmg5_built_and_cached
    else:
        built, hit1 = load_or_build(tray, 0.01, math.radians(10))
        cached, hit2 = load_or_build(tray, 0.01, math.radians(10))
        assert (hit1, hit2) == (False, True)
    for c in ((0.05, 0.02), (-0.03, -0.06, 0.03), (0.1, -0.05)):
        pa = Planner(tray, built).plan(c, 0.25)
        pb = Planner(tray, cached).plan(c, 0.25)
        assert dumps(strip_timing(pa)) == dumps(strip_timing(pb))


# ---------------------------------------------------------------------------- objects from YAML
RULER = {"center": [0.095, -0.04, 0.008], "size": [0.11, 0.01, 0.006], "mass": 0.1}
STARTS = [(-0.131, -0.005), (0.149, -0.085)]


def _ruler_yaml(tmp_path: Path) -> Path:
    p = tmp_path / "ruler.yaml"
    c, s = RULER["center"], RULER["size"]
    # in millimetres, to exercise the file's units
    p.write_text(f"name: ruler\nmass: {RULER['mass']}\nunits: mm\n"
                 f"box: {{center: {[v * 1000 for v in c]}, size: {[v * 1000 for v in s]}}}\n")
    return p


def test_object_yaml_adds_its_mass_and_is_an_obstacle(tray, dmg10, tmp_path, schema):
    """A 100 g ruler from the tray's middle into the right-hand band: the COM (not given) combines
    the tray's and the ruler's; gripper 2, coming up the right edge, would slide through it, so its
    path goes round it along the outer column."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_ordering import aabb, path_hits  # independent swept-box check

    obj = load_object(_ruler_yaml(tmp_path))
    assert obj.mass == RULER["mass"] and obj.com == pytest.approx(RULER["center"])
    com = combined_com(tray.com, tray.config.mass, [RULER["mass"]], [RULER["center"]])
    by_hand = (0.186 * np.array([0.014, 0.0, 0.0025]) + 0.1 * np.array(RULER["center"])) / 0.286
    assert com == pytest.approx(by_hand)

    with_obj = Planner(tray, dmg10, [obj], start=STARTS).plan()
    doc = validate(with_obj, schema)
    assert doc["com"] == pytest.approx(by_hand.tolist(), abs=1e-12)
    assert doc["mass"] == {"tray_kg": 0.186, "objects_kg": 0.1, "total_kg": pytest.approx(0.286)}
    assert doc["objects"][0]["name"] == "ruler" and doc["objects"][0]["mass_kg"] == 0.1
    assert doc["objects"][0]["geometry"]["center"] == pytest.approx(RULER["center"])

    # the same COM and mass without the object on the tray: same targets, but a path through the ruler
    without = Planner(tray, dmg10, start=STARTS).plan(by_hand, RULER["mass"])
    assert {g: v["node"] for g, v in without["targets"].items()} == {g: v["node"] for g, v in with_obj["targets"].items()}
    box = [aabb(RULER["center"], RULER["size"])]
    g = tray.config.gripper
    crossed = {p["gripper"]: path_hits(dmg10, g, p["nodes"], box) for p in without["paths"]}
    assert crossed[2], "without the obstacle, gripper 2's shortest path slides through the ruler"
    assert with_obj["collision_free"] is True
    for p in with_obj["paths"]:
        assert p["penalised_edges"] == []
        assert path_hits(dmg10, g, p["nodes"], box) == [], f"gripper {p['gripper']} slides through the ruler"
    p2 = {p["gripper"]: p for p in with_obj["paths"]}[2]
    assert p2["nodes"] != {p["gripper"]: p for p in without["paths"]}[2]["nodes"]


def test_object_mass_override_and_no_com_without_mass(tray, dmg10, tmp_path):
    from dmgplan.errors import InputError

    obj = load_object(_ruler_yaml(tmp_path))
    # --mass overrides the objects' masses; with --com given, the COM is the user's
    p = Planner(tray, dmg10, [obj]).plan((0.02, 0.01), 0.5)
    assert p["mass"]["objects_kg"] == 0.5 and p["com"][:2] == [0.02, 0.01]
    light = box_object([0.0, 0.0, 0.01], [0.02, 0.02, 0.01], 0.0, name="light")
    with pytest.raises(InputError, match="give the COM"):
        Planner(tray, dmg10, [light]).plan()


def test_all_solvers_are_reported_and_validate(tray, dmg10, schema):
    """--all-solvers: every solver's J, errors, iterations and time on the same problem."""
    import jsonschema

    from dmgplan.balance.solvers import SOLVERS

    plan = Planner(tray, dmg10, options=PlanOptions(all_solvers=True)).plan((0.05, 0.02), 0.25)
    jsonschema.validate(json.loads(dumps(plan)), schema)
    allr = plan["solver"]["all"]
    assert sorted(allr) == sorted(SOLVERS)
    for r in allr.values():
        assert {"J", "force_error_N", "torque_error_Nm", "iterations", "time_s"} <= set(r)
    # the discrete global optimum is never beaten by the other solvers' snapped pairs
    assert allr["grid"]["J"] <= min(r["J"] for r in allr.values()) + 1e-12
    assert "all" not in Planner(tray, dmg10).plan((0.05, 0.02), 0.25)["solver"]
