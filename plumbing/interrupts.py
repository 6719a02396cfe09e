"""Ctrl-C and SIGTERM as a KeyboardInterrupt, held back while a step that must finish whole runs.

A signal's handler runs between any two bytecodes of the main thread: inside a recorder's tick
(half of its lists appended), or inside a Python callback of compiled code, which then turns
the interrupt into another error (numba's dispatcher: "SystemError: ... returned a result with
an exception set"; a C extension's import: "ImportError: initialization failed"). `held()`
makes a step whole: a signal landing inside it is raised when it ends. `caused_by_interrupt`
recognises an interrupt that surfaced as another error anyway.

Signals are handled on the main thread only, so `held()` holds them there only: on another
thread it changes nothing (an interrupt must not wait for, or land in, a worker's block).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_depth = 0  # how many held() are open
_pending = False  # a signal arrived while held


def handle(signum, frame) -> None:
    """The handler of SIGINT and SIGTERM (`install`): a KeyboardInterrupt now, or when held() ends."""
    global _pending
    if _depth:
        _pending = True
        return
    raise KeyboardInterrupt


def install() -> None:
    """Ctrl-C and SIGTERM (a scheduler, a container stop) both end a command as a KeyboardInterrupt."""
    signal.signal(signal.SIGINT, handle)
    signal.signal(signal.SIGTERM, handle)


@contextmanager
def held() -> Iterator[None]:
    """Run the block whole: an interrupt arriving inside it is raised as it ends, however it ends
    (an error leaving it then becomes the interrupt's context). Without `install` (a library
    use), Ctrl-C is Python's own and is not held."""
    global _depth, _pending
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if not _depth and _pending:
            _pending = False
            raise KeyboardInterrupt


def caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt lies down this error's chain of causes and contexts."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return True
        seen = seen.__cause__ or seen.__context__
    return False
