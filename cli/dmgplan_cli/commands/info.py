"""``dmgplan info DMG.json``: what a DMG holds (counts, components, arcs, resolution, provenance)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ..common import emit_json, handle_errors, setup_logging


def _mm(x: float | None) -> str:
    return "?" if x is None else f"{x * 1000:g} mm"


def _fmt_stats(s: dict[str, float] | None, unit: str, scale: float = 1.0, digits: int = 1) -> str:
    if s is None:
        return "-"
    return "/".join(f"{s[k] * scale:.{digits}f}" for k in ("min", "mean", "max")) + f" {unit} (min/mean/max)"


def format_summary(s: dict[str, Any], max_components: int = 20) -> str:
    """Human-readable text of :func:`dmgplan.dmg.summary.dmg_summary` (one fact per line)."""
    tray, res, build, arcs = s["tray"], s["resolution"], s["build"], s["arcs"]
    lines = [f"DMG {s['file'] or ''}  ({s['schema']}, identity {s['identity']})"]
    mesh = tray.get("mesh") or "?"
    extra = []
    if tray.get("units"):
        extra.append(str(tray["units"]))
    if tray.get("scale") not in (None, 1, 1.0):
        extra.append(f"scale {tray['scale']:g}")
    if tray.get("sha256"):
        extra.append(f"sha256 {tray['sha256'][:12]}")
    lines.append(f"tray        {tray.get('name') or '?'}: mesh {mesh}" + (f" ({', '.join(extra)})" if extra else ""))
    if tray.get("format"):
        lines.append(f"format      {tray['format']}")
    if tray.get("defects") is not None:
        d = tray["defects"]
        ok = not any(d.get(k) for k in ("holes", "open_edges", "self_intersections"))
        lines.append(f"mesh        {d.get('holes', 0)} hole(s), {d.get('open_edges', 0)} open edge(s), "
                     f"{d.get('self_intersections', 0)} self-intersection(s)"
                     + (" (closed, clean)" if ok else " (built on what is there)"))
    if s.get("gripper"):
        g = s["gripper"]
        lines.append(f"gripper     {g['name']}: max opening {_mm(g['max_opening_m'])}, finger {_mm(g['finger_length_m'])}, "
                     f"{g['boxes']} boxes")
    for i, said in enumerate(s.get("assumed") or []):
        lines.append(("assumed     " if i == 0 else "            ") + said)
    r = [f"step {_mm(res['step_m'])}"]
    if res.get("angle_step_deg") is not None:
        r.append(f"angle step {res['angle_step_deg']:g} deg ({res.get('angle_samples') or '?'} angles)")
    if res.get("slide_step_m") is not None:
        r.append(f"slide step {_mm(res['slide_step_m'])}")
    if res.get("rotation_weight_m_per_rad"):
        r.append(f"rotation weight {res['rotation_weight_m_per_rad']:g} m/rad")
    lines.append("resolution  " + (", ".join(r) if res.get("step_m") is not None else "unknown (not built by dmgplan)"))
    if build.get("time_s") is not None:
        lines.append(f"build       {build['time_s']:.3f} s, dmgplan {build.get('dmgplan_version') or '?'}, "
                     f"{build.get('points_sampled')} reachable points sampled")
    lines.append(f"nodes       {s['nodes']} on {s['points']} points, {s['isolated_nodes']} without edges")
    lines.append(f"edges       {s['edges']}, length {_fmt_stats(s['edge_length_m'], 'mm', 1000.0)}")
    hist = ", ".join(f"{v} with {k}" for k, v in sorted(arcs["per_point"].items(), key=lambda kv: int(kv[0])))
    lines.append(f"arcs        {_fmt_stats(arcs['length_deg'], 'deg')}; points: {hist or '-'}")
    lines.append(f"            {arcs['points_with_several_arcs']} point(s) with 2 or more arcs (one node per arc)")
    lines.append(f"components  {s['n_components']}")
    for c in s["components"][:max_components]:
        n = c["normal"]
        lines.append(f"  {c['id']:>4}  {c['nodes']:>6} nodes  normal ({n[0]:+.3f}, {n[1]:+.3f}, {n[2]:+.3f})")
    if len(s["components"]) > max_components:
        lines.append(f"  ... {len(s['components']) - max_components} more (use --json for all)")
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    """Add the ``info`` command to ``app``."""

    @app.command("info")
    @handle_errors
    def info(
        dmg_file: Path = typer.Argument(..., metavar="DMG.json", help="A DMG JSON file (dmgplan build / import-dmg)."),
        as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON instead of text."),
    ) -> None:
        """Summarise a DMG: nodes, edges, components (normals, node counts), arcs per node, resolution, build time,
        tray identity.

        Text on stdout by default; --json prints the same facts as JSON (lengths in m, angles in degrees, keys say
        which).

        Example: dmgplan info paper_tray.dmg.json
        """
        setup_logging(False)
        from dmgplan.dmg.graph import DMG
        from dmgplan.dmg.summary import dmg_summary

        s = dmg_summary(DMG.load(dmg_file), source=str(dmg_file))
        if as_json:
            emit_json(s)
        else:
            typer.echo(format_summary(s))
