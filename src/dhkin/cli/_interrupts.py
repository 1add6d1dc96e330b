"""Ctrl-C while a command runs: every SIGINT ends it with status 130, however the code it lands
in treats the ``KeyboardInterrupt``."""

from __future__ import annotations

import _signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class _Interrupts:
    """Make every SIGINT end the command, however the code it lands in treats it.

    The ``KeyboardInterrupt`` of a SIGINT is raised wherever Python is, and two places drop it:
    a ctypes callback (a library calling back into Python while it works: ctypes reports
    "Exception ignored" and carries on) and imports wrapped in
    ``except BaseException`` (as trimesh does around its optional imports). The command
    then ran on to the end. So a SIGINT also arms a one-shot trace function that raises the
    interrupt again at the next Python call made while no ``KeyboardInterrupt`` is being handled
    (cleanup code that runs while it propagates, ``finally`` or ``except BaseException: …;
    raise``, is left alone); once received, no file is written any more
    (:data:`dhkin._atomic.INTERRUPTED`), and the status is 130 whatever happened.

    A SIGINT that lands while a compiled module is being loaded (an import creating an
    extension's module and running its init, which may call back into Python: nanobind modules
    build their enums there) is held until the import is over: raised inside the init, the
    ``KeyboardInterrupt`` becomes a C++ exception that the init cannot pass on, and the process
    aborts (``terminate called after throwing an instance of 'nanobind::python_error'``, status
    -6, not 130); raised between the module's creation and its init, it frees a module that
    was never initialised, and ruckig's deallocation crashes (status -11). Nor is it raised again
    inside importlib's own calls that follow (the release of the module's import lock among
    them), but at the first call after them.
    """

    def __init__(self) -> None:
        self.received = False
        self._hook: Any = None
        self._handler: Any = None
        self._tracer: Any = None
        self._armed = False
        # disarm too: a SIGINT in the moment its context's cleanup has disarmed the trace and
        # not yet restored the handler arms it again, and the command's own call to disarm,
        # once the interrupt is caught, must not be the call that raises it a second time
        self._exempt = {self._on_sigint.__code__, self._unraisable.__code__,
                        self.disarm.__code__, _in_extension_init.__code__}  # fmt: skip

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self.received = True
        # no import here: a SIGINT that lands while ``threading`` is being imported would import
        # _atomic inside that import and fail on the half-made module; until _atomic is
        # imported no file can have been started, and the trace raises the interrupt again at
        # the next call of whatever swallows this one
        atomic = sys.modules.get("dhkin._atomic")
        interrupted = getattr(atomic, "INTERRUPTED", None)
        if interrupted is not None:
            interrupted.set()
        if not self._armed:
            self._armed = True
            self._tracer = sys.gettrace()
            sys.settrace(self._trace)
        if _in_extension_init(frame):
            return  # held: the trace raises it at the first call after the import
        raise KeyboardInterrupt

    def _trace(self, frame: Any, event: str, arg: Any) -> None:
        if event != "call" or frame.f_code in self._exempt:
            return
        if isinstance(sys.exc_info()[1], KeyboardInterrupt):
            return  # on its way out (cleanup code runs); leave it be
        if _in_extension_init(frame):
            return  # a compiled module's init calling back into Python: not here
        if frame.f_globals.get("__name__") in _IMPORTLIB:
            return  # importlib's own steps (a module lock's release): at the next call after
        self.disarm()
        raise KeyboardInterrupt  # it was dropped: again, in this call

    def disarm(self) -> None:
        """Stop delivering the interrupt again (the command is ending)."""
        if self._armed:
            self._armed = False
            sys.settrace(self._tracer)

    def _unraisable(self, unraisable: Any) -> None:
        if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
            self.received = True  # the trace delivers it again once the callback has returned
            return
        self._hook(unraisable)

    @contextmanager
    def installed(self) -> Iterator[_Interrupts]:
        # a command started with SIGINT ignored (``nohup``, a background job) keeps ignoring it
        # (the signal module's C core, ``_signal``, and ``threading`` only if something imported
        # it, since no thread was started otherwise: the command's start pays for neither)
        threading = sys.modules.get("threading")
        main_thread = threading is None or threading.current_thread() is threading.main_thread()
        main_thread = main_thread and _signal.getsignal(_signal.SIGINT) != _signal.SIG_IGN
        self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        if main_thread:
            self._handler = _signal.signal(_signal.SIGINT, self._on_sigint)
        try:
            yield self
        finally:
            self.disarm()
            sys.unraisablehook = self._hook
            if main_thread:
                _signal.signal(_signal.SIGINT, self._handler)


_IMPORTLIB = ("importlib._bootstrap", "importlib._bootstrap_external")
"""importlib's own modules: a held interrupt raised in one of their calls (the module lock's
``__exit__`` after an extension's import) would leave their bookkeeping half done."""
_LOADER_STEPS = ("create_module", "exec_module")
"""An ``ExtensionFileLoader``'s methods (the loader is their ``self``)."""
_IMPORT_STEPS = ("_load_unlocked", "module_from_spec", "_init_module_attrs")
"""importlib's steps from a module's creation to the end of its init (the module's spec is their
``spec``)."""


def _in_extension_init(frame: Any) -> bool:
    """Whether ``frame`` runs inside the loading of a compiled module, from its creation to the
    end of its init (an ``ExtensionFileLoader``'s ``create_module`` or ``exec_module``, or
    importlib's steps between them for such a module's spec, on the stack).

    Between the two steps is Python code (the module's attributes are set), and an interrupt
    raised there frees a module that was created and never initialised: ruckig's (a nanobind
    module) then crashes the process in its deallocation (status -11, not 130)."""
    from importlib.machinery import ExtensionFileLoader

    while frame is not None:
        name = frame.f_code.co_name
        if name in _LOADER_STEPS and isinstance(frame.f_locals.get("self"), ExtensionFileLoader):
            return True
        if name in _IMPORT_STEPS and isinstance(
            getattr(frame.f_locals.get("spec"), "loader", None), ExtensionFileLoader
        ):
            return True
        frame = frame.f_back
    return False
