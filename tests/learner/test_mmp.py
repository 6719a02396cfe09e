import numpy as np
import pytest

from learner.examples import AllocationExample, InteractingExample
from learner.mmp import MaxMarginPlanner, example_subgradient
from market import interacting_auction, optimal_assignment, sequential_auction


def planted_scenes(count: int, w_true: np.ndarray, rng: np.random.Generator, n_agents=3, n_tasks=8):
    examples = []
    for _ in range(count):
        base = -rng.uniform(0, 10, size=(n_agents, n_tasks))  # minus a travel time
        features = rng.uniform(0, 1, size=(n_tasks, len(w_true)))
        demonstrated = sequential_auction(base + (features @ w_true)[None, :]).task_of_agent
        examples.append(AllocationExample(base, features, demonstrated))
    return examples


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mmp_recovers_a_planted_policy(seed):
    rng = np.random.default_rng(seed)
    w_true = rng.normal(0, 10, size=5)
    train = planted_scenes(100, w_true, rng)
    held_out = planted_scenes(300, w_true, rng)
    learner = MaxMarginPlanner(iterations=400, regularization=0.0, step_size=4.0, schedule="constant",
                               loss_scale=0.3).fit(train)
    assert MaxMarginPlanner.agreement(held_out, learner.weights_) >= 0.95
    assert learner.train_agreement_ >= 0.95


def test_the_objective_falls_over_training():
    rng = np.random.default_rng(3)
    examples = planted_scenes(20, rng.normal(0, 10, size=4), rng)
    learner = MaxMarginPlanner(iterations=200, step_size=2.0, schedule="constant").fit(examples)
    curve = learner.objective_curve_
    assert curve[-20:].mean() < 0.6 * curve[0]
    assert learner.final_objective_ <= curve[0]


def test_a_demonstration_already_reproduced_with_margin_gives_zero_subgradient():
    base = np.array([[-1.0, -20.0, -30.0], [-25.0, -2.0, -30.0]])
    features = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    example = AllocationExample(base, features, np.array([0, 1]))
    difference, hinge = example_subgradient(example, np.zeros(2), loss_scale=1.0)
    np.testing.assert_array_equal(difference, 0.0)
    assert hinge == 0.0
    learner = MaxMarginPlanner(iterations=10, regularization=0.0).fit([example])
    np.testing.assert_array_equal(learner.weights_, 0.0)


def test_a_violated_demonstration_pushes_weights_towards_it():
    base = np.array([[-1.0, -5.0]])  # the market prefers task 0 (nearer) ...
    features = np.array([[0.0], [1.0]])  # ... the expert took task 1
    example = AllocationExample(base, features, np.array([1]))
    learner = MaxMarginPlanner(iterations=200, regularization=0.0, step_size=2.0).fit([example])
    assert learner.weights_[0] > 4.0
    assert example.agreement(example.predict(learner.weights_)) == 1.0


@pytest.mark.parametrize("schedule", ["constant", "sqrt", "inverse"])
def test_every_step_schedule_learns(schedule):
    rng = np.random.default_rng(7)
    examples = planted_scenes(15, rng.normal(0, 10, size=3), rng)
    learner = MaxMarginPlanner(iterations=150, step_size=2.0, schedule=schedule, regularization=0.05).fit(examples)
    assert learner.train_agreement_ >= 0.85


def test_optimal_inference_is_an_option():
    rng = np.random.default_rng(9)
    w_true = rng.normal(0, 10, size=3)
    examples = []
    for e in planted_scenes(30, w_true, rng):  # demonstrations by the optimal market this time
        demonstrated = optimal_assignment(e.base + (e.features @ w_true)[None, :], fill=True).task_of_agent
        examples.append(AllocationExample(e.base, e.features, demonstrated, inference="optimal"))
    learner = MaxMarginPlanner(iterations=300, step_size=4.0, schedule="constant", loss_scale=0.3,
                               regularization=0.0).fit(examples)
    assert learner.train_agreement_ >= 0.9


def test_bad_settings_are_refused():
    with pytest.raises(ValueError):
        MaxMarginPlanner(schedule="weird")
    with pytest.raises(ValueError):
        MaxMarginPlanner(iterations=0)


def test_task_decisions_ignore_who_serves_a_task():
    base = np.array([[-1.0, -2.0, -9.0], [-2.0, -1.0, -9.0]])
    features = np.eye(3)
    by_task = AllocationExample(base, features, np.array([1, 0]), decision="task")
    by_agent = AllocationExample(base, features, np.array([1, 0]))
    market_choice = by_task.predict(np.zeros(3))  # [0, 1]: the same two tasks, swapped
    assert by_task.agreement(market_choice) == 1.0 and by_agent.agreement(market_choice) == 0.0
    difference, _ = example_subgradient(by_task, np.zeros(3), loss_scale=0.5)
    np.testing.assert_array_equal(difference, 0.0)


def spaced_scenes(count: int, w_true: float, rng: np.random.Generator, n_agents=3, n_tasks=8):
    """Tasks on a line; the demonstrations come from an auction that spaces its awards by w_true."""
    examples = []
    for _ in range(count):
        base = -rng.uniform(0, 10, size=(n_agents, n_tasks))
        position = np.sort(rng.uniform(0, 40, size=n_tasks))
        kernel = np.exp(-np.abs(position[:, None] - position[None, :]) / 5.0)
        np.fill_diagonal(kernel, 0.0)
        features = rng.uniform(0, 1, size=(n_tasks, 1))
        demonstrated = interacting_auction(base + 5.0 * features[:, 0][None, :], w_true * kernel).task_of_agent
        examples.append(InteractingExample(base, features, demonstrated, interaction=kernel))
    return examples


def test_an_interaction_of_zero_teaches_as_a_plain_example():
    rng = np.random.default_rng(4)
    for example in spaced_scenes(10, -8.0, rng):
        plain = AllocationExample(example.base, example.features, example.demonstrated)
        w = rng.normal(0, 5, size=1)
        joint = example.loss_augmented(np.append(w, 0.0), 2.0)
        np.testing.assert_allclose(joint[0][:-1], plain.loss_augmented(w, 2.0)[0])
        assert joint[1:] == pytest.approx(plain.loss_augmented(w, 2.0)[1:])
        np.testing.assert_array_equal(example.predict(np.append(w, 0.0)), plain.predict(w))


def test_mmp_learns_a_planted_spacing():
    rng = np.random.default_rng(5)
    train, held_out = spaced_scenes(80, -8.0, rng), spaced_scenes(200, -8.0, rng)
    learner = MaxMarginPlanner(iterations=400, regularization=0.0, step_size=1.0, schedule="constant",
                               loss_scale=0.3, initial_weights=np.zeros(2)).fit(train)
    assert learner.weights_[-1] < -2.0  # awards spaced apart, as demonstrated
    assert MaxMarginPlanner.agreement(held_out, learner.weights_) >= 0.9


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_interacting_step_gives_numpys_numbers_to_the_bit(seed):
    """`InteractingExample`'s compiled loss-augmented step against the numpy expressions it
    replaces, over examples of every shape it meets: 1-7 agents (more take numpy's way), more or fewer tasks, pairs
    never awarded (-inf), agent and task decisions, unassigned demonstrations, a zero loss."""
    rng = np.random.default_rng(seed)
    for _ in range(60):
        n_agents, n_tasks = int(rng.integers(1, 14)), int(rng.integers(1, 14))
        base = -rng.uniform(0, 10, size=(n_agents, n_tasks)) * 10.0 ** rng.integers(-2, 3)
        base[rng.random(base.shape) < 0.15] = -np.inf
        features = rng.normal(0, 1, size=(n_tasks, int(rng.integers(1, 5)))) * 10.0 ** rng.integers(-3, 4)
        kernel = rng.normal(0, 1, size=(n_tasks, n_tasks))
        kernel = kernel + kernel.T
        np.fill_diagonal(kernel, 0.0)
        demonstrated = rng.integers(-1, n_tasks, size=n_agents)
        decision = "task" if rng.random() < 0.5 else "agent"
        example = InteractingExample(base, features, demonstrated, decision=decision, interaction=kernel)
        for loss_scale in (0.0, 1.0, float(rng.uniform(0.1, 5.0))):
            w = rng.normal(0, 3, size=features.shape[1] + 1)
            fast, slow = example._solved(w, loss_scale), example._solved_by_numpy(w, loss_scale)
            np.testing.assert_array_equal(fast[0], slow[0])
            assert fast[1].tobytes() == slow[1].tobytes() and fast[2:] == slow[2:]


def test_more_agents_than_the_compiled_sums_follow_take_numpys_way():
    rng = np.random.default_rng(9)
    base, features = -rng.uniform(0, 10, size=(14, 16)), rng.normal(size=(16, 2))
    example = InteractingExample(base, features, np.arange(14), interaction=np.zeros((16, 16)))
    plain = AllocationExample(base, features, np.arange(14))
    w = rng.normal(size=2)
    np.testing.assert_array_equal(example.predict(np.append(w, 0.0)), plain.predict(w))
    with pytest.raises(ValueError, match="finite"):
        InteractingExample(np.full((2, 2), np.nan), np.ones((2, 1)), np.zeros(2, dtype=int),
                           interaction=np.zeros((2, 2))).loss_augmented(np.zeros(2))
