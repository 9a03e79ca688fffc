import numpy as np

from agents.primitives import MinimumJerkPointToPoint, VelocityPrimitiveBabbling, minimum_jerk

RANGES = np.array([[-1.6, 0.08], [0.0, 2.8], [-0.6, 1.7], [0.1, 1.8]])


def test_babbling_follows_eq_10():
    D = 0.8
    babble = VelocityPrimitiveBabbling(np.random.default_rng(1), RANGES, v_min=0.1, v_max=0.5, duration_s=D,
                                       q_start=RANGES.mean(axis=1))
    prims = babble.primitives(20)
    assert np.all((np.abs(prims) >= 0.1) & (np.abs(prims) <= 0.5))
    t = np.arange(int(20 * D / 1e-3)) * 1e-3
    v = babble.velocity(t)
    index = np.floor(t / D).astype(int)
    first_half = (t - index * D) < D / 2
    np.testing.assert_allclose(v[first_half], prims[index[first_half]])
    np.testing.assert_allclose(v[~first_half], -prims[index[~first_half]])
    # the position command is the integral of the velocity and returns to the start after each primitive
    q = babble.position(t)
    slope = np.diff(q, axis=0) / 1e-3
    same_half = np.diff(first_half.astype(int)) == 0
    np.testing.assert_allclose(slope[same_half], v[:-1][same_half], atol=1e-9)
    ends = babble.position(np.arange(1, 20) * D)
    np.testing.assert_allclose(ends, np.broadcast_to(RANGES.mean(axis=1), ends.shape), atol=1e-12)
    mid = babble.position(np.arange(20) * D + D / 2)
    np.testing.assert_allclose(mid, RANGES.mean(axis=1) + prims * D / 2, atol=1e-12)


def test_babbling_draws_differ_by_seed_and_repeat_by_seed():
    a = VelocityPrimitiveBabbling(np.random.default_rng(3), RANGES).primitives(5)
    b = VelocityPrimitiveBabbling(np.random.default_rng(3), RANGES).primitives(5)
    c = VelocityPrimitiveBabbling(np.random.default_rng(4), RANGES).primitives(5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_minimum_jerk_profile_is_bell_shaped():
    s = np.linspace(0, 1, 1001)
    pos, vel, acc = minimum_jerk(s)
    assert pos[0] == 0 and pos[-1] == 1
    assert vel[0] == 0 and vel[-1] == 0 and acc[0] == 0 and acc[-1] == 0
    assert np.argmax(vel) == 500 and np.isclose(vel.max(), 1.875)
    np.testing.assert_allclose(np.gradient(pos, s), vel, atol=1e-3)


def test_point_to_point_moves_stay_inside_limits_and_stop_at_targets():
    p2p = MinimumJerkPointToPoint(np.random.default_rng(0), RANGES, move_duration_s=1.5, pause_s=0.5)
    t = np.arange(0, 30, 1e-3)
    q, qd, qdd = p2p.trajectory(t)
    assert np.all(q >= RANGES[:, 0]) and np.all(q <= RANGES[:, 1])
    ends = np.arange(1, 15) * p2p.period_s - p2p.pause_s
    _, qd_end, _ = p2p.trajectory(ends)
    np.testing.assert_allclose(qd_end, 0, atol=1e-12)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[5:-5], qd[5:-5], atol=2e-3)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[5:-5], qdd[5:-5], atol=2e-2)
