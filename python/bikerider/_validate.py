"""The one check of each kind of number the API takes, so that every function
refuses the same things with the same message:

- :func:`real`: a real number (an ``int``, a ``float`` or a NumPy real scalar),
  never a string, a boolean or None — ``float('5')`` would read ``'5'``;
- :func:`reals`: an array of real numbers, by the same rule, element by element;
- :func:`integer`: a whole number (never ``0.5`` or ``True``) within bounds, so
  that a huge one (``10**30``) is a ValueError naming it, not an OverflowError
  deep in the bindings.

Each error names the argument and quotes its value, cut to 80 characters.
"""

from __future__ import annotations

import numbers
import reprlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["integer", "real", "reals"]

_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlong = 60
_REPR.maxlevel = 2


def _short(value: Any) -> str:
    text = _REPR.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def real(name: str, value: Any, *, finite: bool = False) -> float:
    """``value`` as a float: a real number, not a string, a boolean or None.

    Raises TypeError for another kind of value, ValueError for an integer
    beyond the float range or (with ``finite``) a non-finite number.
    """
    if not _is_real(value):
        raise TypeError(f"{name} = {_short(value)}: must be a real number")
    try:
        number = float(value)
    except OverflowError:
        raise ValueError(f"{name} = {_short(value)}: is beyond the float range") from None
    if finite and not np.isfinite(number):
        raise ValueError(f"{name} = {number}: must be finite")
    return number


def reals(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` (a number or an array-like of numbers) as a float array of the
    same shape; strings, booleans, None and complex numbers are refused."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} = {_short(value)}: must be real numbers, not a string")
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as error:  # ragged nesting
        raise ValueError(f"{name} = {_short(value)}: not an array of numbers ({error})") from None
    kind = array.dtype.kind
    if kind in "iuf":
        try:
            return array.astype(float)
        except OverflowError:  # pragma: no cover - NumPy integers fit a float
            raise ValueError(f"{name} = {_short(value)}: beyond the float range") from None
    if kind == "O":
        bad = next((v for v in array.reshape(-1) if not _is_real(v)), None)
        if bad is None:
            try:
                return np.array([float(v) for v in array.reshape(-1)]).reshape(array.shape)
            except OverflowError:
                raise ValueError(f"{name} = {_short(value)}: beyond the float range") from None
        raise TypeError(f"{name}: {_short(bad)} is not a real number")
    raise TypeError(f"{name} = {_short(value)}: must be real numbers (got {array.dtype} values)")


def integer(name: str, value: Any, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]`` (``high`` None: no upper bound):
    an integer (Python or NumPy), not a float, a string or a boolean."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} = {_short(value)}: must be an integer")
    number = int(value)
    if number < low or (high is not None and number > high):
        upper = "" if high is None else f" to {high}"
        # str() of a huge int is slow (and refused past 4300 digits): say its size.
        text = str(number) if number.bit_length() <= 128 else f"<{number.bit_length()}-bit integer>"
        raise ValueError(f"{name} = {text}: must be an integer from {low}{upper}")
    return number
