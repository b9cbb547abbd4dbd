"""Printing a benchmark's result: a heading line with the machine's load, then a markdown table."""

from __future__ import annotations

import os


def print_table(heading: str, columns: list[str], rows: list, align: str | None = None) -> None:
    """Print ``heading`` (with the core count and load average appended), a blank line and a
    markdown table of ``rows`` (sequences of cells) under ``columns``.

    ``align``: one character per column, ``l`` or ``r`` (default: the first left, the rest right).
    """
    load = os.getloadavg()
    print(f"{heading}; {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}.")
    print()
    align = align or "l" + "r" * (len(columns) - 1)
    print("| " + " | ".join(columns) + " |")
    print("|" + "|".join("---" if a == "l" else "---:" for a in align) + "|")
    for r in rows:
        print("| " + " | ".join(map(str, r)) + " |")
