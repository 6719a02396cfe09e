"""The game's task features, placement order, the learned market and the tuned family."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from strategy_game.demos import GameDemonstration
from strategy_game.expert import BestResponse
from strategy_game.features import FEATURE_NAMES, market_allocation, placement_order, task_features
from strategy_game.learning import LearnedPlayer, train
from strategy_game.opponents import Blitz
from strategy_game.rules import GameParams, draw_advantages
from strategy_game.strategies import HandStrategy, tune


def column(name):
    return FEATURE_NAMES.index(name)


def test_features_describe_the_allocation_each_task_would_make():
    advantages = np.array([0.2, 0.9, 0.5])
    counts = np.array([0, 2, 0, 1, 0, 0])  # offense per passage, then defense per passage
    f = task_features(advantages, counts, 8)
    assert f.shape == (6, len(FEATURE_NAMES))
    assert f[:, column("constant")].tolist() == [1.0] * 6
    assert f[:3, column("offense")].tolist() == [1, 1, 1] and f[3:, column("defense")].tolist() == [1, 1, 1]
    assert f[0, column("rank_lowest")] == 1 and f[1, column("rank_highest")] == 1 and f[2, column("rank_middle")] == 1
    assert f[1, column("agents_here")] == 3 / 8  # two there already, plus this one
    assert f[0, column("task_empty")] == 1 and f[1, column("task_empty")] == 0
    # placing on defense in passage 0 makes a 2-offense / 2-defense allocation
    assert f[3, column("offense_share")] == 0.5 and f[3, column("defense_share")] == 0.5


def test_placement_order_is_defenders_from_the_weakest_then_offense_from_the_strongest():
    order = placement_order(np.array([1, 3, 0]), np.array([2, 0, 1]), np.array([0.5, 0.9, 0.1]))
    assert order == [5, 3, 3, 1, 1, 1, 0]  # defense passage 2 (weakest), passage 0; offense 1 then 0


def test_the_market_with_planted_weights_places_every_agent_where_they_say():
    weights = np.zeros(len(FEATURE_NAMES))
    weights[column("defense_x_highest")] = 5.0
    offense, defense = market_allocation(weights, np.array([0.1, 0.8, 0.4]), 8)
    assert offense.tolist() == [0, 0, 0] and defense.tolist() == [0, 8, 0]


def test_training_on_expert_games_reproduces_them_and_scores_like_the_expert():
    params = GameParams()
    expert = BestResponse(params)
    rng = np.random.default_rng(4)
    demos = []
    for a in draw_advantages(rng, 16, params):
        o, d = expert.allocate(a, Blitz(), rng)
        demos.append(GameDemonstration(a, o, d, placement_order(o, d, a)))
    policy, planner = train(demos, 300)
    assert planner.train_agreement_ > 0.8
    player = LearnedPlayer(policy)
    held_out = draw_advantages(np.random.default_rng(9), 100, params)
    index = {tuple(row): i for i, row in enumerate(expert.options)}
    learned = np.mean([expert.expected_scores(a, [Blitz().allocate(a, 8, rng)])[
        index[tuple(np.concatenate(player.allocate(a, 8)))]] for a in held_out])
    assert learned > -0.5  # all-out attack scores -8 + ... ; the tuned family -1; the expert ~0.4


def test_tuning_leaves_out_the_opponent_under_test_and_picks_the_best_member():
    best, score = tune(exclude="blitz", games=100)
    assert isinstance(best, HandStrategy)
    also, score_again = tune(exclude="blitz", games=100)
    assert (also, score_again) == (best, score)  # seeded
    # As the README reports: without blitz in the mixture one defender on the weakest passage,
    # the rest on the strongest; without sneaky, everyone attacks the strongest.
    assert (best.defenders, best.defend, best.attack) == (1, "lowest", "highest")
    without_sneaky, other_score = tune(exclude="sneaky", games=100)
    assert (without_sneaky.defenders, without_sneaky.attack) == (0, "highest") and other_score != score


@given(st.lists(st.integers(0, 8), min_size=6, max_size=6), st.permutations(range(6)))
@settings(max_examples=100, deadline=None)
def test_the_spread_of_agents_is_the_exact_variance_whatever_their_order(counts, order):
    from fractions import Fraction

    column = FEATURE_NAMES.index("variance_per_task")
    advantages = np.array([0.2, 0.5, 0.9])
    values = task_features(advantages, np.array(counts), 8)[:, column]
    shuffled = task_features(advantages, np.array(counts)[list(order)], 8)[:, column]
    for k in range(6):
        after = [c + (i == k) for i, c in enumerate(counts)]
        exact = Fraction(6 * sum(c * c for c in after) - sum(after) ** 2, 36 * 8)
        assert values[k] == float(exact)
    assert sorted(values.tolist()) == sorted(shuffled.tolist())
