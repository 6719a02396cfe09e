"""The typed seams: Policy and Controller, the conformance check, one award path, one limits table."""

import contextlib
import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firesim.cli.main import build_parser
from firesim.control.conformance import check_controller
from firesim.control.episode import controller_for
from firesim.control.expert import Expert
from firesim.control.market import MarketController, MarketTerms
from firesim.control.planner import PlannerSettings, RolloutPlanner
from firesim.control.protocols import Controller, DefaultPolicy, Policy, weights_of
from firesim.core.limits import LIMITS
from firesim.env import MarketPolicy, parallel_env
from firesim.rl.settings import EnvSettings
from learner import LinearPolicy
from learner.boosting import BoostedPolicy, RegressionTree
from learner.policy_file import load_policy

LINEAR = LinearPolicy("firesim", ("fire", "closest_task", "blurred_health"), np.array([40.0, 250.0, -100.0]))
SPACED = LinearPolicy("firesim", LINEAR.feature_names, LINEAR.weights, interactions={"waiting_apart": -300.0})
STUMP = RegressionTree(np.array([0, -1, -1]), np.array([0.5, 0.0, 0.0]), np.array([1, -1, -1]),
                       np.array([2, -1, -1]), np.array([0.0, -50.0, 80.0]))
BOOSTED = BoostedPolicy("firesim", ("fire",), [STUMP], interactions={"waiting_apart": -200.0})
FAST_PLANNER = PlannerSettings(horizon=20, commit=5, samples=2, swaps=1)


@pytest.mark.parametrize("make", [MarketController, lambda: MarketController(LINEAR), lambda: MarketController(SPACED),
                                  lambda: MarketController(BOOSTED)], ids=["default", "linear", "spaced", "boosted"])
def test_every_market_keeps_the_controller_contract(make):
    check_controller(make)


@pytest.mark.parametrize("make", [Expert, lambda: RolloutPlanner(LINEAR, FAST_PLANNER)], ids=["expert", "planner"])
def test_the_planners_keep_the_controller_contract_one_episode_at_a_time(make):
    check_controller(make, ticks=30, batch=False)


class Shaped(MarketController):
    def decide(self, layout, state, episodes):
        return super().decide(layout, state, episodes)[:, :1]


class Meddling(MarketController):
    def decide(self, layout, state, episodes):
        state.health[:] *= 0.5
        return super().decide(layout, state, episodes)


class Dicey:
    name = "dice"

    def __init__(self) -> None:
        self.rng = np.random.default_rng()

    def decide(self, layout, state, episodes):
        return self.rng.integers(-1, 1, size=(len(episodes), layout.config.n_agents))


@pytest.mark.parametrize(("make", "broken"), [(Shaped, "shape"), (Meddling, "changed the state"),
                                              (Dicey, "decided differently")])
def test_the_conformance_check_names_the_broken_promise(make, broken):
    with pytest.raises(AssertionError, match=broken):
        check_controller(make, ticks=20)


def test_policies_and_controllers_are_told_apart_by_type():
    assert isinstance(DefaultPolicy(), Policy) and isinstance(LINEAR, Policy) and isinstance(BOOSTED, Policy)
    assert isinstance(Expert(), Controller) and not isinstance(Expert(), Policy)
    assert isinstance(controller_for(LINEAR), MarketController) and isinstance(controller_for(None), MarketController)
    expert = Expert()
    assert controller_for(expert) is expert
    with pytest.raises(TypeError, match="policy"):
        controller_for(42)
    assert weights_of(DefaultPolicy()) is None and weights_of(LINEAR)[0] == LINEAR.feature_names


def test_the_env_policy_and_the_market_award_through_the_same_terms():
    for policy in (LINEAR, SPACED, BOOSTED):
        terms = MarketController(policy).terms
        assert (terms.compiled, terms.spacing) == (MarketTerms(policy).compiled, MarketTerms(policy).spacing)
    assert MarketTerms(BOOSTED).spacing == -200.0 and not MarketTerms(BOOSTED).compiled


def test_market_policy_takes_any_controller_by_name(tmp_path):
    LINEAR.save(tmp_path / "learned.yaml")
    env = parallel_env(ticks=25)
    market = MarketPolicy(env, f"planner:{tmp_path / 'learned.yaml'}")
    observations, infos = env.reset(seed=1)
    while env.agents:
        observations, *_ = env.step(market(observations, infos))
    assert market.plans and market.name.startswith("planner:")
    with pytest.raises(TypeError, match="policy"):
        MarketPolicy(env, 42)


def test_a_boosted_policy_keeps_its_interactions_through_its_file(tmp_path):
    BOOSTED.save(tmp_path / "boosted.yaml")
    loaded = load_policy(tmp_path / "boosted.yaml", "firesim", ("fire",), ("waiting_apart",))
    assert isinstance(loaded, BoostedPolicy) and loaded.interactions == {"waiting_apart": -200.0}


# ------------------------------------------------------------------ one table of limits

ENV_SETTINGS = ("agents", "buildings", "ticks")
OPTIONS = {"agents": ["run", "--agents"], "buildings": ["run", "--buildings"], "ticks": ["run", "--ticks"],
           "seed": ["run", "--seed"], "trials": ["compare", "--policy", "default", "--out", "x", "--trials"],
           "iterations": ["train", "--out", "p.yaml", "--iterations"], "rounds": ["iterate", "--out", "x", "--rounds"]}


def outside(name: str):
    limit = LIMITS[name]
    return st.one_of(st.integers(max_value=int(limit.low) - 1), st.integers(min_value=int(limit.high) + 1))


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(ENV_SETTINGS), data=st.data())
def test_env_settings_hold_to_the_table(name, data):
    limit = LIMITS[name]
    inside = data.draw(st.integers(int(limit.low), min(int(limit.high), 10**6)))
    assert getattr(EnvSettings.checked(**{name: inside}), name) == inside
    with pytest.raises(ValueError, match=f"setting {name}: expected a whole number"):
        EnvSettings.checked(**{name: data.draw(outside(name))})


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(sorted(OPTIONS)), data=st.data())
def test_options_hold_to_the_same_table(name, data):
    limit = LIMITS[name]
    value = data.draw(st.integers(int(limit.low), int(limit.high)))
    args = build_parser().parse_args([*OPTIONS[name], str(value)])
    assert vars(args)[name] == value
    err = io.StringIO()
    with pytest.raises(SystemExit), contextlib.redirect_stderr(err):
        build_parser().parse_args([*OPTIONS[name], str(data.draw(outside(name)))])
    assert limit.expected in err.getvalue()


@settings(max_examples=20, deadline=None)
@given(value=outside("ticks"))
def test_an_episode_length_out_of_range_is_named_as_given(value):
    """PettingZoo's max_cycles is the env's ticks: a refusal names the setting the caller used."""
    with pytest.raises(ValueError, match="setting max_cycles: expected a whole number"):
        EnvSettings.checked(max_cycles=value)
    with pytest.raises(ValueError, match="setting ticks: expected a whole number"):
        EnvSettings.checked(ticks=value)
