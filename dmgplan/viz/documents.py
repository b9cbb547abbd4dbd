"""Figures of the documents that are not a tray's top view: a path, joint trajectories, a verify report
and a force-torque log.

- a path (``dmgplan.path/1``, ``dmgplan path``): its contact points in a top view (mm) over the
  tray when it is known, numbered at the start and the goal, the obstacle boxes it went around and
  the penalised steps in red;
- joint trajectories (``dmgplan.joints/1``, ``dmgplan joints``): each arm's joint angles (deg)
  against time, the arm's joint limits as a band per joint when they are recorded;
- a verify report (``dmgplan.verify/1``, ``dmgplan verify``): one row per check, passed or
  failed, with its detail;
- a force-torque log (CSV, ``dmgplan simulate`` or a sensor's): the force (N) and torque (N m)
  of each arm against time.

Every figure names its units on its axes. matplotlib is imported inside the functions only.
"""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np

from dmgplan.viz.theme import GRIPPER_COLORS, new_figure
from dmgplan.viz.tray import draw_tray, top_view

AXIS_COLORS = ("#1f77b4", "#2ca02c", "#9467bd")
"""Colours of the x, y, z components of a force or a torque."""


def path_figure(doc: dict[str, Any], tray=None, size: tuple[float, float] = (7.0, 5.6)):
    """Figure of a path document: its contact points (mm, tray frame) in a top view.

    Parameters
    ----------
    doc : dict
        A ``dmgplan.path/1`` document: ``positions`` (N, 3) m, ``nodes`` (N,), ``edges``,
        ``obstacles`` (boxes with ``center`` and ``size``, m), ``length_m``.
    tray : Tray, optional
        Drawn below the path when known.
    """
    from matplotlib.patches import Rectangle

    fig, ax = new_figure(*size)
    if tray is not None:
        draw_tray(ax, tray)
    p = np.asarray(doc["positions"], float).reshape(-1, 3) * 1e3
    ax.plot(p[:, 0], p[:, 1], "-", color=GRIPPER_COLORS[1], lw=1.6, zorder=3, label="path (contact points)")
    ax.plot(p[:, 0], p[:, 1], "o", color=GRIPPER_COLORS[1], ms=3, zorder=4)
    for k, e in enumerate(doc.get("edges", [])):
        if e.get("penalised_by"):
            ax.plot(p[k:k + 2, 0], p[k:k + 2, 1], "-", color="#d62728", lw=2.4, zorder=4,
                    label="step through an obstacle (penalised)" if k == next(
                        i for i, x in enumerate(doc["edges"]) if x.get("penalised_by")) else None)
    ax.plot(*p[0, :2], "s", color="#000000", ms=8, zorder=5, label=f"start: node {doc['nodes'][0]}")
    ax.plot(*p[-1, :2], "*", color="#000000", ms=12, zorder=5, label=f"goal: node {doc['nodes'][-1]}")
    for i, ob in enumerate(doc.get("obstacles", [])):
        c, s = ob.get("center"), ob.get("size")
        if c is None or s is None:
            continue
        c, s = np.asarray(c, float) * 1e3, np.asarray(s, float) * 1e3
        ax.add_patch(Rectangle((c[0] - s[0] / 2, c[1] - s[1] / 2), s[0], s[1], facecolor="#999999", alpha=0.6,
                               edgecolor="#333333", zorder=2, label="obstacle box" if i == 0 else None))
    top_view(ax, f"path {doc['nodes'][0]} -> {doc['nodes'][-1]}: {doc.get('steps', len(p) - 1)} steps, "
                 f"{float(doc.get('length_m', 0.0)) * 1e3:.1f} mm")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=7, frameon=False)
    return fig


def joints_figure(doc: dict[str, Any], size: tuple[float, float] = (8.0, 6.0)):
    """Figure of a joints document: each arm's joint angles (deg) against time (s), one panel per arm.

    Parameters
    ----------
    doc : dict
        A ``dmgplan.joints/1`` document: ``samples`` (``t`` s, ``q1``/``q2`` rad), ``robot``
        (``name``, ``joints`` and ``limits`` per gripper ``"1"``/``"2"``).
    """
    fig, axes = new_figure(*size, nrows=2, sharex=True)
    samples = doc["samples"]
    t = np.array([s["t"] for s in samples], float)
    robot = doc.get("robot", {})
    for k, ax in zip((1, 2), axes):
        q = np.degrees(np.array([s[f"q{k}"] for s in samples], float).reshape(len(samples), -1))
        names = (robot.get("joints") or {}).get(str(k)) or [f"joint {j + 1}" for j in range(q.shape[1])]
        lim = (robot.get("limits") or {}).get(str(k)) or {}
        colors = [f"C{j % 10}" for j in range(q.shape[1])]
        for j in range(q.shape[1]):
            ax.plot(t, q[:, j], color=colors[j], lw=1.2, label=names[j] if j < len(names) else f"joint {j + 1}")
            lo, hi = (lim.get(b) for b in ("lower", "upper"))
            if lo is not None and hi is not None and j < len(lo):
                ax.axhline(np.degrees(lo[j]), color=colors[j], lw=0.6, ls=":")
                ax.axhline(np.degrees(hi[j]), color=colors[j], lw=0.6, ls=":")
        ax.set_ylabel(f"gripper {k}'s arm: angle (deg)")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=6.5, frameon=False)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"{robot.get('name', 'robot')} joint trajectories: {len(t)} samples, "
                      f"{(t[-1] - t[0]) if len(t) else 0.0:.2f} s (dotted: joint limits)")
    return fig


def verify_figure(doc: dict[str, Any], width: float = 9.0):
    """Figure of a verify report: one row per check (passed in green, failed in red) with its detail."""
    checks = doc.get("checks") or {}
    rows = []
    for name, c in checks.items():
        detail = textwrap.wrap(str(c.get("detail", "")), 110) or [""]
        rows.append((name, bool(c.get("ok")), detail))
    n_lines = sum(len(d) for _, _, d in rows) + len(rows)
    fig, ax = new_figure(width, 0.9 + 0.17 * n_lines)
    ax.axis("off")
    ax.set_xlim(0, 1)
    ax.set_ylim(n_lines + 0.5, -0.5)
    y = 0.0
    for name, ok, detail in rows:
        color = "#2ca02c" if ok else "#d62728"
        ax.text(0.0, y, ("pass  " if ok else "FAIL  ") + name, color=color, fontsize=8, fontweight="bold", va="center")
        for line in detail:
            y += 1
            ax.text(0.03, y, line, fontsize=7, va="center", color="#333333")
        y += 1
    bad = [n for n, ok, _ in rows if not ok]
    ax.set_title(f"verify ({doc.get('kind', 'plan')}, DMG {doc.get('dmg_identity', '?')}): "
                 + ("every check holds" if not bad else f"{len(bad)} of {len(rows)} checks FAILED"),
                 color="#2ca02c" if not bad else "#d62728", loc="left")
    return fig


def log_figure(log, size: tuple[float, float] = (8.0, 6.0)):
    """Figure of a force-torque log: each arm's force (N) and torque (N m) components against time (s).

    Parameters
    ----------
    log : dmgplan.estimation.ftlog.FtLog
    """
    fig, axes = new_figure(*size, nrows=2, ncols=2, sharex=True)
    for col, k in enumerate((1, 2)):
        for row, (what, unit) in enumerate((("f", "N"), ("tau", "N m"))):
            ax = axes[row, col]
            v = np.asarray(getattr(log, f"{what}{k}"), float)
            for j, axis in enumerate("xyz"):
                ax.plot(log.t, v[:, j], color=AXIS_COLORS[j], lw=0.9, label=f"{what}{k}{axis}")
            ax.set_ylabel(f"{'force' if what == 'f' else 'torque'} on gripper {k} ({unit})")
            ax.legend(loc="upper right", fontsize=6.5, ncol=3)
        axes[1, col].set_xlabel("time (s)")
    fig.suptitle(f"force-torque log {log.source}: {len(log.t)} samples, "
                 f"{(log.t[-1] - log.t[0]) if len(log.t) else 0.0:.2f} s (the tray's wrench on each gripper, tray frame)",
                 fontsize=9)
    return fig
