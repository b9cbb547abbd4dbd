"""Shared CLI plumbing: error handling, logging to stderr, JSON output, progress bars.

The CLI only parses, calls the library and prints. Data (JSON) goes to stdout or to ``--out``
(written atomically); messages and progress go to stderr. A :class:`dmgplan.errors.DmgplanError`
becomes one line ``dmgplan: error: ...`` and its exit code (2 bad input, 1 infeasible); Ctrl-C
exits 130; any other exception prints one line and exits 1 (set ``DMGPLAN_DEBUG=1`` for the
traceback).
"""

from __future__ import annotations

import functools
import logging
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from dmgplan.errors import DmgplanError

LOG = logging.getLogger("dmgplan")

FLAGS = {
    "units": "--units", "shard": "--shard", "jobs": "--jobs", "com": "--com", "start": "--start",
    "tolerance": "--tolerance", "solver": "--solver", "max_expansions": "--max-expansions", "name": "--name",
    "step": "--step", "out": "--out", "profile": "--profile", "gate": "--gate", "tray": "--tray",
    "mode": "--mode", "topics": "--topics", "max_skew": "--max-skew", "time_range": "--time-range", "fps": "--fps",
    "max_frames": "--max-frames", "urdf": "--urdf", "ee": "--ee1/--ee2", "robot": "--robot", "arms": "--arms",
    "tray_pose": "--tray-pose", "joints": "--joints",
}
"""Library parameter -> the CLI flag that sets it."""


def error_line(exc: DmgplanError) -> str:
    """The one stderr line of a library error, naming the flag of the parameter it is about."""
    flag = FLAGS.get(getattr(exc, "param", None) or "")
    return f"dmgplan: error: {flag}: {exc}" if flag else f"dmgplan: error: {exc}"


_PENDING: list[str] = []  # status lines said once the command succeeds or finds no solution (bad input: its error only)


def later(msg: str) -> None:
    """Say ``msg`` on stderr once the command has succeeded or found no solution (what that rests on), before its
    next message; dropped on bad input."""
    if msg not in _PENDING:
        _PENDING.append(msg)


def flush_later() -> None:
    """Print the lines of :func:`later` now."""
    lines, _PENDING[:] = list(_PENDING), []
    for line in lines:
        typer.echo(line, err=True)


def err(msg: str) -> None:
    """Print one message line to stderr (after the pending lines of :func:`later`)."""
    flush_later()
    typer.echo(msg, err=True)


class _StderrHandler(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        prefix = {logging.WARNING: "warning: ", logging.ERROR: "error: ", logging.DEBUG: "debug: "}.get(record.levelno, "")
        typer.echo(f"dmgplan: {prefix}{record.getMessage()}", err=True)


LEVELS = {"debug": logging.DEBUG, "info": logging.INFO, "warning": logging.WARNING, "error": logging.ERROR}
_VERBOSITY: list[str] = []  # the level of -v / --log-level, when given


def set_verbosity(level: str) -> None:
    """The level of ``-v/--verbose`` (debug) or ``--log-level LEVEL``; refused with exit 2 when unknown."""
    if level.lower() not in LEVELS:
        raise typer.BadParameter(f"--log-level must be one of {', '.join(LEVELS)}, got {level!r}")
    _VERBOSITY[:] = [level.lower()]


def reset_verbosity() -> None:
    """Forget ``-v``/``--log-level``: each invocation of the CLI (also in one process, as in tests) starts
    at the default level."""
    _VERBOSITY.clear()


def quiet_level(quiet: bool) -> bool:
    """Whether status lines are left out: ``--quiet``, or ``--log-level warning``/``error``."""
    return quiet or bool(_VERBOSITY and LEVELS[_VERBOSITY[0]] > logging.INFO)


def setup_logging(quiet: bool = False) -> None:
    """Route the library's log records to stderr (warnings only when ``quiet``; ``-v``/``--log-level``
    decide when given)."""
    for h in list(LOG.handlers):
        if isinstance(h, _StderrHandler):
            LOG.removeHandler(h)
    LOG.addHandler(_StderrHandler())
    LOG.setLevel(LEVELS[_VERBOSITY[0]] if _VERBOSITY else logging.WARNING if quiet else logging.INFO)
    LOG.propagate = False


def handle_errors(fn: Callable) -> Callable:
    """Decorator for command functions: library errors become one line and an exit code."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        _PENDING.clear()
        try:
            result = fn(*args, **kwargs)
            flush_later()
            return result
        except typer.Exit as exc:
            if not exc.exit_code:
                flush_later()
            _PENDING.clear()
            raise
        except DmgplanError as exc:
            if exc.exit_code != 1:  # bad input: what was assumed is moot; no solution: it is what it rests on
                _PENDING.clear()
            err(error_line(exc))
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            _PENDING.clear()
            err("dmgplan: interrupted; no output file was written")
            raise typer.Exit(130) from None
        except BrokenPipeError:
            raise typer.Exit(0) from None
        except Exception as exc:  # noqa: BLE001 - last line of defence: never a traceback
            if os.environ.get("DMGPLAN_DEBUG"):
                raise
            _PENDING.clear()
            err(f"dmgplan: internal error: {type(exc).__name__}: {exc} (set DMGPLAN_DEBUG=1 for a traceback and please report it)")
            raise typer.Exit(1) from None

    return wrapper


def emit_text(text: str, out: Path | None = None) -> None:
    """Write text to ``out`` (:func:`dmgplan.core.jsonio.atomic_write`: atomically for a regular file,
    through for a pipe, a terminal or a link's target) or, when ``out`` is None or ``-``, to stdout."""
    if out is None or str(out) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        from dmgplan.core.jsonio import atomic_write

        atomic_write(out, text)


def stdout_is_terminal() -> bool:
    """True when stdout is an interactive terminal (not a pipe, a file or a test's capture)."""
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):
        return False


def emit_json(obj: Any, out: Path | None = None, indent: int | None = 1) -> None:
    """Write a JSON document to ``out`` or to stdout, compactly (one line per array or sample).

    With no ``--out`` on a terminal the document is not printed (the summary on stderr is what a
    person reads): one line says how to get it (``--out FILE``, ``--out -`` or a pipe).
    """
    from dmgplan.core.jsonio import dumps, dumps_compact

    if out is None and stdout_is_terminal():
        lines = dumps_compact(obj).count("\n") + 1
        err(f"dmgplan: the JSON document ({lines} lines) is not printed on a terminal: "
            "give --out FILE, --out - or pipe it (| jq .)")
        return
    text = dumps(obj) if indent is None else dumps_compact(obj)
    emit_text(text + "\n", out)


def progress_callback(enabled: bool, label: str, unit: str = "steps"):
    """A ``(done, total)`` callback drawing a labelled rich progress bar on stderr, or None.

    The bar shows ``label``, done/total ``unit``, the rate, the time elapsed and the time left; it
    is drawn only when ``enabled`` and stderr is a terminal, from the first report on (work that never
    reports, such as a DMG read from the cache, shows no bar). Returns ``(callback, close)``; the
    callback's ``relabel(text)`` replaces the label of a bar that is drawn (a later phase of the same
    work, such as encoding the frames drawn) and shows it at once.
    """
    if not enabled or not sys.stderr.isatty():
        return None, lambda: None
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    prog = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn(unit),
                    TaskProgressColumn(), TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                    TextColumn("elapsed,"), TimeRemainingColumn(), TextColumn("left"), console=Console(stderr=True),
                    transient=True)
    import time

    state: dict = {}  # the bar starts with the first report: work that never reports (a cache hit) draws none

    def cb(done: int, total: int | None) -> None:
        if not state:
            prog.start()
            state.update(task=prog.add_task(label, total=None, rate=""), t0=time.perf_counter())
        dt = time.perf_counter() - state["t0"]
        rate = f"{done / dt:.1f} {unit}/s" if dt > 0.5 and done else ""  # no rate from a first instant
        prog.update(state["task"], completed=done, total=total or None, rate=rate)

    def relabel(text: str) -> None:
        if state:
            prog.update(state["task"], description=text)
            prog.refresh()

    cb.relabel = relabel
    return cb, lambda: state and prog.stop()
