"""Reading a mesh file and preparing it for the planner: parse, check, convert to metres, repair.

This is the one part of loading a tray that needs trimesh; :func:`dmgplan.model.mesh.load_mesh`
runs it once per file and keeps the result (:mod:`dmgplan.model.prepared`). Repairs (merged
vertices, removed degenerate or duplicate faces, fixed winding) are listed in the result and logged
on the ``dmgplan`` logger; a mesh that cannot be used raises :class:`MeshError`.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dmgplan.core.imports import import_whole
from dmgplan.errors import MeshError
from dmgplan.model.reader import UNIT_SCALE
from dmgplan.model.topology import mesh_defects, weld_tolerance, weld_vertices

if TYPE_CHECKING:
    import trimesh

LOG = logging.getLogger("dmgplan")


def _read_geometry(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces from a file, without processing; OBJ materials are skipped."""
    trimesh = import_whole("trimesh")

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


def prepare(path: Path, raw: bytes, units: str | None, scale: float, transform) -> tuple[np.ndarray, np.ndarray, dict]:
    """Parse, check, convert to metres and repair a mesh file's geometry.

    Returns
    -------
    vertices : ndarray, shape (V, 3)
        m, tray frame.
    faces : ndarray of int, shape (F, 3)
    meta : dict
        ``repairs`` (list of str), ``parts`` (int), ``closed`` (bool), ``defects`` (dict) and
        ``warnings`` (the messages logged as warnings, without the file name).
    """
    trimesh = import_whole("trimesh")

    ext = path.suffix.lower()
    warnings = []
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
        warnings.append(f"no unit given; assuming metres ({ext_raw:.3g} m across). Give the units to be explicit.")
        LOG.warning("%s: %s", path.name, warnings[-1])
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
    meta = {"repairs": repairs, "parts": len(bodies), "closed": bool(closed), "defects": defects, "warnings": warnings}
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64), meta


def _repair(mesh: trimesh.Trimesh, report_merge: bool = True) -> tuple[trimesh.Trimesh, list[str]]:
    """Weld coincident vertices, drop degenerate/duplicate faces, fix winding; report each.

    Vertices closer than :func:`dmgplan.model.topology.weld_tolerance` (scaled to the mesh) are welded
    first, so that the seams of an OBJ export do not split a face. STL stores every triangle's vertices separately, so merging them is not a repair there
    (``report_merge=False``).
    """
    trimesh = import_whole("trimesh")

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
