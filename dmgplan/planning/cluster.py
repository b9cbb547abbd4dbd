"""Batches of balance plans on a Dask cluster (the ``dask`` extra: dask + distributed).

The planner (tray, DMG, objects, options) is scattered to every worker once
(``client.scatter(..., broadcast=True)``): each worker unpickles it -- rebuilding its FCL geometry
and slide samples -- once, and keeps it, with its caches (shortest-path trees, obstacle hits), for
every chunk of rows it is given. Rows go in contiguous chunks; at most a few chunks per worker are
in flight, and results are yielded in row order as they arrive. A row that fails to plan is an
error line, as in a local batch; a worker that is lost has its chunks recomputed elsewhere by Dask
(``allowed-failures``), and a chunk that raises an unexpected error is retried (``retries``).

The planner mutates its DMG's costs while it plans, so one planner must not run two chunks at
once: a worker with several threads runs its chunks one after the other (a lock per planner).
Start workers with ``--nthreads 1`` and as many processes as cores (``dask worker ADDRESS
--nworkers N --nthreads 1``).
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Iterator, Sequence

from dmgplan.errors import InputError

CHUNK = 16
"""Rows per task (large enough to amortise the scheduler's per-task overhead, ~1 ms)."""

_LOCKS: dict[int, threading.Lock] = {}
_LOCKS_GUARD = threading.Lock()


def _lock_for(planner) -> threading.Lock:
    with _LOCKS_GUARD:
        return _LOCKS.setdefault(id(planner), threading.Lock())


def _plan_chunk(planner, rows: Sequence, mass: float | None, lines: bool, deterministic: bool) -> list:
    """Plan rows on a worker, one chunk at a time per planner (its DMG costs are mutable state)."""
    from dmgplan.planning.rows import plan_line, plan_row

    with _lock_for(planner):
        if lines:
            return [plan_line(planner, r, mass, deterministic) for r in rows]
        return [plan_row(planner, r, mass) for r in rows]


def connect(address: str):
    """A :class:`distributed.Client` for a scheduler address (``tcp://HOST:PORT``).

    Raises :class:`InputError` when the ``dask`` extra is not installed or nothing answers there.
    """
    try:
        from distributed import Client
    except ImportError:
        raise InputError("a Dask scheduler needs the dask extra: pip install 'dmgplan[dask]'") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None


def map_rows(client, planner, rows: Sequence, mass: float | None = None, *, lines: bool = False,
             chunk: int = CHUNK, in_flight: int | None = None, retries: int = 2) -> Iterator:
    """Plan ``rows`` on the cluster of ``client``; yields results in row order.

    Parameters
    ----------
    client : distributed.Client
    planner : dmgplan.planning.planner.Planner
        Sent once to every worker (it must pickle: objects made by the library do).
    rows : sequence of ComRow
    mass : float, optional
        Objects' mass (kg) for rows without one.
    lines : bool
        Yield ``(exit_code, json_line)`` (serialised on the workers) instead of dicts. Timings are
        zeroed on the workers when ``DMGPLAN_DETERMINISTIC=1`` is set here, in the client.
    chunk : int
        Rows per task.
    in_flight : int, optional
        Chunks submitted ahead of the one being read (default 4 per worker thread).
    retries : int
        Retries of a chunk whose task raised (a lost worker's chunks are recomputed anyway).
    """
    from dmgplan.core.jsonio import deterministic_env

    if chunk < 1:
        raise InputError(f"chunk must be >= 1, got {chunk}")
    rows = list(rows)
    if not rows:
        return
    deterministic = deterministic_env()
    threads = sum(client.nthreads().values()) or 1
    window = in_flight or 4 * threads
    shared = client.scatter(planner, broadcast=True, hash=False)
    chunks = (rows[i:i + chunk] for i in range(0, len(rows), chunk))
    pending: deque = deque()
    try:
        for part in chunks:
            pending.append(client.submit(_plan_chunk, shared, part, mass, lines, deterministic, pure=False,
                                         retries=retries))
            while len(pending) >= window:
                yield from pending.popleft().result()
        while pending:
            yield from pending.popleft().result()
    finally:
        for fut in pending:
            fut.cancel()
        del shared
