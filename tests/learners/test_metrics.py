import numpy as np
import pytest

from learners.metrics import mse_per_axis, nmse, nmse_per_axis


def test_mean_predictor_scores_one_on_every_axis():
    rng = np.random.default_rng(0)
    y = rng.normal(size=(500, 6)) * np.array([1.0, 2.0, 5.0, 0.1, 0.2, 0.3]) + 3.0
    pred = np.broadcast_to(y.mean(axis=0), y.shape)
    np.testing.assert_allclose(nmse_per_axis(y, pred), np.ones(6), rtol=1e-12)
    assert nmse(y, pred) == pytest.approx(1.0, rel=1e-12)


def test_hand_computed_values():
    y = np.array([[1.0, 0.0], [3.0, 4.0]])  # variances (ddof 0): 1 and 4
    pred = np.array([[2.0, 1.0], [3.0, 2.0]])  # squared errors: axis 0 (1, 0), axis 1 (1, 4)
    np.testing.assert_allclose(mse_per_axis(y, pred), [0.5, 2.5])
    np.testing.assert_allclose(nmse_per_axis(y, pred), [0.5, 2.5 / 4.0])
    assert nmse(y, pred) == pytest.approx((0.5 + 0.625) / 2)
    # a reference variance (for example the training set's) replaces the evaluation variance
    np.testing.assert_allclose(nmse_per_axis(y, pred, variance=[2.0, 5.0]), [0.25, 0.5])


def test_perfect_prediction_scores_zero_and_units_do_not_matter():
    rng = np.random.default_rng(1)
    y = rng.normal(size=(50, 3))
    pred = y + rng.normal(size=y.shape) * 0.1
    assert nmse(y, y) == 0.0
    scale = np.array([1.0, 1e3, 1e-3])  # e.g. N, mN, kN m: NMSE is dimensionless
    assert nmse(y * scale, pred * scale) == pytest.approx(nmse(y, pred), rel=1e-12)


def test_bad_input_is_rejected():
    y = np.array([[1.0, 2.0], [1.0, 3.0]])
    with pytest.raises(ValueError, match="zero"):
        nmse(y, y)  # axis 0 is constant
    with pytest.raises(ValueError, match="shape"):
        nmse(np.zeros((3, 2)) + np.arange(3)[:, None], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        nmse(np.array([1.0, np.nan]), np.array([1.0, 2.0]))
