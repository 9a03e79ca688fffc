import numpy as np
import pytest

from learners.kernels import (
    ExpChi2Kernel,
    LinearKernel,
    NormalizedKernel,
    RBFKernel,
    SupportStore,
    check_cue_dims,
    median_gamma,
    split_cues,
)


def test_rbf_matches_hand_computed_values():
    k = RBFKernel(gamma=0.25)
    A = np.array([[0.0, 0.0], [1.0, 2.0]])
    B = np.array([[3.0, 4.0]])
    # ||(0,0)-(3,4)||^2 = 25, ||(1,2)-(3,4)||^2 = 8
    np.testing.assert_allclose(k(A, B)[:, 0], [np.exp(-6.25), np.exp(-2.0)], rtol=1e-14)
    np.testing.assert_allclose(k.row(A[1], B), [np.exp(-2.0)], rtol=1e-14)


def test_exp_chi2_matches_definition_and_empty_bins():
    k = ExpChi2Kernel(gamma=2.0)
    a = np.array([0.5, 0.5, 0.0])
    b = np.array([0.25, 0.25, 0.5])
    # chi2 = 0.25^2/0.75 * 2 + 0.5^2/0.5 = 1/6 + 1/2 (the empty third bin of a is fine, 0/0 bins are 0)
    chi2 = 2 * 0.0625 / 0.75 + 0.5
    np.testing.assert_allclose(k(a[None], b[None])[0, 0], np.exp(-2.0 * chi2), rtol=1e-13)
    np.testing.assert_allclose(k.row(a, np.vstack([b, a])), [np.exp(-2.0 * chi2), 1.0], rtol=1e-13)
    with pytest.raises(ValueError, match="non-negative"):
        k.row(-a, b[None])


def test_normalised_kernels_have_unit_diagonal():
    rng = np.random.default_rng(0)
    X = rng.random((6, 4))
    for k in (RBFKernel(1.3), ExpChi2Kernel(0.7), NormalizedKernel(LinearKernel())):
        assert k.normalized
        np.testing.assert_allclose(np.diag(k(X, X)), 1.0, rtol=1e-12)
        np.testing.assert_allclose(k.diag(X), 1.0)
    assert not LinearKernel().normalized
    # the cosine of (1, 0) and (1, 1) is 1/sqrt(2)
    c = NormalizedKernel(LinearKernel())(np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]]))[0, 0]
    assert c == pytest.approx(2 ** -0.5, rel=1e-14)


def test_support_store_never_evaluates_a_pair_twice():
    rng = np.random.default_rng(1)
    k = RBFKernel(0.5)
    store = SupportStore(k, dim=3, capacity=2)
    X = rng.normal(size=(10, 3))
    expected_pairs = 0
    for i, x in enumerate(X):
        r1 = store.row(x)  # prediction
        r2 = store.row(x)  # learning the same sample: memoised
        assert r1 is r2
        np.testing.assert_allclose(r1, k(x[None], X[:i])[0] if i else np.empty(0), rtol=1e-13)
        expected_pairs += i
        store.add(x)
    assert store.n_kernel_evaluations == expected_pairs
    # a memoised row is extended only by the supports added after it
    store.row(X[0])
    store.add(X[1])
    store.row(X[0])
    assert store.n_kernel_evaluations == expected_pairs + 10 + 1
    np.testing.assert_allclose(store.X, np.vstack([X, X[1]]))


def test_cue_layout_validation_and_split():
    with pytest.raises(ValueError, match="one per cue"):
        check_cue_dims([2, 3], [RBFKernel()], "X")
    with pytest.raises(ValueError, match="positive"):
        check_cue_dims([2, 0], None, "X")
    parts = split_cues(np.arange(5.0), [2, 3])
    assert [p.tolist() for p in parts] == [[0.0, 1.0], [2.0, 3.0, 4.0]]


def test_median_gamma_on_known_distances():
    X = np.array([[0.0], [1.0]])  # the only distinct pair has squared distance 1
    assert median_gamma(X, rng=0) == pytest.approx(1.0)
    H = np.array([[1.0, 0.0], [0.0, 1.0]])  # chi2 = 1 + 1 = 2
    assert median_gamma(H, distance="chi2", rng=0) == pytest.approx(0.5)


@pytest.mark.parametrize("kernel", [RBFKernel(0.3), ExpChi2Kernel(0.5), NormalizedKernel(LinearKernel())])
def test_store_rows_with_kept_support_terms_equal_direct_evaluation(kernel):
    rng = np.random.default_rng(2)
    X = rng.random((20, 6))
    store = SupportStore(kernel, dim=6, capacity=2)  # grows several times
    for x in X:
        store.add(x)
    q = rng.random(6)
    np.testing.assert_allclose(store.row(q), kernel(q[None], X)[0], rtol=1e-12, atol=1e-15)
    store.keep(np.array([3, 5, 7]))
    q2 = rng.random(6)
    np.testing.assert_allclose(store.row(q2), kernel(q2[None], X[[3, 5, 7]])[0], rtol=1e-12, atol=1e-15)


def test_stacked_store_rows_equal_every_cue_kernel_row_bit_for_bit():
    from learners.kernels import StackedSupportStore

    rng = np.random.default_rng(0)
    dims = [4, 6, 9, 3, 5]
    kernels = [ExpChi2Kernel(0.7), RBFKernel(0.3), ExpChi2Kernel(1.5), ExpChi2Kernel(0.2), LinearKernel()]
    stacked = StackedSupportStore(kernels, dims)
    b = np.cumsum([0, *dims])
    data = np.hstack([rng.dirichlet(np.ones(d), size=150) if isinstance(k, ExpChi2Kernel) else rng.normal(size=(150, d))
                      for k, d in zip(kernels, dims)])
    data[5, :4] = 0.0  # an empty histogram: a + b = 0 in some bins
    for x in data[:100]:
        stacked.add(x)
    for q in (data[120], data[5], data[130]):
        for j, (k, row) in enumerate(zip(kernels, stacked.rows(q))):
            np.testing.assert_array_equal(row, k.row(q[b[j]:b[j + 1]], np.ascontiguousarray(data[:100, b[j]:b[j + 1]])))
    # after a replace (OM-ELM's switch keeps different centres per cue) the rows follow the new contents
    picks = [rng.choice(100, size=30, replace=False) for _ in dims]
    stacked.replace([data[p, b[j]:b[j + 1]] for j, p in enumerate(picks)])
    q = data[140]
    for j, (k, row) in enumerate(zip(kernels, stacked.rows(q))):
        np.testing.assert_array_equal(row, k.row(q[b[j]:b[j + 1]], data[picks[j], b[j]:b[j + 1]]))
    bad = q.copy()
    bad[b[2]] = -0.1
    with pytest.raises(ValueError, match="non-negative"):
        stacked.rows(bad)
