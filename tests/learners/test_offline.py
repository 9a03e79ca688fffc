import warnings

import numpy as np
import pytest

from learners.offline import (
    KernelSVM,
    LinearSVM,
    LogisticRegression,
    dictionary_samples,
    select_kernel_parameter,
    stratified_subsample,
    vote_probabilities,
)

CENTRES = np.array([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])


def _blobs(seed, n_per_class=40, std=0.15):
    rng = np.random.default_rng(seed)
    X = np.vstack([rng.normal(c, std, (n_per_class, 3)) for c in CENTRES])
    y = np.repeat([10, 20, 30], n_per_class)
    return X, y


MODELS = [lambda: LinearSVM(), lambda: LogisticRegression(), lambda: KernelSVM("rbf", gamma=0.5),
          lambda: KernelSVM("poly", degree=2), lambda: KernelSVM("linear")]


@pytest.mark.parametrize("make", MODELS, ids=["lsvm", "lr", "rbf", "poly", "ksvm-linear"])
def test_separable_problem_is_classified_perfectly(make):
    X, y = _blobs(0)
    X_test, y_test = _blobs(1)
    model = make().fit(X, y)
    assert model.accuracy(X_test, y_test) == 1.0
    assert np.all(np.sign(model.decision_function(X_test)) == np.where(y_test[:, None] == model.classes_, 1, -1))
    for _k, label in enumerate([10, 20, 30]):
        p = model.object_probabilities(X_test[y_test == label])
        assert sum(p.values()) == pytest.approx(1.0, abs=1e-15)
        assert p == {c: float(c == label) for c in (10, 20, 30)}


def test_logistic_regression_probabilities_sum_to_one_and_match_decision():
    X, y = _blobs(2, std=0.8)  # overlapping: probabilities strictly inside (0, 1)
    lr = LogisticRegression().fit(X, y)
    P = lr.predict_proba(X)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(lr.decision_function(X), np.log(P) - np.log1p(-P), rtol=1e-8, atol=1e-8)


def test_linear_kernel_dual_equals_linear_primal():
    X, y = _blobs(3, n_per_class=30, std=0.9)
    primal = LinearSVM(C=0.5, tol=1e-14, max_iter=5000).fit(X, y)
    dual = KernelSVM("linear", C=0.5, tol=1e-14, max_iter=5000).fit(X, y)
    X_test, _ = _blobs(4, n_per_class=10, std=1.5)
    np.testing.assert_allclose(dual.decision_function(X_test), primal.decision_function(X_test), rtol=1e-4, atol=1e-4)


def test_vote_probabilities_by_hand():
    decision = np.array([[1.0, -1.0, -2.0], [0.5, 0.2, -1.0], [-1.0, 3.0, -1.0], [-1.0, -1.0, -0.5]])
    # ratios of "yes": object 0 in 2/4, object 1 in 2/4, object 2 in 0/4 -> 0.5, 0.5, 0
    np.testing.assert_allclose(vote_probabilities(decision), [0.5, 0.5, 0.0])
    # argmax labels 0, 0, 1, 2
    np.testing.assert_allclose(vote_probabilities(decision, "argmax"), [0.5, 0.25, 0.25])
    with pytest.warns(UserWarning, match="no one-vs-rest classifier"):
        np.testing.assert_allclose(vote_probabilities(-np.abs(decision) - 0.1), [0.5, 0.25, 0.25])


def test_rbf_selected_by_validation_beats_linear_on_rings():
    rng = np.random.default_rng(5)
    radius = np.repeat([1.0, 3.0], 100)
    angle = rng.uniform(0, 2 * np.pi, 200)
    X = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]) + rng.normal(0, 0.1, (200, 2))
    y = np.repeat(["inner", "outer"], 100)
    best, scores = select_kernel_parameter(lambda g: KernelSVM("rbf", gamma=g), [1e-3, 1e-1, 1.0, 10.0], X, y,
                                           seed=0)
    assert set(scores) == {1e-3, 1e-1, 1.0, 10.0} and scores[best] == max(scores.values())
    # a nearly constant kernel (gamma = 0.001 on standardised features) is almost linear: it fails
    assert best != 1e-3 and scores[1e-3] < 0.8 and scores[best] == 1.0
    assert KernelSVM("rbf", gamma=best).fit(X, y).accuracy(X, y) >= 0.98
    assert LinearSVM().fit(X, y).accuracy(X, y) < 0.75


def test_dictionary_samples_and_subsample():
    refs = np.arange(2 * 3 * 2, dtype=float).reshape(2, 3, 2)
    X, y, groups = dictionary_samples(refs, ["a", "b"])
    np.testing.assert_array_equal(X, [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9], [10, 11]])
    assert y.tolist() == ["a"] * 3 + ["b"] * 3 and groups.tolist() == [0, 0, 0, 1, 1, 1]
    labels = np.repeat([0, 1, 2], [50, 30, 5])
    idx = stratified_subsample(labels, 30, 0)
    assert np.bincount(labels[idx]).tolist() == [10, 10, 5]
    assert np.array_equal(idx, np.sort(idx)) and len(np.unique(idx)) == len(idx)
    np.testing.assert_array_equal(stratified_subsample(labels, 100, 0), np.arange(85))


def test_held_out_individual_in_selection():
    # object 0's individuals 0 and 1; the held-out (last) individual is shifted: only gamma=None fits it
    X = np.array([[0.0], [0.1], [5.0], [5.1], [1.0], [1.1]])
    y = np.array([0, 0, 1, 1, 0, 0])
    groups = np.array([0, 0, 1, 1, 2, 2])
    calls = []

    class Recorder:
        def __init__(self, value):
            self.value = value

        def fit(self, X_fit, y_fit):
            calls.append((self.value, X_fit[:, 0].tolist()))
            return self

        def accuracy(self, X_val, y_val):
            return float(self.value == "b")

    best, scores = select_kernel_parameter(Recorder, ["a", "b"], X, y, groups=groups, seed=0)
    assert best == "b" and scores == {"a": 0.0, "b": 1.0}
    # object 0 held out individual 2 (its last); object 1 has one individual: a random half of a pair held out
    trained = calls[0][1]
    assert 1.0 not in trained and 1.1 not in trained and {0.0, 0.1} <= set(trained)
    assert len([v for v in trained if v >= 5.0]) == 1


def test_input_validation():
    X, y = _blobs(0, n_per_class=5)
    for make in (LinearSVM, LogisticRegression, KernelSVM):
        model = make()
        with pytest.raises(ValueError, match="not fitted"):
            model.predict(X)
        bad = X.copy()
        bad[3, 1] = np.nan
        with pytest.raises(ValueError, match="X contains 1 non-finite"):
            model.fit(bad, y)
        with pytest.raises(ValueError, match=r"y has shape \(14,\), expected \(15,\)"):
            model.fit(X, y[:-1])
        with pytest.raises(ValueError, match="at least 2 classes"):
            model.fit(X, np.zeros(15))
        model.fit(X, y)
        with pytest.raises(ValueError, match=r"X has shape \(2, 2\), expected \(any, 3\)"):
            model.decision_function(X[:2, :2])
        with pytest.raises(ValueError, match="C must be a positive number"):
            make(C=0.0)
    with pytest.raises(ValueError, match="kernel must be"):
        KernelSVM("sigmoid")
    with pytest.raises(ValueError, match="gamma must be a positive number"):
        KernelSVM("rbf", gamma=-1.0)
    with pytest.raises(ValueError, match="rule must be"):
        vote_probabilities(np.ones((2, 2)), "mean")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        LinearSVM().fit(X, y).object_probabilities(X)
