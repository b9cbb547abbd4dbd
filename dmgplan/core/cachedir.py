"""The cache folder shared by dmgplan's on-disk caches (built DMGs, prepared meshes).

It is ``$DMGPLAN_CACHE`` or ``~/.cache/dmgplan``; nothing in it is needed for correctness: every
entry is a pure function of its key, written atomically, and rebuilt when missing or unreadable.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """The cache folder (not created here: writers create it on demand)."""
    return Path(os.environ.get("DMGPLAN_CACHE") or Path.home() / ".cache" / "dmgplan")
