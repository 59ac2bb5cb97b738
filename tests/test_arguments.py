"""The argument checks of grinding.systems.arguments, alone, with hand-picked values."""

import math
import re

import numpy as np
import pytest

from grinding.systems.arguments import number, vector


@pytest.mark.parametrize("value, kwargs, expected", [
    (0.0, dict(minimum=0.0), 0.0),
    (2, dict(above=0.0), 2.0),
    ("1e-3", dict(above=0.0), 1e-3),
    (np.float64(0.5), dict(above=0.0, maximum=1.0), 0.5),
    (1.0, dict(above=0.0, maximum=1.0), 1.0),
    (-3.5, {}, -3.5),
    (99.999, dict(minimum=0.0, below=100.0), 99.999),
    (math.inf, dict(above=0.0, allow_inf=True), math.inf),
    (-math.inf, dict(allow_inf=True), -math.inf),
])
def test_number_returns_an_accepted_value_as_a_float(value, kwargs, expected):
    result = number(value, "x", **kwargs)
    assert type(result) is float
    assert result == expected


@pytest.mark.parametrize("value, kwargs, message", [
    (-1.0, dict(minimum=0.0, unit="1/s"), "K_Dn must be a finite number >= 0 (1/s), got -1.0"),
    (0.0, dict(above=0.0, unit="s"), "K_Dn must be a finite number > 0 (s), got 0.0"),
    (1.0, dict(above=1.0), "K_Dn must be a finite number > 1, got 1.0"),
    (100.0, dict(minimum=0.0, below=100.0, unit="N"),
     "K_Dn must be a finite number in [0, 100) (N), got 100.0"),
    (0.0, dict(above=0.0, maximum=1.0), "K_Dn must be a finite number in (0, 1], got 0.0"),
    (1.5, dict(above=0.0, maximum=1.0), "K_Dn must be a finite number in (0, 1], got 1.5"),
    (0.25, dict(above=0.0, below=0.25, unit="rad"),
     "K_Dn must be a finite number in (0, 0.25) (rad), got 0.25"),
    (2.0, dict(maximum=1.5), "K_Dn must be a finite number <= 1.5, got 2.0"),
    (math.inf, dict(minimum=0.0), "K_Dn must be a finite number >= 0, got inf"),
    (math.nan, {}, "K_Dn must be a finite number, got nan"),
    (math.nan, dict(allow_inf=True), "K_Dn must be a number, got nan"),
    (-math.inf, dict(above=0.0, allow_inf=True, unit="rad/s"),
     "K_Dn must be a number > 0 (rad/s), got -inf"),
    ("fast", dict(minimum=0.0), "K_Dn must be a finite number >= 0, got 'fast'"),
    (None, dict(above=0.0), "K_Dn must be a finite number > 0, got None"),
    (True, {}, "K_Dn must be a finite number, got True"),
    ([1.0], {}, "K_Dn must be a finite number, got [1.0]"),
])
def test_number_refusal_names_argument_value_and_allowed(value, kwargs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        number(value, "K_Dn", **kwargs)


def test_number_shows_a_computed_bound_exactly_enough():
    with pytest.raises(ValueError, match=re.escape("in (0, 1.5707963267949) (rad)")):
        number(2.0, "position_margin", above=0.0, below=math.pi / 2, unit="rad")


@pytest.mark.parametrize("value, kwargs, expected", [
    (2.0, {}, [2.0, 2.0, 2.0]),
    (1, {}, [1.0, 1.0, 1.0]),
    ([1.0, 2.5, 3.0], {}, [1.0, 2.5, 3.0]),
    ((0.0, 0.0, 4.0), dict(allow_zero=True), [0.0, 0.0, 4.0]),
    (0.0, dict(allow_zero=True), [0.0, 0.0, 0.0]),
    (np.array([0.1, 0.2, 0.3]), {}, [0.1, 0.2, 0.3]),
])
def test_vector_returns_size_floats(value, kwargs, expected):
    result = vector(value, "x", 3, **kwargs)
    assert isinstance(result, np.ndarray) and result.dtype == float and result.shape == (3,)
    np.testing.assert_array_equal(result, expected)


def test_vector_returns_a_copy():
    given = np.array([1.0, 2.0, 3.0])
    result = vector(given, "x", 3)
    given[0] = 9.0
    np.testing.assert_array_equal(result, [1.0, 2.0, 3.0])


@pytest.mark.parametrize("value, kwargs, message", [
    (0.0, dict(unit="kg m^2"), "M_i must be a finite number > 0 (kg m^2) or 3 of them, got 0.0"),
    ([1.0, -1.0, 1.0], dict(allow_zero=True),
     "M_i must be a finite number >= 0 or 3 of them, got [1.0, -1.0, 1.0]"),
    ([1.0, 0.0, 1.0], {}, "M_i must be a finite number > 0 or 3 of them, got [1.0, 0.0, 1.0]"),
    ([1.0, 2.0], {}, "M_i must be a finite number > 0 or 3 of them, got [1.0, 2.0]"),
    ([1.0], {}, "M_i must be a finite number > 0 or 3 of them, got [1.0]"),
    (math.inf, {}, "M_i must be a finite number > 0 or 3 of them, got inf"),
    ([1.0, math.nan, 1.0], dict(allow_zero=True),
     "M_i must be a finite number >= 0 or 3 of them, got [1.0, nan, 1.0]"),
    ("fast", {}, "M_i must be a finite number > 0 or 3 of them, got 'fast'"),
    (None, {}, "M_i must be a finite number > 0 or 3 of them, got None"),
    (True, {}, "M_i must be a finite number > 0 or 3 of them, got True"),
])
def test_vector_refusal_names_argument_value_and_allowed(value, kwargs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        vector(value, "M_i", 3, **kwargs)


def test_vector_refuses_a_matrix():
    with pytest.raises(ValueError, match=r"^K_Dr must be a finite number > 0 \(1/s\) or 3 of"):
        vector(np.eye(3), "K_Dr", 3, unit="1/s")
