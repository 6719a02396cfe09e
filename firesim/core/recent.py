"""What was made from an object, kept for the last few objects asked, found by identity.

The compiled tick needs the addresses behind a batch's pymunk spaces and random generators;
they are the same tuple from tick to tick, so each tuple's addresses are read once. The
tuples are kept with what was made from them, so a new tuple never passes for a freed one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

Key = TypeVar("Key")
Made = TypeVar("Made")


class Recent(Generic[Key, Made]):
    def __init__(self, make: Callable[[Key], Made], size: int) -> None:
        self.make, self.size = make, size
        self._known: list[tuple[Key, Made]] = []

    def __call__(self, key: Key) -> Made:
        for known, made in self._known:
            if known is key:
                return made
        made = self.make(key)
        self._known.insert(0, (key, made))
        del self._known[self.size:]
        return made

    def clear(self) -> None:
        self._known.clear()
