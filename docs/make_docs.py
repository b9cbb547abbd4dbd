"""Regenerate every page of docs/ whose numbers come from runs, and check them against a fresh run.

Usage::

    python docs/make_docs.py                  # every page below, then the tutorial (docs/make_figures.py)
    python docs/make_docs.py --only plan      # one page (comma-separated names), no tutorial
    python docs/make_docs.py --check          # fresh runs must give the committed pages' numbers
    python docs/make_docs.py --check --only plan

A page ``docs/NAME.md`` is generated from ``docs/NAME.template.md`` (the names are :data:`PAGES`;
``docs/README.template.md`` gives the checkout's README.md); edit the template, never the page. In a template:

- a fenced block opened with ```` ```console run ```` (indented or not) is run: each ``$ dmgplan ARGS`` line runs in the
  page's scratch folder (through the CLI, in-process), in order, and the lines under it become its
  real output (stderr; stdout too, cut after :data:`STDOUT_LINES` lines, or ``#stdout N`` at the end
  of the line to show N lines). A command that exits with a code other than 0 must say so with
  ``#exits N``; the page then shows ``$ echo $?`` and the code. ``$ cat FILE`` prints a file of the
  scratch folder;
- ``<!-- write FILE`` up to ``-->``: the lines between are written to FILE (not shown);
- ``<!-- run ARGS -->``: a command run for its files (not shown);
- ``<!-- py`` up to ``-->``: Python run in the namespace of the values (helpers, tables; not shown);
- ``{{= EXPR}}`` or ``{{= EXPR | FORMAT}}``: the value of a Python expression, formatted
  (``format(value, FORMAT)``), computed once every command of the page has run. It sees ``J(file)`` (a JSON document of the scratch folder),
  ``JL(file)`` (a JSONL file's documents), ``C("module:NAME")`` (a constant of the code, for
  defaults), ``page_dir`` (the scratch folder), ``root`` (the checkout), ``page_run(ARGS)`` (runs ``dmgplan ARGS``), ``np``, ``math``, ``json``, ``mm(v)`` (metres as ``"12.3"`` mm strings of a vector) and
  ``dist_mm(a, b)``;
- ``{{measured_on}}``: the line naming the machine and date the page's timings were measured on.

Timings (:data:`make_figures.TIMING`: seconds after "in", "took", "time", ...) are not compared by
``--check``; every other number is. Each page's scratch folder holds a copy of ``trays/`` and
``tests/data/``; all pages share one fresh DMG cache. The whole regeneration takes about a minute
(without the tutorial).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import platform
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import make_figures as mf  # noqa: E402  (the tutorial's generator: its runner, timing mask and drift)

PAGES = ("plan", "estimation", "robot", "dmg", "gaits", "README")
"""Pages generated from ``docs/<name>.template.md``: ``docs/<name>.md``, and the checkout's README.md."""


def page_path(name: str, folder: Path | None = None) -> Path:
    """Where page ``name`` is written: ``<folder>/<name>.md`` (README.md in the checkout's root by default)."""
    if folder is None:
        folder = ROOT if name == "README" else HERE
    return folder / f"{name}.md"

STDOUT_LINES = 12
"""Lines of a command's stdout a page shows by default."""

LONG_LINE = 400
"""Characters of one output line a page shows (longer lines end in ``...``)."""

_DIRECTIVE = re.compile(r"(?P<write>^<!-- write (?P<file>\S+)\n(?P<body>.*?)^-->\n)|(?P<run>^<!-- run (?P<args>.+?) -->\n)"
                        r"|(?P<block>^(?P<indent> *)```console run\n(?P<lines>.*?)^(?P=indent)```$)|(?P<value>\{\{=\s*(?P<expr>.+?)\s*\}\})"
                        r"|(?P<measured>\{\{measured_on\}\})|(?P<py>^<!-- py\n(?P<code>.*?)^-->\n)", re.S | re.M)
_EXITS = re.compile(r"\s*#exits\s+(\d+)\s*$")
_STDOUT = re.compile(r"\s*#stdout\s+(\d+)\s*$")


def measured_on() -> str:
    """The line naming this machine and today's date (the label of a page's timings)."""
    return (f"{mf.MEASURED_ON} {platform.machine()} ({os.cpu_count()} CPUs, Python {platform.python_version()}), "
            f"{time.strftime('%Y-%m-%d', time.gmtime())}; they vary from machine to machine.")


def _clip(line: str) -> str:
    return line if len(line) <= LONG_LINE else line[:LONG_LINE - 3] + "..."


class Page:
    """One page's scratch folder, its runs and the namespace of its ``{{= ...}}`` values."""

    def __init__(self, work: Path):
        self.work = work
        self.runner = mf.Runner(work)
        self._json: dict[str, object] = {}
        self.env = {"J": self.json, "JL": self.jsonl, "C": constant, "np": np, "math": math, "json": json,
                    "mm": mm, "dist_mm": dist_mm, "page_dir": work, "root": ROOT,
                    "page_run": lambda line: self.invoke(line)}

    def json(self, name: str):
        """A JSON document of the scratch folder (read once after each run)."""
        if name not in self._json:
            self._json[name] = json.loads((self.work / name).read_text())
        return self._json[name]

    def jsonl(self, name: str) -> list:
        return [json.loads(x) for x in (self.work / name).read_text().splitlines() if x.strip()]

    def invoke(self, line: str, expect: int = 0):
        self._json.clear()
        _, res = self.runner.run(line, expect=expect, show=False)
        return res

    def console(self, body: str) -> str:
        """The output block of a ``console run`` block."""
        out = []
        for line in body.splitlines():
            if not line.startswith("$ "):
                continue
            cmd = line[2:].strip()
            if cmd.startswith("cat "):
                out.append(line)
                out += [_clip(x) for x in (self.work / cmd[4:].strip()).read_text().rstrip("\n").splitlines()]
                continue
            if not cmd.startswith("dmgplan "):
                raise RuntimeError(f"console run: only '$ dmgplan ...' and '$ cat FILE' lines run, got {line!r}")
            m = _EXITS.search(cmd)
            expect = int(m.group(1)) if m else 0
            cmd = _EXITS.sub("", cmd)
            s = _STDOUT.search(cmd)
            shown = int(s.group(1)) if s else STDOUT_LINES
            cmd = _STDOUT.sub("", cmd)
            res = self.invoke(cmd[len("dmgplan "):], expect)
            out.append(f"$ {cmd}")
            lines = res.stdout.rstrip("\n").splitlines()
            out += [_clip(x) for x in lines[:shown]]
            if len(lines) > shown:
                out.append(f"... ({len(lines) - shown} more lines)")
            out += [_clip(x) for x in res.stderr.rstrip("\n").splitlines()]
            if res.exit_code:
                out += ["$ echo $?", str(res.exit_code)]
        return "```console\n" + "\n".join(out) + "\n```"

    def value(self, expr: str) -> str:
        code, _, fmt = expr.partition(" | ")
        v = eval(compile(code, "<page>", "eval"), self.env)  # noqa: S307 - our own templates
        return format(v, fmt.strip()) if fmt else str(v)


def constant(ref: str):
    """The value of ``module:NAME`` (a default of the code, so that a page says the code's value)."""
    mod, _, name = ref.partition(":")
    obj = importlib.import_module(mod)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def mm(v, digits: int = 1) -> str:
    """A vector (m) as ``"(x, y, z)"`` in mm."""
    return "(" + ", ".join(f"{x * 1000:.{digits}f}" for x in np.atleast_1d(v)) + ")"


def dist_mm(a, b) -> float:
    """Distance (mm) between two points given in m."""
    return float(np.linalg.norm(np.subtract(a, b)) * 1000.0)


def render(name: str, template: str, work: Path) -> str:
    """The page of ``template``, its commands run in ``work``."""
    page = Page(work)

    def one(m: re.Match) -> str:
        if m.group("write"):
            (work / m.group("file")).write_text(m.group("body"))
            return ""
        if m.group("run"):
            page.invoke(m.group("args").removeprefix("dmgplan "))
            return ""
        if m.group("block"):
            pad = m.group("indent")
            body = "\n".join(x[len(pad):] if x.startswith(pad) else x for x in m.group("lines").splitlines())
            return "\n".join(pad + x if x else x for x in page.console(body).splitlines())
        if m.group("measured"):
            return measured_on()
        if m.group("py"):
            exec(compile(m.group("code"), f"<docs/{name}.template.md>", "exec"), page.env)  # noqa: S102 - our own
            return ""
        try:
            return page.value(m.group("expr"))
        except Exception as exc:
            raise RuntimeError(f"docs/{name}.template.md: {{{{= {m.group('expr')}}}}}: {type(exc).__name__}: {exc}") from exc

    def later(m: re.Match) -> str:
        return m.group(0) if m.group("value") else one(m)

    text = _DIRECTIVE.sub(later, template)  # commands, files and code in page order,
    text = _DIRECTIVE.sub(one, text)        # then the values, from what the page's commands left
    return (f"<!-- Generated by docs/make_docs.py from docs/{name}.template.md: edit the template, then run "
            "`python docs/make_docs.py`. -->\n\n" + text)


def _scratch(base: Path, name: str) -> Path:
    work = base / name
    work.mkdir()
    shutil.copytree(ROOT / "trays", work / "trays")
    shutil.copytree(ROOT / "tests" / "data", work / "tests" / "data")
    return work


def generate(names, out: Path | None = None) -> dict[str, float]:
    """Write each page (:func:`page_path` in ``out``, or in place); returns the seconds each took."""
    took = {}
    with tempfile.TemporaryDirectory(prefix="dmgplan-docs-") as tmp:
        old = os.environ.get("DMGPLAN_CACHE")
        os.environ["DMGPLAN_CACHE"] = str(Path(tmp) / "cache")
        os.environ["COLUMNS"] = "100"
        try:
            for name in names:
                t0 = time.perf_counter()
                text = render(name, (HERE / f"{name}.template.md").read_text(), _scratch(Path(tmp), name))
                from dmgplan.core.jsonio import atomic_write

                atomic_write(page_path(name, out), text)
                took[name] = time.perf_counter() - t0
        finally:
            if old is None:
                os.environ.pop("DMGPLAN_CACHE", None)
            else:
                os.environ["DMGPLAN_CACHE"] = old
    return took


def check(names) -> int:
    """Regenerate ``names`` in a scratch folder; 1 when a committed page's numbers (not timings) differ."""
    bad = 0
    with tempfile.TemporaryDirectory(prefix="dmgplan-docs-check-") as tmp:
        generate(names, Path(tmp))
        for name in names:
            diff = mf.drift(page_path(name).read_text(), page_path(name, Path(tmp)).read_text())
            if diff:
                bad = 1
                print(f"make_docs: {page_path(name).relative_to(ROOT)} differs from a fresh run (timings aside); run "
                      "`python docs/make_docs.py` and commit the result:\n" + "\n".join(diff[:60]))
            else:
                print(f"make_docs: {page_path(name).relative_to(ROOT)} matches a fresh run (timings aside)")
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help=f"comma-separated pages of {', '.join(PAGES)} (default: all, then the tutorial)")
    ap.add_argument("--check", action="store_true", help="compare the pages with a fresh run; exit 1 on a difference")
    ap.add_argument("--no-tutorial", action="store_true", help="leave docs/tutorial.md and its figures alone")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "cli"))
    names = PAGES if args.only is None else tuple(n.strip() for n in args.only.split(","))
    unknown = sorted(set(names) - set(PAGES))
    if unknown:
        ap.error(f"unknown page(s) {unknown}; pages: {', '.join(PAGES)}")
    tutorial = args.only is None and not args.no_tutorial
    if args.check:
        return max(check(names), mf.check() if tutorial else 0)
    t0 = time.perf_counter()
    for name, s in generate(names).items():
        print(f"make_docs: wrote {page_path(name).relative_to(ROOT)} in {s:.1f} s")
    if tutorial:
        mf.main([])
    print(f"make_docs: done in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
