"""``dmgplan import-dmg DIR``: convert the authors' DMG text files to a dmgplan DMG JSON."""

from __future__ import annotations

from pathlib import Path

import typer

from dmgplan.dmg.authors import load_authors_dmg

from .. import params as P
from ..common import emit_json, err, handle_errors, quiet_level, setup_logging
from ..multivalue import numbers_command


def register(app: typer.Typer) -> None:
    """Add the ``import-dmg`` command to ``app``."""

    @app.command("import-dmg", cls=numbers_command())
    @handle_errors
    def import_dmg(
        folder: Path = typer.Argument(..., help="Folder with the authors' graph_<name>.txt, node_angle_<name>.txt, "
                                                "node_component_<name>.txt, component_normal_<name>.txt, node_position_<name>.txt."),
        out: P.out("the DMG JSON") = None,
        name: str | None = typer.Option(None, "--name", help="The files' common suffix, e.g. tray_13_20 "
                                                              "(default: detected from the single graph_*.txt)."),
        quiet: P.Quiet = False,
    ) -> None:
        """Import a DMG written by the authors' C++ code (their text format) as dmgplan DMG JSON.

        Angles are converted to dmgplan's convention, positions are the authors' mid-plane grasp points (width 0),
        edge length = Euclidean distance. See docs/dmg_import.md.

        Example: dmgplan import-dmg tests/data/dmg_tray_13_20 --out authors.dmg.json
        """
        quiet = quiet_level(quiet)
        setup_logging(quiet)
        dmg = load_authors_dmg(folder, name)
        emit_json(dmg.to_dict(), out)
        if not quiet:
            n_sv = len(set(dmg.point.tolist()))
            dest = f" -> {out}" if out is not None and str(out) != "-" else ""
            err(f"dmgplan: imported {folder}: {dmg.n_nodes} nodes on {n_sv} supervoxels, {dmg.n_edges} edges, "
                f"{dmg.n_components()} component(s){dest}")
