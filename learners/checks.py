"""Generic checks every learner of the testbed passes; run them on your own learner too.

``check_learner(factory, X, Y)`` runs them all, where ``factory(seed)`` builds a fresh learner and
``X``, ``Y`` are a short stream (rows are samples; ``Y`` a 1-D label array for classifiers or a 2-D
target array for regressors). Each check raises ``AssertionError`` with what went wrong.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .base import OnlineClassifier, OnlineLearner

__all__ = ["check_learner", "check_no_input_mutation", "check_seeded_determinism", "check_checkpoint_roundtrip",
           "check_rejects_bad_input", "predictions_of"]

Factory = Callable[[int], OnlineLearner]


def _feed(learner: OnlineLearner, X: np.ndarray, Y: np.ndarray) -> None:
    for x, y in zip(X, Y):
        learner.learn_one(x, y.item() if isinstance(y, np.ndarray) and y.ndim == 0 else y)


def predictions_of(learner: OnlineLearner, X: np.ndarray) -> list:
    """Predictions (and class probabilities for classifiers) of ``learner`` on every row of ``X``."""
    out: list = []
    for x in X:
        pred = learner.predict_one(x)
        if isinstance(learner, OnlineClassifier):
            proba = learner.predict_proba_one(x)
            out.append((pred, sorted((k, round(float(v), 12)) for k, v in proba.items())))
        else:
            out.append(np.asarray(pred, dtype=float).copy())
    return out


def _same(a: list, b: list) -> bool:
    if len(a) != len(b):
        return False
    for pa, pb in zip(a, b):
        if isinstance(pa, np.ndarray):
            if not np.array_equal(pa, pb):
                return False
        elif pa != pb:
            return False
    return True


def check_no_input_mutation(factory: Factory, X: np.ndarray, Y: np.ndarray) -> None:
    """Learning and predicting leave the caller's arrays unchanged."""
    X_before, Y_before = X.copy(), Y.copy()
    learner = factory(0)
    _feed(learner, X, Y)
    predictions_of(learner, X)
    assert np.array_equal(X, X_before), f"{type(learner).__name__} modified its input x"
    assert np.array_equal(Y, Y_before), f"{type(learner).__name__} modified its target y"


def check_seeded_determinism(factory: Factory, X: np.ndarray, Y: np.ndarray) -> None:
    """The same seed gives identical predictions after the same stream."""
    a, b = factory(7), factory(7)
    _feed(a, X, Y)
    _feed(b, X, Y)
    assert _same(predictions_of(a, X), predictions_of(b, X)), \
        f"{type(a).__name__}: two learners with the same seed disagree"


def check_checkpoint_roundtrip(factory: Factory, X: np.ndarray, Y: np.ndarray) -> None:
    """A learner restored from ``state_dict`` predicts and keeps learning exactly like the original."""
    half = len(X) // 2
    learner = factory(3)
    _feed(learner, X[:half], Y[:half])
    restored = type(learner).from_state(learner.state_dict())
    assert _same(predictions_of(learner, X), predictions_of(restored, X)), \
        f"{type(learner).__name__}: restored checkpoint predicts differently"
    _feed(learner, X[half:], Y[half:])
    _feed(restored, X[half:], Y[half:])
    assert _same(predictions_of(learner, X), predictions_of(restored, X)), \
        f"{type(learner).__name__}: restored checkpoint learns differently"


def _expect_value_error(fn: Callable[[], Any], what: str, name: str) -> None:
    try:
        fn()
    except ValueError as exc:
        assert str(exc), f"{name}: {what} raised ValueError without a message"
        return
    raise AssertionError(f"{name}: {what} was accepted; expected ValueError")


def check_rejects_bad_input(factory: Factory, X: np.ndarray, Y: np.ndarray) -> None:
    """NaN and wrongly shaped samples raise ``ValueError`` before the learner's state changes."""
    learner = factory(0)
    _feed(learner, X[:3], Y[:3])
    name = type(learner).__name__
    before = predictions_of(learner, X)
    x_nan = X[0].astype(float).copy()
    x_nan[0] = np.nan
    _expect_value_error(lambda: learner.learn_one(x_nan, Y[0]), "learn_one with NaN in x", name)
    _expect_value_error(lambda: learner.predict_one(x_nan), "predict_one with NaN in x", name)
    _expect_value_error(lambda: learner.learn_one(X[0][:-1], Y[0]), "learn_one with a short x", name)
    _expect_value_error(lambda: learner.predict_one(np.append(X[0], 1.0)), "predict_one with a long x", name)
    _expect_value_error(lambda: learner.learn_one(X[:2], Y[0]), "learn_one with a 2-D x", name)
    if not isinstance(learner, OnlineClassifier):
        y_nan = np.array(Y[0], dtype=float, copy=True)
        y_nan.flat[0] = np.nan
        _expect_value_error(lambda: learner.learn_one(X[0], y_nan), "learn_one with NaN in y", name)
    assert _same(before, predictions_of(learner, X)), f"{name}: a rejected sample changed the learner"


def check_learner(factory: Factory, X: np.ndarray, Y: np.ndarray) -> None:
    """Run every generic check on learners built by ``factory(seed)`` over the stream ``(X, Y)``."""
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y)
    if len(X) < 6:
        raise ValueError("check_learner needs a stream of at least 6 samples")
    check_no_input_mutation(factory, X, Y)
    check_seeded_determinism(factory, X, Y)
    check_checkpoint_roundtrip(factory, X, Y)
    check_rejects_bad_input(factory, X, Y)
