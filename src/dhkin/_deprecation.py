"""Old names that keep working for one release, with a :class:`DeprecationWarning`.

The vocabulary of the API is listed in the package docstring (:mod:`dhkin`); a keyword or a
function renamed to fit it goes through these two helpers, so every old name warns the same way.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

from dhkin.errors import InvalidInputError

__all__ = ["MISSING", "deprecated_alias", "renamed_keyword", "warn_deprecated"]


class _Missing:
    """The marker of a keyword the caller did not pass."""

    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()

F = TypeVar("F", bound=Callable[..., Any])


def warn_deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that ``old`` is deprecated in favour of ``new`` (removed in the next release)."""
    warnings.warn(
        f"{old} is deprecated and will be removed in the next release; use {new}",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def renamed_keyword(function: str, new: str, value: Any, default: Any = None, **old: Any) -> Any:
    """The value of keyword ``new`` of ``function``, accepting its old names in ``old``.

    Each entry of ``old`` is the value the caller gave under that old name, or :data:`MISSING`.
    An old name that was given warns (:class:`DeprecationWarning`) and supplies the value;
    giving both the new name (``value`` is not ``default``) and an old one, or two old ones,
    raises :class:`~dhkin.errors.InvalidInputError` naming both.
    """
    given = [name for name, v in old.items() if v is not MISSING]
    if not given:
        return value
    if len(given) > 1 or value is not default:
        names = ([new] if value is not default else []) + given
        raise InvalidInputError(
            given[-1],
            old[given[-1]],
            f"one of the keywords {', '.join(names)} of {function}, not both",
        )
    warn_deprecated(f"{function}({given[0]}=...)", f"{function}({new}=...)", stacklevel=4)
    return old[given[0]]


def deprecated_alias(new: F, old_name: str, new_name: str) -> F:
    """``new`` under its old name ``old_name``: same behaviour, plus a
    :class:`DeprecationWarning`."""

    @functools.wraps(new)
    def alias(*args: Any, **kwargs: Any) -> Any:
        warn_deprecated(old_name, new_name)
        return new(*args, **kwargs)

    alias.__doc__ = f"Deprecated name of :func:`{new_name}` (removed in the next release)."
    return alias  # type: ignore[return-value]
