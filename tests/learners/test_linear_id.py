import numpy as np
import pytest

from learners.checks import check_learner
from learners.linear_id import (
    RecursiveLeastSquares,
    independent_columns,
    ordinary_least_squares,
    residual_variance,
    weighted_least_squares,
)

P = 10  # parameters of one rigid body (mass, first moments, inertia), as in a one-link regressor


def _synthetic(n, rng, noise_std=None, extra_dependent=False):
    D = rng.normal(size=(n, 6, P))
    phi = rng.normal(size=P) * 2.0
    if extra_dependent:
        # a column that is a combination of others: unidentifiable, as non-base parameters are
        D = np.concatenate([D, (D[..., 0] - 2.0 * D[..., 3])[..., None]], axis=-1)
    w = D[..., :P] @ phi
    if noise_std is not None:
        w = w + rng.normal(size=w.shape) * noise_std
    return D, w, phi


def test_noise_free_data_recovers_the_parameters_exactly():
    rng = np.random.default_rng(0)
    D, w, phi = _synthetic(20, rng)
    fit = weighted_least_squares(D, w)
    np.testing.assert_allclose(fit.params, phi, atol=1e-6)
    np.testing.assert_allclose(fit.predict(D), w, atol=1e-9)
    np.testing.assert_allclose(fit.predict(D[3]), w[3], atol=1e-9)
    # exact data: the residual variances are at round-off level
    assert np.all(fit.noise_var < 1e-20 * np.mean(w**2, axis=0))


def test_base_columns_of_a_rank_deficient_regressor():
    rng = np.random.default_rng(1)
    D, w, phi = _synthetic(20, rng, extra_dependent=True)
    cols = independent_columns(D)
    assert len(cols) == P
    # column P = column 0 - 2 column 3: a base set drops exactly one of the three, and keeps the rest
    linked = {0, 3, P}
    assert len(linked - set(cols.tolist())) == 1
    assert set(range(P + 1)) - linked <= set(cols.tolist())
    assert np.linalg.matrix_rank(D[..., cols].reshape(-1, P)) == P
    fit = weighted_least_squares(D, w, columns=np.arange(P))
    np.testing.assert_allclose(fit.params, phi, atol=1e-6)
    base = weighted_least_squares(D, w, columns=cols)
    np.testing.assert_allclose(base.predict(D), w, atol=1e-8)


def test_per_axis_weights_match_a_hand_computation():
    # one parameter seen by two axes: D_i = [[1], [1]], so OLS is the mean of all readings
    D = np.ones((3, 2, 1))
    w = np.array([[1.0, 10.0], [2.0, 12.0], [3.0, 14.0]])
    phi_ols = (1 + 2 + 3 + 10 + 12 + 14) / 6.0  # = 7
    assert ordinary_least_squares(D, w)[0] == pytest.approx(phi_ols)
    # residuals axis 0: -6, -5, -4 -> 77 ; axis 1: 3, 5, 7 -> 83 ; dof = 3 - 1/2
    var = np.array([77.0, 83.0]) / 2.5
    np.testing.assert_allclose(residual_variance(D, w, [phi_ols]), var)
    fit = weighted_least_squares(D, w)
    np.testing.assert_allclose(fit.noise_var, var)
    w0, w1 = 1.0 / var
    phi_wls = (w0 * 6.0 + w1 * 36.0) / (3 * (w0 + w1))  # eq 1.11 for this regressor
    assert fit.params[0] == pytest.approx(phi_wls, rel=1e-12)


def test_weighted_solution_equals_eq_1_11_on_noisy_data():
    rng = np.random.default_rng(2)
    D, w, _ = _synthetic(200, rng, noise_std=np.array([0.5, 0.5, 0.5, 0.01, 0.01, 0.01]))
    fit = weighted_least_squares(D, w)
    delta, Y = D.reshape(-1, P), w.reshape(-1)
    phi_ols = np.linalg.solve(delta.T @ delta, delta.T @ Y)
    res = w - D @ phi_ols
    var = np.sum(res**2, axis=0) / (200 - P / 6)
    Omega = np.diag(np.tile(1.0 / var, 200))
    phi_wls = np.linalg.solve(delta.T @ Omega @ delta, delta.T @ Omega @ Y)
    np.testing.assert_allclose(fit.noise_var, var, rtol=1e-10)
    np.testing.assert_allclose(fit.params, phi_wls, rtol=1e-9, atol=1e-12)
    # the noise std ratio is 50 (variance 2500); the OLS residuals of the torque axes also carry some
    # of the force noise through the shared parameters, so the estimated ratio is smaller but large
    assert np.all(var[:3] / var[3:].max() > 100)


def test_weighting_helps_with_unequal_axis_noise():
    rng = np.random.default_rng(3)
    err_ols, err_wls = [], []
    for _ in range(20):
        D, w, phi = _synthetic(60, rng, noise_std=np.array([2.0, 2.0, 2.0, 0.02, 0.02, 0.02]))
        err_ols.append(np.sum((ordinary_least_squares(D, w) - phi) ** 2))
        err_wls.append(np.sum((weighted_least_squares(D, w).params - phi) ** 2))
    assert np.mean(err_wls) < 0.5 * np.mean(err_ols)


def test_known_noise_variances_are_used_as_given():
    rng = np.random.default_rng(4)
    D, w, _ = _synthetic(30, rng, noise_std=0.1)
    var = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    fit = weighted_least_squares(D, w, noise_var=var)
    sw = 1.0 / np.sqrt(var)
    expected, *_ = np.linalg.lstsq((D * sw[:, None]).reshape(-1, P), (w * sw).ravel(), rcond=None)
    np.testing.assert_allclose(fit.params, expected, rtol=1e-12)
    with pytest.raises(ValueError, match="noise_var"):
        weighted_least_squares(D, w, noise_var=np.zeros(6))


def test_rls_converges_to_the_batch_estimate():
    rng = np.random.default_rng(5)
    D, w, _ = _synthetic(300, rng, noise_std=np.array([0.3, 0.3, 0.3, 0.02, 0.02, 0.02]))
    batch = weighted_least_squares(D, w)
    rls = RecursiveLeastSquares(P, weights=batch.weights, initial_cov=1e8)
    for Di, wi in zip(D, w):
        rls.learn_one(Di.ravel(), wi)
    np.testing.assert_allclose(rls.params, batch.params, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(rls.predict(D[:5]), batch.predict(D[:5]), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rls.predict_one(D[0].ravel()), batch.predict(D[0]), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("forgetting", [1.0, 0.97])
def test_rls_equals_its_closed_form_cost_minimiser(forgetting):
    rng = np.random.default_rng(6)
    D, w, _ = _synthetic(40, rng, noise_std=0.2)
    weights = rng.uniform(0.5, 4.0, size=6)
    delta0, phi0 = 10.0, rng.normal(size=P)
    rls = RecursiveLeastSquares(P, weights=weights, forgetting=forgetting, initial_cov=delta0,
                                initial_params=phi0)
    for Di, wi in zip(D, w):
        rls.learn_one(Di.ravel(), wi)
    n = len(D)
    age = forgetting ** (n - 1 - np.arange(n))  # lam^(l - i) for samples i = 1 .. l
    A = forgetting**n * np.eye(P) / delta0
    b = forgetting**n * phi0 / delta0
    for a_i, Di, wi in zip(age, D, w):
        A += a_i * Di.T @ np.diag(weights) @ Di
        b += a_i * Di.T @ np.diag(weights) @ wi
    np.testing.assert_allclose(rls.params, np.linalg.solve(A, b), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(rls.cov, np.linalg.inv(A), rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("forgetting", [1.0, 0.97])
@pytest.mark.parametrize("block", [1, 5, 16])
def test_rls_in_blocks_equals_the_per_sample_updates(forgetting, block):
    rng = np.random.default_rng(8)
    D, w, _ = _synthetic(53, rng, noise_std=0.2)  # 53: the last block is short
    weights = rng.uniform(0.5, 4.0, size=6)
    cols = np.arange(P - 1)  # a column left out: learn_block selects the columns like learn_one

    def make():
        return RecursiveLeastSquares(P, weights=weights, forgetting=forgetting, initial_cov=10.0, columns=cols,
                                     initial_params=np.linspace(-1.0, 1.0, P - 1))

    single, blocks = make(), make()
    for Di, wi in zip(D, w):
        single.learn_one(Di.ravel(), wi)
    blocks.learn_block(D[:7], w[:7], block=block)  # two calls: the second goes on from the first's state
    blocks.learn_block(D[7:], w[7:], block=block)
    assert blocks.n_seen == single.n_seen == len(D)
    if block == 1:  # the same products as rls_update, in the same order
        assert np.array_equal(blocks.params, single.params) and np.array_equal(blocks.cov, single.cov)
    np.testing.assert_allclose(blocks.params, single.params, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(blocks.cov, single.cov, rtol=1e-10, atol=1e-12 * np.abs(single.cov).max())


def test_rls_in_blocks_takes_the_first_samples_one_at_a_time():
    rng = np.random.default_rng(9)
    D, w, _ = _synthetic(30, rng, noise_std=0.2)
    single, blocks = RecursiveLeastSquares(P, initial_cov=1e6), RecursiveLeastSquares(P, initial_cov=1e6)
    for Di, wi in zip(D, w):
        single.learn_one(Di.ravel(), wi)
    blocks.learn_block(D, w, block=8, single_first=len(D))
    assert np.array_equal(blocks.params, single.params) and np.array_equal(blocks.cov, single.cov)
    with pytest.raises(ValueError, match="block"):
        blocks.learn_block(D, w, block=0)


def test_rls_with_base_columns_ignores_the_others():
    rng = np.random.default_rng(7)
    D, w, phi = _synthetic(50, rng, extra_dependent=True)
    rls = RecursiveLeastSquares(P + 1, columns=np.arange(P))
    for Di, wi in zip(D, w):
        rls.learn_one(Di.ravel(), wi)
    np.testing.assert_allclose(rls.params, phi, atol=1e-6)


def test_rls_follows_the_learner_protocol():
    rng = np.random.default_rng(8)
    D, w, _ = _synthetic(12, rng, noise_std=0.1)
    X = D.reshape(len(D), -1)
    check_learner(lambda seed: RecursiveLeastSquares(P, weights=np.arange(1.0, 7.0), forgetting=0.99,
                                                     seed=seed), X, w)


def test_constructor_rejects_bad_settings():
    with pytest.raises(ValueError, match="forgetting"):
        RecursiveLeastSquares(P, forgetting=0.0)
    with pytest.raises(ValueError, match="weights"):
        RecursiveLeastSquares(P, weights=-np.ones(6))
    with pytest.raises(ValueError, match="columns"):
        RecursiveLeastSquares(P, columns=[0, P])
    with pytest.raises(ValueError, match="non-finite"):
        weighted_least_squares(np.full((3, 6, 2), np.nan), np.zeros((3, 6)))
