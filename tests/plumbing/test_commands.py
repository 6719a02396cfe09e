"""`plumbing.commands.run_command`: a Ctrl-C is a clean exit wherever it lands, even where it
surfaces as another error (a C extension's import, numba's dispatcher, a cleanup it interrupted)."""

import argparse

import pytest

from plumbing.commands import run_command
from plumbing.interrupts import caused_by_interrupt


def _parser_with(handler):
    def build():
        parser = argparse.ArgumentParser(prog="tool")
        parser.set_defaults(handler=handler, command=None)
        return parser
    return build


def _import_interrupted(args):
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise ImportError("initialization failed")  # noqa: B904 - as pybind11 raises it, the interrupt its context


def test_a_ctrl_c_inside_an_extensions_import_is_an_interruption(capsys):
    assert run_command("tool", _parser_with(_import_interrupted), []) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err


def test_any_other_import_error_is_left_alone():
    def broken(args):
        raise ImportError("no module named nothing")

    with pytest.raises(ImportError):
        run_command("tool", _parser_with(broken), [])


def test_the_interrupt_is_found_down_the_chain():
    inner = KeyboardInterrupt()
    middle = RuntimeError("while importing")
    middle.__context__ = inner
    outer = ImportError("initialization failed")
    outer.__cause__ = middle
    assert caused_by_interrupt(outer)
    assert not caused_by_interrupt(ImportError("plain"))


def _wrapped(kind, link):
    """A handler whose KeyboardInterrupt surfaces as `kind`, linked as its cause or context."""
    def handler(args):
        error = kind("returned a result with an exception set")
        setattr(error, link, KeyboardInterrupt())
        raise error
    return handler


@pytest.mark.parametrize("kind", [SystemError, ValueError, RuntimeError, ImportError, OSError, TypeError])
@pytest.mark.parametrize("link", ["__cause__", "__context__"])
def test_an_interrupt_surfacing_as_any_error_is_an_interruption(capsys, kind, link):
    assert run_command("tool", _parser_with(_wrapped(kind, link)), []) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.parametrize("kind", [SystemError, ValueError, RuntimeError, TypeError])
def test_the_same_errors_without_an_interrupt_are_left_alone(kind):
    def broken(args):
        raise kind("a bug")

    with pytest.raises(kind):
        run_command("tool", _parser_with(broken), [])
