"""The one ``--vary`` grammar (selfright.vary): ranges, lists and their bad input."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from selfright.errors import InputError
from selfright.vary import VaryAxis, parse_vary


def test_a_range_includes_its_stop_and_is_rounded_to_12_decimals():
    axis = parse_vary("eps=0.02:0.30:0.01")
    assert axis.key == "eps" and len(axis.values) == 29
    assert axis.values[0] == 0.02 and axis.values[-1] == 0.3 and axis.values[1] == 0.03


def test_a_list_keeps_its_order():
    assert parse_vary(" wing = 30, 10,20 ") == VaryAxis("wing", (30.0, 10.0, 20.0))


@given(
    lo=st.floats(-1e3, 1e3, allow_nan=False),
    step=st.floats(1e-2, 10.0, allow_nan=False),
    n=st.integers(1, 200),
)
def test_a_range_has_the_count_its_bounds_give(lo, step, n):
    hi = lo + step * (n - 1)
    values = parse_vary(f"k={lo!r}:{hi!r}:{step!r}").values
    assert len(values) in (n - 1, n, n + 1)
    assert all(b > a for a, b in zip(values, values[1:], strict=False))
    assert math.isclose(values[0], lo, abs_tol=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("eps", "--vary must be KEY=START:STOP:STEP or KEY=V1,V2,..."),
        ("=1,2", "--vary must be KEY="),
        ("eps=", "--vary must be KEY="),
        ("eps=a:b:c", "--vary eps: values must be numbers"),
        ("eps=1:2", "--vary eps: give START:STOP:STEP"),
        ("eps=1:2:3,4", "--vary eps: give START:STOP:STEP"),
        ("eps=0:1:0", "--vary eps: STEP must be > 0"),
        ("eps=2:1:0.5", "--vary eps: STOP must be >= START"),
        ("eps=0:inf:1", "--vary eps: START, STOP and STEP must be finite"),
        ("eps=1,nan", "--vary eps: values must be finite"),
        ("eps=1,1", "--vary eps: values must be distinct"),
        ("eps=0:1000:0.001", "--vary eps: at most 100 values"),
        ("eps=1,2,3", "--vary eps: at most 2 values"),
    ],
)
def test_bad_input_is_one_line_naming_the_flag_and_key(text, message):
    limit = 2 if text == "eps=1,2,3" else 100
    with pytest.raises(InputError) as err:
        parse_vary(text, values_max=limit)
    assert message in str(err.value) and "\n" not in str(err.value)
