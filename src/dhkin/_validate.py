"""Argument checks shared by the public functions.

Each check turns user input into a float array of the expected shape or raises
:class:`~dhkin.errors.InvalidInputError` naming the argument, the value and what was expected, so
that bad input never reaches numpy or Pinocchio internals.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from dhkin.errors import InvalidInputError

FloatArray = NDArray[np.float64]


def as_float_array(value: Any, argument: str, expected: str) -> FloatArray:
    """``value`` as a float64 array, or an error if it is not numeric."""
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(argument, value, expected, "a string is not a number")
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(argument, value, expected, "not numeric") from exc
    return array


def require_finite(array: FloatArray, value: Any, argument: str, expected: str) -> None:
    """Raise if ``array`` holds NaN or inf."""
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(argument, value, expected, "contains NaN or inf")


def joint_vector(q: Any, n: int, argument: str = "q", batch: bool = True) -> FloatArray:
    """``q`` as ``(n,)`` or, if ``batch``, ``(N, n)`` finite floats [rad or m]."""
    shape_text = f"({n},)" + (f" or (N, {n})" if batch else "")
    expected = f"a finite joint vector of shape {shape_text}"
    array = as_float_array(q, argument, expected)
    ok = array.shape == (n,) or (batch and array.ndim == 2 and array.shape[1] == n)
    if not ok:
        raise InvalidInputError(argument, q, expected, f"shape is {array.shape}")
    require_finite(array, q, argument, expected)
    return array


def positive_scalar(value: Any, argument: str, unit: str) -> float:
    """``value`` as a finite float > 0."""
    expected = f"a finite number > 0 [{unit}]"
    array = as_float_array(value, argument, expected)
    if array.shape != ():
        raise InvalidInputError(argument, value, expected, f"shape is {array.shape}")
    if not np.isfinite(array) or array <= 0:
        raise InvalidInputError(argument, value, expected)
    return float(array)


def transform(T: Any, argument: str = "T", batch: bool = False, atol: float = 1e-6) -> FloatArray:
    """``T`` as a homogeneous transform ``(4, 4)`` (or ``(N, 4, 4)`` if ``batch``).

    The rotation part must be orthonormal with determinant +1 within ``atol`` and the last row
    must be ``(0, 0, 0, 1)``.
    """
    shape_text = "(N, 4, 4)" if batch else "(4, 4)"
    expected = f"a finite homogeneous transform of shape {shape_text}"
    array = as_float_array(T, argument, expected)
    ok = array.shape[-2:] == (4, 4) and array.ndim == (3 if batch else 2)
    if not ok:
        raise InvalidInputError(argument, T, expected, f"shape is {array.shape}")
    require_finite(array, T, argument, expected)
    stack = array.reshape(-1, 4, 4)
    R = stack[:, :3, :3]
    ortho = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    bottom = np.abs(stack[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    bad = np.flatnonzero((ortho > atol) | (np.abs(det - 1.0) > atol) | (bottom > atol))
    if bad.size:
        k = int(bad[0])
        where = f"transform {k}: " if batch else ""
        raise InvalidInputError(
            argument,
            T,
            expected,
            f"{where}rotation is not orthonormal with det +1 within {atol:g} "
            f"(|RᵀR − I| = {ortho[k]:.3g}, det = {det[k]:.6g}) or last row is not (0, 0, 0, 1)",
        )
    return array
