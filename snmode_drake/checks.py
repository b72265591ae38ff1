"""Argument checks that the core, `training`, ``systems/`` and ``diagrams/`` share (numpy only:
no torch, no drake), so that a bad argument is refused by one contract and reads the same
wherever it is given.

`is_number` says what counts as a number; `check_positive` refuses anything but a finite
number > 0 (or >= 0), naming the argument and the value given.
"""

from __future__ import annotations

import math

import numpy as np


def is_number(value) -> bool:
    """Whether ``value`` is a real number: a Python ``int`` or ``float``, or a numpy integer or
    floating scalar. A bool (Python or numpy) is a flag, not a number; complex numbers,
    strings, None and arrays (0-d ones too) are not numbers either. Says nothing about
    finiteness."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def check_positive(
    name: str,
    value,
    *,
    zero_ok: bool = False,
    unit: str | None = None,
    error: type[Exception] = ValueError,
) -> float:
    """``value`` as a float if it is a finite number > 0 (``zero_ok``: >= 0), else ``error``.

    Accepted: what `is_number` accepts (``int``, ``float``, numpy integer and floating
    scalars; never a bool) whose float is finite and > 0, or >= 0 with ``zero_ok``. Refused:
    nan, +-inf, an int too large for a float, 0 (unless ``zero_ok``), negative numbers, and
    every non-number (bool, str, None, arrays).

    Args:
        name: the argument as its user knows it, the message's first word: ``"tol"``,
            ``"--timeout"``, ``"ReferenceLimits.ee_speed"``.
        value: what was given.
        zero_ok: accept 0 as well (the ``>= 0`` variant).
        unit: the value's unit in words (``"seconds"``), for the message.
        error: the exception class raised, called with the message alone: ValueError or a
            subclass the caller's callers tell apart (a ConfigError, a ModelFileError).

    The message names the argument and the value given (its ``repr``)::

        {name}: must be a finite number > 0, got {value!r}                 (no unit)
        {name}: must be a finite number >= 0, got {value!r}                (zero_ok)
        {name}: must be a positive, finite number of {unit}, got {value!r}
        {name}: must be a non-negative, finite number of {unit}, got {value!r}   (zero_ok)
    """
    ok = is_number(value)
    if ok:
        try:
            v = float(value)
        except OverflowError:  # an int past the largest float
            ok = False
        else:
            ok = math.isfinite(v) and (v >= 0 if zero_ok else v > 0)
    if not ok:
        if unit is None:
            expected = f"a finite number {'>=' if zero_ok else '>'} 0"
        else:
            expected = f"a {'non-negative' if zero_ok else 'positive'}, finite number of {unit}"
        raise error(f"{name}: must be {expected}, got {value!r}")
    return v
