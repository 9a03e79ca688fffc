"""Extreme inputs give a clear error or a finite result, never NaN; labels must be finite."""

import numpy as np
import pytest

from common import errors
from learners.base import MAX_ABS_INPUT, LearnerError, ScoreClassifier, check_array, check_label
from learners.kernels import RBFKernel
from learners.offline import KernelSVM, LinearSVM, LogisticRegression
from learners.om2 import OM2
from learners.om_elm import OMELM
from learners.omcl import OMCL
from learners.oselm import OSELM


def test_the_magnitude_bound_is_inclusive_and_named():
    check_array([MAX_ABS_INPUT, -MAX_ABS_INPUT], "x")
    with pytest.raises(LearnerError, match=r"x holds 1\.1e\+12, beyond the accepted magnitude 1e\+12"):
        check_array([0.0, -1.1e12], "x")
    assert issubclass(LearnerError, errors.TestbedError) and issubclass(LearnerError, ValueError)


@pytest.mark.parametrize("label", [float("nan"), float("inf"), np.float64("nan"), None, np.array([1, 2]), [1]])
def test_labels_must_be_finite_hashable_scalars(label):
    with pytest.raises(LearnerError, match="label"):
        check_label(label)


def _two_cue(n=30, seed=0):
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 2, n)
    return rng.normal(size=(n, 4)) + y[:, None], y


FACTORIES = {
    "OM-ELM": lambda: OMELM([2, 2], [RBFKernel(1.0), RBFKernel(1.0)], n_hidden=10, seed=0),
    "OM-2": lambda: OM2([2, 2], [RBFKernel(1.0), RBFKernel(1.0)]),
    "OMCL": lambda: OMCL([2, 2], [RBFKernel(1.0), RBFKernel(1.0)]),
    "OS-ELM": lambda: OSELM(n_hidden=20, n_initial=10, seed=0),
}


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_inputs_near_1e200_are_rejected_and_large_ones_stay_finite(name):
    X, y = _two_cue()
    learner = FACTORIES[name]()
    for x, label in zip(X, y):
        learner.learn_one(x, label)
    with pytest.raises(LearnerError, match="beyond the accepted magnitude"):
        learner.predict_proba_one(np.full(4, 1e200))
    with pytest.raises(LearnerError, match="beyond the accepted magnitude"):
        learner.learn_one(np.full(4, 1e200), 0)
    proba = learner.predict_proba_one(np.full(4, 1e11))
    assert np.all(np.isfinite(list(proba.values()))) and sum(proba.values()) == pytest.approx(1.0)


def test_a_score_classifier_whose_scores_degenerate_raises():
    class Broken(ScoreClassifier):
        classes_ = ["a", "b"]

        def decision_function(self, x):
            return np.array([np.nan, 1.0])

    with pytest.raises(LearnerError, match="not finite"):
        Broken().predict_one(np.zeros(2))
    with pytest.raises(LearnerError, match="not finite"):
        Broken().predict_proba_one(np.zeros(2))


@pytest.mark.parametrize("cls", [LinearSVM, LogisticRegression, KernelSVM])
def test_offline_models_reject_nan_labels(cls):
    X, y = _two_cue(20)
    labels = y.astype(float)
    labels[3] = np.nan
    with pytest.raises(LearnerError, match="non-finite label"):
        cls(seed=0).fit(X, labels)
    objects = np.array(["a", "b"] * 10, dtype=object)
    objects[5] = None
    with pytest.raises(LearnerError, match="label"):
        cls(seed=0).fit(X, objects)
