"""Figures of the documents without a figure of their own: a COM estimate and a batch of plans.

- :func:`estimate_figure`: a ``dmgplan.estimate/1`` document: the tray from above with the
  estimated COM and its 2-sigma ellipse (WB eq. 12-14's covariance, x-y block), and, when the
  document holds its per-sample series, the estimate of x, y, z against time with its 2-sigma band;
- :func:`batch_figure`: a JSON lines batch (``balance --com-file``): small multiples, one top view
  per plan (COM, starts, targets, paths; rows that failed say why), at most :data:`MAX_PANELS`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dmgplan.viz.theme import new_figure, style
from dmgplan.viz.tray import draw_tray, top_view

MAX_PANELS = 36
"""Plans drawn on one batch sheet (the first ones; the title says how many were left out)."""


def _ellipse_xy(cov: np.ndarray, k: float = 2.0, n: int = 73) -> np.ndarray:
    """Points (n, 2) of the k-sigma ellipse of the x-y block of a (3, 3) covariance (m^2), about 0."""
    w, v = np.linalg.eigh(np.asarray(cov, float)[:2, :2])
    a = np.linspace(0.0, 2.0 * math.pi, n)
    return (v @ (np.sqrt(np.maximum(w, 0.0))[:, None] * np.vstack([np.cos(a), np.sin(a)]))).T * k


def estimate_figure(doc: dict[str, Any], tray=None):
    """Figure of a COM estimate (mm): top view with the 2-sigma ellipse, and the series when present."""
    samples = doc.get("samples")
    fig, axes = new_figure(7.0, 9.0 if samples else 6.0, 2 if samples else 1, 1)
    top = axes[0] if samples else axes
    p = np.asarray(doc["p_com"], float)
    with style():
        if tray is not None:
            draw_tray(top, tray)
        e = (_ellipse_xy(np.asarray(doc["covariance"], float)) + p[:2]) * 1e3
        top.fill(e[:, 0], e[:, 1], alpha=0.25, color="C0", label="2-sigma ellipse (x-y)")
        top.plot(p[0] * 1e3, p[1] * 1e3, "*", ms=13, color="black", mec="white",
                 label=f"estimated COM ({p[0] * 1e3:.1f}, {p[1] * 1e3:.1f}) mm")
        prior = np.asarray((doc.get("prior") or {}).get("mean", [np.nan] * 3), float)
        if np.all(np.isfinite(prior[:2])):
            top.plot(prior[0] * 1e3, prior[1] * 1e3, "x", color="gray", label="prior")
        top.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
        top_view(top, f"COM estimate from {doc.get('log', '?')}: {doc.get('n_samples', '?')} samples, "
                      f"total {doc['mass']['total_kg']:.3f} kg")
        if samples:
            _series(axes[1], samples)
    return fig


def _series(ax, samples: dict[str, Any]) -> None:
    """x, y, z of the estimate (mm) against time, each with its 2-sigma band clipped to the plot."""
    t = np.asarray(samples["t"], float)
    m = np.asarray(samples["estimate"], float) * 1e3
    s = np.asarray(samples["std"], float) * 1e3
    lo, hi = np.percentile(m, [1, 99])
    pad = max(hi - lo, 1.0)
    for i, name in enumerate("xyz"):
        ax.plot(t, m[:, i], lw=1.2, color=f"C{i}", label=f"{name}")
        ax.fill_between(t, np.maximum(m[:, i] - 2 * s[:, i], lo - pad), np.minimum(m[:, i] + 2 * s[:, i], hi + pad),
                        color=f"C{i}", alpha=0.12, lw=0)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("estimate (mm), 2-sigma band")
    ax.legend(loc="upper right", ncol=3, fontsize=8)


def batch_figure(docs: list[dict[str, Any]], tray=None, source: str = "batch"):
    """Small multiples of a batch's plans (top views, mm); a failed row's panel gives its error."""
    from dmgplan.viz.plan import draw_plan

    shown = docs[:MAX_PANELS]
    cols = min(6, max(1, math.ceil(math.sqrt(len(shown)))))
    rows = max(1, math.ceil(len(shown) / cols))
    fig, axes = new_figure(2.4 * cols, 2.2 * rows + 0.6, rows, cols)
    flat = np.atleast_1d(axes).ravel()
    with style():
        for ax, doc in zip(flat, shown):
            row = doc.get("row", "?")
            if "error" in doc or "targets" not in doc:
                ax.text(0.5, 0.5, f"row {row}: {str(doc.get('error', 'no plan'))[:60]}", ha="center", va="center",
                        wrap=True, fontsize=6, transform=ax.transAxes)
                ax.set_axis_off()
                continue
            draw_plan(ax, doc, tray, footprints=False, legend=False, show_regions=False)
            a = doc["balance"]["after"]
            ax.set_title(f"row {row}: |tau_e| {a['torque_error_Nm']:.3f} N m", fontsize=7)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=5)
        for ax in flat[len(shown):]:
            ax.set_axis_off()
        more = f" (the first {len(shown)} of {len(docs)})" if len(docs) > len(shown) else ""
        fig.suptitle(f"{source}: {len(docs)} plans{more}; star: COM, circles: starts, squares: targets", fontsize=8)
    return fig
