"""The wrench model, re-derived for the checker (WB eq. 1-7), and the checks of a plan's wrench claims.

With grasp points ``p1, p2`` (pinch mid-points ``p - n w / 2``), the COM ``p_com`` and the force
at the COM ``f_com = m_total g``:

- ``p_r = p2 - p1``, ``r1' = (p_com - p1) . p_r / |p_r|^2``, ``r2' = 1 - r1'`` (WB eq. 1, 3);
- ``f1 = (1 - r1') f_com``, ``f2 = (1 - r2') f_com`` (WB eq. 2);
- ``r_a = p_com - (r1' p2 + r2' p1)``, ``tau = r_a x f_com`` on each arm (WB eq. 4-6);
- ``f_e = f2 - f1``, ``tau_e = tau`` (WB eq. 7).
"""

from __future__ import annotations

import numpy as np

RTOL = 1e-6
"""Relative tolerance of a recomputed force or torque (the plan prints 12 significant digits)."""
ATOL = 1e-6
"""Absolute tolerance (N, N m)."""


def wrenches(p1, p2, p_com, f_com) -> dict[str, np.ndarray]:
    """``|f1|, |f2|`` (N), ``|tau|`` (N m), ``|f_e|`` (N), ``|tau_e|`` (N m) at grasp pairs.

    Parameters
    ----------
    p1, p2 : array_like, shape (T, 3)
        Grasp points (m).
    p_com : array_like, shape (3,)
    f_com : array_like, shape (3,)
        N.
    """
    p1, p2 = np.atleast_2d(np.asarray(p1, float)), np.atleast_2d(np.asarray(p2, float))
    pc, f = np.asarray(p_com, float), np.asarray(f_com, float)
    pr = p2 - p1
    r1 = np.sum((pc - p1) * pr, axis=1) / np.sum(pr * pr, axis=1)  # WB eq. 3
    r2 = 1.0 - r1
    f1, f2 = (1.0 - r1)[:, None] * f, (1.0 - r2)[:, None] * f  # WB eq. 2
    ra = pc - (r1[:, None] * p2 + r2[:, None] * p1)  # WB eq. 5
    tau = np.cross(ra, f)  # WB eq. 6
    n = np.linalg.norm
    return {"f1": n(f1, axis=1), "f2": n(f2, axis=1), "tau": n(tau, axis=1), "fe": n(f2 - f1, axis=1), "taue": n(tau, axis=1)}


def close(a, b) -> np.ndarray:
    """Elementwise: ``|a - b| <= ATOL + RTOL |b|``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.abs(a - b) <= ATOL + RTOL * np.abs(b)


def _grasp(P, N, W):
    return P - N * W[:, None] / 2


def sample_states(doc: dict, dmg, widths_by_sample: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """Both grasp points at every trajectory sample (T, 3) each: the moving gripper's from its
    sample (width from its path), the other's held."""
    grasp = {}
    for g in (1, 2):
        n = int(doc["start"][str(g)]["node"])
        grasp[g] = dmg.positions[n] - dmg.normals[n] * dmg.widths[n] / 2
    g1, g2 = [], []
    for i, s in enumerate(doc["trajectory"]["samples"]):
        p, nn = np.asarray(s["position"], float), np.asarray(s["normal"], float)
        grasp[int(s["gripper"])] = p - nn / np.linalg.norm(nn) * widths_by_sample[i] / 2
        g1.append(grasp[1])
        g2.append(grasp[2])
    return np.array(g1), np.array(g2)


def check_profile(doc: dict, world, p1, p2) -> dict:
    """``wrench_profile``: every sample's forces, torque and errors recomputed from the world's
    COM and mass; ``t`` equal to the sample times; ``limits`` the tray config's."""
    w = wrenches(p1, p2, world.com, world.f_com)
    wp = doc["wrench_profile"]
    force = np.asarray(wp["force_N"], float)
    t = [float(s["t"]) for s in doc["trajectory"]["samples"]]
    fl, tl = world.limits
    if not (close(wp["limits"]["force_N"], fl) and close(wp["limits"]["torque_Nm"], tl)):
        return {"ok": False, "detail": f"the plan's limits {wp['limits']} are not the world's ({fl:.6g} N, {tl:.6g} N m, "
                                       f"{world.sources['limits']})"}
    if not np.all(close(wp["t"], t)):
        return {"ok": False, "detail": "the profile's times are not the trajectory's sample times"}
    for key, mine, theirs in (("force_N (arm 1)", w["f1"], force[:, 0]), ("force_N (arm 2)", w["f2"], force[:, 1]),
                              ("torque_Nm", w["tau"], wp["torque_Nm"]), ("force_error_N", w["fe"], wp["force_error_N"]),
                              ("torque_error_Nm", w["taue"], wp["torque_error_Nm"])):
        bad = np.flatnonzero(~close(theirs, mine))
        if len(bad):
            i = int(bad[0])
            return {"ok": False, "detail": f"sample {i}: {key} recomputed from the world's COM and mass is "
                                           f"{mine[i]:.6g}, the plan says {np.asarray(theirs, float)[i]:.6g}"}
    return {"ok": True, "detail": f"{len(t)} samples: forces, torques and errors recomputed (WB eq. 1-7) from the "
                                  f"world's COM and {world.mass_total:.4g} kg agree"}


def check_limits(doc: dict, world, p1, p2) -> dict:
    """``limit_flags``: the samples over a per-arm limit, and ``peak``, as recomputed."""
    w = wrenches(p1, p2, world.com, world.f_com)
    fl, tl = world.limits
    f = np.stack([w["f1"], w["f2"]], axis=1)
    over_f, over_t = f > fl, w["tau"] > tl
    mine = set(np.flatnonzero(over_f.any(axis=1) | over_t).tolist())
    theirs = {int(v["index"]) for v in doc["limit_violations"]}
    near = {i for i in mine ^ theirs if np.any(np.abs(f[i] - fl) <= ATOL + RTOL * fl) or abs(w["tau"][i] - tl) <= ATOL + RTOL * tl}
    if (mine ^ theirs) - near:
        miss = sorted((mine - theirs) - near)
        extra = sorted((theirs - mine) - near)
        return {"ok": False, "detail": f"recomputed {len(mine)} samples over an arm's limit, the plan lists {len(theirs)}"
                                       + (f"; unlisted: samples {miss[:5]}" if miss else "")
                                       + (f"; listed but within limits: samples {extra[:5]}" if extra else "")}
    peak = doc["wrench_profile"]["peak"]
    if not (np.all(close(peak["force_N"], f.max(axis=0))) and close(peak["torque_Nm"], w["tau"].max())):
        return {"ok": False, "detail": f"peak {peak} differs from the recomputed forces "
                                       f"{np.round(f.max(axis=0), 6).tolist()} N, torque {w['tau'].max():.6g} N m"}
    return {"ok": True, "detail": f"{len(theirs)} samples over a limit, as recomputed; peak torque {w['tau'].max():.4g} N m"}


def check_balance(doc: dict, world, ends: dict[str, dict[int, int]]) -> dict:
    """``balance_claims``: ``balance.before`` / ``after`` recomputed at the start / end nodes."""
    dmg = world.dmg
    for key, nodes in ends.items():
        gp = {g: dmg.positions[n] - dmg.normals[n] * dmg.widths[n] / 2 for g, n in nodes.items()}
        w = wrenches(gp[1][None], gp[2][None], world.com, world.f_com)
        claim = doc["balance"][key]
        for name, mine in (("force1_N", w["f1"]), ("force2_N", w["f2"]), ("torque1_Nm", w["tau"]),
                           ("torque2_Nm", w["tau"]), ("force_error_N", w["fe"]), ("torque_error_Nm", w["taue"])):
            if name in claim and not close(claim[name], float(mine[0])):
                return {"ok": False, "detail": f"balance.{key}.{name} is {claim[name]:.6g}, recomputed at nodes "
                                               f"{nodes[1]}, {nodes[2]}: {float(mine[0]):.6g}"}
    return {"ok": True, "detail": "balance.before and balance.after agree with the wrenches recomputed at the start "
                                  "and final grasps (J, which depends on the weights, is not compared)"}
