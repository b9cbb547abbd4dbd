"""Loading tray meshes (STL, OBJ, PLY, OFF) with explicit units, and repairing them.

Mesh files carry no unit. :func:`load_mesh` takes ``units`` (``mm``, ``m``, ``cm``, ``in``) and an
extra ``scale``; without units a mesh whose extents exceed 5 m or stay under 5 mm is rejected (pass
``units``), otherwise metres are assumed with a warning. Textured OBJ files load without Pillow
(materials are skipped). Repairs (merged vertices, removed degenerate or duplicate faces, fixed
winding) are logged on the ``dmgplan`` logger and listed in :attr:`TrayMesh.repairs`; a mesh that
cannot be used (empty, no faces, NaN vertices, zero thickness) raises :class:`MeshError`.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from dmgplan.errors import MeshError
from dmgplan.geometry.kernels import winding_numbers
from dmgplan.model.reader import UNIT_SCALE
from dmgplan.model.topology import mesh_defects, weld_tolerance, weld_vertices

LOG = logging.getLogger("dmgplan")

SUPPORTED = {".stl", ".obj", ".ply", ".off"}


@dataclass
class TrayMesh:
    """A tray mesh in metres in the tray frame, with its provenance and repair report.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        Vertices in metres (tray frame).
    source : Path
    units : str or None
        Declared unit of the file (None: not given, metres assumed).
    scale : float
        Extra scale applied after the unit.
    sha256 : str
        Hash of the file's bytes.
    repairs : list of str
        What was repaired on load.
    parts : int
        Number of connected parts.
    closed : bool
        True when every part is watertight (inside tests and volumes are meaningful).
    defects : dict
        :func:`dmgplan.model.topology.mesh_defects` after welding and repair: holes, open edges,
        self-intersections (the mesh is used as it is; see :meth:`defect_summary`).
    """

    mesh: trimesh.Trimesh
    source: Path
    units: str | None
    scale: float
    sha256: str
    repairs: list[str] = field(default_factory=list)
    parts: int = 1
    closed: bool = True
    defects: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """Objects derived from the mesh once and reused (e.g. its FCL collision object)."""
    _hull_cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __getstate__(self) -> dict:
        """Pickle without the derived caches (FCL objects cannot be pickled; they are rebuilt on use)."""
        state = {k: v for k, v in self.__dict__.items() if not k.startswith("_")}
        state["derived"] = {}
        return state

    @property
    def triangles(self) -> np.ndarray:
        """Triangle vertices (m), shape (F, 3, 3)."""
        return self.mesh.triangles

    @property
    def bounds(self) -> np.ndarray:
        """``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` (m)."""
        return self.mesh.bounds

    def contains(self, points) -> np.ndarray:
        """Inside test for points (m), shape (N, 3) -> (N,) bool (union of closed parts).

        Each part is tested only for the points in its bounding box: a convex part by its face
        planes, any other by its winding number (> 0.5 is inside).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        inside = np.zeros(len(pts), dtype=bool)
        for k in range(len(self._solid_parts())):
            todo = np.flatnonzero(~inside)
            if len(todo) == 0:
                break
            inside[todo] = self._part_contains(k, pts[todo])
        return inside

    def _part_contains(self, k: int, pts: np.ndarray, nearly_convex: bool = False) -> np.ndarray:
        """Inside test of part k (same order as ``mesh.split``) for points (N, 3).

        With ``nearly_convex``, a part within 2 % of the volume of its convex hull (a thin box whose
        quads were split into slightly non-coplanar triangles) is tested against the hull's planes
        (for integration, where that difference is negligible; not for collision probes).
        """
        lo, hi, planes, tri = self._solid_parts()[k]
        if planes is None and nearly_convex:
            planes = self._hull_planes(k)
        out = np.zeros(len(pts), dtype=bool)
        sel = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1))
        if len(sel):
            q = pts[sel]
            if planes is not None:
                n, d = planes
                out[sel] = np.all(q @ n.T - d < 0.0, axis=1)
            else:
                out[sel] = winding_numbers(q, tri) > 0.5
        return out

    def _hull_planes(self, k: int):
        """Face planes of part k's convex hull if the part is within 2 % of its volume, else None."""
        cache = self._hull_cache
        if k not in cache:
            part = self.mesh.split(only_watertight=False)[k]
            hull = part.convex_hull
            n = np.asarray(hull.face_normals)
            d = np.einsum("ij,ij->i", n, hull.triangles[:, 0])
            close = part.is_watertight and abs(hull.volume - part.volume) <= 2e-2 * hull.volume
            cache[k] = (n, d) if close else None
        return cache[k]

    def _solid_parts(self):
        """Per part: AABB, face planes (normals (F, 3), offsets (F,)) if convex else None, triangles."""
        if getattr(self, "_parts_cache", None) is None:
            parts = []
            for b in self.mesh.split(only_watertight=False):
                planes = None
                n = np.asarray(b.face_normals)
                d = np.einsum("ij,ij->i", n, b.triangles[:, 0])
                # convex (within 1e-6 of its size): every vertex on the inner side of every face plane
                # (of every distinct plane: a finely tessellated box has six)
                size = float(np.max(b.extents))
                tol = 1e-6 * size
                if b.is_watertight:
                    n, d = _distinct_planes(n, d, tol, size)
                    if np.all(np.asarray(b.vertices) @ n.T - d <= 8 * tol):
                        planes = (n, d)
                parts.append((b.bounds[0], b.bounds[1], planes, np.asarray(b.triangles)))
            self._parts_cache = parts
        return self._parts_cache

    def collision_triangles(self) -> np.ndarray:
        """Triangles (m) of the surface used for collision checks, shape (C, 3, 3).

        A convex part (see :meth:`contains`) is replaced by the polytope of its distinct face
        planes: the same surface (within a few 1e-6 of its size) whatever its tessellation, with as
        few triangles as its shape needs (12 for a box subdivided into 768, or with jittered
        vertices). Other parts keep their own triangles.
        """
        if "collision_triangles" not in self.derived:
            tris = []
            for _lo, _hi, planes, tri in self._solid_parts():
                tris.append(tri if planes is None else _polytope_triangles(*planes, tri.reshape(-1, 3).mean(axis=0)))
            self.derived["collision_triangles"] = np.concatenate(tris)
        return self.derived["collision_triangles"]

    def center_of_mass(self, resolution: int = 32) -> np.ndarray:
        """Centre of mass (m) of the solid, uniform density, shape (3,).

        Closed parts use trimesh's exact mass properties. Overlapping parts (interpenetrating boxes
        of a modelled tray) would count their shared volume twice, so the sum is corrected by
        ``-(w - 1)`` where ``w`` is the number of parts containing a point, integrated on a grid of
        ``resolution`` cells per side over each pairwise overlap of the parts' bounding boxes only
        (a fine grid where it matters). An open mesh falls back to the centre of its bounds.
        """
        parts = self.mesh.split(only_watertight=False)
        if not (self.closed and all(p.volume > 0 for p in parts)):
            lo, hi = self.bounds
            return (lo + hi) / 2
        vol = np.array([p.volume for p in parts])
        moment = (vol[:, None] * np.array([p.center_mass for p in parts])).sum(axis=0)
        total = vol.sum()
        boxes = [p.bounds for p in parts]
        seen = []
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                lo = np.maximum(boxes[i][0], boxes[j][0])
                hi = np.minimum(boxes[i][1], boxes[j][1])
                if np.any(hi <= lo):
                    continue
                h = (hi - lo) / resolution
                axes = [lo[k] + h[k] * (np.arange(resolution) + 0.5) for k in range(3)]
                g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
                # count each grid point once, in the first pair box that holds it
                fresh = np.ones(len(g), dtype=bool)
                for slo, shi in seen:
                    fresh &= ~np.all((g >= slo) & (g < shi), axis=1)
                seen.append((lo, hi))
                g = g[fresh]
                near = [k for k, b in enumerate(boxes) if np.all(b[0] <= hi) and np.all(b[1] >= lo)]
                w = np.sum([self._part_contains(k, g, nearly_convex=True) for k in near], axis=0)
                extra = np.maximum(w - 1, 0) * float(np.prod(h))
                total -= extra.sum()
                moment -= (extra[:, None] * g).sum(axis=0)
        return moment / total

    def defect_summary(self) -> dict:
        """Counts of the defects: ``holes``, ``open_edges``, ``self_intersections``."""
        d = self.defects or {}
        return {k: int(d.get(k, 0)) for k in ("holes", "open_edges", "self_intersections")}

    def describe(self) -> dict:
        """JSON description: source, units, scale, sha256, faces, parts, repairs, defects."""
        return {
            "source": str(self.source),
            "units": self.units or "m (assumed)",
            "scale": self.scale,
            "sha256": self.sha256,
            "faces": int(len(self.mesh.faces)),
            "parts": self.parts,
            "closed": self.closed,
            "bounds_m": self.bounds.tolist(),
            "repairs": list(self.repairs),
            "defects": self.defect_summary(),
        }


def _distinct_planes(n: np.ndarray, d: np.ndarray, tol: float, size: float) -> tuple[np.ndarray, np.ndarray]:
    """The distinct face planes of a part: normals (F, 3), offsets (F,) -> (G, 3), (G,).

    A finely tessellated box has hundreds of faces but six planes; the inside test and the
    collision hull need only those. Planes whose normals (scaled by the part's ``size``, m) and
    offsets differ by less than ``4 tol`` (m) are one plane: the mean of the group's planes.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    q = np.concatenate([n * size, d[:, None]], axis=1)
    # equal planes first (bins of tol: a finely tessellated face is thousands of one plane), then
    # neighbouring bins joined
    _, first, inv = np.unique(np.round(q / max(tol, 1e-300)).astype(np.int64), axis=0, return_index=True,
                              return_inverse=True)
    pairs = cKDTree(q[first]).query_pairs(4 * tol, output_type="ndarray")
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(first), len(first)))
    k, lab_bin = connected_components(g, directed=False)
    lab = lab_bin[inv.reshape(-1)]
    cnt = np.bincount(lab, minlength=k)[:, None]
    nm = np.zeros((k, 3))
    np.add.at(nm, lab, n)
    nm /= np.linalg.norm(nm, axis=1, keepdims=True)
    dm = np.bincount(lab, weights=d, minlength=k) / cnt[:, 0]
    return nm, dm


def _polytope_triangles(n: np.ndarray, d: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Outward triangles (G', 3, 3) of the convex polytope ``n x <= d`` ((G, 3), (G,)) around ``inside``."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    hs = HalfspaceIntersection(np.concatenate([n, -d[:, None]], axis=1), np.asarray(inside, float))
    v = hs.intersections
    hull = ConvexHull(v)
    t = v[hull.simplices]
    # qhull's facet order is arbitrary: orient each triangle by its own outward hull normal
    flip = np.einsum("ij,ij->i", np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), hull.equations[:, :3]) < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return t


def _read_geometry(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces from a file, without processing; OBJ materials are skipped."""
    ext = path.suffix.lower()
    try:
        if ext == ".obj":
            from trimesh.exchange.obj import load_obj

            with open(path, "rb") as fh:
                res = load_obj(fh, skip_materials=True)
            geoms = res.get("geometry", {res.get("name", "mesh"): res}) if "geometry" in res else {"mesh": res}
            vs, fs, off = [], [], 0
            for g in geoms.values():
                v = np.asarray(g.get("vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
                f = np.asarray(g.get("faces", np.zeros((0, 3), int)), dtype=np.int64).reshape(-1, 3)
                vs.append(v)
                fs.append(f + off)
                off += len(v)
            return (np.concatenate(vs) if vs else np.zeros((0, 3))), (np.concatenate(fs) if fs else np.zeros((0, 3), int))
        with np.errstate(all="ignore"):  # an 'inf' vertex must not print numpy RuntimeWarnings
            loaded = trimesh.load(str(path), force="mesh", process=False)
    except MeshError:
        raise
    except Exception as exc:  # trimesh raises many kinds of errors on bad files
        raise MeshError(f"cannot read mesh {path}: {type(exc).__name__}: {exc}; is it a valid {ext[1:].upper()} file?") from exc
    if isinstance(loaded, trimesh.Scene):
        parts = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        if not parts:
            raise MeshError(f"{path}: no triangle mesh in the file")
        loaded = trimesh.util.concatenate(parts)
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"{path}: not a triangle mesh (got {type(loaded).__name__}: no faces?)")
    return np.asarray(loaded.vertices, dtype=float), np.asarray(loaded.faces, dtype=np.int64)


def _check_stl(path: Path, raw: bytes) -> None:
    """Refuse an STL that is neither a binary STL of consistent length nor ASCII STL text.

    trimesh reads a binary STL only when its length matches the triangle count of its header, and
    otherwise tries ASCII, whose failure on binary bytes says nothing useful (or asks for an optional
    text-encoding package); this names the problem instead.
    """
    count = int.from_bytes(raw[80:84], "little") if len(raw) >= 84 else None
    if count is not None and len(raw) == 84 + 50 * count:
        return
    if raw.lstrip()[:5].lower() == b"solid" and b"\x00" not in raw:  # ASCII STL (binary data has NULs)
        return
    if count is None:
        raise MeshError(f"{path}: not a valid STL file ({len(raw)} bytes: too short for a binary STL, and not ASCII STL text)")
    raise MeshError(
        f"{path}: not a valid STL file: as a binary STL its header announces {count} triangles ({84 + 50 * count} bytes) "
        f"but the file has {len(raw)} bytes (truncated or corrupt?), and it is not ASCII STL text"
    )


def load_mesh(path, units: str | None = None, scale: float = 1.0, transform=None) -> TrayMesh:
    """Load a tray mesh, convert it to metres and repair what can be repaired.

    Parameters
    ----------
    path : str or Path
        STL, OBJ, PLY or OFF file.
    units : {"m", "mm", "cm", "in"} or None
        Unit of the file's coordinates. None: metres assumed if the extents are plausible
        (5 mm to 5 m), otherwise :class:`MeshError` asking for ``units``.
    scale : float
        Extra scale factor applied after the unit (e.g. a URDF's ``scale``).
    transform : array_like, shape (4, 4), optional
        Pose of the mesh in the tray frame, applied after scaling.

    Returns
    -------
    TrayMesh
    """
    path = Path(path)
    if not path.exists():
        raise MeshError(f"mesh file not found: {path}")
    if path.is_dir():
        raise MeshError(f"{path} is a folder, not a mesh file")
    ext = path.suffix.lower()
    if ext not in SUPPORTED:
        raise MeshError(f"{path}: unknown mesh extension {ext or '(none)'!r}; use one of {', '.join(sorted(SUPPORTED))}")
    raw = path.read_bytes()
    if not raw.strip():
        raise MeshError(f"{path} is empty")
    if units is not None and units not in UNIT_SCALE:
        raise MeshError(f"unknown unit {units!r}; use one of {', '.join(UNIT_SCALE)}")
    if not (np.isfinite(scale) and scale > 0):
        raise MeshError(f"scale must be a positive number, got {scale}")
    if ext == ".stl":
        _check_stl(path, raw)
    verts, faces = _read_geometry(path)
    if len(faces) == 0 or len(verts) == 0:
        raise MeshError(f"{path} has no faces; a tray mesh needs triangles")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise MeshError(f"{path}: faces refer to vertices that do not exist")
    if not np.all(np.isfinite(verts)):
        raise MeshError(f"{path} has NaN or infinite vertex coordinates; fix the file")
    ext_raw = float(np.ptp(verts[np.unique(faces)], axis=0).max())
    if units is None:
        if ext_raw > 5.0 or ext_raw < 0.005:
            raise MeshError(
                f"{path}: no unit given and the mesh is {ext_raw:g} units across; "
                "give the units (mm or m), or set 'units' in the tray config", param="units"
            )
        LOG.warning("%s: no unit given; assuming metres (%.3g m across). Give the units to be explicit.", path.name, ext_raw)
        factor = 1.0
    else:
        factor = UNIT_SCALE[units]
    verts = verts * factor * scale
    size = ext_raw * factor * scale
    if size > 5.0:
        raise MeshError(f"{path}: the mesh is {size:g} m across in the declared units; are the units right (mm vs m)?", param="units")
    if size < 0.005:
        raise MeshError(f"{path}: the mesh is only {size * 1000:g} mm across in the declared units; are the units right (m vs mm)?", param="units")
    if transform is not None:
        T = np.asarray(transform, dtype=float)
        verts = verts @ T[:3, :3].T + T[:3, 3]
    mesh, repairs = _repair(trimesh.Trimesh(vertices=verts, faces=faces, process=False), report_merge=ext != ".stl")
    if len(mesh.faces) == 0:
        raise MeshError(f"{path}: every face is degenerate (zero area)")
    thickness = float(np.min(mesh.extents))
    if thickness < 1e-6:
        raise MeshError(f"{path}: the mesh is flat (zero thickness); a tray must be a solid plate")
    bodies = mesh.split(only_watertight=False)
    closed = all(b.is_watertight for b in bodies)
    if len(bodies) > 1:
        repairs.append(f"{len(bodies)} separate parts; their union is used (collisions on all parts, mass on the union)")
    if not closed:
        repairs.append("not watertight: inside tests disabled, collision by surface contact only")
    defects = mesh_defects(mesh.vertices, mesh.faces)
    if defects["holes"]:
        repairs.append(f"{defects['holes']} hole(s) left open ({defects['open_edges']} open edges): built on what is there")
    if defects["self_intersections"]:
        repairs.append(f"{defects['self_intersections']} pair(s) of faces of one part cross each other: built on what is there")
    for r in repairs:
        LOG.info("%s: %s", path.name, r)
    return TrayMesh(
        mesh=mesh,
        source=path,
        units=units,
        scale=float(scale),
        sha256=hashlib.sha256(raw).hexdigest(),
        repairs=repairs,
        parts=len(bodies),
        closed=closed,
        defects=defects,
    )


def _repair(mesh: trimesh.Trimesh, report_merge: bool = True) -> tuple[trimesh.Trimesh, list[str]]:
    """Weld coincident vertices, drop degenerate/duplicate faces, fix winding; report each.

    Vertices closer than :func:`dmgplan.model.topology.weld_tolerance` (scaled to the mesh) are welded
    first, so that the seams of an OBJ export do not split a face. STL stores every triangle's vertices separately, so merging them is not a repair there
    (``report_merge=False``).
    """
    repairs = []
    tol = weld_tolerance(mesh.vertices)
    verts, faces, merged = weld_vertices(mesh.vertices, mesh.faces, tol)
    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=False)
    if merged and report_merge:
        repairs.append(f"merged {merged} coincident vertices (welded within {tol * 1e6:.3g} um: seams)")
    nf = len(mesh.faces)
    keep = mesh.nondegenerate_faces(height=1e-12)
    if not keep.all():
        mesh.update_faces(keep)
    uniq = mesh.unique_faces()
    if not uniq.all():
        mesh.update_faces(uniq)
    if len(mesh.faces) < nf:
        repairs.append(f"removed {nf - len(mesh.faces)} degenerate or duplicate faces")
    mesh.remove_unreferenced_vertices()
    bodies = mesh.split(only_watertight=False)  # trimesh's split also fills simple holes (repair=True)
    added = sum(len(b.faces) for b in bodies) - len(mesh.faces)
    if added > 0:
        repairs.append(f"not watertight: filled holes with {added} faces")
    fixed = 0
    parts = []
    for b in bodies:
        before = b.faces.copy()
        trimesh.repair.fix_normals(b)
        if b.is_watertight and b.volume < 0:
            b.invert()
        fixed += int(not np.array_equal(before, b.faces))
        parts.append(b)
    if fixed:
        repairs.append(f"re-oriented faces of {fixed} part(s) to outward normals")
    if len(parts) > 1:
        mesh = trimesh.util.concatenate(parts)
    elif parts:
        mesh = parts[0]
    # a fresh mesh: fix_normals/invert leave trimesh's cached face normals stale (inward-wound files
    # were re-oriented but kept inward normals, and the DMG found no pinch)
    return trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=False), repairs
