"""One row of a batch (:class:`ComRow`) planned: the plan with its row number and id, or the row's error line.

Shared by the local batch (:mod:`dmgplan.planning.batch`) and the Dask workers
(:mod:`dmgplan.planning.cluster`), which plan the same rows the same way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from dmgplan.core import schemas
from dmgplan.errors import DmgplanError

ERROR_SCHEMA = schemas.PLAN_ERROR
"""The schema of a failed row."""


@dataclass(frozen=True)
class ComRow:
    """One row of a COM file: 1-based ``row`` number (data rows), values or the parse error."""

    row: int
    com: tuple[float, ...] | None = None
    mass: float | None = None
    id: str | None = None
    error: str | None = None


def plan_row(planner, row: ComRow, mass: float | None = None) -> Mapping[str, Any]:
    """One row planned: the plan with ``row`` and ``id`` added (a new :class:`~dmgplan.planning.result.Plan`),
    or an error line (never raises for a :class:`DmgplanError`). ``mass``: objects' mass (kg) when the
    row has none."""
    if row.error is not None:
        return {"schema": ERROR_SCHEMA, "row": row.row, "id": row.id, "error": row.error, "exit_code": 2}
    try:
        plan = planner.plan(row.com, row.mass if row.mass is not None else mass)
    except DmgplanError as exc:
        return {"schema": ERROR_SCHEMA, "row": row.row, "id": row.id, "error": str(exc), "exit_code": exc.exit_code}
    return plan.with_blocks(row=row.row, id=row.id)


def plan_line(planner, row: ComRow, mass: float | None = None, deterministic: bool | None = None) -> tuple[int, str]:
    """One row as ``(exit code, JSON line)`` (:func:`dmgplan.core.jsonio.dumps`; ``deterministic`` as there)."""
    from dmgplan.core.jsonio import dumps

    rec = plan_row(planner, row, mass)
    return int(rec.get("exit_code", 0)), dumps(rec, deterministic=deterministic) + "\n"
