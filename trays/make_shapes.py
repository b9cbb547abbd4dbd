"""Write the procedural tray meshes of ``trays/`` (run from anywhere: ``python trays/make_shapes.py``).

Each mesh is described by a :mod:`dmgplan.geometry.shapes` function and written as a binary STL in
millimetres next to the bundled meshes (``trays/meshes/``); its tray config is the YAML of the
same name in ``trays/``. Re-running the script rewrites identical files.

- ``meshes/l_plate.stl``: an L-shaped acrylic plate, two 300 x 120 mm arms, 5 mm thick, with an
  80 mm round hole at the elbow (``dmgplan.geometry.shapes.l_plate_with_hole``). Nothing about it is a
  rectangle: a concave corner, a hole, two arms at right angles.
- ``meshes/handle_tray.stl``: a 360 x 240 mm serving tray, 5 mm thick, with a 6 mm rim raised
  12 mm all round, a 110 x 40 mm handle slot near each short end and four 8 mm feet
  (``dmgplan.geometry.columns.handle_tray``): one closed surface, every face horizontal or vertical.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dmgplan.core.jsonio import atomic_write
from dmgplan.geometry.columns import handle_tray
from dmgplan.geometry.shapes import l_plate_with_hole

HERE = Path(__file__).resolve().parent

SHAPES = {
    "l_plate.stl": lambda: l_plate_with_hole(length=300.0, width=120.0, thickness=5.0, hole_radius=40.0, segments=64),
    "handle_tray.stl": handle_tray,
}


def main(argv: list[str] | None = None) -> None:
    """Write every shape of :data:`SHAPES` into ``--out`` (default ``trays/meshes``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "meshes", help="folder to write the STL files into")
    args = ap.parse_args(argv)
    for name, make in SHAPES.items():
        mesh = make()
        path = atomic_write(args.out / name, mesh.export(file_type="stl"))
        print(f"wrote {path}: {len(mesh.faces)} faces, watertight {mesh.is_watertight}, "
              f"volume {mesh.volume / 1000:.1f} cm^3 (mm units)")


if __name__ == "__main__":
    main()
