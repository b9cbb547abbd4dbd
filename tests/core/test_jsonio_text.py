"""The one-pass compact encoder of ``dumps`` writes every byte ``json.dumps`` writes of the cleaned document.

The reference is the standard library's encoder on :func:`dmgplan.core.jsonio._clean`'s output
(sorted keys, compact separators, no NaN); documents come from hypothesis: nested dicts and lists
of floats (tiny, huge, negative zero, binary fractions), ints, bools, None, non-ASCII and escaped
strings, tuples, numpy scalars and arrays, integer keys, typed mappings and timing fields.
"""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmgplan.core import jsonio


class _Doc(Mapping):
    """A read-only mapping that is not a dict (as the typed results are)."""

    def __init__(self, d):
        self._d = d

    def __getitem__(self, k):
        return self._d[k]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)


def _reference(obj, zero_times: bool) -> str:
    return json.dumps(jsonio._clean(obj, zero_times), sort_keys=True, separators=(",", ":"), allow_nan=False)


floats = st.floats(allow_nan=False, allow_infinity=False) | st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 0.1, 1 / 3, 2.5e15])
numpy_scalars = st.builds(np.float64, floats) | st.builds(np.int64, st.integers(-2**40, 2**40)) | st.builds(np.bool_, st.booleans())
leaves = floats | st.integers(-2**70, 2**70) | st.booleans() | st.none() | st.text(max_size=8) | numpy_scalars
keys = st.sampled_from(["time_s", "compute_time_s", "a_time_s", "x", "", "é", 'q"\\\n', "time_sx"]) | st.text(max_size=6)


def _extend(children):
    return (st.lists(children, max_size=5) | st.tuples(children, children)
            | st.dictionaries(keys, children, max_size=5)
            | st.dictionaries(st.integers(-3, 3), children, max_size=3)
            | st.builds(lambda d: _Doc(d), st.dictionaries(keys, children, max_size=4))
            | st.builds(lambda xs: np.array(xs, dtype=float), st.lists(floats, max_size=4)))


documents = st.recursive(leaves, _extend, max_leaves=40)


@settings(max_examples=400, deadline=None)
@given(documents, st.booleans())
def test_compact_dumps_is_json_dumps_of_the_cleaned_document(doc, zero_times):
    assert jsonio.dumps(doc, deterministic=zero_times) == _reference(doc, zero_times)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), [1.0, -float("inf")], {"a": np.float64("nan")}])
def test_non_finite_numbers_are_refused_as_before(bad):
    with pytest.raises(ValueError):
        _reference(bad, False)
    with pytest.raises(ValueError):
        jsonio.dumps(bad, deterministic=False)


def test_a_plan_line_is_byte_identical():
    """A whole plan (the batch's line) as the reference writes it."""
    from dmgplan.dmg.build import build_dmg
    from dmgplan.model.tray import Tray
    from dmgplan.planning.planner import Planner

    tray = Tray.load()
    dmg = build_dmg(tray, step=0.01, angle_step=np.radians(10))
    plan = Planner(tray, dmg).plan([0.05, 0.02], 0.25).with_blocks(row=1, id="c0")
    for zero_times in (False, True):
        assert jsonio.dumps(plan, deterministic=zero_times) == _reference(plan, zero_times)
