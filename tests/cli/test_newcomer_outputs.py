"""Where ``--out`` writes: regular files atomically, links followed, terminals and pipes written through.

Every case runs in a temporary folder: a FIFO with a reader thread, a symbolic link (to a file, to a
missing file, in a chain), and a pseudo-terminal this test opens itself, reached through a symbolic
link in the temporary folder. No test writes to a device path of the machine.
"""

from __future__ import annotations

import json
import os
import stat
import threading
from pathlib import Path

import pytest
from dmgplan_cli.main import app
from support import fifo_reader
from typer.testing import CliRunner

from dmgplan.core.jsonio import atomic_write
from dmgplan.errors import InputError


def test_a_regular_file_is_replaced_atomically_and_keeps_its_mode(tmp_path):
    f = tmp_path / "plan.json"
    f.write_text("old\n")
    os.chmod(f, 0o640)
    atomic_write(f, "new\n")
    assert f.read_text() == "new\n"
    assert stat.S_IMODE(f.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_a_symlink_is_followed_to_its_target_and_stays_a_link(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old\n")
    link, chain = tmp_path / "link.json", tmp_path / "chain.json"
    link.symlink_to(target)
    chain.symlink_to(link)
    atomic_write(chain, "new\n")
    assert link.is_symlink() and chain.is_symlink()
    assert target.read_text() == "new\n"
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "made.json")
    atomic_write(dangling, "made\n")
    assert dangling.is_symlink() and (tmp_path / "made.json").read_text() == "made\n"


def test_a_fifo_is_written_through_to_itsfifo_reader(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list = []
    th = fifo_reader(fifo, got)
    atomic_write(fifo, "through the pipe\n")
    th.join(10)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_terminal_is_written_through(tmp_path):
    master, slave = os.openpty()
    try:
        link = tmp_path / "tty"
        link.symlink_to(os.ttyname(slave))  # this test's own pseudo-terminal, reached through a link
        atomic_write(link, "to the terminal\n")
        data = b""
        while b"terminal" not in data:
            data += os.read(master, 1024)
        assert b"to the terminal" in data
        assert link.is_symlink() and stat.S_ISCHR(os.stat(link).st_mode)
    finally:
        os.close(slave)
        os.close(master)


def test_a_folder_is_refused_with_the_flag(tmp_path):
    with pytest.raises(InputError, match="it is a folder"):
        atomic_write(tmp_path, "x")
    r = CliRunner().invoke(app, ["simulate", "--com", "0.01", "0", "--samples", "3", "--out", str(tmp_path)])
    assert r.exit_code == 2
    assert "--out" in r.output and "it is a folder" in r.output and "Traceback" not in r.output


def test_dash_is_stdout(capsys):
    atomic_write("-", "on stdout\n")
    assert capsys.readouterr().out == "on stdout\n"


@pytest.mark.parametrize("kind", ["fifo", "symlink", "pty"])
def test_cli_out_writes_through(tmp_path, kind):
    """``simulate --out`` and ``balance --out`` as a user would give them: a pipe, a link, a terminal."""
    args = ["simulate", "--com", "0.01", "0", "--samples", "3", "--quiet"]
    if kind == "fifo":
        dest = tmp_path / "pipe"
        os.mkfifo(dest)
        got: list = []
        th = fifo_reader(dest, got)
        r = CliRunner().invoke(app, [*args, "--out", str(dest)])
        th.join(10)
        assert r.exit_code == 0, r.output
        assert got and got[0].startswith(b"#")
    elif kind == "symlink":
        real = tmp_path / "real.json"
        real.write_text("{}\n")
        dest = tmp_path / "link.json"
        dest.symlink_to(real)
        r = CliRunner().invoke(app, ["balance", "--com", "0.02", "0", "--step", "20", "--angle-step", "20",
                                     "--quiet", "--out", str(dest)])
        assert r.exit_code == 0, r.output
        assert dest.is_symlink()
        assert json.loads(real.read_text())["schema"] == "dmgplan.plan/1"
    else:
        master, slave = os.openpty()
        try:
            dest = tmp_path / "tty"
            dest.symlink_to(os.ttyname(slave))
            r = CliRunner().invoke(app, [*args, "--out", str(dest)])
            assert r.exit_code == 0, r.output
            data = b""
            while data.count(b"\n") < 4:
                data += os.read(master, 4096)
            assert data.startswith(b"#")
        finally:
            os.close(slave)
            os.close(master)


# ---------------------------------------------------------------------------- every command's --out

COARSE = ["--step", "20", "--angle-step", "20"]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A coarse DMG, a plan on it and a force-torque log: what the commands below read."""
    d = tmp_path_factory.mktemp("inputs")
    for args in (["build", *COARSE, "--out", d / "d.json"],
                 ["balance", "--dmg", d / "d.json", "--com", "0.05", "0.02", "--mass", "0.25", "--out", d / "plan.json"],
                 ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "20", "--out", d / "log.csv"]):
        r = CliRunner().invoke(app, [str(a) for a in [*args, "-q"]])
        assert r.exit_code == 0, r.output
    return d


def _commands(d: Path) -> dict[str, list[str]]:
    """Every command that writes a document to --out, as a user would run it (the output's name last)."""
    dmg, plan = str(d / "d.json"), str(d / "plan.json")
    return {
        "build": ["build", *COARSE],
        "path": ["path", "--dmg", dmg, "--from", "3", "--to", "60"],
        "import-dmg": ["import-dmg", str(Path(__file__).parents[1] / "data" / "dmg_tray_13_20")],
        "balance": ["balance", "--dmg", dmg, "--com", "0.05", "0.02"],
        "estimate": ["estimate", str(d / "log.csv")],
        "estimate --summary": ["estimate", str(d / "log.csv"), "--summary"],
        "simulate": ["simulate", "--com", "0.01", "0", "--mass", "0.1", "--samples", "3"],
        "gait": ["gait", "--dmg", dmg, "--com", "0.04", "-0.03", "--mass", "0.2"],
        "place": ["place", "--dmg", dmg, "--size", "0.06", "0.06", "0.08", "--mass", "0.3", "--grid-step", "40"],
        "export": ["export", plan, "--format", "csv"],
        "verify": ["verify", plan],
        "show": ["show", plan],
    }


NAMES = ["build", "path", "import-dmg", "balance", "estimate", "estimate --summary", "simulate", "gait", "place",
         "export", "verify", "show"]


@pytest.mark.parametrize("name", NAMES)
def test_every_command_writes_through_a_fifo_and_a_link_and_refuses_a_folder(inputs, tmp_path, name):
    args = _commands(inputs)[name]
    suffix = ".png" if name == "show" else ""  # a figure's format is its name's suffix
    fifo = tmp_path / f"pipe{suffix}"
    os.mkfifo(fifo)
    got: list = []
    th = fifo_reader(fifo, got)
    r = CliRunner().invoke(app, [*args, "--out", str(fifo), "-q"])
    th.join(30)
    assert r.exit_code == 0, r.output
    assert got and len(got[0]) > 100 and stat.S_ISFIFO(os.lstat(fifo).st_mode)  # the reader got it all; still a pipe
    real, link = tmp_path / f"real{suffix}", tmp_path / f"link{suffix}"
    real.write_text("old\n")
    link.symlink_to(real.name)
    r = CliRunner().invoke(app, [*args, "--out", str(link), "-q"])
    assert r.exit_code == 0, r.output
    written = real.read_bytes()  # the target written (the same document as through the pipe), the link kept
    assert link.is_symlink() and written[:12] == got[0][:12] and abs(len(written) - len(got[0])) < 0.05 * len(got[0])
    folder = tmp_path / f"folder{suffix}"
    folder.mkdir()
    r = CliRunner().invoke(app, [*args, "--out", str(folder)])
    assert r.exit_code == 2 and "it is a folder" in r.stderr and "Traceback" not in r.output, r.output
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("name", ["estimate --summary", "balance"])
def test_the_issues_device_cases_on_a_pty_of_this_test(inputs, tmp_path, name):
    """``estimate --summary --out DEVICE`` and ``balance -o DEVICE``: written through to a terminal (this test's own
    pseudo-terminal, reached through a link in the temporary folder), never replaced by a file."""
    master, slave = os.openpty()
    try:
        dest = tmp_path / "tty"
        dest.symlink_to(os.ttyname(slave))
        got: list = []

        def read():
            while True:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    return
                if not chunk:
                    return
                got.append(chunk)

        th = threading.Thread(target=read, daemon=True)
        th.start()
        r = CliRunner().invoke(app, [*_commands(inputs)[name], "-o", str(dest), "-q"])
        assert r.exit_code == 0, r.output
        assert stat.S_ISCHR(os.stat(dest).st_mode) and dest.is_symlink()
        deadline = __import__("time").monotonic() + 10
        while b'"schema"' not in b"".join(got) and __import__("time").monotonic() < deadline:
            th.join(0.1)
        assert b'"schema": "dmgplan.' in b"".join(got)
    finally:
        os.close(slave)
        os.close(master)
