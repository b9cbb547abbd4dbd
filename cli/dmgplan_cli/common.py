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


def err(msg: str) -> None:
    """Print one message line to stderr."""
    typer.echo(msg, err=True)


class _StderrHandler(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        prefix = "warning: " if record.levelno >= logging.WARNING else ""
        typer.echo(f"dmgplan: {prefix}{record.getMessage()}", err=True)


def setup_logging(quiet: bool = False) -> None:
    """Route the library's log records to stderr (warnings only when ``quiet``)."""
    for h in list(LOG.handlers):
        if isinstance(h, _StderrHandler):
            LOG.removeHandler(h)
    LOG.addHandler(_StderrHandler())
    LOG.setLevel(logging.WARNING if quiet else logging.INFO)
    LOG.propagate = False


def handle_errors(fn: Callable) -> Callable:
    """Decorator for command functions: library errors become one line and an exit code."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except DmgplanError as exc:
            err(error_line(exc))
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            err("dmgplan: interrupted; no output file was written")
            raise typer.Exit(130) from None
        except BrokenPipeError:
            raise typer.Exit(0) from None
        except Exception as exc:  # noqa: BLE001 - last line of defence: never a traceback
            if os.environ.get("DMGPLAN_DEBUG"):
                raise
            err(f"dmgplan: internal error: {type(exc).__name__}: {exc} (set DMGPLAN_DEBUG=1 for a traceback and please report it)")
            raise typer.Exit(1) from None

    return wrapper


def emit_text(text: str, out: Path | None = None) -> None:
    """Write text to ``out`` (atomically) or, when ``out`` is None or ``-``, to stdout."""
    if out is None or str(out) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        from dmgplan.io.jsonio import atomic_write

        atomic_write(out, text)


def emit_json(obj: Any, out: Path | None = None, indent: int | None = 1) -> None:
    """Write a JSON document to ``out`` (atomically) or to stdout."""
    from dmgplan.io.jsonio import dumps

    emit_text(dumps(obj, indent=indent) + "\n", out)


def progress_callback(enabled: bool, label: str):
    """A ``(done, total)`` callback drawing a rich progress bar on stderr, or None.

    Drawn only when ``enabled`` and stderr is a terminal. Returns ``(callback, close)``.
    """
    if not enabled or not sys.stderr.isatty():
        return None, lambda: None
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    prog = Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                    console=Console(stderr=True), transient=True)
    prog.start()
    task = prog.add_task(label, total=None)

    def cb(done: int, total: int) -> None:
        prog.update(task, completed=done, total=total)

    return cb, prog.stop
