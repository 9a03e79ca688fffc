import numpy as np
import pytest
import scipy.linalg

from learners.lssvm import (
    DEFAULT_C_GRID,
    DEFAULT_GAMMA_GRID,
    LSSVMRegressor,
    MinMaxScaler,
    loo_grid,
    lssvm_loo_residuals,
    lssvm_solve,
    rbf_kernel,
)


def _problem(n, seed, d=3):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n, d))
    Y = np.column_stack([np.sin(2.0 * X[:, 0]) + 0.5 * X[:, 1], X[:, 1] * X[:, 2] - X[:, 0] ** 2])
    return X, Y + rng.normal(size=Y.shape) * 0.05


def _refit_loo(Z, y, C, gamma):
    """Leave each sample out, solve eq 1.15 on the rest, predict it: the definition of LOO."""
    res = np.empty(len(Z))
    for i in range(len(Z)):
        keep = np.arange(len(Z)) != i
        alpha, b = lssvm_solve(rbf_kernel(Z[keep], Z[keep], gamma), y[keep], C)
        res[i] = y[i] - (rbf_kernel(Z[i:i + 1], Z[keep], gamma) @ alpha + b)[0]
    return res


def test_rbf_kernel_closed_form():
    a = np.array([[0.0, 0.0], [1.0, 2.0]])
    b = np.array([[1.0, 0.0]])
    np.testing.assert_allclose(rbf_kernel(a, b, 0.5), [[np.exp(-0.5)], [np.exp(-0.5 * 4.0)]])


def test_solution_satisfies_the_bordered_system():
    X, Y = _problem(25, 0)
    K = rbf_kernel(X, X, 0.7)
    C = 8.0
    alpha, b = lssvm_solve(K, Y, C)
    n = len(X)
    A = np.block([[K + np.eye(n) / C, np.ones((n, 1))], [np.ones((1, n)), np.zeros((1, 1))]])
    for j in range(Y.shape[1]):
        np.testing.assert_allclose(A @ np.append(alpha[:, j], b[j]), np.append(Y[:, j], 0.0), atol=1e-10)


def test_loo_residuals_equal_explicit_refits():
    X, Y = _problem(18, 1)
    c_grid = np.array([1.0, 16.0, 1024.0])
    for gamma in (0.25, 2.0):
        K = rbf_kernel(X, X, gamma)
        lam, V = scipy.linalg.eigh(K)
        grid = loo_grid(lam, V, Y, c_grid)
        for c_i, C in enumerate(c_grid):
            direct = lssvm_loo_residuals(K, Y, C)
            for j in range(Y.shape[1]):
                refit = _refit_loo(X, Y[:, j], C, gamma)
                np.testing.assert_allclose(grid[c_i, :, j], refit, rtol=1e-7, atol=1e-9)
                np.testing.assert_allclose(direct[:, j], refit, rtol=1e-7, atol=1e-9)


def test_selected_hyperparameters_are_the_grid_minimisers_of_the_loo_error():
    X, Y = _problem(20, 2)
    c_grid = 2.0 ** np.array([0, 4, 8, 12])
    gamma_grid = 2.0 ** np.array([-5, -2, 1])
    model = LSSVMRegressor(c_grid=c_grid, gamma_grid=gamma_grid, seed=0).fit(X, Y)
    Z = MinMaxScaler.fit(X).transform(X)
    loo = np.empty((len(gamma_grid), len(c_grid), Y.shape[1]))
    for g, gamma in enumerate(gamma_grid):
        for c, C in enumerate(c_grid):
            for j in range(Y.shape[1]):
                loo[g, c, j] = np.mean(_refit_loo(Z, Y[:, j], C, gamma) ** 2)
    np.testing.assert_allclose(model.loo_mse_, loo, rtol=1e-6)
    for j in range(Y.shape[1]):
        g, c = np.unravel_index(np.argmin(loo[:, :, j]), loo.shape[:2])
        assert (model.gamma_[j], model.C_[j]) == (gamma_grid[g], c_grid[c])
    # the final machine of each axis is eq 1.15 with its own selected values
    for j in range(Y.shape[1]):
        alpha, b = lssvm_solve(rbf_kernel(Z, Z, model.gamma_[j]), Y[:, j], model.C_[j])
        np.testing.assert_allclose(model.alpha_[:, j], alpha, rtol=1e-9, atol=1e-9)
        pred = rbf_kernel(Z, Z, model.gamma_[j]) @ alpha + b
        np.testing.assert_allclose(model.predict(X)[:, j], pred, rtol=1e-9, atol=1e-9)


def test_default_grid_is_the_papers():
    assert DEFAULT_C_GRID[0] == 1.0 and DEFAULT_C_GRID[-1] == 2.0**16 and len(DEFAULT_C_GRID) == 17
    assert DEFAULT_GAMMA_GRID[0] == 2.0**-11 and DEFAULT_GAMMA_GRID[-1] == 2.0 and len(DEFAULT_GAMMA_GRID) == 13


def test_inputs_are_rescaled_from_training_ranges():
    X, Y = _problem(40, 3)
    a = LSSVMRegressor(seed=0).fit(X, Y)
    scale, shift = np.array([100.0, 0.01, 3.0]), np.array([5.0, -1.0, 40.0])  # e.g. degrees vs radians
    b = LSSVMRegressor(seed=0).fit(X * scale + shift, Y)
    X_new, _ = _problem(10, 4)
    np.testing.assert_allclose(a.predict(X_new), b.predict(X_new * scale + shift), rtol=1e-8, atol=1e-8)
    np.testing.assert_array_equal(a.C_, b.C_)


def test_generalises_on_a_smooth_function():
    X, Y = _problem(300, 5)
    X_test, Y_test = _problem(300, 6)
    model = LSSVMRegressor(seed=0).fit(X, Y)
    nmse = np.mean((model.predict(X_test) - Y_test) ** 2, axis=0) / Y_test.var(axis=0)
    assert np.all(nmse < 0.05)


def test_selection_on_a_subset_then_a_full_solve():
    X, Y = _problem(120, 7)
    model = LSSVMRegressor(gamma_grid=2.0 ** np.arange(-3, 2), selection_size=50, seed=1).fit(X, Y)
    assert len(model.selection_index_) == 50 and len(np.unique(model.selection_index_)) == 50
    Z = MinMaxScaler.fit(X).transform(X)
    for j in range(Y.shape[1]):
        K = rbf_kernel(Z, Z, model.gamma_[j])
        # the machine solves eq 1.15 on all 120 samples: residuals equal alpha / C, and sum(alpha) = 0
        res = Y[:, j] - (K @ model.alpha_[:, j] + model.b_[j])
        np.testing.assert_allclose(res, model.alpha_[:, j] / model.C_[j], atol=1e-8)
        assert abs(model.alpha_[:, j].sum()) < 1e-8


def test_tiny_training_set():
    X, Y = _problem(5, 8)
    model = LSSVMRegressor(seed=0).fit(X, Y)
    assert np.all(np.isfinite(model.predict(X)))
    assert np.all(np.isfinite(model.loo_mse_))


def test_bad_input():
    X, Y = _problem(10, 9)
    with pytest.raises(ValueError, match="Y"):
        LSSVMRegressor(seed=0).fit(X, Y[:5])
    with pytest.raises(ValueError, match="before fit"):
        LSSVMRegressor(seed=0).predict(X)
    model = LSSVMRegressor(seed=0).fit(X, Y)
    with pytest.raises(ValueError, match="shape"):
        model.predict(X[:, :2])
    X_bad = X.copy()
    X_bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        LSSVMRegressor(seed=0).fit(X_bad, Y)


def test_training_cap_solves_on_a_seeded_subset():
    X, Y = _problem(80, 10)
    grid = dict(c_grid=2.0 ** np.array([2, 8]), gamma_grid=2.0 ** np.array([-2, 0]))
    capped = LSSVMRegressor(max_train_size=30, seed=3, **grid).fit(X, Y)
    assert capped.alpha_.shape == (30, 2) and len(np.unique(capped.train_index_)) == 30
    sub = LSSVMRegressor(seed=0, **grid).fit(X[capped.train_index_], Y[capped.train_index_])
    np.testing.assert_allclose(capped.predict(X), sub.predict(X), rtol=1e-10, atol=1e-10)
    with pytest.raises(ValueError, match="max_train_size"):
        LSSVMRegressor(max_train_size=1)


@pytest.mark.parametrize("copy_bytes", [2**30, 0])
def test_axes_on_one_gamma_with_different_c_each_solve_on_the_unchanged_kernel(monkeypatch, copy_bytes):
    import learners.lssvm as lssvm

    monkeypatch.setattr(lssvm, "KERNEL_COPY_BYTES", copy_bytes)  # 0: the kernel is recomputed for every C
    rng = np.random.default_rng(11)
    X = rng.uniform(-1.0, 1.0, size=(70, 2))
    smooth = np.sin(2.0 * X[:, 0])
    # one noiseless axis (large C wins), two noisy ones (smaller C): three axes, one gamma
    Y = np.column_stack([smooth, smooth + rng.normal(size=70) * 0.5, smooth + rng.normal(size=70) * 0.3])
    model = LSSVMRegressor(gamma_grid=np.array([1.0]), seed=0).fit(X, Y)
    assert len(np.unique(model.C_)) >= 2
    Z = MinMaxScaler.fit(X).transform(X)
    for C in np.unique(model.C_):
        axes = np.flatnonzero(model.C_ == C)  # the axes that share (C, gamma) are solved together
        alpha, b = lssvm_solve(rbf_kernel(Z, Z, 1.0), Y[:, axes], C)
        np.testing.assert_array_equal(model.alpha_[:, axes], alpha)
        np.testing.assert_array_equal(model.b_[axes], b)
