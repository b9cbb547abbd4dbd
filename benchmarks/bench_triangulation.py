"""Benchmark: the paper tray's DMG for differently triangulated copies of its mesh (a table, not a test).

The bundled ``dmg_tray.stl`` (12 triangles, mm) is re-written with trimesh in a scratch folder as a
lab's export could produce it: subdivided three times (768 triangles, watertight), the same with
every triangle's vertices split as an OBJ (seams), irregularly re-triangulated
(``trimesh.remesh.subdivide_to_size``, edges <= 17 mm), the subdivided faces randomly moved inside
their own planes, and a PLY copy. Each is built at 5 mm / 5 deg in a fresh Python process (so no
cache or warm-up is shared), in ``--repeat`` rounds over all the copies (so that a change of the
machine's load hits every row alike); the table gives the triangle count after loading,
nodes, edges, components, the nodes matching the bundled mesh's DMG (same position within 0.1 mm
and same arc) and the median build time (:func:`dmgplan.dmg.build.build_dmg` only), wall-clock and
CPU time of the process (on a shared machine the CPU time is the steadier one), the CPU time also as
a ratio to the 12-triangle mesh. Run::

    python benchmarks/bench_triangulation.py            # markdown table on stdout
    python benchmarks/bench_triangulation.py --repeat 9

Target: every row within 1 % of 1244 nodes, one component, build within 1.5x.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

BOUNDS_MM = np.array([[-136.0, -100.0, 0.0], [164.0, 100.0, 5.0]])


def write_variants(folder: Path) -> dict[str, Path]:
    """Write the mesh variants; returns {row label: tray config path}."""
    import trimesh
    import yaml

    from dmgplan.model.reader import bundled_dir

    src = bundled_dir() / "meshes" / "dmg_tray.stl"
    base = trimesh.load(src, process=True)
    sub = base.subdivide().subdivide().subdivide()
    tri = sub.triangles.reshape(-1, 3)
    split = trimesh.Trimesh(tri, np.arange(len(tri)).reshape(-1, 3), process=False)
    v, f = trimesh.remesh.subdivide_to_size(base.vertices, base.faces, max_edge=17.0)
    irregular = trimesh.Trimesh(v, f, process=False)
    rng = np.random.default_rng(2)
    pv = sub.vertices.copy()
    fixed = np.isclose(pv[:, None, :], BOUNDS_MM[None]).any(axis=1)
    e = sub.edges_unique
    length = np.linalg.norm(pv[e[:, 0]] - pv[e[:, 1]], axis=1)
    shortest = np.full(len(pv), np.inf)
    np.minimum.at(shortest, e[:, 0], length)
    np.minimum.at(shortest, e[:, 1], length)
    pv = np.where(fixed, pv, pv + rng.uniform(-0.2, 0.2, pv.shape) * shortest[:, None])
    perturbed = trimesh.Trimesh(pv, sub.faces[rng.permutation(len(sub.faces))], process=False)
    meshes = {
        "bundled `dmg_tray.stl` (12 triangles)": ("bundled.stl", base),
        "subdivided 3 times (768 triangles, watertight)": ("subdivided.stl", sub),
        "the same with split vertices, as OBJ (seams)": ("split.obj", split),
        "re-triangulated irregularly (`subdivide_to_size`, edges <= 17 mm)": ("irregular.stl", irregular),
        "subdivided, vertices moved at random in their face planes": ("perturbed.stl", perturbed),
        "PLY copy": ("copy.ply", base),
    }
    cfg = yaml.safe_load((bundled_dir() / "paper_tray.yaml").read_text())
    out = {}
    for label, (name, mesh) in meshes.items():
        mesh.export(folder / name)
        cfg["mesh"] = str(folder / name)
        (folder / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
        out[label] = folder / f"{name}.yaml"
    return out


WORKER = textwrap.dedent(
    """
    import json, math, statistics, sys, time
    import numpy as np
    from scipy.spatial import cKDTree
    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray

    cfg, ref, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
    t = Tray.load(cfg)
    times, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        d = build_dmg(t, 0.005, math.radians(5))
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    r = np.load(ref)
    hits = cKDTree(d.positions).query_ball_point(r["positions"], 1e-4)
    def same(a, b):
        return abs((a - b + math.pi) % (2 * math.pi) - math.pi) < 1e-6
    match = sum(any(same(d.arc_start[j], s) and same(d.arc_end[j], e) for j in h)
                for h, s, e in zip(hits, r["arc_start"], r["arc_end"]))
    print(json.dumps({"faces": len(t.mesh.mesh.faces), "nodes": d.n_nodes, "edges": d.n_edges,
                      "components": d.n_components(), "time_s": statistics.median(times),
                      "cpu_s": statistics.median(cpu),
                      "matched": match / len(r["positions"])}))
    """
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="DMG of differently triangulated copies of the paper tray")
    ap.add_argument("--repeat", type=int, default=5, help="rounds (one build per row each, median reported); default 5")
    args = ap.parse_args(argv)

    import math

    import trimesh

    import dmgplan
    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray

    print(f"dmgplan {dmgplan.__version__}, Python {platform.python_version()}, numpy {np.__version__}, "
          f"trimesh {trimesh.__version__}, {platform.machine()}, {os.cpu_count()} CPU(s); 5 mm / 5 deg\n")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ref = build_dmg(Tray.load("paper_tray"), 0.005, math.radians(5))
        np.savez(folder / "ref.npz", positions=ref.positions, arc_start=ref.arc_start, arc_end=ref.arc_end)
        print("| mesh | triangles | nodes | edges | components | nodes as the bundled DMG | build (wall) | build (CPU) "
              "| CPU vs 12 triangles |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        rows = write_variants(folder)
        runs: dict[str, list[dict]] = {label: [] for label in rows}
        # rounds over all the variants, so that a change of the machine's load hits every row alike
        for _ in range(args.repeat):
            for label, cfg in rows.items():
                p = subprocess.run([sys.executable, "-c", WORKER, str(cfg), str(folder / "ref.npz"), "1"],
                                   capture_output=True, text=True, timeout=3600)
                if p.returncode != 0:
                    raise RuntimeError(f"{label} failed:\n{p.stderr}")
                runs[label].append(json.loads(p.stdout.strip().splitlines()[-1]))
        base_time = None
        for label, rs in runs.items():
            r = rs[0]
            t = statistics.median(x["time_s"] for x in rs)
            c = statistics.median(x["cpu_s"] for x in rs)
            base_time = base_time or c
            print(f"| {label} | {r['faces']} | {r['nodes']} | {r['edges']} | {r['components']} | "
                  f"{100 * r['matched']:.1f} % | {t:.2f} s | {c:.2f} s | {c / base_time:.2f}x |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
