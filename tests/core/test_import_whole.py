"""Ctrl-C during the import of a library that catches BaseException is not lost."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

# a module that, like trimesh's optional imports, turns anything raised while it loads into a placeholder
SWALLOWER = textwrap.dedent("""
    import os, signal, threading
    # the signal comes from another thread, as a BLAS or progress-bar thread may receive it
    t = threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT))
    try:
        t.start(); t.join()
        for _ in range(10000):
            pass
        caught = None
    except BaseException as exc:
        caught = exc
""")

RUNNER = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    how = sys.argv[2]
    try:
        if how == "plain":
            import swallower
        else:
            from dmgplan.core.imports import import_whole
            swallower = import_whole("swallower")
        print("carried on", type(swallower.caught).__name__)
    except KeyboardInterrupt:
        print("interrupted")
""")


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("how, said", [("plain", "carried on KeyboardInterrupt"), ("whole", "interrupted")])
def test_a_sigint_while_a_swallowing_module_loads(tmp_path, how, said):
    (tmp_path / "swallower.py").write_text(SWALLOWER)
    out = subprocess.run([sys.executable, "-c", RUNNER, str(tmp_path), how], capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.strip() == said, out.stderr
