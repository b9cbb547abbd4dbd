"""The checker shares no code with what it checks: it never imports the planner's collision,
obstacle, frame, planning, balance or mechanics modules (nor FCL), statically or while it runs."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

from support import PACKAGE

CHECK = PACKAGE / "check"
FORBIDDEN = ("dmgplan.dmg.collision", "dmgplan.dmg.obstacles", "dmgplan.dmg.build", "dmgplan.dmg.precheck",
             "dmgplan.geometry.frames", "dmgplan.planning", "dmgplan.balance", "dmgplan.mechanics", "fcl")


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def test_no_check_module_imports_what_it_checks():
    for path in CHECK.glob("*.py"):
        bad = {m for m in _imports(path) if m.startswith(FORBIDDEN)}
        assert not bad, (path.name, bad)


def test_a_verify_run_loads_none_of_them(tray, dmg10, tmp_path):
    """(The tray and the DMG are loaded first: preparing a mesh is not the checker's work.)"""
    from dmgplan.planning.planner import Planner, PlanOptions

    plan = Planner(tray, dmg10, [], PlanOptions()).plan([0.05, 0.02], 0.25)
    (tmp_path / "plan.json").write_text(json.dumps(plan.to_dict()))
    dmg10.save(tmp_path / "d.json")
    code = (
        "import json, sys\n"
        "from dmgplan.model.tray import Tray\n"
        "from dmgplan.dmg.graph import DMG\n"
        f"tray, dmg = Tray.load(), DMG.load({str(tmp_path / 'd.json')!r})\n"
        "before = set(sys.modules)\n"
        "from dmgplan.check.verify import verify_plan\n"
        f"rep = verify_plan(json.load(open({str(tmp_path / 'plan.json')!r})), dmg, tray)\n"
        "assert rep['ok'], rep\n"
        f"print(json.dumps(sorted(m for m in set(sys.modules) - before if m.startswith({FORBIDDEN!r}))))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=True)
    assert json.loads(r.stdout) == []
