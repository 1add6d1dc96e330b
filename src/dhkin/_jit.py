"""The one numba decorator of dhkin: compiled kernels cached on disk when numba can, in memory
when it cannot.

numba's ``cache=True`` needs a writable folder: ``NUMBA_CACHE_DIR`` if set, else the
``__pycache__`` folder next to the module, else the user-wide cache (``~/.cache/numba``). A
read-only install run by a user without a writable home (a service account, a container) has none
of them, and numba then refuses to even define the function ("no locator available"), so the
import fails. :func:`njit` probes those folders the way numba does and compiles in memory when
none is writable, saying so once on stderr (through the ``dhkin`` logger, at WARNING level), with
the folders it tried and why each was refused.
"""

from __future__ import annotations

import functools
import logging
import os
import tempfile
from collections.abc import Callable
from typing import Any, TypeVar

import numba

__all__ = ["cache_folders", "caching_available", "njit"]

F = TypeVar("F", bound=Callable[..., Any])

_log = logging.getLogger("dhkin")
_warned = False


def cache_folders(source: str) -> list[str]:
    """The folders numba would cache a function of the module file ``source`` in, in the order
    it tries them."""
    from numba.misc.appdirs import AppDirs

    folder = os.path.dirname(os.path.abspath(source))
    candidates = []
    user_folder = getattr(numba.config, "CACHE_DIR", "")  # NUMBA_CACHE_DIR
    if user_folder:
        candidates.append(str(user_folder))
    candidates.append(os.path.join(folder, "__pycache__"))
    candidates.append(AppDirs(appname="numba", appauthor=False).user_cache_dir)
    return candidates


def _refusal(folder: str) -> str | None:
    """Why numba could not cache in ``folder`` (``None``: it can), probed as numba probes."""
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as exc:
        if os.path.exists(folder) and not os.path.isdir(folder):
            return "exists and is not a folder"
        return exc.strerror or type(exc).__name__
    return None


@functools.cache
def _probe(source_folder: str) -> tuple[bool, str]:
    """``(can cache, the reasons if not)`` for modules in ``source_folder``."""
    reasons = []
    for folder in cache_folders(os.path.join(source_folder, "module.py")):
        why = _refusal(folder)
        if why is None:
            return True, ""
        reasons.append(f"{folder}: {why}")
    return False, "; ".join(reasons)


def caching_available(source: str) -> bool:
    """Whether numba can cache the compiled functions of the module file ``source`` on disk."""
    return _probe(os.path.dirname(os.path.abspath(source)))[0]


def _note(reasons: str) -> None:
    global _warned
    if not _warned:
        _warned = True
        _log.warning(
            "dhkin: note: numba cannot cache compiled code (%s); compiling in memory each run "
            "(set NUMBA_CACHE_DIR to a writable folder to cache)",
            reasons,
        )


def njit(signature: Any = None, **options: Any) -> Callable[[F], F]:
    """``numba.njit(signature, **options)`` with ``cache=True`` where a cache folder is writable.

    Args:
        signature: ``None`` compiles lazily, one specialisation per argument types met; a numba
            signature (or a list of them) compiles those at decoration (loaded from the disk cache
            when it holds them) and no other: a call with other argument types (a Fortran-ordered
            or non-contiguous array, another dtype) raises ``TypeError`` instead of compiling a
            second specialisation, so callers convert their arrays first.
        options: numba options (``nogil``, ``parallel``, ...); ``cache`` is decided here.
    """
    jit: Any = numba.njit  # one call for both forms (numba's stubs type them apart)
    args = () if signature is None else (signature,)

    def decorate(fn: F) -> F:
        source = fn.__code__.co_filename
        ok, reasons = _probe(os.path.dirname(os.path.abspath(source)))
        if ok:
            try:
                return jit(*args, cache=True, **options)(fn)
            except RuntimeError as exc:  # numba found no folder after all (e.g. a race)
                if "cannot cache" not in str(exc):
                    raise
                reasons = str(exc)
        _note(reasons)
        return jit(*args, cache=False, **options)(fn)

    return decorate
