"""Options shared by several commands: COM, start nodes, DMG resolution and source, modes, objects.

Each parser checks its option and words any error with the option's flag, so that ``balance``,
``gait`` and ``place`` accept and refuse exactly the same things. :data:`FLAGS` says which flag
stands for a library parameter named in a :class:`dmgplan.errors.DmgplanError` (its ``param``).
"""

from __future__ import annotations

import math
from pathlib import Path

from dmgplan.errors import InputError

from .common import err, later, progress_callback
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


def length_mm(text: str | float | None, flag: str) -> float | None:
    """A DMG length flag in mm: a bare number is mm, or it carries its unit (``5mm``, ``0.005m``, ``0.5cm``)."""
    from dmgplan.model.config import LENGTH_UNITS, parse_quantity

    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        q = parse_quantity(str(text), LENGTH_UNITS)
        v = q * 1000 if q is not None else math.nan
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{flag} must be a positive length: mm, or with a unit (5mm, 0.005m), got {text!r}")
    return v


def angle_deg(text: str | float | None, flag: str) -> float | None:
    """A DMG angle flag in degrees: a bare number is degrees, or it carries its unit (``5deg``, ``0.087rad``)."""
    from dmgplan.model.config import ANGLE_UNITS, parse_quantity

    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        q = parse_quantity(str(text), ANGLE_UNITS)
        v = math.degrees(q) if q is not None else math.nan
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{flag} must be a positive angle: degrees, or with a unit (5deg, 0.087rad), got {text!r}")
    return v


def resolution(step: str | None, angle_step: str | None) -> tuple[float | None, float | None]:
    """``--step`` (mm or with a unit) and ``--angle-step`` (deg or with a unit) as (m, rad); None keeps the tray's."""
    mm, deg = length_mm(step, "--step"), angle_deg(angle_step, "--angle-step")
    return (mm / 1000 if mm is not None else None, math.radians(deg) if deg is not None else None)


def mass_kg(value: float | None, flag: str = "--mass", positive: bool = False) -> float | None:
    """``value`` if None or a finite mass (kg) >= 0 (> 0 with ``positive``); the one wording of a bad mass."""
    if value is not None and not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
        raise InputError(f"{flag} must be a finite number {'> 0' if positive else '>= 0'} kg, got {value:g}")
    return value


def tray_ref(positional: str | None, option: str | None) -> str | None:
    """The tray of ``[TRAY]`` or ``--tray TRAY`` (the same thing); both and different: :class:`InputError`."""
    if positional is not None and option is not None and positional != option:
        raise InputError(f"two trays given: {positional} and --tray {option}; give one")
    return option if option is not None else positional


def load_tray(ref: str | None, units: str | None = None, scale: float | None = None, quiet: bool = False,
              gripper: str | None = None, dmg_file: Path | None = None):
    """The tray of ``ref`` (``--units``/``--scale``/``--gripper`` applied); says once on stderr what was assumed.

    With no tray but a ``--dmg`` file, the tray that DMG names (:func:`dmg_tray`).
    """
    from dmgplan.model.tray import Tray

    positive(scale, "--scale", "factor")
    if ref is None and dmg_file is not None and units is None and scale is None and gripper is None:
        t = dmg_tray(dmg_file)
    else:
        t = Tray.load(ref, units=units, scale=scale, gripper=gripper)
    if t.config.assumed and not quiet:
        later(f"dmgplan: {t.name}: assumed " + "; ".join(t.config.assumed))
    return t


def tray_for_document(doc: dict, ref: str | None, units: str | None, scale: float | None, quiet: bool):
    """The tray a document was made for (``--tray`` instead when given; ``--units``/``--scale`` applied), or None."""
    from dmgplan.io.documents import load_tray_for

    if ref is None and (units is not None or scale is not None):
        ref = (doc.get("tray") or {}).get("config")
    if ref is None:
        return load_tray_for(doc.get("tray"))
    return load_tray(ref, units, scale, quiet)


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
"""The DMG :func:`dmg_tray` read, kept for the :func:`load_dmg` that follows (read once); keyed by the
file's path, size and modification time, so that a file changed in between is read again."""


def _file_key(path: Path) -> tuple:
    st = Path(path).stat()
    return str(path), st.st_size, st.st_mtime_ns


def dmg_tray(dmg_file: Path):
    """The tray a DMG file names (its ``tray`` record), for ``--dmg`` given without a tray."""
    from dmgplan.dmg.graph import DMG
    from dmgplan.io.documents import find_tray

    dmg = DMG.load(dmg_file)
    _LOADED.clear()
    _LOADED[_file_key(dmg_file)] = dmg
    rec = dmg.meta.get("tray") if isinstance(dmg.meta.get("tray"), dict) else {}
    found = find_tray(rec)
    t = None if found is None else found[0]
    if t is None:
        raise InputError(f"--dmg {dmg_file}: cannot find the tray it was built for ({rec.get('name', 'none recorded')}); "
                         "give the tray with --tray")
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

        kept = _LOADED.pop(_file_key(dmg_file), None) if Path(dmg_file).is_file() else None
        dmg = kept or DMG.load(dmg_file)
        check_dmg_matches(tray, dmg, f"--dmg {dmg_file}")
        return dmg, None
    from dmgplan.dmg.assumed import build_resolution
    from dmgplan.dmg.cache import load_or_build

    res = build_resolution(tray.config, step_m, angle_rad)
    at = f" at {res.step * 1000:g} mm / {math.degrees(res.angle_step):g} deg" + (" (assumed, none given)" if res.assumed else "")
    cb, close = progress_callback(not quiet, f"building the DMG of {tray.name}", "points")
    try:
        dmg, cached = load_or_build(tray, step_m, angle_rad, use_cache=not no_cache, progress=cb)
    finally:
        close()
    return dmg, f"dmgplan: DMG {'from cache' if cached else 'built'}: {dmg.n_nodes} nodes, {dmg.n_edges} edges{at}"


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


def objects(files: list[Path], boxes: list[str], masses: list[float], mass: float | None = None,
            quiet: bool = False) -> list:
    """Objects of ``--object FILE`` and ``--object-box CX CY CZ SX SY SZ`` (+ ``--object-mass``).

    A box without an ``--object-mass`` weighs 0 kg: said once on stderr unless ``--mass`` gives the load.
    """
    from dmgplan.model.objects import box_object, load_object

    if len(masses) > len(boxes):
        raise InputError(f"{len(masses)} --object-mass values for {len(boxes)} --object-box boxes")
    for m in masses:
        mass_kg(m, "--object-mass")
    if len(boxes) > len(masses) and mass is None and not quiet:
        names = ", ".join(f"box{i + 1}" for i in range(len(masses), len(boxes)))
        later(f"dmgplan: assumed {names} weigh(s) 0 kg (an obstacle only): give --object-mass KG per box, or --mass KG")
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


def read_document(path: Path):
    """The JSON document of ``path`` (``-``: read from stdin)."""
    from dmgplan.core.jsonio import read_json

    if str(path) != "-":
        return read_json(path)
    import json
    import sys

    text = sys.stdin.read()
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"stdin is not valid JSON ({exc}); was it written by dmgplan?") from None
