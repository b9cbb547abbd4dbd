"""Well-formedness first: a plan or gait that fails its schema, holds a NaN or infinity, or names
what does not exist is bad input (exit 2), reported with the JSON path of the first bad value.

The schema and finiteness checks are ``dmgplan validate``'s (:func:`dmgplan.io.validate.validate_document`);
:func:`check_references` adds what a schema cannot say: grippers 1 and 2, node ids inside the DMG,
a non-empty trajectory, a wrench profile with one entry per sample.
"""

from __future__ import annotations

from typing import Any

from dmgplan.core import schemas
from dmgplan.errors import InputError


def _path(parts) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def _bad(source: str, parts, what: str) -> InputError:
    return InputError(f"{source}: {_path(parts)}: {what}")


def check_document(doc: Any, source: str = "plan") -> str:
    """Schema and finiteness of a plan or gait; returns ``"plan"`` or ``"gait"``.

    Raises
    ------
    InputError
        Not a plan or gait, a schema violation, or a NaN / infinity (its JSON path named).
    """
    from dmgplan.io.validate import validate_document

    if isinstance(doc, dict) and doc.get("schema") not in (schemas.PLAN, schemas.GAIT):
        raise InputError(f"{source}: $.schema: expected a plan ({schemas.PLAN}) or a gait ({schemas.GAIT}), "
                         f"got {doc.get('schema')!r}")
    name = validate_document(doc, source)
    return "plan" if name == schemas.PLAN else "gait"


def _node(source: str, parts, value, n: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < n:
        raise _bad(source, parts, f"node {value!r} does not exist in the DMG (nodes 0..{n - 1})")


def _gripper(source: str, parts, value) -> None:
    if value not in (1, 2) or isinstance(value, bool):
        raise _bad(source, parts, f"gripper {value!r}: grippers are 1 and 2")


def _runs(doc: dict) -> tuple[str, list]:
    if "gait" in doc:
        return "gait.runs", doc["gait"]["runs"]
    return "paths", doc["paths"]


def check_references(doc: dict, n_nodes: int, source: str = "plan") -> None:
    """Grippers, node ids, a non-empty trajectory and a profile with one entry per sample.

    Raises
    ------
    InputError
        Naming the JSON path of the first bad value.
    """
    ends = ("start", "reached") if "gait" in doc else ("start", "targets")
    for key in ends:
        for g in ("1", "2"):
            _node(source, (key, g, "node"), doc[key][g]["node"], n_nodes)
    key, runs = _runs(doc)
    for i, run in enumerate(runs):
        _gripper(source, (*key.split("."), i, "gripper"), run["gripper"])
        if not run["nodes"]:
            raise _bad(source, (*key.split("."), i, "nodes"), "an empty path")
        for j, v in enumerate(run["nodes"]):
            _node(source, (*key.split("."), i, "nodes", j), v, n_nodes)
    samples = doc["trajectory"]["samples"]
    if not samples:
        raise _bad(source, ("trajectory", "samples"), "an empty trajectory: no sample to check")
    for i, s in enumerate(samples):
        _gripper(source, ("trajectory", "samples", i, "gripper"), s["gripper"])
    wp = doc["wrench_profile"]
    for k in ("t", "force_N", "torque_Nm", "force_error_N", "torque_error_Nm"):
        if len(wp[k]) != len(samples):
            raise _bad(source, ("wrench_profile", k), f"{len(wp[k])} entries for {len(samples)} trajectory samples")
    for i, f in enumerate(wp["force_N"]):
        if not isinstance(f, list) or len(f) != 2:
            raise _bad(source, ("wrench_profile", "force_N", i), "expected [|f1|, |f2|] (N)")
    for i, v in enumerate(doc.get("limit_violations", [])):
        if not isinstance(v.get("index"), int) or not 0 <= v["index"] < len(samples):
            raise _bad(source, ("limit_violations", i, "index"), f"{v.get('index')!r} is not a sample index")
