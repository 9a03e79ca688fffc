import sys
import types
import warnings

import numpy as np
import pytest

import learners.forward_pool as forward_pool
from learners.ensemble import EnsembleWeights
from learners.forward_eval import run_forward_experiment, synthetic_arm_sequences
from learners.forward_pool import build_pool
from learners.rarx import RARX

SMALL = {"esn_units": [8, 10, 12, 14, 16], "oesgp_units": [8] * 5, "oesgp_capacity": 15}


class _FakeLWPR(RARX):
    """Stands in for learners.lwpr.LWPR with its constructor signature (a linear model is enough here)."""

    def __init__(self, n_in, n_out, *, init_D=25.0, init_alpha=50.0, w_gen=0.1, w_prune=1.0, penalty=1e-6,
                 init_lambda=0.999, final_lambda=0.99999, tau_lambda=0.9999, meta=False, meta_rate=250.0, seed=0):
        super().__init__(n_out, n_in - n_out)
        self.w_gen = w_gen


@pytest.fixture
def fake_lwpr(monkeypatch):
    module = types.ModuleType("learners.lwpr")
    module.LWPR = _FakeLWPR
    monkeypatch.setitem(sys.modules, "learners.lwpr", module)


@pytest.fixture
def no_lwpr(monkeypatch):
    monkeypatch.setattr(forward_pool, "lwpr_class", lambda: None)


@pytest.fixture(scope="module")
def data():
    U, Y = synthetic_arm_sequences(12, 20, seed=0)
    Ut, Yt = synthetic_arm_sequences(3, 20, seed=1)
    return [(U[:120], Y[:120]), (U[120:], Y[120:])], [(Ut, Yt)]


@pytest.fixture(scope="module")
def result(data):
    train, test = data
    return run_forward_experiment(train, test, {"families": ["esn", "oesgp", "rarx"], "pool": SMALL,
                                                "n_curve_points": 8})


def test_rows_are_the_members_then_the_family_ensembles_then_the_heterogeneous_one(result):
    assert result["rows"] == ([f"{f}-{i}" for f in ("esn", "oesgp", "rarx") for i in range(5)]
                              + ["ens-esn", "ens-oesgp", "ens-rarx", "ens-all"])
    assert result["n_train"] == 240 and result["n_test"] == 60
    assert all(np.isfinite(v) for v in result["rmse_train"].values())


def test_family_weights_sum_to_one_at_every_step(result):
    per_family = np.array(result["weights"]["per_family"])
    assert per_family.shape == (240, 3)
    np.testing.assert_allclose(per_family.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(per_family[0], 1.0 / 3.0)  # uniform before the first update
    assert np.all(np.array(result["weights"]["per_member"]) >= 0.0)


def test_ensembles_beat_the_average_member_and_the_worst(result):
    members = [r for r in result["rows"] if not r.startswith("ens-")]
    for split in ("rmse_train", "rmse_test"):
        rm = np.array([result[split][m] for m in members])
        assert result[split]["ens-all"] < rm.mean()
        assert result[split]["ens-all"] < rm.max()
        for fam in ("esn", "oesgp", "rarx"):
            fam_rm = [result[split][m] for m in members if m.startswith(fam)]
            assert result[split][f"ens-{fam}"] <= max(fam_rm)


def test_rmse_is_per_dimension_then_averaged_and_second_half_counts_only_the_second_half(data):
    train, _ = data
    out = run_forward_experiment(train, [], {"families": ["rarx"], "n_curve_points": 2})
    pool = build_pool(4, 2, families=("rarx",), seed=0)
    preds = []
    for U, Y in train:
        for u, y in zip(U, Y):
            preds.append(pool.predict(u)[0])
            pool.learn(u, y)
    P, Y = np.array(preds), np.vstack([y for _, y in train])
    assert out["rmse_train"]["rarx-0"] == pytest.approx(np.mean(np.sqrt(np.mean((P - Y) ** 2, axis=0))), rel=1e-12)
    late = np.mean(np.sqrt(np.mean((P[120:] - Y[120:]) ** 2, axis=0)))
    assert out["rmse_train_second_half"]["rarx-0"] == pytest.approx(late, rel=1e-12)


def test_training_curve_ends_at_the_training_rmse_and_falls(result):
    curves = result["curves"]
    assert curves["samples"][0] == 1 and curves["samples"][-1] == 240
    for row in result["rows"]:
        assert curves[row][-1] == pytest.approx(result["rmse_train"][row], rel=1e-12)
    assert curves["ens-all"][-1] < curves["ens-all"][0]


def test_test_predictions_are_the_heterogeneous_ensemble_and_match_its_rmse(result, data):
    _, test = data
    pred = np.array(result["test_predictions"][0])
    Y = test[0][1]
    rmse = np.mean(np.sqrt(np.mean((pred - Y) ** 2, axis=0)))
    assert rmse == pytest.approx(result["rmse_test"]["ens-all"], rel=1e-12)


def test_same_seed_same_result_and_learning_is_online(data):
    train, test = data
    cfg = {"families": ["rarx"], "n_curve_points": 4}
    a = run_forward_experiment(train, test, cfg)
    b = run_forward_experiment(train, test, cfg)
    assert a["rmse_train"] == b["rmse_train"] and a["rmse_test"] == b["rmse_test"]
    # online: the first prediction of each member is made before any learning (zero parameters)
    y0 = train[0][1][0]
    assert a["curves"]["rarx-0"][0] == pytest.approx(np.mean(np.abs(y0)), rel=1e-12)


def test_pool_predicts_like_its_members_one_by_one(pool_follows_members):
    pool = build_pool(4, 2, SMALL, families=("esn", "oesgp", "rarx"), seed=3)
    twin = build_pool(4, 2, SMALL, families=("esn", "oesgp", "rarx"), seed=3)
    U, Y = synthetic_arm_sequences(2, 10, seed=2)
    pool_follows_members(pool, twin, U, Y, atol=1e-9)
    assert len(pool) == 15 and pool.family_slices["oesgp"].tolist() == [5, 6, 7, 8, 9]


def test_lwpr_family_is_built_with_its_settings_when_importable(fake_lwpr):
    pool = build_pool(4, 2, {**SMALL, "lwpr_w_gen": [0.1, 0.15, 0.2, 0.25, 0.3]}, seed=0)
    assert len(pool) == 20 and pool.names[-1] == "lwpr-4"
    assert [m.w_gen for m in pool.members[15:]] == [0.1, 0.15, 0.2, 0.25, 0.3]


def test_lwpr_family_is_left_out_with_a_warning_when_missing(no_lwpr):
    with pytest.warns(UserWarning, match="lwpr"):
        pool = build_pool(4, 2, SMALL, seed=0)
    assert len(pool) == 15 and "lwpr" not in pool.families


def test_bad_inputs_are_named_errors(data):
    train, test = data
    U, Y = train[0]
    with pytest.raises(ValueError, match="alpha"):
        run_forward_experiment(train, test, {"alpha": 0.5, "families": ["rarx"]})
    with pytest.raises(ValueError, match="same"):
        run_forward_experiment([(U, Y[:-1])], [], {"families": ["rarx"]})
    bad = U.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        run_forward_experiment([(bad, Y)], [], {"families": ["rarx"]})
    with pytest.raises(ValueError, match="widths"):
        run_forward_experiment(train, [(U[:, :-1], Y)], {"families": ["rarx"]})
    with pytest.raises(ValueError, match="unknown famil"):
        run_forward_experiment(train, test, {"families": ["gp"]})
    with pytest.raises(ValueError, match="esn_leak_rate has 3 values"):
        build_pool(4, 2, {"esn_units": [10, 20], "esn_leak_rate": [1.0, 0.5, 1.0]}, families=("esn",))
    with pytest.raises(ValueError, match="unknown setting"):
        build_pool(4, 2, {"esn_size": [10]}, families=("esn",))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="leak_rate"):
            build_pool(4, 2, {"oesgp_leak_rate": 0.0}, families=("oesgp",))


def test_weights_are_updated_on_the_predictions_made_before_learning(data):
    train, test = data
    out = run_forward_experiment(train, test, {"families": ["esn", "rarx"], "pool": SMALL, "alpha": 0.8})
    pool = build_pool(4, 2, SMALL, families=("esn", "rarx"), seed=0)
    comb = EnsembleWeights(len(pool), alpha=0.8)
    for U, Y in train:
        for u, y in zip(U, Y):
            preds = pool.predict(u)
            comb.update(preds, y)
            pool.learn(u, y)
    np.testing.assert_allclose(out["final_weights"]["ens-all"], comb.weights, rtol=0, atol=1e-12)


def test_reset_between_sequences_starts_each_sequence_from_zero_state(data):
    train, test = data
    cfg = {"families": ["esn"], "pool": SMALL, "n_curve_points": 2}
    carry = run_forward_experiment(train, test, cfg)
    reset = run_forward_experiment(train, test, {**cfg, "reset_between_sequences": True})
    pool = build_pool(4, 2, SMALL, families=("esn",), seed=0)
    for U, Y in train:
        pool.reset_state()
        for u, y in zip(U, Y):
            pool.predict(u)
            pool.learn(u, y)
    pool.reset_state()
    first = pool.predict(test[0][0][0])
    np.testing.assert_allclose(np.array(reset["test_predictions"][0][0]),
                               np.array(reset["final_weights"]["ens-all"]) @ first, atol=1e-12)
    assert carry["rmse_test"] != reset["rmse_test"]


EPS = np.finfo(float).eps


def _gp_tolerance(member) -> float:
    """What two summation orders of a sparse GP's update may differ by: (basis size + input size) x eps x
    cond(Q), relative (a prediction sums a kernel over the input's dimensions, then over the basis).

    The pool's batched OESGP path and the member's own path multiply the same matrices with different
    BLAS kernels (gemm against gemv), which sum in different orders on some CPUs (OpenBLAS's SSE kernels);
    a GP whose inverse Gram matrix Q has condition number k loses up to log10(k) digits of that."""
    Q, basis = member.gp.Q, np.asarray(member.gp.basis)
    terms = len(Q) + (basis.shape[1] if basis.ndim == 2 else 1)
    return terms * EPS * (float(np.linalg.cond(Q)) if len(Q) else 1.0)


def _assert_same_members(pool, twin):
    """Every state and learned quantity of the pool's members equals its twin's: bit for bit for the
    reservoirs, RARX and LWPR (the pool's stacked reservoir step sums each row as the member does, and
    the updates are the members' own), within :func:`_gp_tolerance` for the sparse GPs' matrices."""
    for name, a, b in zip(pool.names, pool.members, twin.members):
        keys = {"esn": ("state", "W_out", "cov"), "rarx": ("state", "theta", "cov"), "oesgp": ("state",),
                "lwpr": ("mean_x", "var_x", "n_data", "_n_rf")}[name.split("-")[0]]
        arrays = [(k, getattr(a, k), getattr(b, k)) for k in keys]
        if name.startswith("oesgp"):
            arrays += [(k, getattr(a.gp, k), getattr(b.gp, k)) for k in ("basis", "alpha", "C", "Q")]
        if name.startswith("lwpr"):
            arrays += [(k, a._store[k][:a._n_rf], b._store[k][:b._n_rf]) for k in b._store]
        for key, x, y in arrays:
            x, y = np.asarray(x), np.asarray(y)
            assert x.shape == y.shape, (name, key)
            if name.startswith("oesgp") and key != "basis":
                scale = max(1.0, float(np.abs(y).max())) if y.size else 1.0
                np.testing.assert_allclose(x, y, rtol=0, atol=_gp_tolerance(b) * scale, err_msg=f"{name}.{key}")
            else:
                np.testing.assert_array_equal(x, y, err_msg=f"{name}.{key}")


def test_batched_pool_of_20_equals_its_members_run_one_by_one():
    pool = build_pool(4, 2, seed=5)
    twin = build_pool(4, 2, seed=5)
    assert len(pool) == 20 and not pool._one_by_one  # every family takes the batched path
    U, Y = synthetic_arm_sequences(13, 20, seed=6)  # 260 samples
    worst = 0.0
    for t, (u, y) in enumerate(zip(U, Y)):
        batch = pool.predict(u)
        one = np.stack([m.predict_one(u) for m in twin.members])
        # reservoirs, RARX, LWPR: the same sums in the same order; GPs: within their conditioning
        tol = np.array([[_gp_tolerance(m) * max(1.0, float(np.abs(o).max()))] if n.startswith("oesgp") else [1e-12]
                        for n, m, o in zip(twin.names, twin.members, one)])
        gap = np.abs(batch - one)
        assert (gap <= tol).all(), (t, [(n, float(g.max()), float(b[0])) for n, g, b in zip(twin.names, gap, tol)
                                        if (g > b).any()])
        worst = max(worst, float(np.abs(one).max()))
        if t % 50 == 49:  # a test-run stretch: states advance, nothing learns
            pool.advance(u)
            for m in twin.members:
                if hasattr(m, "advance_one"):
                    m.advance_one(u)
        else:
            pool.learn(u, y)
            for m in twin.members:
                m.learn_one(u, y)
        if t == 130:
            pool.reset_state()
            for m in twin.members:
                if hasattr(m, "reset_state"):
                    m.reset_state()
    assert worst > 0.1  # the members learned something to compare
    assert all(m.n_fields.sum() > 8 for m in pool.members[15:])
    assert sum(m.gp.n_removed for m in pool.members[5:10]) > 0  # GP basis removals were exercised
    _assert_same_members(pool, twin)


def test_pool_takes_back_members_changed_on_their_own():
    pool = build_pool(4, 2, SMALL, seed=1)
    twin = build_pool(4, 2, SMALL, seed=1)
    U, Y = synthetic_arm_sequences(4, 20, seed=7)
    for t, (u, y) in enumerate(zip(U, Y)):
        if t % 7 == 3:  # one member of each family learns the sample on its own, outside the pool
            for i in (0, 5, 10, 15):
                for p in (pool, twin):
                    p.members[i].predict_one(u)
                    p.members[i].learn_one(u, y)
            if t == 10:
                for p in (pool, twin):
                    p.members[2].reset_state()
                    p.members[12].reset_state()
            continue
        np.testing.assert_allclose(pool.predict(u), np.stack([m.predict_one(u) for m in twin.members]),
                                   rtol=0, atol=1e-12)
        pool.learn(u, y)
        for m in twin.members:
            m.learn_one(u, y)
    _assert_same_members(pool, twin)


def test_pool_pads_reservoirs_and_gp_bases_of_different_sizes(pool_follows_members):
    settings = {**SMALL, "oesgp_units": [6, 8, 10, 12, 14], "oesgp_capacity": [5, 8, 10, 12, 15],
                "rarx_na": [3, 1, 2, 1, 2], "rarx_nb": [1, 3, 1, 1, 2]}
    pool = build_pool(4, 2, settings, families=("oesgp", "rarx", "esn"), seed=2)
    twin = build_pool(4, 2, settings, families=("oesgp", "rarx", "esn"), seed=2)
    U, Y = synthetic_arm_sequences(5, 20, seed=8)
    pool_follows_members(pool, twin, U, Y)
    assert [len(m.gp.basis) for m in pool.members[:5]] == [5, 8, 10, 12, 15]  # every basis full, removals ran
    _assert_same_members(pool, twin)


def test_eq3_is_run_both_ways_on_the_same_members(data, result):
    """The ``-printed`` rows are the ensembles of eq. 3 with beta as printed: the same numbers as a run whose
    main ensembles use that form (the members, and so their predictions, are the same in both runs)."""
    train, test = data
    printed = run_forward_experiment(train, test, {"families": ["esn", "oesgp", "rarx"], "pool": SMALL,
                                                   "n_curve_points": 8, "normalise_beta": False})
    assert result["rows_other_eq3"] == ["ens-esn-printed", "ens-oesgp-printed", "ens-rarx-printed", "ens-all-printed"]
    assert printed["rows_other_eq3"][-1] == "ens-all-normalised"
    for g in ("ens-esn", "ens-rarx", "ens-all"):
        for key in ("rmse_train", "rmse_test"):
            # the same arithmetic on the same predictions: equal to round-off
            assert result[key][g + "-printed"] == pytest.approx(printed[key][g], rel=1e-12)
            assert printed[key][g + "-normalised"] == pytest.approx(result[key][g], rel=1e-12)
    assert result["rmse_train"]["ens-all-printed"] != result["rmse_train"]["ens-all"]


def test_several_test_sets_are_reported_apart(data):
    train, test = data
    Ut, Yt = synthetic_arm_sequences(2, 20, seed=7)
    out = run_forward_experiment(train, {"a": test, "b": [(Ut, Yt)]}, {"families": ["rarx"], "n_curve_points": 4})
    assert out["test_sets"] == ["a", "b"] and out["n_tests"] == {"a": 60, "b": 40}
    assert out["rmse_test"] == out["rmse_tests"]["a"]
    pred = np.vstack(out["test_predictions_by_set"]["b"]["ens-all"])
    rmse = np.mean(np.sqrt(np.mean((pred - Yt) ** 2, axis=0)))
    assert rmse == pytest.approx(out["rmse_tests"]["b"]["ens-all"], rel=1e-12)
