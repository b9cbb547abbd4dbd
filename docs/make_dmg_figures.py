"""Regenerate the curved-surface DMG figures of docs/dmg.md (docs/figures/dmg_*.png).

The three test objects of tests/dmg/test_curved.py, made with ``trimesh.creation`` (mm) and built with
the bundled YuMi gripper at 5 mm / 5 deg: a round plate (cylinder r 150, h 6, 96 sections), a thick
disc (r 20, h 20) and a 40 mm sphere. Each figure has a top view drawn by :mod:`dmgplan.viz`
(nodes coloured by component, arcs as fans) and a side view (x-z) of the nodes and edges. The
numbers printed are those in the table of docs/dmg.md. Usage::

    python docs/make_dmg_figures.py               # writes docs/figures/dmg_{round_plate,thick_disc,sphere}.png
    python docs/make_dmg_figures.py --out /tmp/f
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

SHAPES = {
    "round_plate": "round plate, r 150 mm, h 6 mm, 96 sections",
    "thick_disc": "thick disc, r 20 mm, h 20 mm, 96 sections",
    "sphere": "sphere, 40 mm diameter (icosphere, 1280 faces)",
}


def make_mesh(name: str):
    """The test object ``name`` (mm), resting on z = 0."""
    import trimesh

    if name == "round_plate":
        m = trimesh.creation.cylinder(radius=150.0, height=6.0, sections=96)
    elif name == "thick_disc":
        m = trimesh.creation.cylinder(radius=20.0, height=20.0, sections=96)
    else:
        m = trimesh.creation.icosphere(subdivisions=3, radius=20.0)
    m.apply_translation([0.0, 0.0, -m.bounds[0][2]])
    return m


def tray_for(name: str, folder: Path):
    """A tray config around the object (two halves along x as grasp regions), loaded."""
    import yaml

    from dmgplan.model.tray import Tray

    m = make_mesh(name)
    m.export(folder / f"{name}.stl")
    (x0, y0, _), (x1, y1, _) = m.bounds.tolist()
    cfg = {"name": name, "mesh": str(folder / f"{name}.stl"), "units": "mm", "mass": 0.1, "gripper": "yumi",
           "regions": {1: {"rect": [x0, y0, (x0 + x1) / 2, y1]}, 2: {"rect": [(x0 + x1) / 2, y0, x1, y1]}},
           "start": {1: [x0 + 5, 0.0], 2: [x1 - 5, 0.0]}, "limits": {"payload_kg": 0.5, "torque": 0.3},
           "dmg": {"step_mm": 5, "angle_step_deg": 5}}
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    return Tray.load(folder / f"{name}.yaml")


def figure(name: str, tray, dmg):
    """Top view (dmgplan.viz) and side view (x-z) of a DMG."""
    import numpy as np
    from matplotlib.collections import LineCollection

    from dmgplan import viz

    fig, (top, side) = viz.new_figure(9.0, 4.6, ncols=2)
    with viz.style():
        viz.draw_tray(top, tray)
        viz.draw_dmg(top, dmg)
        viz.top_view(top, "top view")
        top.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1, frameon=False, fontsize=7)
        m = tray.mesh.mesh
        v = np.asarray(m.vertices) * 1e3
        side.add_collection(LineCollection(v[m.edges_unique][:, :, [0, 2]], colors="#d0d0d0", linewidths=0.3))
        colors = {int(c): viz.COMPONENT_COLORS[k % len(viz.COMPONENT_COLORS)] for k, c in enumerate(np.unique(dmg.component))}
        p = dmg.positions * 1e3
        side.add_collection(LineCollection(p[dmg.edges][:, :, [0, 2]], colors="#555555", linewidths=0.4, alpha=0.6))
        side.scatter(p[:, 0], p[:, 2], s=6, c=[colors[int(c)] for c in dmg.component], zorder=3, linewidths=0)
        side.set_aspect("equal", adjustable="datalim")
        side.set_xlabel("x (mm)")
        side.set_ylabel("z (mm)")
        side.set_title("side view (mesh edges grey)")
        side.autoscale_view()
        fig.suptitle(f"{SHAPES[name]}: {dmg.n_nodes} nodes, {dmg.n_edges} edges, {dmg.n_components()} component(s)")
    return fig


def table_row(name: str, tray, dmg) -> str:
    """The row of docs/dmg.md's table of the object ``name``: faces, nodes, edges, components and, per
    component, its nodes, mean normal and pinch widths."""
    parts = []
    for c in sorted(set(dmg.component.tolist())):
        sel = dmg.component == c
        n = dmg.normals[sel].mean(axis=0)
        w = dmg.widths[sel] * 1e3
        parts.append(f"{int(sel.sum())}, ({n[0]:+.2f}, {n[1]:+.2f}, {n[2]:+.2f}), {w.min():.2f}-{w.max():.2f} mm")
    return (f"| {SHAPES[name]} | {len(tray.mesh.mesh.faces)} | {dmg.n_nodes} | {dmg.n_edges} | "
            f"{dmg.n_components()} | {'; '.join(parts)} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "figures", help="folder of the PNGs (default docs/figures)")
    args = ap.parse_args(argv)

    from dmgplan import viz
    from dmgplan.dmg.build import build_dmg

    args.out.mkdir(parents=True, exist_ok=True)
    print("| object | faces | nodes | edges | components | per component: nodes, mean normal, pinch width |")
    print("|---|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in SHAPES:
            tray = tray_for(name, Path(tmp))
            dmg = build_dmg(tray, 0.005, math.radians(5))
            viz.save_png(figure(name, tray, dmg), args.out / f"dmg_{name}.png")
            print(table_row(name, tray, dmg), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
