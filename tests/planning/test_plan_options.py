"""PlanOptions.check (dmgplan.planning.options): every name and number is checked before any work,
with the messages the deeper checks give, and the Planner calls it."""

from __future__ import annotations

import math

import pytest

from dmgplan.errors import InputError
from dmgplan.gait.options import GaitOptions
from dmgplan.planning.options import PlanOptions
from dmgplan.planning.planner import Planner


def test_defaults_pass():
    PlanOptions().check()
    GaitOptions().check()


@pytest.mark.parametrize("kwargs, phrase", [
    ({"mode": "sideways"}, "unknown balancing mode 'sideways'; choose one of force, torque, both"),
    ({"angle_rule": "widest"}, "unknown target-angle rule 'widest'; choose one of clearance, middle"),
    ({"solver": "newton"}, "unknown solver 'newton'; choose one of grid, slsqp, grid+slsqp"),
    ({"compare": "length"}, "compare must be 'cost' or 'size', got 'length'"),
    ({"penalty_factor": 0.5}, "penalty factor must be a number >= 1, got 0.5"),
    ({"penalty_factor": math.nan}, "penalty factor must be a number >= 1"),
    ({"spacing": 0.0}, "the trajectory spacing must be a positive number of metres"),
    ({"spacing": math.inf}, "the trajectory spacing must be a positive number of metres"),
    ({"tie_tol": -1e-3}, "the tie-break slack must be a TieSlack in N m and N, or None"),
    ({"tie_tol": "small"}, "the tie-break slack must be a TieSlack in N m and N, or None"),
    ({"search_time_limit": -1.0}, "the search time limit must be a number of seconds >= 0 or None"),
    ({"search_time_limit": math.nan}, "the search time limit must be a number of seconds >= 0 or None"),
])
def test_bad_values_are_input_errors(kwargs, phrase):
    with pytest.raises(InputError, match=phrase.replace("+", r"\+").replace("(", r"\(")):
        PlanOptions(**kwargs).check()


def test_explicit_weights_make_the_mode_name_irrelevant():
    from dmgplan.balance.weights import BalanceWeights

    PlanOptions(mode="custom", weights=BalanceWeights.preset("force")).check()


def test_the_gait_options_check_the_shared_balance_options_too():
    with pytest.raises(InputError, match="unknown target-angle rule 'widest'"):
        GaitOptions(angle_rule="widest").check()


def test_none_tie_tol_and_numpy_numbers_pass():
    import numpy as np

    PlanOptions(tie_tol=None, spacing=np.float64(0.003), penalty_factor=np.int64(10)).check()


def test_the_planner_checks_its_options_before_any_work(tray, dmg10):
    with pytest.raises(InputError, match="unknown solver 'newton'"):
        Planner(tray, dmg10, options=PlanOptions(solver="newton"))
