"""Sequential examples: one placement at a time along a demonstrated path."""

import numpy as np

from learner.mmp import MaxMarginPlanner
from learner.sequential import SequentialExample


def path_example(rng, w_true, steps=6, tasks=5, d=4):
    features = rng.normal(size=(steps, tasks, d))
    return SequentialExample(features, np.argmax(features @ w_true, axis=1))


def test_a_path_the_weights_already_reproduce_gives_a_zero_subgradient():
    rng = np.random.default_rng(0)
    w = np.array([2.0, -1.0, 0.5, 0.0])
    example = path_example(rng, w)
    scores = example.features @ w
    margin = np.sort(scores, axis=1)[:, -1] - np.sort(scores, axis=1)[:, -2]
    scaled = w / margin.min() * 2.0  # every step wins by more than the loss scale
    found, loss, _ = example.loss_augmented(scaled, loss_scale=1.0)
    np.testing.assert_allclose(found, example.demonstrated_features())
    assert loss == 0.0 and example.agreement(example.predict(scaled)) == 1.0


def test_the_loss_augmented_choice_counts_each_wrong_step_once():
    features = np.zeros((3, 2, 1))
    features[:, 1, 0] = 1.0  # task 1 always scores higher with w = [1]
    example = SequentialExample(features, np.array([0, 0, 1]))
    found, loss, _ = example.loss_augmented(np.array([1.0]), loss_scale=0.5)
    assert loss == 1.0  # steps 0 and 1 go wrong, at 0.5 each
    assert found.tolist() == [3.0]
    assert example.decisions == 3 and example.agreement(np.array([0, 1, 1])) == 2 / 3


def test_mmp_recovers_a_planted_ranking_on_held_out_paths():
    rng = np.random.default_rng(1)
    w_true = np.array([1.5, -2.0, 0.7, 0.0])
    train = [path_example(rng, w_true) for _ in range(40)]
    held_out = [path_example(rng, w_true) for _ in range(40)]
    planner = MaxMarginPlanner(iterations=300, regularization=1e-3, step_size=0.1, schedule="constant").fit(train)
    agreement = np.mean([e.agreement(e.predict(planner.weights_)) for e in held_out])
    assert agreement > 0.9
    cosine = planner.weights_ @ w_true / np.linalg.norm(planner.weights_) / np.linalg.norm(w_true)
    assert cosine > 0.9
