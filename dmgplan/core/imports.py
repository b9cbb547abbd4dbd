"""Importing a library whose import must not swallow Ctrl-C.

trimesh guards its optional imports with ``except BaseException`` (a missing or broken optional
dependency becomes a placeholder), so a SIGINT that arrives while ``import trimesh`` runs is caught
there as a failed optional import and lost: the command carries on as if Ctrl-C had never been
pressed. :func:`import_whole` imports such a module with a SIGINT handler that only notes the
signal, puts the previous handler back afterwards and then hands a noted SIGINT to it, so that
:class:`KeyboardInterrupt` is raised right after the import, where the caller's handling sees it.
(Blocking the signal with ``pthread_sigmask`` would not do: the kernel may deliver it to another
thread, a BLAS or progress-bar thread, and Python runs its handler in the main thread anyway.)
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
from types import ModuleType


def import_whole(name: str) -> ModuleType:
    """Import module ``name`` with SIGINT deferred until the import is over.

    Parameters
    ----------
    name : str
        Dotted module name, e.g. ``"trimesh"``.

    Returns
    -------
    module
        The imported module (the one in :data:`sys.modules` when already imported: no cost then).
    """
    module = sys.modules.get(name)
    if module is not None:
        return module
    if threading.current_thread() is not threading.main_thread():
        return importlib.import_module(name)  # only the main thread may set handlers (and gets SIGINT)
    noted: list[object] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: noted.append(frame))
    try:
        module = importlib.import_module(name)
    finally:
        signal.signal(signal.SIGINT, previous)
    if noted:
        if callable(previous):
            previous(signal.SIGINT, noted[0])
        elif previous == signal.SIG_DFL:
            raise KeyboardInterrupt
    return module
