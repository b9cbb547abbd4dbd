"""A DMG file's checked arrays kept in the cache folder, so that reading the same file again skips JSON.

Parsing a DMG document is most of what a plan on a cached DMG pays at start-up: a 2 mm DMG of the
paper tray (7,548 nodes, 28,860 edges, 4 MB of JSON) takes about 0.3 s to decode and turn into
arrays, the plan itself less. The arrays that :func:`dmgplan.dmg.serial.dmg_fields` returns for a
file are therefore kept as an uncompressed ``.npz`` (the numbers, bit for bit) beside a small JSON
of the labels and the metadata, under ``<cache>/dmg-fields/<key>``. The key is the SHA-256 of the
file's bytes and of :data:`FORMAT`, so an edited file, or another version of the reader, never
meets a stale entry; the entry is a pure function of its key, written atomically, and a missing or
unreadable entry is simply parsed again (docs/reliability.md#the-dmg-cache).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.cachedir import cache_dir

FORMAT = b"dmgplan.dmg-fields/1\n"
"""Version of the kept arrays' layout and of the reader that produced them (part of the key)."""

ARRAYS = ("positions", "normals", "widths", "arc_start", "arc_end", "component", "point", "edges", "lengths",
          "edge_angles", "base_costs")
"""The array fields of :func:`dmgplan.dmg.serial.dmg_fields` (the others, labels and meta, are JSON)."""

MIN_BYTES = 1 << 16
"""Files smaller than this are parsed every time (decoding them costs less than the entry's look-up)."""


def file_key(data: bytes) -> str:
    """Hex key of a DMG file's bytes (with :data:`FORMAT`)."""
    return hashlib.sha256(FORMAT + data).hexdigest()


def _entry(key: str) -> Path:
    return cache_dir() / "dmg-fields" / f"{key}.npz"


def load_fields(key: str) -> dict[str, Any] | None:
    """The fields kept under ``key``, or None when there is no readable entry."""
    path = _entry(key)
    try:
        with np.load(path, allow_pickle=False) as z:
            fields: dict[str, Any] = {name: z[name] for name in ARRAYS}
            rest = json.loads(bytes(z["json"]).decode())
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    fields["labels"] = rest["labels"]
    fields["meta"] = rest["meta"]
    return fields


def store_fields(key: str, fields: dict[str, Any]) -> None:
    """Keep ``fields`` under ``key`` (atomically; a cache folder that cannot be written is skipped)."""
    path = _entry(key)
    rest = json.dumps({"labels": fields["labels"], "meta": fields["meta"]}, allow_nan=False).encode()
    arrays = {name: np.ascontiguousarray(fields[name]) for name in ARRAYS}
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".dmg-fields.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, json=np.frombuffer(rest, dtype=np.uint8), **arrays)
        os.replace(tmp, path)
        tmp = None
    except (OSError, ValueError, TypeError):
        pass
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
