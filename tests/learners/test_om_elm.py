import numpy as np
import pytest

from learners.checks import check_learner
from learners.evaluation import progressive_validation
from learners.kernels import RBFKernel
from learners.om_elm import OMELM, default_p, grad_conjugate_group_norm


def two_cue_stream(n, seed, noise=0.15):
    """Four classes; cue 1 tells only c // 2, cue 2 only c % 2, so each cue alone is ambiguous."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 4, n)
    centres = np.array([[0.0, 0.0], [1.0, 1.0]])
    cue1 = centres[y // 2] + noise * rng.normal(size=(n, 2))
    cue2 = centres[y % 2] + noise * rng.normal(size=(n, 2))
    return np.hstack([cue1, cue2]), y


def _model(**kw):
    kw.setdefault("seed", 0)
    return OMELM(cue_dims=[2, 2], kernels=[RBFKernel(2.0), RBFKernel(2.0)], **kw)


def test_generic_checks():
    X, y = two_cue_stream(40, 0)
    check_learner(lambda s: _model(n_hidden=12, seed=s), X, y)


def test_unseen_class_handling():
    X, y = two_cue_stream(10, 1)
    m = _model()
    assert m.predict_one(X[0]) is None and m.predict_proba_one(X[0]) == {}
    m.learn_one(X[0], "first")  # one class known: learned against an unseen class of score 0
    assert m.n_updates == 1 and m.predict_one(X[1]) == "first"
    m.learn_one(X[1], "second")
    proba = m.predict_proba_one(X[1])
    assert list(proba) == ["first", "second"] and sum(proba.values()) == pytest.approx(1.0)
    assert m.weight_matrix_.shape == (2, 2)


def test_default_p_and_settable_p():
    assert default_p(5) == pytest.approx(2 * np.log(5) / (2 * np.log(5) - 1))
    assert default_p(2) == 2.0 and default_p(1) == 2.0
    m = _model(p=1.5)
    assert m.q == pytest.approx(3.0)
    with pytest.raises(ValueError, match="p must lie"):
        _model(p=3.0)


def test_eq15_closed_form():
    theta = np.array([[3.0, 0.0, 1.0], [4.0, 0.0, 0.0]])
    q = 3.0
    # group norms 5, 0, 1; ||theta||_{2,q} = (125 + 1)^(1/3)
    total = 126.0 ** (1 / 3)
    expected = np.array([[3 * (5 / total) ** (q - 2) / q, 0.0, (1 / total) ** (q - 2) / q],
                         [4 * (5 / total) ** (q - 2) / q, 0.0, 0.0]])
    np.testing.assert_allclose(grad_conjugate_group_norm(theta, q), expected, rtol=1e-13)


def test_weights_stay_non_negative_where_the_dual_goes_negative():
    X, y = two_cue_stream(250, 2, noise=0.4)
    m = _model(n_hidden=40)
    saw_negative_dual = False
    for x, label in zip(X, y):
        m.learn_one(x, label)
        assert np.all(m.W_ >= 0.0)
        saw_negative_dual |= bool(np.any(m.gamma_ < 0.0))
        np.testing.assert_allclose(m.W_, grad_conjugate_group_norm(np.maximum(m.gamma_, 0.0), m.q))
    assert saw_negative_dual  # so the projection onto W' >= 0 was exercised
    # the kernel weights are the column norms of W' (eq 3), not merely non-negative numbers
    np.testing.assert_allclose(m.kernel_weights_, np.linalg.norm(m.W_, axis=0))


def test_one_kernel_reduces_to_a_kernel_elm_trained_on_its_update_set():
    rng = np.random.default_rng(3)
    y = rng.integers(0, 3, 150)
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])[y] + 0.3 * rng.normal(size=(150, 2))
    k, C = RBFKernel(1.5), 10.0
    m = OMELM(cue_dims=[2], kernels=[k], C=C, n_hidden=None, weight_sharing="cue", seed=0)
    update_set = []
    for x, label in zip(X, y):
        before = m.n_updates
        m.learn_one(x, label)
        if m.n_updates > before:
            update_set.append((x, label))
    assert 0 < len(update_set) < len(X)
    S = np.array([x for x, _ in update_set])
    Y = -np.ones((len(S), 3))
    Y[np.arange(len(S)), [m.classes_.index(label) for _, label in update_set]] = 1.0
    alpha = np.linalg.solve(np.eye(len(S)) / C + k(S, S), Y)  # eq 9 on the update set
    Xq = np.random.default_rng(4).normal(0.5, 0.6, size=(50, 2))
    elm_scores = k(Xq, S) @ alpha
    w = m.kernel_weights_[0]
    assert w > 0
    np.testing.assert_allclose([m.decision_function(q) for q in Xq], w * elm_scores, atol=1e-9)
    assert [m.predict_one(q) for q in Xq] == [m.classes_[i] for i in np.argmax(elm_scores, axis=1)]


def test_fusing_two_ambiguous_cues_beats_each_cue_alone():
    X, y = two_cue_stream(400, 5)
    fused = progressive_validation(_model(n_hidden=60), X, y)["final_aer"]
    single = []
    for cue in (slice(0, 2), slice(2, 4)):
        one = OMELM(cue_dims=[2], kernels=[RBFKernel(2.0)], n_hidden=60, seed=0)
        single.append(progressive_validation(one, X[:, cue], y)["final_aer"])
    # each cue alone cannot do better than chance between the two classes it confuses (AER >= ~0.5)
    assert min(single) > 0.4
    assert fused < 0.1 < max(single)
    assert fused < min(single)


def test_zero_error_in_the_tail_of_a_separable_stream():
    X, y = two_cue_stream(400, 6, noise=0.08)
    out = progressive_validation(_model(n_hidden=60), X, y)
    assert sum(out["mistakes"][-200:]) == 0
    assert out["n_mistakes"] < 40


@pytest.mark.parametrize("stacked", [True, False])
def test_predict_then_learn_evaluates_each_kernel_pair_once(stacked):
    X, y = two_cue_stream(80, 7)
    m = _model(n_hidden=None)  # dual throughout: every update set member stays a support
    if not stacked:
        m = OMELM(m.cue_dims, m.kernels, C=m.C, n_hidden=None, seed=0, stacked_rows=False)
    expected = 0
    for x, label in zip(X, y):
        expected += m.n_updates  # one row against the supports stored so far
        m.predict_one(x)
        m.learn_one(x, label)
    for elm in m.elms:
        assert elm.store.n == m.n_updates
        # the rows come from the stacked store for all cues at once, or from each cue ELM's own store
        assert elm.store.n_kernel_evaluations == (0 if stacked else expected)
    if stacked:
        assert m._rows.n == m.n_updates
        assert m._rows.n_kernel_evaluations == expected * len(m.elms)


def test_stacked_kernel_rows_give_the_per_cue_predictions_and_scores_bit_for_bit():
    from learners.kernels import ExpChi2Kernel, RBFKernel

    rng = np.random.default_rng(3)
    n, dims = 260, [6, 8, 5]
    y = rng.integers(0, 4, n)
    y[rng.random(n) < 0.2] = rng.integers(0, 4)  # label noise: many updates, the switch to primal happens
    proto = rng.dirichlet(np.ones(8), size=4)
    X = np.hstack([y[:, None] + 0.5 * rng.normal(size=(n, 6)),
                   rng.dirichlet(np.ones(8), size=n) * 0.5 + proto[y] * 0.5,
                   rng.dirichlet(np.ones(5), size=n)])
    kernels = [RBFKernel(0.5), ExpChi2Kernel(2.0), ExpChi2Kernel(1.0)]
    models = [OMELM(dims, kernels, n_hidden=40, seed=1, stacked_rows=s) for s in (False, True)]
    preds = [[], []]
    for x, label in zip(X, y):
        for m, p in zip(models, preds):
            p.append(m.predict_one(x))
            m.learn_one(x, label)
    assert all(elm.mode == "primal" for elm in models[1].elms)
    assert preds[0] == preds[1]
    np.testing.assert_array_equal(models[0].decision_function(X[7]), models[1].decision_function(X[7]))
    np.testing.assert_array_equal(models[0].kernel_weights_, models[1].kernel_weights_)
    assert models[0].n_updates == models[1].n_updates > 40


def _grasp_stream(rng, n_grasps=60, frames=120, d=6):
    """Two classes; each grasp its own pattern (class mean plus an offset), its frames near-identical."""
    labels = rng.integers(0, 2, n_grasps)
    grasps = [(2.0 * lab - 1.0) + rng.normal(0, 1.5, d) + 0.05 * rng.normal(size=(frames, d)) for lab in labels]
    X = np.vstack(grasps)
    X = np.hstack([X, X + 0.1 * rng.normal(size=X.shape), X + 0.1 * rng.normal(size=X.shape)])
    return X, np.repeat(labels, frames), d


def test_switching_to_the_primal_keeps_learning_new_grasps():
    # random hidden neurons approximate the kernel everywhere, so a grasp unlike every earlier one still
    # has a unit-length h(x) and RLS learns it; Nystroem neurons centred on 40 samples of S give such a
    # grasp h(x) ~ 0, every class scores ~ 0 and the grasp is never learned (full bottles5: AER 0.32)
    X, y, d = _grasp_stream(np.random.default_rng(1))
    half = len(y) // 2
    mistakes = {}
    for layer, n_hidden in (("random", 40), ("nystroem", 40), ("random", None)):   # None: the dual throughout
        model = OMELM([d, d, d], [RBFKernel(0.5) for _ in range(3)], C=10.0, n_hidden=n_hidden, seed=0,
                      hidden_layer=layer)
        wrong = np.array(progressive_validation(model, X, y)["predictions"]) != y
        mistakes[layer, n_hidden] = int(wrong[half:].sum())
        assert n_hidden is None or all(elm.mode == "primal" for elm in model.elms)
    assert mistakes["random", None] <= 5  # the dual learns each new grasp within a frame or two
    assert mistakes["random", 40] <= 3 * mistakes["random", None] + 10
    assert mistakes["nystroem", 40] > 10 * (mistakes["random", 40] + 1)


@pytest.mark.parametrize("cut", [30, 90])
def test_a_restored_checkpoint_goes_on_bit_for_bit(cut):
    # before (30) and after (90) the switch: the stacked rows' kept sums and buffers survive a restore
    from learners.kernels import ExpChi2Kernel, RBFKernel

    rng = np.random.default_rng(5)
    n, dims = 140, [4, 6, 5]
    y = rng.integers(0, 3, n)
    X = np.hstack([y[:, None] + 0.5 * rng.normal(size=(n, 4)), rng.dirichlet(np.ones(6), size=n),
                   rng.dirichlet(np.ones(5), size=n)])
    model = OMELM(dims, [RBFKernel(0.5), ExpChi2Kernel(2.0), ExpChi2Kernel(1.0)], n_hidden=40, seed=2)
    for x, label in zip(X[:cut], y[:cut]):
        model.predict_one(x)
        model.learn_one(x, label)
    restored = OMELM.from_state(model.state_dict())
    for x, label in zip(X[cut:], y[cut:]):
        np.testing.assert_array_equal(restored.decision_function(x), model.decision_function(x))
        model.learn_one(x, label)
        restored.learn_one(x, label)
    assert model.n_updates > 40 and all(elm.mode == "primal" for elm in restored.elms)
