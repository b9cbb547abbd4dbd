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


@settings(max_examples=200, deadline=None)
@given(st.lists(floats, max_size=30), st.integers(1, 3))
def test_float_texts_are_the_texts_json_dumps_writes(values, repeat):
    """The formatter shared by the one-pass encoder and the DMG writer (``float_texts``): each value's
    text is what ``json.dumps`` prints for it rounded to 12 significant digits (-0.0 as 0.0),
    repeated values included, in order and for any shape."""
    a = np.array(values * repeat, dtype=float)
    want = [json.dumps(0.0 if x == 0.0 else float(f"{x:.12g}")) for x in a.tolist()]
    assert jsonio.float_texts(a) == want
    assert jsonio.float_texts(a.reshape(repeat, -1) if a.size else a) == want
    assert [jsonio.float_text(x) for x in a.tolist()] == want
    assert jsonio.dumps(a.tolist()) == "[" + ",".join(want) + "]"


def test_float_texts_refuse_non_finite_values():
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError):
            jsonio.float_texts(np.array([1.0, bad]))


@given(st.text(max_size=12))
def test_string_text_is_json_dumps_of_the_string(s):
    assert jsonio.string_text(s) == json.dumps(s)


def test_float_text_over_every_magnitude_and_random_bit_patterns():
    """The formatter writes the digits of ``.12g`` without the round trip through a float where it can;
    the reference here always takes the round trip (``repr(float(f"{x:.12g}"))``), over every decimal
    exponent, the switches between fixed and exponent notation, and random doubles (fixed seed)."""
    import math
    import random
    import struct

    rnd = random.Random(5)
    xs = [1.0, 2.0, 1e11, 999999999999.0, 999999999999.5, 1e12, 123456789012.4, 1e15, 1e16, 1e17, 0.0001,
          0.00001, 9.99999999999e-5, 0.000099999999999995, 5e-324, -0.0, 0.0, 1 / 3]
    xs += [rnd.uniform(1, 10) * float(f"1e{e}") * rnd.choice((1, -1)) for e in range(-323, 308) for _ in range(20)]
    xs += [struct.unpack("d", struct.pack("Q", rnd.getrandbits(64)))[0] for _ in range(20000)]
    for x in (x for x in xs if math.isfinite(x)):
        assert jsonio.float_text(x) == repr(0.0 if x == 0.0 else float(f"{x:.12g}")), x


def test_records_with_the_same_keys_in_any_order_and_types_are_written_as_before():
    """The kept key orders (by a dict's keys in insertion order) give each dict its own sorted keys,
    timing rule and fallback: same keys in other orders, other value types, integer keys after
    string ones."""
    docs = [{"t": 0.5, "b": [1.0, -0.0], "compute_time_s": 1.25}, {"compute_time_s": 3, "t": 2, "b": None},
            {"b": "x", "t": 1e-7, "compute_time_s": True}, {1: 2.0, 0: "a"}, {True: 1.0}, {"t": {"time_s": 0.1}}]
    for zero_times in (False, True):
        for _ in range(2):  # the second pass reads the kept orders
            for d in docs:
                assert jsonio.dumps(d, deterministic=zero_times) == _reference(d, zero_times)
