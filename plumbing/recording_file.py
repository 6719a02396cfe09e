"""A rerun recording written to a file the way every other output is: beside its place, then
renamed, so that a failure (a full disk, a read-only folder) leaves the old file whole and is
one line naming the file.

rerun's file sink writes on a thread of its own; once a write fails it stops draining, so a
`flush()` without a timeout, a `disconnect()` and the interpreter's exit all wait forever
(rerun 0.41). Here the flush has a timeout, the free space is checked before work and as the
recording grows, and a stream whose sink is wedged ends the process at exit without waiting
for it: nothing of ours is left to write by then.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
from pathlib import Path

import rerun as rr

from plumbing.inputs import InputError, short_path

FLUSH_TIMEOUT = 60.0  # seconds: a healthy disk writes a large recording in a few
MIN_FREE = 8 * 2**20  # bytes left on the disk below which a recording stops, before rerun's sink fails

_wedged = False  # a sink could not be drained: leave at exit without waiting for rerun


class RecordingFile:
    """The part file a stream saves to, and the file it becomes on `finish`."""

    def __init__(self, stream: rr.RecordingStream, path: str | Path, blueprint=None) -> None:
        self.final = Path(path)
        self.part = self.final.with_name(f".{self.final.name}.part")
        self.stream = stream
        self.failure: InputError | None = None  # why the file was given up, once it was
        try:
            self.final.parent.mkdir(parents=True, exist_ok=True)
            self._check_room()
            with open(self.part, "wb"):  # the OS's refusals (read-only, too long, a loop) surface here
                pass
            stream.save(str(self.part), default_blueprint=blueprint)
        except OSError as exc:  # named by the file meant, not the part file beside it
            self.part.unlink(missing_ok=True)
            raise OSError(exc.errno, exc.strerror, str(self.final)) from None
        except RuntimeError as exc:  # rerun could not open it
            self.part.unlink(missing_ok=True)
            raise self.error(exc) from None

    def error(self, cause: BaseException | str) -> InputError:
        reason = cause if isinstance(cause, str) else f"{type(cause).__name__}: {cause}"
        return InputError(f"{short_path(self.final)}: the recording could not be written ({str(reason)[:160]})")

    def check_space(self) -> None:
        """Called as the recording grows: stop with one line before the disk is full."""
        free = shutil.disk_usage(self.final.parent).free
        if free < MIN_FREE:
            raise self.abandon(InputError(f"{short_path(self.final)}: its disk is nearly full ({free / 2**20:,.1f} MiB "
                                          f"left; a recording stops below {MIN_FREE / 2**20:g} MiB)"))

    def _check_room(self) -> None:
        """Before the first byte: the disk must have MIN_FREE to spare."""
        free = shutil.disk_usage(self.final.parent).free
        if free < MIN_FREE:
            raise self.abandon(InputError(f"{short_path(self.final)}: the recording needs at least "
                                          f"{MIN_FREE / 2**20:,.0f} MiB free on its disk, {free / 2**20:,.1f} MiB "
                                          "are left"))

    def finish(self) -> None:
        """Write out what the stream holds and put the file in its place."""
        global _wedged
        if self.failure is not None:
            raise self.failure
        try:
            self.stream.flush(timeout_sec=FLUSH_TIMEOUT)
        except RuntimeError as exc:  # the sink stopped draining (a write failed)
            _wedged = True
            raise self.abandon(self.error(exc)) from None
        self.stream.disconnect()
        try:
            os.replace(self.part, self.final)
        except OSError as exc:
            raise self.abandon(self.error(exc)) from None

    def abandon(self, failure: InputError | None = None) -> InputError:
        """Give the file up (the part goes; what was at the path stays); returns `failure`."""
        self.part.unlink(missing_ok=True)
        self.failure = self.failure or failure or self.error("interrupted")
        return self.failure


def _leave_if_wedged() -> None:
    if _wedged:  # rerun would wait for its sink forever at shutdown
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(2)


atexit.register(_leave_if_wedged)  # registered after rerun's own hook, so it runs before it

__all__ = ["FLUSH_TIMEOUT", "MIN_FREE", "RecordingFile"]
