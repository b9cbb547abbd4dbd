"""Force-torque log CSV (dmgplan.estimation.ftlog): format, round trips, sensor frames, malformed files."""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from dmgplan_cli.main import app
from typer.testing import CliRunner

from dmgplan.errors import InputError, LogFormatError
from dmgplan.estimation.ftlog import (
    COLUMNS,
    GripperSamples,
    check_rotation,
    format_log,
    make_log,
    parse_log,
    read_log,
    to_tray_frame,
    write_log,
)

RNG = np.random.default_rng(20240611)


def random_log(n=7, normal=False) -> object:
    r = np.random.default_rng(5)
    vec = {k: r.normal(size=(n, 3)) for k in ("f1", "tau1", "f2", "tau2", "p1", "p2")}
    nn = r.normal(size=(n, 3)) if normal else None
    grippers = (GripperSamples(vec[f"f{g}"], vec[f"tau{g}"], vec[f"p{g}"]) for g in (1, 2))
    return make_log(np.arange(n) * 0.01, *grippers, n=nn)


def good_text(n=3) -> str:
    return format_log(random_log(n))


def rotz(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


# ---------------------------------------------------------------------------- format
def test_columns_are_the_documented_ones():
    assert COLUMNS == (
        "t", "f1x", "f1y", "f1z", "tau1x", "tau1y", "tau1z", "f2x", "f2y", "f2z", "tau2x", "tau2y", "tau2z",
        "p1x", "p1y", "p1z", "p2x", "p2y", "p2z",
    )


@pytest.mark.parametrize("normal", [False, True])
def test_round_trip_is_exact(tmp_path, normal):
    log = random_log(normal=normal)
    path = write_log(tmp_path / "a.csv", log, comments=["made by a test"])
    back = read_log(path)
    for k in ("t", "f1", "tau1", "f2", "tau2", "p1", "p2"):
        np.testing.assert_array_equal(getattr(back, k), getattr(log, k))
    np.testing.assert_allclose(back.n, log.n, rtol=0, atol=1e-15)  # normalised again on reading
    assert back.has_normal is normal
    assert path.read_text().startswith("# made by a test\n")


def test_columns_by_name_in_any_order_extra_columns_ignored():
    log = random_log(4)
    header, *rows = format_log(log).splitlines()
    names = header.split(",")
    table = [r.split(",") for r in rows]
    order = list(reversed(range(len(names))))
    text = ",".join(["note"] + [names[i] for i in order]) + "\n"
    text += "".join(",".join(["x"] + [row[i] for i in order]) + "\n" for row in table)
    back = parse_log(text)
    np.testing.assert_array_equal(back.tau2, log.tau2)
    np.testing.assert_array_equal(back.p1, log.p1)


def test_default_normal_is_z_and_given_normals_are_normalised():
    log = random_log(3)
    np.testing.assert_array_equal(log.n, np.tile([0.0, 0.0, 1.0], (3, 1)))
    text = format_log(log).splitlines()
    text = [text[0] + ",nx,ny,nz"] + [r + ",0,3,4" for r in text[1:]]
    back = parse_log("\n".join(text))
    np.testing.assert_allclose(back.n, np.tile([0.0, 0.6, 0.8], (3, 1)), atol=1e-15)
    assert back.has_normal


def test_blank_lines_comments_and_spaces_are_accepted():
    lines = good_text(2).splitlines()
    text = "# a comment\n\n" + ", ".join(lines[0].split(",")) + "\n" + lines[1] + "\n\n# mid\n" + lines[2] + "\n"
    assert len(parse_log(text)) == 2


def test_f_com_is_the_sum_of_the_forces():
    log = random_log(5)
    np.testing.assert_array_equal(log.f_com, log.f1 + log.f2)


def test_rows_slices_every_field():
    log = random_log(6).rows(2, 4)
    assert len(log) == 2 and log.p2.shape == (2, 3) and log.n.shape == (2, 3)


# ---------------------------------------------------------------------------- sensor frames
def test_sensor_frame_rotation_by_hand():
    # sensor 1 turned 90 deg about z: its x axis is the tray's y axis
    log = make_log([0.0], GripperSamples([1.0, 0, 0], [0, 2.0, 0], [0, 0, 0]), GripperSamples([0, 0, -3.0], [1.0, 0, 0], [1, 0, 0]))
    out = to_tray_frame(log, {1: rotz(90)})
    np.testing.assert_allclose(out.f1[0], [0, 1.0, 0], atol=1e-15)
    np.testing.assert_allclose(out.tau1[0], [-2.0, 0, 0], atol=1e-15)
    np.testing.assert_array_equal(out.f2, log.f2)  # arm 2 left as is


def test_read_log_applies_sensor_rotations(tmp_path):
    log = random_log(4)
    R = {1: rotz(30), 2: rotz(-120)}
    raw = make_log(log.t, GripperSamples(log.f1 @ R[1], log.tau1 @ R[1], log.p1), GripperSamples(log.f2 @ R[2], log.tau2 @ R[2], log.p2))
    back = read_log(write_log(tmp_path / "raw.csv", raw), sensor_rotations=R)
    np.testing.assert_allclose(back.f1, log.f1, atol=1e-12)
    np.testing.assert_allclose(back.tau2, log.tau2, atol=1e-12)


@pytest.mark.parametrize("R", [np.diag([1.0, 1.0, -1.0]), np.eye(3) * 2, np.ones((2, 2))])
def test_check_rotation_rejects_non_rotations(R):
    with pytest.raises(InputError):
        check_rotation(R)


def test_to_tray_frame_rejects_unknown_arm():
    with pytest.raises(InputError, match="arms are 1 and 2"):
        to_tray_frame(random_log(2), {3: np.eye(3)})


# ---------------------------------------------------------------------------- malformed files
def _replace_cell(text: str, data_row: int, column: str, value: str) -> str:
    lines = text.splitlines()
    names = lines[0].split(",")
    cells = lines[data_row].split(",")
    cells[names.index(column)] = value
    lines[data_row] = ",".join(cells)
    return "\n".join(lines) + "\n"


def _drop_column(text: str, column: str) -> str:
    lines = [r.split(",") for r in text.splitlines()]
    i = lines[0].index(column)
    return "\n".join(",".join(c for j, c in enumerate(r) if j != i) for r in lines) + "\n"


GOOD = good_text(3)
MALFORMED = {
    # name: (text, row, column)
    "missing column": (_drop_column(GOOD, "tau2x"), 1, "tau2x"),
    "text in a number": (_replace_cell(GOOD, 2, "f1z", "abc"), 3, "f1z"),
    "NaN": (_replace_cell(GOOD, 1, "p1x", "nan"), 2, "p1x"),
    "inf": (_replace_cell(GOOD, 3, "tau1y", "-inf"), 4, "tau1y"),
    "empty cell": (_replace_cell(GOOD, 2, "p2z", ""), 3, "p2z"),
    "short row": ("\n".join(GOOD.splitlines()[:2] + [",".join(GOOD.splitlines()[3].split(",")[:10])]) + "\n", 3, "tau2x"),
    "empty file": ("", 1, None),
    "only comments": ("# nothing here\n\n", 1, None),
    "duplicate column": (GOOD.splitlines()[0] + ",t\n" + "\n".join(r + ",0" for r in GOOD.splitlines()[1:]), 1, "t"),
    "two of three normals": (
        GOOD.splitlines()[0] + ",nx,ny\n" + "\n".join(r + ",0,0" for r in GOOD.splitlines()[1:]), 1, "nz"),
    "zero normal": (
        GOOD.splitlines()[0] + ",nx,ny,nz\n" + "\n".join(r + ",0,0,0" for r in GOOD.splitlines()[1:]), 2, "nx"),
    "time backwards": (_replace_cell(GOOD, 3, "t", "-1"), 4, "t"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_text_names_row_and_column(case):
    text, row, column = MALFORMED[case]
    with pytest.raises(LogFormatError) as info:
        parse_log(text, source="bad.csv")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("bad.csv: ")
    assert f"row {row}" in msg
    if column is not None:
        assert f"column '{column}'" in msg


def test_header_only_is_an_error():
    with pytest.raises(LogFormatError, match="no data rows"):
        parse_log(GOOD.splitlines()[0] + "\n")


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(LogFormatError, match="not found"):
        read_log(tmp_path / "nope.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(LogFormatError, match="not a text"):
        read_log(tmp_path / "bin.csv")


def test_make_log_validates_shapes_and_values():
    with pytest.raises(InputError, match="f1"):
        make_log([0, 1], GripperSamples(np.zeros((3, 3)), 0, 0), GripperSamples(0, 0, 0))
    with pytest.raises(InputError, match="NaN"):
        make_log([0], GripperSamples([np.nan, 0, 0], 0, 0), GripperSamples(0, 0, 0))
    with pytest.raises(InputError, match="zero"):
        make_log([0], GripperSamples(0, 0, 0), GripperSamples(0, 0, 0), n=[0, 0, 0])


# ---------------------------------------------------------------------------- through the CLI
@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_cli_malformed_log_exit_2_with_row_and_column(tmp_path, case):
    text, row, column = MALFORMED[case]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    res = CliRunner().invoke(app, ["estimate", str(path), "--quiet"])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("dmgplan: error: "), res.stderr
    assert f"row {row}" in lines[0]
    if column is not None:
        assert f"column '{column}'" in lines[0]
    assert res.stdout == ""


def test_cli_subprocess_malformed_log(tmp_path):
    text, _, _ = MALFORMED["text in a number"]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    exe = Path("/tmp/venv/bin/dmgplan")
    cmd = [str(exe)] if exe.exists() else ["dmgplan"]
    proc = subprocess.run(cmd + ["estimate", str(path), "-q"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert re.fullmatch(r"dmgplan: error: .*bad\.csv: row 3, column 'f1z': 'abc' is not a number\n", proc.stderr)
    assert "Traceback" not in proc.stderr and proc.stdout == ""
