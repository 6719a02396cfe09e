import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from learner.boosting import BoostedPolicy, FunctionalMaxMargin, RegressionTree, fit_tree
from learner.examples import AllocationExample
from learner.policy import LinearPolicy
from learner.policy_file import load_policy
from plumbing.inputs import InputError


def test_a_tree_finds_the_step_in_the_data():
    x = np.column_stack([np.linspace(0, 1, 50), np.random.default_rng(0).random(50)])
    y = np.where(x[:, 0] > 0.6, 3.0, -1.0)
    tree = fit_tree(x, y, depth=2)
    assert tree.feature[0] == 0 and 0.55 < tree.threshold[0] < 0.65
    assert np.allclose(tree.predict(x), y)


def test_trees_round_trip_through_plain_data():
    rng = np.random.default_rng(1)
    x, y = rng.random((40, 3)), rng.normal(size=40)
    tree = fit_tree(x, y, depth=3)
    again = RegressionTree.from_dict(yaml.safe_load(yaml.safe_dump(tree.to_dict())), 3)
    assert np.array_equal(again.predict(x), tree.predict(x))


@settings(deadline=None, max_examples=200)
@given(st.lists(st.tuples(st.integers(-3, 4), st.integers(-3, 6), st.integers(-3, 6)), min_size=1, max_size=6))
def test_any_tree_arrays_are_a_tree_or_refused(nodes):
    spec = {"feature": [n[0] for n in nodes], "threshold": [0.5] * len(nodes), "left": [n[1] for n in nodes],
            "right": [n[2] for n in nodes], "value": [1.0] * len(nodes)}
    try:
        tree = RegressionTree.from_dict(spec, 3)
    except ValueError:
        return
    assert tree.predict(np.random.default_rng(0).random((5, 3))).shape == (5,)  # and it never loops


def nonlinear_examples(count=30, seed=0):
    """The demonstrated task is the one whose feature sits in a middle band: no linear bias picks it."""
    rng = np.random.default_rng(seed)
    examples = []
    for _ in range(count):
        values = rng.permutation(np.array([0.1, 0.5, 0.9, rng.uniform(0, 0.3), rng.uniform(0.7, 1.0)]))
        features = np.column_stack([values, np.ones(5)])
        base = np.zeros((1, 5))
        demonstrated = np.array([int(np.argmin(np.abs(values - 0.5)))])
        examples.append(AllocationExample(base, features, demonstrated, decision="task"))
    return examples


def test_learch_learns_a_bias_no_linear_one_can():
    examples = nonlinear_examples()
    booster = FunctionalMaxMargin(iterations=60, step_size=1.0, depth=2, loss_scale=1.0).fit(examples)
    assert booster.train_agreement_ == 1.0
    held_out = nonlinear_examples(seed=1)
    policy = BoostedPolicy("toy", ("value", "one"), booster.trees_)
    right = [e.agreement(e.allocate_with_bias(policy.bias(e.features))) for e in held_out]
    assert np.mean(right) == 1.0
    for w in (np.array([1.0, 0.0]), np.array([-1.0, 0.0])):  # a linear bias picks an end, never the middle
        assert np.mean([e.agreement(e.allocate_with_bias(e.features @ w)) for e in held_out]) == 0.0


def test_a_boosted_policy_file_round_trips_and_loads_by_its_model(tmp_path):
    examples = nonlinear_examples()
    booster = FunctionalMaxMargin(iterations=30, step_size=1.0, depth=2, loss_scale=1.0).fit(
        examples, initial=lambda f: f @ np.array([0.2, 0.0]))
    policy = BoostedPolicy("toy", ("value", "one"), booster.trees_, np.array([0.2, 0.0]), {"note": "test"})
    path = tmp_path / "boosted.yaml"
    policy.save(path)
    loaded = load_policy(path, "toy", ("value", "one"))
    assert isinstance(loaded, BoostedPolicy) and loaded.training == {"note": "test"}
    features = np.random.default_rng(3).random((7, 2))
    assert np.array_equal(loaded.bias(features), policy.bias(features))
    linear = tmp_path / "linear.yaml"
    LinearPolicy("toy", ("value",), np.array([2.0])).save(linear)
    assert isinstance(load_policy(linear, "toy"), LinearPolicy)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("model", "forest", "model"), ("trees", "oak", "trees"), ("weights", [1.0], "weights"),
    ("trees", [{"feature": [0], "threshold": [0.0], "left": [-1], "right": [-1]}], r"trees\[0\]"),
    ("features", ["value", "nonsense"], "features"),
])
def test_bad_boosted_files_name_the_file_and_field(tmp_path, field, value, message):
    document = {"version": 1, "domain": "toy", "model": "boosted", "features": ["value", "one"], "trees": []}
    document[field] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(InputError, match=message) as caught:
        load_policy(path, "toy", ("value", "one"))
    assert str(path) in str(caught.value)


def test_candidate_examples_teach_by_regret():
    """Cost-sensitive labels: the best candidate must beat each other by its regret."""
    from learner.examples import CandidateExample
    from learner.mmp import MaxMarginPlanner

    rng = np.random.default_rng(4)
    examples = []
    for _ in range(20):
        features = np.column_stack([rng.random(4), np.ones(4)])  # per task: a quality and a constant
        candidates = np.array([[0], [1], [2], [3]])
        regret = features[:, 0].max() - features[:, 0]  # the better the quality, the less it loses
        examples.append(CandidateExample(np.zeros((1, 4)), features, candidates, regret * 10))
    first = examples[0]
    assert first.agreement(first.demonstrated) == 1.0 and first.decisions == 1
    chosen, loss, _ = first.loss_augmented(np.zeros(2), 1.0)
    assert loss == pytest.approx(first.regret.max())  # with no bias the most costly candidate is the violation
    planner = MaxMarginPlanner(iterations=200, regularization=0.0, step_size=1.0, schedule="constant").fit(examples)
    assert planner.weights_[0] > 0 and planner.train_agreement_ == 1.0


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 30), st.integers(1, 4))
def test_the_compiled_forest_sums_the_trees_as_they_predict(seed, n_trees, depth):
    """`BoostedPolicy.bias` walks its trees in compiled code: the same sums, bit for bit, as
    adding `RegressionTree.predict` tree by tree (ties at thresholds and NaN features included)."""
    rng = np.random.default_rng(seed)
    x = rng.integers(-3, 4, size=(40, 3)).astype(float)  # whole numbers: many rows sit on thresholds
    x[rng.random(x.shape) < 0.05] = np.nan
    trees = [fit_tree(np.nan_to_num(x), rng.normal(size=len(x)), depth=depth) for _ in range(n_trees)]
    policy = BoostedPolicy("test", ("a", "b", "c"), trees, weights=rng.normal(size=3))
    expected = x @ policy.weights
    for tree in trees:
        expected = expected + tree.predict(x)
    np.testing.assert_array_equal(policy.bias(x), expected)
    policy.trees = trees[: max(1, n_trees // 2)]  # the forest follows the list
    expected = x @ policy.weights
    for tree in policy.trees:
        expected = expected + tree.predict(x)
    np.testing.assert_array_equal(policy.bias(x), expected)
