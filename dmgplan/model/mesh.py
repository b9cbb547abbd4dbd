"""Tray meshes (STL, OBJ, PLY, OFF) in metres: loading them with explicit units, and what is asked of them.

:class:`TrayMesh` holds the repaired mesh as plain arrays and answers the build's questions
(face normals, areas, adjacency, inside tests, collision surface) in numpy; a
:class:`trimesh.Trimesh` is made only when something asks for one. Mesh files carry no unit. :func:`load_mesh` takes ``units`` (``mm``, ``m``, ``cm``, ``in``) and an
extra ``scale``; without units a mesh whose extents exceed 5 m or stay under 5 mm is rejected (pass
``units``), otherwise metres are assumed with a warning. Textured OBJ files load without Pillow
(materials are skipped). Reading and repairing a file (:mod:`dmgplan.model.meshfile`) happens
once per file: the result is kept in the store of prepared meshes (:mod:`dmgplan.model.prepared`).
Repairs (merged vertices, removed degenerate or duplicate faces, fixed
winding) are logged on the ``dmgplan`` logger and listed in :attr:`TrayMesh.repairs`; a mesh that
cannot be used (empty, no faces, NaN vertices, zero thickness) raises :class:`MeshError`.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dmgplan.core.imports import import_whole
from dmgplan.errors import MeshError
from dmgplan.geometry import triangles as tri_ops
from dmgplan.model import prepared
from dmgplan.model.reader import UNIT_SCALE

if TYPE_CHECKING:
    import trimesh

LOG = logging.getLogger("dmgplan")

SUPPORTED = {".stl", ".obj", ".ply", ".off"}


@dataclass
class TrayMesh:
    """A tray mesh in metres in the tray frame, with its provenance and repair report.

    Attributes
    ----------
    vertices : ndarray, shape (V, 3)
        Vertices in metres (tray frame), after the repairs.
    faces : ndarray of int, shape (F, 3)
        Triangles as vertex indices, outward winding where the part is closed.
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
    prepared_key : str or None
        Key of this mesh in the store of prepared meshes (:mod:`dmgplan.model.prepared`), where
        results derived from it once (its centre of mass) are kept for later processes.
    """

    vertices: np.ndarray
    faces: np.ndarray
    source: Path
    units: str | None
    scale: float
    sha256: str
    repairs: list[str] = field(default_factory=list)
    parts: int = 1
    closed: bool = True
    defects: dict = field(default_factory=dict)
    prepared_key: str | None = None
    com: np.ndarray | None = None
    """The solid's centre of mass (m, shape (3,)) once known (see :meth:`center_of_mass`)."""
    derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """Objects derived from the mesh once and reused (e.g. its FCL collision object)."""
    _hull_cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __getstate__(self) -> dict:
        """Pickle without the derived caches (FCL objects cannot be pickled; they are rebuilt on use)."""
        state = {k: v for k, v in self.__dict__.items() if not k.startswith("_")}
        state["derived"] = {}
        return state

    @property
    def mesh(self) -> trimesh.Trimesh:
        """The mesh as a :class:`trimesh.Trimesh` (built on first use: importing trimesh is costly)."""
        if "trimesh" not in self.derived:
            trimesh = import_whole("trimesh")

            self.derived["trimesh"] = trimesh.Trimesh(vertices=self.vertices, faces=self.faces, process=False)
        return self.derived["trimesh"]

    def _cached(self, name: str, compute):
        if name not in self.derived:
            self.derived[name] = compute()
        return self.derived[name]

    @property
    def triangles(self) -> np.ndarray:
        """Triangle vertices (m), shape (F, 3, 3)."""
        return self._cached("triangles", lambda: self.vertices[self.faces])

    @property
    def face_normals(self) -> np.ndarray:
        """Unit outward face normals, shape (F, 3) (zero for a degenerate face)."""
        return self._cached("face_normals", lambda: tri_ops.face_normals(self.triangles))

    @property
    def area_faces(self) -> np.ndarray:
        """Face areas (m^2), shape (F,)."""
        return self._cached("area_faces", lambda: tri_ops.face_areas(self.triangles))

    @property
    def triangles_center(self) -> np.ndarray:
        """Face centroids (m), shape (F, 3)."""
        return self._cached("triangles_center", lambda: self.triangles.mean(axis=1))

    @property
    def face_angles(self) -> np.ndarray:
        """Interior angles (rad) at each face's three corners, shape (F, 3)."""
        return self._cached("face_angles", lambda: tri_ops.corner_angles(self.triangles))

    @property
    def edges_sorted(self) -> np.ndarray:
        """Each face's three edges, smaller vertex first, shape (3 F, 2)."""
        return self._cached("edges_sorted", lambda: tri_ops.edges_sorted(self.faces))

    @property
    def face_adjacency(self) -> np.ndarray:
        """Pairs of faces sharing a (manifold) edge, shape (A, 2) (kept with the prepared mesh: a
        100,000-triangle mesh takes a third of a second to pair its edges)."""
        return self._cached("face_adjacency", lambda: self._stored("face_adjacency",
                                                                    lambda: tri_ops.face_adjacency(self.faces)))

    @property
    def face_adjacency_angles(self) -> np.ndarray:
        """Angles (rad) between the normals of the :attr:`face_adjacency` pairs, shape (A,)."""
        return self._cached("face_adjacency_angles", lambda: tri_ops.adjacency_angles(self.face_normals, self.face_adjacency))

    @property
    def bounds(self) -> np.ndarray:
        """``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` (m) of the vertices."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    @property
    def volume(self) -> float:
        """Signed volume (m^3) enclosed by the faces (positive for outward winding; meaningful when closed)."""
        t = self.triangles
        return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)

    @property
    def extents(self) -> np.ndarray:
        """Size of the bounding box (m), shape (3,)."""
        lo, hi = self.bounds
        return hi - lo

    def contains(self, points) -> np.ndarray:
        """Inside test for points (m), shape (N, 3) -> (N,) bool (union of closed parts).

        Each part is tested only for the points in its bounding box, exactly: a convex part by its
        face planes, a star-shaped one by its tetrahedra about its centre, any other by its winding
        number (> 0.5 is inside); see :class:`dmgplan.geometry.solids.SolidPart`.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        inside = np.zeros(len(pts), dtype=bool)
        for part in self.solids():
            inside |= part.contains(pts)
        return inside

    def _part_contains(self, k: int, pts: np.ndarray, nearly_convex: bool = False) -> np.ndarray:
        """Inside test of part k (same order as ``mesh.split``) for points (N, 3).

        With ``nearly_convex``, a part within 2 % of the volume of its convex hull (a thin box whose
        quads were split into slightly non-coplanar triangles) is tested against the hull's planes
        (for integration, where that difference is negligible; not for collision probes).
        """
        lo, hi, planes, _tri = self._solid_parts()[k]
        hull = self._hull_planes(k) if planes is None and nearly_convex else None
        if hull is None:
            return self.solids()[k].contains(pts)
        out = np.zeros(len(pts), dtype=bool)
        sel = np.flatnonzero(np.all((pts >= lo) & (pts <= hi), axis=1))
        if len(sel):
            n, d = hull
            out[sel] = np.all(pts[sel] @ n.T - d < 0.0, axis=1)
        return out

    def solids(self) -> list:
        """Per part, its :class:`dmgplan.geometry.solids.SolidPart` on the collision surface."""
        return self._cached("solids", self._build_solids)

    def _build_solids(self) -> list:
        from dmgplan.geometry.solids import SolidPart

        surface = self._collision_surface()
        tris = np.split(surface["triangles"], np.cumsum(surface["part_sizes"])[:-1])
        return [SolidPart.build(tri, planes, (lo, hi)) for (lo, hi, planes, _), tri in zip(self._solid_parts(), tris)]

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
        return self._cached("solid_parts", lambda: _unpack_parts(self._stored("solid_parts", self._split_parts)))

    def _split_parts(self) -> dict:
        """:meth:`_solid_parts` computed from the mesh (in the packed form of :func:`_pack_parts`)."""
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
                if _inside_planes(np.asarray(b.vertices), n, d, 8 * tol):
                    planes = (n, d)
            parts.append((b.bounds[0], b.bounds[1], planes, np.asarray(b.triangles)))
        return _pack_parts(parts)

    def collision_triangles(self) -> np.ndarray:
        """Triangles (m) of the surface used for collision checks, shape (C, 3, 3).

        A convex part (see :meth:`contains`) is replaced by the polytope of its distinct face
        planes: the same surface (within a few 1e-6 of its size) whatever its tessellation, with as
        few triangles as its shape needs (12 for a box subdivided into 768, or with jittered
        vertices). Other parts keep their own triangles.
        """
        return self._collision_surface()["triangles"]

    def _collision_surface(self) -> dict:
        """:meth:`collision_triangles` (``triangles``, (C, 3, 3)) and how many of them each part has
        (``part_sizes``, (P,)), derived and stored together: one is no use without the other."""
        return self._cached("collision_surface", lambda: self._stored("collision_surface", self._surface_arrays))

    def _surface_arrays(self) -> dict:
        parts = [tri if planes is None else _polytope_triangles(*planes, tri.reshape(-1, 3).mean(axis=0))
                 for _lo, _hi, planes, tri in self._solid_parts()]
        return {"triangles": np.concatenate(parts), "part_sizes": np.array([len(t) for t in parts], dtype=np.int64)}

    def _stored(self, name: str, compute):
        """What ``compute()`` derives from the mesh (an array, or a dict of arrays), read from the
        prepared-mesh store when it holds it, else computed and stored there for later processes."""
        if self.prepared_key is None:
            return compute()
        entry = self._cached("prepared_entry", lambda: prepared.read_entry(self.prepared_key))
        if entry is not None and name in entry:
            return entry[name]
        if entry is not None and f"{name}.keys" in entry:
            return {k: entry[f"{name}.{k}"] for k in entry[f"{name}.keys"].tolist()}
        value = compute()
        arrays = {name: value} if not isinstance(value, dict) else {
            f"{name}.keys": np.array(sorted(value)), **{f"{name}.{k}": v for k, v in value.items()}}
        self.derived["prepared_entry"] = prepared.update_entry(self.prepared_key, arrays=arrays)
        return value

    def center_of_mass(self) -> np.ndarray:
        """Centre of mass (m) of the solid, uniform density, shape (3,).

        Computed once per mesh (:meth:`solid_center_of_mass`) and kept with the prepared mesh, so
        later processes loading the same file read it back.
        """
        if self.com is None:
            self.com = self.solid_center_of_mass()
            if self.prepared_key is not None:
                self.derived["prepared_entry"] = prepared.update_entry(self.prepared_key, com=self.com.tolist())
        return np.array(self.com, dtype=float)

    def solid_center_of_mass(self, resolution: int = 32) -> np.ndarray:
        """Centre of mass (m) of the solid, uniform density, shape (3,), computed from the mesh.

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
            "faces": int(len(self.faces)),
            "parts": self.parts,
            "closed": self.closed,
            "bounds_m": self.bounds.tolist(),
            "repairs": list(self.repairs),
            "defects": self.defect_summary(),
        }


def _pack_parts(parts: list) -> dict:
    """:meth:`TrayMesh._solid_parts` as flat arrays: ``box`` (P, 2, 3), ``tri`` (T, 3, 3) with
    ``tri_end`` (P,), ``normal`` (G, 3) and ``offset`` (G,) with ``plane_end`` (P,), ``convex`` (P,)."""
    empty = np.zeros((0, 3))
    return {
        "box": np.array([[lo, hi] for lo, hi, _, _ in parts], dtype=float).reshape(-1, 2, 3),
        "tri": np.concatenate([t for *_, t in parts]).reshape(-1, 3, 3) if parts else np.zeros((0, 3, 3)),
        "tri_end": np.cumsum([len(t) for *_, t in parts]).astype(np.int64),
        "normal": np.concatenate([empty] + [p[0] for _, _, p, _ in parts if p is not None]),
        "offset": np.concatenate([np.zeros(0)] + [p[1] for _, _, p, _ in parts if p is not None]),
        "plane_end": np.cumsum([0 if p is None else len(p[1]) for _, _, p, _ in parts]).astype(np.int64),
        "convex": np.array([p is not None for _, _, p, _ in parts], dtype=bool),
    }


def _unpack_parts(packed: dict) -> list:
    """The per-part tuples ``(lo, hi, planes or None, triangles)`` of :func:`_pack_parts`'s arrays."""
    parts = []
    t0 = p0 = 0
    for k in range(len(packed["box"])):
        t1, p1 = int(packed["tri_end"][k]), int(packed["plane_end"][k])
        planes = (packed["normal"][p0:p1], packed["offset"][p0:p1]) if packed["convex"][k] else None
        parts.append((packed["box"][k, 0], packed["box"][k, 1], planes, packed["tri"][t0:t1]))
        t0, p0 = t1, p1
    return parts


def _inside_planes(v: np.ndarray, n: np.ndarray, d: np.ndarray, tol: float, budget: int = 4_000_000) -> bool:
    """Whether every point v (V, 3) lies within ``tol`` on the inner side of every plane (n (G, 3),
    d (G,)), in slices of planes (a finely tessellated non-convex part has as many planes as
    triangles) and stopping at the first plane a point is outside of."""
    step = max(1, budget // max(len(v), 1))
    return all(np.all(v @ n[s : s + step].T - d[s : s + step] <= tol) for s in range(0, len(n), step))


def _distinct_planes(n: np.ndarray, d: np.ndarray, tol: float, size: float) -> tuple[np.ndarray, np.ndarray]:
    """The distinct face planes of a part: normals (F, 3), offsets (F,) -> (G, 3), (G,).

    A finely tessellated box has hundreds of faces but six planes; the inside test and the
    collision hull need only those. Planes whose normals (scaled by the part's ``size``, m) and
    offsets differ by less than ``4 tol`` (m) are one plane: the mean of the group's planes.
    """
    from dmgplan.geometry.graphs import connected_components, radius_pairs

    q = np.concatenate([n * size, d[:, None]], axis=1)
    # equal planes first (bins of tol: a finely tessellated face is thousands of one plane), then
    # neighbouring bins joined
    _, first, inv = np.unique(np.round(q / max(tol, 1e-300)).astype(np.int64), axis=0, return_index=True,
                              return_inverse=True)
    pairs = radius_pairs(q[first], 4 * tol)
    k, lab_bin = connected_components(len(first), pairs[:, 0], pairs[:, 1])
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


def load_mesh(path, units: str | None = None, scale: float = 1.0, transform=None) -> TrayMesh:
    """Load a tray mesh, convert it to metres and repair what can be repaired.

    A mesh prepared once is read back from the store of prepared meshes
    (:mod:`dmgplan.model.prepared`, keyed by the file's bytes and these parameters) without
    parsing or repairing it again; what was logged while preparing it is logged again.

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
    digest = hashlib.sha256(raw).hexdigest()
    key = prepared.prepared_key(digest, ext, units, scale, transform)
    entry = prepared.read_entry(key)
    if entry is None:
        from dmgplan.model.meshfile import prepare

        verts, faces, meta = prepare(path, raw, units, scale, transform)
        prepared.write_entry(key, verts, faces, meta)
        entry = {"vertices": verts, "faces": faces, "meta": meta}
    else:
        verts, faces, meta = entry["vertices"], entry["faces"], entry["meta"]
        for w in meta["warnings"]:
            LOG.warning("%s: %s", path.name, w)
    for r in meta["repairs"]:
        LOG.info("%s: %s", path.name, r)
    com = meta.get("com")
    mesh = TrayMesh(
        vertices=verts,
        faces=faces,
        source=path,
        units=units,
        scale=float(scale),
        sha256=digest,
        repairs=list(meta["repairs"]),
        parts=int(meta["parts"]),
        closed=bool(meta["closed"]),
        defects=meta["defects"],
        prepared_key=key,
        com=None if com is None else np.asarray(com, dtype=float),
    )
    mesh.derived["prepared_entry"] = entry  # what the store holds: read once per process
    return mesh
