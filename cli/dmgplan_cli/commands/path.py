"""``dmgplan path --dmg FILE --from REF --to REF``: one gripper's in-hand path, around obstacles."""

from __future__ import annotations

from pathlib import Path

import typer

from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command, parse_numbers

BOX_FORM = "CX CY CZ SX SY SZ (box centre and full size, m, tray frame)"


def register(app: typer.Typer) -> None:
    """Add the ``path`` command to ``app``."""

    @app.command("path", cls=numbers_command(P.numbers("--object-box")))
    @handle_errors
    def path(
        dmg_file: Path = typer.Option(..., "--dmg", help="DMG JSON file (dmgplan build / import-dmg)."),
        source: str = typer.Option(..., "--from", help="Start node: an id (12) or a label of an imported DMG (1:0)."),
        target: str = typer.Option(..., "--to", help="Goal node: an id or a label."),
        object_box: P.ObjectBox = [],  # noqa: B006 - typer's declaration, never mutated
        block: P.Block = False,
        penalty_factor: P.PenaltyFactor = 1000.0,
        gripper: P.Gripper = None,
        out: P.out("the path JSON") = None,
        quiet: P.Quiet = False,
    ) -> None:
        """Shortest in-hand path of one gripper between two DMG nodes (Dijkstra), around box obstacles.

        Edges whose slide sweeps the gripper body through an obstacle get their cost multiplied by --penalty-factor
        (or are removed with --block); the JSON lists them under penalised_edges (edge index -> obstacle names).
        Exit code 1 when the goal cannot be reached.

        Example: dmgplan path --dmg paper_tray.dmg.json --from 12 --to 340 --object-box 0.0 -0.09 0.02 0.04 0.04 0.03
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        from dmgplan.dmg.graph import DMG
        from dmgplan.dmg.obstacles import Obstacle
        from dmgplan.planning.inhand import plan_inhand_path

        boxes = []
        for i, spec in enumerate(object_box, start=1):
            v = parse_numbers(spec, "--object-box", (6,), BOX_FORM)
            boxes.append(Obstacle.box(v[:3], v[3:], name=f"box{i}"))
        dmg = DMG.load(dmg_file)
        res = plan_inhand_path(dmg, source, target, boxes, gripper=gripper, factor=penalty_factor, block=block)
        emit_json(res.to_dict(dmg), out)
        if not quiet:
            pen = f", {len(res.penalised)} penalised edge(s)" if res.penalised else ""
            err(f"dmgplan: path {res.nodes[0]} -> {res.nodes[-1]}: {len(res.nodes) - 1} step(s), "
                f"{res.length * 1000:.1f} mm, cost {res.cost:.4g}{pen}")
