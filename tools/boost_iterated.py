"""LEARCH's trees on top of the bundled `iterated` policy, fitted on the labels of a
`firesim iterate` folder (docs/research/expert_iteration.md, "Trees on the rounds' labels"):

    firesim iterate --rounds 3 --seed 1 --out runs/iterate
    python tools/boost_iterated.py runs/iterate/round_3/demos.yaml boosted.yaml --margin 10 --trees 100
    firesim compare --policy boosted.yaml --baseline iterated --trials 80 --seed 3

The trees start from the iterated policy's bias (its nine weights) and keep its waiting_apart
term at its learned weight: while nothing burns, each example's market spaces its awards by it.
"""

from __future__ import annotations

import argparse

import numpy as np

from firesim.control.names import resolve_policy
from firesim.control.spacing import WAITING_APART, spacing_kernel
from firesim.core.features import FEATURE_NAMES
from firesim.learning.demos import ScenePricer, bundled_path, load_demos
from learner.boosting import BoostedPolicy, FunctionalMaxMargin
from learner.examples import AllocationExample
from market import interacting_auction


class SpacedExample:
    """An example as LEARCH asks of it, its market pricing pairs of awards at a fixed weight."""

    def __init__(self, example: AllocationExample, interaction: np.ndarray, weight: float) -> None:
        self.example, self.pairs = example, weight * interaction
        self.features, self.demonstrated, self.decisions = example.features, example.demonstrated, example.decisions

    def allocate_with_bias(self, bias: np.ndarray, loss_scale: float = 0.0) -> np.ndarray:
        profits = self.example._with_loss(self.example.base + np.asarray(bias, dtype=float)[None, :], loss_scale)
        return interacting_auction(profits, self.pairs).task_of_agent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demos", help="an iterate round's demos.yaml (its labels; the six scenes are added)")
    parser.add_argument("out", help="the boosted policy file to write")
    parser.add_argument("--margin", type=float, default=20.0, help="seconds each demonstration must win by")
    parser.add_argument("--trees", type=int, default=300, help="LEARCH iterations (at most one tree each)")
    parser.add_argument("--step", type=float, default=2.0, help="seconds of bias a tree's leaf adds")
    parser.add_argument("--depth", type=int, default=1)
    parser.add_argument("--features-per-tree", type=int, default=3)
    args = parser.parse_args()
    policy = resolve_policy("iterated")
    weights = np.array([policy.weights_by_name().get(n, 0.0) for n in FEATURE_NAMES])
    spacing = float(policy.interactions.get(WAITING_APART, 0.0))
    pricer, examples = ScenePricer(), []
    for demo in (d for path in (bundled_path(), args.demos) for d in load_demos(path).demonstrations):
        tasks = np.flatnonzero(demo.scene.health > 0)  # the market's tasks, as the pricer orders them
        kernel = (np.zeros((len(tasks), len(tasks))) if demo.scene.burning.any() else
                  spacing_kernel(demo.scene.world)[np.ix_(tasks, tasks)])
        examples.append(SpacedExample(pricer.example(demo), kernel, spacing))
    settings = {"iterations": args.trees, "step_size": args.step, "depth": args.depth, "min_leaf": 1,
                "loss_scale": args.margin, "features_per_tree": args.features_per_tree, "seed": 0}
    linear = FunctionalMaxMargin._agreement(examples, [e.features @ weights for e in examples])
    booster = FunctionalMaxMargin(**settings).fit(examples, initial=lambda features: features @ weights)
    boosted = BoostedPolicy("firesim", FEATURE_NAMES, booster.trees_, weights.copy(),
                            {"boosting": settings, "examples": len(examples), "start": "iterated"},
                            interactions={WAITING_APART: spacing})
    boosted.save(args.out)
    print(f"{len(examples)} examples: agreement {linear:.3f} for iterated, {booster.train_agreement_:.3f} with "
          f"{len(booster.trees_)} trees; written to {args.out}")


if __name__ == "__main__":
    main()
