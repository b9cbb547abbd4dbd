"""Byte-identity snapshot: run a fixed set of dmgplan commands and hash what they write.

A refactoring must not change a single byte of the plans, DMGs, gaits and estimates. Run this
script before and after, and compare the manifests::

    python benchmarks/snapshot.py before/          # writes before/manifest.json
    python benchmarks/snapshot.py after/ --compare before/manifest.json

Every command runs as a fresh ``dmgplan`` process with ``DMGPLAN_DETERMINISTIC=1`` (timing fields
written as 0) and a private DMG cache; the checkout's path is replaced by ``<repo>`` in the outputs, so
that two checkouts can be compared. Exit code 1 when any output differs from the manifest.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

# (name, argv, output file or None for stdout); run in order in one folder
COMMANDS: list[tuple[str, list[str], str | None]] = [
    ("build-20", ["build", "--step", "20", "--angle-step", "20", "--out", "b20.dmg.json", "--quiet"], "b20.dmg.json"),
    ("build-5", ["build", "--out", "b5.dmg.json", "--quiet"], "b5.dmg.json"),
    ("build-lplate", ["build", "l_plate", "--step", "10", "--angle-step", "10", "--out", "l.dmg.json", "--quiet"], "l.dmg.json"),
    ("build-pybullet", ["build", "pybullet_tray", "--step", "10", "--angle-step", "10", "--out", "pb.dmg.json", "--quiet"],
     "pb.dmg.json"),
    ("info", ["info", "b5.dmg.json", "--json"], None),
    ("path", ["path", "--dmg", "b5.dmg.json", "--from", "12", "--to", "340", "--obstacle-box",
              "0.0", "-0.09", "0.055", "0.06", "0.06", "0.1"], None),
    ("import", ["import-dmg", str(HERE / "tests" / "data" / "dmg_tray_13_20"), "--out", "ref.dmg.json"], "ref.dmg.json"),
    ("balance-torque", ["balance", "--dmg", "b5.dmg.json", "--com", "0.05", "0.02", "--mass", "0.25"], None),
    ("balance-force-box", ["balance", "--dmg", "b5.dmg.json", "--com", "0.05", "0.02", "--mode", "force",
                           "--object-box", "0.1", "0.0", "0.055", "0.06", "0.06", "0.1"], None),
    ("balance-all-solvers", ["balance", "--dmg", "b5.dmg.json", "--com", "-0.06", "0.03", "--mass", "0.3",
                             "--all-solvers"], None),
    ("balance-paper-penalty", ["balance", "--dmg", "b5.dmg.json", "--com", "0.02", "-0.04", "--penalty", "paper"], None),
    ("simulate", ["simulate", "--com", "0.04", "-0.03", "--mass", "0.3", "--samples", "200", "--noise-force", "0.05",
                  "--noise-torque", "0.005", "--seed", "1", "--out", "log.csv"], "log.csv"),
    ("estimate", ["estimate", "log.csv"], None),
    ("balance-ftlog", ["balance", "--dmg", "b5.dmg.json", "--ft-log", "log.csv"], None),
    ("gait-force", ["gait", "--dmg", "b20.dmg.json", "--com", "-0.03", "0.03", "--mode", "force"], None),
    ("gait-torque", ["gait", "--dmg", "b20.dmg.json", "--com", "0.05", "0.02", "--mass", "0.2"], None),
    ("plan-file", ["balance", "--dmg", "b5.dmg.json", "--com", "0.05", "0.02", "--mass", "0.25", "--out", "plan.json"],
     "plan.json"),
    ("export-csv", ["export", "plan.json", "--format", "csv", "--tray-pose", "0.4", "0", "0.2", "0", "0", "0", "1"], None),
    ("batch", ["balance", "--dmg", "b5.dmg.json", "--com-file", "coms.csv", "--jobs", "2"], None),
]

COMS_CSV = "x,y,mass\n" + "".join(
    f"{0.01 * ((7 * i) % 13 - 6):.3f},{0.01 * ((5 * i) % 9 - 4):.3f},{0.1 + 0.02 * (i % 5):.2f}\n" for i in range(24))


def run_all(folder: Path) -> dict[str, dict]:
    """Run :data:`COMMANDS` in ``folder``; return ``{name: {"rc", "sha256", "bytes"}}``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "coms.csv").write_text(COMS_CSV)
    env = dict(os.environ, DMGPLAN_DETERMINISTIC="1", DMGPLAN_CACHE=tempfile.mkdtemp())
    manifest = {}
    for name, argv, out in COMMANDS:
        proc = subprocess.run(["dmgplan", *argv], cwd=folder, env=env, capture_output=True)
        data = (folder / out).read_bytes() if out and proc.returncode == 0 else proc.stdout
        data = data.replace(str(HERE).encode(), b"<repo>")  # the same bytes from any checkout
        (folder / f"{name}.out").write_bytes(data)
        manifest[name] = {"rc": proc.returncode, "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
        print(f"{name:24s} rc={proc.returncode} {len(data):9d} B {manifest[name]['sha256'][:12]}", file=sys.stderr)
    return manifest


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--compare", type=Path, help="manifest.json of an earlier run")
    args = ap.parse_args()
    manifest = run_all(args.folder)
    (args.folder / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    if not args.compare:
        return 0
    old = json.loads(args.compare.read_text())
    diff = [k for k in sorted(set(old) | set(manifest)) if old.get(k) != manifest.get(k)]
    print("| output | before | after | same |\n|---|---|---|---|")
    for k in sorted(set(old) | set(manifest)):
        a, b = old.get(k, {}), manifest.get(k, {})
        print(f"| {k} | rc {a.get('rc')} {a.get('sha256', '')[:12]} | rc {b.get('rc')} {b.get('sha256', '')[:12]} "
              f"| {'yes' if a == b else 'NO'} |")
    print(f"{len(manifest) - len(diff)} of {len(manifest)} outputs byte-identical")
    return 1 if diff else 0


if __name__ == "__main__":
    raise SystemExit(main())
