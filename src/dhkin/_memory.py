"""Refuse work that cannot fit in memory before starting it.

:func:`require` compares an estimate of a computation's peak memory with what the machine has
available now (``MemAvailable`` of ``/proc/meminfo``, capped by a cgroup v2 limit if one applies)
and raises :class:`~dhkin.errors.InsufficientMemoryError` with both numbers when it does not fit.
Where the figure cannot be read (not Linux) only the address space bound applies.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from dhkin.errors import InsufficientMemoryError

__all__ = ["available_bytes", "limit_bytes", "require"]

FLOAT = 8  # bytes per float64
SHARE = 0.8  # the share of the available memory one request may plan to use
SMALL = 64 * 2**20  # [bytes] requests up to this size are not checked


def _read_int(path: str, prefix: str = "", scale: int = 1) -> int | None:
    try:
        text = Path(path).read_text(encoding="ascii", errors="replace")[:65536]
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith(prefix):
            fields = line[len(prefix) :].split()
            if fields and fields[0].isdigit():
                return int(fields[0]) * scale
    return None


def available_bytes() -> int:
    """Memory [bytes] a new allocation can use now: ``MemAvailable``, capped by the cgroup's
    ``memory.max − memory.current``; ``sys.maxsize`` where neither can be read."""
    figures = []
    meminfo = _read_int("/proc/meminfo", "MemAvailable:", 1024)
    if meminfo is not None:
        figures.append(meminfo)
    limit = _read_int("/sys/fs/cgroup/memory.max")
    current = _read_int("/sys/fs/cgroup/memory.current")
    if limit is not None and current is not None:
        figures.append(max(0, limit - current))
    return min(figures) if figures else sys.maxsize


def limit_bytes() -> int:
    """The most memory [bytes] one request may plan to use: :data:`SHARE` of
    :func:`available_bytes` (estimates are of the main arrays; the rest needs room too)."""
    return int(SHARE * available_bytes())


def require(nbytes: float, argument: str, value: Any, what: str) -> None:
    """Raise :class:`~dhkin.errors.InsufficientMemoryError` if ``nbytes`` [bytes] exceed
    :func:`limit_bytes`.

    Args:
        nbytes: the estimated peak of the computation [bytes] (a float: it may overflow int64).
        argument, value: the argument that sets the size, and its value (for the message).
        what: the computation in words, e.g. ``"1000000000 flange positions"``.
    """
    if nbytes <= SMALL:  # not worth reading /proc (tens of µs) for what always fits
        return
    limit = limit_bytes()
    if not nbytes <= limit:  # also refuses NaN
        raise InsufficientMemoryError(argument, value, what, float(nbytes), limit)
