import numpy as np
import pytest

from learners.checks import check_learner
from learners.evaluation import progressive_validation
from learners.oselm import OSELM, OSELMEnsemble


def _stream(n, seed, noise=0.3):
    rng = np.random.default_rng(seed)
    y = np.minimum(np.arange(n) * 3 // n, 2)  # classes arrive in order: 0, then 1, then 2
    X = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 1.0], [0.0, 2.0, -1.0]])[y] + noise * rng.normal(size=(n, 3))
    return X, y


def test_recursive_update_equals_batch_ridge_elm():
    X, y = _stream(120, 0)
    net = OSELM(n_hidden=40, C=50.0, n_initial=20, seed=1)
    for x, label in zip(X, y):
        net.learn_one(x, label)
    H = net.hidden(X)
    T = -np.ones((len(X), 3))
    T[np.arange(len(X)), [net.classes_.index(v) for v in y]] = 1.0
    B = np.linalg.solve(np.eye(40) / 50.0 + H.T @ H, H.T @ T)  # batch ridge ELM on the same hidden layer
    np.testing.assert_allclose(net.beta, B, atol=1e-8)
    np.testing.assert_allclose(net.P, np.linalg.inv(np.eye(40) / 50.0 + H.T @ H), atol=1e-8)


def test_initial_block_predicts_the_majority_label():
    net = OSELM(n_hidden=10, n_initial=5, seed=0)
    assert net.predict_one(np.zeros(2)) is None
    for label in ["a", "b", "b"]:
        net.learn_one(np.zeros(2), label)
    assert not net.ready and net.predict_one(np.ones(2)) == "b"
    assert net.predict_proba_one(np.ones(2)) == {"a": pytest.approx(1 / 3), "b": pytest.approx(2 / 3)}


def test_single_network_and_ensemble_pass_generic_checks():
    X, y = _stream(40, 1)
    check_learner(lambda s: OSELM(n_hidden=15, n_initial=8, seed=s), X, y)
    check_learner(lambda s: OSELMEnsemble([2, 1], n_hidden=15, n_initial=8, seed=s), X, y)


def test_ensemble_weights_follow_eq17():
    ens = OSELMEnsemble([1, 1], n_hidden=5, n_initial=3, seed=0)
    ens.mistakes[:] = [3, 0]
    ens.n_samples = 8
    # smoothed errors 4/10 and 1/10: weights proportional to 2.5 and 10
    np.testing.assert_allclose(ens.network_weights(), [0.2, 0.8])


def test_ensemble_trusts_the_informative_cue_and_learns_a_separable_stream():
    rng = np.random.default_rng(2)
    X, y = _stream(450, 3, noise=0.2)
    rng.shuffle(order := np.arange(450))
    X, y = X[order], y[order]
    noise_cue = rng.normal(size=(450, 2))  # an uninformative second cue
    Xc = np.hstack([X, noise_cue])
    ens = OSELMEnsemble([3, 2], n_hidden=60, n_initial=30, seed=0)
    out = progressive_validation(ens, Xc, y)
    assert sum(out["mistakes"][-150:]) == 0
    w = ens.network_weights()
    assert w[0] > 0.85
