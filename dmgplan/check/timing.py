"""Timing of a trajectory: it starts at the start poses at t = 0, time advances wherever anything
moves, and speeds and accelerations between samples keep the world's motion limits."""

from __future__ import annotations

import math

import numpy as np

from dmgplan.check.motion import POSE_TOL, start_poses, turn

SLACK = 1e-6
"""Relative slack on a motion limit."""


def check_start(doc: dict, dmg) -> dict:
    """Sample 0 is at t = 0 and at its gripper's start pose."""
    s = doc["trajectory"]["samples"][0]
    g = int(s["gripper"])
    p, _, _, a = start_poses(doc, dmg)[g]
    if float(s["t"]) != 0.0:
        return {"ok": False, "detail": f"the trajectory starts at t = {float(s['t']):.4g} s, not 0"}
    if np.linalg.norm(np.asarray(s["position"], float) - p) > POSE_TOL or abs(turn(a, float(s["angle"]))) > POSE_TOL:
        return {"ok": False, "detail": f"sample 0 puts gripper {g} at {np.round(s['position'], 4).tolist()} m, angle "
                                       f"{math.degrees(float(s['angle'])) % 360:.2f} deg, not at its start grasp "
                                       f"({np.round(p, 4).tolist()} m, {math.degrees(a) % 360:.2f} deg)"}
    return {"ok": True, "detail": "sample 0 is the start grasp at t = 0"}


def _series(doc: dict, dmg):
    """Per gripper, its position (T, 3) and unwrapped angle (T,) at every sample."""
    pose = {g: (v[0], v[3]) for g, v in start_poses(doc, dmg).items()}
    out = {1: ([], []), 2: ([], [])}
    for s in doc["trajectory"]["samples"]:
        g = int(s["gripper"])
        pose[g] = (np.asarray(s["position"], float), pose[g][1] + turn(pose[g][1], float(s["angle"])))
        for h in (1, 2):
            out[h][0].append(pose[h][0])
            out[h][1].append(pose[h][1])
    return {g: (np.array(p), np.array(a)) for g, (p, a) in out.items()}


def check_timing(doc: dict, dmg, limits: dict[str, float]) -> dict:
    """``timing``: times never decrease, advance wherever a gripper moves, ``duration_s`` is the
    last time, and speeds / accelerations keep ``limits``."""
    t = np.array([float(s["t"]) for s in doc["trajectory"]["samples"]])
    dt = np.diff(t)
    if np.any(dt < 0):
        i = int(np.argmax(dt < 0)) + 1
        return {"ok": False, "detail": f"sample {i}'s time {t[i]:.4g} s is before sample {i - 1}'s {t[i - 1]:.4g} s"}
    if abs(float(doc["trajectory"]["duration_s"]) - (t[-1] if len(t) else 0.0)) > 1e-6:
        return {"ok": False, "detail": f"duration_s {doc['trajectory']['duration_s']} is not the last sample's time {t[-1]:.6g} s"}
    series = _series(doc, dmg)
    worst = dict.fromkeys(limits, 0.0)
    for g, (P, A) in series.items():
        dp = np.linalg.norm(np.diff(P, axis=0), axis=1)
        da = np.abs(np.diff(A))
        still = dt <= 1e-12
        moves = still & ((dp > 1e-9) | (da > 1e-9))
        if moves.any():
            i = int(np.argmax(moves)) + 1
            return {"ok": False, "detail": f"gripper {g} moves {dp[i - 1] * 1000:.2f} mm, {math.degrees(da[i - 1]):.2f} deg "
                                           f"between samples {i - 1} and {i} in zero time (t = {t[i]:.4g} s)"}
        ok = ~still
        v = np.diff(P, axis=0)[ok] / dt[ok, None]
        w = np.diff(A)[ok] / dt[ok]
        tm = 0.5 * (t[1:] + t[:-1])[ok]
        dtm = np.maximum(np.diff(tm), 1e-12)
        vals = {"vmax_m_s": np.linalg.norm(v, axis=1), "wmax_rad_s": np.abs(w),
                "amax_m_s2": np.linalg.norm(np.diff(v, axis=0), axis=1) / dtm, "alpha_max_rad_s2": np.abs(np.diff(w)) / dtm}
        for k, arr in vals.items():
            if len(arr):
                worst[k] = max(worst[k], float(arr.max()))
    bad = [k for k in limits if worst[k] > limits[k] * (1 + SLACK) + 1e-9]
    detail = ", ".join(f"{k} {worst[k]:.4g} {'>' if k in bad else '<='} {limits[k]:.4g}" for k in limits)
    return {"ok": not bad, "detail": "largest between samples: " + detail}
