"""The tamper corpus: edited copies of real plans and gaits, each with the check that must catch it.

A case is ``(name, edit, world, expect)``: ``edit(doc)`` changes a deep copy of a base document in
place (or returns a replacement), ``world`` names the inputs the user gives verify (``objects``,
``com``, ``mass``), and ``expect`` is the check that must fail (exit 1) or ``"input"`` (exit 2:
malformed, not finite, another DMG). Used by tests/check/test_check_tamper.py and by
benchmarks/verify_tamper.py (the table).
"""

from __future__ import annotations

import math

import numpy as np

NAN, INF = float("nan"), float("inf")


def _samples(d):
    return d["trajectory"]["samples"]


def _profile_keys(d, keep):
    wp = d["wrench_profile"]
    for k in ("t", "force_N", "torque_Nm", "force_error_N", "torque_error_Nm"):
        wp[k] = [wp[k][i] for i in keep]
    d["limit_violations"] = []


def _keep(d, keep):
    s = _samples(d)
    d["trajectory"]["samples"] = [s[i] for i in keep]
    _profile_keys(d, keep)
    if d["trajectory"]["samples"]:
        d["trajectory"]["duration_s"] = d["trajectory"]["samples"][-1]["t"]


def _set(path, value):
    def edit(d):
        obj = d
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return edit


def _delete(path):
    def edit(d):
        obj = d
        for k in path[:-1]:
            obj = obj[k]
        del obj[path[-1]]
    return edit


def _mid(d):
    return len(_samples(d)) // 2


def _moving(d, g):
    return [i for i, s in enumerate(_samples(d)) if s["gripper"] == g]


def _cut(frac):
    def edit(d):
        n = max(int(len(_samples(d)) * frac), 1)
        _keep(d, range(n))
    return edit


def _drop_gripper(g):
    def edit(d):
        _keep(d, [i for i, s in enumerate(_samples(d)) if i == 0 or s["gripper"] != g])
    return edit


def _zero_time_slide(d):
    """The first slide of 47 mm or more done at t = 0: its samples keep their poses, at t = 0."""
    s = _samples(d)
    for x in s[:_mid(d) + 1]:
        x["t"] = 0.0
    d["wrench_profile"]["t"] = [x["t"] for x in s]


def _all_angles_pi(d):
    """Every sample's angle turned by pi: the palm on the tray's side (through the tray)."""
    for x in _samples(d):
        x["angle"] = (x["angle"] + math.pi) % (2 * math.pi)
    for key in ("start", "targets", "reached"):
        for g in ("1", "2"):
            if key in d:
                d[key][g]["angle"] = (d[key][g]["angle"] + math.pi) % (2 * math.pi)


def _angle_out_of_arc(d):
    i = _mid(d)
    _samples(d)[i]["angle"] = (_samples(d)[i]["angle"] + math.radians(90)) % (2 * math.pi)


def _off_path(d):
    i = _mid(d)
    _samples(d)[i]["position"] = (np.asarray(_samples(d)[i]["position"]) + [0.0, 0.02, 0.0]).tolist()


def _scale_profile(key, f):
    def edit(d):
        wp = d["wrench_profile"]
        wp[key] = (np.asarray(wp[key], float) * f).tolist()
    return edit


def _fcom_div10_recomputed(d):
    """f_com divided by 10 and the whole profile recomputed with it (consistent with itself)."""
    d["f_com_N"] = [v / 10 for v in d["f_com_N"]]
    wp = d["wrench_profile"]
    for k in ("force_N", "torque_Nm", "force_error_N", "torque_error_Nm"):
        wp[k] = (np.asarray(wp[k], float) / 10).tolist()
    wp["peak"] = {"force_N": (np.asarray(wp["peak"]["force_N"]) / 10).tolist(), "torque_Nm": wp["peak"]["torque_Nm"] / 10}
    d["limit_violations"] = []


def _swap_regions(d):
    d["regions"] = {"1": d["regions"]["2"], "2": d["regions"]["1"]}


def _path_node(shift):
    def edit(d):
        runs = d["gait"]["runs"] if "gait" in d else d["paths"]
        p = max(runs, key=lambda q: len(q["nodes"]))
        n = p["nodes"][1]
        p["nodes"][1] = n + shift if n + shift >= 0 else n - shift  # a jump of |shift| nodes that stays a node id
    return edit


def _limits_and_hidden(d):
    _limits_raised(d)
    _violations_hidden(d)


def _target_moved(d):
    k = "reached" if "gait" in d else "targets"
    d[k]["1"]["position"] = (np.asarray(d[k]["1"]["position"]) + [0.0, 0.005, 0.0]).tolist()


def _target_node(d):
    k = "reached" if "gait" in d else "targets"
    d[k]["2"]["node"] = d[k]["2"]["node"] + 1


def _order_swapped(d):
    if "gait" in d:
        d["gait"]["order"] = d["gait"]["order"][::-1]
    else:
        d["order"] = d["order"][::-1]


def _infeasible_claim(d):
    for a in d["alternatives"]:
        if a["order"] == d["order"]:
            a["feasible"] = False


def _peak(d):
    d["wrench_profile"]["peak"]["torque_Nm"] *= 0.5


def _balance_after(d):
    d["balance"]["after"]["torque_error_Nm"] *= 0.1


def _balance_before(d):
    d["balance"]["before"]["force1_N"] += 0.3


def _speed_up(d):
    """Every time halved: twice the speed, four times the acceleration."""
    for x in _samples(d):
        x["t"] /= 2
    d["wrench_profile"]["t"] = [x["t"] for x in _samples(d)]
    d["trajectory"]["duration_s"] /= 2


def _times_reversed(d):
    i = _mid(d)
    s = _samples(d)
    s[i]["t"], s[i + 1]["t"] = s[i + 1]["t"], s[i]["t"]
    d["wrench_profile"]["t"] = [x["t"] for x in s]


def _drop_sample0(d):
    _keep(d, range(1, len(_samples(d))))


def _duration(d):
    d["trajectory"]["duration_s"] += 1.0


def _tray_mass(d):
    d["tray"]["mass_kg"] *= 2
    d["mass"]["tray_kg"] *= 2


def _mesh_sha(d):
    d["tray"]["mesh_sha256"] = "0" * 64


def _limits_raised(d):
    d["wrench_profile"]["limits"] = {"force_N": 50.0, "torque_Nm": 3.0}


def _violations_hidden(d):
    d["limit_violations"] = []


def _violation_invented(d):
    d["limit_violations"] = [{"index": 0, "t": 0.0, "moving_gripper": 1, "arms": [1], "force_N": [9.0, 1.0],
                              "torque_Nm": 0.1, "exceeds": ["force"]}]


def _start_angle(d):
    d["start"]["1"]["angle"] = (d["start"]["1"]["angle"] + math.pi) % (2 * math.pi)


def _start_node(d):
    d["start"]["1"]["node"] += 1


def _com_claim(d):
    d["com"] = [d["com"][0] + 0.03, d["com"][1], d["com"][2]]


def _objects_deleted(d):
    d["objects"] = []


def _object_up(d):
    d["objects"][0]["geometry"]["center"][2] += 0.2
    d["objects"][0]["com"][2] += 0.2


def _mass_claim(d):
    d["mass"]["objects_kg"] += 0.1
    d["mass"]["total_kg"] += 0.1


def _collision_free_false(d):
    d["collision_free"] = False
    for a in d.get("alternatives", []):
        if a["order"] == d["order"]:
            a["collision_free"] = False


def _samples_gripper(d):
    _samples(d)[_mid(d)]["gripper"] = 3 - _samples(d)[_mid(d)]["gripper"]


def _normal_tilted(d):
    i = _mid(d)
    n = np.asarray(_samples(d)[i]["normal"], float) + [0.2, 0.0, 0.0]
    _samples(d)[i]["normal"] = (n / np.linalg.norm(n)).tolist()


def _normal_flipped(d):
    i = _mid(d)
    _samples(d)[i]["normal"] = [-v for v in _samples(d)[i]["normal"]]


def _nan_at(path):
    return _set(path, NAN)


def _inf_at(path):
    return _set(path, INF)


def _dmg_identity(d):
    d["dmg"]["identity"] = "0123456789abcdef"


def _strings_com(d):
    d["com"] = [str(v) for v in d["com"]]


def _not_a_dict(d):
    return [d]


def _wrong_schema(d):
    d["schema"] = "dmgplan.place/1"


def _profile_short(d):
    d["wrench_profile"]["torque_Nm"] = d["wrench_profile"]["torque_Nm"][:-1]


def _force_pair(d):
    d["wrench_profile"]["force_N"][0] = [1.0]


def _bad_violation_index(d):
    d["limit_violations"] = [{"index": 10 ** 6, "t": 0.0, "moving_gripper": 1, "arms": [1], "force_N": [9.0, 1.0],
                              "torque_Nm": 0.1, "exceeds": ["force"]}]


def _empty_path(d):
    (d["gait"]["runs"] if "gait" in d else d["paths"])[0]["nodes"] = []


def _position_2(d):
    _samples(d)[0]["position"] = _samples(d)[0]["position"][:2]


S0 = ("trajectory", "samples", 0)


def _across_the_hole(d):
    """Gripper 1's samples moved onto a line across the L-plate's hole (centre at the origin)."""
    idx = _moving(d, 1)
    for k, i in enumerate(idx):
        _samples(d)[i]["position"] = [0.0, -0.01 + 0.02 * k / max(len(idx) - 1, 1), 0.005]


def l_plate_cases() -> list[tuple]:
    """Cases on a plan on the L-plate (a hole at the elbow)."""
    return [("L-plate: a contact slides across the hole", _across_the_hole, {}, "contacts_on_surface")]


def plan_cases(obstacle_center) -> list[tuple]:
    """Cases on the base plan (paper tray, one box object at ``obstacle_center``)."""
    on_path = {"objects": "moved onto gripper 2's path"}
    given = {"objects": "as planned", "com": "as planned", "mass": "as planned"}
    nan = [("NaN " + ".".join(map(str, p)), _nan_at(p), {}, "input") for p in (
        (*S0, "t"), ("trajectory", "samples", 3, "angle"), ("com", 0), ("f_com_N", 2), ("wrench_profile", "torque_Nm", 2),
        ("start", "1", "angle"), ("targets", "2", "position", 0), ("mass", "objects_kg"),
        ("wrench_profile", "limits", "torque_Nm"), ("objects", 0, "geometry", "center", 2))]
    nan += [("inf " + ".".join(map(str, p)), _inf_at(p), {}, "input") for p in (
        ("trajectory", "samples", 2, "position", 1), ("balance", "after", "J"), ("trajectory", "duration_s"))]
    return nan + [
        ("object deleted from a colliding plan", _objects_deleted, on_path, "motion_collision_free"),
        ("object moved 0.2 m up in a colliding plan", _object_up, on_path, "motion_collision_free"),
        ("object deleted (the world's object given)", _objects_deleted, given, "world_claims"),
        ("an object on gripper 1's start grasp (at rest)", lambda d: None, {"objects": "on gripper 1's start"}, "motion_collision_free"),
        ("an object on gripper 2 while gripper 1 moves", lambda d: None, {"objects": "on gripper 2's start"}, "motion_collision_free"),
        ("f_com / 10, profile recomputed", _fcom_div10_recomputed, given, "wrench_profile"),
        ("f_com / 10, profile recomputed (nothing given)", _fcom_div10_recomputed, {}, "world_claims"),
        ("COM claim moved 30 mm", _com_claim, given, "world_claims"),
        ("objects' mass claim + 0.1 kg", _mass_claim, given, "world_claims"),
        ("tray mass doubled", _tray_mass, {}, "world_claims"),
        ("wrong mesh sha256", _mesh_sha, {}, "world_claims"),
        ("regions swapped", _swap_regions, {}, "targets_in_regions"),
        ("angle + pi on every sample (palm through the tray)", _all_angles_pi, {}, "angles_in_arcs"),
        ("one angle 90 deg out of its arc", _angle_out_of_arc, {}, "angles_in_arcs"),
        ("start angle + pi", _start_angle, {}, "start_and_targets"),
        ("trajectory cut to 40 %", _cut(0.4), {}, "start_and_targets"),
        ("sample 0 dropped", _drop_sample0, {}, "trajectory_complete"),
        ("gripper 2's samples dropped", _drop_gripper(2), {}, "trajectory_complete"),
        ("gripper 1's samples dropped", _drop_gripper(1), {}, "trajectory_complete"),
        ("half the motion at t = 0", _zero_time_slide, {}, "timing"),
        ("every time halved (too fast)", _speed_up, {}, "timing"),
        ("two sample times swapped", _times_reversed, {}, "timing"),
        ("duration_s + 1 s", _duration, {}, "timing"),
        ("a sample 20 mm off its path", _off_path, {}, "samples_on_paths"),
        ("a sample's gripper swapped", _samples_gripper, {}, "samples_on_paths"),
        ("a sample's normal flipped", _normal_flipped, {}, "samples_on_paths"),
        ("a sample's normal tilted 11 deg", _normal_tilted, {}, "samples_on_paths"),
        ("path jumps 400 nodes", _path_node(-400), {}, "paths_walk_dmg"),
        ("path rerouted through a neighbour node", _path_node(40), {}, "samples_on_paths"),
        ("target 2 is the next node", _target_node, {}, "paths_walk_dmg"),
        ("target 1's position moved 5 mm", _target_moved, {}, "start_and_targets"),
        ("start node + 1", _start_node, {}, "paths_walk_dmg"),
        ("order reversed", _order_swapped, {}, "claims"),
        ("collision_free false on a good plan", _collision_free_false, {}, "claims"),
        ("chosen alternative infeasible", _infeasible_claim, {}, "claims"),
        ("torques halved", _scale_profile("torque_Nm", 0.5), {}, "wrench_profile"),
        ("forces + 10 %", _scale_profile("force_N", 1.1), {}, "wrench_profile"),
        ("peak torque halved", _peak, {}, "limit_flags"),
        ("a limit violation invented", _violation_invented, {}, "limit_flags"),
        ("limits raised to 50 N, 3 N m", _limits_raised, {}, "wrench_profile"),
        ("balance.after torque error / 10", _balance_after, {}, "balance_claims"),
        ("balance.before force + 0.3 N", _balance_before, {}, "balance_claims"),
        ("DMG identity changed", _dmg_identity, {}, "input"),
        ("COM as strings", _strings_com, {}, "input"),
        ("not a JSON object", _not_a_dict, {}, "input"),
        ("another schema", _wrong_schema, {}, "input"),
        ("missing trajectory", _delete(("trajectory",)), {}, "input"),
        ("missing sample time", _delete((*S0, "t")), {}, "input"),
        ("missing start", _delete(("start",)), {}, "input"),
        ("missing peak", _delete(("wrench_profile", "peak")), {}, "input"),
        ("sample gripper 3", _set((*S0, "gripper"), 3), {}, "input"),
        ("path gripper 3", _set(("paths", 0, "gripper"), 3), {}, "input"),
        ("node 10^30 in a path", _set(("paths", 0, "nodes", 0), 10 ** 30), {}, "input"),
        ("target node -1", _set(("targets", "1", "node"), -1), {}, "input"),
        ("target node past the DMG", _set(("targets", "1", "node"), 10 ** 6), {}, "input"),
        ("empty trajectory", _set(("trajectory", "samples"), []), {}, "input"),
        ("angle as a string", _set((*S0, "angle"), "pi"), {}, "input"),
        ("position of 2 numbers", _position_2, {}, "input"),
        ("samples not a list", _set(("trajectory", "samples"), {"0": 1}), {}, "input"),
        ("profile one torque short", _profile_short, {}, "input"),
        ("a force pair of one number", _force_pair, {}, "input"),
        ("violation index out of range", _bad_violation_index, {}, "input"),
        ("a path with no nodes", _empty_path, {}, "input"),
        ("a node id 12.5", _set(("paths", 0, "nodes", 0), 12.5), {}, "input"),
        ("gripper given as a string", _set((*S0, "gripper"), "1"), {}, "input"),
    ]


def violating_cases() -> list[tuple]:
    """Cases on a plan that exceeds an arm's limit (force mode, COM (-0.03, 0.03) m, 0.3 kg)."""
    return [("limit violations hidden", _violations_hidden, {}, "limit_flags"),
            ("limits raised, violations hidden", _limits_and_hidden, {}, "wrench_profile")]


def gait_cases() -> list[tuple]:
    """Cases on the base gait."""
    return [
        ("gait: run jumps 400 nodes", _path_node(-400), {}, "paths_walk_dmg"),
        ("gait: reached node changed", _target_node, {}, "paths_walk_dmg"),
        ("gait: cut to 40 %", _cut(0.4), {}, "start_and_targets"),
        ("gait: torques halved", _scale_profile("torque_Nm", 0.5), {}, "wrench_profile"),
        ("gait: f_com / 10, recomputed", _fcom_div10_recomputed, {}, "world_claims"),
        ("gait: angle + pi everywhere", _all_angles_pi, {}, "angles_in_arcs"),
        ("gait: order reversed", _order_swapped, {}, "claims"),
        ("gait: a sample off its path", _off_path, {}, "samples_on_paths"),
        ("gait: every time halved", _speed_up, {}, "timing"),
        ("gait: NaN torque", _nan_at(("wrench_profile", "torque_Nm", 1)), {}, "input"),
        ("gait: sample gripper 3", _set((*S0, "gripper"), 3), {}, "input"),
        ("gait: regions swapped", _swap_regions, {}, "targets_in_regions"),
    ]
