"""Options shared by several commands: COM, start nodes, DMG resolution and source, modes, objects.

Each parser checks its option and words any error with the option's flag, so that ``balance``,
``gait`` and ``place`` accept and refuse exactly the same things. :data:`FLAGS` says which flag
stands for a library parameter named in a :class:`dmgplan.errors.DmgplanError` (its ``param``).
"""

from __future__ import annotations

import math
from pathlib import Path

from dmgplan.errors import InputError

from .common import err, progress_callback
from .multivalue import parse_numbers

MODES = ("torque", "force", "both")
"""Weight presets of Problem 1 (the library's :data:`dmgplan.balance.weights.MODES`)."""

def choice(value: str, flag: str, allowed) -> str:
    """``value`` if it is one of ``allowed``, else :class:`InputError` naming ``flag``."""
    if value not in allowed:
        raise InputError(f"{flag} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def positive(value: float | None, flag: str, what: str = "number") -> float | None:
    """``value`` if None or a finite number > 0 (0 never means "the default")."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"{flag} must be a positive {what}, got {value:g}")
    return value


def com_point(com: str | None, com_mm: str | None) -> tuple[float, ...] | None:
    """The COM of ``--com X Y [Z]`` (m) or ``--com-mm X Y [Z]`` (mm), in metres; None if neither.

    Raises :class:`InputError` when both are given.
    """
    if com is not None and com_mm is not None:
        raise InputError("give one of --com X Y [Z] (m) or --com-mm X Y [Z] (mm), not both")
    if com_mm is not None:
        return tuple(v / 1000 for v in parse_numbers(com_mm, "--com-mm", (2, 3), "X Y [Z] (mm)"))
    if com is not None:
        return parse_numbers(com, "--com", (2, 3), "X Y [Z] (m)")
    return None


def node_ids(text: str | None, flag: str = "--start") -> list[int] | None:
    """Two node ids (integers >= 0) of ``--start N1 N2``; None if not given. ``9.5`` is refused."""
    if text is None:
        return None
    ids = parse_numbers(text, flag, (2,), "N1 N2 (node ids)")
    if any(v != int(v) or v < 0 for v in ids):
        raise InputError(f"{flag} expects two node ids (integers >= 0), got {text!r}")
    return [int(v) for v in ids]


def resolution(step: float | None, angle_step: float | None) -> tuple[float | None, float | None]:
    """``--step`` (mm) and ``--angle-step`` (deg) as (m, rad); None keeps the tray's default."""
    positive(step, "--step", "length in mm")
    positive(angle_step, "--angle-step", "angle in degrees")
    return (step / 1000 if step is not None else None,
            math.radians(angle_step) if angle_step is not None else None)


def shard(text: str | None) -> tuple[int, int] | None:
    """``--shard K/N`` as ``(K, N)``, checked (1 <= K <= N); None stays None."""
    if text is None:
        return None
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise InputError(f"--shard expects K/N (e.g. 2/4), got {text!r}") from None
    if not (n >= 1 and 1 <= k <= n):
        raise InputError(f"--shard K/N needs 1 <= K <= N, got {k}/{n}")
    return k, n


_LOADED: dict = {}
"""The DMG :func:`tray_for` read, kept for the :func:`load_dmg` that follows (read once)."""


def tray_for(tray: str | None, dmg_file: Path | None):
    """The tray of ``TRAY``, else (with ``--dmg`` alone) the tray the DMG names, else the default tray."""
    from dmgplan.model.tray import Tray

    if tray is not None or dmg_file is None:
        return Tray.load(tray)
    from dmgplan.dmg.graph import DMG
    from dmgplan.io.documents import load_tray_for

    dmg = _LOADED[str(dmg_file)] = DMG.load(dmg_file)
    rec = dmg.meta.get("tray") if isinstance(dmg.meta.get("tray"), dict) else {}
    t = load_tray_for(rec) if rec.get("config") or rec.get("name") else None
    if t is None:
        raise InputError(f"--dmg {dmg_file}: cannot find the tray it was built for ({rec.get('name', 'none recorded')}); "
                         "give the tray as the first argument")
    return t


def load_dmg(tray, dmg_file: Path | None, step: float | None, angle_step: float | None, no_cache: bool,
             quiet: bool):
    """The DMG of ``--dmg FILE``, else the tray's from the cache or built (with a progress bar).

    Returns ``(dmg, note)``: ``note`` is the status line to print after success (None for ``--dmg``).
    """
    from dmgplan.dmg.graph import DMG

    step_m, angle_rad = resolution(step, angle_step)
    if dmg_file is not None:
        from dmgplan.dmg.identity import check_dmg_matches

        dmg = _LOADED.pop(str(dmg_file), None) or DMG.load(dmg_file)
        check_dmg_matches(tray, dmg, f"--dmg {dmg_file}")
        return dmg, None
    from dmgplan.dmg.cache import load_or_build

    cb, close = progress_callback(not quiet, "building DMG")
    try:
        dmg, cached = load_or_build(tray, step_m, angle_rad, use_cache=not no_cache, progress=cb)
    finally:
        close()
    return dmg, f"dmgplan: DMG {'from cache' if cached else 'built'}: {dmg.n_nodes} nodes, {dmg.n_edges} edges"


def region(text: str | None, flag: str):
    """A rectangle region of ``--region1/2 XMIN YMIN XMAX YMAX`` (m); None if not given."""
    from dmgplan.geometry.polygons import Region

    if text is None:
        return None
    v = parse_numbers(text, flag, (4,), "XMIN YMIN XMAX YMAX (m)")
    try:
        return Region.rectangle(*v)
    except InputError as exc:
        raise InputError(f"{flag}: {exc}") from None


def objects(files: list[Path], boxes: list[str], masses: list[float]) -> list:
    """Objects of ``--object FILE`` and ``--object-box CX CY CZ SX SY SZ`` (+ ``--object-mass``)."""
    from dmgplan.model.objects import box_object, load_object

    if len(masses) > len(boxes):
        raise InputError(f"{len(masses)} --object-mass values for {len(boxes)} --object-box boxes")
    objs = [load_object(f) for f in files]
    for i, b in enumerate(boxes):
        cx, cy, cz, sx, sy, sz = parse_numbers(b, "--object-box", (6,), "CX CY CZ SX SY SZ (m)")
        m = masses[i] if i < len(masses) else 0.0
        objs.append(box_object((cx, cy, cz), (sx, sy, sz), m, name=f"box{i + 1}"))
    return objs


def notes(lines: list[str], quiet: bool) -> None:
    """Print status lines on stderr unless ``quiet``."""
    if lines and not quiet:
        err("\n".join(lines))


def tolerances(torque: float | None, force: float | None):
    """``--torque-tolerance`` / ``--force-tolerance`` as :class:`dmgplan.planning.tolerance.Tolerances`, or None."""
    from dmgplan.planning.tolerance import Tolerances

    if torque is None and force is None:
        return None
    try:
        return Tolerances(torque, force)
    except InputError as exc:
        raise InputError(f"--torque-tolerance/--force-tolerance: {exc}") from None
