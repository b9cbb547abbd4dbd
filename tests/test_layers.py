"""The layer order of the package (pyproject.toml ``[tool.importlinter]``, docs/architecture.md) holds,
and the contract catches what it is meant to catch.

The contract is checked twice: on ``dmgplan`` itself, and on synthetic packages named ``dmgplan``
written to a temporary folder (found first on the path of a fresh process), once laid out by the
rules and once with an upward import, a lazy one inside a function, or an import cycle. The
synthetic packages are checked against the repository's own contract, copied unchanged.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib
from support import ROOT

pytest.importorskip("importlinter")

CONTRACTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
LAYERS = next(c for c in CONTRACTS if c["type"] == "layers")["layers"]
LINT = ("import sys; from importlinter.cli import lint_imports_command; "
        "sys.exit(lint_imports_command.main(args=sys.argv[1:], standalone_mode=False))")


def lint(config: Path, cwd: Path, path: Path | None = None) -> subprocess.CompletedProcess:
    """``lint-imports`` in a fresh process, with ``path`` first on PYTHONPATH."""
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(path), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-c", LINT, "--no-cache", "--no-logo", str(config)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def layer_names() -> list[str]:
    """Every package named by the layers contract (optional ones without their parentheses)."""
    names = []
    for layer in LAYERS:
        names += [part.strip().strip("()") for part in layer.replace("|", ":").split(":")]
    return names


def synthetic(tmp_path: Path, extra: dict[str, str]) -> Path:
    """A package ``dmgplan`` with one empty subpackage per layer, a downward import in each layer
    (``planning`` imports ``balance``, ``io`` imports ``dmg`` lazily), plus the modules ``extra``."""
    root = tmp_path / "src"
    pkg = root / "dmgplan"
    for name in layer_names():
        (pkg / name).mkdir(parents=True)
        (pkg / name / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "planning" / "plan.py").write_text("from dmgplan.balance import solvers\n")
    (pkg / "balance" / "solvers.py").write_text("from dmgplan.core import jsonio\n")
    (pkg / "core" / "jsonio.py").write_text("")
    (pkg / "io" / "export.py").write_text("def f():\n    from dmgplan.dmg import graph\n")
    (pkg / "dmg" / "graph.py").write_text("")
    for rel, text in extra.items():
        (pkg / rel).write_text(text)
    config = tmp_path / "pyproject.toml"
    config.write_text((ROOT / "pyproject.toml").read_text())
    return root


def test_dmgplan_keeps_its_layers_and_has_no_cycles():
    r = lint(ROOT / "pyproject.toml", ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 kept, 0 broken" in r.stdout


def test_the_contract_names_every_package_of_dmgplan():
    """A new package must be given its place in the order (the contract is exhaustive)."""
    packages = {p.name for p in (ROOT / "dmgplan").iterdir() if (p / "__init__.py").is_file()}
    assert packages <= set(layer_names()), packages - set(layer_names())
    assert next(c for c in CONTRACTS if c["type"] == "layers")["exhaustive"] is True


def test_a_synthetic_package_that_follows_the_order_passes(tmp_path):
    root = synthetic(tmp_path, {})
    r = lint(tmp_path / "pyproject.toml", tmp_path, root)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 kept, 0 broken" in r.stdout


UPWARD = [  # (importing module, its text, the contract's message)
    ("model/objects.py", "from dmgplan.dmg import graph\n", "dmgplan.model is not allowed to import dmgplan.dmg"),
    ("balance/angles.py", "def f():\n    from dmgplan.planning import plan\n",
     "dmgplan.balance is not allowed to import dmgplan.planning"),
    ("io/glb.py", "def f():\n    import dmgplan.viz\n", "dmgplan.io is not allowed to import dmgplan.viz"),
    ("core/cachedir.py", "from dmgplan.io import export\n", "dmgplan.core is not allowed to import dmgplan.io"),
    ("gait/planner.py", "from dmgplan.estimation import com\n", "dmgplan.gait is not allowed to import dmgplan.estimation"),
]


def test_an_upward_import_breaks_the_contract(tmp_path):
    """Eager or lazy (inside a function), each import up the order -- or across the two independent
    layers gait and estimation -- is reported with the importing module."""
    extra = {importer: text for importer, text, _ in UPWARD} | {"estimation/com.py": ""}
    root = synthetic(tmp_path, extra)
    r = lint(tmp_path / "pyproject.toml", tmp_path, root)
    assert r.returncode == 1, r.stdout + r.stderr
    for importer, _, message in UPWARD:
        assert message in r.stdout, (message, r.stdout)
        assert "dmgplan." + importer.removesuffix(".py").replace("/", ".") + " ->" in r.stdout, (importer, r.stdout)
    assert "dmgplan.planning.plan ->" not in r.stdout and "dmgplan.io.export ->" not in r.stdout  # the downward ones


def test_a_module_cycle_inside_a_package_breaks_the_contract(tmp_path):
    root = synthetic(tmp_path, {"dmg/a.py": "from dmgplan.dmg import b\n", "dmg/b.py": "def f():\n    from dmgplan.dmg import a\n"})
    r = lint(tmp_path / "pyproject.toml", tmp_path, root)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "No cycles are allowed in dmgplan.dmg" in r.stdout, r.stdout


def test_a_package_not_in_the_order_breaks_the_contract(tmp_path):
    root = synthetic(tmp_path, {})
    (root / "dmgplan" / "extras").mkdir()
    (root / "dmgplan" / "extras" / "__init__.py").write_text("")
    r = lint(tmp_path / "pyproject.toml", tmp_path, root)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "dmgplan.extras" in r.stdout, r.stdout
