"""Section 7 of the tutorial, "Beyond the paper": robust targets, least sliding, object placement.

Called by docs/make_figures.py with its command runner; every number and figure comes from the
commands it runs (and, for the histograms, from COMs sampled here from the stated covariance).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

COM = (0.05, 0.02)
MASS = 0.25
LONG, ACROSS, ANGLE = 0.020, 0.0015, math.pi / 4
"""The COM uncertainty of the robust example: 20 mm (1 sigma) along a diagonal, 1.5 mm across."""
TOLERANCE = 0.02
"""Torque tolerance (N m) of the least-sliding example."""
TOL_COM = (-0.04, -0.05)
"""COM (m) of the least-sliding example."""
PLACE_BOX = "--size 0.06 0.06 0.08 --mass 0.3 --object-box 0.08 0.05 0.03 0.05 0.04 0.05 --object-mass 0.15"


def covariance() -> np.ndarray:
    c, s = math.cos(ANGLE), math.sin(ANGLE)
    R = np.array([[c, -s], [s, c]])
    return R @ np.diag([LONG ** 2, ACROSS ** 2]) @ R.T


def sampled_torque(p1, p2, X, f) -> np.ndarray:
    """|tau_e| (N m) of one pair for COM samples X (K, 3) (WB eq. 3, 5, 9)."""
    pr = p2 - p1
    r1 = (X - p1) @ pr / (pr @ pr)
    ra = (X - p1) - r1[:, None] * pr
    return np.linalg.norm(np.cross(ra, f), axis=1)


def robust_figure(plan: dict, dmg, tray, n: int = 4000, seed: int = 0):
    """COM ellipse and both grasp lines (top view), and the sampled torque-error histograms."""
    from matplotlib.patches import Ellipse

    from dmgplan import viz

    S = np.asarray(plan["robust"]["covariance"], float)
    mu = np.asarray(plan["com"], float)
    f = np.asarray(plan["f_com_N"], float)
    X = np.random.default_rng(seed).multivariate_normal(mu, S, size=n)
    gp = dmg.grasp_points
    pairs = {"robust targets": [plan["targets"][g]["node"] for g in ("1", "2")],
             "mean-only targets": plan["robust"]["mean_only_targets"]["nodes"]}
    colors = {"robust targets": "#2ca02c", "mean-only targets": "#d62728"}
    fig, (ax, bx) = viz.new_figure(12.0, 5.2, ncols=2)
    with viz.style():
        viz.draw_tray(ax, tray)
        w, v = np.linalg.eigh(S[:2, :2])
        ang = math.degrees(math.atan2(v[1, 1], v[0, 1]))
        ax.add_patch(Ellipse(mu[:2] * 1e3, 4e3 * math.sqrt(w[1]), 4e3 * math.sqrt(w[0]), angle=ang, fill=False,
                             color="#333333", lw=1.2, label="COM 2-sigma ellipse"))
        ax.plot(X[:300, 0] * 1e3, X[:300, 1] * 1e3, ".", ms=2, color="#999999", label="sampled COMs")
        ax.plot(*(mu[:2] * 1e3), "k+", ms=10, label="COM mean")
        hist = {}
        for name, (a, b) in pairs.items():
            p = np.array([gp[a], gp[b]]) * 1e3
            ax.plot(p[:, 0], p[:, 1], "-o", color=colors[name], lw=1.6, ms=5, label=f"{name} (nodes {a}, {b})")
            hist[name] = sampled_torque(gp[a], gp[b], X, f)
        viz.top_view(ax, "COM uncertainty and the two grasp lines")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7, frameon=False)
        top = max(float(np.quantile(h, 0.995)) for h in hist.values())
        bins = np.linspace(0, top, 50)
        for name, h in hist.items():
            bx.hist(h, bins=bins, alpha=0.55, color=colors[name],
                    label=f"{name}: rms {math.sqrt(np.mean(h ** 2)):.4f} N m, 95 % {np.quantile(h, 0.95):.4f} N m")
        bx.set_xlabel("torque error |tau_e| (N m) for sampled COMs")
        bx.set_ylabel(f"count of {n} samples")
        bx.set_title("torque error over the COM uncertainty")
        bx.legend(fontsize=7)
    return fig, {k: (math.sqrt(float(np.mean(h ** 2))), float(np.quantile(h, 0.95))) for k, h in hist.items()}


def beyond_sections(R, work: Path, figs: Path, sizes: dict, save, plan_pair_figure, tray) -> dict[str, str]:
    """Run the section's commands and draw its figures; returns the template's values."""
    from dmgplan.dmg.graph import DMG

    V: dict[str, str] = {}
    dmg = DMG.load(work / "paper_tray.dmg.json")
    S = covariance()
    base = f"balance --dmg paper_tray.dmg.json --com {COM[0]} {COM[1]} --mass {MASS}"
    cov = f"--com-cov {S[0, 0]:.6g} {S[0, 1]:.6g} {S[1, 1]:.6g}"
    V["cmd_robust"], _ = R.run(f"{base} {cov} --out robust.json")
    plan = json.loads((work / "robust.json").read_text())
    fig, sampled = robust_figure(plan, dmg, tray)
    V["fig_robust"] = save(fig, figs / "tutorial_robust.png", sizes)
    rb = plan["robust"]
    W = float(np.linalg.norm(plan["f_com_N"]))
    rows = []
    for name, key in (("start grasps", "start"), ("mean-only targets", "mean_only_targets"), ("robust targets", "targets")):
        d = rb[key]
        s = sampled.get(name)
        rows.append([name, f"{d['torque_error_rms_Nm']:.4f}", f"{d['torque_error_rms_Nm'] / W * 1e3:.1f}",
                     f"{d['torque_error_bound_Nm']:.4f}",
                     f"{s[0]:.4f} / {s[1]:.4f}" if s else "-"])
    from make_figures import table

    V["table_robust"] = table(["grasps", "rms |tau_e| (N m)", "rms offset (mm)", "95 % bound (N m)",
                               "sampled rms / 95 % (N m)"], rows)
    V["robust_rms_mm"] = f"{rb['targets']['torque_error_rms_Nm'] / W * 1e3:.1f}"
    V["mean_rms_mm"] = f"{rb['mean_only_targets']['torque_error_rms_Nm'] / W * 1e3:.1f}"

    tbase = f"balance --dmg paper_tray.dmg.json --com {TOL_COM[0]} {TOL_COM[1]} --mass {MASS}"
    V["cmd_tol_opt"], _ = R.run(f"{tbase} --out optimum.json")
    V["cmd_tol"], _ = R.run(f"{tbase} --torque-tolerance {TOLERANCE} --out tolerant.json")
    opt = json.loads((work / "optimum.json").read_text())
    tol = json.loads((work / "tolerant.json").read_text())
    start_te = opt["balance"]["before"]["torque_error_Nm"]
    V["cmd_tol_zero"], _ = R.run(f"{tbase} --torque-tolerance {math.ceil(start_te * 1000 + 1) / 1000:g} --out zero.json")
    V["cmd_tol_none"], _ = R.run(f"{base} {cov} --torque-tolerance 0.001", expect=1)
    length = [sum(p["length_m"] for p in d["paths"]) * 1e3 for d in (opt, tol)]
    V["tol_opt_mm"], V["tol_mm"] = f"{length[0]:.0f}", f"{length[1]:.0f}"
    V["tol_te"] = f"{tol['balance']['after']['torque_error_Nm']:.4f}"
    V["tol_value"] = f"{TOLERANCE:g}"
    V["fig_tolerance"] = save(plan_pair_figure([opt, tol], [f"the optimum: {length[0]:.0f} mm of sliding",
                                                            f"|tau_e| <= {TOLERANCE:g} N m: {length[1]:.0f} mm"], tray),
                              figs / "tutorial_tolerance.png", sizes)

    V["cmd_place"], _ = R.run(f"place --dmg paper_tray.dmg.json {PLACE_BOX} --out place.json")
    V["cmd_place_show"], _ = R.run("show place.json --out place.png")
    from make_figures import copy_figure

    V["fig_place"] = copy_figure(work / "place.png", figs, "tutorial_place.png", sizes)
    doc = json.loads((work / "place.json").read_text())
    V["place_counts"] = ", ".join(f"{v} {k}" for k, v in doc["counts"].items() if v)
    b = doc["best"]
    V["place_best"] = (f"({b['center'][0] * 1e3:.0f}, {b['center'][1] * 1e3:.0f}) mm, torque error "
                       f"{b['torque_error_Nm']:.4f} N m, arm forces {b['force_N'][0]:.2f} / {b['force_N'][1]:.2f} N")
    return V
