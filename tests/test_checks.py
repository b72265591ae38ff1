"""snmode_drake.checks: what counts as a number, and the one check for a positive one."""

import math
import re

import numpy as np
import pytest

from snmode_drake.checks import check_positive, is_number

NUMBERS = [1, 2.5, np.int64(3), np.int8(1), np.float32(0.5), np.float64(1e-300), 10**30]
NOT_NUMBERS = [True, False, np.bool_(True), "1.0", None, 1j, np.array(1.0), np.ones(2), [1.0]]


@pytest.mark.parametrize("v", NUMBERS, ids=repr)
def test_numbers(v):
    assert is_number(v)
    out = check_positive("x", v)
    assert type(out) is float and out == float(v)


@pytest.mark.parametrize("v", NOT_NUMBERS, ids=repr)
def test_not_numbers_are_refused_even_where_their_value_would_do(v):
    assert not is_number(v)
    with pytest.raises(ValueError, match=re.escape(f"x: must be a finite number > 0, got {v!r}")):
        check_positive("x", v)


@pytest.mark.parametrize("v", [0, 0.0, -0.0, -1, -1e-300, math.nan, math.inf, -math.inf, 10**400])
def test_zero_negative_and_non_finite_are_refused(v):
    with pytest.raises(ValueError) as e:
        check_positive("tol", v)
    assert str(e.value) == f"tol: must be a finite number > 0, got {v!r}"


def test_zero_ok_takes_zero_and_still_refuses_the_rest():
    assert check_positive("growth", 0, zero_ok=True) == 0.0
    assert check_positive("growth", np.float64(2.0), zero_ok=True) == 2.0
    for v in (-1e-12, math.nan, math.inf, False):
        with pytest.raises(ValueError) as e:
            check_positive("growth", v, zero_ok=True)
        assert str(e.value) == f"growth: must be a finite number >= 0, got {v!r}"


def test_a_unit_is_named_in_the_message():
    assert check_positive("--timeout", 30, unit="seconds") == 30.0
    with pytest.raises(ValueError) as e:
        check_positive("--timeout", 0.0, unit="seconds")
    assert str(e.value) == "--timeout: must be a positive, finite number of seconds, got 0.0"
    with pytest.raises(ValueError) as e:
        check_positive("wait", -1, zero_ok=True, unit="seconds")
    assert str(e.value) == "wait: must be a non-negative, finite number of seconds, got -1"


def test_the_callers_exception_class_is_raised():
    class ConfigError(ValueError):
        pass

    with pytest.raises(ConfigError, match=r"^shoot_f.lr: must be a finite number > 0, got -1$"):
        check_positive("shoot_f.lr", -1, error=ConfigError)
