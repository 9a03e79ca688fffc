import numpy as np
import pytest

from common.errors import ConfigError
from learners.checks import check_learner
from learners.lwpr import LWPR, bench_lwpr


# -- a field-by-field reference, written from the library's per-field routines ---------------------
class _RefField:
    """One receptive field updated by plain per-field loops (the library's update order, diagonal D)."""

    def __init__(self, model, x, y, template=None):
        N = model.N
        if template is None:
            self.M = np.sqrt(model.init_D).copy()
            self.alpha = model.init_alpha.copy()
            self.beta0 = y
            nreg = 2 if N > 1 else 1
        else:
            self.M, self.alpha, self.beta0 = template.M.copy(), template.alpha.copy(), template.beta0
            nreg = template.nreg
        self.D = self.M ** 2
        self.c = x.copy()
        self.nreg = nreg
        self.mean_x = np.zeros(N)
        self.sum_e2 = 0.0
        self.trust = False
        self.U = [np.eye(N)[:, j].copy() for j in range(nreg)]
        self.P = [np.eye(N)[:, j].copy() for j in range(nreg)]
        self.SXY = [np.zeros(N) for _ in range(nreg)]
        self.SSX = [np.zeros(N) for _ in range(nreg)]
        self.beta = [0.0] * nreg
        self.SSs2 = [1e-10] * nreg
        self.SSY = [0.0] * nreg
        self.H = [0.0] * nreg
        self.r = [0.0] * nreg
        self.sum_w = [1e-10] * nreg
        self.sum_e_cv2 = [0.0] * nreg
        self.n_data = [1e-10] * nreg
        self.lam = [model.init_lambda] * nreg
        self.s = [0.0] * nreg

    def project(self, x):
        s = []
        for j in range(self.nreg):
            s.append(float(self.U[j] @ x))
            x = x - self.P[j] * s[-1]
        return s

    def predict(self, x, N):
        nr = self.nreg if self.n_data[-1] > 2 * N else self.nreg - 1
        xmz = x - self.mean_x
        s = self.project(xmz)
        return self.beta0 + sum(self.beta[j] * s[j] for j in range(nr))

    def update(self, model, x, y, w):
        N, R = model.N, self.nreg
        swl = self.sum_w[0] * self.lam[0]
        self.mean_x = (swl * self.mean_x + w * x) / (swl + w)
        xmz = x - self.mean_x
        self.beta0 = (swl * self.beta0 + w * y) / (swl + w)
        ymz = y - self.beta0
        # regression
        xres, s, cur = [], [], xmz
        for j in range(R):
            xres.append(cur)
            s.append(float(self.U[j] @ cur))
            cur = cur - self.P[j] * s[-1]
        e_cv, acc = [], 0.0
        for j in range(R):
            acc += self.beta[j] * s[j]
            self.sum_w[j] = self.sum_w[j] * self.lam[j] + w
            e_cv.append(ymz - acc)
        ytar = [ymz] + e_cv[:-1]
        for j in range(R):
            self.SXY[j] = self.SXY[j] * (0.9 + 0.1 * self.lam[j]) + w * ytar[j] * xres[j]
            nrm = float(np.sum(self.SXY[j] ** 2))
            if nrm > 1e-24:
                self.U[j] = self.SXY[j] / np.sqrt(nrm)
            self.SSs2[j] = self.lam[j] * self.SSs2[j] + w * s[j] * s[j]
            self.SSY[j] = self.lam[j] * self.SSY[j] + w * s[j] * ytar[j]
            self.SSX[j] = self.lam[j] * self.SSX[j] + w * s[j] * xres[j]
            self.beta[j] = self.SSY[j] / self.SSs2[j]
            self.P[j] = self.SSX[j] / self.SSs2[j]
        self.s = self.project(xmz)
        if self.n_data[R - 1] > 2 * N:
            ypred = sum(self.beta[j] * self.s[j] for j in range(R))
            ecv_R = e_cv[R - 1]
            iE = R - 1
        else:
            ypred = sum(self.beta[j] * self.s[j] for j in range(R - 1))
            ecv_R = e_cv[max(R - 2, 0)]
            iE = max(R - 2, 0)
        e = ymz - ypred
        if self.n_data[0] * (1 - self.lam[0]) > 0.1:
            self.sum_e2 = self.sum_e2 * self.lam[R - 1] + w * e * e
            for j in range(R):
                self.sum_e_cv2[j] = self.sum_e_cv2[j] * self.lam[j] + w * e_cv[j] ** 2
        if self.n_data[0] > 2 * N:
            self.trust = True
        # distance metric
        ok = [self.n_data[j] * (1 - self.lam[0]) > 0.1 for j in range(R)]
        if ok[0]:
            h = w * sum(self.s[j] ** 2 / self.SSs2[j] for j in range(R) if ok[j])
            W = self.sum_w[0]
            E = self.sum_e_cv2[iE]
            tm = min(1.0, (self.sum_e2 / (E + 1e-10)) ** 4)
            dJ1 = -E / W + ecv_R ** 2
            for j in range(R):
                if ok[j]:
                    Ps = self.s[j] / self.SSs2[j]
                    dJ1 -= 2 * e * Ps * self.H[j] + 2 * Ps * Ps * self.r[j]
            dJ1 /= W
            dx = x - self.c
            maxM = np.max(np.abs(self.M))
            for n in range(N):
                dwdM = dx[n] ** 2 * 2 * self.M[n] * (-0.5 * w)
                dJ2dM = 2 * (model.penalty / N) * self.D[n] * 2 * self.M[n]
                dM = self.alpha[n] * tm * (w / W * dJ2dM + dwdM * dJ1)
                if dM > 0.1 * maxM:
                    self.alpha[n] *= 0.5
                    model.halvings += 1
                else:
                    self.M[n] -= dM
            self.D = self.M ** 2
            for j in range(R):
                if ok[j]:
                    self.H[j] = self.lam[j] * self.H[j] + w / (1 - h) * self.s[j] * ecv_R * tm
                    self.r[j] = self.lam[j] * self.r[j] + w * w * ecv_R ** 2 / (1 - h) * self.s[j] ** 2 * tm
        # another PLS direction?
        if R < N:
            mse_n = self.sum_e_cv2[R - 1] / self.sum_w[R - 1] + 1e-10
            mse_p = self.sum_e_cv2[R - 2] / self.sum_w[R - 2] + 1e-10
            if (mse_n < 0.5 * mse_p and self.n_data[R - 1] > 0.99 * self.n_data[0]
                    and self.n_data[R - 1] * (1 - self.lam[R - 1]) > 0.5):
                self.U.append(np.eye(N)[:, R].copy())
                self.P.append(np.eye(N)[:, R].copy())
                self.SXY.append(np.zeros(N))
                self.SSX.append(np.zeros(N))
                for name, v in (("beta", 0.0), ("SSs2", 1e-10), ("SSY", 0.0), ("H", 0.0), ("r", 0.0),
                                ("sum_w", 1e-10), ("sum_e_cv2", 0.0), ("n_data", 0.0),
                                ("lam", model.init_lambda), ("s", 0.0)):
                    getattr(self, name).append(v)
                self.nreg += 1
                model.added_directions += 1
        for j in range(self.nreg):
            self.n_data[j] = self.n_data[j] * self.lam[j] + 1
            self.lam[j] = model.tau * self.lam[j] + model.final_lambda * (1 - model.tau)


class _RefLWPR:
    def __init__(self, N, n_out, init_D=25.0, init_alpha=50.0, w_gen=0.1, w_prune=1.0, penalty=1e-6,
                 init_lambda=0.999, final_lambda=0.99999, tau=0.9999):
        self.N, self.n_out = N, n_out
        self.init_D = np.full(N, init_D)
        self.init_alpha = np.full(N, init_alpha)
        self.w_gen, self.w_prune, self.penalty = w_gen, w_prune, penalty
        self.init_lambda, self.final_lambda, self.tau = init_lambda, final_lambda, tau
        self.fields = [[] for _ in range(n_out)]
        self.halvings = self.added_directions = self.pruned = self.templated = 0

    def learn(self, x, y):
        for o in range(self.n_out):
            fields = self.fields[o]
            ws = []
            for f in fields:
                dx = x - f.c
                w = float(np.exp(-0.5 * np.sum(f.D * dx * dx)))
                ws.append(w)
                if w > 0.001:
                    f.update(self, x, y[o], w)
            if not fields:
                fields.append(_RefField(self, x, y[o]))
                continue
            order = np.argsort(ws, kind="stable")
            i_max, w_max = order[-1], ws[order[-1]]
            if w_max <= self.w_gen:
                tmpl = fields[i_max] if (w_max > 0.1 * self.w_gen and fields[i_max].trust) else None
                self.templated += tmpl is not None
                fields.append(_RefField(self, x, y[o], tmpl))
            elif len(fields) > 1 and ws[order[-2]] > self.w_prune:
                i_sec = order[-2]
                victim = i_sec if fields[i_sec].D.sum() > fields[i_max].D.sum() else i_max
                del fields[victim]
                self.pruned += 1

    def predict(self, x):
        out = np.zeros(self.n_out)
        for o in range(self.n_out):
            num = den = 0.0
            for f in self.fields[o]:
                dx = x - f.c
                w = float(np.exp(-0.5 * np.sum(f.D * dx * dx)))
                if f.trust and w > 0.0:
                    num += w * f.predict(x, self.N)
                    den += w
            out[o] = num / den if den > 0 else 0.0
        return out


def _cross(X):
    return np.max(np.stack([np.exp(-10 * X[:, 0] ** 2), np.exp(-50 * X[:, 1] ** 2),
                            1.25 * np.exp(-5 * (X[:, 0] ** 2 + X[:, 1] ** 2))]), axis=0)


def _stream(n, n_in, n_out, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, n_in))
    A = rng.normal(size=(n_out, n_in))
    Y = np.sin(X @ A.T) + 0.05 * rng.normal(size=(n, n_out))
    return X, Y


# -- exactness against the reference --------------------------------------------------------------
def _anisotropic_stream(n, seed):
    """Three inputs of unequal spread, so that the local PLS needs a third direction."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3)) * [1.0, 0.3, 0.1]
    Y = np.sin(X @ np.array([[1.0, 3.0, 10.0], [2.0, -1.0, 5.0]]).T) + 0.01 * rng.normal(size=(n, 2))
    return X, Y


@pytest.mark.parametrize("case", ["three_inputs", "one_input"])
def test_vectorised_update_equals_field_by_field_reference(case):
    """Every update rule at once: means, PLS, metric gradient, new directions, templates, pruning, lambda.

    The stream of each case reaches the rarer branches (checked below), so a changed constant in any
    rule changes the fields or the predictions.
    """
    if case == "three_inputs":
        X, Y = _anisotropic_stream(800, seed=4)
        kw = dict(init_lambda=0.95, final_lambda=0.99, tau_lambda=0.99, w_prune=0.5, penalty=1e-3,
                  init_alpha=200.0, init_D=5.0)
    else:
        X, Y = _stream(700, 1, 2, seed=4)
        kw = dict(w_gen=0.2, init_D=40.0)
    n_in = X.shape[1]
    model = LWPR(n_in, 2, **kw)
    ref_kw = dict(kw)
    if "tau_lambda" in ref_kw:
        ref_kw["tau"] = ref_kw.pop("tau_lambda")
    ref = _RefLWPR(n_in, 2, **ref_kw)
    for x, y in zip(X, Y):
        model.learn_one(x, y)
        ref.learn(x, y)
    assert model.n_fields.tolist() == [len(f) for f in ref.fields]
    P_ref = np.array([ref.predict(x) for x in X[:200]])
    np.testing.assert_allclose(model.predict_batch(X[:200]), P_ref, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(np.array([model.predict_one(x) for x in X[:200]]), P_ref, rtol=1e-9, atol=1e-10)
    for o in range(2):
        sel = model._rf["out"] == o
        np.testing.assert_allclose(model._rf["D"][sel], np.array([f.D for f in ref.fields[o]]), rtol=1e-9)
        np.testing.assert_allclose(model._rf["alpha"][sel], np.array([f.alpha for f in ref.fields[o]]), rtol=1e-12)
        np.testing.assert_allclose(model._rf["lam"][sel][:, 0], [f.lam[0] for f in ref.fields[o]], rtol=1e-12)
    assert ref.templated > 0
    if case == "three_inputs":
        assert ref.halvings > 0 and ref.added_directions > 0 and ref.pruned > 0
        assert model.n_pruned.sum() == ref.pruned and (model._rf["nreg"] == 3).any()


def test_predict_one_and_batch_agree_and_checks_pass():
    X, Y = _stream(60, 3, 2, seed=1)
    check_learner(lambda s: LWPR(3, 2, w_gen=0.3, seed=s), X, Y)
    many = LWPR(3, 2, init_D=400.0)  # narrow fields: the storage grows past its first 16 rows
    for x, y in zip(X[:30], Y[:30]):
        many.learn_one(x, y)
    assert many.n_fields.sum() > 16
    check_learner(lambda s: LWPR(3, 2, init_D=400.0, seed=s), X, Y)
    model = LWPR(3, 2)
    for x, y in zip(X, Y):
        model.learn_one(x, y)
    np.testing.assert_allclose(np.array([model.predict_one(x) for x in X]), model.predict_batch(X), rtol=1e-13,
                               atol=1e-15)


# -- the library's own 2-D test -------------------------------------------------------------------
def test_cross_function_reaches_nmse_005():
    """The library's ``test_lwpr_2D``: 500 noisy points of the cross, 20 epochs, the 41 x 41 grid.

    The library's MATLAB script adapts a full metric with second-order (meta) learning rates; its C
    example (diagonal metric, first-order steps, as here) uses init_D 50, init_alpha 250, w_gen 0.2 on
    20000 fresh samples. On the script's 500 points that learning rate leaves the metric short of
    converged (nMSE 0.039-0.054 over data seeds 0-1); init_alpha 500 gives 0.022-0.048 over seeds 0-4.
    """
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (500, 2))
    Y = _cross(X) + 0.1 * rng.normal(size=500)
    g = np.linspace(-1, 1, 41)
    Xt = np.array([[a, b] for a in g for b in g])
    model = LWPR(2, 1, init_D=50.0, init_alpha=500.0, w_gen=0.2)
    for _ in range(20):
        for i in rng.permutation(500):
            model.learn_one(X[i], Y[i:i + 1])
    err = model.predict_batch(Xt)[:, 0] - _cross(Xt)
    nmse = np.mean(err ** 2) / np.var(_cross(Xt))
    assert nmse <= 0.05, nmse


def test_fields_are_created_only_where_data_were():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (1500, 2))
    X = X[X[:, 0] < 0.0]
    model = LWPR(2, 1)
    for x in X:
        model.learn_one(x, _cross(x[None])[:1])
    c = model.centres(0)
    assert len(c) >= 5 and c[:, 0].max() <= 0.3
    # every centre is a training input (centres stay where the sample that made them was)
    assert all(np.any(np.all(X == ci, axis=1)) for ci in c)


# -- single rules, by hand --------------------------------------------------------------------------
def test_first_sample_creates_a_field_on_it_with_the_initial_metric():
    model = LWPR(2, 1, init_D=[25.0, 9.0])
    model.learn_one(np.array([0.2, -0.4]), np.array([1.5]))
    rf = model._rf
    np.testing.assert_array_equal(rf["c"][0], [0.2, -0.4])
    np.testing.assert_array_equal(rf["D"][0], [25.0, 9.0])
    assert rf["beta0"][0] == 1.5 and rf["nreg"][0] == 2
    # activation exp(-0.5 (x - c)^T D (x - c))
    w = model.activations(np.array([0.3, -0.2]))[0]
    assert w == pytest.approx(np.exp(-0.5 * (25.0 * 0.01 + 9.0 * 0.04)), rel=1e-14)
    # a sample activating it above w_gen makes no new field; one below does
    model.learn_one(np.array([0.25, -0.4]), np.array([1.0]))
    assert model.n_fields[0] == 1
    model.learn_one(np.array([0.9, -0.4]), np.array([1.0]))  # w = exp(-0.5 * 25 * 0.49) < 0.1
    assert model.n_fields[0] == 2


@pytest.mark.parametrize("n_in", [1, 2])
def test_a_field_predicts_once_it_has_seen_more_than_2n_samples(n_in):
    model = LWPR(n_in, 1)
    x = np.zeros(n_in)
    model.learn_one(x, np.array([1.0]))  # creates the field (count 1e-10)
    preds = []
    for _ in range(2 * n_in + 3):
        model.learn_one(x, np.array([1.0]))
        preds.append(model.predict_one(x)[0])
    # the count before the k-th update is about k - 1 (forgetting 0.999): trustworthy at k = 2 n_in + 2
    k_first = 2 * n_in + 2
    assert preds[:k_first - 1] == [0.0] * (k_first - 1)
    assert preds[k_first - 1] == pytest.approx(1.0, rel=1e-9)


def _field_at_the_edge_of_a_new_direction(n_first, n_second, lam):
    """One 3-input field whose second PLS direction has cut the CV error tenfold, with given counts."""
    model = LWPR(3, 1, init_lambda=lam, final_lambda=lam, tau_lambda=0.0)
    model.learn_one(np.zeros(3), np.array([0.0]))
    rf = model._rf
    rf["sum_w"][0, :2] = 1e6
    rf["sum_e_cv2"][0, :2] = [1e6, 1e5]
    rf["n_data"][0, :2] = [n_first, n_second]
    model.learn_one(np.zeros(3), np.array([0.0]))  # at the centre: w = 1
    return int(rf["nreg"][0])


def test_a_pls_direction_is_added_only_with_enough_data_on_the_newest_one():
    assert _field_at_the_edge_of_a_new_direction(1000.0, 1000.0, 0.999) == 3  # all conditions met
    # the newest direction must have seen 99 % of the field's data ...
    assert _field_at_the_edge_of_a_new_direction(1000.0, 985.0, 0.999) == 2
    # ... and more than 0.5 / (1 - lambda) samples
    assert _field_at_the_edge_of_a_new_direction(450.0, 450.0, 0.999) == 2


def test_forgetting_factor_follows_its_annealing_schedule():
    model = LWPR(1, 1, init_lambda=0.9, final_lambda=0.999, tau_lambda=0.8)
    x = np.array([0.0])
    model.learn_one(x, np.array([0.0]))  # creates the field
    for _ in range(7):
        model.learn_one(x, np.array([1.0]))
    # lambda_n = final - (final - init) tau^n after n updates
    assert model._rf["lam"][0, 0] == pytest.approx(0.999 - (0.999 - 0.9) * 0.8 ** 7, rel=1e-13)


def test_local_mean_is_the_forgetting_weighted_mean():
    model = LWPR(1, 1, init_lambda=0.9, final_lambda=0.9, tau_lambda=0.0)
    ys = [2.0, 1.0, 3.0, -1.0]
    for y in ys:
        model.learn_one(np.array([0.0]), np.array([y]))
    # beta0 = sum_i lambda^(n-i) y_i / sum_i lambda^(n-i) over the updates (the creating sample has
    # weight 1e-10 only)
    lam = 0.9
    wts = np.array([lam ** 2, lam, 1.0])
    assert model._rf["beta0"][0] == pytest.approx(np.dot(wts, ys[1:]) / wts.sum(), rel=1e-8)


def test_pruning_removes_the_narrower_of_two_overlapping_fields():
    def two_fields(w_prune):
        model = LWPR(1, 1, w_prune=w_prune)
        model.learn_one(np.array([0.0]), np.array([0.0]))
        model.learn_one(np.array([0.5]), np.array([0.0]))  # w = exp(-3.125) < 0.1: a second field
        model._rf["M"][1] = 6.0  # make the second one narrower (D = 36)
        model._rf["D"][1] = 36.0
        model.learn_one(np.array([0.22]), np.array([0.0]))  # both answer: exp(-0.6) and exp(-1.4)
        return model
    kept = two_fields(0.2)
    assert kept.n_fields[0] == 1 and kept.n_pruned[0] == 1
    assert kept._rf["c"][0, 0] == 0.0  # the wide field at 0 stays
    assert two_fields(1.0).n_fields[0] == 2  # the library's default never prunes


def test_penalty_shrinks_the_metric_less():
    X, Y = _stream(600, 2, 1, seed=7)
    sizes = []
    for penalty in (0.0, 1.0):
        model = LWPR(2, 1, penalty=penalty)
        for x, y in zip(X, Y):
            model.learn_one(x, y)
        sizes.append(model._rf["D"].mean())
    assert sizes[1] < sizes[0]


def test_model_keeps_the_running_mean_and_variance_of_its_inputs():
    X, Y = _stream(50, 2, 1, seed=8)
    model = LWPR(2, 1)
    for x, y in zip(X, Y):
        model.learn_one(x, y)
    assert model.n_data == 50
    np.testing.assert_allclose(model.mean_x, X.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(model.var_x, X.var(axis=0), rtol=1e-10)


def test_normalisation_divides_inputs_and_outputs():
    X, Y = _stream(300, 2, 1, seed=2)
    a = LWPR(2, 1)
    b = LWPR(2, 1)
    b.set_normalization(norm_in=[2.0, 0.5], norm_out=[10.0])
    for x, y in zip(X, Y):
        a.learn_one(x, y)
        b.learn_one(x * [2.0, 0.5], y * 10.0)
    np.testing.assert_allclose(b.predict_batch(X * [2.0, 0.5]), 10.0 * a.predict_batch(X), rtol=1e-12)
    with pytest.raises(ValueError, match="before the first"):
        b.set_normalization(norm_in=1.0)


# -- bad input --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, word", [
    (dict(n_in=0), "n_in"), (dict(n_out=1.5), "n_out"), (dict(init_D=-1.0), "init_D"),
    (dict(init_D=[1.0, 2.0, 3.0]), "init_D"), (dict(init_alpha=0.0), "init_alpha"), (dict(w_gen=1.2), "w_gen"),
    (dict(w_prune=0.05), "w_prune"), (dict(penalty=-1e-3), "penalty"), (dict(init_lambda=1.5), "init_lambda"),
    (dict(final_lambda=0.0), "final_lambda"), (dict(tau_lambda=1.0), "tau_lambda"),
    (dict(w_gen=float("nan")), "w_gen"), (dict(init_D="wide"), "init_D"), (dict(tau_lambda=None), "tau_lambda"),
])
def test_invalid_hyperparameters_are_named(kw, word):
    args = dict(n_in=2, n_out=1)
    args.update(kw)
    n_in, n_out = args.pop("n_in"), args.pop("n_out")
    with pytest.raises(ConfigError, match=word):
        LWPR(n_in, n_out, **args)


def test_bad_samples_raise_before_any_change():
    model = LWPR(2, 2)
    X, Y = _stream(30, 2, 2, seed=3)
    for x, y in zip(X, Y):
        model.learn_one(x, y)
    before = model.state_dict()
    for x, y in [(np.array([np.nan, 0.0]), Y[0]), (X[0], np.array([0.0, np.inf])), (X[0][:1], Y[0]),
                 (X[0], Y[0][:1]), (X[:2], Y[0])]:
        with pytest.raises(ValueError):
            model.learn_one(x, y)
    with pytest.raises(ValueError):
        model.predict_batch(np.zeros((3, 3)))
    after = model.state_dict()
    for key, value in before["attributes"]["_store"].items():
        np.testing.assert_array_equal(value, after["attributes"]["_store"][key])
    for key in ("n_data", "_n_rf"):
        assert after["attributes"][key] == before["attributes"][key]
    np.testing.assert_array_equal(after["attributes"]["mean_x"], before["attributes"]["mean_x"])


def test_bench_reports_both_timings():
    out = bench_lwpr(n_in=3, n_out=2, n_train=200, n_timed=20)
    assert out["predict_us"] > 0 and out["learn_us"] > 0 and sum(out["fields_per_output"]) >= 2


# -- meta-learning (IDBD) against the library -------------------------------------------------------
#: LWPR library 1.2.6 (C, diagonal metric, init_D 50, init_alpha 250, w_gen 0.2, other defaults), trained on
#: the stream of ``_meta_stream`` and predicting ``_META_POINTS``: with meta = 1 and with meta = 0
_META_POINTS = np.array([[0, 0], [0.3, -0.2], [-0.5, 0.5], [0.8, 0.1], [-0.1, -0.7]], float)
_LIBRARY_META_1 = [1.1894249480925039, 0.71078810298860384, 0.12789061394302106, 0.67462348214094836,
                   0.9212712610739906]
_LIBRARY_META_0 = [1.1873634657824694, 0.7125824897936397, 0.12931943938036097, 0.67078195890110348,
                   0.92466781267946019]


def _meta_stream():
    """400 noisy samples of the cross function, presented 10 times in the same order (4000 updates)."""
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (400, 2))
    Y = (_cross(X) + 0.1 * rng.normal(size=400))[:, None]
    return np.tile(X, (10, 1)), np.tile(Y, (10, 1))


@pytest.mark.parametrize("meta, expected", [(True, _LIBRARY_META_1), (False, _LIBRARY_META_0)])
def test_meta_learning_equals_the_library(meta, expected):
    """The port with ``meta`` on and off against the library's predictions on the same stream.

    With mirrored settings the two agreed to 1e-14 here (sums in another order); the predictions are
    O(1) and the stream well conditioned (48 fields, none near a zero weight sum), so 1e-10 is far
    above round-off and far below the meta/no-meta difference (up to 4e-3 at these points).
    """
    X, Y = _meta_stream()
    model = LWPR(2, 1, init_D=50.0, init_alpha=250.0, w_gen=0.2, meta=meta)
    for x, y in zip(X, Y):
        model.learn_one(x, y)
    assert model.n_fields.tolist() == [48]
    np.testing.assert_allclose(model.predict_batch(_META_POINTS)[:, 0], expected, rtol=0, atol=1e-10)
    rf = model._rf
    if meta:  # IDBD moved the learning rates of trained fields away from init_alpha, with alpha = exp(b)
        moved = np.abs(rf["b"] - np.log(250.0 + 1e-10)) > 1e-3
        assert moved.any()
    else:
        assert np.all(rf["hm"] == 0.0)
