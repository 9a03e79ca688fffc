import numpy as np
import pytest

from learners.checks import check_learner
from learners.esn import ESN, Reservoir


def _stream(n=60, n_in=3, n_out=2, seed=0):
    rng = np.random.default_rng(seed)
    U = rng.uniform(0.0, 1.0, (n, n_in))
    Y = np.column_stack([np.sin(3 * U[:, 0]) + U[:, 1], U[:, 2] ** 2])[:, :n_out]
    return U, Y


def test_esn_passes_generic_checks():
    U, Y = _stream(20)
    check_learner(lambda s: ESN(3, 2, n_units=15, leak_rate=0.7, seed=s), U, Y)


def test_reservoir_update_is_the_leaky_tanh_rule():
    res = Reservoir(3, 12, leak_rate=0.3, bias_scaling=0.5, seed=1)
    s = np.random.default_rng(2).uniform(-1, 1, 12)
    u = np.array([0.2, -0.4, 0.9])
    expected = 0.7 * s + 0.3 * np.tanh(res.W @ s + res.W_in @ u + res.b)
    np.testing.assert_allclose(res.next_state(s, u), expected, rtol=0, atol=1e-15)


def test_reservoir_is_scaled_to_the_spectral_radius_and_connectivity():
    res = Reservoir(2, 80, spectral_radius=0.75, connectivity=0.2, seed=3)
    assert np.max(np.abs(np.linalg.eigvals(res.W))) == pytest.approx(0.75, rel=1e-9)
    assert np.count_nonzero(res.W) / res.W.size == pytest.approx(0.2, abs=0.03)


@pytest.mark.parametrize("readout", ["tanh", "linear"])
@pytest.mark.parametrize("forgetting", [1.0, 0.97])
def test_readout_equals_ridge_on_stored_states(forgetting, readout):
    """Jaeger's tanh output unit: ridge regression of arctanh(clipped y) on [s; 1], predicting tanh of it."""
    from learners.esn import TANH_TARGET_BOUND

    U, Y = _stream(80)
    delta_inv = 50.0
    esn = ESN(3, 2, n_units=20, leak_rate=0.6, forgetting=forgetting, initial_cov=delta_inv, readout=readout,
              seed=4)
    states = []
    for u, y in zip(U, Y):
        esn.predict_one(u)
        esn.learn_one(u, y)
        states.append(esn.state.copy())
    S = np.column_stack([np.array(states), np.ones(len(states))])
    n = len(S)
    w = forgetting ** (n - 1 - np.arange(n))
    A = S.T @ (w[:, None] * S) + forgetting**n / delta_inv * np.eye(S.shape[1])
    T = np.arctanh(np.clip(Y, -TANH_TARGET_BOUND, TANH_TARGET_BOUND)) if readout == "tanh" else Y
    assert readout == "linear" or np.abs(Y).max() > TANH_TARGET_BOUND  # the clip is exercised
    W_ridge = np.linalg.solve(A, S.T @ (w[:, None] * T))
    np.testing.assert_allclose(esn.W_out, W_ridge, rtol=0, atol=1e-9 * np.abs(W_ridge).max())
    # and the prediction is that readout applied to the next state
    s_next = esn.reservoir.next_state(esn.state, U[0])
    z = np.append(s_next, 1.0) @ W_ridge
    np.testing.assert_allclose(esn.predict_one(U[0]), np.tanh(z) if readout == "tanh" else z, atol=1e-9)


def test_predict_then_learn_advances_the_reservoir_once():
    U, Y = _stream(30)
    a, b = ESN(3, 2, n_units=10, leak_rate=0.5, seed=5), ESN(3, 2, n_units=10, leak_rate=0.5, seed=5)
    for u, y in zip(U, Y):
        a.predict_one(u)
        a.predict_one(u)
        a.learn_one(u, y)
        b.learn_one(u, y)  # without a prediction first
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.W_out, b.W_out)
    np.testing.assert_allclose(a.state, a.reservoir.run(U)[-1], atol=1e-14)


def test_predict_of_another_input_does_not_leak_into_learning():
    U, Y = _stream(10)
    a, b = ESN(3, 2, n_units=10, seed=6), ESN(3, 2, n_units=10, seed=6)
    for u, y in zip(U, Y):
        a.predict_one(u + 0.5)  # a different input: learn_one must recompute the state
        a.learn_one(u, y)
        b.learn_one(u, y)
    np.testing.assert_array_equal(a.state, b.state)


def test_predict_sequence_and_advance_equal_the_loop_and_reset_keeps_the_readout():
    U, Y = _stream(40)
    esn = ESN(3, 2, n_units=12, leak_rate=0.8, seed=7)
    for u, y in zip(U[:30], Y[:30]):
        esn.learn_one(u, y)
    copy = ESN.from_state(esn.state_dict())
    seq = esn.predict_sequence(U[30:])
    loop = []
    for u in U[30:]:
        loop.append(copy.predict_one(u))
        copy.advance_one(u)
    np.testing.assert_array_equal(seq, np.array(loop))
    W = esn.W_out.copy()
    esn.reset_state()
    assert not esn.state.any()
    np.testing.assert_array_equal(esn.W_out, W)


@pytest.mark.parametrize("lr", [0.0, -0.1, 1.01])
def test_leak_rate_outside_0_1_is_a_named_error(lr):
    with pytest.raises(ValueError, match="leak_rate"):
        ESN(2, 1, n_units=5, leak_rate=lr)


def test_wrong_shape_target_raises_before_state_changes():
    U, Y = _stream(5)
    esn = ESN(3, 2, n_units=8, seed=0)
    esn.learn_one(U[0], Y[0])
    before = esn.state_dict()
    with pytest.raises(ValueError, match="y"):
        esn.learn_one(U[1], Y[1][:1])
    with pytest.raises(ValueError, match="x"):
        esn.predict_one(U[1][:2])
    after = esn.state_dict()
    np.testing.assert_array_equal(before["attributes"]["state"], after["attributes"]["state"])
    np.testing.assert_array_equal(before["attributes"]["W_out"], after["attributes"]["W_out"])


def test_reservoir_states_equal_reservoirpy_with_the_same_matrices():
    pytest.importorskip("reservoirpy")
    from reservoirpy.nodes import Reservoir as RpyReservoir

    ours = Reservoir(3, 25, leak_rate=0.4, bias_scaling=0.3, seed=8)
    theirs = RpyReservoir(units=25, lr=0.4, W=ours.W.copy(), Win=ours.W_in.copy(), bias=ours.b.copy(), input_dim=3)
    U, _ = _stream(30)
    states = np.array([np.asarray(theirs.step(u)).ravel() for u in U])
    np.testing.assert_allclose(ours.run(U), states, rtol=0, atol=1e-12)
