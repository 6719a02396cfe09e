"""`plumbing.commands.run_command`: a Ctrl-C is a clean exit wherever it lands, even where it
surfaces as another error (a C extension's import, numba's dispatcher, a cleanup it interrupted)."""

import argparse
import signal

import pytest

from plumbing.commands import run_command
from plumbing.interrupts import caused_by_interrupt
from plumbing.progress import Progress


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


def _swallowed_as_import_error(args):
    try:
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            raise ImportError("initialization failed")  # noqa: B904 - as pybind11 turns it
    except ImportError:
        pass  # the library's fallback


def _swallowed_by_a_catch_all(args):
    try:
        signal.raise_signal(signal.SIGINT)
    except BaseException:  # noqa: BLE001, S110 - as careless library code does
        pass


@pytest.mark.parametrize("swallow", [_swallowed_as_import_error, _swallowed_by_a_catch_all])
def test_an_interrupt_a_library_swallowed_ends_the_long_work_after_it(capsys, swallow):
    """The class: a Ctrl-C raised and caught on its way out (not by us). The work that goes on
    after it (here 10,000 steps of a progress bar) is interrupted at its next step: exit 130."""
    steps = []

    def handler(args):
        swallow(args)
        with Progress(10_000, "work", enabled=False) as bar:
            for _ in range(10_000):
                steps.append(1)
                bar.advance()
        return 0

    assert run_command("tool", _parser_with(handler), []) == 130
    assert len(steps) == 1  # stopped at the first step after the swallowed interrupt
    assert "interrupted" in capsys.readouterr().err


def test_after_an_interrupt_is_reported_work_goes_on():
    """Answered (the command reported it), an interrupt is not raised again: a later command in
    the same process (the tests, a notebook) runs its progress to the end."""
    def interrupted(args):
        signal.raise_signal(signal.SIGINT)

    assert run_command("tool", _parser_with(interrupted), []) == 130

    def long_work(args):
        with Progress(100, "work", enabled=False) as bar:
            for _ in range(100):
                bar.advance()
        return 0

    assert run_command("tool", _parser_with(long_work), []) == 0


def test_outside_a_command_an_interrupt_caught_by_its_caller_is_left_alone():
    """A library use (a notebook, a test) that catches its own Ctrl-C then runs more work: no
    interrupt is raised again there, since no command is waiting to report one."""
    from plumbing import interrupts

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    interrupts.install()
    try:
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGINT)
        with Progress(100, "work", enabled=False) as bar:
            for _ in range(100):
                bar.advance()
        assert bar.done == 100
    finally:
        signal.signal(signal.SIGINT, before[0])
        signal.signal(signal.SIGTERM, before[1])


def test_an_interrupt_lost_inside_compiled_code_is_delivered_once():
    """Lost in a callback of compiled code, an interrupt is delivered again by a timer
    (`launch._redeliver_interrupts`); the progress steps must not raise it as well, or the
    second would land after the command reported the first (a run killed by SIGINT, CI once)."""
    import time

    from plumbing.launch import _redeliver_interrupts

    def handler(args):
        try:  # as numba's callback swallows it, then reports it to the unraisable hook
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            _redeliver_interrupts(type("Unraisable", (), {"exc_type": KeyboardInterrupt})())
        with Progress(10**9, "work", enabled=False) as bar:
            deadline = time.time() + 10
            while time.time() < deadline:  # the redelivered interrupt arrives while the work goes on
                bar.advance()
        return 0

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    try:
        assert run_command("tool", _parser_with(handler), []) == 130
        try:
            time.sleep(0.2)  # a second delivery would arrive here, outside the command
        except KeyboardInterrupt:
            pytest.fail("the lost interrupt was delivered twice")
    finally:
        signal.signal(signal.SIGINT, before[0])
        signal.signal(signal.SIGTERM, before[1])
