"""Validate dmgplan documents (DMG, plan, gait, estimate, ...) against the shipped JSON Schemas.

Every JSON document dmgplan writes names its format in a top-level ``"schema"`` key
(``"dmgplan.dmg/1"``, ``"dmgplan.plan/1"``, ...). The schemas are the files
``dmgplan/schemas/*.schema.json``; each declares the name it validates in
``properties.schema.const``, so a schema added there is picked up without code changes.

:func:`validate_document` checks one document: the schema by name (jsonschema, draft 2020-12),
then, for a DMG, the semantic checks of :meth:`dmgplan.dmg.graph.DMG.from_dict` (edges naming existing
nodes, unit normals, ...). :func:`validate_file` reads a JSON file or a JSON lines file (one
document per line, e.g. a batch's ``plans.jsonl``). A problem raises :class:`DocumentError` (an
:class:`~dmgplan.errors.InputError`, CLI exit 2) naming the file, the line, the JSON path of the
first problem (``$.nodes[3].position``) and what is wrong.
"""

from __future__ import annotations

import functools
import json
import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from dmgplan.core import schemas as tags
from dmgplan.errors import DocumentError, InputError

MAX_MESSAGE = 240
"""Longest problem description kept in a message (jsonschema quotes whole instances)."""


@dataclass
class Report:
    """What :func:`validate_file` checked.

    Attributes
    ----------
    source : str
    kinds : Counter
        Number of documents per schema name.
    lines : int or None
        Number of documents of a JSON lines file (None for a single JSON document).
    details : list of str
        Per-document facts (a DMG's node and edge counts, ...).
    """

    source: str
    kinds: Counter = field(default_factory=Counter)
    lines: int | None = None
    details: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """One line: ``ok: FILE: dmgplan.plan/1`` or ``ok: FILE: 1000 lines (998 dmgplan.plan/1, ...)``."""
        kinds = ", ".join(f"{n} {k}" for k, n in sorted(self.kinds.items()))
        what = f"{self.lines} lines ({kinds})" if self.lines is not None else kinds
        extra = f"; {'; '.join(self.details)}" if self.details and self.lines is None else ""
        return f"ok: {self.source}: {what}{extra}"


@functools.cache
def schemas() -> dict[str, dict]:
    """The shipped schemas by the document name they validate (``dmgplan.dmg/1`` -> schema)."""
    out = {}
    for entry in sorted(resources.files("dmgplan").joinpath("schemas").iterdir(), key=lambda p: p.name):
        if not entry.name.endswith(".schema.json"):
            continue
        schema = json.loads(entry.read_text())
        name = schema.get("properties", {}).get("schema", {}).get("const")
        if isinstance(name, str):
            out[name] = schema
    return out


@functools.cache
def _validator(name: str):
    from jsonschema import Draft202012Validator

    schema = schemas()[name]
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


def json_path(parts) -> str:
    """``$.nodes[3].position`` from a path of keys and indices."""
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if str(p).isidentifier() else f"[{json.dumps(p)}]")
    return out


def _short(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= MAX_MESSAGE else text[: MAX_MESSAGE - 3] + "..."


def validate_document(doc: Any, source: str = "document") -> str:
    """Validate one document; returns its schema name.

    Raises
    ------
    DocumentError
        No ``schema`` key, an unknown schema name, a schema violation (its JSON path named) or,
        for a DMG, an inconsistency found by :meth:`DMG.from_dict`.
    """
    known = ", ".join(sorted(schemas()))
    if isinstance(doc, Mapping) and not isinstance(doc, dict):  # a typed result reads as its document
        doc = dict(doc)
    if not isinstance(doc, dict):
        raise DocumentError(f"{source}: $: expected a JSON object with a 'schema' key, got {type(doc).__name__}")
    name = doc.get("schema")
    if name is None:
        raise DocumentError(f"{source}: $.schema: missing; a dmgplan document names its format ({known})")
    if not isinstance(name, str) or name not in schemas():
        raise DocumentError(f"{source}: $.schema: unknown document kind {name!r}; this dmgplan validates {known}")
    from jsonschema.exceptions import best_match

    bad = _first_non_finite(doc)
    if bad is not None:
        raise DocumentError(f"{source}: {json_path(bad[0])}: {bad[1]!r} is not a finite number (NaN and infinities are not JSON)")
    error = best_match(_validator(name).iter_errors(doc))
    if error is not None:
        raise DocumentError(f"{source}: {json_path(error.absolute_path)}: {_short(error.message)} (schema {name})")
    if name == tags.DMG:
        problem = _dmg_problem(doc)
        if problem is not None:
            raise DocumentError(f"{source}: {json_path(problem[0])}: {problem[1]}")
        from dmgplan.dmg.graph import DMG

        try:  # whatever else loading checks
            DMG.from_dict(doc, source=source)
        except InputError as exc:
            raise DocumentError(f"{exc} ($)") from None
    return name


def _first_non_finite(obj, path=()) -> tuple[tuple, float] | None:
    """Path and value of the first NaN or infinity (Python's json reads them; JSON has none)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return path, obj
    items = obj.items() if isinstance(obj, dict) else enumerate(obj) if isinstance(obj, list) else ()
    for k, v in items:
        found = _first_non_finite(v, path + (k,))
        if found is not None:
            return found
    return None


def _dmg_problem(doc: dict) -> tuple[tuple, str] | None:
    """The first inconsistency of a schema-valid DMG that a schema cannot express, with its path."""
    nodes, edges = doc["nodes"], doc["edges"]
    n = len(nodes)
    for i, nd in enumerate(nodes):
        if nd["id"] != i:
            return ("nodes", i, "id"), f"node ids must be 0..{n - 1} in order, got {nd['id']} at position {i}"
        if len(nd["arcs"]) != 1:
            return ("nodes", i, "arcs"), f"{len(nd['arcs'])} arcs; dmgplan nodes carry one arc each"
        norm = sum(c * c for c in nd["normal"]) ** 0.5
        if abs(norm - 1.0) > 1e-6:
            return ("nodes", i, "normal"), f"{nd['normal']} is not a unit vector (length {norm:g})"
    for k, e in enumerate(edges):
        for end in ("u", "v"):
            if not 0 <= e[end] < n:
                return ("edges", k, end), f"node {e[end]} does not exist (nodes 0..{n - 1})"
        if e["u"] == e["v"]:
            return ("edges", k), f"a self-loop at node {e['u']}"
    return None


def _details(doc: dict) -> str:
    if doc.get("schema") == tags.DMG:
        return f"{len(doc['nodes'])} nodes, {len(doc['edges'])} edges, {len(doc.get('components', []))} component(s)"
    return ""


def validate_text(text: str, source: str = "<text>") -> Report:
    """Validate the text of a JSON document or of a JSON lines file (one document per line)."""
    report = Report(source)
    body = text.lstrip("\ufeff")
    if not body.strip():
        raise DocumentError(f"{source}: empty file; expected a JSON document or JSON lines")
    try:
        doc = json.loads(body)
    except json.JSONDecodeError as exc:
        lines = body.splitlines()
        if exc.msg != "Extra data" or sum(1 for ln in lines if ln.strip()) < 2:
            raise DocumentError(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
        report.lines = 0
        for i, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
            except json.JSONDecodeError as e:
                raise DocumentError(f"{source}: line {i}: not valid JSON ({e.msg} at column {e.colno})") from None
            report.kinds[validate_document(d, f"{source}: line {i}")] += 1
            report.lines += 1
        return report
    report.kinds[validate_document(doc, source)] += 1
    detail = _details(doc)
    if detail:
        report.details.append(detail)
    return report


def validate_file(path: str | Path) -> Report:
    """Validate a JSON or JSON lines file written by dmgplan (or by hand)."""
    path = Path(path)
    if not path.is_file():
        raise DocumentError(f"file not found: {path}" if not path.exists() else f"{path} is not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise DocumentError(f"{path}: not a text (JSON) file") from None
    return validate_text(text, str(path))
