"""Force-torque logs: the CSV format read by ``dmgplan estimate`` and written by ``dmgplan simulate``.

A log is a CSV file with a header row; columns are found by name, in any order::

    t, f1x, f1y, f1z, tau1x, tau1y, tau1z, f2x, f2y, f2z, tau2x, tau2y, tau2z,
    p1x, p1y, p1z, p2x, p2y, p2z [, nx, ny, nz]

time in s, forces in N, torques in N m, grasp points in m, all in the tray frame. ``f_i, tau_i``
are the wrench the **tray exerts on gripper i** (the load the arm carries; with gravity along -z the
forces point down), the convention of :mod:`dmgplan.mechanics.wrench`; ``tau_i`` is taken about the grasp
point ``p_i``. The optional ``nx, ny, nz`` give the tray normal per sample (default: the tray
frame's +z; normalised on reading). Lines starting with ``#`` are comments; blank lines are
skipped; other columns are ignored. Wrenches logged in the sensor frames can be rotated into the
tray frame with :func:`to_tray_frame`. See docs/estimation.md.

Errors name the row and the column: rows are counted as lines of the file (the header is a row).
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dmgplan.core.jsonio import atomic_write
from dmgplan.errors import InputError, LogFormatError

LOG = logging.getLogger("dmgplan")

VECTORS = ("f1", "tau1", "f2", "tau2", "p1", "p2")
"""The six 3-vector fields of a sample, in column order."""

COLUMNS = ("t",) + tuple(f"{v}{a}" for v in VECTORS for a in "xyz")
"""Required columns, in the order :func:`write_log` writes them."""

NORMAL_COLUMNS = ("nx", "ny", "nz")
"""Optional tray-normal columns."""

DEFAULT_NORMAL = (0.0, 0.0, 1.0)

_INLINE_HASH = re.compile(r"^[ \t]*[^#\s][^\n]*#", re.MULTILINE)


@dataclass(frozen=True)
class FtLog:
    """A force-torque log in the tray frame.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time (s), non-decreasing.
    f1, f2 : ndarray, shape (N, 3)
        Force the tray exerts on gripper 1 and 2 (N).
    tau1, tau2 : ndarray, shape (N, 3)
        Torque the tray exerts on gripper 1 and 2, about the grasp point (N m).
    p1, p2 : ndarray, shape (N, 3)
        Grasp points (m).
    n : ndarray, shape (N, 3)
        Unit tray normal.
    has_normal : bool
        Whether the normal came from (or is to be written as) ``nx, ny, nz`` columns.
    source : str
        Where the log came from (a path or ``<memory>``), for messages.
    """

    t: np.ndarray
    f1: np.ndarray
    tau1: np.ndarray
    f2: np.ndarray
    tau2: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    n: np.ndarray
    has_normal: bool = False
    source: str = "<memory>"

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def f_com(self) -> np.ndarray:
        """``f_com = f1 + f2`` (N), shape (N, 3) (docs/theory.md#kalman-filter)."""
        return self.f1 + self.f2

    def gripper(self, g: int) -> GripperSamples:
        """Gripper ``g``'s (1 or 2) force, torque and grasp point columns."""
        if g not in (1, 2):
            raise InputError(f"gripper must be 1 or 2, got {g!r}")
        return GripperSamples(getattr(self, f"f{g}"), getattr(self, f"tau{g}"), getattr(self, f"p{g}"))

    def rows(self, first: int, stop: int | None = None) -> FtLog:
        """The samples ``first:stop`` as a new log."""
        sl = slice(first, stop)
        return replace(self, **{k: getattr(self, k)[sl] for k in ("t",) + VECTORS + ("n",)})


@dataclass(frozen=True)
class GripperSamples:
    """One gripper's columns of a log, in the tray frame (:func:`make_log`).

    Attributes
    ----------
    f : array_like, shape (N, 3) or (3,)
        Force the tray exerts on the gripper (N).
    tau : array_like, shape (N, 3) or (3,)
        Torque the tray exerts on it, about its grasp point (N m).
    p : array_like, shape (N, 3) or (3,)
        Its grasp point (m).
    """

    f: Any
    tau: Any
    p: Any


def make_log(t, gripper1: GripperSamples, gripper2: GripperSamples, n=None, source: str = "<memory>") -> FtLog:
    """Build an :class:`FtLog` from arrays, broadcasting constant vectors over the samples.

    Parameters
    ----------
    t : array_like, shape (N,)
        Time (s).
    gripper1, gripper2 : GripperSamples
        Each gripper's wrench (N, N m) and grasp point (m), tray frame.
    n : array_like, shape (N, 3) or (3,), optional
        Tray normal (normalised here); default +z, and then ``has_normal`` is False.

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, decreasing time or a zero normal.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    N = t.shape[0]
    vecs = {}
    g1, g2 = gripper1, gripper2
    for name, v in zip(VECTORS, (g1.f, g1.tau, g2.f, g2.tau, g1.p, g2.p)):
        a = np.asarray(v, dtype=float)
        try:
            vecs[name] = np.array(np.broadcast_to(a, (N, 3)))
        except ValueError:
            raise InputError(f"{name}: expected shape ({N}, 3) or (3,), got {a.shape}") from None
    has_normal = n is not None
    nn = np.array(np.broadcast_to(np.asarray(DEFAULT_NORMAL if n is None else n, dtype=float), (N, 3)))
    norm = np.linalg.norm(nn, axis=1)
    if np.any(~(norm > 0)):
        raise InputError(f"tray normal of sample {int(np.argmin(norm))} is zero; give a unit vector nx, ny, nz")
    for name, a in [("t", t)] + list(vecs.items()) + [("n", nn)]:
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name}: NaN or infinite value at sample {int(np.argwhere(~np.isfinite(a))[0][0])}")
    if N and np.any(np.diff(t) < 0):
        raise InputError(f"t decreases at sample {int(np.argmax(np.diff(t) < 0)) + 1}; samples must be in time order")
    return FtLog(t=t, n=nn / norm[:, None], has_normal=has_normal, source=source, **vecs)


# ---------------------------------------------------------------------------- reading
def _header(reader, source: str) -> tuple[list[str], int]:
    """First non-comment, non-blank row of the CSV and its line number."""
    for row in reader:
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        return [c.strip() for c in row], reader.line_num
    raise LogFormatError(
        f"{source}: row 1: empty file (no header); expected a CSV header with columns {', '.join(COLUMNS)}"
    )


def _column_index(header: list[str], source: str, line: int) -> tuple[dict[str, int], bool]:
    """Map each required (and optional normal) column name to its index in ``header``."""
    seen: dict[str, int] = {}
    for i, name in enumerate(header):
        if name in seen:
            raise LogFormatError(f"{source}: row {line} (header), column '{name}': given twice")
        seen[name] = i
    missing = [c for c in COLUMNS if c not in seen]
    if missing:
        raise LogFormatError(
            f"{source}: row {line} (header), column '{missing[0]}': missing"
            f"{' (also ' + ', '.join(missing[1:]) + ')' if len(missing) > 1 else ''}; "
            f"a log needs the columns {', '.join(COLUMNS)} (see docs/estimation.md)"
        )
    normals = [c for c in NORMAL_COLUMNS if c in seen]
    if normals and len(normals) != 3:
        absent = next(c for c in NORMAL_COLUMNS if c not in seen)
        raise LogFormatError(f"{source}: row {line} (header), column '{absent}': missing; give all of nx, ny, nz or none")
    unknown = [c for c in header if c not in COLUMNS and c not in NORMAL_COLUMNS]
    if unknown:
        LOG.info("%s: ignoring columns %s", source, ", ".join(unknown))
    wanted = COLUMNS + (NORMAL_COLUMNS if normals else ())
    return {c: seen[c] for c in wanted}, bool(normals)


def _bad_cell(cell: str) -> str:
    """Why a CSV cell is not a finite number, or '' when it is one."""
    cell = cell.strip()
    try:
        x = float(cell)
    except ValueError:
        return "empty" if not cell else f"{cell!r} is not a number"
    return "" if math.isfinite(x) else f"{cell!r} is not a finite number"


def _fast_rows(body: str, index: dict[str, int]) -> np.ndarray | None:
    """Values (N, len(index)) of a well-formed CSV body with numpy's C parser; None if anything is off."""
    if not body.strip() or _INLINE_HASH.search(body):   # only whole-line comments are comments
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # "input contained no data": the slow path says it better
            data = np.loadtxt(io.StringIO(body), delimiter=",", comments="#", usecols=list(index.values()), ndmin=2)
    except ValueError:
        return None
    return data if data.size and np.all(np.isfinite(data)) else None


def _parse_rows(reader, index: dict[str, int], source: str, offset: int = 0) -> tuple[list[int], np.ndarray]:
    """Line numbers and values (N, len(index)) of the data rows, columns in the order of ``index``.

    Slow path, cell by cell, that names the first bad row and column; ``offset`` is added to the
    reader's line numbers."""
    names = list(index)
    cols = [index[c] for c in names]
    width = max(cols) + 1
    lines, cells = [], []
    for row in reader:
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        if len(row) < width:
            col = min((c, name) for name, c in zip(names, cols) if c >= len(row))[1]
            raise LogFormatError(
                f"{source}: row {offset + reader.line_num}, column '{col}': missing value (the row has {len(row)} fields)"
            )
        lines.append(offset + reader.line_num)
        cells.append([row[c] for c in cols])
    if not cells:
        raise LogFormatError(f"{source}: no data rows after the header; a log needs at least one sample")
    try:
        data = np.array(cells, dtype=float)
        bad = ~np.isfinite(data)
    except ValueError:
        bad = None
    if bad is None or bad.any():
        for line, row in zip(lines, cells):  # slow path, only to name the first bad cell
            for name, cell in zip(names, row):
                why = _bad_cell(cell)
                if why:
                    raise LogFormatError(f"{source}: row {line}, column '{name}': {why}")
    return lines, data


def parse_log(text: str, source: str = "<log>") -> FtLog:
    """Parse the CSV text of a force-torque log (see the module docstring for the format).

    Raises
    ------
    LogFormatError
        Empty text, missing or duplicated column, a cell that is not a finite number, a short row,
        decreasing time or a zero normal; the message names the row and the column.
    """
    stream = io.StringIO(text)
    reader = csv.reader(stream)
    try:
        header, line = _header(reader, source)
        index, has_normal = _column_index(header, source, line)
        body = stream.read()
        data = _fast_rows(body, index)
        if data is None:
            reader = csv.reader(io.StringIO(body))
            _, data = _parse_rows(reader, index, source, offset=line)
    except csv.Error as exc:
        raise LogFormatError(f"{source}: row {line + reader.line_num}: not valid CSV ({exc})") from None

    def line_of(k: int) -> int:  # only on error: the file line of data row k
        return _parse_rows(csv.reader(io.StringIO(body)), index, source, offset=line)[0][k]

    _check_rows(data, line_of, has_normal, source)
    vec = {v: data[:, 1 + 3 * k: 4 + 3 * k] for k, v in enumerate(VECTORS)}
    n = data[:, 19:22] if has_normal else None
    grippers = (GripperSamples(vec[f"f{g}"], vec[f"tau{g}"], vec[f"p{g}"]) for g in (1, 2))
    return make_log(data[:, 0], *grippers, n=n, source=source)


def _check_rows(data: np.ndarray, line_of, has_normal: bool, source: str) -> None:
    """Row-level checks that name the offending row (``line_of(k)``): time order, zero normal."""
    dt = np.diff(data[:, 0])
    if np.any(dt < 0):
        k = int(np.argmax(dt < 0)) + 1
        raise LogFormatError(f"{source}: row {line_of(k)}, column 't': time goes backwards; sort the samples by time")
    if has_normal:
        zero = np.linalg.norm(data[:, 19:22], axis=1) == 0
        if np.any(zero):
            raise LogFormatError(f"{source}: row {line_of(int(np.argmax(zero)))}, column 'nx': the normal nx, ny, nz is zero")


def read_log(path: str | os.PathLike, sensor_rotations: Mapping[int, np.ndarray] | None = None) -> FtLog:
    """Read a force-torque log CSV file.

    Parameters
    ----------
    path : path-like
        CSV file (format: module docstring, docs/estimation.md).
    sensor_rotations : mapping {1: (3, 3), 2: (3, 3)}, optional
        Rotation of each arm's sensor frame in the tray frame, applied to its force and torque
        (:func:`to_tray_frame`); an arm left out is already in the tray frame.

    Raises
    ------
    LogFormatError
        The file is missing, not text, or malformed (row and column named).
    """
    path = Path(path)
    if not path.is_file():
        raise LogFormatError(f"log file not found: {path}")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise LogFormatError(f"{path}: row 1: not a text (CSV) file") from None
    log = parse_log(text, source=str(path))
    return to_tray_frame(log, sensor_rotations) if sensor_rotations else log


# ---------------------------------------------------------------------------- frames
def check_rotation(R, name: str = "rotation") -> np.ndarray:
    """Validate a rotation matrix (3, 3): orthonormal with determinant +1 (to 1e-6)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise InputError(f"{name}: expected a finite 3x3 rotation matrix, got shape {R.shape}")
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise InputError(f"{name}: not a rotation (R R^T != I or det(R) != 1)")
    return R


def to_tray_frame(log: FtLog, rotations: Mapping[int, np.ndarray]) -> FtLog:
    """Express each arm's wrench in the tray frame: ``f_i <- R_i f_i``, ``tau_i <- R_i tau_i``.

    Parameters
    ----------
    log : FtLog
        Log whose wrenches (columns ``f_i, tau_i``) are in the sensor frames.
    rotations : mapping {arm: ndarray (3, 3)}
        ``R_i`` = orientation of sensor i's frame in the tray frame (columns: the sensor axes in
        tray coordinates). Arms 1 and 2; one may be missing (identity). The torque must already be
        about the grasp point (only the frame's orientation changes here).
    """
    out = {}
    for arm, R in rotations.items():
        if arm not in (1, 2):
            raise InputError(f"sensor frame for arm {arm!r}: arms are 1 and 2")
        R = check_rotation(R, f"sensor frame of arm {arm}")
        out[f"f{arm}"] = getattr(log, f"f{arm}") @ R.T
        out[f"tau{arm}"] = getattr(log, f"tau{arm}") @ R.T
    return replace(log, **out)


# ---------------------------------------------------------------------------- writing
def format_log(log: FtLog, comments: list[str] | None = None) -> str:
    """CSV text of a log: optional ``#`` comment lines, the header, one row per sample.

    Floats are written with ``repr`` (shortest round-trip form), so reading the text back gives
    the same numbers exactly. The normal columns are written when ``log.has_normal``.
    """
    names = list(COLUMNS) + (list(NORMAL_COLUMNS) if log.has_normal else [])
    blocks = [log.t[:, None]] + [getattr(log, v) for v in VECTORS] + ([log.n] if log.has_normal else [])
    data = np.hstack(blocks)
    lines = [f"# {c}" for c in (comments or [])]
    lines.append(",".join(names))
    lines.extend(",".join(map(repr, row)) for row in data.tolist())
    return "\n".join(lines) + "\n"


def write_log(path: str | os.PathLike, log: FtLog, comments: list[str] | None = None) -> Path:
    """Write a log as CSV, atomically (:func:`dmgplan.core.jsonio.atomic_write`); returns the path."""
    return atomic_write(path, format_log(log, comments))
