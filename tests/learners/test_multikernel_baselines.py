import numpy as np
import pytest

from learners.checks import check_learner
from learners.evaluation import progressive_validation
from learners.kernels import RBFKernel
from learners.om2 import OM2
from learners.omcl import OMCL, Projectron2
from learners.omkc import OMKC


def two_cue_stream(n, seed, noise=0.15):
    """Four classes; cue 1 tells c // 2, cue 2 tells c % 2 (each cue alone is ambiguous)."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 4, n)
    centres = np.array([[0.0, 0.0], [1.0, 1.0]])
    return np.hstack([centres[y // 2] + noise * rng.normal(size=(n, 2)),
                      centres[y % 2] + noise * rng.normal(size=(n, 2))]), y


KERNELS = [RBFKernel(2.0), RBFKernel(2.0)]
FACTORIES = {
    "OM2": lambda s: OM2([2, 2], KERNELS, seed=s),
    "OMCL": lambda s: OMCL([2, 2], KERNELS, seed=s),
    "OMKC": lambda s: OMKC([2, 2], KERNELS, seed=s),
}


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_generic_checks(name):
    X, y = two_cue_stream(40, 0)
    check_learner(FACTORIES[name], X, y)


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_unseen_classes(name):
    X, _ = two_cue_stream(5, 1)
    m = FACTORIES[name](0)
    assert m.predict_one(X[0]) is None and m.predict_proba_one(X[0]) == {}
    m.learn_one(X[0], "cup")
    assert m.predict_one(X[1]) == "cup"
    m.learn_one(X[1], "can")
    proba = m.predict_proba_one(X[2])
    assert list(proba) == ["cup", "can"] and sum(proba.values()) == pytest.approx(1.0)


def separable_stream(n, seed, noise=0.1):
    """Three classes, each cue separates them on its own (clusters 1 apart, noise 0.1)."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 3, n)
    centres = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    return np.hstack([centres[y] + noise * rng.normal(size=(n, 2)),
                      centres[(y + 1) % 3] + noise * rng.normal(size=(n, 2))]), y


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_zero_error_in_the_tail_of_a_separable_stream(name):
    X, y = separable_stream(400, 2)
    out = progressive_validation(FACTORIES[name](0), X, y)
    assert sum(out["mistakes"][-150:]) == 0, name


def test_om2_keeps_theta_norms_exact_and_weights_follow_the_p_norm_rule():
    X, y = two_cue_stream(120, 3, noise=0.4)
    m = OM2([2, 2], KERNELS)
    for x, label in zip(X, y):
        m.learn_one(x, label)
    n = m.n_support
    assert 0 < n < len(X)
    coef = m._coef[:n]
    for j, (k, st) in enumerate(zip(KERNELS, m.stores)):
        K = k(st.X, st.X)
        assert m.theta_sq[j] == pytest.approx(np.trace(coef.T @ K @ coef), rel=1e-9)
    norms = np.sqrt(m.theta_sq)
    q = 2.0  # two kernels: q = 2 ln 2 < 2, so the default is q = 2 and the weights are all 1/2
    assert m.q == pytest.approx(q)
    np.testing.assert_allclose(m.kernel_weights(), 0.5)
    np.testing.assert_allclose(m.kernel_weights_, 0.5 * norms)


def test_om2_first_update_has_unit_rate():
    m = OM2([1, 1], [RBFKernel(), RBFKernel()])
    m.learn_one(np.array([0.0, 0.0]), "a")  # f = 0, margin 0: eta = min(1, 1 - 0) = 1
    np.testing.assert_allclose(m._coef[:1], [[1.0]])
    m.learn_one(np.array([5.0, 5.0]), "b")  # far away: f ~ 0, a mistake with eta = 1
    np.testing.assert_allclose(m._coef[1], [-1.0, 1.0], atol=1e-9)


def test_projectron_projects_duplicates_and_respects_its_budget():
    rng = np.random.default_rng(4)
    p = Projectron2(RBFKernel(1.0), 2, eta=0.1)
    p.add_class()
    p.add_class()
    x0, x1 = np.array([0.0, 0.0]), np.array([3.0, 0.0])
    for x, c in [(x0, 0), (x1, 1)] * 4:
        f, k = p.scores(x)
        p.update(x, c, f, k)
    assert p.store.n == 2  # the repeated samples have projection error 0: no new support
    capped = Projectron2(RBFKernel(1.0), 2, eta=1e-6, budget=5)
    for _ in range(3):
        capped.add_class()
    for x, c in zip(rng.normal(scale=3.0, size=(60, 2)), rng.integers(0, 3, 60)):
        f, k = capped.scores(x)
        capped.update(x, int(c), f, k)
    assert capped.store.n == 5


def test_omkc_with_certain_updates_is_a_weighted_kernel_perceptron():
    # delta = 1 makes every update certain: each (class, kernel) is a plain kernel perceptron and its
    # weight is beta^(its mistakes), rescaled by the largest weight of the class
    X, y = two_cue_stream(60, 5, noise=0.3)
    m = OMKC([2, 2], KERNELS, beta=0.8, delta=1.0, seed=0)
    for x, label in zip(X, y):
        m.learn_one(x, label)
    for i, (k, cue) in enumerate(zip(KERNELS, (slice(0, 2), slice(2, 4)))):
        for mi, c in enumerate(m.classes_):
            sv, coef, mistakes = [], [], 0
            first = list(y).index(c)
            for x, label in list(zip(X, y))[first:]:
                t = 1.0 if label == c else -1.0
                f = sum(a * k(x[None, cue], s[None])[0, 0] for a, s in zip(coef, sv))
                if t * f <= 0:
                    mistakes += 1
                    sv.append(x[cue])
                    coef.append(t)
            if mi == 0 and i == 0:
                ref_mistakes = {}
            ref_mistakes[(mi, i)] = mistakes
            out = m._outputs(X[0])[mi, i]
            f0 = sum(a * k(X[0][None, cue], s[None])[0, 0] for a, s in zip(coef, sv))
            assert out == pytest.approx(f0, abs=1e-9)
    for mi in range(len(m.classes_)):
        w = np.array([0.8 ** ref_mistakes[(mi, i)] for i in range(2)])
        np.testing.assert_allclose(m.w[mi], w / w.max(), rtol=1e-9)
