"""Argument checks shared by the modules of sdfray: numbers, integers, flags,
vectors and ``(N, 3)`` arrays. Every refusal names the parameter."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from ._errors import InvalidParameterError, ParameterTypeError

#: Three numbers (x, y, z), or one number where a size or factor is meant.
Vector = Union[float, Sequence[float], npt.NDArray[Any]]
#: An ``(N, 3)`` array of points (float32 or float64), or nested sequences.
Points = Union[npt.NDArray[np.float32], npt.NDArray[np.float64], Sequence[Sequence[float]]]
Vec3 = tuple[float, float, float]

#: The largest value of an integer parameter (the Rust side's ``u32``).
_U32_MAX = 2**32 - 1


def type_error(name: str, expected: str, value: object) -> ParameterTypeError:
    """A :class:`ParameterTypeError` for ``name`` with its ``param`` set."""
    err = ParameterTypeError(f"{name} must be {expected}, not {value!r}")
    err.param = name
    return err


def _is_bool(value: object) -> bool:
    return isinstance(value, (bool, np.bool_))


def is_number(value: object) -> bool:
    """Whether ``value`` is a real number: an int, a float, a numpy number
    or a 0-d numeric array, but neither a bool nor a string."""
    if _is_bool(value) or isinstance(value, (str, bytes)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, (int, float, np.integer, np.floating)) or (
        hasattr(type(value), "__float__") and not isinstance(value, complex)
    )


def number(value: object, name: str) -> float:
    """``value`` as a float; strings, bools and other types are refused."""
    if not is_number(value):
        raise type_error(name, "a number", value)
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise type_error(name, "a number", value) from None


def integer(value: object, name: str, minimum: int = 0) -> int:
    """``value`` as an int of ``minimum`` or more (at most 2³² − 1); floats
    (even whole ones), strings and bools are refused."""
    if _is_bool(value) or not isinstance(value, (int, np.integer)):
        raise type_error(name, "an integer", value)
    v = int(value)
    if not minimum <= v <= _U32_MAX:
        err = InvalidParameterError(f"{name} must be an integer from {minimum} to {_U32_MAX}, not {v}")
        err.param = name
        raise err
    return v


def flag(value: object, name: str) -> bool:
    """``value`` as a bool: only ``True`` and ``False`` (numpy's too)."""
    if not _is_bool(value):
        raise type_error(name, "True or False", value)
    return bool(value)


def vec3(value: object, name: str, *, scalar: bool = True) -> Vec3:
    """Three floats from a scalar (when ``scalar``), a sequence or an array."""
    what = f"{'a number or ' if scalar else ''}three numbers (x, y, z)"
    if is_number(value):
        if not scalar:
            raise InvalidParameterError(f"{name} must be three numbers (x, y, z), not {value!r}")
        v = number(value, name)
        return (v, v, v)
    if isinstance(value, (str, bytes)) or _is_bool(value):
        raise type_error(name, what, value)
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidParameterError(f"{name} must be {what}, not {value!r}") from None
    if len(items) != 3:
        raise InvalidParameterError(f"{name} must have three components (x, y, z), not {len(items)}")
    if not all(is_number(c) for c in items):
        raise type_error(name, what, value)
    return (float(items[0]), float(items[1]), float(items[2]))


def numeric_array(value: object, name: str) -> npt.NDArray[Any]:
    """``value`` as a numpy array of numbers (ints or floats; strings,
    bools, objects are refused), without copying an array."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be an array of numbers, not {value!r}") from None
    if arr.dtype.kind not in "iuf":
        raise InvalidParameterError(
            f"{name} must hold numbers, not {arr.dtype} values"
            + (f" such as {arr.flat[0]!r}" if arr.size else "")
        )
    return arr


def array3(value: object, name: str) -> npt.NDArray[np.float32] | npt.NDArray[np.float64]:
    """An ``(N, 3)`` float32/float64 array, checked. A C- or Fortran-ordered
    float32/float64 array in the machine's byte order is shared with the
    caller (no copy; the native side copies one that numpy keeps at a
    misaligned address). Any other array of numbers is converted: strided
    views are made contiguous, the other byte order swapped, integers and
    float16 widened (to float32 where that is exact, else float64).
    Booleans, complex numbers, strings and objects are refused."""
    if isinstance(value, (str, bytes)):
        raise InvalidParameterError(f"{name} must be an array of shape (N, 3), not {value!r}")
    if isinstance(value, np.ndarray):
        arr = value
        if arr.dtype.kind not in "iuf":
            raise InvalidParameterError(
                f"{name} must hold numbers (integers or floats), not {arr.dtype} values"
            )
    else:
        try:
            arr = numeric_array(value, name).astype(np.float64, copy=False)
        except InvalidParameterError:
            raise InvalidParameterError(f"{name} must be an array of shape (N, 3), not {value!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidParameterError(
            f"{name} must have shape (N, 3), not {arr.shape}"
            + (" (for one point write [[x, y, z]])" if arr.shape == (3,) else "")
        )
    if arr.dtype not in (np.float32, np.float64) or not arr.dtype.isnative:
        exact32 = arr.dtype.itemsize <= 2 or arr.dtype == np.float32
        arr = arr.astype(np.float32 if exact32 else np.float64)
    if not (arr.flags.c_contiguous or arr.flags.f_contiguous):
        arr = np.ascontiguousarray(arr)
    return arr
