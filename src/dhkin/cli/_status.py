"""Exit statuses of the ``dhkin`` command, and the one line a failed command prints."""

from __future__ import annotations

import os
import sys

from dhkin.errors import DhkinError, UnreachableError

EXIT_OK = 0
EXIT_NO_SOLUTION = 1
EXIT_BAD_INPUT = 2
EXIT_IO = 3
EXIT_INTERNAL = 4
EXIT_CHECK_FAILED = 5
EXIT_INTERRUPTED = 130
EXIT_ERROR = EXIT_BAD_INPUT  # the status of argument errors (kept for callers of this name)

EXIT_CODES = {
    EXIT_OK: "success",
    EXIT_NO_SOLUTION: "no solution: ik found no joint vector for the pose (out of reach, only "
    "outside the joint limits, or numeric IK did not converge)",
    EXIT_BAD_INPUT: "bad input: an argument; an input file that is missing, a folder, a link "
    "to nothing or malformed; or work that would not fit in the available memory or finish in "
    "about a minute (refused before it starts)",
    EXIT_IO: "I/O error: the system refused to read or write a file (no permission, an I/O "
    "error, a full disk, a read-only or special file system)",
    EXIT_INTERNAL: "internal error: a bug in dhkin; DHKIN_DEBUG=1 shows the traceback",
    EXIT_CHECK_FAILED: "check-ls: the program does not hold as written (a position unreachable "
    "or in no solution of its configuration, a motion faster than the joint limits allow, the "
    "joint limits exceeded, or a collision)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGINT); no partial file is left behind",
}


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _os_error(exc: OSError) -> str:
    what = exc.strerror or type(exc).__name__
    names = [n for n in (exc.filename, exc.filename2) if n is not None]
    if names:
        return _one_line(f"{what}: {' -> '.join(map(str, names))}")
    return _one_line(what if exc.strerror else f"{what}: {exc}")


def _failure(exc: Exception) -> int:
    """Print the one line of a failed command; its exit status."""
    if isinstance(exc, BrokenPipeError):  # `dhkin fk ... | head`: the reader left
        sys.stderr.close()
        return EXIT_OK
    if isinstance(exc, UnreachableError):
        print(f"dhkin: no solution: {_one_line(exc)}", file=sys.stderr)
        return EXIT_NO_SOLUTION
    if isinstance(exc, DhkinError) and not isinstance(exc, OSError):  # FileWriteError: I/O
        print(f"dhkin: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if isinstance(exc, OSError):
        print(f"dhkin: I/O error: {_os_error(exc)}", file=sys.stderr)
        return EXIT_IO
    if isinstance(exc, MemoryError):
        print("dhkin: error: not enough memory for this request; ask for less (fewer samples, "
              "a lower rate, a coarser grid)", file=sys.stderr)  # fmt: skip
        return EXIT_BAD_INPUT
    if os.environ.get("DHKIN_DEBUG"):
        raise exc
    print(f"dhkin: internal error: {type(exc).__name__}: {_one_line(exc)[:300]} (a bug in "
          "dhkin; run again with DHKIN_DEBUG=1 for the traceback and report it)",
          file=sys.stderr)  # fmt: skip
    return EXIT_INTERNAL
