"""Ctrl-C and SIGTERM as a KeyboardInterrupt, held back while a step that must finish whole runs.

A signal's handler runs between any two bytecodes of the main thread: inside a recorder's tick
(half of its lists appended), or inside a Python callback of compiled code, which then turns
the interrupt into another error (numba's dispatcher: "SystemError: ... returned a result with
an exception set"; a C extension's import: "ImportError: initialization failed"). `held()`
makes a step whole: a signal landing inside it is raised when it ends. `caused_by_interrupt`
recognises an interrupt that surfaced as another error anyway.

An interrupt can also be swallowed: a library importing a C extension at that instant gets it
as an ImportError and falls back (`try: import x / except ImportError`), and the command would
run on to its end. So, while a command runs (`watching`), an interrupt raised stays unanswered
until the command reports it (`answered`), and `check`, which long work calls as it goes
(every `Progress.advance`), raises it again: work going on normally after an unanswered
interrupt is work that swallowed it.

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
_unanswered = False  # an interrupt was raised, and the command has not reported it yet
_watching = False  # a command runs (`watching`): outside one, an interrupt is the caller's to handle


def handle(signum, frame) -> None:
    """The handler of SIGINT and SIGTERM (`install`): a KeyboardInterrupt now, or when held() ends."""
    global _pending
    if _depth:
        _pending = True
        return
    _raise()


def _raise() -> None:
    global _unanswered
    _unanswered = True
    raise KeyboardInterrupt


def check() -> None:
    """Raise again an interrupt that was raised and swallowed on its way out (see above); a
    global's look otherwise, cheap enough for every tick."""
    if _watching and _unanswered and threading.current_thread() is threading.main_thread():
        raise KeyboardInterrupt


def answered() -> None:
    """The interrupt reached the command, which reports it: `check` lets work go on again."""
    global _unanswered
    _unanswered = False


@contextmanager
def watching() -> Iterator[None]:
    """While a command runs, `check` raises an interrupt left unanswered; before and after it
    (a library use, a test, a notebook), an interrupt its caller caught is left alone."""
    global _watching
    answered()
    _watching = True
    try:
        yield
    finally:
        _watching = False
        answered()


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
            _raise()


def caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt lies down this error's chain of causes and contexts."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return True
        seen = seen.__cause__ or seen.__context__
    return False
