"""`plumbing.commands.run_command`: a Ctrl-C is a clean exit wherever it lands, even inside a C
extension's import, which turns it into an ImportError."""

import argparse

import pytest

from plumbing.commands import interrupted_import, run_command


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
    assert interrupted_import(outer)
    assert not interrupted_import(ImportError("plain"))
