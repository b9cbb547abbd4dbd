"""The walled tray's DMG build with and without the exact pre-check ("big trays").

PyBullet's walled tray is six interpenetrating boxes, four of whose walls are not exactly convex
(their quads were split into two slightly non-coplanar triangles). Before, the inside test of those
walls was a winding number and every pose past the palm probes went to FCL. Now a wall is the union
of the tetrahedra from its centre to its triangles (:mod:`dmgplan.geometry.solids`) and the
pre-check (:mod:`dmgplan.dmg.precheck`) proves most poses free or colliding before FCL.

Each mode runs in a fresh process (twice: the second is reported, the first prepares the mesh's
derived data in the cache folder) and builds the DMG once (in-process time: wall and CPU of
:func:`dmgplan.dmg.build.build_dmg`, and the process's peak memory):

- ``before``: the inside test by winding numbers and no pre-check (FCL on every pose past the
  probes), as the build was (it keeps the other changes of the same work: the gripper's mesh
  made without trimesh and FCL BVHs built only for the angles asked for, so the full "before" of
  ``benchmarks/bench_process.py`` on the old code is slower still);
- ``after``: the current build.

The last column says whether the DMG's nodes, edges and components are byte-identical to the
``before`` build's (the JSON of those arrays, compared as bytes). Usage::

    python benchmarks/bench_walled.py [--step 5] [--angle-step 5] [--tray pybullet_tray]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import textwrap

WORKER = textwrap.dedent(
    """
    import hashlib, json, math, resource, sys, time
    import numpy as np
    import dmgplan.dmg.build as build
    from dmgplan.geometry.kernels import winding_numbers
    from dmgplan.core.jsonio import dumps
    from dmgplan.model.mesh import TrayMesh
    from dmgplan.model.tray import Tray

    mode, tray, step, angle = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    if mode == "before":
        build.PoseCheck = lambda *a, **k: None  # no pre-check: FCL on every pose past the probes

        def contains(self, points):  # the winding-number inside test of the non-convex parts
            pts = np.asarray(points, dtype=float).reshape(-1, 3)
            inside = np.zeros(len(pts), dtype=bool)
            for lo, hi, planes, tri in self._solid_parts():
                sel = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1) & ~inside)
                if planes is None:
                    inside[sel] = winding_numbers(pts[sel], tri) > 0.5
                else:
                    inside[sel] = np.all(pts[sel] @ planes[0].T - planes[1] < 0.0, axis=1)
            return inside

        TrayMesh.contains = contains
    t = Tray.load(tray)
    t0, c0 = time.perf_counter(), time.process_time()
    d = build.build_dmg(t, step / 1000.0, math.radians(angle))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    doc = json.loads(dumps(d.to_dict(), indent=1, deterministic=True))
    graph = dumps({k: doc[k] for k in ("nodes", "edges", "components")}, indent=1)
    b = d.meta["build"]
    print(json.dumps({"wall_s": wall, "cpu_s": cpu, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "nodes": d.n_nodes, "edges": d.n_edges, "fcl": b["fcl_checks"],
                      "precheck": b.get("precheck_free", 0) + b.get("precheck_hit", 0),
                      "graph_sha256": hashlib.sha256(graph.encode()).hexdigest()}))
    """
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tray", default="pybullet_tray")
    ap.add_argument("--step", type=float, default=5.0, help="mm")
    ap.add_argument("--angle-step", type=float, default=5.0, help="deg")
    args = ap.parse_args()
    rows = {}
    env = {**os.environ, "DMGPLAN_DETERMINISTIC": "1"}
    for mode in ("before", "after"):
        # the first run of a mode prepares what it derives from the mesh once (kept in the cache
        # folder for later processes): report the second
        for _ in range(2):
            out = subprocess.run([sys.executable, "-c", WORKER, mode, args.tray, str(args.step), str(args.angle_step)],
                                 check=True, capture_output=True, text=True, env=env)
        rows[mode] = json.loads(out.stdout.strip().splitlines()[-1])
    load = os.getloadavg()
    print(f"`{args.tray}` {args.step:g} mm / {args.angle_step:g} deg, in-process build; {os.cpu_count()} cores, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}.")
    print()
    print("| mode | build wall | build CPU | peak memory | nodes | edges | decided by the pre-check | FCL calls | graph identical |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    ref = rows["before"]["graph_sha256"]
    for mode, r in rows.items():
        print(f"| {mode} | {r['wall_s']:.2f} s | {r['cpu_s']:.2f} s | {r['peak_mb']:.0f} MB | {r['nodes']} | {r['edges']} | "
              f"{r['precheck']} | {r['fcl']} | {'yes' if r['graph_sha256'] == ref else 'NO'} |")
    print()
    print(f"sha256 of the nodes, edges and components (JSON): {ref}")


if __name__ == "__main__":
    main()
