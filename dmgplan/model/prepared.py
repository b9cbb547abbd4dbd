"""On-disk store of prepared tray meshes, so that a mesh read once is never parsed or repaired again.

Reading a mesh file, converting it to metres and repairing it (:func:`dmgplan.model.mesh.load_mesh`)
needs trimesh, whose import alone costs more than half a second; a command that only plans on a
cached DMG needs none of it. The prepared mesh (vertices and faces in metres, tray frame, after the
repairs) is a pure function of the file's bytes, its extension, the units, the scale, the pose and
the versions of dmgplan and trimesh, so it is stored under a hash of exactly those, in
``<cache folder>/meshes/<key>.npz`` (:func:`dmgplan.core.cachedir.cache_dir`), with its report
(repairs, parts, defects, the messages logged while preparing it) and, once computed, the solid's
centre of mass. Entries are written atomically; an unreadable or foreign entry is ignored and
rewritten. Nothing here is needed for correctness: with the cache folder unwritable, meshes are
prepared on every load.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
from pathlib import Path

import numpy as np

LOG = logging.getLogger("dmgplan")

FORMAT = 1
"""Version of the entry layout; part of the key."""

CODE = ("model/mesh.py", "model/meshfile.py", "model/topology.py", "model/prepared.py", "geometry/graphs.py",
        "geometry/triangles.py")
"""The modules (relative to the package) whose code decides what an entry holds: their bytes are
part of the key, so that an edited preparation never reads entries of the old one."""


def _trimesh_version() -> str:
    """trimesh's installed version, without importing trimesh (whose repairs decide an entry).

    Read off the name of its ``trimesh-<version>.dist-info`` folder beside the package, which costs
    a directory listing; ``importlib.metadata`` (tens of ms) only when there is no such folder.
    """
    import importlib.util

    spec = importlib.util.find_spec("trimesh")
    if spec is None or spec.origin is None:  # pragma: no cover - trimesh is a required dependency
        return "missing"
    names = sorted(p.name for p in Path(spec.origin).parent.parent.glob("trimesh-*.dist-info"))
    if len(names) == 1:
        return names[0][len("trimesh-"):-len(".dist-info")]
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("trimesh")
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


def _code_digest() -> str:
    """sha256 of the sources listed in :data:`CODE`."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in CODE:
        h.update((root / rel).read_bytes())
    return h.hexdigest()


def prepared_key(digest: str, ext: str, units: str | None, scale: float, transform) -> str:
    """Hex key of a prepared mesh: what the preparation reads, and the versions of its code.

    Parameters
    ----------
    digest : str
        sha256 (hex) of the mesh file's bytes.
    ext : str
        The file's extension (``.stl``, ...): it decides the parser.
    units : str or None
    scale : float
    transform : array_like, shape (4, 4), or None
        Pose of the mesh in the tray frame.
    """
    from dmgplan.core.version import __version__

    T = None if transform is None else np.asarray(transform, dtype=float).round(12).ravel().tolist()
    head = json.dumps({"format": FORMAT, "ext": ext.lower(), "units": units, "scale": round(float(scale), 12),
                       "transform": T, "dmgplan": __version__, "code": _code_digest(),
                       "trimesh": _trimesh_version()},
                      sort_keys=True).encode()
    return hashlib.sha256(head + b"\0" + digest.encode()).hexdigest()[:32]


def entry_path(key: str) -> Path:
    """The file of the entry ``key`` in the cache folder."""
    from dmgplan.core.cachedir import cache_dir

    return cache_dir() / "meshes" / f"{key}.npz"


def read_entry(key: str) -> dict | None:
    """The stored entry ``key``: ``{"vertices": (V, 3), "faces": (F, 3), "meta": dict}`` and any
    other arrays stored with it (:func:`update_entry`), or None.

    None when there is no entry, or it cannot be read or is not one of this format (it is then
    rebuilt and overwritten).
    """
    path = entry_path(key)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(bytes(z["meta"]).decode())
            entry = {k: np.array(z[k]) for k in z.files if k != "meta"}
            entry["meta"] = meta
    except Exception as exc:  # a truncated or foreign file: numpy/zipfile raise many kinds
        LOG.debug("ignoring unreadable prepared-mesh entry %s (%s)", path, exc)
        return None
    v, f = entry.get("vertices"), entry.get("faces")
    if meta.get("format") != FORMAT or v is None or f is None or v.ndim != 2 or f.ndim != 2:
        return None
    entry["vertices"], entry["faces"] = v.astype(float), f.astype(np.int64)
    return entry


def write_entry(key: str, vertices: np.ndarray, faces: np.ndarray, meta: dict, **arrays) -> None:
    """Store a prepared mesh (vertices (V, 3) m, faces (F, 3)), its report and ``arrays`` under ``key``.

    A folder that cannot be written is logged at debug level and skipped: the cache is an
    optimisation only.
    """
    from dmgplan.core.jsonio import atomic_write
    from dmgplan.errors import InputError

    buf = io.BytesIO()
    meta = {**meta, "format": FORMAT}
    np.savez(buf, **arrays, vertices=np.asarray(vertices, dtype=float), faces=np.asarray(faces, dtype=np.int64),
             meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8))
    path = entry_path(key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, buf.getvalue())
    except (OSError, InputError) as exc:
        LOG.debug("could not write the prepared-mesh entry %s: %s", path, exc)


def update_entry(key: str, arrays: dict | None = None, **meta) -> dict | None:
    """Add fields to the report and ``arrays`` to the stored entry ``key`` (results derived from the
    mesh once, e.g. its centre of mass or its collision triangles); returns the updated entry (None
    when there is no readable entry to update)."""
    entry = read_entry(key)
    if entry is None:
        return None
    extra = {**{k: v for k, v in entry.items() if k not in ("vertices", "faces", "meta")}, **(arrays or {})}
    meta = {**entry["meta"], **meta}
    write_entry(key, entry["vertices"], entry["faces"], meta, **extra)
    return {**extra, "vertices": entry["vertices"], "faces": entry["faces"], "meta": meta}
