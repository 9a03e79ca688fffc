"""The small protocol every online learner of the testbed follows.

A learner is given numpy arrays, never simulator objects. It learns one sample at a time
(``learn_one``) and predicts one sample at a time (``predict_one``); classifiers also give
``predict_proba_one``. Anything random takes a ``seed`` (int or ``numpy.random.Generator``).
Checkpoints are ``state_dict()`` / ``from_state(state)``: a plain dict of numpy arrays, numbers,
strings, lists and dicts that round-trips to an identical learner.

Example:

>>> import numpy as np
>>> class Mean(OnlineRegressor):
...     def __init__(self):
...         self.n = 0
...         self.mean = None
...     def learn_one(self, x, y):
...         x, y = self._check_xy(x, y)
...         self.mean = y.copy() if self.mean is None else self.mean + (y - self.mean) / (self.n + 1)
...         self.n += 1
...     def predict_one(self, x):
...         self._check_x(x)
...         return self.mean.copy()
>>> m = Mean()
>>> m.learn_one(np.zeros(2), np.array([1.0]))
>>> m.learn_one(np.zeros(2), np.array([3.0]))
>>> m.predict_one(np.zeros(2))
array([2.])
>>> Mean.from_state(m.state_dict()).predict_one(np.zeros(2))
array([2.])
"""

from __future__ import annotations

import copy
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from common.errors import TestbedError

__all__ = [
    "LearnerError",
    "MAX_ABS_INPUT",
    "check_label",
    "check_finite_output",
    "OnlineLearner",
    "OnlineClassifier",
    "OnlineRegressor",
    "ScoreClassifier",
    "as_generator",
    "check_array",
    "check_batch_xy",
    "save_checkpoint",
    "load_checkpoint",
]


#: largest magnitude a learner accepts in an input or a target. It is far beyond any reading of the
#: testbed's sensors in SI units (a force of 1e12 N, an angle of 1e12 rad) and keeps squares and sums
#: of squares of thousands of features (1e24 x 1e4) far inside float64's range (1e308), so kernels,
#: distances and Gram matrices stay finite; a value beyond it is a diverged simulation or a unit
#: mistake, reported instead of turning into NaN downstream.
MAX_ABS_INPUT = 1e12


class LearnerError(TestbedError, ValueError):
    """A learner was given an input it cannot use, or could not give a finite result."""


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    """A ``numpy.random.Generator`` from an int seed or an existing generator (never global state)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        raise LearnerError("a seed is required: pass an int or a numpy.random.Generator (no global random state)")
    return np.random.default_rng(seed)


def check_array(value: Any, name: str, ndim: int | None = None, shape: tuple[int | None, ...] | None = None,
                owner: str = "learner", max_abs: float = MAX_ABS_INPUT) -> np.ndarray:
    """Validate and copy an input array: finite float64, ``|value| <= max_abs`` (:data:`MAX_ABS_INPUT`),
    with the expected number of dimensions / shape.

    Raises :class:`LearnerError` (a ``ValueError``) naming the argument and what is wrong with it,
    before any state is touched.
    """
    try:
        arr = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError, OverflowError) as exc:
        raise LearnerError(f"{owner}: {name} must be numeric, got {type(value).__name__}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise LearnerError(f"{owner}: {name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        if len(shape) != arr.ndim or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise LearnerError(f"{owner}: {name} has shape {arr.shape}, expected {want}")
    # one reduction answers both checks for a valid array: NaN propagates through the maximum and inf is
    # never below it; only a rejected array is looked at again, to say what is wrong with it
    peak = float(np.abs(arr).max()) if arr.size else 0.0
    if not (peak <= max_abs and peak < np.inf):
        if not np.all(np.isfinite(arr)):
            bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
            raise LearnerError(f"{owner}: {name} contains {bad} non-finite value(s) (NaN or inf)")
        raise LearnerError(f"{owner}: {name} holds {peak:.3g}, beyond the accepted "
                           f"magnitude {max_abs:g} (a diverged simulation or a unit mistake?)")
    return arr


def check_label(y: Any, owner: str = "learner") -> Any:
    """A class label: hashable, not ``None``, and when it is a number, a finite one (returned as a plain scalar)."""
    if isinstance(y, np.ndarray):
        if y.ndim != 0:
            raise LearnerError(f"{owner}: label y must be a single class label, got an array of shape {y.shape}")
        y = y.item()
    if isinstance(y, np.generic):
        y = y.item()
    if y is None:
        raise LearnerError(f"{owner}: label y must be a class label, got None")
    if isinstance(y, (float, complex)) and not np.isfinite(y):
        raise LearnerError(f"{owner}: label y must be a class label, got {y!r}")
    try:
        hash(y)
    except TypeError as exc:
        raise LearnerError(f"{owner}: label y must be hashable, got {type(y).__name__}") from exc
    return y


def check_finite_output(values: np.ndarray, owner: str, what: str = "scores") -> np.ndarray:
    """Raise :class:`LearnerError` when a learner's output is not finite (its state has degenerated)."""
    if not np.isfinite(values).all():
        raise LearnerError(f"{owner}: the {what} are not finite ({values!r}); the learner's state has "
                           f"degenerated (inputs too large or a hyperparameter out of range)")
    return values


def check_batch_xy(X: Any, Y: Any, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Validate a batch training set: ``X`` (n, d) and ``Y`` (n,) or (n, m), returned as (n, d), (n, m)."""
    X = check_array(X, "X", ndim=2, owner=owner)
    Y = check_array(Y, "Y", owner=owner)
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.ndim != 2 or len(Y) != len(X):
        raise LearnerError(f"{owner}: Y must be (n,) or (n, m) with n = {len(X)}, got shape {Y.shape}")
    return X, Y


def _copy_state(value: Any) -> Any:
    if isinstance(value, np.random.Generator):
        return {"__generator__": copy.deepcopy(value.bit_generator.state)}
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, dict):
        return {k: _copy_state(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy_state(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_copy_state(v) for v in value)
    if isinstance(value, OnlineLearner):
        return {"__learner__": type(value).__module__ + ":" + type(value).__qualname__,
                "state": value.state_dict()}
    return copy.deepcopy(value)


def _restore_state(value: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {"__generator__"}:
            state = value["__generator__"]
            bitgen = getattr(np.random, state["bit_generator"])()
            bitgen.state = copy.deepcopy(state)
            return np.random.Generator(bitgen)
        if set(value) == {"__learner__", "state"}:
            import importlib

            module_name, qualname = value["__learner__"].split(":")
            cls = importlib.import_module(module_name)
            for part in qualname.split("."):
                cls = getattr(cls, part)
            return cls.from_state(value["state"])
        return {k: _restore_state(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, list):
        return [_restore_state(v) for v in value]
    if isinstance(value, tuple):
        return tuple(_restore_state(v) for v in value)
    return copy.deepcopy(value)


class OnlineLearner:
    """Base class: input validation helpers and generic checkpoints.

    Subclasses keep all their state in instance attributes; ``state_dict`` copies them (numpy
    arrays copied, generators stored by bit-generator state) and ``from_state`` restores them
    without calling ``__init__``. Override both when a learner holds something else.
    """

    #: number of input features; set on the first sample when not given to the constructor
    n_features: int | None = None

    def learn_one(self, x: np.ndarray, y: Any) -> None:  # pragma: no cover - protocol
        raise NotImplementedError

    def predict_one(self, x: np.ndarray) -> Any:  # pragma: no cover - protocol
        raise NotImplementedError

    # -- validation -----------------------------------------------------------------------
    def _check_x(self, x: Any, fix_dim: bool = False) -> np.ndarray:
        """Validate one sample ``x`` (1-D, finite); on the first call with ``fix_dim`` it fixes ``n_features``."""
        arr = check_array(x, "x", ndim=1, owner=type(self).__name__)
        if self.n_features is None:
            if fix_dim:
                self.n_features = int(arr.shape[0])
        elif arr.shape[0] != self.n_features:
            raise LearnerError(f"{type(self).__name__}: x has {arr.shape[0]} features, expected {self.n_features}")
        return arr

    # -- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict:
        """A deep copy of the learner's state that ``from_state`` turns back into an identical learner."""
        return {"class": type(self).__module__ + ":" + type(self).__qualname__,
                "attributes": {k: _copy_state(v) for k, v in vars(self).items()}}

    @classmethod
    def from_state(cls, state: dict) -> "OnlineLearner":
        """Rebuild a learner from ``state_dict()`` output."""
        if "attributes" not in state:
            raise LearnerError(f"{cls.__name__}.from_state: not a learner state (no 'attributes' key)")
        obj = cls.__new__(cls)
        for key, value in state["attributes"].items():
            setattr(obj, key, _restore_state(value))
        return obj


class OnlineClassifier(OnlineLearner):
    """An online classifier. Labels are hashable (ints in the testbed's datasets).

    ``classes_`` lists the labels seen so far in order of first appearance. A label never seen in
    ``learn_one`` cannot be predicted; ``predict_one`` before any learning returns ``None`` and
    ``predict_proba_one`` an empty dict.
    """

    classes_: list

    def predict_proba_one(self, x: np.ndarray) -> dict:  # pragma: no cover - protocol
        raise NotImplementedError

    def _check_xy(self, x: Any, y: Any) -> tuple[np.ndarray, Any]:
        # the label first: a rejected sample must not fix n_features
        y = check_label(y, type(self).__name__)
        arr = self._check_x(x, fix_dim=True)
        return arr, y


class ScoreClassifier(OnlineClassifier):
    """A classifier that predicts the class of the highest score in ``decision_function(x)``.

    ``decision_function(x)`` returns one score per entry of ``classes_``; ``predict_proba_one`` is the
    softmax of the scores: a ranking of the classes, not a calibrated probability.
    """

    def decision_function(self, x: Any) -> np.ndarray:  # pragma: no cover - protocol
        raise NotImplementedError

    def _scores(self, x: Any) -> np.ndarray:
        scores = np.asarray(self.decision_function(x), dtype=float)
        return check_finite_output(scores, type(self).__name__)

    def predict_one(self, x: Any) -> Any:
        scores = self._scores(x)
        return self.classes_[int(np.argmax(scores))] if self.classes_ else None

    def predict_proba_one(self, x: Any) -> dict:
        scores = self._scores(x)
        if not self.classes_:
            return {}
        e = np.exp(scores - scores.max())
        return {c: float(v) for c, v in zip(self.classes_, e / e.sum())}


class OnlineRegressor(OnlineLearner):
    """An online regressor with vector targets: ``predict_one(x)`` returns a 1-D array."""

    n_outputs: int | None = None

    def _check_xy(self, x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
        arr = self._check_x(x, fix_dim=False)
        target = check_array(y, "y", owner=type(self).__name__)
        target = np.atleast_1d(target)
        if target.ndim != 1:
            raise LearnerError(f"{type(self).__name__}: y must be a scalar or 1-D, got shape {target.shape}")
        if self.n_outputs is not None and target.shape[0] != self.n_outputs:
            raise LearnerError(f"{type(self).__name__}: y has {target.shape[0]} outputs, expected {self.n_outputs}")
        # fix dimensions only after both arrays are valid, so a rejected sample leaves no trace
        if self.n_features is None:
            self.n_features = int(arr.shape[0])
        if self.n_outputs is None:
            self.n_outputs = int(target.shape[0])
        return arr, target


def save_checkpoint(learner: OnlineLearner, path: str | os.PathLike) -> Path:
    """Write ``learner.state_dict()`` to ``path`` atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(learner.state_dict(), fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_checkpoint(path: str | os.PathLike) -> OnlineLearner:
    """Load a learner written by ``save_checkpoint`` (only load files you trust: this unpickles)."""
    import importlib

    with open(path, "rb") as fh:
        state = pickle.load(fh)
    module_name, qualname = state["class"].split(":")
    cls: Any = importlib.import_module(module_name)
    for part in qualname.split("."):
        cls = getattr(cls, part)
    return cls.from_state(state)
