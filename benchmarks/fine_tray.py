"""A finely tessellated, perturbed copy of the paper tray (about 100,000 triangles), as a scan or a CAD
export would give it: for the build benchmarks and the tests, never committed.

The 300 x 200 x 5 mm plate of ``trays/paper_tray.yaml`` (x -136..164, y -100..100, z 0..5 mm) is cut
into a grid of small quads on each of its six faces (the grids of two faces agree along their
shared edge, so the surface is closed), each quad split into two triangles. Every vertex inside a
face is then moved at random within the face (up to 0.15 of a grid step: no triangle folds over), and optionally off it
by a ``normal_noise`` (mm, default none): the same solid, with 8,000 times the triangles. It is
written as a binary STL in millimetres with a tray config beside it that is the paper tray's with
this mesh.

    python benchmarks/fine_tray.py /tmp/fine     # writes /tmp/fine/fine_tray.stl and fine_tray.yaml
"""

from __future__ import annotations

import argparse
import struct
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
LO = np.array([-136.0, -100.0, 0.0])
HI = np.array([164.0, 100.0, 5.0])


def fine_box_triangles(n=(200, 120, 4), lo=LO, hi=HI, seed: int = 0, normal_noise: float = 0.0) -> np.ndarray:
    """Outward triangles (T, 3, 3) of the box ``lo..hi`` with ``n`` grid steps along x, y, z, perturbed.

    T = 4 (nx ny + ny nz + nz nx): 101,120 for the default ``n``.
    """
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    lines = [np.linspace(lo[a], hi[a], n[a] + 1) for a in range(3)]
    tris = []
    for a in range(3):  # the faces normal to axis a, at lo[a] (facing -a) and hi[a] (facing +a)
        b, c = (a + 1) % 3, (a + 2) % 3  # (b, c, a) is right-handed
        B, C = np.meshgrid(lines[b], lines[c], indexing="ij")
        inner = np.zeros(B.shape, dtype=bool)
        inner[1:-1, 1:-1] = True
        for side, level in ((-1.0, lo[a]), (1.0, hi[a])):
            Bp, Cp = B.copy(), C.copy()
            step_b, step_c = (hi[b] - lo[b]) / n[b], (hi[c] - lo[c]) / n[c]
            Bp[inner] += rng.uniform(-0.15, 0.15, inner.sum()) * step_b
            Cp[inner] += rng.uniform(-0.15, 0.15, inner.sum()) * step_c
            A = np.full(B.shape, level)
            A[inner] += rng.normal(scale=normal_noise, size=inner.sum())
            P = np.zeros(B.shape + (3,))
            P[..., a], P[..., b], P[..., c] = A, Bp, Cp
            p00, p10, p11, p01 = P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]
            quads = [np.stack([p00, p10, p11], axis=-2), np.stack([p00, p11, p01], axis=-2)]
            t = np.concatenate([q.reshape(-1, 3, 3) for q in quads])
            if side < 0:
                t = t[:, [0, 2, 1]]
            tris.append(t)
    return np.concatenate(tris)


def write_stl(path: Path, triangles: np.ndarray) -> None:
    """A binary STL of the triangles (float32 coordinates, as the bundled meshes)."""
    t = np.asarray(triangles, dtype=np.float32)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    rec = np.zeros(len(t), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"], rec["v"] = n, t
    path.write_bytes(b"fine paper tray".ljust(80, b" ") + struct.pack("<I", len(t)) + rec.tobytes())


def write_fine_tray(folder, n=(200, 120, 4), seed: int = 0, normal_noise: float = 0.0) -> Path:
    """Write ``fine_tray.stl`` and ``fine_tray.yaml`` (the paper tray's config with this mesh) into
    ``folder``; returns the config's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_stl(folder / "fine_tray.stl", fine_box_triangles(n, seed=seed, normal_noise=normal_noise))
    cfg = (ROOT / "trays" / "paper_tray.yaml").read_text()
    cfg = cfg.replace("name: paper_tray", "name: fine_tray").replace("mesh: meshes/dmg_tray.stl", "mesh: fine_tray.stl")
    (folder / "fine_tray.yaml").write_text(cfg)
    return folder / "fine_tray.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--steps", type=int, nargs=3, default=(200, 120, 4), help="grid steps along x, y, z")
    args = ap.parse_args()
    path = write_fine_tray(args.folder, tuple(args.steps))
    print(path)


if __name__ == "__main__":
    main()
