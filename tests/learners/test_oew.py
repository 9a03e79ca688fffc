import math

import numpy as np
import pytest

from learners.checks import check_learner
from learners.oew import ExponentialWeights, OptimisticExponentialWeights, adaptive_step_size, rounds_to_concentrate
from scenarios.bench.oew import scaled_copy, synthetic_grasps


def _dictionary(seed=0, n_objects=4, n_individuals=2, n_samples=200, n_channels=3):
    refs, ids, templates = synthetic_grasps(n_objects, n_individuals, seed, n_samples=n_samples,
                                            n_channels=n_channels)
    return refs, ids, templates


def test_delta_prior_is_kept():
    refs, ids, templates = _dictionary()
    unknown = scaled_copy(templates[0], 5)  # the data point to object 0 ...
    prior = np.array([0.0, 0.0, 1.0, 0.0])  # ... but the prior excludes everything but object 2
    oew = OptimisticExponentialWeights(refs, ids, M=10, prior=prior)
    beliefs = oew.run(unknown)
    assert beliefs.shape == (20, 4)
    np.testing.assert_array_equal(beliefs, np.tile(prior, (20, 1)))
    np.testing.assert_array_equal(np.array(oew.history["correction"]), np.tile(prior, (20, 1)))


def test_identical_losses_keep_the_prior():
    rng = np.random.default_rng(0)
    one = rng.uniform(0.2, 1.0, (100, 3))
    refs = np.stack([one, one, one])  # three objects with the same reference: every loss is the same
    prior = np.array([0.5, 0.3, 0.2])
    unknown = 1.3 * one + 0.05 * rng.standard_normal(one.shape)
    for learner in (OptimisticExponentialWeights(refs, M=10, prior=prior),
                    ExponentialWeights(refs, M=10, prior=prior)):
        beliefs = learner.run(unknown)
        np.testing.assert_allclose(beliefs, np.tile(prior, (10, 1)), rtol=1e-12)
    oew = OptimisticExponentialWeights(refs, M=10, prior=prior)
    for _ in range(3):
        np.testing.assert_allclose(oew.update_with_loss(np.full(3, 0.7)), prior, rtol=1e-12)


def test_step_size_and_beliefs_follow_algorithm_1_by_hand():
    refs = np.ones((3, 40, 2))
    prior = np.array([0.2, 0.3, 0.5])
    oew = OptimisticExponentialWeights(refs, M=10, prior=prior)
    losses = [np.array([1.0, 0.0, 0.5]), np.array([0.0, 1.0, 0.5]), np.array([1.0, 0.0, 0.5]),
              np.array([1.0, 0.2, 0.5])]
    beliefs = [oew.update_with_loss(l, normalise=False) for l in losses]
    # D_1 = 0, D_2 = |l1 - 0|^2 = 1, D_3 = 1 + 1 = 2, D_4 = 2 + 1 = 3, D_5 = 3 + 0.2^2
    np.testing.assert_allclose(oew.history["D"], [1.0, 2.0, 3.0, 3.04], rtol=1e-15)
    eta = [1.0, 1.0, 1.0 / (math.sqrt(2) + 1.0), 1.0 / (math.sqrt(3) + math.sqrt(2))]
    np.testing.assert_allclose(oew.history["eta"], eta, rtol=1e-15)
    assert oew.eta == pytest.approx(1.0 / (math.sqrt(3.04) + math.sqrt(3.0)), rel=1e-15)
    # p'_t = p'_0 exp(-sum_s eta_s l_s); p_{t+1} = p'_t exp(-eta_{t+1} l_t)
    cum = np.zeros(3)
    for t in range(4):
        cum += eta[t] * losses[t]
        p_prime = prior * np.exp(-cum)
        p_prime /= p_prime.sum()
        np.testing.assert_allclose(oew.history["correction"][t], p_prime, rtol=1e-13)
        eta_next = eta[t + 1] if t + 1 < 4 else oew.eta
        p_next = p_prime * np.exp(-eta_next * losses[t])
        np.testing.assert_allclose(beliefs[t], p_next / p_next.sum(), rtol=1e-13)
    # the prediction before round 1 is the prior (l_0 = 0)
    np.testing.assert_allclose(oew.history["prediction"][0], prior, rtol=1e-15)


def test_adaptive_step_size():
    assert adaptive_step_size(0.0, 0.0) == 1.0
    assert adaptive_step_size(0.25, 0.0) == 1.0
    assert adaptive_step_size(4.0, 1.0) == pytest.approx(1.0 / 3.0)


def test_exponential_weights_equals_the_oew_correction():
    refs, ids, templates = _dictionary(seed=3)
    unknown = scaled_copy(templates[1], 4)
    oew = OptimisticExponentialWeights(refs, ids, M=10)
    ew = ExponentialWeights(refs, ids, M=10)
    oew.run(unknown)
    np.testing.assert_allclose(ew.run(unknown), np.array(oew.history["correction"]), rtol=1e-12, atol=1e-300)


def test_anytime_step_size():
    refs = np.ones((5, 30, 2))
    ew = ExponentialWeights(refs, M=10, eta="anytime")
    for _ in range(3):
        ew.update_with_loss(np.array([1.0, 0.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(ew.history["eta"], [math.sqrt(8 * math.log(5) / t) for t in (1, 2, 3)])
    total = sum(ew.history["eta"])
    expected = np.array([math.exp(-total), 1, 1, 1, 1])
    np.testing.assert_allclose(ew.belief, expected / expected.sum(), rtol=1e-12)


def test_oew_concentrates_faster_than_exponential_weights():
    faster = 0
    for seed in range(10):
        rng = np.random.default_rng(100 + seed)
        refs, ids, templates = synthetic_grasps(15, 3, rng)
        target = int(rng.integers(15))
        # a new grip (gain 0.6-1.6 varying smoothly, other hand, noise) of the first individual's grasp of `target`
        unknown = scaled_copy(refs[3 * target], rng)
        oew = OptimisticExponentialWeights(refs, ids, M=20).run(unknown)
        ew = ExponentialWeights(refs, ids, M=20).run(unknown)
        r_oew = rounds_to_concentrate(oew, target, 0.9)
        r_ew = rounds_to_concentrate(ew, target, 0.9)
        assert int(np.argmax(oew[-1])) == target, f"seed {seed}: OEW ends on the wrong object"
        assert r_oew is not None, f"seed {seed}: OEW never reached 0.9"
        faster += int(r_ew is None or r_oew < r_ew)
    assert faster >= 8


def test_rounds_to_concentrate():
    b = np.array([[0.5, 0.5], [0.95, 0.05], [0.8, 0.2], [0.92, 0.08], [0.99, 0.01]])
    assert rounds_to_concentrate(b, 0) == 4
    assert rounds_to_concentrate(b, 1) is None
    assert rounds_to_concentrate(b[1:2], 0) == 1


def test_multiple_individuals_labels_and_dict_prior():
    refs, ids, templates = _dictionary(seed=1)
    names = np.array(["mug", "book", "can", "flask"])[ids]
    unknown = scaled_copy(templates[3], 2)
    oew = OptimisticExponentialWeights(refs, list(names), M=10, prior={"flask": 1.0, "mug": 1.0})
    assert oew.objects == ["mug", "book", "can", "flask"]
    np.testing.assert_allclose(oew.belief, [0.5, 0.0, 0.0, 0.5])
    oew.run(unknown)
    assert oew.predict() == "flask"
    assert set(oew.predict_proba()) == {"mug", "book", "can", "flask"}


def test_streaming_equals_batches_and_checkpoint_roundtrip():
    refs, ids, templates = _dictionary(seed=2)
    unknown = scaled_copy(templates[2], 9)
    a = OptimisticExponentialWeights(refs, ids, M=10)
    b = OptimisticExponentialWeights(refs, ids, M=10)
    out_a = [a.update(unknown[i:i + 10]) for i in range(0, 100, 10)]
    out_b = [p for p in (b.learn_one(x) for x in unknown[:100]) if p is not None]
    np.testing.assert_array_equal(np.array(out_a), np.array(out_b))
    b.learn_one(unknown[100])  # one sample pending in the checkpoint
    c = OptimisticExponentialWeights.from_state(b.state_dict())
    np.testing.assert_array_equal(b.run(unknown[101:]), c.run(unknown[101:]))


@pytest.mark.parametrize("cls", [OptimisticExponentialWeights, ExponentialWeights])
def test_generic_learner_checks(cls):
    refs, ids, templates = _dictionary(seed=4, n_samples=24)
    unknown = scaled_copy(templates[0], 1)
    check_learner(lambda seed: cls(refs, ids, M=3), unknown, np.zeros(len(unknown)))


def test_input_validation():
    refs, ids, _ = _dictionary(n_samples=40)
    oew = OptimisticExponentialWeights(refs, ids, M=10)
    bad = np.ones((10, 3))
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match="batch contains 1 non-finite"):
        oew.update(bad)
    with pytest.raises(ValueError, match=r"batch has shape \(9, 3\), expected \(10, 3\)"):
        oew.update(np.ones((9, 3)))
    with pytest.raises(ValueError, match=r"batch has shape \(10, 4\)"):
        oew.update(np.ones((10, 4)))
    with pytest.raises(ValueError, match="x has 2 features, expected 3"):
        oew.learn_one(np.ones(2))
    before = oew.belief
    for _ in range(4):
        oew.update(np.ones((10, 3)))
    with pytest.raises(ValueError, match="round 5 needs dictionary samples 40..49"):
        oew.update(np.ones((10, 3)))
    assert oew.rounds_done == 4 and before.shape == (4,)
    with pytest.raises(ValueError, match="loss must be non-negative"):
        oew.update_with_loss(np.array([1.0, -0.1, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"loss has shape \(3,\)"):
        oew.update_with_loss(np.ones(3))
    nan_refs = refs.copy()
    nan_refs[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="dictionary contains 1 non-finite"):
        OptimisticExponentialWeights(nan_refs, ids)
    with pytest.raises(ValueError, match="dictionary must have 3 dimension"):
        OptimisticExponentialWeights(refs[0], ids)
    with pytest.raises(ValueError, match="entries must share one shape"):
        OptimisticExponentialWeights([refs[0], refs[1][:-1]])
    with pytest.raises(ValueError, match="object_ids has 3 labels for 8"):
        OptimisticExponentialWeights(refs, [0, 1, 2])
    with pytest.raises(ValueError, match="M=41 exceeds the 40 samples"):
        OptimisticExponentialWeights(refs, ids, M=41)
    with pytest.raises(ValueError, match="M .* must be a positive int"):
        OptimisticExponentialWeights(refs, ids, M=0)
    with pytest.raises(ValueError, match=r"prior has shape \(3,\), expected \(4\)"):
        OptimisticExponentialWeights(refs, ids, prior=np.ones(3))
    with pytest.raises(ValueError, match="prior has negative weight"):
        OptimisticExponentialWeights(refs, ids, prior=np.array([1.0, -1.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="prior has no positive weight"):
        OptimisticExponentialWeights(refs, ids, prior=np.zeros(4))
    with pytest.raises(ValueError, match="prior contains 1 non-finite"):
        OptimisticExponentialWeights(refs, ids, prior=np.array([1.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"prior names object\(s\) \['pen'\]"):
        OptimisticExponentialWeights(refs, ids, prior={"pen": 1.0})
    with pytest.raises(ValueError, match="combine must be"):
        OptimisticExponentialWeights(refs, ids, combine="max")
    with pytest.raises(ValueError, match="eta must be"):
        ExponentialWeights(refs, ids, eta=-1.0)
    with pytest.raises(ValueError, match="stream reaches sample 50"):
        OptimisticExponentialWeights(refs, ids, M=10).run(np.ones((50, 3)))


def test_reset_starts_over_with_a_new_prior():
    refs, ids, templates = _dictionary(seed=5)
    unknown = scaled_copy(templates[1], 3)
    oew = OptimisticExponentialWeights(refs, ids, M=10)
    first = oew.run(unknown)
    oew.reset(prior=np.array([0.1, 0.6, 0.2, 0.1]))
    assert oew.rounds_done == 0 and oew.history["belief"] == []
    np.testing.assert_allclose(oew.belief, [0.1, 0.6, 0.2, 0.1])
    fresh = OptimisticExponentialWeights(refs, ids, M=10, prior=np.array([0.1, 0.6, 0.2, 0.1]))
    np.testing.assert_array_equal(oew.run(unknown), fresh.run(unknown))
    oew.reset()
    np.testing.assert_array_equal(oew.run(unknown), first)


def test_bench_quick_reports_consistent_numbers():
    from types import SimpleNamespace

    from scenarios.bench import oew as bench_oew

    config = {**bench_oew.default_config(), **bench_oew.quick_config()}
    results = bench_oew.run(config, SimpleNamespace(seed=0))
    timing = results["timing"]
    assert [r["n_objects"] for r in timing] == [15, 200]
    for r in timing:
        assert r["oew_50_rounds_s"] == pytest.approx(50 * r["oew_round_s"])
        assert r["ratio_to_paper"] == pytest.approx(r["oew_50_rounds_s"] / 0.128)
    assert len(results["table"]["rows"]) == 2 and len(results["table"]["columns"]) == 7
    for c in results["concentration"]:  # the optimistic step puts OEW one round ahead
        assert c["oew"]["rounds"] is not None and c["oew"]["rounds"] < c["ew"]["rounds"]
    assert any("fewer rounds than EW" in note for note in results["notes"])
