"""Plumbing shared by the command lines: one-line argparse errors, option types with ranges,
output paths checked before any work, and running a handler with user errors as exit status 2
and Ctrl-C or SIGTERM as exit status 130, never a traceback."""

from __future__ import annotations

import argparse
import difflib
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

from plumbing import interrupts
from plumbing.inputs import InputError, UndefinedNumber, one_line, short_path, short_repr, short_text


class OneLineParser(argparse.ArgumentParser):
    """argparse, but errors are one line: 'firesim run: error: --ticks: expected ...', and a
    misspelled option or command is answered with the nearest one ("did you mean --seed?")."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(2, f"{self.prog}: error: {short_text(one_line(message + _choice_hint(message)), 300)}\n")

    def parse_args(self, args=None, namespace=None):  # noqa: D102
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            chosen = _chosen_parser(self, parsed)
            words = [w.split("=", 1)[0] for w in extras if w.startswith("-")]
            near = [m for w in words for m in difflib.get_close_matches(w, _option_strings(chosen), n=1, cutoff=0.6)]
            hint = f"; did you mean {near[0]}?" if near else f" (see {chosen.prog} --help)"
            chosen.error(f"unrecognized arguments: {' '.join(extras)}{hint}")
        return parsed


def _chosen_parser(parser: argparse.ArgumentParser, parsed: argparse.Namespace) -> argparse.ArgumentParser:
    """The (sub)parser of the command the arguments chose."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            name = vars(parsed).get(action.dest)
            if name in action.choices:
                return _chosen_parser(action.choices[name], parsed)
    return parser


def _option_strings(parser: argparse.ArgumentParser) -> list[str]:
    return [s for action in parser._actions for s in action.option_strings if s.startswith("--")]


def _choice_hint(message: str) -> str:
    """For argparse's "invalid choice: 'rnu' (choose from 'run', ...)", the nearest choice."""
    found = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
    if not found:
        return ""
    choices = re.findall(r"'([^']*)'", found.group(2))
    near = difflib.get_close_matches(found.group(1).lower(), choices, n=1, cutoff=0.5)
    return f"; did you mean {near[0]!r}?" if near else ""


# ------------------------------------------------------------------ option types


def _under_a_file(path: Path) -> Path | None:
    """The first existing ancestor of `path` that is not a folder, if any."""
    for parent in path.absolute().parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def _unwritable(path: Path) -> str | None:
    """Why nothing can be written at `path`, judged at its nearest existing folder (a read-only
    file system, no permission, a folder that refuses new files whatever its permissions say),
    so a command refuses before its work rather than after."""
    for parent in path.absolute().parents:
        if parent.is_dir():
            if os.access(parent, os.W_OK | os.X_OK):
                refusal = _refuses_new_files(parent)
                return None if refusal is None else f"{short_repr(str(parent))} takes no new files ({refusal})"
            read_only = os.statvfs(parent).f_flag & os.ST_RDONLY
            return f"{short_repr(str(parent))} is on a read-only file system" if read_only else \
                f"{short_repr(str(parent))} is not writable"
    return None


def _refuses_new_files(folder: Path) -> str | None:
    """The system's reason when `folder` will not take a new file although access() allows it
    (a pseudo file system such as /proc, a share that maps root to nobody), found by making an
    empty file there and removing it at once."""
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".write-probe-")
    except OSError as error:
        return (error.strerror or type(error).__name__).lower()
    os.close(handle)
    os.unlink(name)
    return None


def output_file(suffixes: tuple[str, ...]) -> Callable[[str], Path]:
    """An argparse type for a file to write: the right suffix, not a folder, not under a file."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix not in suffixes:
            raise argparse.ArgumentTypeError(f"expected a file name ending in {' or '.join(suffixes)}, "
                                             f"got {short_repr(text)}")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{short_repr(text)} is a folder, expected a file to write")
        blocker = _under_a_file(path)
        if blocker is not None:
            raise argparse.ArgumentTypeError(f"cannot write {short_repr(text)}: {short_repr(str(blocker))} is a "
                                             "file, not a folder")
        why = _unwritable(path)
        if why is not None:
            raise argparse.ArgumentTypeError(f"cannot write {short_repr(text)}: {why}")
        return path
    return parse


def output_folder(text: str) -> Path:
    """An argparse type for a folder to write into: a folder or nothing yet, not under a file."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{short_repr(text)} is a file, expected a folder")
    blocker = _under_a_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"cannot make {short_repr(text)}: {short_repr(str(blocker))} is a file, "
                                         "not a folder")
    why = _unwritable(path / "x")  # the folder itself, if it exists, must take files
    if why is not None:
        raise argparse.ArgumentTypeError(f"cannot write into {short_repr(text)}: {why}")
    return path


def resolved_path(path: str | Path, option: str) -> Path:
    """The path with symlinks and `..` resolved once; a loop or a refusal of the system is an
    InputError naming the option."""
    try:
        return Path(path).resolve()
    except RuntimeError:  # Python before 3.13 says a symlink loop so
        raise InputError(f"{option}: {short_path(path)}: a loop of symbolic links") from None
    except OSError as exc:
        raise InputError(f"{option}: {os_error_text(exc)}") from None


def refuse_overwriting_inputs(outputs: dict[str, Path | None], inputs: dict[str, list[Path]]) -> None:
    """Refuse, before any work, an output that is one of the inputs or another output."""
    seen: dict[Path, str] = {}
    for option, paths in inputs.items():
        for path in paths:
            seen.setdefault(resolved_path(path, option), option)
    for option, path in outputs.items():
        if path is None:
            continue
        resolved = resolved_path(path, option)
        if resolved in seen:
            raise InputError(f"{option}: {short_repr(str(path))} is also given as {seen[resolved]}; "
                             "choose another file so the input is kept")
        seen[resolved] = option


# ------------------------------------------------------------------ running a command


def run_command(prog: str, build_parser: Callable[[], argparse.ArgumentParser], argv: list[str] | None,
                interrupted_hints: dict[str, str] | None = None,
                options: dict[str, Callable[[argparse.Namespace], str]] | None = None,
                prelude: Callable[[argparse.Namespace], None] | None = None) -> int:
    """Parse `argv` and call `args.handler(args)` (after `prelude(args)`, if given): an InputError
    prints one line and returns 2, Ctrl-C or SIGTERM returns 130, wherever it arrives (start-up
    included, and where it surfaces as another error: `interrupts.caused_by_interrupt`).

    options: for a library's typed error, named "module.Class" so that nothing is imported
    before Ctrl-C is handled, the option it is about (from the parsed arguments), put before
    its message: library code never speaks command line itself.
    """
    with interrupts.watching():
        return _run_command(prog, build_parser, argv, interrupted_hints, options, prelude)


def _run_command(prog, build_parser, argv, interrupted_hints, options, prelude) -> int:
    args = None
    command = prog
    try:
        interrupts.install()
        args = build_parser().parse_args(argv)
        action = vars(args).get("demos_command") or vars(args).get("rl_command")  # a command's own subcommand
        command = " ".join(x for x in (prog, args.command, action) if x)
        with warnings.catch_warnings():
            # Figures are validated where they are written (strict JSON); numpy's warnings on
            # hostile input would only be noise before the one error line.
            warnings.simplefilter("ignore", RuntimeWarning)
            if prelude is not None:
                prelude(args)
            return args.handler(args)
    except InputError as exc:
        kinds = {f"{kind.__module__}.{kind.__qualname__}" for kind in type(exc).__mro__}
        option = next((name(args) for kind, name in (options or {}).items() if kind in kinds), "")
        print(f"{command}: error: {option + ': ' if option else ''}{short_text(one_line(str(exc)), 400)}",
              file=sys.stderr)
        return 2
    except UndefinedNumber as exc:
        print(f"{command}: error: {short_text(one_line(str(exc)), 400)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return _interrupted(command, interrupted_hints)
    except BrokenPipeError:  # `firesim ... | head`: the reader left; not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # what the system refused (a full disk, a read-only folder, a loop, a long name)
        if interrupts.caused_by_interrupt(exc):
            return _interrupted(command, interrupted_hints)
        print(f"{command}: error: {one_line(os_error_text(exc))}", file=sys.stderr)
        return 2
    except Exception as exc:  # an interrupt turned into another error (a C extension's import, numba's dispatch)
        if not interrupts.caused_by_interrupt(exc):
            raise
        return _interrupted(command, interrupted_hints)


def _interrupted(command: str, hints: dict[str, str] | None) -> int:
    interrupts.answered()
    hint = (hints or {}).get(command.split(" ")[1] if " " in command else "", "")
    print(f"\n{command}: interrupted{hint}", file=sys.stderr)
    return 130


def os_error_text(exc: OSError) -> str:
    """An OSError in one line: the path it is about, quoted, and the system's reason."""
    reason = exc.strerror or type(exc).__name__
    if exc.filename is None:
        return short_text(f"{reason} ({exc})", 400)
    return short_text(f"{short_path(exc.filename)}: {reason.lower()}", 400)
