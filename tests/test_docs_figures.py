"""The stable figures the docs state are the ones the commands beside them print: the demo's
table, Table I of the game, the fire model's calibration. A change that moves one fails here,
so the docs are updated with it."""

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def readme_row(label: str) -> str:
    row = next(line for line in README.splitlines() if line.startswith(f"| {label} |"))
    return row.split("|")[3]


def test_the_front_pages_demo_table_is_what_firesim_demo_prints(tmp_path):
    from firesim.learning.experiments import paper_demo

    demo = paper_demo(tmp_path, trials=100, ticks=500, seed=2010, workers=2)
    summary, iterated = demo.summary, demo.iterated
    assert f"**{iterated['wins']}** (loses {iterated['losses']})" in readme_row("iterated beats default (same trials)")
    assert f"**{iterated['mean_policy']:.0%}**" in readme_row("mean value remaining, iterated")
    assert f"**{summary['wins']}** (loses {summary['losses']})" in readme_row("learned beats default")
    assert f"**{summary['mean_policy']:.0%}**" in readme_row("mean value remaining, learned")
    assert f"**{summary['mean_baseline']:.0%}**" in readme_row("mean value remaining, default")
    assert f"**{100 * (summary['mean_policy'] - summary['mean_baseline']):.1f} points**" in readme_row("mean gap")
    assert f"**{summary['p_value']:.1g}**" in readme_row("Wilcoxon signed-rank p")


def test_table_one_on_the_front_page_is_what_strategy_game_demo_prints(tmp_path):
    from strategy_game.experiments import table_one

    gains = {summary["opponent"]: summary["learned_vs_best_tuned"]["mean_difference"]
             for summary, _ in table_one(tmp_path, 2010)}
    for opponent, gain in gains.items():
        assert re.search(rf"\+{gain:.2f}\s+points a game against \*{opponent}\*|\+{gain:.2f} against \*{opponent}\*",
                         README.replace("\n", " ")), (opponent, gain)


def test_the_calibration_in_the_world_guide_is_what_tools_calibrate_prints():
    from firesim.learning.calibration import cluster_vs_isolated, default_mean

    world = (ROOT / "docs" / "guide" / "world.md").read_text()
    assert f"**{100 * default_mean():.1f}%**" in world
    ratio = cluster_vs_isolated()
    assert f"**{ratio.ratio:.1f}×**" in world and np.isfinite(ratio.ratio)
