"""`threads.run_all`: every job's result in order, on the crew or the pool, whatever fails."""

import threading
import time

import pytest

from firesim.core import threads


@pytest.fixture(autouse=True)
def four_threads(monkeypatch):
    """A crew of three helpers, whatever the machine's cores (the tests' jobs are Python)."""
    monkeypatch.setattr(threads, "THREADS", 4)
    monkeypatch.setattr(threads, "_CREW", None)


def _square(x, pause=0.0):
    time.sleep(pause)
    return x * x


def test_results_come_in_order_and_run_on_several_threads():
    seen = set()

    def where(x):
        seen.add(threading.get_ident())
        time.sleep(0.01)
        return x

    for count in range(1, 7):  # up to the crew's size, and more (the pool's)
        assert threads.run_all(_square, [(k,) for k in range(count)]) == [k * k for k in range(count)]
    assert threads.run_all(where, [(k,) for k in range(4)]) == [0, 1, 2, 3]
    assert len(seen) == 4


def test_a_helpers_error_is_raised_and_the_crew_stays():
    crew = threads._crew()

    def fails_on_two(x):
        if x == 2:
            raise ValueError("two")
        return x

    with pytest.raises(ValueError, match="two"):
        threads.run_all(fails_on_two, [(0,), (1,), (2,)])
    assert threads._crew() is crew and not crew.busy.locked()
    assert threads.run_all(_square, [(3,), (4,)]) == [9, 16]


def test_the_callers_error_gives_the_crew_up_and_the_next_call_makes_another():
    crew = threads._crew()

    def fails_first(x, pause):
        if x == 0:
            raise KeyboardInterrupt
        time.sleep(pause)
        return x

    with pytest.raises(KeyboardInterrupt):
        threads.run_all(fails_first, [(0, 0.0), (1, 0.2)])  # the helper still at work when the caller fails
    assert threads._crew() is not crew
    assert threads.run_all(_square, [(5,), (6,), (7,)]) == [25, 36, 49]


def test_calls_from_several_threads_at_once_all_get_their_results():
    results, errors = {}, []

    def caller(base):
        try:
            for k in range(30):
                results[(base, k)] = threads.run_all(_square, [(base + k + j,) for j in range(1 + k % 4)])
        except BaseException as error:  # noqa: BLE001 - reported below
            errors.append(error)

    callers = [threading.Thread(target=caller, args=(100 * b,)) for b in range(4)]
    for t in callers:
        t.start()
    for t in callers:
        t.join(timeout=60)
    assert not errors and not any(t.is_alive() for t in callers)
    for (base, k), got in results.items():
        assert got == [(base + k + j) ** 2 for j in range(1 + k % 4)]


def test_a_job_on_the_crew_may_call_run_all_itself():
    """A crew's job that calls `run_all` finds the crew busy and takes the pool."""
    def nested(x):
        return sum(threads.run_all(_square, [(x,), (x + 1,)]))

    assert threads.run_all(nested, [(1,), (3,), (5,)]) == [1 + 4, 9 + 16, 25 + 36]


def test_a_crew_made_for_fewer_threads_leaves_the_rest_to_the_pool(monkeypatch):
    """`THREADS` raised after the crew was made (a test's monkeypatch): more jobs than helpers."""
    crew = threads._crew()
    monkeypatch.setattr(threads, "THREADS", 8)
    assert threads.run_all(_square, [(k,) for k in range(8)]) == [k * k for k in range(8)]
    assert threads._crew() is crew
