"""Reading user files safely, and writing results strictly.

Every file a user gives is read through one strict path (a regular file of bounded size;
YAML by a safe loader that refuses aliases, duplicate keys and deep nesting; JSON likewise)
and validated field by field (`Fields`). A problem raises `InputError` with a message that
names the file, the field and what was expected; the command line turns it into one line on
stderr and exit status 2. Results are written whole or not at all (`atomic_write_text`) and
as strict JSON (`strict_json`: never NaN or infinity).
"""

from __future__ import annotations

import contextlib
import difflib
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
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
    if isinstance(value, (np.ndarray, np.generic)):
        return _plain(value.tolist(), where)
    if isinstance(value, float) and not math.isfinite(value):
        raise UndefinedNumber(f"{where} is {value}: it could not be computed")
    return value


MAX_FILE_BYTES = 64 * 1024 * 1024  # user files are small: a larger one is a mistake or an attack
MAX_NODES = 2_000_000  # YAML/JSON values in one file
MAX_DEPTH = 64  # nesting of lists and mappings


def read_text(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most `max_bytes` (never a device or a FIFO,
    which could be read forever)."""
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{path}: is a directory, expected a file")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: is not a regular file (a device, FIFO or socket), expected a file")
    if info.st_size > max_bytes:
        raise InputError(f"{path}: is {info.st_size / 2**20:.1f} MiB, expected a file of at most "
                         f"{max_bytes / 2**20:g} MiB")
    try:
        with open(path, "rb") as handle:
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if b"\0" in data:
        raise InputError(f"{path}: is a binary file, expected text (YAML or JSON)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: is not UTF-8 text") from None


class _StrictLoader(yaml.SafeLoader):
    """The safe loader, refusing what a user's data file never needs and an attacker uses:
    aliases (a kilobyte of nested anchors expands to gigabytes), duplicate keys (the second
    silently wins), nesting deeper than MAX_DEPTH and more than MAX_NODES values."""

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._nodes = 0
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed in this file",
                                              event.start_mark)
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise yaml.composer.ComposerError(None, None, f"more than {MAX_NODES:,} values",
                                              self.peek_event().start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(None, None, "a mapping key must be a plain value",
                                                        key_node.start_mark) from None
            if duplicate:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {short_repr(key)}",
                                                        key_node.start_mark)
        return super().construct_mapping(node, deep)


# YAML 1.2's floats: PyYAML follows YAML 1.1, where a number in exponent notation needs a dot
# (1.0e-3) and `1e-3` or `2E5`, as people write them by hand, would be read as text and refused.
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_yaml(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Parse a YAML (or JSON) file of at most `max_bytes` with the strict safe loader."""
    text = read_text(path, max_bytes)
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - _StrictLoader is a SafeLoader
    except yaml.YAMLError as exc:
        marked = isinstance(exc, yaml.MarkedYAMLError)
        mark = exc.problem_mark if marked else None
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = (exc.problem if marked else None) or "invalid syntax"
        raise InputError(f"{path}: is not valid YAML{where} ({problem})") from None
    except (ValueError, RecursionError, OverflowError) as exc:  # e.g. an integer of 5,000 digits
        raise InputError(f"{path}: holds a value that cannot be read ({short_text(str(exc))})") from None


def read_json(path: str | Path) -> Any:
    text = read_text(path)
    try:
        return json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: is not valid JSON at line {exc.lineno} ({exc.msg})") from None
    except RecursionError:
        raise InputError(f"{path}: is nested too deeply to be a data file") from None
    except ValueError as exc:  # duplicate keys, NaN, integers of thousands of digits
        raise InputError(f"{path}: {short_text(str(exc))}") from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    result = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(f"duplicate key {short_repr(key)}")
        result[key] = value
    return result


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def short_repr(value: Any, limit: int = 60) -> str:
    """A repr of at most `limit` characters, built without walking a huge or deep value."""
    if isinstance(value, (list, tuple)):
        inner = ", ".join(short_repr(v, limit) for v in value[:4]) + (", ..." if len(value) > 4 else "")
        text = f"[{inner}]"
    elif isinstance(value, dict):
        items = list(value.items())[:3]
        inner = ", ".join(f"{short_repr(k, 20)}: {short_repr(v, limit)}" for k, v in items)
        text = "{" + inner + (", ..." if len(value) > 3 else "") + "}"
    elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        text = f"an integer of about {value.bit_length() * math.log10(2):.0f} digits"
    elif isinstance(value, str) and _CONTROL_AT.search(value):
        # never echoed past a line break or an escape: one error line, nothing it could fake
        at = _CONTROL_AT.search(value).start()
        return f"{short_text(repr(value[:at]), limit)} then a control character ({value[at]!r}) and " \
               f"{len(value) - at - 1} more"
    else:
        text = repr(value) if not isinstance(value, str) or len(value) <= limit else repr(value[:limit])
    return short_text(text, limit)


def short_path(path: str | Path, limit: int = 100) -> str:
    """A path quoted (repr) for a message: its end kept when long, where the file's name is."""
    text = str(path)
    return repr(text) if len(text) <= limit else repr("..." + text[-(limit - 3):])


_CONTROL = {c: f"\\x{c:02x}" for c in (*range(32), 127)} | {10: "\\n", 13: "\\r", 9: "\\t"}


_CONTROL_AT = re.compile(r"[\x00-\x1f\x7f]")


def one_line(text: str) -> str:
    """`text` with every control character (newlines, ANSI escapes, NUL) escaped, so that an
    error built from user strings prints as one line and cannot fake another."""
    return text.translate(_CONTROL)


def short_text(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Fields:
    """Typed access to one mapping of a file, with errors that name file and field.

    known: the field names this mapping may have; any other is an error that suggests the
    nearest known name (a typo must not run as if the field were absent).
    """

    def __init__(self, data: Any, path: str | Path, where: str = "", known: tuple[str, ...] | None = None) -> None:
        self.path, self.where = str(path), where
        if not isinstance(data, dict):
            raise self.error("", f"expected a mapping, got {type(data).__name__}")
        self.data = data
        if known is not None:
            for name in data:
                if name not in known:
                    raise self.error(short_text(str(name), 40), f"unknown field{_suggestion(name, known)}; expected "
                                     f"fields among {', '.join(known)}")

    def error(self, name: str, expected: str) -> InputError:
        field = short_text(".".join(x for x in (self.where, name) if x), 120)
        return InputError(f"{self.path}: {field + ': ' if field else ''}{short_text(expected, 300)}")

    def has(self, name: str) -> bool:
        return name in self.data and self.data[name] is not None

    def get(self, name: str, convert: Callable[[Any], Any], expected: str, default: Any = ...) -> Any:
        if not self.has(name):
            if default is ...:
                raise self.error(name, f"missing, expected {expected}")
            return default
        try:
            return convert(self.data[name])
        except (TypeError, ValueError, OverflowError, RecursionError):
            raise self.error(name, f"expected {expected}, got {short_repr(self.data[name])}") from None

    def expect_header(self, version: int, domain: str | None = None, kind: str = "file") -> None:
        """Check the `version` (and `domain`) fields every project file starts with."""
        found = self.get("version", int, f"version {version}")
        if found != version:
            raise self.error("version", f"expected {version}, got {found}")
        if domain is not None:
            name = self.get("domain", str, f"the domain name '{domain}'")
            if name != domain:
                raise self.error("domain", _another_domain(domain, name, kind))

    def child(self, name: str, index: int | None = None) -> str:
        base = ".".join(x for x in (self.where, name) if x)
        return base if index is None else f"{base}[{index}]"


def kind_of_file(data: Any) -> tuple[str, str | None] | None:
    """What project file a parsed document is, going by its top-level fields: (kind, domain),
    kind one of "policy file", "demonstrations file", "world file", "GeoJSON map"; None when it
    is none of these."""
    if not isinstance(data, dict):
        return None
    keys = {key for key in data if isinstance(key, str)}
    domain = data.get("domain") if isinstance(data.get("domain"), str) else None
    if "features" in keys and keys & {"weights", "trees"}:
        return "policy file", domain
    if "examples" in keys:
        return "demonstrations file", domain
    if {"size", "buildings"} <= keys:
        return "world file", None
    if data.get("type") == "FeatureCollection":
        return "GeoJSON map", None
    return None


def expect_kind(data: Any, path: str | Path, kind: str, domain: str | None = None) -> None:
    """Refuse, saying what it is, a project file of another kind, or of another domain, given
    where a `kind` of `domain` is expected (before its fields are read, which would only say
    that the first of them is unknown)."""
    found = kind_of_file(data)
    if found is None:
        return
    found_kind, found_domain = found
    if found_kind == kind:
        if domain is None or found_domain in (None, domain):
            return
        raise InputError(f"{path}: domain: {_another_domain(domain, found_domain, kind)}")
    what = f"{found_domain} {found_kind}" if found_domain else found_kind
    raise InputError(f"{path}: is {_article(what)} {what}, not {_article(kind)} {kind}")


def _another_domain(expected: str, found: Any, kind: str) -> str:
    return f"expected '{expected}', got {short_repr(found)} (a {kind} for another domain)"


def _article(phrase: str) -> str:
    return "an" if phrase[:1].lower() in "aeiou" else "a"


def _suggestion(name: Any, known: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(str(name)[:40], known, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def finite_number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("not a number")
    number = float(value)  # OverflowError for an integer too large for a float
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a file so that it appears whole or not at all."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write a file so that it appears whole or not at all."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    except OSError as exc:  # named by the file meant, not the temporary beside it
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a written file follows the umask as open() does
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def locked_folder(folder: Path, what: str):
    """Hold `folder` (made if missing) for one command: a second that asks while the first runs
    is an InputError, so two runs never write into one folder at once."""
    import fcntl

    folder.mkdir(parents=True, exist_ok=True)
    handle = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(handle)
        raise InputError(f"{folder} is in use by another {what} running now; wait for it or choose another "
                         "folder") from None
    try:
        yield folder
    finally:
        os.close(handle)
