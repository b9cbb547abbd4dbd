"""The size rules of docs/architecture.md ("Size rules") hold for the library and the command line.

- a module has at most :data:`MODULE_LINES` lines;
- a function has at most :data:`FUNCTION_LINES` lines besides its docstring;
- a function takes at most :data:`PARAMETERS` parameters (``self`` and ``cls`` not counted); what
  travels together goes in a small dataclass.

A command function of the command line (decorated with ``@app.command``) lists typer's declaration
of the command's options, one parameter per option: its parameters are not counted, nor is the
``register`` function around it, whose length is that declaration; the command's body is.
Lines are counted from the first statement after the docstring (a long signature is not a long body).

The rules are checked on the source text with :mod:`ast` (nothing is imported), and the checker is
shown to catch a synthetic module that breaks each rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from support import ROOT

MODULE_LINES = 600
FUNCTION_LINES = 60
PARAMETERS = 8


def _is_command(fn: ast.AST) -> bool:
    return any(isinstance(d, ast.Call) and isinstance(d.func, ast.Attribute) and d.func.attr == "command"
               for d in getattr(fn, "decorator_list", ()))


def _body_lines(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the first statement after the docstring to the function's end (0 for a docstring alone)."""
    body = fn.body
    first = body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        body = body[1:]
    return fn.end_lineno - body[0].lineno + 1 if body else 0


def _parameters(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    return len([n for n in names if n not in ("self", "cls")])


def violations(source: str, name: str) -> list[str]:
    """Every size rule ``source`` (a module called ``name``) breaks, one line each."""
    out = []
    lines = source.count("\n")
    if lines > MODULE_LINES:
        out.append(f"{name}: {lines} lines (at most {MODULE_LINES})")
    tree = ast.parse(source)
    exempt: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and any(
                _is_command(inner) for inner in ast.walk(node) if inner is not node):
            exempt.add(id(node))  # a register() holding a command declaration
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        where = f"{name}:{node.lineno} {node.name}"
        if id(node) not in exempt and _body_lines(node) > FUNCTION_LINES:
            out.append(f"{where}: {_body_lines(node)} lines besides its docstring (at most {FUNCTION_LINES})")
        if not _is_command(node) and _parameters(node) > PARAMETERS:
            out.append(f"{where}: {_parameters(node)} parameters (at most {PARAMETERS})")
    return out


def _sources() -> list[Path]:
    return sorted([*(ROOT / "dmgplan").rglob("*.py"), *(ROOT / "cli").rglob("*.py")])


def test_the_library_and_the_command_line_keep_the_size_rules():
    found = [v for p in _sources() for v in violations(p.read_text(), str(p.relative_to(ROOT)))]
    assert not found, "size rules broken:\n" + "\n".join(found)


@pytest.mark.parametrize("source, expected", [
    ("x = 1\n" * (MODULE_LINES + 1), "lines (at most"),
    ("def f():\n    '''doc\n    more'''\n" + "    x = 1\n" * (FUNCTION_LINES + 1), "besides its docstring"),
    ("def f(" + ", ".join(f"a{i}" for i in range(PARAMETERS + 1)) + "):\n    pass\n", "parameters (at most"),
    ("def register(app):\n    @app.command('x')\n    def x(a):\n        '''doc'''\n"
     + "        y = 1\n" * (FUNCTION_LINES + 1), "besides its docstring"),
])
def test_the_checker_catches_each_rule(source, expected):
    assert any(expected in v for v in violations(source, "synthetic.py"))


def test_the_checker_passes_what_keeps_the_rules():
    ok = ("class A:\n    def m(self, " + ", ".join(f"a{i}" for i in range(PARAMETERS)) + "):\n"
          "        '''a docstring\n" + "        line\n" * 80 + "        '''\n" + "        x = 1\n" * FUNCTION_LINES)
    cmd = ("def register(app):\n    @app.command('x')\n    def x(" + ", ".join(f"a{i}" for i in range(40)) + "):\n"
           "        '''doc'''\n        run(locals())\n" + "    y = 1\n" * 70)
    assert violations(ok, "a.py") == [] and violations(cmd, "b.py") == []
