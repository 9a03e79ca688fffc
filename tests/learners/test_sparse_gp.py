import numpy as np
import pytest

from learners.checks import check_learner
from learners.oesgp import OESGP
from learners.sparse_gp import SparseOnlineGP


def _data(n=40, d=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    return X, Y


def _k(A, B, ell, sv):
    return sv * np.exp(-0.5 * ((A[:, None, :] - B[None, :, :]) ** 2).sum(-1) / ell**2)


def test_eps_zero_and_room_for_every_sample_is_the_full_gp():
    X, Y = _data()
    ell, sv, nv = 1.3, 0.7, 0.05
    gp = SparseOnlineGP(3, 2, length_scale=ell, signal_var=sv, noise_var=nv, eps=0.0, capacity=len(X))
    for x, y in zip(X, Y):
        gp.learn_one(x, y)
    Xt = np.random.default_rng(1).normal(size=(15, 3))
    A = np.linalg.inv(_k(X, X, ell, sv) + nv * np.eye(len(X)))
    Ks = _k(Xt, X, ell, sv)
    mean_full = Ks @ A @ Y
    var_full = sv - np.einsum("ij,jk,ik->i", Ks, A, Ks)
    mean, var = gp.predict_many(Xt)
    np.testing.assert_allclose(mean, mean_full, rtol=0, atol=1e-12)
    np.testing.assert_allclose(var, var_full, rtol=0, atol=1e-12)
    m0, v0 = gp.predict_var_one(Xt[0])
    np.testing.assert_allclose(m0, mean_full[0], atol=1e-12)
    assert v0 == pytest.approx(var_full[0], abs=1e-12)
    # Q is the inverse Gram matrix of the basis
    np.testing.assert_allclose(gp.Q @ _k(gp.basis, gp.basis, ell, sv), np.eye(len(X)), atol=1e-8)


def test_basis_never_exceeds_capacity_and_q_stays_the_inverse_gram():
    X, Y = _data(200, seed=2)
    gp = SparseOnlineGP(3, 2, length_scale=0.8, eps=1e-3, capacity=15)
    for x, y in zip(X, Y):
        gp.learn_one(x, y)
        assert len(gp.basis) <= 15
    assert gp.n_removed > 0 and len(gp.basis) == 15
    np.testing.assert_allclose(gp.Q @ _k(gp.basis, gp.basis, 0.8, 1.0), np.eye(15), atol=1e-6)


def test_removal_drops_the_least_score_vector():
    X, Y = _data(60, seed=3)
    small = SparseOnlineGP(3, 2, eps=0.0, capacity=10, length_scale=0.7, update_rule="csato_opper")
    for x, y in zip(X[:10], Y[:10]):
        small.learn_one(x, y)
    drops = set()
    for x, y in zip(X[10:], Y[10:]):
        big = SparseOnlineGP.from_state(small.state_dict())
        big.capacity = 11
        big.learn_one(x, y)
        score = np.sum(big.alpha**2, axis=1) / (np.diag(big.Q) + np.diag(big.C))
        np.testing.assert_allclose(big.scores(), score, rtol=1e-12)
        drop = int(np.argmin(score))
        drops.add(drop)
        small.learn_one(x, y)
        np.testing.assert_array_equal(small.basis, np.delete(big.basis, drop, axis=0))
    assert len(drops) > 3  # old and new vectors were dropped, not always the newest


def test_adding_then_removing_a_point_equals_the_sparse_update():
    # Csato-Opper: deleting the vector just added is the projection (sparse) update of that sample
    X, Y = _data(12, seed=4)
    a = SparseOnlineGP(3, 2, eps=0.0, capacity=20, update_rule="csato_opper")
    for x, y in zip(X[:8], Y[:8]):
        a.learn_one(x, y)
    b = SparseOnlineGP.from_state(a.state_dict())
    a.learn_one(X[8], Y[8])
    a._remove(len(a.basis) - 1)
    b.eps = np.inf  # every sample takes the sparse update
    b.learn_one(X[8], Y[8])
    for name in ("alpha", "C", "Q", "basis"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10)


def test_a_sample_within_the_basis_span_takes_the_sparse_update():
    gp = SparseOnlineGP(1, 1, eps=1e-3, capacity=10)
    gp.learn_one(np.array([0.0]), np.array([1.0]))
    gp.learn_one(np.array([0.0]), np.array([3.0]))  # novelty 0: no new basis vector
    assert len(gp.basis) == 1 and gp.n_full_updates == 1
    # two observations of y at the same point: the posterior mean there is (1 + 3) / (2 + noise / k)
    assert gp.predict_one(np.array([0.0]))[0] == pytest.approx(4.0 / (2.0 + 0.01), rel=1e-12)


@pytest.mark.parametrize("capacity", [0, -3, 2.5])
def test_capacity_below_one_is_a_named_error(capacity):
    with pytest.raises(ValueError, match="capacity"):
        SparseOnlineGP(2, 1, capacity=capacity)
    with pytest.raises(ValueError, match="capacity"):
        OESGP(2, 1, n_units=5, capacity=capacity)


def test_sparse_gp_and_oesgp_pass_generic_checks():
    X, Y = _data(20)
    check_learner(lambda s: SparseOnlineGP(3, 2, capacity=8), X, Y)
    check_learner(lambda s: OESGP(3, 2, n_units=12, capacity=8, seed=s), X, Y)


def test_oesgp_is_the_gp_on_the_reservoir_states():
    X, Y = _data(40)
    m = OESGP(3, 2, n_units=15, leak_rate=0.5, eps=0.0, capacity=40, length_scale=1.5, seed=5)
    for x, y in zip(X[:30], Y[:30]):
        m.predict_one(x)
        m.learn_one(x, y)
    S = m.reservoir.run(X[:30])
    np.testing.assert_allclose(m.gp.basis, S, atol=1e-14)  # eps 0: every state joined the basis
    s_next = m.reservoir.next_state(S[-1], X[30])
    mean, var = m.predict_var_one(X[30])
    np.testing.assert_allclose(mean, m.gp.predict_one(s_next), atol=1e-14)
    assert var == pytest.approx(m.gp.predict_var_one(s_next)[1], abs=1e-14)
    # the variance is small at a training state and near the prior far from them
    assert m.gp.predict_var_one(S[5])[1] < 0.05 < 0.9 < m.gp.predict_var_one(S[5] + 5.0)[1]


def test_oesgp_defaults_follow_otl():
    m = OESGP(2, 1)
    assert (m.reservoir.n_units, m.reservoir.leak_rate, m.gp.noise_var, m.gp.eps, m.gp.capacity,
            m.gp.length_scale) == (100, 0.1, 0.01, 1e-3, 200, 1.0)
    assert np.count_nonzero(m.reservoir.W) / m.reservoir.W.size == pytest.approx(0.1, abs=0.02)
    assert np.max(np.abs(np.linalg.eigvals(m.reservoir.W))) == pytest.approx(0.9, rel=1e-9)


@pytest.mark.parametrize("x, joins", [(0.099, False), (0.101, True)])
def test_novelty_threshold_is_eps_times_k_xx(x, joins):
    # one basis vector at 0, RBF length 1: novelty of x is 1 - exp(-x^2); eps 0.01 puts the edge at x = 0.10025
    gp = SparseOnlineGP(1, 1, eps=0.01, signal_var=2.0, capacity=10)
    gp.learn_one(np.array([0.0]), np.array([1.0]))
    gp.learn_one(np.array([x]), np.array([1.0]))
    assert (len(gp.basis) == 2) is joins


# -- OTL's rule (H. Soh's OTL, SOGP::train and reduceBasisVectorSet), worked by hand ------------------

def _rbf1(a, b, ell=1.0):
    return float(np.exp(-0.5 * (a - b) ** 2 / ell**2))


def test_otl_sparse_update_is_scaled_by_eta_as_worked_by_hand():
    # one basis vector at 0 (y = 1), then a sample at d with k = 0.9, within the span (gamma 0.19 < eps 0.5)
    nv, d = 0.1, float(np.sqrt(-2.0 * np.log(0.9)))
    gp = SparseOnlineGP(1, 1, noise_var=nv, eps=0.5, capacity=5)
    gp.learn_one(np.array([0.0]), np.array([1.0]))
    # first sample: alpha = y / (k + nv), C = -1 / (k + nv), Q = 1 / k (k(x, x) = 1)
    assert gp.alpha[0, 0] == pytest.approx(1 / 1.1, rel=1e-15)
    assert gp.C[0, 0] == pytest.approx(-1 / 1.1, rel=1e-15)
    assert gp.Q[0, 0] == pytest.approx(1.0, rel=1e-15)
    gp.learn_one(np.array([d]), np.array([2.0]))
    k = 0.9
    C0, a0 = -1 / 1.1, 1 / 1.1
    s2 = 1 + k * C0 * k                  # sigma^2(x) = k(x, x) + k C k
    r = -1 / (s2 + nv)
    q = (2.0 - k * a0) * (-r)
    gamma = 1 - k * 1.0 * k              # k(x, x) - k Q k
    eta = 1 / (1 + gamma * r)
    s = C0 * k + 1.0 * k                 # C k + Q k
    assert len(gp.basis) == 1
    assert gp.alpha[0, 0] == pytest.approx(a0 + eta * s * q, rel=1e-13)
    assert gp.C[0, 0] == pytest.approx(C0 + r * eta * s * s, rel=1e-13)
    # r = -1 / (1 - 0.81 / 1.1 + 0.1) = -11 / 4, eta = 1 / (1 - 0.19 * 11 / 4): a factor of about 2 here
    assert r == pytest.approx(-2.75, rel=1e-14) and eta == pytest.approx(1 / 0.4775, rel=1e-14)
    # the former rule is the same step without eta
    old = SparseOnlineGP(1, 1, noise_var=nv, eps=0.5, capacity=5, update_rule="csato_opper")
    old.learn_one(np.array([0.0]), np.array([1.0]))
    old.learn_one(np.array([d]), np.array([2.0]))
    assert old.alpha[0, 0] == pytest.approx(a0 + s * q, rel=1e-13)


def test_otl_removal_of_a_basis_vector_as_worked_by_hand():
    # capacity 1: two novel samples, the second joins, then the vector of least score |a|^2 / (Q_ii + C_ii) goes
    nv, x1, x2, y1, y2 = 0.1, 0.0, 1.0, 1.0, -0.5
    gp = SparseOnlineGP(1, 1, noise_var=nv, eps=1e-3, capacity=1)
    gp.learn_one(np.array([x1]), np.array([y1]))
    gp.learn_one(np.array([x2]), np.array([y2]))
    k = _rbf1(x1, x2)
    a1, c1, q1 = y1 / (1 + nv), -1 / (1 + nv), 1.0
    # full update by hand (2 x 2)
    s2 = 1 + k * c1 * k
    r = -1 / (s2 + nv)
    q = (y2 - k * a1) * (-r)
    e = q1 * k
    gamma = 1 - k * e
    s = np.array([c1 * k, 1.0])
    alpha = np.array([a1, 0.0]) + s * q
    C = np.array([[c1, 0], [0, 0]]) + r * np.outer(s, s)
    Q = np.array([[q1, 0], [0, 0]]) + np.outer([e, -1.0], [e, -1.0]) / gamma
    score = alpha**2 / (np.diag(Q) + np.diag(C))
    i = int(np.argmin(score))
    j = 1 - i
    a_s, c_s, q_s, C_s, Q_s = alpha[i], C[i, i], Q[i, i], C[j, i], Q[j, i]
    alpha_new = alpha[j] - a_s * (Q_s + C_s) / (q_s + c_s)
    C_new = C[j, j] + Q_s**2 / q_s - (Q_s + C_s) ** 2 / (q_s + c_s)
    Q_new = Q[j, j] - Q_s**2 / q_s
    assert len(gp.basis) == 1 and gp.n_removed == 1
    assert gp.basis[0, 0] == [x1, x2][j]
    assert gp.alpha[0, 0] == pytest.approx(alpha_new, rel=1e-12)
    assert gp.C[0, 0] == pytest.approx(C_new, rel=1e-12)
    assert gp.Q[0, 0] == pytest.approx(Q_new, rel=1e-12)
    # the former removal (Csato-Opper as this module had it) gives another answer on the same samples
    old = SparseOnlineGP(1, 1, noise_var=nv, eps=1e-3, capacity=1, update_rule="csato_opper")
    old.learn_one(np.array([x1]), np.array([y1]))
    old.learn_one(np.array([x2]), np.array([y2]))
    assert abs(old.alpha[0, 0] - alpha_new) > 1e-3


def test_otl_rule_keeps_q_the_inverse_gram_under_removals():
    X, Y = _data(200, seed=2)
    gp = SparseOnlineGP(3, 2, length_scale=0.8, eps=1e-3, capacity=15)
    for x, y in zip(X, Y):
        gp.learn_one(x, y)
        assert len(gp.basis) <= 15
    assert gp.n_removed > 0
    np.testing.assert_allclose(gp.Q @ _k(gp.basis, gp.basis, 0.8, 1.0), np.eye(15), atol=1e-6)


def test_unknown_update_rule_is_named():
    with pytest.raises(ValueError, match="update_rule"):
        SparseOnlineGP(1, 1, update_rule="fast")


def test_otl_dropping_the_new_vector_equals_adding_then_removing_it():
    """The closed form taken when the vector just added would be the one removed: OTL's two steps again."""
    X, Y = _data(120, seed=6)
    gp = SparseOnlineGP(3, 2, length_scale=0.9, eps=1e-3, capacity=8)
    taken = 0
    for x, y in zip(X, Y):
        ref = SparseOnlineGP.from_state(gp.state_dict())
        gp.learn_one(x, y)
        if ref.n_full_updates + 1 == gp.n_full_updates and len(ref.basis) == ref.capacity:
            # OTL's own steps on the copy: add, then remove the least-score vector
            k = ref._k(x)
            Ck, e = ref.C @ k, ref.Q @ k
            r = -1.0 / (max(1.0 + k @ Ck, 1e-12) + ref.noise_var)
            ref._add_basis(x, k, Ck, e, (y - k @ ref.alpha) * (-r), r, 1.0 - k @ e)
            drop = int(np.argmin(ref.scores()))
            ref._remove_otl(drop)
            taken += drop == ref.capacity  # the new vector was the one removed
            for name in ("alpha", "C", "Q", "basis"):
                scale = max(1.0, np.abs(getattr(ref, name)).max())
                np.testing.assert_allclose(getattr(gp, name), getattr(ref, name), rtol=0, atol=1e-9 * scale)
    assert taken > 5  # the closed form was exercised
