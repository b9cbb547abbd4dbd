"""The public face of the package: what ``import dmgplan`` offers, its error classes, its typing marker."""

from __future__ import annotations

import inspect
import subprocess
import sys

from support import PACKAGE

import dmgplan
import dmgplan.errors as errors


def _error_classes() -> set[str]:
    return {n for n, c in vars(errors).items() if inspect.isclass(c) and issubclass(c, errors.DmgplanError)}


def test_every_error_class_is_exported_from_errors_and_from_dmgplan():
    names = _error_classes()
    assert len(names) == 11 and "DocumentError" in names
    assert set(errors.__all__) == names
    assert names <= set(dmgplan.__all__)
    for n in names:
        assert getattr(dmgplan, n) is getattr(errors, n)


def test_document_error_is_an_input_error_raised_by_validate():
    from dmgplan.io.validate import validate_document

    assert issubclass(dmgplan.DocumentError, dmgplan.InputError) and dmgplan.DocumentError.exit_code == 2
    try:
        validate_document({"schema": "no.such/1"})
    except dmgplan.DocumentError as exc:
        assert "unknown document kind" in str(exc)
    else:
        raise AssertionError("an unknown schema validated")


def test_dir_lists_the_lazy_classes_and_all_names_resolve():
    listed = dir(dmgplan)
    for name in dmgplan.__all__:
        assert name in listed, name
        assert getattr(dmgplan, name) is not None
    assert dmgplan.Planner.__module__ == "dmgplan.planning.planner"
    assert dmgplan.GaitOptions.__module__ == "dmgplan.gait.options"


def test_import_dmgplan_does_not_import_the_planner():
    code = "import sys, dmgplan; print(sorted(m for m in sys.modules if m.startswith('dmgplan.planning')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_package_is_marked_as_typed_and_ships_the_marker():
    import tomllib
    from support import ROOT

    assert (PACKAGE / "py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["dmgplan"]
    assert "py.typed" in data


def test_version_comes_from_core():
    from dmgplan.core.version import __version__

    assert dmgplan.__version__ == __version__
    assert __version__.count(".") == 2
