"""Options that take a variable number of numbers, such as ``--com X Y [Z]``.

Click options have a fixed number of values, and typer has no list-of-tuples options. A command
made with :func:`numbers_command` regroups, before parsing, the numbers that follow each listed
option into one argument (``--com 0.04 -0.03`` -> ``--com "0.04 -0.03"``); the command declares
the option as ``str`` (or ``list[str]`` when repeatable) and reads it with :func:`parse_numbers`.
Negative numbers are taken as values, not as options.

The same pass renames the hidden old spellings of :data:`ALIASES` to today's flag and takes out
the verbosity flags ``-v/--verbose`` and ``--log-level LEVEL``, which every command accepts
anywhere on its line (:func:`dmgplan_cli.common.set_verbosity`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from typer.core import TyperCommand

from dmgplan.errors import InputError


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


ALIASES = {"--obstacle-box": "--object-box", "--dmg-step": "--step"}
"""Old spellings -> the flag every command now uses (hidden: help shows the new one only)."""


def verbosity(args: list[str]) -> tuple[list[str], str | None]:
    """``args`` without ``-v``/``-vv``/``--verbose``/``--log-level LEVEL``, and the level they ask for."""
    out, level, i = [], None, 0
    while i < len(args):
        tok = args[i]
        if tok == "--":
            out.extend(args[i:])
            break
        if tok in ("-v", "--verbose") or (tok.startswith("-v") and set(tok[1:]) == {"v"}):
            level = "debug"
        elif tok == "--log-level" and i + 1 < len(args):
            level = args[i + 1]
            i += 1
        elif tok.startswith("--log-level="):
            level = tok.split("=", 1)[1]
        else:
            out.append(tok)
        i += 1
    return out, level


def group_numbers(args: list[str], options: Mapping[str, int]) -> list[str]:
    """Join the numbers following each option of ``options`` (at most that many) into one argument;
    old spellings (:data:`ALIASES`) become today's flags."""
    out: list[str] = []
    i = 0
    while i < len(args):
        tok = ALIASES.get(args[i], args[i])
        if "=" in tok and tok.split("=", 1)[0] in ALIASES:
            name, value = tok.split("=", 1)
            tok = f"{ALIASES[name]}={value}"
        out.append(tok)
        i += 1
        if tok == "--":
            out.extend(args[i:])
            break
        if tok in options:
            j = i
            while j < len(args) and j - i < options[tok] and _is_number(args[j]):
                j += 1
            if j > i:
                out.append(" ".join(args[i:j]))
                i = j
    return out


def numbers_command(options: Mapping[str, int] | None = None) -> type[TyperCommand]:
    """A typer command class whose options in ``options`` (name -> max count) take several numbers,
    which accepts the old spellings of :data:`ALIASES` and the verbosity flags anywhere."""
    options = dict(options or {})

    class NumbersCommand(TyperCommand):
        def parse_args(self, ctx, args):  # noqa: D102 - click API
            from .common import set_verbosity

            args, level = verbosity(list(args))
            if level is not None:
                set_verbosity(level)
            return super().parse_args(ctx, group_numbers(args, options))

    return NumbersCommand


def parse_numbers(text: str | None, option: str, counts: tuple[int, ...], what: str) -> tuple[float, ...] | None:
    """Numbers of a grouped option value; None stays None.

    Raises :class:`InputError` naming the option and the expected form ``what`` (e.g. ``X Y [Z] (m)``).
    """
    if text is None:
        return None
    parts = text.split()
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) not in counts or len(vals) != len(parts) or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{option} expects {what}, got {text!r}")
    return vals
