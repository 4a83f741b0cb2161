"""Input validation checks (docs/inputs.md): one-line messages naming the parameter and its range."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from selfright.errors import (
    InputError,
    check_choice,
    check_finite_array,
    check_positive_int,
    check_range,
)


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
