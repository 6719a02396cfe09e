"""Learning counter-strategies: sequential MMP on standardised features, and the learned player.

Features are standardised over the demonstrations' steps before training (so one step size
suits them all), and the weights are mapped back to the raw features afterwards: a bias of
w·(f − mean)/sd differs from (w/sd)·f by the same amount for every task, so the auction
chooses alike and the policy file stores plain weights on plain features.
"""

from __future__ import annotations

import numpy as np

from learner.boosting import BoostedPolicy, FunctionalMaxMargin, RegressionTree
from learner.mmp import MaxMarginPlanner
from learner.policy import LinearPolicy
from learner.sequential import SequentialExample
from strategy_game.demos import GameDemonstration, feature_path
from strategy_game.features import FEATURE_NAMES, market_allocation

TRAINING = {"regularization": 0.01, "step_size": 0.1, "schedule": "constant", "loss_scale": 1.0}
# LEARCH on the same standardised features: depth-2 trees, a quarter point of bias each.
BOOSTING = {"iterations": 400, "step_size": 0.25, "depth": 2, "min_leaf": 2, "loss_scale": 1.0}


def train(demos: list[GameDemonstration], iterations: int = 500, on_iteration=None, model: str = "boosted",
          **settings) -> tuple[LinearPolicy | BoostedPolicy, MaxMarginPlanner | FunctionalMaxMargin]:
    """LEARCH (boosted, the default) or MMP (linear) on the demonstrated placement paths.
    `iterations` are MMP's (linear); LEARCH's are `BOOSTING`'s.

    Boosted is the default because it generalises better from 16 games: over 40 demonstration
    sets (10 seeds, both opponents, two held-out sets of 1,000 games) it recovered 96% of the
    expert's margin over best tuned on average and at least 90% in 38 of 40, linear 91% and 24
    of 40 (docs/research/learners.md, "The game, robustly")."""
    paths = [feature_path(d) for d in demos]
    flat = np.concatenate([p.reshape(-1, len(FEATURE_NAMES)) for p in paths])
    mean, sd = flat.mean(axis=0), flat.std(axis=0)
    sd[sd < 1e-9] = 1.0
    examples = [SequentialExample((p - mean) / sd, np.array(d.order)) for p, d in zip(paths, demos, strict=True)]
    if model == "boosted":
        chosen = dict(BOOSTING, **settings)
        booster = FunctionalMaxMargin(**chosen).fit(examples, on_iteration=on_iteration)
        training = dict(chosen, model="boosted", examples=len(demos),
                        train_agreement=round(booster.train_agreement_, 4))
        return BoostedPolicy("strategy_game", FEATURE_NAMES, [_raw(t, mean, sd) for t in booster.trees_],
                             training=training), booster
    chosen = dict(TRAINING, **settings)
    planner = MaxMarginPlanner(iterations=iterations, **chosen).fit(examples, on_iteration=on_iteration)
    policy = LinearPolicy("strategy_game", FEATURE_NAMES, planner.weights_ / sd,
                          dict(chosen, iterations=iterations, examples=len(demos),
                               train_agreement=round(planner.train_agreement_, 4)))
    return policy, planner


def _raw(tree: RegressionTree, mean: np.ndarray, sd: np.ndarray) -> RegressionTree:
    """A tree on standardised features as the same tree on raw ones: (x - mean) / sd <= t
    exactly when x <= t * sd + mean (sd > 0)."""
    inner = tree.feature >= 0
    threshold = tree.threshold.copy()
    threshold[inner] = tree.threshold[inner] * sd[tree.feature[inner]] + mean[tree.feature[inner]]
    return RegressionTree(tree.feature, threshold, tree.left, tree.right, tree.value)


class LearnedPlayer:
    """Allocates by the market steered by a learned policy (agents auctioned one at a time)."""

    def __init__(self, policy: LinearPolicy | BoostedPolicy, name: str = "learned") -> None:
        self.policy, self.name = policy, name
        order = [FEATURE_NAMES.index(n) for n in policy.feature_names]
        if isinstance(policy, BoostedPolicy):
            self.bias = lambda features: policy.bias(features[:, order])
        else:
            self.weights = np.zeros(len(FEATURE_NAMES))
            self.weights[order] = policy.weights
            self.bias = self.weights

    def allocate(self, advantages: np.ndarray, n_agents: int, rng=None) -> tuple[np.ndarray, np.ndarray]:
        return market_allocation(self.bias, advantages, n_agents)
