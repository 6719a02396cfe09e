import numpy as np
import pytest
import yaml

from learner.policy import LinearPolicy
from plumbing.inputs import InputError


def test_policies_round_trip_and_bias_by_feature_name(tmp_path):
    policy = LinearPolicy("firesim", ("a", "b"), np.array([2.0, -1.0]), {"iterations": 5})
    path = tmp_path / "p.yaml"
    policy.save(path)
    again = LinearPolicy.load(path, domain="firesim", known_features=("a", "b", "c"))
    np.testing.assert_array_equal(again.weights, policy.weights)
    assert again.training == {"iterations": 5}

    class Features:
        names = ("c", "b", "a")
        values = np.array([[9.0, 1.0, 1.0], [0.0, 0.0, 3.0]])

    np.testing.assert_allclose(again.bias(Features()), [1.0, 6.0])  # only a and b count, by name


@pytest.mark.parametrize("doc, field", [
    ({"version": 1, "domain": "other", "features": ["a"], "weights": [1]}, "domain"),
    ({"version": 1, "domain": "firesim", "features": ["a", "b"], "weights": [1]}, "weights"),
    ({"version": 1, "domain": "firesim", "features": ["a"], "weights": [".nan"]}, "weights"),
    ({"version": 1, "domain": "firesim", "features": ["zzz"], "weights": [1]}, "features"),
    ({"version": 1, "domain": "firesim", "features": ["a", "a"], "weights": [1, 2]}, "features"),
    ({"version": 3, "domain": "firesim", "features": ["a"], "weights": [1]}, "version"),
])
def test_bad_policies_name_file_and_field(tmp_path, doc, field):
    path = tmp_path / "bad.yaml"
    text = yaml.safe_dump(doc).replace("'.nan'", ".nan")
    path.write_text(text)
    with pytest.raises(InputError) as error:
        LinearPolicy.load(path, domain="firesim", known_features=("a", "b"))
    assert str(path) in str(error.value) and field in str(error.value)
