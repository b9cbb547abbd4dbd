"""Batches of balance plans (dmgplan.planning.batch, ``dmgplan balance --com-file``).

One plan per CSV row as a JSON line, an error line for a bad row while the rest go on, ``--jobs N``
(forked workers sharing the loaded planner) equal to one process, and ``--shard K/N`` slices whose
concatenation in K order is the unsharded output. The DMG is the paper tray's at 10 mm / 10 deg,
built once for the module and passed with ``--dmg``.
"""

from __future__ import annotations

import copy
import json
import math
import os
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from dmgplan_cli.main import app
from dmgplan_cli.options import shard as parse_shard
from typer.testing import CliRunner

from dmgplan.dmg.graph import DMG
from dmgplan.errors import InputError
from dmgplan.planning.batch import ComRow, read_com_file, run_batch, shard_rows
from dmgplan.planning.planner import Planner

N_DEFAULT = 200  # rows of the default suite's batch; the 1,000-row batch is marked slow
N_SMALL = 30  # rows of the --jobs and --shard comparisons
SEED = 31


@pytest.fixture(scope="module")
def data(tmp_path_factory, dmg10) -> Path:
    """A folder with the 10 mm DMG (d10.json) and COM files."""
    d = tmp_path_factory.mktemp("batch")
    dmg10.save(d / "d10.json")
    return d


@pytest.fixture(scope="module")
def schemas() -> dict:
    s = resources.files("dmgplan").joinpath("schemas")
    return {n: json.loads(s.joinpath(f"{n}.schema.json").read_text()) for n in ("plan", "plan-error")}


def write_coms(path: Path, n: int, seed: int = SEED, bad: dict[int, str] | None = None) -> Path:
    """A COM CSV of ``n`` data rows (x, y, z, mass, id) over the plate; ``bad`` replaces rows (1-based)
    by raw text."""
    rng = np.random.default_rng(seed)
    lines = ["x,y,z,mass,id"]
    for i in range(1, n + 1):
        if bad and i in bad:
            lines.append(bad[i])
            continue
        x, y = rng.uniform(-0.126, 0.154), rng.uniform(-0.09, 0.09)
        z = 0.0025 + rng.uniform(0.0, 0.05)
        lines.append(f"{x:.5f},{y:.5f},{z:.5f},{rng.uniform(0.0, 0.4):.4f},c{i:04d}")
    path.write_text("\n".join(lines) + "\n")
    return path


def cli(*args: str) -> tuple[int, str, str]:
    r = CliRunner().invoke(app, ["balance", *args])
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    return r.exit_code, r.stdout, r.stderr


def lines_of(text: str) -> list[dict]:
    out = [json.loads(ln) for ln in text.splitlines()]
    assert len(out) == len(text.splitlines())
    return out


def untimed(rec: dict) -> dict:
    """A JSON line without its run-to-run timing fields."""
    r = copy.deepcopy(dict(rec))
    r.pop("compute_time_s", None)
    if "solver" in r:
        r["solver"]["result"].pop("time_s", None)
    return r


# ---------------------------------------------------------------------------- the COM file
def test_read_com_file_rows_and_errors(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("# my COMs\nX, Y ,mass,id,z\n0.01,0.02,0.3,a,0.03\n\n1e-2,-2e-2,,b\nabc,0.02,,c\n0.05,,,d\n"
                 "0.05,0.02,nan,e\n0.05\n0.05,0.06,0.1,f,inf\n")
    rows = read_com_file(p)
    assert [r.row for r in rows] == [1, 2, 3, 4, 5, 6, 7]
    assert rows[0] == ComRow(1, (0.01, 0.02, 0.03), 0.3, "a")
    assert rows[1] == ComRow(2, (0.01, -0.02), None, "b")
    errs = {r.row: r.error for r in rows if r.error}
    assert set(errs) == {3, 4, 5, 6, 7}
    assert errs[3] == "c.csv row 3: column 'x': 'abc' is not a number"
    assert errs[4] == "c.csv row 4: column 'y' is missing"
    assert "column 'mass'" in errs[5] and "not finite" in errs[5]
    assert "column 'y'" in errs[6]
    assert "column 'z'" in errs[7] and "not finite" in errs[7]
    # millimetres
    q = tmp_path / "mm.csv"
    q.write_text("x,y\n50,-20\n")
    assert read_com_file(q, mm=True)[0].com == pytest.approx((0.05, -0.02))


@pytest.mark.parametrize("text, msg", [
    ("", "empty"),
    ("# only a comment\n", "empty"),
    ("a,b\n1,2\n", "must name columns x and y"),
])
def test_bad_com_files(tmp_path, text, msg):
    p = tmp_path / "c.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=msg):
        read_com_file(p)
    with pytest.raises(InputError, match="not found"):
        read_com_file(tmp_path / "missing.csv")


def test_shards_partition_the_rows():
    rows = list(range(10))
    for n in (1, 2, 3, 4, 7, 10, 13):
        parts = [shard_rows(rows, (k, n)) for k in range(1, n + 1)]
        assert sum(parts, []) == rows
        assert max(map(len, parts)) - min(map(len, parts)) <= 1
    assert shard_rows(rows, None) == rows
    assert parse_shard("2/4") == (2, 4) and parse_shard(None) is None
    for bad in ("0/3", "4/3", "1/0", "a/b", "1", "1/2/3", "-1/2"):
        with pytest.raises(InputError, match="--shard"):
            parse_shard(bad)
    # the library speaks of its own parameter, not of the flag
    for bad, msg in (((4, 3), "shard index 4 is out of 1..3"), ((1, 0), "number of shards must be >= 1")):
        with pytest.raises(InputError, match=msg) as info:
            shard_rows(rows, bad)
        assert "--" not in str(info.value) and info.value.param == "shard"


# ---------------------------------------------------------------------------- batches through the CLI
def _check_batch(data, schemas, n: int) -> None:
    coms = write_coms(data / f"coms{n}.csv", n)
    out = data / f"plans{n}.jsonl"
    code, stdout, stderr = cli("--com-file", str(coms), "--dmg", str(data / "d10.json"), "--jobs", "2",
                               "--out", str(out), "--quiet")
    assert code == 0, stderr
    assert stdout == "" and stderr == ""
    text = out.read_text()
    assert text.endswith("\n") and text.count("\n") == n
    recs = lines_of(text)
    assert len(recs) == n
    assert [r["row"] for r in recs] == list(range(1, n + 1))
    assert [r["id"] for r in recs] == [f"c{i:04d}" for i in range(1, n + 1)]
    assert all(r["schema"] == "dmgplan.plan/1" for r in recs)
    # every 10th plan against the schema (jsonschema is slow on 1,000 plans)
    v = jsonschema.Draft202012Validator(schemas["plan"])
    for r in recs[::10]:
        v.validate(r)
    # each line is the plan of its row
    rows = read_com_file(coms)
    for r, row in zip(recs[::25], rows[::25]):
        assert r["com"][:2] == pytest.approx(row.com[:2]) and r["mass"]["objects_kg"] == pytest.approx(row.mass)


def test_batch_gives_one_json_line_per_row(data, schemas):
    _check_batch(data, schemas, N_DEFAULT)


@pytest.mark.slow
def test_batch_of_1000_coms_gives_1000_json_lines(data, schemas):
    _check_batch(data, schemas, 1000)


BAD_ROWS = {
    3: "abc,0.02,0.01,0.1,bad-x",          # not a number
    7: "0.05,,0.01,0.1,no-y",              # missing column
    11: "0.05,0.02,nan,0.1,nan-z",         # not finite
    15: "0.05,0.02,0.01,-1,neg-mass",      # negative mass (the planner refuses it)
    19: "5,5,0.01,0.1,far",                # far off the tray (metres mistaken for ...)
    23: "0.05",                            # short row
}


def test_bad_rows_give_error_lines_and_the_rest_go_on(data, schemas):
    n = 30
    coms = write_coms(data / "bad.csv", n, bad=BAD_ROWS)
    code, stdout, stderr = cli("--com-file", str(coms), "--dmg", str(data / "d10.json"), "--jobs", "2")
    assert code == 2  # the worst row's exit code: bad input
    recs = lines_of(stdout)
    assert len(recs) == n and [r["row"] for r in recs] == list(range(1, n + 1))
    ev = jsonschema.Draft202012Validator(schemas["plan-error"])
    pv = jsonschema.Draft202012Validator(schemas["plan"])
    for r in recs:
        if r["row"] in BAD_ROWS:
            ev.validate(r)
            assert r["exit_code"] == 2 and r["schema"] == "dmgplan.plan-error/1"
        else:
            pv.validate(r)
            assert r["id"] == f"c{r['row']:04d}"
    by = {r["row"]: r for r in recs}
    assert by[3]["error"] == "bad.csv row 3: column 'x': 'abc' is not a number"
    assert by[7]["error"] == "bad.csv row 7: column 'y' is missing"
    assert by[11]["error"] == "bad.csv row 11: column 'z': 'nan' is not finite"
    assert "column 'y'" in by[23]["error"]
    assert "mass" in by[15]["error"] and by[15]["id"] == "neg-mass"
    assert "far outside the tray" in by[19]["error"] and by[19]["id"] == "far"
    # one stderr line per bad row, naming it, and a count; no traceback
    err_lines = [ln for ln in stderr.splitlines() if ln.startswith("dmgplan: error: row ")]
    assert [int(ln.split()[3].rstrip(":")) for ln in err_lines] == sorted(BAD_ROWS)
    assert "Traceback" not in stderr and f"{n} rows planned, {len(BAD_ROWS)} errors" in stderr


def test_infeasible_rows_give_exit_code_1(data, tmp_path):
    """Rows that parse but cannot be planned (limits with --strict) are error lines with exit code 1."""
    coms = write_coms(tmp_path / "c.csv", 4)
    code, stdout, _ = cli("--com-file", str(coms), "--dmg", str(data / "d10.json"), "--strict",
                          "--object-box", "0.014", "0", "0.02", "0.4", "0.3", "0.06", "--block")
    recs = lines_of(stdout)
    assert code == 1 and len(recs) == 4
    assert all(r["exit_code"] == 1 and "gripper" in r["error"] for r in recs)


def test_jobs_2_equals_jobs_1(data):
    coms = write_coms(data / "small.csv", N_SMALL, bad={5: "x,0,0,0,bad"})
    outs = {}
    for j in ("1", "2"):
        code, stdout, _ = cli("--com-file", str(coms), "--dmg", str(data / "d10.json"), "--jobs", j, "-q")
        assert code == 2
        outs[j] = [untimed(r) for r in lines_of(stdout)]
    assert len(outs["1"]) == N_SMALL
    assert outs["1"] == outs["2"]


def test_shards_concatenate_to_the_unsharded_output(data):
    coms = write_coms(data / "small.csv", N_SMALL, bad={5: "x,0,0,0,bad"})
    base = [data / "d10.json"]
    code, whole, _ = cli("--com-file", str(coms), "--dmg", str(base[0]), "-q", "--jobs", "2")
    whole = [untimed(r) for r in lines_of(whole)]
    parts = []
    for k in range(1, 4):
        out = data / f"shard{k}.jsonl"
        code, stdout, _ = cli("--com-file", str(coms), "--dmg", str(base[0]), "-q", "--shard", f"{k}/3", "--out", str(out))
        assert code == (2 if k == 1 else 0) and stdout == ""
        parts.append([untimed(r) for r in lines_of(out.read_text())])
    assert [len(p) for p in parts] == [10, 10, 10]
    assert parts[0][0]["row"] == 1 and parts[1][0]["row"] == 11 and parts[2][-1]["row"] == N_SMALL
    assert sum(parts, []) == whole
    # more shards than rows: empty shards are fine
    few = write_coms(data / "few.csv", 2)
    got = [lines_of(cli("--com-file", str(few), "--dmg", str(base[0]), "-q", "--shard", f"{k}/3")[1]) for k in (1, 2, 3)]
    assert [len(g) for g in got] == [0, 1, 1]


@pytest.mark.parametrize("shard", ["0/3", "4/3", "two/3"])
def test_bad_shard_is_exit_2(data, shard):
    coms = write_coms(data / "few.csv", 2)
    code, stdout, stderr = cli("--com-file", str(coms), "--dmg", str(data / "d10.json"), "--shard", shard)
    assert code == 2 and stdout == ""
    assert stderr.startswith("dmgplan: error: --shard") and len(stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------------------- library: processes
class _PidPlanner(Planner):
    """Records which process planned each row."""

    def plan(self, com=None, mass=None):
        return super().plan(com, mass).with_blocks(pid=os.getpid(), dmg_id=id(self.dmg))


def test_jobs_use_worker_processes_sharing_the_loaded_dmg(tray, data):
    dmg = DMG.load(data / "d10.json")
    pl = _PidPlanner(tray, dmg)
    rows = [ComRow(i + 1, (0.02 * math.cos(i), 0.05 * math.sin(i))) for i in range(24)]
    recs = list(run_batch(pl, rows, mass=0.2, jobs=2))
    assert [r["row"] for r in recs] == list(range(1, 25))
    pids = {r["pid"] for r in recs}
    assert len(pids) == 2 and os.getpid() not in pids
    # forked: the workers use the parent's planner and DMG objects, loaded once
    assert {r["dmg_id"] for r in recs} == {id(dmg)}
    serial = list(run_batch(Planner(tray, dmg), rows, mass=0.2, jobs=1))
    assert [untimed(r) for r in serial] == [untimed({k: v for k, v in r.items() if k not in ("pid", "dmg_id")}) for r in recs]
    with pytest.raises(InputError, match="worker processes"):
        list(run_batch(pl, rows, jobs=0))


_FAULTS = """
import resource, sys
import numpy as np
from dmgplan.planning.batch import tune_allocator
print(tune_allocator())
a = np.random.default_rng(0).random((300, 300)); b = a + 1.0
def work():  # the grid solver's pattern: a few fresh ~0.7 MB temporaries per row
    c = a / b; d = c * a; e = np.maximum(d - a, 0.0); return float((e + c).sum())
work()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(200):
    work()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
"""


def test_tuned_allocator_reuses_large_temporaries_without_page_faults():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _FAULTS], capture_output=True, text=True, check=True).stdout.split()
    if out[0] != "True":
        pytest.skip("the C library has no mallopt (not glibc)")
    # untuned, glibc maps and unmaps such arrays: ~100,000 minor faults for these 200 rounds
    assert int(out[1]) < 1000
