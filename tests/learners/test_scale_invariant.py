import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from learners.scale_invariant import (
    combine_by_object,
    normalise_inf,
    normalised_object_loss,
    optimal_scale,
    scale_invariant_loss,
)


def _numeric_min(x, y):
    res = minimize_scalar(lambda a: float(np.sum((x - a * y) ** 2)), bracket=(-10.0, 10.0),
                          options={"xtol": 1e-12})
    return res.fun, res.x


@pytest.mark.parametrize("seed", range(5))
def test_closed_form_equals_numerical_minimum_over_alpha(seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 2, (10, 7))
    refs = rng.uniform(0, 2, (6, 10, 7))
    loss = scale_invariant_loss(x, refs)
    alpha = optimal_scale(x, refs)
    for n in range(refs.shape[0]):
        value, a_num = _numeric_min(x, refs[n])
        assert loss[n] == pytest.approx(value, rel=1e-9, abs=1e-12)
        assert alpha[n] == pytest.approx(a_num, rel=1e-6)
        # the right-hand side of eq. (1)
        rhs = np.sum(x * x) - np.sum(x * refs[n]) ** 2 / np.sum(refs[n] * refs[n])
        assert loss[n] == pytest.approx(rhs, rel=1e-10)


def test_zero_for_positive_multiple_and_positive_otherwise():
    rng = np.random.default_rng(1)
    refs = rng.uniform(0.1, 1.0, (4, 20, 7))
    x = 2.7 * refs[2]
    loss = scale_invariant_loss(x, refs)
    assert loss[2] == pytest.approx(0.0, abs=1e-24)
    assert np.all(np.delete(loss, 2) > 1e-2)
    assert optimal_scale(x, refs)[2] == pytest.approx(2.7, rel=1e-12)


def test_invariant_to_scaling_the_references():
    rng = np.random.default_rng(2)
    x = rng.uniform(0, 1, (10, 3))
    refs = rng.uniform(0, 1, (3, 10, 3))
    scaled = refs * np.array([0.3, 5.0, 11.0])[:, None, None]
    np.testing.assert_allclose(scale_invariant_loss(x, scaled), scale_invariant_loss(x, refs), rtol=1e-12)


def test_zero_reference_gives_energy_of_batch():
    x = np.array([[1.0, 2.0], [0.0, 3.0]])
    refs = np.zeros((1, 2, 2))
    assert scale_invariant_loss(x, refs)[0] == pytest.approx(14.0)


def test_combine_min_and_mean_by_hand():
    per_entry = np.array([4.0, 1.0, 3.0, 9.0, 5.0])
    entry_object = np.array([0, 0, 1, 1, 2])
    np.testing.assert_array_equal(combine_by_object(per_entry, entry_object, 3, "min"), [1.0, 3.0, 5.0])
    np.testing.assert_array_equal(combine_by_object(per_entry, entry_object, 3, "mean"), [2.5, 6.0, 5.0])
    with pytest.raises(ValueError, match=r"object index\(es\) \[3\]"):
        combine_by_object(per_entry, entry_object, 4)
    with pytest.raises(ValueError, match="how must be"):
        combine_by_object(per_entry, entry_object, 3, "max")


def test_normalise_inf():
    np.testing.assert_array_equal(normalise_inf(np.array([2.0, 4.0, 1.0])), [0.5, 1.0, 0.25])
    np.testing.assert_array_equal(normalise_inf(np.zeros(3)), np.zeros(3))


def test_normalised_object_loss_uses_best_individual():
    rng = np.random.default_rng(3)
    refs = rng.uniform(0.1, 1.0, (4, 10, 5))
    entry_object = np.array([0, 0, 1, 1])
    x = 0.5 * refs[1]  # matches the second individual of object 0
    raw = scale_invariant_loss(x, refs)
    out = normalised_object_loss(x, refs, entry_object, 2)
    assert out[0] == pytest.approx(0.0, abs=1e-15)
    assert out[1] == pytest.approx(1.0)
    assert raw[0] > 0.0  # the other individual of object 0 does not match


def test_close_match_and_precomputed_energy():
    rng = np.random.default_rng(4)
    refs = rng.uniform(0.1, 1.0, (3, 10, 4))
    x = 1.7 * refs[1] + 1e-6 * rng.standard_normal((10, 4))  # loss ~1e-11: the cancellation-safe path
    loss = scale_invariant_loss(x, refs)
    value, _ = _numeric_min(x, refs[1])
    assert 0.0 < loss[1] < 1e-9
    assert loss[1] == pytest.approx(value, rel=1e-6)
    energy = np.einsum("nmc,nmc->n", refs, refs)
    np.testing.assert_array_equal(scale_invariant_loss(x, refs, energy), loss)
