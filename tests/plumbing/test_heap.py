"""`plumbing.heap`: glibc's thresholds raised while trials run, only where the environment set them."""

import threading

from plumbing import heap


def _recorded(monkeypatch):
    calls = []
    monkeypatch.setattr(heap, "_mallopt", lambda trim, mapped_from: calls.append((trim, mapped_from)))
    monkeypatch.setattr(heap.sys, "platform", "linux")
    return calls


def test_raised_while_inside_and_set_back_after(monkeypatch):
    calls = _recorded(monkeypatch)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")  # as a Dask nanny starts its workers
    with heap.heap_kept():
        assert calls == [(heap.KEPT, heap.MAPPED_FROM)]
        with heap.heap_kept():  # a second trial in the same worker: no change until both have left
            pass
        assert len(calls) == 1
    assert calls[-1] == (65536, 128 * 2**10)


def test_nothing_changes_where_the_environment_asked_nothing(monkeypatch):
    calls = _recorded(monkeypatch)
    for value in (None, "", "lots", str(heap.KEPT), "-5"):
        if value is None:
            monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
        else:
            monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", value)
        with heap.heap_kept():
            pass
    assert calls == []


def test_set_back_when_a_trial_fails_and_across_threads(monkeypatch):
    calls = _recorded(monkeypatch)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    try:
        with heap.heap_kept():
            raise RuntimeError("a trial's bug")
    except RuntimeError:
        pass
    assert calls == [(heap.KEPT, heap.MAPPED_FROM), (65536, 128 * 2**10)] and heap._inside == 0
    inside = threading.Barrier(4)

    def trial():
        with heap.heap_kept():
            inside.wait()

    threads = [threading.Thread(target=trial) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert heap._inside == 0 and calls[-1] == (65536, 128 * 2**10) and len(calls) == 4

