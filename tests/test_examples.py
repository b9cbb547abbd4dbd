"""Reproductions of the Manipulation Gaits experiments (Table 1, Fig. 5)."""

import csv
import runpy
import sys

import numpy as np
import pytest
from support import EXAMPLES

sys.path.insert(0, str(EXAMPLES))  # the paper's experiments live there

from mg_experiments import (  # noqa: E402
    TABLE1,
    ball_rotation_mdp,
    ball_translation_mdp,
    format_sequence,
    plot_learning_curve,
    rotation_learning_curve,
    translation_experiment,
    write_learning_curve_csv,
)

from dmgplan.control.learning import shortest_path, value_iteration
from dmgplan.control.mdp import GraspState, keeps_closure, reachable_states
from dmgplan.errors import InputError

TABLE1_NOTATION = [
    "Φg|l,r(l,r) < Φc|l,r",
    "Φg|r(r,g) < Φg|l,r(l,r)",
    "Φc|l < Φg|r(r,g)",
    "Φm|r(ref) < Φg|r(r,g)",
]


@pytest.fixture(scope="module")
def curve():
    return rotation_learning_curve()


# -- translation (Table 1) --------------------------------------------------------------------------
def test_pruned_translation_mdp_offers_the_figure4_arrows():
    mdp = ball_translation_mdp(pruned=True)
    offered = {str(s): [mdp.label(a) for a in mdp.actions(s)] for s in reachable_states(mdp)}
    assert offered == {
        "{}": ["C1"],
        "{(l,r)}": ["C2", "C3"],
        "{(l,r),(r,g)}": ["C3", "C7"],
        "{(l,g),(l,r)}": ["C2", "C6"],
        "{(r,g)}": ["C4", "Mr"],
        "{(l,g)}": ["C5"],
        "{(r,g)} +goal": [],
    }
    # every offered action satisfies the pruning rule; the full MDP also offers unsafe ones
    full = ball_translation_mdp(pruned=False)
    s = GraspState.of(["l,r"])
    unsafe = {full.label(a): a for a in full.actions(s) if not keeps_closure(s, a)}
    assert set(unsafe) == {"C4", "C5", "C6", "C7", "Mr", "Ml", "Φm|r(ref)", "Φm|l(ref)", "Φm|l,r(ref)",
                           "Φg|r(r,g)", "Φg|l(l,g)"}
    assert all(full.outcomes(s, a)[0].state.flags == {"failure"} for a in unsafe.values())


def test_exact_solvers_agree_on_table1():
    mdp = ball_translation_mdp(pruned=True)
    path = shortest_path(mdp)
    assert tuple(mdp.label(a) for a in path.actions) == TABLE1
    assert [a.notation() for a in path.actions] == TABLE1_NOTATION
    vi = value_iteration(mdp, gamma=0.9)
    assert np.isclose(vi.values[mdp.initial_state()], 0.9**3)  # reward 1 on the 4th step


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_learning_with_pruning_finds_table1_safely(seed):
    res = translation_experiment(pruned=True, seed=seed)
    assert res.labels == TABLE1 and res.reached_goal
    assert [a.notation() for a in res.sequence] == TABLE1_NOTATION
    assert res.unsafe_actions == 0 and res.drops == 0
    assert res.learning.reached_goal.mean() > 0.9


def test_learning_without_pruning_explores_unsafe_actions():
    res = translation_experiment(pruned=False, seed=0)
    assert res.unsafe_actions > 0
    assert res.drops == res.unsafe_actions  # in this model an unsafe action drops the ball
    assert res.unsafe_actions == res.learning.count(lambda s, a: not keeps_closure(s, a))
    assert res.optimal == TABLE1


def test_format_sequence_prints_paper_notation():
    mdp = ball_translation_mdp()
    lines = format_sequence(mdp, shortest_path(mdp).actions)
    assert lines[0] == "1  C1   Φg|l,r(l,r) < Φc|l,r"
    assert lines[3] == "4  Mr   Φm|r(ref) < Φg|r(r,g)"
    assert format_sequence(mdp, shortest_path(mdp).actions, ascii=True)[2] == "3  C7   Phi_c|l < Phi_g|r(r,g)"


# -- rotation (Fig. 5) ------------------------------------------------------------------------------
def test_rotation_optimum_is_seven_steps():
    mdp = ball_rotation_mdp()
    path = shortest_path(mdp)
    assert len(path.actions) == 7
    assert [mdp.label(a) for a in path.actions] in (["C2", "C7", "Rr", "C4", "C3", "C6", "Rl"],
                                                    ["C3", "C6", "Rl", "C5", "C2", "C7", "Rr"])
    assert np.isclose(value_iteration(mdp, gamma=0.9).values[mdp.initial_state()], 0.9**6)


def test_rotation_learning_curve_drops_toward_optimal(curve):
    assert curve.steps.shape == (18, 40) and list(curve.episode[[0, -1]]) == [1, 40]
    assert curve.optimal == 7
    assert curve.steps.min() >= 7 and curve.steps.max() <= 15
    first, last = curve.mean[:5].mean(), curve.mean[-10:].mean()
    assert first > 11.0 and last < 8.5 and first - last > 3.0
    assert curve.unsafe_actions == 0
    assert np.median(curve.greedy_steps) == 7
    # reproducible
    again = rotation_learning_curve(runs=2)
    assert np.array_equal(again.steps, curve.steps[:2])


def test_learning_curve_csv_round_trip(curve, tmp_path):
    path = write_learning_curve_csv(curve, tmp_path / "curve.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 40
    assert list(rows[0])[:6] == ["episode", "mean_steps", "std_steps", "min_steps", "max_steps", "optimal_steps"]
    assert np.allclose([float(r["mean_steps"]) for r in rows], curve.mean, atol=1e-4)
    assert [int(r["run_18"]) for r in rows] == list(curve.steps[17])
    with pytest.raises(InputError):
        write_learning_curve_csv(curve, tmp_path / "missing" / "curve.csv")


def test_learning_curve_png(curve, tmp_path):
    pytest.importorskip("matplotlib")
    path = plot_learning_curve(curve, tmp_path / "curve.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_learning_curve_png_without_matplotlib(curve, tmp_path, monkeypatch):
    for name in ("matplotlib", "matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(InputError, match=r"pip install dmgplan\[viz\]"):
        plot_learning_curve(curve, tmp_path / "curve.png")


# -- the example scripts ----------------------------------------------------------------------------


def test_example_scripts_run(tmp_path, capsys):
    trans = runpy.run_path(str(EXAMPLES / "ball_translation.py"))
    assert trans["main"](["--runs", "2", "--episodes", "40"]) == 0
    out = capsys.readouterr().out
    assert "3  C7   Φc|l < Φg|r(r,g)" in out and "unsafe actions executed while learning: total 0" in out
    rot = runpy.run_path(str(EXAMPLES / "rotation_learning_curve.py"))
    csv_path, png_path = tmp_path / "c.csv", tmp_path / "c.png"
    assert rot["main"](["--runs", "2", "--csv", str(csv_path), "--png", str(png_path)]) == 0
    out = capsys.readouterr().out
    assert "7  Rl   Φm|l(ref) < Φg|l(l,g)" in out and csv_path.exists()
