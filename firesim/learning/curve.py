"""`firesim learning-curve`: how value and wins against the default grow with demonstrations.

Points: the first 1, 2, 3 and all 6 bundled scenes, then 12, 24 and 48 demonstrations from the
rollout expert (`firesim demos expert`, one set of 48 whose prefixes are the smaller sets).
Every point's policy plays the same paired trials against the default (a comparison folder
per point, resumable), and carries the bootstrap 95% interval of its mean value.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from firesim.control.episode import SimConfig
from firesim.learning.demos import bundled_path, load_demos, save_demos
from firesim.learning.evaluation import FireTrialSpec, compare
from firesim.learning.expert_demos import expert_demonstrations
from firesim.learning.training import train_policy
from learner.evaluation import file_digest, read_rows, read_settings
from learner.statistics import mean_interval
from plumbing.inputs import InputError, atomic_write_text, locked_folder, strict_json
from plumbing.plots import save_figure

POINTS = ((1, "scenes"), (2, "scenes"), (3, "scenes"), (6, "scenes"), (12, "expert"), (24, "expert"), (48, "expert"))


def learning_curve(out: Path, trials: int = 100, seed: int = 7, expert_seed: int = 1, workers: int | None = None,
                   resume: bool = False, say: Callable[[str], None] = lambda text: None) -> dict:
    """Train and measure every point into `out` (held while it runs; resumable point by point,
    each point's files verified against the digests recorded when they were made)."""
    with locked_folder(out, "learning curve"):
        settings = _open_folder(out, {"trials": trials, "seed": seed, "expert_seed": expert_seed}, resume)
        scenes = load_demos(bundled_path()).demonstrations
        expert_file = out / "expert_demos.yaml"
        if "expert_demos" not in settings:
            say(f"recording {POINTS[-1][0]} expert demonstrations")
            save_demos(expert_demonstrations(POINTS[-1][0], expert_seed, SimConfig()), expert_file)
            settings["expert_demos"] = file_digest(expert_file)
            atomic_write_text(out / "settings.json", strict_json(settings, indent=1))
        _check_digest(expert_file, settings["expert_demos"])
        expert = load_demos(expert_file).demonstrations
        points = [_point(out / f"{source}_{count}", (scenes if source == "scenes" else expert)[:count], source,
                         trials, seed, workers, resume, say) for count, source in POINTS]
        result = {"trials": trials, "seed": seed, "points": points, "picture": str(out / "learning_curve.png")}
        draw(points, trials, out / "learning_curve.png")
        atomic_write_text(out / "learning_curve.json", strict_json(result, indent=1))
    return result


def _open_folder(out: Path, settings: dict, resume: bool) -> dict:
    """The curve's settings, checked against the folder's (a started folder needs --resume and
    its settings.json); returns them with the digests recorded so far."""
    started = [out / f"{source}_{count}" for count, source in POINTS if (out / f"{source}_{count}").exists()]
    if (started or (out / "expert_demos.yaml").exists()) and not resume:
        name = started[0].name + "/" if started else "expert_demos.yaml"
        raise InputError(f"{out} already holds a learning curve ({name}); use --resume to continue it or choose "
                         "another folder")
    before = read_settings(out)
    if resume and before is None and (started or (out / "expert_demos.yaml").exists()):
        raise InputError(f"{out} holds a learning curve but no settings.json: its points cannot be matched to these "
                         "settings; choose another folder")
    if before is not None and {k: before.get(k) for k in settings} != settings:
        raise InputError(f"{out} was started with other settings: resume it with those, or choose another folder")
    settings = dict(before or {}, **settings)
    atomic_write_text(out / "settings.json", strict_json(settings, indent=1))
    return settings


def _point(folder: Path, demonstrations: list, source: str, trials: int, seed: int, workers: int | None,
           resume: bool, say: Callable[[str], None]) -> dict:
    """One point: its demonstrations and policy (made once, then verified), its paired trials."""
    demos, policy, made = folder / "demos.yaml", folder / "policy.yaml", folder / "point.json"
    if made.exists():
        try:
            digests = json.loads(made.read_text(encoding="utf-8"))
            recorded = (digests["demos"], digests["policy"])
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            raise InputError(f"{made}: is not the record of a point; remove {folder.name}/ to make it again") from None
        _check_digest(demos, recorded[0])
        _check_digest(policy, recorded[1])
    else:  # (again) from the start: a policy without its record was never finished
        folder.mkdir(exist_ok=True)
        save_demos(demonstrations, demos)
        train_policy([demos]).policy.save(policy)
        atomic_write_text(made, strict_json({"demos": file_digest(demos), "policy": file_digest(policy)}))
    count = len(demonstrations)
    say(f"{count} demonstrations ({source}): {trials} paired trials against the default")
    summary = compare(FireTrialSpec(str(policy.resolve()), "default"), trials, seed, folder / "compare",
                      workers=workers, resume=resume)
    values = np.array([r["policy"] for r in read_rows(folder / "compare" / "trials.jsonl")])
    return {"demonstrations": count, "source": source, "wins": summary["wins"], "losses": summary["losses"],
            "mean_policy": summary["mean_policy"], "mean_default": summary["mean_baseline"],
            "ci95": mean_interval(values, seed), "difference_ci95": summary["difference_ci95"],
            "p_value": summary["p_value"], "policy": str(policy)}


def _check_digest(path: Path, digest: object) -> None:
    if not path.is_file() or file_digest(path) != digest:
        raise InputError(f"{path}: was changed or removed since it was made; remove its point's folder (or the "
                         "whole curve) to make it again")


def draw(points: list[dict], trials: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (value_axis, wins_axis) = plt.subplots(1, 2, figsize=(10, 4))
    for source, colour in (("scenes", "tab:blue"), ("expert", "tab:orange")):
        mine = [p for p in points if p["source"] == source]
        x = [p["demonstrations"] for p in mine]
        y = [p["mean_policy"] for p in mine]
        low = [p["mean_policy"] - p["ci95"][0] for p in mine]
        high = [p["ci95"][1] - p["mean_policy"] for p in mine]
        label = "bundled scenes" if source == "scenes" else "rollout expert's demonstrations"
        value_axis.errorbar(x, y, yerr=[low, high], marker="o", capsize=3, color=colour, label=label)
        wins_axis.plot(x, [p["wins"] for p in mine], marker="o", color=colour, label=label)
    value_axis.axhline(points[0]["mean_default"], color="grey", linestyle="--", label="default (nearest fire)")
    for axis in (value_axis, wins_axis):
        axis.set_xscale("log", base=2)
        axis.set_xticks([p["demonstrations"] for p in points], [str(p["demonstrations"]) for p in points])
        axis.set_xlabel("demonstrations")
        axis.grid(alpha=0.3)
    value_axis.set_ylabel("mean value remaining (95% interval)")
    wins_axis.set_ylabel(f"wins against the default (of {trials})")
    wins_axis.axhline(trials / 2, color="grey", linestyle=":")
    value_axis.legend(fontsize=8)
    figure.suptitle(f"learning curve: {trials} paired trials per point, the same trials for every point")
    figure.tight_layout()
    save_figure(figure, path)


__all__ = ["POINTS", "learning_curve"]
