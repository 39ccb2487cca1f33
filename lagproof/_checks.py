"""Argument checks shared by the simulation modules (controllers, leaders, simulate, metrics).

Every check names the offending parameter, so that a string, ``None`` or a
``NaN`` given for a gain or a horizon fails with a ``TypeError``/``ValueError``
that says which argument is wrong instead of a raw numpy error deep inside a
run.  ``TypeError``: the value is not a real number (or array of them) at all;
``ValueError``: it is one, but outside the allowed range.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

__all__ = ["positive_int", "real_array", "real_scalar"]


def real_scalar(
    name: str,
    value: Any,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    finite: bool = True,
) -> float:
    """``value`` as a Python float, or an error naming ``name``.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : object
        A real number (Python or numpy scalar, or a 0-d real array); ``bool`` is refused.
    positive, nonnegative : bool
        Require ``value > 0`` / ``value >= 0``.
    finite : bool
        Require a finite value (``inf`` allowed when ``False``; ``NaN`` never is).

    Returns
    -------
    float

    Raises
    ------
    TypeError
        Not a real number (e.g. a string or ``None``).
    ValueError
        ``NaN``, infinite when ``finite``, or outside the required sign.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    v = float(value)
    if np.isnan(v) or (finite and not np.isfinite(v)):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    if positive and not v > 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    if nonnegative and not v >= 0:
        raise ValueError(f"{name} must be nonnegative, got {value!r}")
    return v


def positive_int(name: str, value: Any) -> int:
    """``value`` as a positive Python int (``bool`` refused), or an error naming ``name``.

    Parameters
    ----------
    name : str
    value : object

    Returns
    -------
    int

    Raises
    ------
    TypeError
        Not an integer.
    ValueError
        Not positive.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a positive integer, got {type(value).__name__} {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a new float array, or a ``TypeError`` naming ``name``.

    Parameters
    ----------
    name : str
    value : array_like
        Real numbers (nested sequences or an array); ``None``, strings and booleans
        are refused.

    Returns
    -------
    ndarray of float64
        A copy (the caller may freeze it).

    Raises
    ------
    TypeError
        ``None``, a string, booleans, or anything numpy cannot read as real numbers.
    """
    if value is None or isinstance(value, str | bytes | bool | np.bool_):
        raise TypeError(
            f"{name} must be a real number or array, got {type(value).__name__} {value!r}"
        )
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # e.g. ragged nested sequences
        raise TypeError(f"{name} must be a real number or array, got {value!r}") from None
    kind = raw.dtype.kind
    if kind == "O":
        bad = [
            v for v in raw.flat if isinstance(v, bool | np.bool_) or not isinstance(v, numbers.Real)
        ]
        if bad:
            raise TypeError(f"{name} must contain real numbers only, got {bad[0]!r}")
    elif kind not in "iuf":
        raise TypeError(f"{name} must be a real number or array, got dtype {raw.dtype} {value!r}")
    arr = np.array(raw, dtype=float)
    return arr
