"""A nonlinear bias: functional-gradient MMP (LEARCH; Ratliff, Silver & Bagnell 2009).

The bias of a task is a sum of small regression trees over its features. Each iteration the
market solves every example's loss-augmented problem under the current bias; the functional
subgradient is +1 at each demonstrated task and -1 at each task of the loss-augmented
allocation (the two cancel where they agree), a small tree is fitted to those points by least
squares and added, scaled by the step size. The trees are stored as plain data (no pickles: a
policy file is user input and loads through the same validation as a linear one).

Examples are one-shot (`features` (n_tasks, d), `demonstrated` task per agent,
`allocate_with_bias(bias, loss_scale)`, see `learner.examples`) or sequential (`features`
(steps, n_tasks, d) along the demonstrated path, `demonstrated` task per step, see
`learner.sequential`): the bias is a function of one task's features either way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numba import njit

from learner.policy import POLICY_VERSION
from learner.protocol import Features, feature_matrix
from market import UNASSIGNED
from plumbing.inputs import as_list, as_mapping, atomic_write_text, finite_number


@dataclass(frozen=True)
class RegressionTree:
    """A binary tree as arrays: node k splits on `feature[k]` (-1 at a leaf), left when
    x[feature] <= threshold; a leaf outputs `value[k]`. Children come after their parent."""

    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    value: np.ndarray

    def predict(self, x: np.ndarray) -> np.ndarray:
        node = np.zeros(len(x), dtype=np.int64)
        rows = np.arange(len(x))
        while True:
            inner = self.feature[node] >= 0
            if not inner.any():
                return self.value[node]
            at = node[inner]
            go_left = x[rows[inner], self.feature[at]] <= self.threshold[at]
            node[inner] = np.where(go_left, self.left[at], self.right[at])

    def to_dict(self) -> dict:
        return {"feature": self.feature.tolist(), "threshold": [float(t) for t in self.threshold],
                "left": self.left.tolist(), "right": self.right.tolist(), "value": [float(v) for v in self.value]}

    @staticmethod
    def from_dict(value: Any, n_features: int) -> RegressionTree:
        """A tree from its file form, checked: ValueError when it is no well-formed tree."""
        item = as_mapping(value)
        if set(item) != {"feature", "threshold", "left", "right", "value"}:
            raise ValueError("a tree has exactly feature, threshold, left, right and value")
        feature, left, right = (np.array([_whole(v) for v in as_list(item[k])], dtype=np.int64)
                                for k in ("feature", "left", "right"))
        threshold, leaf = (np.array([finite_number(v) for v in as_list(item[k])]) for k in ("threshold", "value"))
        n = len(feature)
        if n == 0 or any(len(a) != n for a in (threshold, left, right, leaf)):
            raise ValueError("a tree's five lists must be non-empty and of one length")
        nodes = np.arange(n)
        inner = feature >= 0
        if (feature >= n_features).any() or (feature < -1).any():
            raise ValueError(f"feature indices must be -1 (leaf) or 0..{n_features - 1}")
        if (inner & ((left <= nodes) | (right <= nodes) | (left >= n) | (right >= n))).any():
            raise ValueError("every split's children must be later nodes of the tree")
        return RegressionTree(feature, threshold, left, right, leaf)


def fit_tree(x: np.ndarray, y: np.ndarray, depth: int = 3, min_leaf: int = 2,
             features: np.ndarray | None = None) -> RegressionTree:
    """The least-squares regression tree of at most `depth` splits from root to leaf, splitting
    on `features` only (default: all)."""
    allowed = np.arange(x.shape[1]) if features is None else np.asarray(features)
    feature, threshold, left, right, value = [], [], [], [], []

    def grow(rows: np.ndarray, level: int) -> int:
        k = len(feature)
        feature.append(-1)
        threshold.append(0.0)
        left.append(-1)
        right.append(-1)
        value.append(float(y[rows].mean()))
        split = _best_split(x[rows], y[rows], min_leaf, allowed) if level < depth else None
        if split is not None:
            j, cut = split
            feature[k], threshold[k], value[k] = j, cut, 0.0
            left[k] = grow(rows[x[rows, j] <= cut], level + 1)
            right[k] = grow(rows[x[rows, j] > cut], level + 1)
        return k

    grow(np.arange(len(y)), 0)
    return RegressionTree(np.array(feature, dtype=np.int64), np.array(threshold), np.array(left, dtype=np.int64),
                          np.array(right, dtype=np.int64), np.array(value))


def _best_split(x: np.ndarray, y: np.ndarray, min_leaf: int, allowed: np.ndarray) -> tuple[int, float] | None:
    """The (feature, threshold) that most reduces the squared error, if any does."""
    n = len(y)
    if n < 2 * min_leaf:
        return None
    best, best_gain = None, 1e-12
    total, total_sq = y.sum(), (y * y).sum()
    base = total_sq - total * total / n
    for j in allowed:
        order = np.argsort(x[:, j], kind="stable")
        xs, ys = x[order, j], y[order]
        sums = np.cumsum(ys)[:-1]
        counts = np.arange(1, n)
        valid = (xs[1:] > xs[:-1]) & (counts >= min_leaf) & (n - counts >= min_leaf)
        if not valid.any():
            continue
        sse = (total_sq - sums**2 / counts - (total - sums) ** 2 / (n - counts))
        gains = np.where(valid, base - sse, -np.inf)
        i = int(np.argmax(gains))
        if gains[i] > best_gain:
            cut = (xs[i] + xs[i + 1]) / 2
            if not xs[i] <= cut < xs[i + 1]:  # neighbours so close that the midpoint rounds onto the upper one
                cut = xs[i]
            best, best_gain = (int(j), float(cut)), gains[i]
    return best


@dataclass
class BoostedPolicy:
    """bias(features) = features @ weights (where the descent started; zero without) + the sum
    of the trees' outputs, in the profits' units."""

    domain: str
    feature_names: tuple[str, ...]
    trees: list[RegressionTree]
    weights: np.ndarray | None = None
    training: dict = field(default_factory=dict)
    name: str = "boosted"
    interactions: dict[str, float] = field(default_factory=dict)  # pairwise terms, as a linear policy's
    # The trees end to end, for the compiled walk, and the trees they were made of.
    _forest_key: tuple = field(default=(), init=False, repr=False, compare=False)
    _forest_arrays: tuple = field(default=(), init=False, repr=False, compare=False)

    def bias(self, features: Features) -> np.ndarray:
        values = feature_matrix(features, self.feature_names)
        total = values @ self.weights if self.weights is not None else np.zeros(len(values))
        if self.trees:
            _add_trees(np.ascontiguousarray(values, dtype=np.float64), *self._forest(), total)
        return total

    def _forest(self) -> tuple[np.ndarray, ...]:
        """The trees end to end (children as absolute nodes), made again when the list changes
        (the trees it was made of are kept, so a new tree never passes for an old one)."""
        trees = tuple(self.trees)
        if len(trees) != len(self._forest_key) or any(a is not b for a, b in zip(trees, self._forest_key, strict=True)):
            starts = np.cumsum([0] + [len(t.feature) for t in trees])[:-1]
            self._forest_arrays = (
                starts.astype(np.int64), np.concatenate([t.feature for t in trees]).astype(np.int64),
                np.concatenate([t.threshold for t in trees]).astype(np.float64),
                np.concatenate([t.left + s for t, s in zip(trees, starts, strict=True)]).astype(np.int64),
                np.concatenate([t.right + s for t, s in zip(trees, starts, strict=True)]).astype(np.int64),
                np.concatenate([t.value for t in trees]).astype(np.float64))
            self._forest_key = trees
        return self._forest_arrays

    def importance(self) -> dict[str, int]:
        """How many splits of the trees use each feature."""
        counts = dict.fromkeys(self.feature_names, 0)
        for tree in self.trees:
            for j in tree.feature[tree.feature >= 0]:
                counts[self.feature_names[j]] += 1
        return counts

    def to_dict(self) -> dict:
        linear = {} if self.weights is None else {"weights": [float(w) for w in self.weights]}
        paired = {"interactions": {k: float(v) for k, v in self.interactions.items()}} if self.interactions else {}
        return {"version": POLICY_VERSION, "domain": self.domain, "model": "boosted",
                "features": list(self.feature_names), **linear, "trees": [t.to_dict() for t in self.trees],
                **paired, "training": self.training}

    def save(self, path: str | Path) -> None:
        atomic_write_text(path, yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None))


class FunctionalMaxMargin:
    """LEARCH, sklearn-style: settings in __init__, `fit(examples)` returns self; `trees_`,
    `agreement_curve_`, `train_agreement_` after fitting."""

    def __init__(self, iterations: int = 150, step_size: float = 10.0, depth: int = 3, min_leaf: int = 2,
                 loss_scale: float = 10.0, features_per_tree: int | None = None, seed: int = 0) -> None:
        if iterations < 1 or step_size <= 0 or depth < 1 or min_leaf < 1 or loss_scale < 0:
            raise ValueError("iterations >= 1, step_size > 0, depth >= 1, min_leaf >= 1 and loss_scale >= 0")
        if features_per_tree is not None and features_per_tree < 1:
            raise ValueError("features_per_tree >= 1")
        self.iterations, self.step_size, self.depth = iterations, step_size, depth
        self.min_leaf, self.loss_scale = min_leaf, loss_scale
        self.features_per_tree, self.seed = features_per_tree, seed

    def fit(self, examples: Sequence[Any], on_iteration: Callable[[int], None] | None = None,
            initial: Callable[[np.ndarray], np.ndarray] | None = None) -> FunctionalMaxMargin:
        """`initial(features) -> bias`: where the functional descent starts (default: zero)."""
        if not examples:
            raise ValueError("LEARCH needs at least one example")
        trees: list[RegressionTree] = []
        rng = np.random.default_rng(self.seed)
        rows = [_rows(e) for e in examples]
        d = rows[0].shape[1]
        biases = [np.zeros(len(r)) if initial is None else np.asarray(initial(r), dtype=float) for r in rows]
        agreement = []
        for t in range(1, self.iterations + 1):
            points, targets = [], []
            for example, features, bias in zip(examples, rows, biases, strict=True):
                gradient = np.zeros(len(bias))
                np.add.at(gradient, _demonstrated_rows(example), 1.0)
                np.add.at(gradient, _chosen_rows(example, bias, self.loss_scale), -1.0)
                moved = gradient != 0
                points.append(features[moved])
                targets.append(gradient[moved])
            x, y = np.concatenate(points), np.concatenate(targets)
            if len(y):  # else every demonstration wins by its margin: nothing to correct
                # A random subset of features per tree (stochastic boosting): else every tree splits
                # on the one feature that best separates the few points, and the bias generalises badly.
                subset = None if self.features_per_tree is None else \
                    rng.choice(d, size=min(self.features_per_tree, d), replace=False)
                tree = fit_tree(x, y, self.depth, self.min_leaf, subset)
                tree = RegressionTree(tree.feature, tree.threshold, tree.left, tree.right, self.step_size * tree.value)
                trees.append(tree)
                biases = [bias + tree.predict(r) for r, bias in zip(rows, biases, strict=True)]
            agreement.append(self._agreement(examples, biases))
            if on_iteration is not None:
                on_iteration(t)
        self.trees_ = trees
        self.agreement_curve_ = np.array(agreement)
        self.train_agreement_ = float(agreement[-1])
        return self

    @staticmethod
    def _agreement(examples: Sequence[Any], biases: list[np.ndarray]) -> float:
        """Fraction of the demonstrated decisions the market makes under these biases."""
        total = sum(e.decisions for e in examples)
        agreed = 0
        for example, bias in zip(examples, biases, strict=True):
            demonstrated, chosen = _demonstrated_rows(example), _chosen_rows(example, bias, 0.0)
            agreed += sum(min(np.count_nonzero(demonstrated == r), np.count_nonzero(chosen == r))
                          for r in np.unique(demonstrated))
        return agreed / total


# How LEARCH sees an example: the rows a bias is given to (a task of a one-shot allocation, or a
# task at one step of a sequential auction), the demonstrated rows, and those the market chooses.

def _rows(example: Any) -> np.ndarray:
    features = example.features
    return features.reshape(-1, features.shape[-1])


def _demonstrated_rows(example: Any) -> np.ndarray:
    demonstrated = np.asarray(example.demonstrated)
    if example.features.ndim == 3:  # sequential: step t's task k is row t * n_tasks + k
        return np.arange(len(demonstrated)) * example.features.shape[1] + demonstrated
    return demonstrated[demonstrated != UNASSIGNED]


def _chosen_rows(example: Any, bias: np.ndarray, loss_scale: float) -> np.ndarray:
    if example.features.ndim == 3:
        steps, n_tasks = example.features.shape[:2]
        scores = bias.reshape(steps, n_tasks) + loss_scale
        scores[np.arange(steps), example.demonstrated] -= loss_scale
        return np.arange(steps) * n_tasks + np.argmax(scores, axis=1)
    chosen = example.allocate_with_bias(bias, loss_scale)
    return chosen[chosen != UNASSIGNED]


def _whole(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not -2**31 <= value < 2**31:
        raise ValueError("expected whole numbers of at most 31 bits")
    return value


@njit(cache=True, nogil=True)
def _add_trees(x, roots, feature, threshold, left, right, value, total):  # pragma: no cover - compiled
    """total[i] += each tree's output at row i, tree after tree (`RegressionTree.predict`'s
    walk, so the sums are the same term by term)."""
    for i in range(x.shape[0]):
        for root in roots:
            node = root
            while feature[node] >= 0:
                node = left[node] if x[i, feature[node]] <= threshold[node] else right[node]
            total[i] += value[node]
