import numpy as np
import pytest

import learners.lm_network as lm_network
from learners.lm_network import (
    LMNetwork,
    _BlockSolver,
    _normal_blocks,
    _normal_equations,
    _ResidualSystem,
    levenberg_marquardt,
    n_network_params,
    network_forward,
    nguyen_widrow_init,
)


def _teacher(n, n_in, n_hidden, n_out, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n, n_in))
    w_teacher = nguyen_widrow_init(n_in, n_hidden, n_out, rng) * 1.5
    return X, network_forward(w_teacher, X, n_hidden, n_out)[1]


def _numeric_jacobian(w, X, n_hidden, n_out, eps=1e-6):
    J = np.empty((X.shape[0] * n_out, len(w)))
    for k in range(len(w)):
        e = np.zeros(len(w))
        e[k] = eps
        J[:, k] = ((network_forward(w + e, X, n_hidden, n_out)[1] - network_forward(w - e, X, n_hidden, n_out)[1])
                   / (2 * eps)).ravel()
    return J


def test_parameter_count_and_forward_pass_by_hand():
    assert n_network_params(4, 20, 6) == 5 * 20 + 21 * 6
    # 1 input, 1 hidden unit, 1 output: y = tanh(v0 tanh(w0 x + w1) + v1)
    w = np.array([0.5, -0.2, 2.0, 0.3])
    x = np.array([[0.8]])
    h, y = network_forward(w, x, 1, 1)
    assert h[0, 0] == pytest.approx(np.tanh(0.5 * 0.8 - 0.2))
    assert y[0, 0] == pytest.approx(np.tanh(2.0 * np.tanh(0.2) + 0.3))


def test_analytic_jacobian_products_match_finite_differences():
    X, T = _teacher(37, 3, 4, 2, 0)  # 37 samples: more than one Jacobian chunk boundary is not needed
    w = nguyen_widrow_init(3, 4, 2, 1)
    A, g = _normal_equations(w, np.hstack([X, np.ones((len(X), 1))]), T, 4, 2)
    J = _numeric_jacobian(w, X, 4, 2)
    E = (T - network_forward(w, X, 4, 2)[1]).ravel()
    np.testing.assert_allclose(A, J.T @ J, atol=1e-8)
    np.testing.assert_allclose(g, J.T @ E, atol=1e-8)


def test_normal_equations_summed_over_several_sample_chunks(monkeypatch):
    X, T = _teacher(29, 3, 5, 2, 21)
    w = nguyen_widrow_init(3, 5, 2, 4)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    whole = _normal_equations(w, X1, T, 5, 2)
    monkeypatch.setattr(lm_network, "JACOBIAN_CHUNK", 4)  # 8 chunks, the last one short
    A, g = _normal_equations(w, X1, T, 5, 2)
    J = _numeric_jacobian(w, X, 5, 2)
    np.testing.assert_allclose(A, J.T @ J, atol=1e-8)
    np.testing.assert_allclose(A, whole[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g, whole[1], rtol=1e-12, atol=1e-12)


def test_normal_blocks_are_the_blocks_of_the_jacobian_product():
    X, T = _teacher(41, 3, 4, 3, 30)
    w = nguyen_widrow_init(3, 6, 3, 31)
    A_hh, A_ho, D, g = _normal_blocks(w, np.hstack([X, np.ones((len(X), 1))]), T, 6, 3)
    J = _numeric_jacobian(w, X, 6, 3)
    JtJ = J.T @ J
    kh, nv = 4 * 6, 7
    np.testing.assert_allclose(A_hh, JtJ[:kh, :kh], atol=1e-8)
    np.testing.assert_allclose(A_ho, JtJ[:kh, kh:], atol=1e-8)
    for j in range(3):
        o = kh + j * nv
        np.testing.assert_allclose(D[j], JtJ[o:o + nv, o:o + nv], atol=1e-8)
        # outputs do not share weights: the off-diagonal output blocks of J^T J vanish
        others = np.delete(np.arange(kh, len(w)), np.arange(j * nv, (j + 1) * nv))
        np.testing.assert_allclose(JtJ[o:o + nv][:, others], 0.0, atol=1e-8)
    E = (T - network_forward(w, X, 6, 3)[1]).ravel()
    np.testing.assert_allclose(g, J.T @ E, atol=1e-8)


@pytest.mark.parametrize("c", [1e-8, 1e-3, 1.0, 1e3])
def test_block_elimination_step_equals_the_dense_solve(c):
    X, T = _teacher(50, 4, 3, 3, 32)
    w = nguyen_widrow_init(4, 7, 3, 33)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    blocks = _normal_blocks(w, X1, T, 7, 3)
    A, g = _normal_equations(w, X1, T, 7, 3)
    solver = _BlockSolver(5 * 7, 3, 8)
    ref = np.linalg.solve(A + c * np.eye(len(w)), g)
    np.testing.assert_allclose(solver.solve(*blocks, c), ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    # the kept buffers carry nothing over from one call to the next
    np.testing.assert_allclose(solver.solve(*blocks, c), ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_block_elimination_refuses_a_matrix_that_is_not_positive_definite():
    X, T = _teacher(30, 2, 3, 2, 34)
    w = nguyen_widrow_init(2, 4, 2, 35)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    A_hh, A_ho, D, g = _normal_blocks(w, X1, T, 4, 2)
    solver = _BlockSolver(3 * 4, 2, 5)
    with pytest.raises(np.linalg.LinAlgError):  # an output block fails
        solver.solve(A_hh, A_ho, D, g, -2.0 * np.linalg.eigvalsh(D[1]).max())
    # output blocks positive definite, the Schur complement (the hidden part) not
    with pytest.raises(np.linalg.LinAlgError):
        solver.solve(A_hh - 1e3 * np.eye(12), A_ho, D, g, 1e-3)


@pytest.mark.parametrize("lam", [0.0, 0.3])
def test_residual_space_step_equals_the_normal_equation_step(lam):
    # 6 samples x 2 outputs = 12 residuals, 3 inputs and 7 hidden units = 44 weights
    X, T = _teacher(6, 3, 2, 2, 5)
    w = nguyen_widrow_init(3, 7, 2, 6)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    system = _ResidualSystem(w, X1, T, 7, 2)
    J = _numeric_jacobian(w, X, 7, 2)  # d mu / d w: the step is w + (J^T J + c I)^-1 (J^T E - lam w)
    E = (T - network_forward(w, X, 7, 2)[1]).ravel()
    np.testing.assert_allclose(system.K, J @ J.T, atol=1e-8)
    np.testing.assert_allclose(system.jt(system.E), J.T @ E, atol=1e-8)
    for mu in (1e-3, 1.0, 100.0):
        ref = np.linalg.solve(J.T @ J + (mu + lam) * np.eye(len(w)), J.T @ E - lam * w)
        np.testing.assert_allclose(system.step(mu + lam, lam), ref, rtol=1e-6, atol=1e-9)


def test_training_with_fewer_residuals_than_weights_follows_eq_1_18():
    # 8 residuals, 26 weights: the epochs are solved in residual space; each must be the eq 1.18 step
    X, T = _teacher(4, 2, 2, 2, 8)
    w0 = nguyen_widrow_init(2, 6, 2, 9)
    res = levenberg_marquardt(w0, X, T, 6, max_epochs=3, mu_init=0.5)
    w, mu = w0.copy(), 0.5
    for _ in range(res.n_epochs):
        J = _numeric_jacobian(w, X, 6, 2)
        eps = (T - network_forward(w, X, 6, 2)[1]).ravel()
        while True:
            w1 = w + np.linalg.solve(J.T @ J + mu * np.eye(len(w)), J.T @ eps)
            if np.sum((T - network_forward(w1, X, 6, 2)[1]) ** 2) < np.sum(eps**2):
                break
            mu *= 10.0
        w, mu = w1, mu * 0.1
    assert res.n_epochs == 3
    np.testing.assert_allclose(res.w, w, rtol=1e-6, atol=1e-8)
    assert res.mu == pytest.approx(mu)


def test_one_epoch_is_the_levenberg_marquardt_step_of_eq_1_18():
    X, T = _teacher(30, 2, 3, 2, 2)
    w0 = nguyen_widrow_init(2, 3, 2, 3)
    res = levenberg_marquardt(w0, X, T, 3, max_epochs=1, mu_init=0.5)
    J = -_numeric_jacobian(w0, X, 3, 2)  # Jacobian of the errors eps = T - mu(x, w)
    eps = (T - network_forward(w0, X, 3, 2)[1]).ravel()
    mu = 0.5
    while True:  # the schedule: grow mu by 10 until the step lowers the cost, then shrink it by 10
        w1 = w0 - np.linalg.solve(J.T @ J + mu * np.eye(len(w0)), J.T @ eps)
        if np.sum((T - network_forward(w1, X, 3, 2)[1]) ** 2) < np.sum(eps**2):
            break
        mu *= 10.0
    np.testing.assert_allclose(res.w, w1, rtol=1e-6, atol=1e-8)
    assert res.mu == pytest.approx(mu * 0.1)


@pytest.mark.parametrize("seed", [1, 3, 4])
def test_reaches_an_exact_solution_when_one_exists(seed):
    # targets from a network of the same size: zero error is attainable, and LM finds it
    X, T = _teacher(100, 2, 3, 2, 100 + seed)
    res = levenberg_marquardt(nguyen_widrow_init(2, 3, 2, seed), X, T, 3, max_epochs=500)
    assert res.train_mse[0] > 0.1
    assert res.train_mse[-1] < 1e-12
    assert np.all(np.diff(res.train_mse) <= 0.0)  # LM only accepts steps that lower the cost


def test_weight_decay_reaches_a_stationary_point_of_the_decayed_cost():
    X, T = _teacher(60, 2, 3, 1, 7)
    lam = 0.5
    res = levenberg_marquardt(nguyen_widrow_init(2, 3, 1, 0), X, T, 3, max_epochs=300, weight_decay=lam)
    _, g = _normal_equations(res.w, np.hstack([X, np.ones((len(X), 1))]), T, 3, 1)
    # d/dw [1/2 |eps|^2 + lam/2 |w|^2] = -J_o^T eps + lam w = 0
    assert np.linalg.norm(g - lam * res.w) < 1e-6 * np.linalg.norm(lam * res.w)
    free = levenberg_marquardt(nguyen_widrow_init(2, 3, 1, 0), X, T, 3, max_epochs=300)
    assert np.linalg.norm(res.w) < np.linalg.norm(free.w)


def test_nguyen_widrow_initialisation():
    n_in, n_hidden, n_out = 4, 20, 6
    w = nguyen_widrow_init(n_in, n_hidden, n_out, 5)
    np.testing.assert_array_equal(w, nguyen_widrow_init(n_in, n_hidden, n_out, 5))
    W = w[:(n_in + 1) * n_hidden].reshape(n_hidden, n_in + 1)
    beta = 0.7 * n_hidden ** (1.0 / n_in)
    np.testing.assert_allclose(np.linalg.norm(W[:, :-1], axis=1), beta)
    assert np.all(np.abs(W[:, -1]) <= beta)
    V = w[(n_in + 1) * n_hidden:].reshape(n_out, n_hidden + 1)
    np.testing.assert_allclose(np.linalg.norm(V[:, :-1], axis=1), 0.7 * n_out ** (1.0 / n_hidden))


def test_early_stopping_keeps_the_best_validation_weights():
    rng = np.random.default_rng(9)
    X = rng.uniform(-1, 1, size=(40, 2))
    T = 0.5 * np.sin(3 * X[:, :1]) + rng.normal(size=(40, 1)) * 0.2  # noisy: a big net overfits
    Xv = rng.uniform(-1, 1, size=(40, 2))
    Tv = 0.5 * np.sin(3 * Xv[:, :1]) + rng.normal(size=(40, 1)) * 0.2
    res = levenberg_marquardt(nguyen_widrow_init(2, 15, 1, 0), X, T, 15, Xv, Tv, max_epochs=300, max_fail=6)
    assert res.stop_reason == "validation"
    assert res.val_mse[res.best_epoch] == min(res.val_mse)
    assert res.n_epochs == res.best_epoch + 6
    val = np.mean((Tv - network_forward(res.w, Xv, 15, 1)[1]) ** 2)
    assert val == pytest.approx(res.val_mse[res.best_epoch], rel=1e-12)


def test_network_fits_physical_units_and_selects_the_best_size():
    X, T = _teacher(300, 3, 4, 2, 11)
    offset, scale = np.array([10.0, -200.0]), np.array([3.0, 50.0])  # e.g. N and N mm
    Y = T * scale + offset
    X_phys = X * 90.0 + 45.0  # degrees
    net = LMNetwork(hidden_sizes=(1, 4, 8), validation_fraction=0.2, max_epochs=300, seed=0).fit(X_phys, Y)
    assert net.n_hidden_ == min(net.val_mse_, key=net.val_mse_.get)
    assert net.val_mse_[1] > 10 * net.val_mse_[net.n_hidden_]
    pred = net.predict(X_phys)
    nmse = np.mean((pred - Y) ** 2, axis=0) / Y.var(axis=0)
    assert np.all(nmse < 1e-2)
    # the output scaling maps training extremes to +-0.9 and back
    np.testing.assert_allclose(net.y_scaler_.inverse(net.y_scaler_.transform(Y)), Y)
    assert net.output_margin * net.y_scaler_.transform(Y).max() == pytest.approx(0.9)


def test_units_of_inputs_and_outputs_do_not_change_the_fit():
    X, T = _teacher(200, 3, 4, 2, 14)
    offset, scale = np.array([10.0, -200.0]), np.array([3.0, 50.0])
    plain = LMNetwork(hidden_sizes=(4,), max_epochs=15, seed=1).fit(X, T)
    phys = LMNetwork(hidden_sizes=(4,), max_epochs=15, seed=1).fit(X * 90.0 + 45.0, T * scale + offset)
    np.testing.assert_allclose(phys.predict(X * 90.0 + 45.0), plain.predict(X) * scale + offset,
                               rtol=1e-6, atol=1e-6 * scale.max())


def test_same_seed_same_network():
    X, T = _teacher(50, 2, 3, 2, 12)
    a = LMNetwork(hidden_sizes=(3, 5), max_epochs=30, seed=4).fit(X, T)
    b = LMNetwork(hidden_sizes=(3, 5), max_epochs=30, seed=4).fit(X, T)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))


def test_tiny_training_set_and_bad_input():
    X, T = _teacher(5, 4, 3, 6, 13)
    net = LMNetwork(hidden_sizes=(5, 20), max_epochs=20, seed=0).fit(X, T)
    assert np.all(np.isfinite(net.predict(X)))
    with pytest.raises(ValueError, match="hidden_sizes"):
        LMNetwork(hidden_sizes=(0,))
    with pytest.raises(ValueError, match="shape"):
        net.predict(X[:, :3])
    with pytest.raises(ValueError, match="before fit"):
        LMNetwork().predict(X)


def test_normal_equations_are_the_same_across_sample_chunks(monkeypatch):
    import learners.lm_network as lm

    X, T = _teacher(45, 3, 5, 4, 15)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    w = nguyen_widrow_init(3, 5, 4, 2)
    A_one, g_one = lm._normal_equations(w, X1, T, 5, 4)
    monkeypatch.setattr(lm, "JACOBIAN_CHUNK", 8)  # 6 chunks, the last one partial
    A_many, g_many = lm._normal_equations(w, X1, T, 5, 4)
    np.testing.assert_allclose(A_many, A_one, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g_many, g_one, rtol=1e-12, atol=1e-12)
    J = _numeric_jacobian(w, X, 5, 4)
    np.testing.assert_allclose(A_many, J.T @ J, atol=1e-8)


def test_screened_rejections_give_the_same_training_bit_for_bit(monkeypatch):
    # a small network with screening switched on for it (by default only large hidden blocks are screened)
    monkeypatch.setattr(lm_network, "SCREEN_MIN_SIZE", 0)
    X, T = _teacher(120, 3, 6, 2, 31)
    w0 = nguyen_widrow_init(3, 8, 2, 5)
    Xv, Tv = _teacher(30, 3, 6, 2, 32)
    plain = levenberg_marquardt(w0, X, T, 8, Xv, Tv, max_epochs=40, max_fail=40, screen_rejections=False)
    screened = levenberg_marquardt(w0, X, T, 8, Xv, Tv, max_epochs=40, max_fail=40)
    assert plain.n_screened == 0 and screened.n_screened >= 10  # most epochs: one rejected value, one accepted
    assert np.array_equal(screened.w, plain.w)
    assert screened.train_mse == plain.train_mse and screened.val_mse == plain.val_mse
    assert (screened.mu, screened.n_epochs, screened.stop_reason) == (plain.mu, plain.n_epochs, plain.stop_reason)


def test_the_factor_halves_compose_to_the_solve():
    X, T = _teacher(60, 3, 5, 2, 33)
    w = nguyen_widrow_init(3, 7, 2, 6)
    blocks = _normal_blocks(w, np.hstack([X, np.ones((len(X), 1))]), T, 7, 2)
    solver = _BlockSolver(4 * 7, 2, 8)
    g = blocks[3]
    step = solver.solve(*blocks, 0.01)
    solver._half_setup()
    np.testing.assert_allclose(solver.backward(solver.forward(g)), step, rtol=1e-9, atol=1e-12 * np.abs(step).max())
    A, _ = _normal_equations(w, np.hstack([X, np.ones((len(X), 1))]), T, 7, 2)
    v = np.random.default_rng(0).normal(size=len(g))
    # L^-1 (A + c I) L^-T = I: the halves are those of the factor
    M = np.column_stack([solver.forward((A + 0.01 * np.eye(len(g))) @ solver.backward(e)) for e in np.eye(len(g))])
    np.testing.assert_allclose(M @ v, v, rtol=1e-8, atol=1e-8)


def test_the_screen_declares_a_rejection_only_when_the_step_raises_the_cost():
    X, T = _teacher(80, 3, 5, 2, 34)
    X1 = np.hstack([X, np.ones((len(X), 1))])
    w = nguyen_widrow_init(3, 7, 2, 7)
    A_hh, A_ho, D, g = _normal_blocks(w, X1, T, 7, 2)
    solver = _BlockSolver(4 * 7, 2, 8)
    phi = 0.5 * float(np.sum((T - network_forward(w, X, 7, 2)[1]) ** 2))
    outcomes = set()
    for c_low in 10.0 ** np.arange(-6, 3):
        exact = solver.solve(A_hh, A_ho, D, g, c_low)
        rejected = 0.5 * float(np.sum((T - network_forward(w + exact, X, 7, 2)[1]) ** 2)) >= phi
        solver.factor(A_hh, A_ho, D, 10.0 * c_low)
        screened = lm_network._screen_rejection(solver, g, c_low, w, phi, X1, T, 7, 2, 0.0)
        assert rejected or not screened
        outcomes.add((rejected, screened))
    assert (True, True) in outcomes and (False, False) in outcomes  # both cases occur on this problem


def test_screened_rejections_in_residual_space_give_the_same_training_bit_for_bit(monkeypatch):
    monkeypatch.setattr(lm_network, "SCREEN_MIN_SIZE", 0)
    X, T = _teacher(20, 3, 4, 2, 35)
    T = 0.5 * T + 0.3 * np.random.default_rng(2).uniform(-1.0, 1.0, size=T.shape)  # not exactly learnable
    w0 = nguyen_widrow_init(3, 15, 2, 8)  # 92 weights, 40 residuals
    plain = levenberg_marquardt(w0, X, T, 15, max_epochs=40, screen_rejections=False)
    screened = levenberg_marquardt(w0, X, T, 15, max_epochs=40)
    assert screened.n_screened >= 5
    assert np.array_equal(screened.w, plain.w) and screened.train_mse == plain.train_mse
    assert (screened.mu, screened.n_epochs, screened.stop_reason) == (plain.mu, plain.n_epochs, plain.stop_reason)


def test_residual_system_jacobian_products_match_finite_differences():
    X, T = _teacher(9, 3, 4, 2, 36)
    w = nguyen_widrow_init(3, 5, 2, 9)
    system = _ResidualSystem(w, np.hstack([X, np.ones((len(X), 1))]), T, 5, 2)
    v = np.random.default_rng(1).normal(size=len(w))
    np.testing.assert_allclose(system.jv(v).ravel(), _numeric_jacobian(w, X, 5, 2) @ v, rtol=1e-6, atol=1e-8)
