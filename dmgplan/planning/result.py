"""Typed, frozen results of the planners, which also read as the JSON documents they are.

:class:`Plan` is what :meth:`dmgplan.planning.planner.Planner.plan` returns: the ``dmgplan.plan/1``
document (docs/plan.md) held as is (nothing is copied), read through typed properties (``plan.order``,
``plan.paths``, ...) or as a read-only mapping (``plan["order"]``, ``plan.get(...)``, ``dict(plan)``,
iteration over the keys). :meth:`Plan.to_dict` is the wire format, byte for byte what the planner
made. :class:`ResultDocument` is the part shared with the gait (:class:`dmgplan.gait.result.GaitPlan`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, eq=False)
class ResultDocument(Mapping[str, Any]):
    """A result document: a read-only mapping over its JSON dict, with typed properties.

    Attributes
    ----------
    document : dict
        The JSON-ready document (the wire format); read it, do not change it.
    """

    document: dict[str, Any]

    # ------------------------------------------------------------------ mapping
    def __getitem__(self, key: str) -> Any:
        return self.document[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.document)

    def __len__(self) -> int:
        return len(self.document)

    def __contains__(self, key: object) -> bool:
        return key in self.document

    def __repr__(self) -> str:
        return f"{type(self).__name__}(schema={self.schema!r}, keys={len(self.document)})"

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready document (a new top-level dict; the values are shared, not copied)."""
        return dict(self.document)

    def with_blocks(self, **blocks: Any):
        """A result of the same type with top-level ``blocks`` added or replaced (this one is unchanged)."""
        return type(self)({**self.document, **blocks})

    # ------------------------------------------------------------------ typed views
    @property
    def schema(self) -> str:
        """The document's schema tag."""
        return self.document.get("schema", "")

    @property
    def start(self) -> dict[str, dict[str, Any]]:
        """Start grasps by gripper (``"1"``, ``"2"``): node, position (m), normal, angle (rad), ..."""
        return self.document["start"]

    @property
    def targets(self) -> dict[str, dict[str, Any]]:
        """Final grasps by gripper (``"1"``, ``"2"``), in the form of :attr:`start`."""
        return self.document["targets"]

    @property
    def paths(self) -> list[dict[str, Any]]:
        """The grippers' in-hand paths in execution order: gripper, nodes, positions (m), length_m, ..."""
        return self.document["paths"]

    @property
    def order(self) -> list[int] | None:
        """Which gripper moves when (e.g. ``[2, 1]``)."""
        return self.document.get("order")

    @property
    def com(self) -> list[float]:
        """The COM planned for (m, tray frame)."""
        return self.document["com"]

    @property
    def collision_free(self) -> bool:
        """Whether the whole timed motion of both grippers was found free of collisions."""
        return bool(self.document.get("collision_free", True))

    @property
    def duration_s(self) -> float:
        """Duration of the timed trajectory (s)."""
        return float(self.document["trajectory"]["duration_s"])

    @property
    def samples(self) -> list[dict[str, Any]]:
        """The trajectory's samples: t (s), gripper, position (m), normal, angle (rad)."""
        return self.document["trajectory"]["samples"]

    @property
    def limit_violations(self) -> list[dict[str, Any]]:
        """Poses at which an arm exceeds its force or torque limit."""
        return self.document.get("limit_violations", [])


@dataclass(frozen=True, eq=False, repr=False)
class Plan(ResultDocument):
    """A balance plan (``dmgplan.plan/1``, docs/plan.md): targets, ordered paths, trajectory, wrenches."""

    @property
    def start_nodes(self) -> dict[int, int]:
        """Start node of each gripper."""
        return {int(g): int(s["node"]) for g, s in self.start.items()}

    @property
    def target_nodes(self) -> dict[int, int]:
        """Target node of each gripper."""
        return {int(g): int(s["node"]) for g, s in self.targets.items()}

    @property
    def alternatives(self) -> list[dict[str, Any]]:
        """The four alternatives of Algorithm 1."""
        return self.document["alternatives"]
