"""TOML input files, read strictly: parsing, the units, known keys and typed numbers.

Every file format of dhkin written in TOML (the robot file, the scene file) is read with these,
so that the formats agree: the same unit names with the same spellings (:data:`UNITS`), the same
refusal of an unknown key with the nearest valid one (``did you mean``), the same check of a
number (real, finite, not a boolean), every error naming the file, the key and the value. Each
format states its own default units (:class:`TomlReader.units`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dhkin._validate import FloatArray, as_float_array, real_number
from dhkin.errors import InvalidInputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

# Unit name -> (numerator, denominator) of the factor to SI: value_SI = value * num / den.
# Dividing last keeps decimal millimetres exact in metres (560 mm -> 0.56, not 0.5600000000000001).
UnitFactor = tuple[float, float]
LENGTH_UNITS: dict[str, UnitFactor] = {"m": (1.0, 1.0), "cm": (1.0, 100.0), "mm": (1.0, 1000.0)}
ANGLE_UNITS: dict[str, UnitFactor] = {"rad": (1.0, 1.0), "deg": (math.pi, 180.0)}
VELOCITY_UNITS: dict[str, UnitFactor] = {"rad/s": (1.0, 1.0), "deg/s": (math.pi, 180.0)}
ACCELERATION_UNITS: dict[str, UnitFactor] = {"rad/s^2": (1.0, 1.0), "deg/s^2": (math.pi, 180.0)}
JERK_UNITS: dict[str, UnitFactor] = {"rad/s^3": (1.0, 1.0), "deg/s^3": (math.pi, 180.0)}
EFFORT_UNITS: dict[str, UnitFactor] = {"N*m": (1.0, 1.0), "N.m": (1.0, 1.0), "Nm": (1.0, 1.0)}
UNITS: dict[str, dict[str, UnitFactor]] = {
    "length": LENGTH_UNITS,
    "angle": ANGLE_UNITS,
    "velocity": VELOCITY_UNITS,
    "effort": EFFORT_UNITS,
    "acceleration": ACCELERATION_UNITS,
    "jerk": JERK_UNITS,
}
"""Every unit a file's ``[units]`` table may name, by kind (the key of ``[units]``)."""

ErrorFactory = Callable[[str, Any, str], Exception]
"""``(field, value, expected) -> the error to raise``: how a file format reports a bad field
(``field`` is the dotted key path, ``value`` ``None`` for a missing one)."""


def parse(text: str, path: Path, expected: str) -> dict[str, Any]:
    """The TOML document ``text`` read from ``path``.

    Raises:
        InvalidInputError: not TOML, or arrays or inline tables nested too deeply for the
            reader (it recurses: 10 000 ``[`` would otherwise end in a ``RecursionError``); the
            message names the file and ``expected``.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError("path", str(path), expected, str(exc)) from exc
    except RecursionError:
        raise InvalidInputError(
            "path", str(path), expected, "arrays or inline tables nested too deeply to read"
        ) from None


def si(value: Any, unit: UnitFactor) -> Any:
    """``value`` (a float or an array) in the file's ``unit``, converted to SI."""
    return value * unit[0] / unit[1]


def _field(path: str, key: str) -> str:
    return f"{path}.{key}" if path else str(key)


@dataclass(frozen=True)
class TomlReader:
    """The checks of one parsed TOML document, each failure raised as ``error`` makes it.

    Attributes:
        source: the file read (or a label such as ``"<table>"``), named by ``error``.
        error: how the format reports a bad field (see :data:`ErrorFactory`).
    """

    source: str
    error: ErrorFactory

    def known_keys(self, table: Mapping[str, Any], path: str, valid: Sequence[str],
                   what: str) -> None:  # fmt: skip
        """Refuse a key of ``table`` (at ``path``) that is not in ``valid``, naming the nearest
        valid one: ``{what}: one of a, b, c (did you mean 'b'?)``."""
        for key in table:
            if key in valid:
                continue
            import difflib

            near = difflib.get_close_matches(str(key), valid, n=1, cutoff=0.6)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise self.error(
                _field(path, key), table[key], f"{what}: one of {', '.join(valid)}{hint}"
            )

    def units(self, doc: Mapping[str, Any], defaults: Mapping[str, str]) -> dict[str, UnitFactor]:
        """The factors of the ``[units]`` table of ``doc``, one per kind of ``defaults``.

        Args:
            doc: the document.
            defaults: kind (``length``, ``angle``, … a key of :data:`UNITS`) -> the unit the
                format assumes when ``[units]`` does not name one; the kinds are the keys the
                table may hold.
        """
        units = doc.get("units", {})
        if not isinstance(units, Mapping):
            raise self.error("units", units, "a table such as {length = 'mm', angle = 'deg'}")
        self.known_keys(units, "units", tuple(defaults), "a known unit")
        factors = {}
        for kind, default in defaults.items():
            table = UNITS[kind]
            name = units.get(kind, default)
            if not isinstance(name, str) or name not in table:
                raise self.error(f"units.{kind}", name, f"one of {', '.join(table)}")
            factors[kind] = table[name]
        return factors

    def number(self, table: Mapping[str, Any], path: str, key: str, default: Any = None) -> float:
        """``table[key]`` (or ``default`` when it is missing) as a finite float; a key that is
        missing without a default is refused (``a number``)."""
        value = table.get(key, default)
        if value is None:
            raise self.error(_field(path, key), None, "a number")
        try:
            return real_number(value, _field(path, key), "a finite number")
        except InvalidInputError:
            raise self.error(_field(path, key), value, "a finite number") from None

    def optional_number(self, table: Mapping[str, Any], path: str, key: str) -> float | None:
        """``table[key]`` as a finite float, or ``None`` when the key is missing."""
        return None if table.get(key) is None else self.number(table, path, key)

    def numbers(self, table: Mapping[str, Any], path: str, key: str, count: int,
                default: Iterable[float] | None = None) -> FloatArray:  # fmt: skip
        """``table[key]`` (or ``default`` when it is missing) as a list of ``count`` finite
        floats; a key that is missing without a default is refused."""
        value = table.get(key, None if default is None else list(default))
        expected = f"a list of {count} finite numbers"
        if value is None:
            raise self.error(_field(path, key), None, expected)
        try:
            if not isinstance(value, list) or len(value) != count:
                raise InvalidInputError(key, value, expected)
            for item in value:
                real_number(item, key, expected)
        except InvalidInputError:
            raise self.error(_field(path, key), value, expected) from None
        return np.array(as_float_array(value, key, expected), dtype=np.float64)
