import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plumbing.inputs import InputError
from strategy_game.expert import BestResponse
from strategy_game.opponents import Blitz, Sneaky, checked_allocation, resolve_opponent
from strategy_game.rules import (
    POOL_PER_GAME,
    GameParams,
    allocations,
    covering_advantages,
    draw_advantages,
    expected_survivors_table,
    offense_chance,
    play,
    survivors,
)


@given(st.integers(0, 8), st.integers(0, 8), st.floats(0.05, 0.95), st.integers(0, 2**31))
@settings(max_examples=200, deadline=None)
def test_a_passage_ends_with_one_side_empty(offense, defense, chance, seed):
    left = survivors(np.array([offense]), np.array([defense]), np.array([chance]), np.random.default_rng(seed))[0]
    assert 0 <= left <= offense
    if defense == 0:
        assert left == offense
    if offense == 0:
        assert left == 0


def test_the_exact_table_matches_simulated_matchups():
    rng = np.random.default_rng(0)
    for chance in (0.2, 0.5, 0.8):
        table = expected_survivors_table(chance, 8)
        for offense, defense in ((8, 3), (4, 4), (2, 6)):
            left = survivors(np.full(40_000, offense), np.full(40_000, defense), np.full(40_000, chance), rng)
            assert left.mean() == pytest.approx(table[offense, defense], abs=0.05)


def test_scores_stay_in_range_and_the_game_is_zero_sum():
    rng = np.random.default_rng(1)
    games = 5000
    advantages = draw_advantages(rng, games)
    options = allocations(8, 3)
    ours = options[rng.integers(len(options), size=games)]
    theirs = options[rng.integers(len(options), size=games)]
    score = play((ours[:, :3], ours[:, 3:]), (theirs[:, :3], theirs[:, 3:]), advantages, np.random.default_rng(2))
    assert score.min() >= -8 and score.max() <= 8
    mirrored = play((theirs[:, :3], theirs[:, 3:]), (ours[:, :3], ours[:, 3:]), advantages, np.random.default_rng(2))
    assert abs(score.mean() + mirrored.mean()) < 0.2  # swapping the teams flips the expected score


def test_allocations_are_all_ways_to_place_eight_agents():
    options = allocations(8, 3)
    assert len(options) == 1287 and (options.sum(axis=1) == 8).all() and len(np.unique(options, axis=0)) == 1287


def test_offense_is_favoured_by_advantage_with_a_defensive_bias():
    chance = offense_chance(np.array([0.0, 0.5, 1.0]))
    assert chance[0] == 0.05 and chance[1] == pytest.approx(0.5 - GameParams().defensive_bias) and chance[2] == 0.925


def test_built_in_opponents_play_as_described():
    rng = np.random.default_rng(0)
    advantages = np.array([0.2, 0.9, 0.5])
    assert [x.tolist() for x in Blitz().allocate(advantages, 8, rng)] == [[0, 8, 0], [0, 0, 0]]
    assert [x.tolist() for x in Sneaky().allocate(advantages, 8, rng)] == [[4, 0, 4], [0, 0, 0]]


def test_a_users_opponent_is_imported_and_checked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_side.py").write_text(
        "import numpy as np\n"
        "class Half:\n"
        "    def allocate(self, advantages, n_agents, rng):\n"
        "        return np.array([n_agents // 2, 0, 0]), np.array([0, 0, n_agents - n_agents // 2])\n"
        "class Greedy:\n"
        "    def allocate(self, advantages, n_agents, rng):\n"
        "        return np.array([9, 0, 0]), np.array([0, 0, 0])\n")
    opponent = resolve_opponent("my_side:Half")
    offense, defense = checked_allocation(opponent, np.array([0.1, 0.2, 0.3]), 8, np.random.default_rng(0))
    assert offense.tolist() == [4, 0, 0] and defense.tolist() == [0, 0, 4]
    with pytest.raises(InputError, match="my_side:Greedy: allocate returned .*placing 8 agents"):
        checked_allocation(resolve_opponent("my_side:Greedy"), np.array([0.1, 0.2, 0.3]), 8,
                           np.random.default_rng(0))
    for bad in ("no_such_module:thing", "my_side:missing", "nonsense"):
        with pytest.raises(InputError, match="MODULE:NAME|cannot import|no callable"):
            resolve_opponent(bad)


@pytest.mark.parametrize("opponent, floor", [(Blitz(), 0.0), (Sneaky(), 2.0)])
def test_the_expert_beats_each_opponent(opponent, floor):
    rng = np.random.default_rng(3)
    expert = BestResponse()
    advantages = draw_advantages(rng, 400)
    ours = np.array([np.concatenate(expert.allocate(a, opponent, rng)) for a in advantages])
    theirs = np.array([np.concatenate(opponent.allocate(a, 8, rng)) for a in advantages])
    score = play((ours[:, :3], ours[:, 3:]), (theirs[:, :3], theirs[:, 3:]), advantages, rng)
    assert score.mean() > floor


def test_the_expert_prices_allocations_exactly():
    rng = np.random.default_rng(5)
    expert = BestResponse()
    for advantages in draw_advantages(rng, 5):
        theirs = Blitz().allocate(advantages, 8, rng)
        values = expert.expected_scores(advantages, [theirs])
        for row in (int(np.argmax(values)), 0, 700):
            ours = expert.options[row]
            n = 20_000
            simulated = play((np.tile(ours[:3], (n, 1)), np.tile(ours[3:], (n, 1))),
                             (np.tile(theirs[0], (n, 1)), np.tile(theirs[1], (n, 1))),
                             np.tile(advantages, (n, 1)), rng)
            assert simulated.mean() == pytest.approx(values[row], abs=0.06)


def test_one_game_with_its_matchups_is_drawn_exactly_as_a_batch_of_one():
    from strategy_game.rules import play_one

    options = allocations(8, 3)
    for seed in range(30):
        rng = np.random.default_rng(seed)
        a = rng.random(3)
        ours, theirs = options[rng.integers(len(options))], options[rng.integers(len(options))]
        ours, theirs = (ours[:3], ours[3:]), (theirs[:3], theirs[3:])
        batch = play((ours[0][None], ours[1][None]), (theirs[0][None], theirs[1][None]), a[None],
                     np.random.default_rng([seed, 1]))[0]
        outcome = play_one(ours, theirs, a, np.random.default_rng([seed, 1]))
        assert outcome.score == batch
        for (team, k), results in outcome.matchups.items():
            attack = (ours, theirs)[team][0][k]
            guard = (theirs, ours)[team][1][k]
            # each matchup removes one agent; the sequence ends when a side is empty
            assert len(results) <= attack + guard - 1 if attack and guard else results == []
            if attack and guard:
                assert sum(results) == guard or len(results) - sum(results) == attack


def test_the_recorded_game_counts_the_score_the_rules_resolved(tmp_path):
    from strategy_game.recording import record_game
    from strategy_game.rules import play_one

    a = np.array([0.3, 0.6, 0.9])
    ours, theirs = (np.array([2, 2, 0]), np.array([0, 0, 4])), (np.array([0, 0, 8]), np.array([0, 0, 0]))
    outcome = play_one(ours, theirs, a, np.random.default_rng(5))
    assert record_game(tmp_path / "g.rrd", a, ours, theirs, outcome, ("us", "them")) == outcome.score


@given(st.integers(1, 40), st.integers(0, 2**31))
@settings(max_examples=40, deadline=None)
def test_covering_games_take_one_game_from_each_level_of_advantage(games, seed):
    chosen = covering_advantages(np.random.default_rng(seed), games)
    pool = draw_advantages(np.random.default_rng(seed), games * POOL_PER_GAME)  # the same stream's pool
    rank = np.argsort(np.argsort(pool.mean(axis=1), kind="stable"), kind="stable")
    rows = [int(np.flatnonzero((pool == game).all(axis=1))[0]) for game in chosen]
    assert chosen.shape == (games, 3) and [rank[r] // POOL_PER_GAME for r in rows] == list(range(games))
    assert np.array_equal(chosen, covering_advantages(np.random.default_rng(seed), games))


def test_sixteen_covering_games_hold_the_extreme_levels_that_random_ones_often_miss():
    def reach(advantages):  # a game of all weak passages, and one of all strong ones?
        level = advantages.mean(axis=1)
        return level.min() < 0.3 and level.max() > 0.7

    assert all(reach(covering_advantages(np.random.default_rng(s), 16)) for s in range(50))
    assert sum(not reach(draw_advantages(np.random.default_rng(s), 16)) for s in range(50)) >= 5
