"""Every learner in ``learners/`` passes ``learners.checks.check_learner`` (found by walking the package).

Discovery: every public class defined in a ``learners`` module that is an ``OnlineLearner`` or has
``fit`` and ``predict`` (the batch models) is a learner. Each needs an entry in :data:`FACTORIES`:
``name -> (factory(seed), stream)``, where ``stream()`` gives ``(X, Y)``. Batch models are wrapped
by :class:`BatchAsOnline`, which refits the model on all samples so far at every ``learn_one``, so
the checks exercise the model's own validation, checkpointing and determinism. A learner module
added later without an entry here makes ``test_every_learner_has_a_factory`` fail, naming it:
add a factory (constructor arguments the checks can use) rather than skipping it. Classes that
look like learners but are not (a scaler, an internal building block) are listed in
:data:`NOT_LEARNERS` with the reason.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest

import learners
from learners.base import OnlineClassifier, OnlineLearner, OnlineRegressor, ScoreClassifier, check_array, check_label
from learners.checks import check_learner

BASES = {OnlineLearner, OnlineClassifier, OnlineRegressor, ScoreClassifier}

#: classes with fit/predict (or deriving from the protocol) that are not learners to check, and why
NOT_LEARNERS = {
    "learners.lssvm.MinMaxScaler": "an input scaler, not a model",
    "learners.esn.StatefulRegressor": "the base of the reservoir models (ESN, OESGP), checked through them",
    "learners.esn.ReservoirModel": "the shared reservoir part of ESN and OESGP, checked through them",
}


def discover() -> list[str]:
    """``module.Class`` of every learner class in the package, in a stable order."""
    found = []
    for info in sorted(pkgutil.iter_modules(learners.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"learners.{info.name}")
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ != module.__name__ or name.startswith("_") or cls in BASES:
                continue
            online = issubclass(cls, OnlineLearner)
            batch = callable(getattr(cls, "fit", None)) and callable(getattr(cls, "predict", None))
            if (online or batch) and not inspect.isabstract(cls) and not issubclass(cls, BaseException):
                found.append(f"{module.__name__}.{name}")
    return found


class BatchAsOnline(OnlineLearner):
    """A batch model seen through the online protocol: ``learn_one`` refits on every sample so far.

    The sample is handed to the model's ``fit`` untouched (the model validates it); only when the
    fit succeeds is it kept, so a rejected sample must leave the model as it was. ``min_fit``: samples
    before the first fit (until then ``predict_one`` gives ``None`` or zeros).
    """

    def __init__(self, model, classifier: bool, min_fit: int = 3):
        self.model = model
        self.classifier = classifier
        self.min_fit = min_fit
        self.X: list = []
        self.Y: list = []
        self.fitted = False

    def learn_one(self, x, y):
        X = self.X + [x]
        Y = self.Y + [y]
        if len(X) >= self.min_fit and (not self.classifier or len({check_label(v) for v in Y}) >= 2):
            self.model.fit(np.array(X, dtype=float) if self._rectangular(X) else X, np.array(Y))
            self.fitted = True
        else:
            # not fitted yet: validate as the model would, so that a bad sample is never kept
            check_array(x, "x", ndim=1, shape=(len(self.X[0]),) if self.X else None, owner="BatchAsOnline")
            if self.classifier:
                check_label(y)
            else:
                check_array(y, "y", owner="BatchAsOnline")
        self.X.append(np.array(x, dtype=float, copy=True))
        self.Y.append(np.array(y, copy=True))

    @staticmethod
    def _rectangular(X) -> bool:
        return len({np.shape(v) for v in X}) == 1

    def predict_one(self, x):
        if not self.fitted:
            check_array(x, "x", ndim=1, shape=(len(self.X[0]),) if self.X else None, owner="BatchAsOnline")
            return None if self.classifier else np.zeros(np.shape(self.Y[0]) if self.Y else 1)
        if np.ndim(x) != 1:
            raise ValueError(f"BatchAsOnline: x must be 1-D, got shape {np.shape(x)}")
        out = self.model.predict(np.asarray(x)[None, :])
        return out[0].item() if self.classifier else np.array(out[0], dtype=float)


class BatchClassifier(BatchAsOnline, OnlineClassifier):
    def __init__(self, model, min_fit: int = 3):
        super().__init__(model, classifier=True, min_fit=min_fit)

    def predict_proba_one(self, x):
        if not self.fitted:
            self.predict_one(x)
            return {}
        x2 = np.asarray(x)[None, :] if np.ndim(x) == 1 else np.asarray(x)
        if np.ndim(x) != 1:
            raise ValueError(f"BatchClassifier: x must be 1-D, got shape {np.shape(x)}")
        return self.model.object_probabilities(x2)


class BatchRegressor(BatchAsOnline, OnlineRegressor):
    def __init__(self, model, min_fit: int = 3):
        super().__init__(model, classifier=False, min_fit=min_fit)


# -- streams --------------------------------------------------------------------------------------

def two_cue_stream(n=24, seed=0, noise=0.15):
    """Four classes; cue 1 tells c // 2, cue 2 tells c % 2."""
    rng = np.random.default_rng(seed)
    y = np.r_[[0, 1, 2, 3], rng.integers(0, 4, n - 4)]
    centres = np.array([[0.0, 0.0], [1.0, 1.0]])
    X = np.hstack([centres[y // 2] + noise * rng.normal(size=(n, 2)),
                   centres[y % 2] + noise * rng.normal(size=(n, 2))])
    return X, y


def regression_stream(n=24, seed=0, d=3, m=2):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, d))
    Y = np.column_stack([np.sin(X @ rng.normal(size=d)) for _ in range(m)])
    return X, Y


def linear_id_stream(n=12, seed=8, n_params=4):
    rng = np.random.default_rng(seed)
    D = rng.normal(size=(n, 6, n_params))
    w = rng.normal(size=n_params)
    return D.reshape(n, -1), np.einsum("nap,p->na", D, w) + 0.01 * rng.normal(size=(n, 6))


def grasp_stream():
    from scenarios.bench.oew import scaled_copy, synthetic_grasps

    refs, ids, templates = synthetic_grasps(4, 2, 4, n_samples=24, n_channels=3)
    unknown = scaled_copy(templates[0], 1)
    return (refs, ids), unknown, np.zeros(len(unknown))


def _kernels():
    from learners.kernels import RBFKernel

    return [RBFKernel(2.0), RBFKernel(2.0)]


def _oew(cls_name):
    def make():
        from learners import oew

        (refs, ids), X, Y = grasp_stream()
        return (lambda seed: getattr(oew, cls_name)(refs, ids, M=3)), (X, Y)
    return make


def _simple(factory, stream):
    return lambda: (factory, stream())


def _kelm():
    from learners.kelm import KernelELMClassifier
    from learners.kernels import RBFKernel

    return _simple(lambda s: KernelELMClassifier(RBFKernel(2.0), n_hidden=8, seed=s), two_cue_stream)()


def _om(cls_name, **kw):
    def make():
        module = importlib.import_module({"OMELM": "learners.om_elm", "OM2": "learners.om2",
                                          "OMCL": "learners.omcl", "OMKC": "learners.omkc"}[cls_name])
        cls = getattr(module, cls_name)
        return (lambda s: cls([2, 2], _kernels(), seed=s, **kw)), two_cue_stream()
    return make


def _oselm(ensemble):
    def make():
        from learners.oselm import OSELM, OSELMEnsemble

        if ensemble:
            return (lambda s: OSELMEnsemble([2, 2], n_hidden=12, n_initial=6, seed=s)), two_cue_stream()
        return (lambda s: OSELM(n_hidden=12, n_initial=6, seed=s)), two_cue_stream()
    return make


def _rls():
    from learners.linear_id import RecursiveLeastSquares

    return (lambda s: RecursiveLeastSquares(4, weights=np.arange(1.0, 7.0), forgetting=0.99, seed=s)), \
        linear_id_stream()


def _offline(cls_name, **kw):
    def make():
        from learners import offline

        cls = getattr(offline, cls_name)
        return (lambda s: BatchClassifier(cls(seed=s, max_iter=50, **kw))), two_cue_stream(16)
    return make


def _lssvm():
    from learners.lssvm import LSSVMRegressor

    return (lambda s: BatchRegressor(LSSVMRegressor(c_grid=np.array([1.0, 10.0]), gamma_grid=np.array([0.5, 2.0]),
                                                    selection_size=20, seed=s))), regression_stream(12)


def _lm():
    from learners.lm_network import LMNetwork

    return (lambda s: BatchRegressor(LMNetwork(hidden_sizes=(3,), max_epochs=4, seed=s), min_fit=6)), \
        regression_stream(12)


def _forward(kind):
    def make():
        from learners.ensemble import Ensemble
        from learners.esn import ESN
        from learners.oesgp import OESGP
        from learners.rarx import RARX
        from learners.sparse_gp import SparseOnlineGP

        makers = {
            "esn": lambda s: ESN(3, 2, n_units=20, seed=s),
            "oesgp": lambda s: OESGP(3, 2, n_units=20, capacity=10, seed=s),
            "rarx": lambda s: RARX(2, 1, na=2, nb=1, seed=s),
            "sparse_gp": lambda s: SparseOnlineGP(3, 2, capacity=10, seed=s),
            "ensemble": lambda s: Ensemble([ESN(3, 2, n_units=10, seed=s), RARX(2, 1, seed=s)]),
            "lwpr": lambda s: __import__("learners.lwpr", fromlist=["LWPR"]).LWPR(3, 2, seed=s),
        }
        return makers[kind], regression_stream(16)
    return make


#: learner -> () -> (factory(seed), (X, Y)); every discovered learner needs one
FACTORIES = {
    "learners.ensemble.Ensemble": _forward("ensemble"),
    "learners.esn.ESN": _forward("esn"),
    "learners.oesgp.OESGP": _forward("oesgp"),
    "learners.rarx.RARX": _forward("rarx"),
    "learners.sparse_gp.SparseOnlineGP": _forward("sparse_gp"),
    "learners.lwpr.LWPR": _forward("lwpr"),
    "learners.kelm.KernelELMClassifier": _kelm,
    "learners.linear_id.RecursiveLeastSquares": _rls,
    "learners.lm_network.LMNetwork": _lm,
    "learners.lssvm.LSSVMRegressor": _lssvm,
    "learners.oew.ExponentialWeights": _oew("ExponentialWeights"),
    "learners.oew.OptimisticExponentialWeights": _oew("OptimisticExponentialWeights"),
    "learners.offline.KernelSVM": _offline("KernelSVM", max_train=None),
    "learners.offline.LinearSVM": _offline("LinearSVM", max_train=None),
    "learners.offline.LogisticRegression": _offline("LogisticRegression", max_train=None),
    "learners.om2.OM2": _om("OM2"),
    "learners.om_elm.OMELM": _om("OMELM", n_hidden=8),
    "learners.omcl.OMCL": _om("OMCL"),
    "learners.omkc.OMKC": _om("OMKC"),
    "learners.oselm.OSELM": _oselm(False),
    "learners.oselm.OSELMEnsemble": _oselm(True),
}

DISCOVERED = discover()


def test_discovery_finds_the_known_learners():
    # guards the walk itself: a broken discovery would make the parametrised test below vacuous
    for name in ("learners.om_elm.OMELM", "learners.lssvm.LSSVMRegressor", "learners.offline.LinearSVM",
                 "learners.lm_network.LMNetwork", "learners.oew.OptimisticExponentialWeights"):
        assert name in DISCOVERED


def test_every_learner_has_a_factory():
    missing = [n for n in DISCOVERED if n not in FACTORIES and n not in NOT_LEARNERS]
    assert not missing, (f"learner(s) without a factory in {__file__}: {', '.join(missing)}; add an entry to "
                         f"FACTORIES (constructor arguments and a short stream) so check_learner runs on them")
    stale = [n for n in FACTORIES if n not in DISCOVERED]
    assert not stale, f"FACTORIES names learners that no longer exist: {', '.join(stale)}"


@pytest.mark.parametrize("name", [n for n in DISCOVERED if n not in NOT_LEARNERS])
def test_check_learner(name):
    if name not in FACTORIES:
        pytest.fail(f"{name} has no factory in FACTORIES; add one (see the module docstring)")
    factory, (X, Y) = FACTORIES[name]()
    check_learner(factory, X, Y)
