"""The ``dhkin`` command run: parse, check, dispatch; one line and a status for any failure."""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from contextlib import suppress
from typing import NoReturn

from dhkin.cli._files import _check_paths
from dhkin.cli._interrupts import _Interrupts
from dhkin.cli._parser import build_parser, command_of
from dhkin.cli._status import EXIT_BAD_INPUT, EXIT_INTERRUPTED, _failure


def _run(argv: Sequence[str] | None) -> int:
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        args = build_parser(command_of(argv)).parse_args(argv)
    except SystemExit as exc:  # --help, --version and argument errors
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    _check_paths(args)
    return int(args.func(args))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dhkin`` command; returns the exit status
    (:data:`dhkin.cli.EXIT_CODES`)."""
    interrupts = _Interrupts()
    try:
        with interrupts.installed():
            status = _run(argv)
            if interrupts.received:  # something swallowed the KeyboardInterrupt
                raise KeyboardInterrupt
            return status
    except Exception as exc:
        if not interrupts.received:
            return _failure(exc)
    except KeyboardInterrupt:
        pass
    # interrupted, whatever it surfaced as (numpy turns it into an ImportError on import)
    interrupts.disarm()
    from dhkin import _atomic

    _atomic.INTERRUPTED.clear()
    print("dhkin: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def console() -> NoReturn:
    """The ``dhkin`` command: :func:`main`, then exit with its status.

    An interrupted command leaves at once after flushing its output (``os._exit``): by then its
    files are cleaned up, and the interpreter's shutdown would only wait for (or, with a thread
    still writing to stderr, abort on) work that is being abandoned anyway.
    """
    status = main()
    if status == EXIT_INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            with suppress(Exception):
                stream.flush()
        os._exit(EXIT_INTERRUPTED)
    threading = sys.modules.get("threading")
    if threading is None or all(t.daemon or t is threading.main_thread()
                                for t in threading.enumerate()):  # fmt: skip
        os._exit(_finished(status))
    sys.exit(status)  # a thread still running: the interpreter's exit waits for it


def _finished(status: int) -> int:
    """What a normal exit does that matters, and the status: the exit handlers (viewers' servers
    are stopped there, temporary files removed), then the output flushed, a failure to write it
    reported as any other I/O error (a reader that left is not one).

    Skipped is only the interpreter's teardown of every module, 13 ms after numpy alone (measured
    here), a tenth of ``dhkin fk``: every file dhkin writes is closed by then.
    """
    import atexit

    atexit._run_exitfuncs()  # the interpreter's own run of them (each runs once: then cleared)
    try:
        sys.stdout.flush()
    except OSError as exc:
        status = _failure(exc) if status == 0 else status
    except ValueError:  # closed by the command
        pass
    with suppress(Exception):
        sys.stderr.flush()
    return status
