"""The gait planner's typed, frozen result: the ``dmgplan.gait/1`` document read as a plan.

:class:`GaitPlan` is what :meth:`dmgplan.gait.planner.GaitPlanner.plan` returns. Like a
:class:`~dmgplan.planning.result.Plan` it holds its JSON document as is and reads as a mapping of
it; its :attr:`~GaitPlan.targets` are the grasps it reaches and its :attr:`~GaitPlan.paths` its runs
of slides in execution order, so that figures and the pose export read plans and gaits alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

from dmgplan.planning.result import ResultDocument


@dataclass(frozen=True, eq=False, repr=False)
class GaitPlan(ResultDocument):
    """A limit-keeping gait (``dmgplan.gait/1``, docs/gaits.md)."""

    @property
    def targets(self) -> dict[str, dict[str, Any]]:
        """The grasps the gait reaches, by gripper (its ``reached`` block)."""
        return self.document.get("targets") or self.document["reached"]

    @cached_property
    def paths(self) -> list[dict[str, Any]]:
        """The gait's runs of slides as paths (gripper, nodes, positions, length_m, penalised_edges)."""
        if "paths" in self.document:
            return self.document["paths"]
        runs = (self.document.get("gait") or {}).get("runs") or []
        return [{"gripper": r["gripper"], "nodes": r.get("nodes", []), "positions": r.get("positions", []),
                 "length_m": r.get("length_m", 0.0), "penalised_edges": r.get("penalised_edges", [])} for r in runs]

    @property
    def order(self) -> list[int] | None:
        """Which gripper slides when, run by run."""
        return self.document.get("order") or (self.document.get("gait") or {}).get("order")

    @property
    def runs(self) -> list[dict[str, Any]]:
        """The gait's runs of slides as the document records them."""
        return (self.document.get("gait") or {}).get("runs") or []
