"""Input validation checks (docs/inputs.md): one-line messages naming the parameter and its range."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selfright.errors import (
    DATA_MAX,
    JSON_MAX_DEPTH,
    InputError,
    check_choice,
    check_data_bound,
    check_finite_array,
    check_positive_int,
    check_range,
    json_depth,
    parse_json,
)
from selfright.trials import dlt, tracking


@given(x=st.floats(allow_nan=False, allow_infinity=False))
def test_check_range_accepts_exactly_the_interval(x):
    inside = 0.0 <= x < 1.0
    if inside:
        assert check_range("mu", x, 0.0, 1.0, hi_open=True) == x
    else:
        with pytest.raises(InputError, match=r"^mu must be in \[0, 1\), got "):
            check_range("mu", x, 0.0, 1.0, hi_open=True)


@given(x=st.sampled_from([math.nan, math.inf, -math.inf, "3", None, True]))
def test_non_numbers_and_non_finite_values_are_rejected(x):
    with pytest.raises(InputError, match="^eps must be a finite number"):
        check_range("eps", x, 0.0, None, lo_open=True)


def test_messages_are_single_lines_with_units():
    with pytest.raises(InputError) as exc:
        check_range("l_body", -1.0, 0.0, None, lo_open=True, unit="m")
    assert str(exc.value) == "l_body must be > 0 m, got -1"
    assert "\n" not in str(InputError("a\nb"))


def test_integers_choices_and_arrays():
    assert check_positive_int("trials", 3) == 3
    with pytest.raises(InputError, match=r"trials must be an integer >= 1, got 0"):
        check_positive_int("trials", 0)
    with pytest.raises(InputError, match="trials must be an integer"):
        check_positive_int("trials", 2.5)
    with pytest.raises(InputError, match="unknown method 'rk9'; valid values: euler, exact"):
        check_choice("method", "rk9", ["euler", "exact"])
    np.testing.assert_array_equal(check_finite_array("x", [1, 2]), [1.0, 2.0])
    with pytest.raises(InputError, match="x must not be empty"):
        check_finite_array("x", [])
    with pytest.raises(InputError, match="NaN or inf"):
        check_finite_array("x", [1.0, math.nan])
    with pytest.raises(InputError, match="non-numeric"):
        check_finite_array("x", ["a", "b"])


def test_data_values_are_bounded_where_their_squares_stay_finite():
    np.testing.assert_array_equal(
        check_data_bound("x", [1e9, -1e9, math.nan]), [1e9, -1e9, math.nan]
    )
    with pytest.raises(InputError) as exc:
        check_data_bound("xyzpts line 3, column pt1_X", [0.0, 1e308])
    assert str(exc.value) == (
        "xyzpts line 3, column pt1_X must be in [-1e+09, 1e+09] (the bound of data values, "
        "docs/inputs.md), got 1e+308"
    )
    with pytest.raises(InputError, match="got -inf"):
        check_data_bound("x", -math.inf)
    # the bound keeps a fit's products of squares finite, with a wide margin
    assert math.isfinite((DATA_MAX**2) ** 2 * 1e9)


def test_the_fits_refuse_numbers_beyond_the_bound():
    body = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    world = np.full((2, 3, 3), 1e308)
    with pytest.raises(InputError, match=r"^markers_world must be in \[-1e\+09, 1e\+09\]"):
        tracking.fit_rigid(world, body)
    cameras = np.stack(
        [
            dlt.pinhole_dlt([400.0, -500.0, 250.0], [0.0, 0.0, 30.0], 2000.0),
            dlt.pinhole_dlt([-450.0, -400.0, 300.0], [0.0, 0.0, 30.0], 2000.0),
        ]
    )
    with pytest.raises(InputError, match=r"^DLT coefficients must be in \[-1e\+09"):
        dlt.check_dlt(cameras * 1e300)
    pixels = np.full((2, 1, 1, 2), 1e300)
    with pytest.raises(InputError, match=r"^pixels must be in \[-1e\+09"):
        dlt.triangulate(pixels, cameras)


@pytest.mark.parametrize(
    ("text", "depth"),
    [("1", 0), ("[]", 1), ('{"a": [1, {"b": []}]}', 4), ('["[[[[", "\\"]{"]', 1), ("[[[", 3)],
)
def test_the_depth_of_json_counts_brackets_outside_strings(text, depth):
    assert json_depth(text) == depth


def test_json_input_is_bounded_in_depth_and_size_and_each_refusal_is_one_line():
    assert parse_json('{"a": [1, "]]]"]}', "f.json") == {"a": [1, "]]]"]}
    deep = "[" * (JSON_MAX_DEPTH + 1) + "]" * (JSON_MAX_DEPTH + 1)
    with pytest.raises(InputError, match=f"^f.json nests arrays and objects {JSON_MAX_DEPTH + 1} "):
        parse_json(deep, "f.json")
    assert parse_json("[" * JSON_MAX_DEPTH + "]" * JSON_MAX_DEPTH, "f.json") is not None
    with pytest.raises(InputError, match="^f.json has 1 KiB of JSON; at most 0.977 KiB is read$"):
        parse_json(" " * 1024 + "1", "f.json", max_bytes=1000)
    with pytest.raises(InputError, match=r"^f.json is not valid JSON \(Expecting"):
        parse_json('{"a": 1', "f.json")
    for text in ("[" * 100_000, "{" * 100_000):  # unclosed too: refused by the bound
        with pytest.raises(InputError, match="levels deep"):
            parse_json(text, "f.json")
