import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from market import interacting_auction, optimal_assignment, sequential_auction


def profit_matrices(allow_forbidden: bool = True):
    elements = st.floats(-100, 100, allow_nan=False, width=32)
    if allow_forbidden:
        elements = st.one_of(elements, st.just(-np.inf))
    shapes = st.tuples(st.integers(0, 7), st.integers(0, 9))
    return shapes.flatmap(lambda shape: arrays(np.float64, shape, elements=elements))


def assert_valid(profits, assignment, capacity=1):
    tasks = assignment.task_of_agent
    assert tasks.shape == (profits.shape[0],)
    awarded = tasks[tasks >= 0]
    assert (awarded < profits.shape[1]).all()
    counts = np.bincount(awarded, minlength=profits.shape[1])
    assert (counts <= capacity).all()
    for agent, task in assignment.pairs():
        assert np.isfinite(profits[agent, task]), "a -inf pair was awarded"


@given(profit_matrices())
@settings(max_examples=300, deadline=None)
def test_auction_gives_a_valid_maximal_assignment(profits):
    result = sequential_auction(profits)
    assert_valid(profits, result)
    # maximal: no idle agent has a finite profit on a task nobody took
    idle = np.flatnonzero(result.task_of_agent < 0)
    open_tasks = np.setdiff1d(np.arange(profits.shape[1]), result.task_of_agent)
    if idle.size and open_tasks.size:
        assert not np.isfinite(profits[np.ix_(idle, open_tasks)]).any()
    assert result.total_profit == pytest.approx(sum(profits[a, t] for a, t in result.pairs()))


@given(profit_matrices())
@settings(max_examples=300, deadline=None)
def test_auction_never_beats_the_optimum(profits):
    optimum = optimal_assignment(profits)
    assert_valid(profits, optimum)
    assert sequential_auction(profits).total_profit <= optimum.total_profit + 1e-6


@given(st.integers(1, 8), st.integers(0, 6), st.integers(0, 2**32 - 1))
@settings(max_examples=200, deadline=None)
def test_auction_is_optimal_when_each_agent_has_one_dominant_task(n_agents, extra_tasks, seed):
    rng = np.random.default_rng(seed)
    n_tasks = n_agents + extra_tasks
    profits = rng.uniform(0, 1, size=(n_agents, n_tasks))
    favourite = rng.permutation(n_tasks)[:n_agents]
    profits[np.arange(n_agents), favourite] += 10.0
    auction, optimum = sequential_auction(profits), optimal_assignment(profits)
    np.testing.assert_array_equal(auction.task_of_agent, favourite)
    assert auction.total_profit == pytest.approx(optimum.total_profit)


def test_highest_pair_goes_first_and_ties_break_by_lowest_index():
    profits = np.array([[5.0, 5.0], [5.0, 1.0]])
    result = sequential_auction(profits)
    # (0, 0) and (0, 1) and (1, 0) tie at 5: agent 0 takes task 0, then agent 1 is left with task 1
    np.testing.assert_array_equal(result.task_of_agent, [0, 1])
    assert result.total_profit == 6.0


def test_greedy_is_not_optimal_in_general():
    profits = np.array([[10.0, 9.0], [9.0, 0.0]])
    assert sequential_auction(profits).total_profit == 10.0
    assert optimal_assignment(profits).total_profit == 18.0


def test_forbidden_pairs_leave_agents_idle():
    profits = np.array([[1.0, -np.inf], [-np.inf, -np.inf]])
    result = sequential_auction(profits)
    np.testing.assert_array_equal(result.task_of_agent, [0, -1])


def test_capacity_lets_a_task_take_several_agents():
    profits = np.array([[3.0, 1.0], [3.0, 1.0], [3.0, 1.0]])
    result = sequential_auction(profits, capacity=np.array([2, 1]))
    np.testing.assert_array_equal(result.task_of_agent, [0, 0, 1])
    assert_valid(profits, result, capacity=np.array([2, 1]))


def test_negative_profits_are_still_awarded():
    result = sequential_auction(np.array([[-5.0, -2.0]]))
    np.testing.assert_array_equal(result.task_of_agent, [1])


@pytest.mark.parametrize("bad", [np.array([1.0, 2.0]), np.array([[np.nan]]), np.array([[np.inf]])])
def test_bad_matrices_are_refused(bad):
    with pytest.raises(ValueError):
        sequential_auction(bad)


@pytest.mark.parametrize("shape", [(3, 18), (10, 120), (40, 60), (100, 1000)])
@pytest.mark.parametrize("seed", range(3))
def test_both_auction_methods_agree_ties_included(shape, seed):
    from market.auction import _auction_rowwise, _auction_sorted

    rng = np.random.default_rng(seed)
    profits = rng.integers(0, 5, size=shape).astype(float)  # many ties
    profits[rng.random(shape) < 0.1] = -np.inf
    capacity = rng.integers(1, 3, size=shape[1])
    a, b = np.empty(shape[0], np.int64), np.empty(shape[0], np.int64)
    a[:] = b[:] = -1
    total_a = _auction_sorted(profits, capacity.copy(), a)
    total_b = _auction_rowwise(profits, capacity.copy(), b)
    np.testing.assert_array_equal(a, b)
    assert total_a == pytest.approx(total_b)


@given(profit_matrices())
@settings(max_examples=200, deadline=None)
def test_filled_optimum_assigns_as_many_agents_as_any_assignment(profits):
    filled = optimal_assignment(profits, fill=True)
    assert_valid(profits, filled)
    assert filled.n_assigned >= sequential_auction(profits).n_assigned
    free = optimal_assignment(profits)
    assert filled.total_profit <= free.total_profit + 1e-6


@given(profit_matrices())
@settings(max_examples=200, deadline=None)
def test_an_interaction_of_zero_is_the_sequential_auction(profits):
    n_tasks = profits.shape[1]
    with_zero = interacting_auction(profits, np.zeros((n_tasks, n_tasks)))
    plain = sequential_auction(profits)
    np.testing.assert_array_equal(with_zero.task_of_agent, plain.task_of_agent)
    assert with_zero.total_profit == pytest.approx(plain.total_profit)


def test_a_negative_interaction_spreads_the_awards():
    profits = np.array([[10.0, 9.0, 5.0], [10.0, 9.0, 5.0]])  # tasks 0 and 1 side by side, task 2 apart
    apart = np.zeros((3, 3))
    apart[0, 1] = apart[1, 0] = -6.0
    assert sorted(sequential_auction(profits).task_of_agent.tolist()) == [0, 1]
    spread = interacting_auction(profits, apart)
    assert sorted(spread.task_of_agent.tolist()) == [0, 2]
    assert spread.total_profit == pytest.approx(15.0)


@pytest.mark.parametrize("interaction", [np.zeros((2, 2)), np.full((3, 3), np.nan), np.zeros(3)])
def test_bad_interactions_are_refused(interaction):
    with pytest.raises(ValueError, match="interaction"):
        interacting_auction(np.zeros((2, 3)), interaction)
