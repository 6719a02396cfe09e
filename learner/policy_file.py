"""Policy files: one loader that validates a file once, then builds the model it names.

A policy file is YAML with a header (`version`, `domain`), an optional `model` (linear, the
default, or boosted), the `features` the bias reads, `weights` (required for linear, optional
for boosted: where its functional descent started), `trees` (boosted only), `interactions`
(pairwise terms the domain's market applies, either model) and `training` (the record).
Every field is checked by name; a bad one is an InputError naming the file and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from learner.boosting import BoostedPolicy, RegressionTree
from learner.policy import LinearPolicy
from plumbing.inputs import Fields, as_list, as_mapping, expect_kind, finite_number, read_yaml

POLICY_VERSION = 1
MODELS = ("linear", "boosted")
# Budgets declared up front, refused before any work: a policy is asked for every task at every tick.
MAX_BYTES = 4 * 2**20  # a trained boosted policy of 150 trees is some 50 KB
MAX_TREES = 10_000
MAX_NODES = 500_000  # over all trees
MAX_BIAS = 1e9  # seconds: the largest bias the trees may add up to (a fire is worth 1,000)
FIELDS = ("version", "domain", "model", "features", "weights", "trees", "interactions", "training")


def load_policy(path: str | Path, domain: str, known_features: tuple[str, ...] | None = None,
                known_interactions: tuple[str, ...] = ()) -> LinearPolicy | BoostedPolicy:
    """The policy in `path` for `domain`: its features must be among `known_features` (any, if
    None), its interactions among `known_interactions`."""
    document = read_yaml(path, MAX_BYTES)
    expect_kind(document, path, "policy file", domain)
    top = Fields(document, path, known=FIELDS)
    top.expect_header(POLICY_VERSION, domain, "policy")
    model = top.get("model", _model, "linear or boosted", "linear")
    names = tuple(top.get("features", _names, "a non-empty list of distinct feature names"))
    _check_known(top, "features", names, known_features, "")
    weights = top.get("weights", _numbers, "a list of finite numbers", None if model == "boosted" else ...)
    if weights is not None and len(weights) != len(names):
        raise top.error("weights", f"expected {len(names)} weights, one per feature, got {len(weights)}")
    interactions = top.get("interactions", _interactions, "a mapping of interaction names to finite numbers", {})
    _check_known(top, "interactions", tuple(interactions), known_interactions, "none in this domain")
    training = top.get("training", as_mapping, "a mapping of training settings", {})
    name = Path(path).stem
    if model == "linear":
        if top.has("trees"):
            raise top.error("trees", "expected no trees in a linear policy (model: boosted has trees)")
        return LinearPolicy(domain, names, weights, training, name=name, interactions=interactions)
    specs = top.get("trees", as_list, "a list of trees")
    if len(specs) > MAX_TREES:
        raise top.error("trees", f"expected at most {MAX_TREES:,} trees, got {len(specs):,} (each is asked for every "
                                 "task at every tick)")
    trees = [_tree(top, i, spec, len(names)) for i, spec in enumerate(specs)]
    _check_budget(top, trees)
    return BoostedPolicy(domain, names, trees, weights, training, name=name, interactions=interactions)


def _check_budget(top: Fields, trees: list[RegressionTree]) -> None:
    nodes = sum(len(tree.feature) for tree in trees)
    if nodes > MAX_NODES:
        raise top.error("trees", f"expected at most {MAX_NODES:,} nodes in all, got {nodes:,}")
    reach = sum(float(np.abs(tree.value).max()) for tree in trees)
    if not reach <= MAX_BIAS:
        raise top.error("trees", f"their leaf values add up to {reach:.3g} s of bias, expected at most {MAX_BIAS:g}")


def _check_known(top: Fields, field: str, names: tuple[str, ...], known: tuple[str, ...] | None,
                 none_known: str) -> None:
    if known is None:
        return
    unknown = [n for n in names if n not in known]
    if unknown:
        listed = ", ".join(known) if known else none_known
        raise top.error(field, f"expected names among {listed}; {unknown[0]!r} is not one")


def _tree(top: Fields, index: int, spec: Any, n_features: int) -> RegressionTree:
    try:
        return RegressionTree.from_dict(spec, n_features)
    except (ValueError, TypeError) as exc:
        raise top.error(f"trees[{index}]", f"expected a tree ({exc})") from None


def _model(value: Any) -> str:
    if value not in MODELS:
        raise ValueError("not a model")
    return value


def _numbers(value: Any) -> np.ndarray:
    return np.array([finite_number(x) for x in as_list(value)], dtype=float)


def _interactions(value: Any) -> dict[str, float]:
    mapping = as_mapping(value)
    if not all(isinstance(k, str) for k in mapping):
        raise ValueError("bad names")
    return {k: finite_number(v) for k, v in mapping.items()}


def _names(value: Any) -> list[str]:
    names = as_list(value)
    if not names or not all(isinstance(n, str) for n in names) or len(set(names)) != len(names):
        raise ValueError("bad names")
    return names
