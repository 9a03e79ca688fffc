import numpy as np
import pytest

from learners.kernels import ExpChi2Kernel, LinearKernel, NormalizedKernel, RBFKernel, chi2_distance
from learners.random_features import AdditiveChi2Map, feature_map


def _histograms(n, d, seed):
    rng = np.random.default_rng(seed)
    H = rng.dirichlet(np.full(d, 0.5), size=n)
    H[H < 0.01] = 0.0  # empty bins, as in real histograms
    return H / H.sum(axis=1, keepdims=True)


def test_additive_chi2_map_reproduces_the_chi2_distance():
    A, B = _histograms(60, 36, 0), _histograms(50, 36, 1)
    psi = AdditiveChi2Map(36)
    PA, PB = psi(A), psi(B)
    np.testing.assert_allclose((PA ** 2).sum(axis=1), A.sum(axis=1), rtol=1e-2)  # ||psi(x)||^2 ~ sum(x)
    D = (PA ** 2).sum(1)[:, None] + (PB ** 2).sum(1)[None, :] - 2.0 * PA @ PB.T
    err = np.abs(D - chi2_distance(A, B))
    assert err.max() < 1.5e-2 and np.median(err / chi2_distance(A, B)) < 5e-3
    np.testing.assert_array_equal(psi(A[3]), PA[3])  # one sample or a matrix of them
    with pytest.raises(ValueError, match="non-negative"):
        psi(-A[:1])


@pytest.mark.parametrize("kernel, data", [
    (RBFKernel(0.3), lambda: np.random.default_rng(2).normal(size=(40, 5))),
    (ExpChi2Kernel(1.5), lambda: _histograms(40, 16, 3)),
    (NormalizedKernel(LinearKernel()), lambda: np.random.default_rng(4).normal(size=(40, 80)) + 1.0),
])
def test_inner_products_approximate_the_kernel_and_the_error_shrinks_with_L(kernel, data):
    X = data()
    K = kernel(X, X)
    errors = []
    for L in (50, 20000):
        h = feature_map(kernel, X.shape[1], L, rng=7)
        H = h(X)
        errors.append(float(np.abs(H @ H.T - K).max()))
    assert errors[1] < 0.05 < errors[0]  # a Monte Carlo error of order 1/sqrt(L)


def test_linear_kernel_is_reproduced_exactly_when_L_covers_the_dimension():
    X = np.random.default_rng(5).normal(size=(20, 4))
    h = feature_map(LinearKernel(), 4, 8, rng=0)
    np.testing.assert_allclose(h(X) @ h(X).T, X @ X.T, atol=1e-12)
    unit = feature_map(NormalizedKernel(LinearKernel()), 4, 8, rng=0)
    np.testing.assert_allclose(unit(X) @ unit(X).T, NormalizedKernel(LinearKernel())(X, X), atol=1e-12)


def test_ridge_on_many_random_neurons_equals_the_kernel_ridge_solution():
    # eq 7 on random neurons against eq 9 on the kernel: the primal a kernel ELM switches to is the dual's
    # classifier up to the Monte Carlo error
    rng = np.random.default_rng(6)
    X, Xq = rng.normal(size=(80, 3)), rng.normal(size=(20, 3))
    Y = np.where(rng.random((80, 2)) < 0.5, 1.0, -1.0)
    k, C = RBFKernel(0.5), 5.0
    dual = k(Xq, X) @ np.linalg.solve(np.eye(80) / C + k(X, X), Y)
    h = feature_map(k, 3, 40000, rng=1)
    H = h(X)
    # (I/C + H^T H)^-1 H^T = H^T (I/C + H H^T)^-1: the same eq 7 solution without an L x L matrix
    primal = h(Xq) @ (H.T @ np.linalg.solve(np.eye(80) / C + H @ H.T, Y))
    assert np.abs(primal - dual).max() < 0.1 * np.abs(dual).max()


def test_same_seed_same_neurons_and_unknown_kernels_have_no_map():
    X = np.random.default_rng(0).normal(size=(5, 3))
    np.testing.assert_array_equal(feature_map(RBFKernel(1.0), 3, 30, rng=4)(X),
                                  feature_map(RBFKernel(1.0), 3, 30, rng=4)(X))

    class Custom(RBFKernel):
        pass

    assert feature_map(Custom(1.0), 3, 30, rng=0) is None
    with pytest.raises(ValueError, match="n_features"):
        feature_map(RBFKernel(1.0), 3, 0, rng=0)


def test_stacked_maps_give_every_cue_its_own_map_output():
    from learners.random_features import StackedFeatureMaps

    dims = [5, 16, 36, 4]
    kernels = [RBFKernel(0.3), ExpChi2Kernel(1.0), ExpChi2Kernel(2.0), RBFKernel(1.0)]
    maps = [feature_map(k, d, 40, rng=i) for i, (k, d) in enumerate(zip(kernels, dims))]
    stacked = StackedFeatureMaps(maps, dims)
    assert [(a, b) for a, b, _ in stacked._runs] == [(1, 3)]  # the two histogram cues share one psi pass
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(size=5), _histograms(1, 16, 1)[0], _histograms(1, 36, 2)[0], rng.normal(size=4)])
    bounds = np.cumsum([0, *dims])
    rows = stacked.rows(x)
    assert stacked._offsets is not None  # all random Fourier features of one width: cosines in one pass
    for j, m in enumerate(maps):
        np.testing.assert_array_equal(rows[j], m(x[bounds[j]:bounds[j + 1]]))  # bit for bit
    assert stacked.rows(x.copy()) is rows  # the latest sample is mapped once
    # a cue with another kind of map: every cue through its own map, the same numbers
    mixed = [*maps[:3], feature_map(LinearKernel(), 4, 40, rng=3)]
    per_cue = StackedFeatureMaps(mixed, dims)
    assert per_cue._offsets is None
    for j, (m, row) in enumerate(zip(mixed, per_cue.rows(x))):
        np.testing.assert_array_equal(row, m(x[bounds[j]:bounds[j + 1]]))


def test_chi2_map_of_one_sample_is_its_row_of_a_matrix_bit_for_bit():
    # one sample with every bin filled takes the unmasked logarithm and kept buffers; a matrix with empty
    # bins the masked one: the same numbers either way
    H = _histograms(5, 36, 9)
    full = np.random.default_rng(9).dirichlet(np.ones(36))
    assert full.min() > 0 and (H == 0).any()
    X = np.vstack([H, full])
    psi = AdditiveChi2Map(36)
    P = psi(X)
    np.testing.assert_array_equal(psi(full), P[-1])
    np.testing.assert_array_equal(psi(H[2]), P[2])
    np.testing.assert_array_equal(psi(full), P[-1])  # again, through the kept buffers
