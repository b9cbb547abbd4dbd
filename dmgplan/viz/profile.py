"""The wrench-profile figure: per-arm force and torque along a plan against time, the arm limits, the
poses that exceed them, and the balance errors ``|f_e|``, ``|tau_e|``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dmgplan.errors import InputError
from dmgplan.io.documents import plan_view
from dmgplan.viz.theme import GRIPPER_COLORS, VIOLATION_COLOR, new_figure, style


# ---------------------------------------------------------------------------- wrench profile
def _moving_spans(t: np.ndarray, moving: np.ndarray) -> list[tuple[int, float, float]]:
    """(gripper, t0, t1) intervals during which each gripper moves (sample i moves from t[i-1] to t[i])."""
    spans: list[tuple[int, float, float]] = []
    for i in range(1, len(t)):
        g = int(moving[i])
        if spans and spans[-1][0] == g and spans[-1][2] == t[i - 1]:
            spans[-1] = (g, spans[-1][1], float(t[i]))
        else:
            spans.append((g, float(t[i - 1]), float(t[i])))
    return spans


def draw_profile(axes: Sequence, plan: Mapping[str, Any]) -> None:
    """Draw a plan's wrench profile on two axes against time: forces, torques.

    The top axes show each arm's force ``|f1|``, ``|f2|`` (N), the force error ``|f_e|`` and the
    payload limit; the bottom one the torque each arm carries (N m; under rigid grasps both carry
    ``tau = r_a x f_com``, WB eq. 6, which is also the torque error ``|tau_e|``) and its limit.
    Poses over a limit are marked with red crosses; the background says which gripper slides.

    Parameters
    ----------
    axes : sequence of 2 matplotlib Axes
    plan : dict
        A ``dmgplan.plan/1`` plan with ``wrench_profile``.
    """
    plan = plan_view(plan)
    wp = plan.get("wrench_profile")
    if not wp:
        raise InputError("the plan has no 'wrench_profile'; re-run 'dmgplan balance'")
    t = np.asarray(wp["t"], float)
    force = np.asarray(wp["force_N"], float).reshape(-1, 2)
    torque = np.asarray(wp["torque_Nm"], float).reshape(-1)
    fe = np.asarray(wp.get("force_error_N", np.full(len(t), np.nan)), float)
    lim = wp.get("limits", {})
    samples = plan.get("trajectory", {}).get("samples", [])
    moving = np.array([s["gripper"] for s in samples], int) if len(samples) == len(t) else np.zeros(len(t), int)
    ax_f, ax_t = axes
    for ax in axes:
        for g, t0, t1 in _moving_spans(t, moving):
            if g in GRIPPER_COLORS:
                ax.axvspan(t0, t1, color=GRIPPER_COLORS[g], alpha=0.08, lw=0, zorder=0)
    for a in (0, 1):
        ax_f.plot(t, force[:, a], "-", color=GRIPPER_COLORS[a + 1], lw=1.6, label=f"arm {a + 1}: |f{a + 1}|")
    ax_f.plot(t, fe, ":", color="#2ca02c", lw=1.4, label="force error |f_e| = |f2 - f1|")
    if "force_N" in lim:
        ax_f.axhline(lim["force_N"], color=VIOLATION_COLOR, ls="--", lw=1.0, label=f"payload limit {lim['force_N']:.2f} N")
    ax_t.plot(t, torque, "-", color="#444444", lw=1.6, label="arms 1 and 2: |tau1| = |tau2| = |tau_e| (WB eq. 6)")
    if "torque_Nm" in lim:
        ax_t.axhline(lim["torque_Nm"], color=VIOLATION_COLOR, ls="--", lw=1.0,
                     label=f"torque limit {lim['torque_Nm']:.2f} N m")
    viol = plan.get("limit_violations", [])
    if viol:
        idx = np.array([int(v["index"]) for v in viol if 0 <= int(v["index"]) < len(t)], int)
        fidx = [(i, a) for i in idx for a in (0, 1) if "force_N" in lim and force[i, a] > lim["force_N"]]
        if fidx:
            ii, aa = np.array(fidx).T
            ax_f.plot(t[ii], force[ii, aa], "x", color=VIOLATION_COLOR, ms=5, mew=1.2, zorder=5,
                      label=f"over the limit ({len(set(ii.tolist()))} poses)")
        tidx = [i for i in idx if "torque_Nm" in lim and torque[i] > lim["torque_Nm"]]
        if tidx:
            ax_t.plot(t[tidx], torque[tidx], "x", color=VIOLATION_COLOR, ms=5, mew=1.2, zorder=5,
                      label=f"over the limit ({len(tidx)} poses)")
    ax_f.set_ylabel("force per arm (N)")
    ax_t.set_ylabel("torque per arm (N m)")
    ax_t.set_xlabel("t (s)")
    for ax, top in ((ax_f, max(float(np.nanmax(force)) if force.size else 0, lim.get("force_N", 0))),
                    (ax_t, max(float(np.nanmax(torque)) if torque.size else 0, lim.get("torque_Nm", 0)))):
        ax.set_ylim(0, 1.15 * top if top > 0 else 1.0)
        if len(t) > 1 and t[-1] > t[0]:
            ax.set_xlim(float(t[0]), float(t[-1]))
    for g in (1, 2):
        if np.any(moving[1:] == g):
            ax_f.fill([], [], color=GRIPPER_COLORS[g], alpha=0.2, lw=0, label=f"gripper {g} sliding")
    # beside the axes, never over the curves (the force error runs along the bottom)
    ax_f.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    ax_t.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)


def profile_figure(plan: Mapping[str, Any], title: str | None = None, size: tuple[float, float] = (7.0, 5.6)):
    """Figure of a plan's wrench profile (see :func:`draw_profile`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plan = plan_view(plan)
    fig, axes = new_figure(*size, nrows=2, sharex=True)
    with style():
        draw_profile(axes, plan)
        fig.suptitle(title or profile_title(plan))  # over the whole figure: the legends sit beside the axes
    return fig


def profile_title(plan: Mapping[str, Any]) -> str:
    """One line: peaks and the number of poses over a limit."""
    pk = plan.get("wrench_profile", {}).get("peak", {})
    n_v = len(plan.get("limit_violations", []))
    return (f"wrench profile: peak force {max(pk.get('force_N', [0])):.2f} N, peak torque "
            f"{pk.get('torque_Nm', 0):.3f} N m, " + (f"{n_v} poses over a limit" if n_v else "within the limits"))
