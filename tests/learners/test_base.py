import numpy as np
import pytest

from learners.base import OnlineRegressor, check_array, load_checkpoint, save_checkpoint
from learners.checks import check_learner


class RidgeRLS(OnlineRegressor):
    """A tiny recursive least squares learner used to exercise the generic checks."""

    def __init__(self, seed, n_features=3):
        self.rng = np.random.default_rng(seed)
        self.w = self.rng.normal(size=(n_features, 1)) * 1e-3
        self.P = np.eye(n_features) * 1e3

    def learn_one(self, x, y):
        x, y = self._check_xy(x, y)
        Px = self.P @ x
        k = Px / (1.0 + x @ Px)
        self.w += np.outer(k, y - x @ self.w)
        self.P -= np.outer(k, Px)

    def predict_one(self, x):
        return self._check_x(x) @ self.w


class Mutating(RidgeRLS):
    def learn_one(self, x, y):
        x[0] = 0.0  # the defect the check must catch
        super().learn_one(x, y)


def _stream():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20, 3))
    return X, X @ np.array([[1.0], [2.0], [-1.0]])


def test_generic_checks_pass_on_a_correct_learner():
    X, Y = _stream()
    check_learner(lambda seed: RidgeRLS(seed), X, Y)


def test_generic_checks_catch_input_mutation():
    X, Y = _stream()
    with pytest.raises(AssertionError, match="modified its input"):
        check_learner(lambda seed: Mutating(seed), X, Y)


def test_check_array_names_the_problem():
    with pytest.raises(ValueError, match="x contains 1 non-finite"):
        check_array([1.0, np.nan], "x")
    with pytest.raises(ValueError, match=r"shape \(2,\), expected \(3\)"):
        check_array([1.0, 2.0], "x", shape=(3,))


def test_checkpoint_file_roundtrip(tmp_path):
    X, Y = _stream()
    learner = RidgeRLS(1)
    for x, y in zip(X, Y):
        learner.learn_one(x, y)
    path = save_checkpoint(learner, tmp_path / "ckpt.pkl")
    restored = load_checkpoint(path)
    np.testing.assert_array_equal(restored.predict_one(X[0]), learner.predict_one(X[0]))
    assert not list(tmp_path.glob("*.tmp"))
