"""Experiments built from the parts: the paper's demonstration (train on the six scenes,
paired trials against the default, the most telling trial recorded side by side)."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from firesim.learning.evaluation import FireTrialSpec, compare, record_trial
from firesim.learning.training import TrainedPolicy, train_policy
from learner.evaluation import read_rows, trial_seeds

# Duvallet & Stentz (IROS 2010), fire domain: 100 trials, learned from six demonstrations.
PAPER = {"trials": 100, "wins": 63, "mean_policy": 0.64, "mean_baseline": 0.53, "p_value": 5e-6}


@dataclass(frozen=True)
class PaperDemo:
    trained: TrainedPolicy
    policy_path: Path
    folder: Path  # trials.jsonl, summary.json, histogram.png, learned.yaml; iterated/: the bundled iterated policy's
    summary: dict
    telling: dict  # the row of the trial where learning made the most difference
    recording: Path
    iterated: dict | None = None  # the summary of `iterated` against the default on the same trials


ITERATED = "iterated"  # the bundled policy of three rounds of expert iteration (firesim.control.names)


def paper_demo(out: Path, trials: int = 100, ticks: int = 500, seed: int = 2010, workers: int | None = None,
               on_trained: Callable[[TrainedPolicy, Path], None] | None = None,
               on_row: Callable[[int], None] | None = None, iterated: bool = True) -> PaperDemo:
    """Train on the six bundled scenes, compare with the default over paired trials (and the
    bundled iterated policy on the same trials), record the most telling trial side by side.
    Writes `out/firesim_demo/` and `out/firesim_demo.rrd`."""
    folder = out / "firesim_demo"
    if folder.exists():
        shutil.rmtree(folder)  # the demo's own output from an earlier run
    folder.mkdir(parents=True)
    trained = train_policy(iterations=500)
    policy_path = folder / "learned.yaml"
    trained.policy.save(policy_path)
    if on_trained is not None:
        on_trained(trained, policy_path)
    spec = FireTrialSpec(str(policy_path.resolve()), "default", ticks)
    summary = compare(spec, trials, seed, folder, workers=workers, on_row=on_row)
    third = None
    if iterated:
        third = compare(FireTrialSpec(ITERATED, "default", ticks), trials, seed, folder / ITERATED, workers=workers,
                        on_row=on_row)
    telling = max(read_rows(folder / "trials.jsonl"), key=lambda r: r["policy"] - r["baseline"])
    recording = out / "firesim_demo.rrd"
    record_trial(spec, telling["trial"], trial_seeds(seed, trials)[telling["trial"]], recording,
                 also=(ITERATED,) if iterated else ())
    return PaperDemo(trained, policy_path, folder, summary, telling, recording, third)


def paper_table(summary: dict, iterated: dict | None = None) -> list[tuple[str, str, str]]:
    """Rows (measure, paper, this run) of the paper's fire-domain result beside ours, and the
    bundled iterated policy's on the same trials (which the paper did not have)."""
    gap = summary["mean_policy"] - summary["mean_baseline"]
    rows = [
        ("", "paper (IROS 2010)", "this run"),
        ("trials", str(PAPER["trials"]), str(summary["trials"])),
        ("learned beats default", str(PAPER["wins"]), str(summary["wins"])),
        ("learned loses", "-", str(summary["losses"])),
        ("mean value remaining, learned", f"{PAPER['mean_policy']:.0%}", f"{summary['mean_policy']:.0%}"),
        ("mean value remaining, default", f"{PAPER['mean_baseline']:.0%}", f"{summary['mean_baseline']:.0%}"),
        ("mean gap (points)", f"{100 * (PAPER['mean_policy'] - PAPER['mean_baseline']):.0f}", f"{100 * gap:.1f}"),
        ("Wilcoxon p", f"{PAPER['p_value']:.0e}".replace("e-0", "e-"), f"{summary['p_value']:.1g}"),
    ]
    if iterated is not None:
        rows += [
            ("iterated beats default", "-", f"{iterated['wins']} (loses {iterated['losses']})"),
            ("mean value remaining, iterated", "-", f"{iterated['mean_policy']:.0%}"),
            ("iterated's gap (points)", "-", f"{100 * (iterated['mean_policy'] - iterated['mean_baseline']):.1f}"),
        ]
    return rows
