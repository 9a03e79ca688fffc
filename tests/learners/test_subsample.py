import numpy as np
import pytest
from scipy.spatial.distance import pdist

from learners.subsample import euclidean_subset, euclidean_subset_of_size, min_pairwise_distance, standardise_inputs


def _reference_greedy(z, t, order):
    """The paper's definition, literally: keep x_i when min D(x_i, x) >= t over the kept x."""
    kept = []
    for i in order:
        if all(np.linalg.norm(z[i] - z[j]) >= t for j in kept):
            kept.append(int(i))
    return kept


@pytest.fixture
def data():
    rng = np.random.default_rng(0)
    # joint-like ranges in degrees (Table 1.1 of the paper): very different scales per dimension
    return rng.uniform([50, -100, -60, 10], [150, 60, 30, 70], size=(400, 4))


def test_pairs_at_least_t_apart_and_equal_to_the_definition(data):
    z = standardise_inputs(data)
    np.testing.assert_allclose(z.std(axis=0), 1.0)
    order = np.random.default_rng(5).permutation(len(data))
    for t in (0.3, 0.8, 1.5):
        idx = euclidean_subset(data, t, order=order)
        assert pdist(z[idx]).min() >= t
        assert idx.tolist() == _reference_greedy(z, t, order)
        # maximal: every rejected sample is closer than t to a kept one
        rejected = np.setdiff1d(np.arange(len(data)), idx)
        d = np.linalg.norm(z[rejected][:, None, :] - z[idx][None, :, :], axis=2)
        assert np.all(d.min(axis=1) < t)


def test_standardisation_makes_the_subset_scale_free(data):
    order = np.arange(len(data))
    a = euclidean_subset(data, 0.7, order=order)
    b = euclidean_subset(data * np.array([1e3, 1.0, 1e-2, 7.0]), 0.7, order=order)
    assert a.tolist() == b.tolist()
    raw = euclidean_subset(data, 0.7, order=order, standardise=False)
    assert len(raw) > len(a)  # raw degrees: 0.7 deg is a much smaller distance than 0.7 std


def test_limits_of_the_threshold(data):
    idx = euclidean_subset(data, 0.0, seed=3)
    assert sorted(idx.tolist()) == list(range(len(data)))
    assert idx.tolist() == np.random.default_rng(3).permutation(len(data)).tolist()
    assert len(euclidean_subset(data, 100.0, seed=3)) == 1


@pytest.mark.parametrize("size", [1, 7, 40, 150, 399, 400])
def test_threshold_search_hits_the_requested_size(data, size):
    idx, t = euclidean_subset_of_size(data, size, seed=11)
    assert len(idx) == size == len(np.unique(idx))
    z = standardise_inputs(data)
    if size > 1:
        assert min_pairwise_distance(z[idx]) >= t
        assert t > 0.0 or size == len(data)


@pytest.mark.parametrize("rel_tol", [0.0, 0.05])
def test_threshold_search_returns_a_prefix_of_the_subset_at_its_threshold(data, rel_tol):
    idx, t = euclidean_subset_of_size(data, 60, seed=2, rel_tol=rel_tol)
    direct = euclidean_subset(data, t, seed=2)
    assert direct[:60].tolist() == idx.tolist()
    # the subset at the returned threshold holds the requested 60 first (a prefix), and with a
    # tolerance not many more
    assert len(direct) >= 60
    if rel_tol > 0.0:
        assert len(direct) <= 60 * (1 + rel_tol)


def test_bad_arguments():
    x = np.zeros((5, 2))
    with pytest.raises(ValueError, match="threshold"):
        euclidean_subset(x, -1.0, seed=0)
    with pytest.raises(ValueError, match="permutation"):
        euclidean_subset(x, 1.0, order=[0, 0, 1, 2, 3])
    with pytest.raises(ValueError, match="size"):
        euclidean_subset_of_size(x, 6, seed=0)
    with pytest.raises(ValueError, match="seed"):
        euclidean_subset(x, 1.0)


@pytest.mark.parametrize("t", [0.5, 2.0, 3.5, 5.0])
def test_both_phases_of_the_walk_agree_with_the_definition_in_high_dimension(t):
    # 12 inputs (positions, velocities, accelerations): large t makes the brute-force phase last long
    x = np.random.default_rng(4).normal(size=(300, 12))
    z = standardise_inputs(x)
    order = np.random.default_rng(6).permutation(len(x))
    idx = euclidean_subset(x, t, order=order)
    assert idx.tolist() == _reference_greedy(z, t, order)
    if len(idx) > 1:
        assert pdist(z[idx]).min() >= t
