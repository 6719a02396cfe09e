"""Reading user files safely: YAML through the safe loader, and one-line errors.

Every file a user gives is validated on load. A problem raises `InputError` with a message
that names the file, the field and what was expected; the command line turns it into one
line on stderr and exit status 2.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml


class InputError(Exception):
    """A file or option given by the user is not what it must be."""


class UndefinedNumber(ValueError):
    """A figure to be written out is NaN or infinite: it could not be computed."""


def strict_json(value: Any, **options: Any) -> str:
    """JSON text that is strict JSON: numpy numbers become plain ones, and a NaN or infinity
    anywhere is an `UndefinedNumber` naming where it sits, never written."""
    return json.dumps(_plain(value, "$"), allow_nan=False, **options)


def _plain(value: Any, where: str) -> Any:
    if isinstance(value, dict):
        return {key: _plain(item, f"{where}.{key}") for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{where}[{i}]") for i, item in enumerate(value)]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy scalars and arrays
        return _plain(value.tolist(), where)
    if isinstance(value, float) and not math.isfinite(value):
        raise UndefinedNumber(f"{where} is {value}: it could not be computed")
    return value


def read_text(path: str | Path) -> str:
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if b"\0" in data:
        raise InputError(f"{path}: is a binary file, expected text (YAML or JSON)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: is not UTF-8 text") from None


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML (or JSON) file with the safe loader."""
    text = read_text(path)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid syntax"
        raise InputError(f"{path}: is not valid YAML{where} ({problem})") from None


def read_json(path: str | Path) -> Any:
    text = read_text(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: is not valid JSON at line {exc.lineno} ({exc.msg})") from None


class Fields:
    """Typed access to one mapping of a file, with errors that name file and field."""

    def __init__(self, data: Any, path: str | Path, where: str = "") -> None:
        self.path, self.where = str(path), where
        if not isinstance(data, dict):
            raise self.error("", f"expected a mapping, got {type(data).__name__}")
        self.data = data

    def error(self, name: str, expected: str) -> InputError:
        field = ".".join(x for x in (self.where, name) if x)
        return InputError(f"{self.path}: {field + ': ' if field else ''}{expected}")

    def has(self, name: str) -> bool:
        return name in self.data and self.data[name] is not None

    def get(self, name: str, convert: Callable[[Any], Any], expected: str, default: Any = ...) -> Any:
        if not self.has(name):
            if default is ...:
                raise self.error(name, f"missing, expected {expected}")
            return default
        try:
            return convert(self.data[name])
        except (TypeError, ValueError):
            raise self.error(name, f"expected {expected}, got {self.data[name]!r:.60}") from None

    def expect_header(self, version: int, domain: str | None = None, kind: str = "file") -> None:
        """Check the `version` (and `domain`) fields every project file starts with."""
        found = self.get("version", int, f"version {version}")
        if found != version:
            raise self.error("version", f"expected {version}, got {found}")
        if domain is not None:
            name = self.get("domain", str, f"the domain name '{domain}'")
            if name != domain:
                raise self.error("domain", f"expected '{domain}', got '{name}' (a {kind} for another domain)")

    def child(self, name: str, index: int | None = None) -> str:
        base = ".".join(x for x in (self.where, name) if x)
        return base if index is None else f"{base}[{index}]"


def finite_number(value: Any) -> float:
    if isinstance(value, bool):
        raise TypeError("a boolean is not a number")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError("not finite")
    return number


def positive_number(value: Any) -> float:
    number = finite_number(value)
    if number <= 0:
        raise ValueError("not positive")
    return number


def as_list(value: Any) -> list:
    if not isinstance(value, list):
        raise TypeError("not a list")
    return value


def as_mapping(value: Any) -> dict:
    if not isinstance(value, dict):
        raise TypeError("not a mapping")
    return value


def fraction(value: Any) -> float:
    """A finite number in [0, 1]."""
    number = finite_number(value)
    if not 0.0 <= number <= 1.0:
        raise ValueError("out of range")
    return number


def boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise TypeError("not a boolean")
    return value


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a file so that it appears whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
