"""README's prose numbers come from a run: the gait paragraph is checked against a fresh run (slow)."""

from __future__ import annotations

import json
import os
import re
import subprocess

import pytest
from support import DMGPLAN, ROOT

EXE = DMGPLAN


@pytest.mark.slow
def test_readme_gait_paragraph_matches_a_fresh_run(tmp_path):
    text = " ".join((ROOT / "README.md").read_text().split())
    line = "gait --com -0.03 0.03 --mass 0.3 --mode force --compare-plan --out gait.json"
    assert f"dmgplan {line}" in (ROOT / "README.md").read_text()
    env = dict(os.environ, DMGPLAN_CACHE=str(tmp_path / "cache"))
    subprocess.run([EXE, *line.split()], cwd=tmp_path, env=env, check=True, capture_output=True, timeout=900)
    g = json.loads((tmp_path / "gait.json").read_text())
    said = re.search(r"over a limit: (\d+) of them .*? in (\d+) short slides, (\d+) alternating runs, with a peak "
                     r"torque of ([\d.]+) N m", text)
    assert said, "README's gait paragraph changed its wording: update this test"
    fresh = (str(g["plan_comparison"]["limit_violations"]), str(g["gait"]["n_slides"]), str(g["gait"]["n_runs"]),
             f"{g['wrench_profile']['peak']['torque_Nm']:.3f}")
    assert said.groups() == fresh, f"README says {said.groups()}, a fresh run gives {fresh}"
