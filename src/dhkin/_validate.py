"""Argument checks shared by the public functions.

Each check turns user input into a float array of the expected shape or raises
:class:`~dhkin.errors.InvalidInputError` naming the argument, the value and what was expected, so
that bad input never reaches numpy or Pinocchio internals. Only real numbers pass: complex values
(numpy would drop the imaginary part), booleans, objects, strings and ragged or too deeply nested
sequences are refused.
"""

from __future__ import annotations

import errno
import math
import numbers
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dhkin.errors import InvalidInputError
from dhkin.tolerances import ROTATION_ATOL

FloatArray = NDArray[np.float64]
_FLOAT64 = np.dtype(np.float64)

_REAL_KINDS = frozenset("iuf")  # signed and unsigned integers, floats
_INT_MIN, _INT_MAX = -(2**63), 2**64 - 1  # the integers numpy holds as numbers (int64, uint64)
_KIND_DETAIL = {
    "c": "complex numbers are not accepted: the imaginary part would be lost",
    "b": "booleans are not numbers here",
    "U": "not numeric: holds strings",
    "S": "not numeric: holds bytes",
    "O": "not numeric: objects, ragged sequences or integers too large for a float",
}


def _contains_bool(value: Any, depth: int = 0) -> bool:
    """Whether a nested list/tuple holds a ``bool`` that numpy would turn into 0 or 1."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)) and depth < 64:
        return any(_contains_bool(v, depth + 1) for v in value)
    return False


def as_float_array(value: Any, argument: str, expected: str) -> FloatArray:
    """``value`` as an aligned, native float64 array, or an error if it is not made of real
    numbers (NaN and inf pass: :func:`require_finite` refuses them).

    The one check of real arrays: booleans (numpy would make them 0 and 1), complex numbers (it
    would drop the imaginary part), strings, objects and ragged sequences are refused, the
    message naming ``argument``, the value and ``expected``.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.flags.aligned:
        return value  # the common case, kept fast
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(argument, value, expected, "a string is not a number")
    if isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(argument, value, expected, _KIND_DETAIL["b"])
    try:
        array = np.asarray(value)
    except (TypeError, ValueError, OverflowError, RecursionError) as exc:
        raise InvalidInputError(argument, value, expected, "not numeric") from exc
    kind = array.dtype.kind
    if kind not in _REAL_KINDS:
        raise InvalidInputError(argument, value, expected, _KIND_DETAIL.get(kind, "not numeric"))
    if isinstance(value, (list, tuple)) and _contains_bool(value):
        raise InvalidInputError(argument, value, expected, _KIND_DETAIL["b"])
    # aligned and native: a view of a byte buffer may be neither, and the C kernels need both
    return np.require(array, np.float64, "A")


def require_finite(array: FloatArray, value: Any, argument: str, expected: str) -> None:
    """Raise if ``array`` holds NaN or inf."""
    if not np.isfinite(array).all():
        raise InvalidInputError(argument, value, expected, "contains NaN or inf")


def real_number(
    value: Any,
    argument: str,
    expected: str,
    minimum: float | None = None,
    strict: bool = False,
    maximum: float | None = None,
    finite: bool = True,
) -> float:
    """``value`` as one real float: the one check of a real number.

    Booleans, complex numbers, strings and arrays of more than one value are refused (with the
    reason); unless ``finite`` is False so are NaN and inf; a value below ``minimum`` (or equal
    to it when ``strict``) or above ``maximum`` is refused too. Every message names
    ``argument``, the value and ``expected``.
    """
    if isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(argument, value, expected, _KIND_DETAIL["b"])
    if isinstance(value, (float, np.floating, np.integer)) or (
        isinstance(value, int) and _INT_MIN <= value <= _INT_MAX
    ):  # the common cases, without an array
        x = float(value)
    else:  # numpy's rules: an integer beyond 64 bits is an object, not a number
        array = as_float_array(value, argument, expected)
        if array.shape != ():
            raise InvalidInputError(argument, value, expected, f"shape is {array.shape}")
        x = float(array)
    below = minimum is not None and (x <= minimum if strict else x < minimum)
    above = maximum is not None and x > maximum
    if (finite and not math.isfinite(x)) or below or above:
        raise InvalidInputError(argument, value, expected)
    return x


def whole_number(
    value: Any,
    argument: str,
    expected: str,
    minimum: int | None = None,
    maximum: int | None = None,
) -> int:
    """``value`` as an ``int``: the one check of a count, an index or a number chosen from a
    range. A Python or NumPy integer (any :class:`numbers.Integral`) passes; a bool, a float
    (even ``1.0``), a string or an array is refused, as is a value below ``minimum`` or above
    ``maximum``. Every message names ``argument``, the value and ``expected``."""
    if isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(argument, value, expected, _KIND_DETAIL["b"])
    if not isinstance(value, numbers.Integral):
        detail = f"a {type(value).__name__}, not a whole number"
        raise InvalidInputError(argument, value, expected, detail)
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise InvalidInputError(argument, value, expected)
    return number


def joint_vector(q: Any, n: int, argument: str = "q", batch: bool = True) -> FloatArray:
    """``q`` as ``(n,)`` or, if ``batch``, ``(N, n)`` finite floats [rad or m]."""
    if type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == (n,):
        # the common call (one float64 joint vector), checked in a fraction of a microsecond:
        # a finite exact sum means every entry is finite (NaN and inf propagate through it)
        try:
            if math.isfinite(math.fsum(q.tolist())):
                return q
        except (OverflowError, ValueError):  # a sum that overflows, or inf − inf: full check
            pass

    def fail(detail: str) -> InvalidInputError:  # the message is built only when needed
        shape_text = f"({n},)" + (f" or (N, {n})" if batch else "")
        return InvalidInputError(
            argument, q, f"a finite joint vector of shape {shape_text}", detail
        )

    try:
        array = as_float_array(q, argument, "")
    except InvalidInputError as exc:
        raise fail(exc.detail) from exc.__cause__
    shape = array.shape
    if not (shape == (n,) or (batch and len(shape) == 2 and shape[1] == n)):
        raise fail(f"shape is {shape}")
    if not np.isfinite(array).all():
        raise fail("contains NaN or inf")
    return array


def real_scalar(value: Any, argument: str, expected: str) -> float:
    """``value`` as one real float (NaN and inf pass: callers decide on the range)."""
    return real_number(value, argument, expected, finite=False)


def positive_scalar(value: Any, argument: str, unit: str) -> float:
    """``value`` as a finite float > 0."""
    return real_number(value, argument, f"a finite number > 0 [{unit}]", minimum=0.0, strict=True)


def tolerance(value: Any, argument: str = "tol", unit: str = "rad") -> float:
    """``value`` as a finite float ≥ 0 (a tolerance; NaN or a negative one would hide answers)."""
    return real_number(value, argument, f"a finite number >= 0 [{unit}]", minimum=0.0)


def transform(
    T: Any, argument: str = "T", batch: bool = False, atol: float = ROTATION_ATOL
) -> FloatArray:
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
    with np.errstate(over="ignore", invalid="ignore"):  # huge entries: inf, refused below
        ortho = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
        det = np.linalg.det(R)
    bottom = np.abs(stack[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    # written so that a NaN (inf − inf of huge entries) fails the test
    good = (ortho <= atol) & (np.abs(det - 1.0) <= atol) & (bottom <= atol)
    bad = np.flatnonzero(~good)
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


def file_path(path: Any, argument: str) -> Path:
    """``path`` (a ``str`` or ``os.PathLike``) as a :class:`~pathlib.Path`."""
    try:
        text = os.fspath(path)
    except TypeError:
        raise InvalidInputError(argument, path, "a file path (str or os.PathLike)") from None
    if not isinstance(text, str) or not text or "\0" in text:
        raise InvalidInputError(argument, path, "a non-empty file path (str or os.PathLike)")
    return Path(text)


# open(2) flags: never wait for a FIFO's writer (no effect on regular files); binary on Windows
_NO_WAIT = getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)


def _file_kind(mode: int) -> str:
    """Why a file that is not a regular file cannot be read, in words (from its ``st_mode``)."""
    if stat.S_ISDIR(mode):
        return os.strerror(errno.EISDIR)  # what reading a folder says: "Is a directory"
    kinds = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
             (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))  # fmt: skip
    kind = next((text for test, text in kinds if test(mode)), "a special file")
    return f"not a regular file: {kind}"


def not_regular_file(path: Path) -> str | None:
    """Why ``path`` is an existing file that is not a regular one (a folder, a FIFO, a device,
    a socket), in words; ``None`` for a regular file or a path that does not exist."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    return None if stat.S_ISREG(mode) else _file_kind(mode)


class UnreadableFile(Exception):
    """Why :func:`read_text` gave no text; each caller words it as its own error.

    Attributes:
        kind: ``"open"`` (the system refused to open the path), ``"special"`` (not a regular
            file: a folder, a FIFO, a device, a socket), ``"size"`` (larger than the limit),
            ``"read"`` (the system refused the read), ``"encoding"`` (not UTF-8).
        reason: what went wrong, in words (the system's reason, or what the file is).
        error: the :class:`OSError` of ``"open"`` and ``"read"`` (else ``None``).
        size: the file's size [bytes] for ``"size"``, when the system gave it before reading.
    """

    def __init__(self, kind: str, reason: str, error: OSError | None = None,
                 size: int | None = None) -> None:  # fmt: skip
        super().__init__(reason)
        self.kind = kind
        self.reason = reason
        self.error = error
        self.size = size


def read_text(path: Path, limit: int) -> str:
    """The UTF-8 text of the regular file ``path`` (a BOM is dropped), at most ``limit`` bytes:
    the one reader of input files.

    The file is opened without blocking and refused unless the node opened is a regular file, so
    that a FIFO with no writer, a device or a socket can never hang or flood the reader, and a
    path swapped between a check and the open changes nothing. A file whose size is over
    ``limit`` is refused before reading (a sparse file may be huge), and no more than
    ``limit + 1`` bytes are ever read.

    Raises:
        UnreadableFile: why not (see its ``kind``).
    """
    try:
        fd = os.open(path, os.O_RDONLY | _NO_WAIT)
    except OSError as exc:
        raise UnreadableFile("open", exc.strerror or type(exc).__name__, exc) from exc
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):  # the node opened is the one looked at: no race
            raise UnreadableFile("special", _file_kind(info.st_mode))
        if info.st_size > limit:
            raise UnreadableFile("size", "the file is larger", size=info.st_size)
        with os.fdopen(fd, "rb", closefd=False) as handle:
            data = handle.read(limit + 1)
    except OSError as exc:
        raise UnreadableFile("read", exc.strerror or type(exc).__name__, exc) from exc
    finally:
        os.close(fd)
    if len(data) > limit:
        raise UnreadableFile("size", "the file is larger")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise UnreadableFile("encoding", f"byte {exc.start} is not UTF-8") from None


def read_text_file(path: Path, limit: int, what: str, argument: str = "path") -> str:
    """:func:`read_text` of ``path``, its refusal an :class:`InvalidInputError`.

    Raises:
        InvalidInputError: unreadable (missing, a folder, a FIFO, a device, a name too long, …),
            too large, or not UTF-8; the message names ``argument``, the file and the reason (an
            :class:`OSError` is kept as the cause).
    """
    try:
        return read_text(path, limit)
    except UnreadableFile as exc:
        if exc.kind == "size":
            expected = f"a {what} of at most {limit} bytes"
        elif exc.kind == "encoding":
            expected = f"a UTF-8 {what}"
        else:
            expected = f"a readable {what}"
        raise InvalidInputError(argument, str(path), expected, exc.reason) from exc.error
