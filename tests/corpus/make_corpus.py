"""Write the bad-input corpus (tests/corpus/files/) used by tests/cli/test_corpus.py.

Every file is generated here, deterministically (fixed seeds, no timestamps), so that the corpus
can be regenerated and reviewed: ``python tests/corpus/make_corpus.py``. The expected outcome of each
case (command line, exit code, a phrase of the message) is in ``tests/corpus/cases.yaml``.

The files are small on purpose: meshes are boxes of 12 triangles, DMGs have 20 nodes, logs a few
rows. Only numpy is needed (no dmgplan import), so that a broken library cannot break the corpus.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FILES = HERE / "files"

# the paper tray's plate, in mm: x -136..164, y -100..100, z 0..5 (trays/paper_tray.yaml)
PLATE_MM = ((-136.0, -100.0, 0.0), (164.0, 100.0, 5.0))


# ---------------------------------------------------------------------------- meshes
def box(lo, hi) -> np.ndarray:
    """Triangles (12, 3, 3) of an axis-aligned box, counter-clockwise seen from outside."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], dtype=float)
    f = [(0, 2, 1), (0, 3, 2),  # bottom (-z)
         (4, 5, 6), (4, 6, 7),  # top (+z)
         (0, 1, 5), (0, 5, 4),  # -y
         (2, 3, 7), (2, 7, 6),  # +y
         (1, 2, 6), (1, 6, 5),  # +x
         (3, 0, 4), (3, 4, 7)]  # -x
    return v[np.array(f)]


def _normal(t) -> np.ndarray:
    n = np.cross(t[1] - t[0], t[2] - t[0])
    ln = np.linalg.norm(n)
    return n / ln if ln > 0 else n


def stl_binary(tris) -> bytes:
    tris = np.asarray(tris, dtype=float)
    out = [b"dmgplan corpus".ljust(80, b" "), struct.pack("<I", len(tris))]
    for t in tris:
        out.append(struct.pack("<12fH", *_normal(t), *t.ravel(), 0))
    return b"".join(out)


def stl_ascii(tris, name="plate", fmt=repr, newline="\n") -> str:
    lines = [f"solid {name}"]
    for t in tris:
        n = _normal(t) if np.all(np.isfinite(t)) else np.zeros(3)
        lines.append(f"  facet normal {n[0]:g} {n[1]:g} {n[2]:g}")
        lines.append("    outer loop")
        for p in t:
            lines.append("      vertex " + " ".join(fmt(float(c)) for c in p))
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    return newline.join(lines) + newline


def obj_text(tris, header="") -> str:
    verts, faces, index = [], [], {}
    for t in tris:
        ids = []
        for p in t:
            key = tuple(p)
            if key not in index:
                index[key] = len(verts) + 1
                verts.append(key)
            ids.append(index[key])
        faces.append(ids)
    lines = [header] if header else []
    lines += [f"v {x:g} {y:g} {z:g}" for x, y, z in verts]
    lines += ["f " + " ".join(map(str, f)) for f in faces]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- DMGs
def two_component_dmg() -> dict:
    """A hand-made DMG on the paper tray (metres): 10 nodes in the left band (component 0) and 10 in
    the right band (component 1), arcs pointing out over the nearest short edge (the right arcs wrap
    through 0), edges between 8-neighbours."""
    nodes, pts = [], []
    for comp, xs, mid in ((0, (-0.126, -0.116), math.pi), (1, (0.144, 0.154), 0.0)):
        for x in xs:
            for y in (-0.04, -0.02, 0.0, 0.02, 0.04):
                i = len(nodes)
                s, e = (mid - 0.6) % (2 * math.pi), (mid + 0.6) % (2 * math.pi)
                nodes.append({"id": i, "position": [x, y, 0.005], "normal": [0.0, 0.0, 1.0], "width": 0.005,
                              "arcs": [[round(s, 12), round(e, 12)]], "component": comp, "point": i})
                pts.append((comp, x, y))
    edges = []
    for i, (ci, xi, yi) in enumerate(pts):
        for j, (cj, xj, yj) in enumerate(pts):
            d = math.hypot(xi - xj, yi - yj)
            if i < j and ci == cj and d < 0.0225:
                edges.append({"u": i, "v": j, "length": round(d, 12), "cost": round(d, 12)})
    comps = [{"id": c, "nodes": 10, "normal": [0.0, 0.0, 1.0]} for c in (0, 1)]
    return {
        "schema": "dmgplan.dmg/1",
        "tray": {"name": "paper_tray", "source": "hand-made corpus DMG", "units": "mm"},
        "resolution": {"step_m": 0.01, "angle_step_rad": round(math.radians(20), 12), "angle_samples": 18},
        "gripper": {},
        "build": {"time_s": 0.0},
        "components": comps,
        "nodes": nodes,
        "edges": edges,
    }


def _dump(d) -> str:
    return json.dumps(d, sort_keys=True, separators=(",", ":")) + "\n"


def dmg_variants() -> dict[str, str]:
    good = two_component_dmg()

    def edit(fn):
        d = json.loads(json.dumps(good))
        fn(d)
        return _dump(d)

    def nan_position(d):
        d["nodes"][3]["position"][0] = float("nan")  # json.dumps writes the (non-standard) NaN literal

    def gap_ids(d):
        d["nodes"][5]["id"] = 50

    def extra(d):
        d["comment"] = "edited by hand"
        d["nodes"][0]["colour"] = "red"

    def blocked(d):  # node 2's edges are blocked: paths go around it
        for e in d["edges"]:
            if 2 in (e["u"], e["v"]):
                e["cost"] = "inf"

    out = {
        "two_components.dmg.json": _dump(good),
        "unknown_version.dmg.json": edit(lambda d: d.update(schema="dmgplan.dmg/2")),
        "no_schema.dmg.json": edit(lambda d: d.pop("schema")),
        "wrong_kind.dmg.json": edit(lambda d: d.update(schema="dmgplan.plan/1")),
        "dangling_edge.dmg.json": edit(lambda d: d["edges"].append({"u": 3, "v": 99, "length": 0.02, "cost": 0.02})),
        "self_loop.dmg.json": edit(lambda d: d["edges"].append({"u": 4, "v": 4, "length": 0.0, "cost": 0.0})),
        "negative_length.dmg.json": edit(lambda d: d["edges"][0].update(length=-0.02)),
        "negative_cost.dmg.json": edit(lambda d: d["edges"][0].update(cost=-1.0)),
        "nan_position.dmg.json": edit(nan_position),
        "id_gap.dmg.json": edit(gap_ids),
        "string_arcs.dmg.json": edit(lambda d: d["nodes"][2].update(arcs="all")),
        "short_position.dmg.json": edit(lambda d: d["nodes"][2].update(position=[0.1, 0.0])),
        "no_nodes_key.dmg.json": edit(lambda d: d.pop("nodes")),
        "zero_normal.dmg.json": edit(lambda d: d["nodes"][0].update(normal=[0.0, 0.0, 0.0])),
        "empty_graph.dmg.json": edit(lambda d: d.update(nodes=[], edges=[], components=[])),
        "extra_keys.dmg.json": edit(extra),
        "blocked_edges.dmg.json": edit(blocked),
        "truncated.dmg.json": _dump(good)[:700],
        "top_level_list.dmg.json": "[1, 2, 3]\n",
        "bom.dmg.json": "\ufeff" + _dump(good),
    }
    return out


# ---------------------------------------------------------------------------- force-torque logs
LOG_COLUMNS = ["t"] + [f"{v}{a}" for v in ("f1", "tau1", "f2", "tau2", "p1", "p2") for a in "xyz"]


def ft_rows(n=6, com=(0.04, -0.03, 0.0025), mass=0.486, tilt=0.0):
    """Noise-free samples of the wrench model (tray on gripper) at the paper tray's start grasps."""
    p1, p2, pc = np.array([-0.126, 0.0, 0.0025]), np.array([0.154, 0.0, 0.0025]), np.array(com)
    g = np.array([9.80665 * math.sin(tilt), 0.0, -9.80665 * math.cos(tilt)])
    fc = mass * g
    pr = p2 - p1
    r1 = (pc - p1) @ pr / (pr @ pr)
    r2 = (p2 - pc) @ pr / (pr @ pr)
    ra = pc - (r1 * p2 + r2 * p1)
    tau = np.cross(ra, fc)
    rows = []
    for k in range(n):
        rows.append([k * 0.01, *((1 - r1) * fc), *tau, *((1 - r2) * fc), *tau, *p1, *p2])
    return rows


def csv_text(rows, columns=LOG_COLUMNS, comments=(), newline="\n") -> str:
    lines = [f"# {c}" for c in comments] + [",".join(columns)]
    lines += [",".join(c if isinstance(c, str) else repr(float(c)) for c in r) for r in rows]
    return newline.join(lines) + newline


def log_variants() -> dict[str, str | bytes]:
    rows = ft_rows()

    def cell(r, col, value):
        rr = [list(x) for x in rows]
        rr[r][LOG_COLUMNS.index(col)] = value
        return csv_text(rr)

    # awkward but valid: columns in another order, an extra column, comments, CRLF, blank lines
    order = list(reversed(LOG_COLUMNS)) + ["temperature"]
    shuffled = [[r[LOG_COLUMNS.index(c)] if c in LOG_COLUMNS else 21.5 for c in order] for r in rows]
    awkward = csv_text(shuffled, order, comments=["recorded on the robot", "wrench: tray on gripper"], newline="\r\n")
    awkward = awkward.replace("\r\n", "\r\n\r\n", 1)
    lines = csv_text(rows).splitlines()
    lines[3] = ",".join(lines[3].split(",")[:7])  # the third data row stops after tau1z
    short_row = "\n".join(lines) + "\n"
    backwards = [list(r) for r in rows]
    backwards[3][0] = -1.0
    return {
        "ft_good.csv": csv_text(rows, comments=["noise-free, paper tray start grasps"]),
        "ft_awkward.csv": awkward,
        "ft_one_sample.csv": csv_text(rows[:1]),
        "ft_empty.csv": "",
        "ft_header_only.csv": csv_text([]),
        "ft_missing_column.csv": csv_text([r[:-1] for r in rows], LOG_COLUMNS[:-1]),
        "ft_text_cell.csv": cell(2, "f1z", "heavy"),
        "ft_nan_cell.csv": cell(3, "tau2x", "nan"),
        "ft_empty_cell.csv": cell(1, "p1y", ""),
        "ft_short_row.csv": short_row,
        "ft_time_backwards.csv": csv_text(backwards),
        "ft_duplicate_column.csv": csv_text([r + [0.0] for r in rows], LOG_COLUMNS + ["f1x"]),
        "ft_zero_normal.csv": csv_text([r + [0.0, 0.0, 0.0] for r in rows], LOG_COLUMNS + ["nx", "ny", "nz"]),
        "ft_semicolons.csv": csv_text(rows).replace(",", ";"),
        "ft_tilted.csv": csv_text(ft_rows(tilt=math.radians(80))),
        "ft_no_load.csv": csv_text([[r[0]] + [0.0] * 12 + r[13:] for r in rows]),
        "ft_binary.csv": bytes(np.random.default_rng(7).integers(128, 256, 300, dtype=np.uint8)),
    }


def com_file() -> str:
    return "\n".join([
        "# x, y in m; mass in kg",
        "x,y,mass,id",
        "0.05,0.02,0.1,ok",
        "abc,0.02,0.1,text",
        "nan,0.0,0.1,nan",
        "0.03,,0.1,missing-y",
        "5.0,5.0,0.1,far",
        "0.0,0.0,-1,negative-mass",
        "-0.02,0.01,0.2,ok2",
    ]) + "\n"


# ---------------------------------------------------------------------------- tray configs
GOOD_YAML = """\
# a copy of the paper tray's config on the corpus plate (plate_mm.stl)
name: corpus_plate
mesh: plate_mm.stl
units: mm
mass: 0.186
regions:
  1: {rect: [-136, -100, -101, 100]}
  2: {rect: [129, -100, 164, 100]}
start:
  1: [-126, 0]
  2: [154, 0]
limits: {payload_kg: 0.5, torque: 0.3}
gripper: yumi
dmg: {step_mm: 20, angle_step_deg: 20}
"""


def yaml_variants() -> dict[str, str | bytes]:
    def sub(old, new, text=GOOD_YAML):
        assert old in text, old
        return text.replace(old, new)

    return {
        "good.yaml": GOOD_YAML,
        "polygon_regions.yaml": sub("  1: {rect: [-136, -100, -101, 100]}\n  2: {rect: [129, -100, 164, 100]}\n",
                                    "  1: {polygon: [[-101, 100], [-136, 100], [-136, -100], [-101, -100]]}\n"
                                    "  '2': {polygon: [[129, -100], [164, -100], [164, 100], [129, 100]]}\n"),
        "wrong_type_mass.yaml": sub("mass: 0.186", "mass: heavy"),
        "wrong_type_rect.yaml": sub("{rect: [-136, -100, -101, 100]}", "{rect: left}"),
        "bool_mass.yaml": sub("mass: 0.186", "mass: true"),
        "unknown_key.yaml": sub("mass: 0.186", "mass: 0.186\nmassa: 0.2"),
        "unknown_nested_key.yaml": sub("{payload_kg: 0.5, torque: 0.3}", "{payload: 0.5, torque: 0.3}"),
        "missing_mesh.yaml": sub("mesh: plate_mm.stl\n", ""),
        "mesh_not_found.yaml": sub("mesh: plate_mm.stl", "mesh: no_such_plate.stl"),
        "bad_syntax.yaml": sub("  2: {rect: [129, -100, 164, 100]}", "  2: {rect: [129, -100, 164, 100]"),
        "top_level_list.yaml": "- mesh: plate_mm.stl\n- units: mm\n",
        "empty.yaml": "",
        "binary.yaml": bytes(np.random.default_rng(3).integers(128, 256, 200, dtype=np.uint8)),
        "negative_mass.yaml": sub("mass: 0.186", "mass: -0.186"),
        "nan_mass.yaml": sub("mass: 0.186", "mass: .nan"),
        "bad_units.yaml": sub("units: mm", "units: furlong"),
        "zero_gravity.yaml": sub("mass: 0.186", "mass: 0.186\ngravity: [0, 0, 0]"),
        "force_and_payload.yaml": sub("{payload_kg: 0.5, torque: 0.3}", "{payload_kg: 0.5, force: 4.9, torque: 0.3}"),
        "missing_region.yaml": sub("  2: {rect: [129, -100, 164, 100]}\n", ""),
        "inverted_rect.yaml": sub("{rect: [-136, -100, -101, 100]}", "{rect: [-101, -100, -136, 100]}"),
        "start_short.yaml": sub("  1: [-126, 0]", "  1: [-126]"),
        "no_such_gripper.yaml": sub("gripper: yumi", "gripper: robotiq_9000"),
        "tray_tiny_gripper.yaml": sub("gripper: yumi", "gripper: gripper_tiny.yaml"),
        "tray_bad_gripper.yaml": sub("gripper: yumi", "gripper: gripper_bad.yaml"),
        "region_off_tray.yaml": sub("{rect: [-136, -100, -101, 100]}", "{rect: [-900, -100, -800, 100]}"),
        "same_region.yaml": sub("{rect: [129, -100, 164, 100]}", "{rect: [-136, -100, -101, 100]}"),
        "start_off_tray.yaml": sub("  2: [154, 0]", "  2: [1154, 0]"),
        "two_plates.yaml": sub("mesh: plate_mm.stl", "mesh: two_plates.stl").replace(
            "{rect: [-136, -100, -101, 100]}", "{rect: [129, -100, 164, 100]}"),
        "metres_as_mm.yaml": sub("mesh: plate_mm.stl", "mesh: plate_m.stl"),
    }


TINY_GRIPPER = """\
# a gripper that cannot open wider than 2 mm: it cannot pinch a 5 mm plate anywhere
name: tiny
units: m
max_opening: 0.002
finger_length: 0.040
boxes:
  - {name: finger1, attach: finger1, center: [0.015, 0.0, 0.004], size: [0.040, 0.020, 0.008]}
  - {name: palm, attach: palm, center: [0.050, 0.0, 0.0], size: [0.030, 0.060, 0.070]}
"""

BAD_GRIPPER = """\
name: bad
units: m
max_opening: wide
finger_length: 0.040
boxes:
  - {name: palm, attach: palm, center: [0.050, 0.0, 0.0], size: [0.030, 0.060, 0.070]}
"""


# ---------------------------------------------------------------------------- all files
def mesh_files() -> dict[str, str | bytes]:
    plate = box(*PLATE_MM)
    plate_m = plate / 1000.0
    rng = np.random.default_rng(1)
    garbage = bytes(rng.integers(0, 256, 600, dtype=np.uint8))
    garbage = b"\x00\xff" + garbage[2:]  # never starts with "solid"
    nan_tris = plate.copy()
    nan_tris[4, 1, 2] = np.nan
    inf_tris = plate.copy()
    inf_tris[7, 0, 0] = np.inf
    ascii_plate = stl_ascii(plate)
    degenerate = np.concatenate([plate, [[[0, 0, 5], [10, 0, 5], [20, 0, 5]]], plate[:1]])  # a needle and a duplicate
    collinear = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]], [[0, 0, 0], [3, 0, 0], [6, 0, 0]]], dtype=float)
    inverted = plate[:, ::-1, :]
    flat = plate[2:4].copy()  # the top face alone
    open_box = np.concatenate([plate[:2], plate[4:]])  # no top face
    cross = box((-20.0, -130.0, 0.0), (20.0, 130.0, 5.0))  # a bar through the plate: interpenetrating parts
    two = np.concatenate([box((-136.0, -100.0, 0.0), (-20.0, 100.0, 5.0)), box((20.0, -100.0, 0.0), (164.0, 100.0, 5.0))])
    ply_no_faces = "\n".join(["ply", "format ascii 1.0", "element vertex 4", "property float x", "property float y",
                              "property float z", "element face 0", "property list uchar int vertex_indices",
                              "end_header", "0 0 0", "300 0 0", "300 200 0", "0 200 0"]) + "\n"
    ply_truncated = "\n".join(["ply", "format ascii 1.0", "element vertex 8", "property float x", "property float y",
                               "property float z", "element face 12", "property list uchar int vertex_indices",
                               "end_header", "0 0 0", "300 0 0", "300 200"]) + "\n"
    return {
        "empty.stl": b"",
        "blank.stl": "\n  \n\t\n",
        "garbage.stl": garbage,
        "truncated.stl": stl_binary(plate)[: 84 + 50 * 3 + 20],
        "zero_triangles.stl": stl_binary([]),
        "ascii_nan.stl": stl_ascii(nan_tris),
        "ascii_inf.stl": stl_ascii(inf_tris),
        "ascii_cut.stl": ascii_plate[: len(ascii_plate) // 2],
        "ascii_crlf.stl": stl_ascii(plate, newline="\r\n"),
        "plate_mm.stl": stl_binary(plate),
        "plate_m.stl": stl_ascii(plate_m),
        "plate_3km.stl": stl_binary(plate_m * 10000.0),
        "tiny_plate.stl": stl_binary(plate / 100.0),
        "flat.stl": stl_binary(flat),
        "open_box.stl": stl_binary(open_box),
        "interpenetrating.stl": stl_binary(np.concatenate([plate, cross])),
        "two_plates.stl": stl_binary(two),
        "degenerate_faces.stl": stl_binary(degenerate),
        "all_degenerate.stl": stl_binary(collinear),
        "inverted.stl": stl_binary(inverted),
        "missing_material.obj": obj_text(plate, header="mtllib no_such_file.mtl\nusemtl aluminium"),
        "vertices_only.obj": "\n".join(f"v {x:g} {y:g} {z:g}" for x, y, z in plate.reshape(-1, 3)[:8]) + "\n",
        "bad_index.obj": obj_text(plate) + "f 1 2 99\n",
        "no_faces.ply": ply_no_faces,
        "truncated.ply": ply_truncated,
        "garbage.ply": garbage,
        "garbage.off": "OFF\n8 12 0\n1 2\n",
        "plate.xyz": ascii_plate,
    }


def all_files() -> dict[str, str | bytes]:
    files = {}
    files.update(mesh_files())
    files.update(dmg_variants())
    files.update(log_variants())
    files.update(yaml_variants())
    files["gripper_tiny.yaml"] = TINY_GRIPPER
    files["gripper_bad.yaml"] = BAD_GRIPPER
    files["coms_bad_rows.csv"] = com_file()
    files["coms_good.csv"] = "x,y,mass\n0.05,0.02,0.1\n-0.03,0.01,0.2\n"
    return files


def main() -> None:
    FILES.mkdir(parents=True, exist_ok=True)
    files = all_files()
    for old in FILES.iterdir():
        if old.is_file() and old.name not in files:
            old.unlink()
    for name, content in sorted(files.items()):
        data = content if isinstance(content, bytes) else content.encode()
        (FILES / name).write_bytes(data)
    total = sum(p.stat().st_size for p in FILES.iterdir())
    print(f"wrote {len(files)} files ({total / 1024:.0f} KiB) to {FILES}")


if __name__ == "__main__":
    main()
