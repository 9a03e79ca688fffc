import numpy as np
import pytest

from sim.streams import (
    Corruption,
    StreamSpec,
    apply_overrides,
    backward_difference,
    backward_difference_error_bound,
    interpolate_trace,
    sample_instants,
    sample_stream,
)

DT = 1e-3


def _trace(duration_s=10.0):
    t = np.arange(int(round(duration_s / DT))) * DT
    return t, np.stack([np.sin(2 * np.pi * 0.5 * t), 3.0 * t], axis=1)


@pytest.mark.parametrize("rate_hz", [1000.0, 50.0, 30.0, 333.0, 47.3, 7.0])
def test_sample_counts_over_10_s_match_the_rate(rate_hz):
    t, trace = _trace(10.0)
    spec = StreamSpec("s", "wrench", rate_hz=rate_hz)
    chunks = [(0.0, 2.5), (2.5, 5.0), (5.0, 10.0)]  # chunked sampling must not lose or repeat samples
    total = []
    for a, b in chunks:
        total.append(sample_stream(spec, t, trace, np.random.default_rng(0), t_start_s=a, t_end_s=b).t_s)
    stamps = np.concatenate(total)
    assert len(stamps) == round(10.0 * rate_hz)
    np.testing.assert_allclose(np.diff(stamps), 1.0 / rate_hz, rtol=1e-9)


def test_rates_that_do_not_divide_the_physics_rate_interpolate_between_steps():
    t, trace = _trace(1.0)
    instants = sample_instants(333.0, 0.0, 0.99)
    values = interpolate_trace(t, trace, instants)
    # the second channel is linear in time, so interpolation is exact at any instant
    np.testing.assert_allclose(values[:, 1], 3.0 * instants, atol=1e-12)
    held = interpolate_trace(t, trace, instants, hold=True)
    np.testing.assert_allclose(held[:, 1], 3.0 * np.floor(instants / DT + 1e-9) * DT, atol=1e-12)


def test_latency_shifts_timestamps_by_exactly_the_delay():
    t, trace = _trace(2.0)
    base = sample_stream(StreamSpec("a", "wrench", 100.0), t, trace, np.random.default_rng(0),
                         t_start_s=0.0, t_end_s=2.0)
    late = sample_stream(StreamSpec("a", "wrench", 100.0, delay_s=0.037), t, trace, np.random.default_rng(0),
                         t_start_s=0.0, t_end_s=2.0)
    np.testing.assert_array_equal(late.t_s, base.t_s)
    np.testing.assert_allclose(late.t_available_s - base.t_available_s, 0.037, atol=1e-15)
    np.testing.assert_array_equal(late.value, base.value)
    assert len(late.visible_at(1.0)) == len(base.visible_at(1.0 - 0.037))


FULL = Corruption(noise_std=0.1, bias=0.5, drift_std_per_sqrt_s=0.2, quantum=0.01, saturation=(-2.0, 40.0),
                  dropout_prob=0.1)


def test_same_seed_same_corruption_and_different_seed_differs():
    t, trace = _trace(2.0)
    a = FULL.apply(trace, t, np.random.default_rng(5))
    b = FULL.apply(trace, t, np.random.default_rng(5))
    c = FULL.apply(trace, t, np.random.default_rng(6))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_each_corruption_does_what_it_says():
    t = np.arange(20000) * DT
    x = np.zeros((len(t), 1))
    rng = np.random.default_rng(0)
    out, _ = Corruption(bias=0.25).apply(x, t, rng)
    np.testing.assert_array_equal(out, 0.25)
    out, _ = Corruption(noise_std=0.3).apply(x, t, rng)
    assert abs(out.std() - 0.3) < 0.01 and abs(out.mean()) < 0.01
    out, _ = Corruption(quantum=0.1).apply(np.full((5, 1), 0.26), t[:5], rng)
    np.testing.assert_allclose(out, 0.3)
    out, _ = Corruption(saturation=(-1.0, 1.0)).apply(np.array([[-5.0], [0.5], [5.0]]), t[:3], rng)
    np.testing.assert_array_equal(out[:, 0], [-1.0, 0.5, 1.0])
    ramp = t[:, None].copy()
    out, valid = Corruption(dropout_prob=0.3).apply(ramp, t, rng)
    assert 0.25 < 1 - valid.mean() < 0.35
    last_valid = np.maximum.accumulate(np.where(valid, np.arange(len(t)), 0))
    np.testing.assert_array_equal(out[:, 0], ramp[last_valid, 0])  # a dropped sample holds the last valid one
    # a random walk: the variance of the drift after T seconds is drift_std^2 * T
    walk = Corruption(drift_std_per_sqrt_s=0.5)
    finals = [walk.apply(np.zeros((1001, 1)), t[:1001], np.random.default_rng(s))[0][-1, 0]
              for s in range(400)]
    assert abs(np.var(finals) - 0.25 * 1.0) < 0.05


def test_numerical_velocity_matches_true_velocity_within_the_window_error():
    omega = 2 * np.pi * 0.7
    t = np.arange(5000) * DT
    q = np.sin(omega * t)[:, None]
    for window in (1, 10, 35):
        qd = backward_difference(q, window, DT)
        bound = backward_difference_error_bound(window, DT, omega**2, omega**3)
        err = np.abs(qd[window:, 0] - omega * np.cos(omega * t[window:]))
        assert err.max() <= bound
        # and the bound is not loose by orders of magnitude: the lag term dominates and is reached
        assert err.max() > 0.5 * 0.5 * window * DT * omega**2
    quantum = 2 * np.pi / 4096
    qq = np.round(q / quantum) * quantum
    qd = backward_difference(qq, 35, DT)
    bound = backward_difference_error_bound(35, DT, omega**2, omega**3, quantum=quantum)
    assert np.abs(qd[35:, 0] - omega * np.cos(omega * t[35:])).max() <= bound


def test_overrides_change_streams_and_name_valid_choices():
    specs = {"wrench": StreamSpec("wrench", "wrench", 1000.0)}
    out = apply_overrides(specs, ["wrench.rate_hz=500", "wrench.noise_std=0.05", "wrench.saturation=-10,10"])
    assert out["wrench"].rate_hz == 500.0
    assert out["wrench"].corruption.noise_std == 0.05
    assert out["wrench"].corruption.saturation == (-10.0, 10.0)
    assert specs["wrench"].rate_hz == 1000.0
    with pytest.raises(ValueError, match="valid: wrench"):
        apply_overrides(specs, ["tactile.rate_hz=3"])
    with pytest.raises(ValueError, match="unknown field 'speed'"):
        apply_overrides(specs, ["wrench.speed=3"])
    with pytest.raises(ValueError, match="STREAM.FIELD=VALUE"):
        apply_overrides(specs, ["rate_hz=3"])


def test_bad_specs_are_rejected_with_the_reason():
    with pytest.raises(ValueError, match="unknown modality 'smell'"):
        StreamSpec("x", "smell", 10.0)
    with pytest.raises(ValueError, match="rate_hz must be a positive"):
        StreamSpec("x", "wrench", 0.0)
    with pytest.raises(ValueError, match="dropout_prob"):
        Corruption(dropout_prob=1.5)
