import numpy as np
import pytest

from learners.checks import check_learner
from learners.kelm import KernelELM, KernelELMClassifier
from learners.kernels import LinearKernel, RBFKernel


def _stream(n=70, d=4, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    labels = np.minimum(np.arange(n) // (n // 4), 3)  # classes appear one after another
    return X, labels


def _feed(elm, X, labels):
    n_out = 0
    for x, lab in zip(X, labels):
        while lab >= n_out:
            elm.add_output()
            n_out += 1
        elm.scores(x)
        elm.add(x, elm.target(lab))


def _targets(labels, n_classes, neg=-1.0):
    Y = np.full((len(labels), n_classes), neg)
    Y[np.arange(len(labels)), labels] = 1.0
    return Y


@pytest.mark.parametrize("coding, neg", [("pm1", -1.0), ("binary", 0.0)])
def test_incremental_dual_equals_batch_closed_form_eq9(coding, neg):
    X, labels = _stream()
    k, C = RBFKernel(0.4), 5.0
    elm = KernelELM(k, 4, C=C, n_hidden=None, rng=0, coding=coding)
    _feed(elm, X, labels)
    Y = _targets(labels, 4, neg)
    alpha = np.linalg.solve(np.eye(len(X)) / C + k(X, X), Y)  # eq 9
    np.testing.assert_allclose(elm.dual_coef_, alpha, atol=1e-10)
    Xq = np.random.default_rng(5).normal(size=(6, 4))
    np.testing.assert_allclose([elm.scores(q) for q in Xq], k(Xq, X) @ alpha, atol=1e-10)


def test_incremental_primal_equals_batch_ridge_eq7_on_its_hidden_layer():
    X, labels = _stream()
    C = 5.0
    elm = KernelELM(RBFKernel(0.4), 4, C=C, n_hidden=25, rng=3)
    _feed(elm, X, labels)  # switches at the 26th sample; two classes appear after the switch
    assert elm.mode == "primal"
    H = np.array([elm.hidden(x) for x in X])
    Y = _targets(labels, 4)
    B = np.linalg.solve(np.eye(H.shape[1]) / C + H.T @ H, H.T @ Y)  # eq 7 primal form
    np.testing.assert_allclose(elm.beta, B, atol=1e-9)


@pytest.mark.parametrize("layer", ["nystroem", "random"])
def test_primal_scores_are_the_hidden_layer_times_its_output_weights(layer):
    # the Nystroem primal predicts from k(x, A) (T B) without forming h(x); both forms are eq 7's h(x) B
    X, labels = _stream()
    elm = KernelELM(RBFKernel(0.4), 4, C=5.0, n_hidden=25, rng=3, hidden_layer=layer)
    _feed(elm, X, labels)
    Xq = np.random.default_rng(2).normal(size=(8, 4))
    for q in Xq:
        np.testing.assert_allclose(elm.scores(q), elm.hidden(q) @ elm.beta, rtol=0, atol=1e-12)
        row = elm.store.row(q) if layer == "nystroem" else elm.hidden(q)
        np.testing.assert_allclose(elm.scores(q, row), elm.hidden(q) @ elm.beta, rtol=0, atol=1e-12)


def test_dual_and_primal_agree_when_the_hidden_layer_spans_the_kernel():
    # a linear kernel in 4 dimensions is reproduced exactly by hidden neurons centred on >= 4 samples,
    # so the primal (L x L) and the dual (s x s) solutions are the same function
    X, labels = _stream()
    C = 2.0
    dual = KernelELM(LinearKernel(), 4, C=C, n_hidden=None, rng=0)
    primal = KernelELM(LinearKernel(), 4, C=C, n_hidden=8, rng=0)
    _feed(dual, X, labels)
    _feed(primal, X, labels)
    assert dual.mode == "dual" and primal.mode == "primal"
    Xq = np.random.default_rng(9).normal(size=(6, 4))
    np.testing.assert_allclose([primal.scores(q) for q in Xq], [dual.scores(q) for q in Xq], atol=1e-9)
    # and both equal the primal ridge closed form in the input space
    Y = _targets(labels, 4)
    B = np.linalg.solve(np.eye(4) / C + X.T @ X, X.T @ Y)
    np.testing.assert_allclose([dual.scores(q) for q in Xq], Xq @ B, atol=1e-9)


@pytest.mark.parametrize("n_hidden", [16, 17])
def test_nystroem_switch_when_the_store_is_exactly_full(n_hidden):
    # the store starts with 64 slots and doubles; a switch at a power of two must not overrun it
    X, labels = _stream(n=40)
    elm = KernelELM(RBFKernel(0.4), 4, C=5.0, n_hidden=n_hidden, rng=0, hidden_layer="nystroem")
    elm.store = type(elm.store)(elm.kernel, 4, capacity=16)
    _feed(elm, X, labels)
    assert elm.mode == "primal" and elm.store.n == n_hidden and elm.feature_map is None
    centres = elm.store.X
    assert all(np.any(np.all(np.isclose(X, c), axis=1)) for c in centres)  # every centre is a sample


@pytest.mark.parametrize("n_hidden", [16, 17])
def test_random_switch_learns_every_stored_sample_and_drops_them(n_hidden):
    X, labels = _stream(n=40)
    C = 5.0
    elm = KernelELM(RBFKernel(0.4), 4, C=C, n_hidden=n_hidden, rng=0, hidden_layer="random")
    elm.store = type(elm.store)(elm.kernel, 4, capacity=16)
    _feed(elm, X[:n_hidden + 1], labels[:n_hidden + 1])  # the (L+1)-th sample makes the switch
    assert elm.mode == "primal" and elm.store.n == 0 and elm.feature_map.n_out == n_hidden
    H = elm.feature_map(X[:n_hidden + 1])
    Y = _targets(labels[:n_hidden + 1], int(labels[n_hidden]) + 1)
    np.testing.assert_allclose(elm.beta, np.linalg.solve(np.eye(n_hidden) / C + H.T @ H, H.T @ Y), atol=1e-10)
    np.testing.assert_allclose(elm.h_sum, H.sum(axis=0), atol=1e-12)


def test_classifier_generic_checks_and_unseen_class():
    X, labels = _stream(n=30)
    check_learner(lambda s: KernelELMClassifier(RBFKernel(0.5), n_hidden=10, seed=s), X, labels)
    clf = KernelELMClassifier(RBFKernel(0.5), seed=0)
    assert clf.predict_one(X[0]) is None and clf.predict_proba_one(X[0]) == {}
    clf.learn_one(X[0], "a")
    assert clf.predict_one(X[1]) == "a"
    clf.learn_one(X[1], "b")
    proba = clf.predict_proba_one(X[1])
    assert set(proba) == {"a", "b"} and proba["b"] > proba["a"]
    assert sum(proba.values()) == pytest.approx(1.0)


def test_rejects_bad_parameters():
    with pytest.raises(ValueError, match="C must be"):
        KernelELM(RBFKernel(), 2, C=0.0)
    with pytest.raises(ValueError, match="coding"):
        KernelELM(RBFKernel(), 2, coding="onehot")


def test_primal_updates_on_one_triangle_keep_the_full_inverse_and_match_full_matrix_rls():
    # the primal keeps P = (I/C + H^T H)^-1 current on its lower triangle only (dsymv, dsyr); the full
    # matrix it stands for is the batch inverse, and the solution is the full-matrix recursion's
    from learners.kelm import rank1_update_symmetric

    X, labels = _stream(n=90)
    C = 5.0
    elm = KernelELM(RBFKernel(0.4), 4, C=C, n_hidden=25, rng=3)
    _feed(elm, X[:26], labels[:26])  # the 26th sample switches
    assert elm.mode == "primal"
    P, beta = elm.primal_inverse_.copy(), elm.beta.copy()
    assert np.array_equal(P, P.T)
    for x, lab in zip(X[26:], labels[26:]):
        while lab >= elm.n_outputs:
            elm.add_output()
            beta = np.hstack([beta, (-(P @ elm.h_sum))[:, None]])
        h = elm.hidden(x)
        t = elm.target(lab)
        Ph = P @ h
        denom = 1.0 + h @ Ph
        residual = t - h @ beta
        rank1_update_symmetric(P, Ph, -1.0 / denom)
        beta += np.outer(Ph / denom, residual)
        elm.add(x, t)
    H = np.array([elm.hidden(x) for x in X])
    np.testing.assert_allclose(elm.primal_inverse_, np.linalg.inv(np.eye(25) / C + H.T @ H), rtol=0, atol=1e-10)
    np.testing.assert_allclose(elm.primal_inverse_, P, rtol=0, atol=1e-12)
    np.testing.assert_allclose(elm.beta, beta, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n_hidden, layer", [(10, "random"), (10, "nystroem"), (None, "nystroem")])
def test_scores_handed_to_add_give_the_same_solution(n_hidden, layer):
    # OM-ELM hands each cue ELM the scores it computed for the sample: the residual is the same product,
    # bit for bit with the random layer; the Nystroem primal's scores k(x, A) (T B) are h(x) B to rounding
    X, labels = _stream()
    plain = KernelELM(RBFKernel(0.4), 4, n_hidden=n_hidden, rng=3, hidden_layer=layer)
    handed = KernelELM(RBFKernel(0.4), 4, n_hidden=n_hidden, rng=3, hidden_layer=layer)
    for x, lab in zip(X, labels):
        for elm in (plain, handed):
            while lab >= elm.n_outputs:
                elm.add_output()
        plain.add(x, plain.target(lab))
        handed.add(x, handed.target(lab), scores=handed.scores(x))
    assert plain.mode == handed.mode == ("dual" if n_hidden is None else "primal")
    if n_hidden is None:
        np.testing.assert_array_equal(plain.dual_coef_, handed.dual_coef_)
    elif layer == "random":
        np.testing.assert_array_equal(plain.beta, handed.beta)
        np.testing.assert_array_equal(plain.P, handed.P)
    else:
        np.testing.assert_allclose(plain.beta, handed.beta, rtol=0, atol=1e-11)
        np.testing.assert_allclose(plain.P, handed.P, rtol=0, atol=1e-11)


def test_dual_bordered_inverse_is_the_numpy_recursion_bit_for_bit():
    # the rank-one part of the bordered inverse is formed by BLAS into zeros: the same rounded products
    # as numpy's broadcast multiply, so the recursion below (eq 9's inverse grown one sample at a time)
    # is reproduced exactly
    X, labels = _stream(n=60)
    kernel, C = RBFKernel(0.4), 5.0
    elm = KernelELM(kernel, 4, C=C, n_hidden=None, rng=0)
    Ainv = np.zeros((0, 0))
    for i, (x, lab) in enumerate(zip(X, labels)):
        while lab >= elm.n_outputs:
            elm.add_output()
        k = elm.store.row(x)  # the kernel row the ELM uses (the store's own formula)
        np.testing.assert_allclose(k, kernel(x[None, :], X[:i])[0] if i else np.zeros(0), rtol=1e-12)
        u = Ainv @ k
        schur = 1.0 + 1.0 / C - float(k @ u)
        grown = np.empty((i + 1, i + 1))
        grown[:i, :i] = Ainv + u[:, None] * (u / schur)[None, :]
        grown[:i, i] = grown[i, :i] = -u / schur
        grown[i, i] = 1.0 / schur
        Ainv = grown
        elm.add(x, elm.target(lab))
        np.testing.assert_array_equal(elm._Ainv[:i + 1, :i + 1], Ainv)
