"""`plumbing.interrupts`: a signal landing inside `held()` is raised when the block ends, however
it ends; an interrupt is found down any chain of errors."""

import os
import signal
import threading

import numpy as np
import pytest

from plumbing import interrupts


@pytest.fixture
def installed():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    interrupts.install()
    yield
    signal.signal(signal.SIGINT, before[0])
    signal.signal(signal.SIGTERM, before[1])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_held_block_is_raised_as_it_ends(installed, signum):
    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.held():
            os.kill(os.getpid(), signum)
            for _ in range(1000):  # bytecodes after the signal: the handler has run by now
                done.append(1)
            done.append("whole")
    assert done[-1] == "whole"


def test_held_blocks_nest_and_the_outermost_raises(installed):
    order = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.held():
            with interrupts.held():
                os.kill(os.getpid(), signal.SIGTERM)
                sum(range(1000))
            order.append("inner ended")
    assert order == ["inner ended"]


def test_an_error_leaving_a_held_block_with_a_signal_pending_becomes_the_interrupts_context(installed):
    with pytest.raises(KeyboardInterrupt) as raised:
        with interrupts.held():
            os.kill(os.getpid(), signal.SIGTERM)
            sum(range(1000))
            raise ValueError("half done")
    assert isinstance(raised.value.__context__, ValueError)
    with interrupts.held():  # nothing is left pending
        sum(range(1000))


def test_outside_a_held_block_a_signal_interrupts_at_once(installed):
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10**6):
            pass


def test_an_interrupt_is_found_at_any_depth_of_causes_and_contexts():
    rng = np.random.default_rng(0)
    kinds = [ValueError, SystemError, ImportError, OSError, RuntimeError]
    for _ in range(200):
        depth = int(rng.integers(1, 6))
        chain = [kinds[int(rng.integers(len(kinds)))]("e") for _ in range(depth)]
        interrupted = bool(rng.integers(2))
        if interrupted:
            chain.insert(int(rng.integers(1, depth + 1)), KeyboardInterrupt())
        for outer, inner in zip(chain, chain[1:], strict=False):
            setattr(outer, "__cause__" if rng.integers(2) else "__context__", inner)
        assert interrupts.caused_by_interrupt(chain[0]) == interrupted


def test_a_block_held_on_another_thread_does_not_hold_the_main_threads_interrupt(installed):
    inside, release = threading.Event(), threading.Event()

    def worker():
        with interrupts.held():
            inside.set()
            release.wait(10)

    thread = threading.Thread(target=worker)
    thread.start()
    inside.wait(10)
    try:
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10**6):
                pass
    finally:
        release.set()
        thread.join()
