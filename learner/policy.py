"""A learned linear policy: bias = features @ weights, saved to and loaded from YAML."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from plumbing.inputs import Fields, InputError, as_list, as_mapping, atomic_write_text, finite_number, read_yaml

POLICY_VERSION = 1


@dataclass(frozen=True)
class LinearPolicy:
    domain: str
    feature_names: tuple[str, ...]
    weights: np.ndarray  # (d,) one per feature name
    training: dict = field(default_factory=dict)  # the settings it was trained with, for the record
    name: str = "learned"
    # Weights of pairwise terms the domain's market applies between the tasks it awards (by name;
    # a domain defines what each means). Empty for a bias on per-task features alone.
    interactions: dict[str, float] = field(default_factory=dict)

    def bias(self, features: Any) -> np.ndarray:
        """Bias per task. `features` has `names` and `values` (n_tasks, d), or is a plain matrix."""
        values = getattr(features, "values", features)
        names = getattr(features, "names", None)
        if names is not None and tuple(names) != self.feature_names:
            values = values[:, [list(names).index(n) for n in self.feature_names]]
        return values @ self.weights

    def weights_by_name(self) -> dict[str, float]:
        return {n: float(w) for n, w in zip(self.feature_names, self.weights, strict=True)}

    def to_dict(self) -> dict:
        out = {"version": POLICY_VERSION, "domain": self.domain, "features": list(self.feature_names),
               "weights": [float(w) for w in self.weights]}
        if self.interactions:
            out["interactions"] = {k: float(v) for k, v in self.interactions.items()}
        return out | {"training": self.training}

    def save(self, path: str | Path) -> None:
        atomic_write_text(path, yaml.safe_dump(self.to_dict(), sort_keys=False))

    @staticmethod
    def load(path: str | Path, domain: str, known_features: tuple[str, ...] | None = None,
             known_interactions: tuple[str, ...] = ()) -> LinearPolicy:
        """Load and validate a policy file for `domain`; its features must be among `known_features`,
        its interactions (if any) among `known_interactions`."""
        top = Fields(read_yaml(path), path,
                     known=("version", "domain", "model", "features", "weights", "interactions", "training"))
        top.expect_header(POLICY_VERSION, domain, "policy")
        if top.get("model", str, "linear or boosted", "linear") != "linear":
            raise top.error("model", "expected linear or boosted")
        names = top.get("features", _names, "a non-empty list of distinct feature names")
        weights = top.get("weights", lambda v: np.array([finite_number(x) for x in as_list(v)]),
                          "a list of finite numbers")
        if len(weights) != len(names):
            raise top.error("weights", f"expected {len(names)} weights, one per feature, got {len(weights)}")
        if known_features is not None:
            unknown = [n for n in names if n not in known_features]
            if unknown:
                raise top.error("features", f"expected names among {', '.join(known_features)}; "
                                            f"'{unknown[0]}' is not one")
        interactions = top.get("interactions", _interactions, "a mapping of interaction names to finite numbers", {})
        unknown = [n for n in interactions if n not in known_interactions]
        if unknown:
            known = ", ".join(known_interactions) if known_interactions else "none in this domain"
            raise top.error("interactions", f"expected names among {known}; '{unknown[0]}' is not one")
        training = top.get("training", as_mapping, "a mapping of training settings", {})
        return LinearPolicy(domain, tuple(names), weights, training, name=Path(path).stem, interactions=interactions)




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


__all__ = ["LinearPolicy", "InputError"]
