"""Reading chains: Kinect v1 depth noise, quantisation and missing pixels; taxel gain, hysteresis, saturation."""

import numpy as np
import pytest

from sim.sensors.kinect import KINECT_BASELINE_M, KINECT_FOCAL_PX, KinectDepthModel, kinect_axial_std_m
from sim.sensors.tactile import TactileCellModel


@pytest.mark.parametrize("z_m", [0.6, 1.5, 3.0])
def test_depth_noise_at_a_known_distance_has_the_model_std_and_truth_is_untouched(z_m):
    truth = np.full((40, 50, 50), z_m, dtype=np.float32)
    before = truth.copy()
    model = KinectDepthModel(quantise=False, dropout_prob=0.0, rgb_noise_std=0.0)
    reading = model.depth(truth, np.random.default_rng(3))
    np.testing.assert_array_equal(truth, before)
    err = reading.astype(np.float64) - z_m
    # Nguyen et al. 2012: 0.0012 + 0.0019 (z - 0.4)^2 m; 100 000 samples give the std to about 0.5 %
    expected = 0.0012 + 0.0019 * (z_m - 0.4) ** 2
    assert float(kinect_axial_std_m(z_m)) == pytest.approx(expected)
    assert err.std() == pytest.approx(expected, rel=0.02)
    assert abs(err.mean()) < 4 * expected / np.sqrt(err.size)


def test_depth_is_quantised_on_the_disparity_grid_and_grows_coarser_with_distance():
    model = KinectDepthModel(noise=False, dropout_prob=0.0)
    z = np.linspace(0.5, 3.5, 200_000)[None, :]
    reading = model.depth(z, np.random.default_rng(0))
    disparity_eighths = 8 * KINECT_FOCAL_PX * KINECT_BASELINE_M / reading
    np.testing.assert_allclose(disparity_eighths, np.round(disparity_eighths), atol=1e-6)
    steps_near = np.diff(np.unique(reading[(reading > 0.55) & (reading < 0.65)]))
    steps_far = np.diff(np.unique(reading[(reading > 2.9) & (reading < 3.1)]))
    # step z^2 / (8 f b): about 1 mm at 0.6 m and 26 mm at 3 m
    assert steps_near.mean() == pytest.approx(0.6**2 / (8 * KINECT_FOCAL_PX * KINECT_BASELINE_M), rel=0.1)
    assert steps_far.mean() == pytest.approx(3.0**2 / (8 * KINECT_FOCAL_PX * KINECT_BASELINE_M), rel=0.1)


def test_depth_misses_pixels_out_of_range_and_at_edges_only():
    truth = np.full((1, 40, 40), 1.0)
    truth[0, :, 20:] = 1.5          # a 0.5 m step: an object edge
    truth[0, :5, :5] = 0.3          # closer than the 0.4 m near limit
    truth[0, -5:, -5:] = 5.0        # beyond 4 m
    reading = KinectDepthModel(noise=False, quantise=False, dropout_prob=0.0, edge_dropout_prob=1.0).depth(
        truth, np.random.default_rng(1))[0]
    assert np.all(reading[:5, :5] == 0) and np.all(reading[-5:, -5:] == 0)
    assert np.all(reading[10:30, 19:21] == 0)                      # the two columns at the step
    interior = np.ones_like(reading, dtype=bool)
    interior[:, 18:22] = False
    interior[:6, :6] = interior[-6:, -6:] = False
    np.testing.assert_allclose(reading[interior], truth[0][interior])


def test_rgb_noise_is_seeded_and_clipped():
    img = np.full((10, 10, 3), 250, dtype=np.uint8)
    model = KinectDepthModel(rgb_noise_std=4.0)
    a = model.rgb(img, np.random.default_rng(5))
    b = model.rgb(img, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.uint8 and a.max() == 255 and a.std() > 1.0 and np.all(img == 250)


def test_taxel_gain_spread_saturation_and_dead_cells():
    model = TactileCellModel(cell_area_cm2=0.5, gain_spread_rel=0.05, noise_std_n=0.0, hysteresis_rel=0.0,
                             resolution_n_per_cm2=0.0, dead_cell_prob=0.1)
    f = np.full((3, 2000), 2.0)
    f[2] = 50.0                    # far above the 5 N full scale of a 0.5 cm^2 cell (10 N/cm^2)
    reading, valid = model.apply(f, np.arange(3.0), np.random.default_rng(2))
    assert valid.all()
    alive = reading[0] > 0
    assert 0.05 < 1 - alive.mean() < 0.15                         # about 10 % dead cells
    gains = reading[0][alive] / 2.0
    assert gains.std() == pytest.approx(0.05, rel=0.15)          # log-normal spread of 5 %
    np.testing.assert_array_equal(reading[0], reading[1])        # gains fixed per sensor
    assert np.all(reading[2][alive] == pytest.approx(5.0))       # saturation at full scale
    np.testing.assert_array_equal(f[0], 2.0)                     # truth untouched


def test_taxel_hysteresis_reads_lower_on_loading_than_on_unloading():
    model = TactileCellModel(cell_area_cm2=1.0, gain_spread_rel=0.0, noise_std_n=0.0, hysteresis_rel=0.02,
                             resolution_n_per_cm2=0.0)
    up = np.linspace(0.0, 8.0, 81)
    series = np.concatenate([up, up[::-1]])[:, None]
    reading, _ = model.apply(series, np.arange(len(series)), np.random.default_rng(0))
    half_width = 0.02 * 10.0                                     # 2 % of the 10 N full scale
    at_4n_up, at_4n_down = reading[40, 0], reading[81 + 40, 0]
    assert at_4n_up == pytest.approx(4.0 - half_width)
    assert at_4n_down == pytest.approx(4.0 + half_width)
