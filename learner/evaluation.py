"""Paired trials, run locally in a process pool or on Dask, written as they finish (DESIGN §7).

Trial i of a comparison gets its own seed from `numpy.random.SeedSequence(seed).spawn`, and
both policies of the trial run with it, so the difference is the policy's. A domain supplies
a picklable `trial(index, seed, spec) -> row` function; every finished row is appended to
`trials.jsonl` at once, so an interrupted batch loses nothing and `resume` runs only the
missing trials. The rows do not depend on the executor or the number of workers.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from learner.inputs import InputError, atomic_write_text, strict_json

TrialFunction = Callable[[int, int, Any], dict]


def trial_seeds(seed: int, trials: int) -> list[int]:
    """One seed per trial, each usable on its own (e.g. `firesim run --seed S` replays trial i)."""
    children = np.random.SeedSequence(seed).spawn(trials)
    return [int(child.generate_state(1, dtype=np.uint32)[0]) for child in children]


def read_rows(path: Path) -> list[dict]:
    """The complete rows of a trials file; a line torn by an interruption is dropped."""
    rows = []
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and isinstance(row.get("trial"), int):
                rows.append(row)
    return rows


class TrialLog:
    """trials.jsonl plus settings.json in an output folder, appended row by row."""

    def __init__(self, folder: Path, settings: dict, resume: bool) -> None:
        self.folder, self.path = folder, folder / "trials.jsonl"
        settings_path = folder / "settings.json"
        if self.path.exists() and not resume:
            raise InputError(f"--out: {folder} already holds trials.jsonl; use --resume to continue it "
                             "or choose another folder")
        if resume and settings_path.exists():
            before = json.loads(settings_path.read_text())
            if before != settings:
                changed = sorted(k for k in set(before) | set(settings) if before.get(k) != settings.get(k))
                raise InputError(f"--resume: {folder} was started with other settings ({', '.join(changed)})")
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(settings_path, strict_json(settings, indent=1))
        rows = {row["trial"]: row for row in read_rows(self.path)}
        self.rows = dict(sorted(rows.items()))
        atomic_write_text(self.path, "".join(strict_json(r) + "\n" for r in self.rows.values()))  # drop torn lines
        self._handle = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()

    def add(self, row: dict) -> None:
        self.rows[row["trial"]] = row
        self._handle.write(strict_json(row) + "\n")
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def close(self) -> None:
        self._handle.close()


def run_trials(trial: TrialFunction, spec: Any, seeds: list[int], missing: list[int], executor: str = "local",
               workers: int | None = None, scheduler: str | None = None) -> Iterator[dict]:
    """Yield the rows of the `missing` trials as they finish."""
    if not missing:
        return
    if executor == "dask":
        yield from _run_dask(trial, spec, seeds, missing, workers, scheduler)
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(missing) == 1:
        for index in missing:
            yield trial(index, seeds[index], spec)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=min(workers, len(missing))) as pool:
        futures = [pool.submit(trial, index, seeds[index], spec) for index in missing]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()


def _run_dask(trial: TrialFunction, spec: Any, seeds: list[int], missing: list[int], workers: int | None,
              scheduler: str | None) -> Iterator[dict]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError("--executor dask: dask.distributed is not installed (pip install 'dask[distributed]')") \
            from None
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise InputError(f"--scheduler: cannot reach {scheduler} ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(trial, index, seeds[index], spec, pure=False) for index in missing]
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_histogram(path: Path, policy: np.ndarray, baseline: np.ndarray, policy_name: str, baseline_name: str,
                    xlabel: str, title: str) -> None:
    """The two distributions of scores, as the paper's Figure 5 (matplotlib, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    low = min(policy.min(), baseline.min())
    high = max(policy.max(), baseline.max())
    bins = np.linspace(low, high, 21) if high > low else 10
    ax.hist(baseline, bins=bins, alpha=0.6, label=f"{baseline_name} (mean {baseline.mean():.3f})", color="#9e9e9e")
    ax.hist(policy, bins=bins, alpha=0.6, label=f"{policy_name} (mean {policy.mean():.3f})", color="#ef6c00")
    ax.axvline(baseline.mean(), color="#616161", linestyle="--")
    ax.axvline(policy.mean(), color="#e65100", linestyle="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("trials")
    ax.set_title(title, fontsize=10)
    ax.legend()
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, path)
