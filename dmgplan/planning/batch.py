"""Batches of balance plans: many COMs from a CSV, in several processes, sharded across machines.

A COM file is a CSV with a header naming its columns: ``x, y`` (required), ``z``, ``mass``
(objects' mass, kg) and ``id`` (optional), lengths in metres (or millimetres with ``mm=True``).
Every row gives one JSON line: the plan (with ``row`` and ``id`` added), or an error line
``{"schema": "dmgplan.plan-error/1", "row": i, "error": ..., "exit_code": 1|2}`` -- a bad row never
stops the batch.

Parallel runs fork worker processes after the DMG and the planner are loaded, so the workers share
them (copy-on-write); results come back in row order. ``shard=(k, n)`` keeps the k-th of n
contiguous slices of the rows (1-based), so that a CI matrix can split a batch; concatenating the
shards' outputs in k order gives the unsharded output.
"""

from __future__ import annotations

import csv
import io
import math
import multiprocessing
import os
import signal
from collections.abc import Iterator
from pathlib import Path

from dmgplan.errors import InputError
from dmgplan.planning.rows import ComRow, plan_line, plan_row


def read_com_file(path: str | os.PathLike, mm: bool = False) -> list[ComRow]:
    """Read a COM CSV; rows that cannot be parsed become :class:`ComRow` with ``error`` set.

    Raises :class:`InputError` only for a missing/empty file or a header without ``x`` and ``y``.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"COM file not found: {path}")
    text = path.read_text(errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{path} is empty; expected a CSV with a header 'x,y[,z][,mass][,id]'")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header = [h.strip().lower() for h in next(reader)]
    if "x" not in header or "y" not in header:
        raise InputError(f"{path}: the header must name columns x and y (and optionally z, mass, id), got {header}")
    col = {h: i for i, h in enumerate(header)}
    scale = 1e-3 if mm else 1.0
    rows = []
    for k, rec in enumerate(reader, start=1):
        try:
            vals = {}
            for name in ("x", "y", "z", "mass"):
                if name in col and col[name] < len(rec) and rec[col[name]].strip() != "":
                    cell = rec[col[name]].strip()
                    try:
                        v = float(cell)
                    except ValueError:
                        raise InputError(f"column {name!r}: {cell!r} is not a number") from None
                    if not math.isfinite(v):
                        raise InputError(f"column {name!r}: {cell!r} is not finite")
                    vals[name] = v
                elif name in ("x", "y"):
                    raise InputError(f"column {name!r} is missing")
            com = (vals["x"] * scale, vals["y"] * scale) + ((vals["z"] * scale,) if "z" in vals else ())
            ident = rec[col["id"]].strip() if "id" in col and col["id"] < len(rec) else None
            rows.append(ComRow(k, com, vals.get("mass"), ident))
        except InputError as exc:
            rows.append(ComRow(k, error=f"{path.name} row {k}: {exc}"))
    return rows


def shard_rows(rows: list, shard: tuple[int, int] | None) -> list:
    """The k-th of n contiguous slices of ``rows`` (``shard=(k, n)``, 1-based); all when None."""
    if shard is None:
        return rows
    k, n = shard
    if not (isinstance(k, int) and isinstance(n, int) and n >= 1 and 1 <= k <= n):
        raise InputError(f"shard index {k} is out of 1..{n}" if isinstance(n, int) and n >= 1 else
                         f"the number of shards must be >= 1, got {n}", param="shard")
    lo = (k - 1) * len(rows) // n
    hi = k * len(rows) // n
    return rows[lo:hi]


_PLANNER = None
_DEFAULT_MASS = None


def _plan_row(row: ComRow) -> dict:
    return plan_row(_PLANNER, row, _DEFAULT_MASS)


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the parent, which stops the pool (no traceback per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker_init() -> None:
    """Set up a forked pool worker: Ctrl-C left to the parent, the allocator tuned for plans."""
    _ignore_sigint()
    tune_allocator()


MMAP_THRESHOLD = 16 << 20
"""Allocations (bytes) at least this large are mapped from the OS by glibc (:func:`tune_allocator`)."""

TRIM_THRESHOLD = 128 << 20
"""Free memory (bytes) glibc keeps at the top of the heap before giving it back (:func:`tune_allocator`)."""


def tune_allocator() -> bool:
    """Let glibc's malloc keep and reuse freed memory instead of mapping it afresh for every plan.

    A plan allocates and frees the same few arrays of about 0.7 MB (the grid's pair-cost matrices)
    at every row; above glibc's mmap threshold each is mapped and unmapped again, and every page
    of it faults on first touch (half of a worker's system time and a tenth of its CPU). Raising
    the mmap threshold to :data:`MMAP_THRESHOLD` and the trim threshold to
    :data:`TRIM_THRESHOLD` (``mallopt``) keeps them in the heap. Process-wide: the batch workers
    call it, and the CLI for its own process; a library caller may. Returns False (and changes
    nothing) where the C library has no ``mallopt`` (not glibc).
    """
    try:
        import ctypes

        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's malloc.h
    return bool(mallopt(m_mmap_threshold, MMAP_THRESHOLD)) and bool(mallopt(m_trim_threshold, TRIM_THRESHOLD))


def _plan_line(row: ComRow) -> tuple[int, str]:
    """One row as (exit code, JSON line): serialised in the worker, so only text crosses processes."""
    return plan_line(_PLANNER, row, _DEFAULT_MASS)


def _map(fn, planner, rows: list[ComRow], mass: float | None, jobs: int) -> Iterator:
    """``fn`` over the rows in row order, in ``jobs`` forked workers that share ``planner``."""
    global _PLANNER, _DEFAULT_MASS
    if jobs < 1:
        raise InputError(f"the number of worker processes must be >= 1, got {jobs}", param="jobs")
    _PLANNER, _DEFAULT_MASS = planner, mass
    try:
        if jobs == 1 or len(rows) < 2:
            for r in rows:
                yield fn(r)
            return
        ctx = multiprocessing.get_context("fork")
        with ctx.Pool(jobs, initializer=_worker_init) as pool:
            chunk = max(1, min(16, len(rows) // (4 * jobs)))
            yield from pool.imap(fn, rows, chunksize=chunk)
    finally:
        _PLANNER = _DEFAULT_MASS = None


def run_batch(planner, rows: list[ComRow], mass: float | None = None, jobs: int = 1, client=None) -> Iterator[dict]:
    """Plan every row (in row order), in ``jobs`` forked processes sharing ``planner``.

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
    rows : list of ComRow
    mass : float, optional
        Objects' mass (kg) for rows without a ``mass`` column.
    jobs : int
        Worker processes (1: in this process).
    client : distributed.Client, optional
        Plan on this Dask cluster instead (:mod:`dmgplan.planning.cluster`; ``jobs`` is ignored).

    Yields
    ------
    dict
        A plan (with ``row``, ``id``) or an error line.
    """
    if client is not None:
        from dmgplan.planning.cluster import map_rows

        yield from map_rows(client, planner, rows, mass, lines=False)
        return
    yield from _map(_plan_row, planner, rows, mass, jobs)


def run_batch_lines(planner, rows: list[ComRow], mass: float | None = None, jobs: int = 1,
                    client=None) -> Iterator[tuple[int, str]]:
    """As :func:`run_batch`, but yields ``(exit_code, json_line)`` serialised in the workers
    (deterministic :func:`dmgplan.core.jsonio.dumps`; ``exit_code`` 0 for a plan)."""
    if client is not None:
        from dmgplan.planning.cluster import map_rows

        yield from map_rows(client, planner, rows, mass, lines=True)
        return
    yield from _map(_plan_line, planner, rows, mass, jobs)


def plan_many(planner, rows, mass: float | None = None, *, jobs: int = 1, client=None,
              lines: bool = False) -> Iterator:
    """Plan many COMs, in row order: here, in ``jobs`` forked processes, or on a Dask cluster.

    Parameters
    ----------
    planner : dmgplan.planning.planner.Planner
    rows : iterable of ComRow or of COMs
        :class:`ComRow` (from :func:`read_com_file`), or COMs ``(x, y[, z])`` (m), numbered from 1.
    mass : float, optional
        Objects' mass (kg) for rows without one.
    jobs : int
        Local worker processes (1: in this process); ignored with ``client``.
    client : distributed.Client, optional
        A Dask client (the ``dask`` extra): the planner travels once to each worker, rows go in
        chunks, results come back in row order; a lost worker's chunks are recomputed by Dask.
    lines : bool
        Yield ``(exit_code, json_line)`` instead of dicts.

    Yields
    ------
    dict or (int, str)
        Plans (with ``row``, ``id``) or error lines (``dmgplan.plan-error/1``), in row order.
    """
    rows = [r if isinstance(r, ComRow) else ComRow(i, tuple(float(v) for v in r)) for i, r in enumerate(rows, start=1)]
    if lines:
        yield from run_batch_lines(planner, rows, mass, jobs, client)
    else:
        yield from run_batch(planner, rows, mass, jobs, client)
