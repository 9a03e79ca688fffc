"""Online ensemble of regressors weighted by cumulative and current errors (paper 002, eqs 2-4).

Paper 002, section 3.1. At step ``t`` the ensemble predicts with the weights of the previous step
(eq. 2), ``x_E(t) = sum_i w_i(t-1) x_i(t)``; once the true ``x'(t)`` is seen, each member's

* ``e_s,i(t)``: squared error of this step, averaged over the output dimensions,
* ``e_c,i(t)``: the running mean of ``e_s,i`` over the steps so far (the paper's "cumulative mean
  squared error"),

give the score ``beta_i(t) = alpha / e_c,i(t) + (1 - alpha) / e_s,i(t)`` (``alpha`` in (0.5, 1): the
cumulative error counts more; 0.7 by default). The meta-weights solve eq. 3,

    gamma(t) = argmin_{gamma >= 0} sum_{tau <= t} | x'(tau) - sum_i gamma_i b_i(tau) x_i(tau) |^2,

by non-negative least squares on running sums (``A = sum z z^T``, ``b = sum z x'`` over the vectors
``z_i(tau) = b_i(tau) x_i(tau)``, so nothing of the history is stored), and eq. 4 normalises,
``w_i(t) = gamma_i beta_i(t) / sum_j gamma_j beta_j(t)``: weights in [0, 1] that sum to 1. The
paper does not say that gamma is non-negative; without it eq. 4 can give negative weights or a zero
denominator, which its statement ``w_h in [0, 1]`` excludes. Before the first update, and whenever
every ``gamma_i beta_i`` is zero, the weights are ``beta`` normalised (uniform at the start).

Which ``b`` enters eq. 3: the paper's text calls it "the ensemble of base models weighted with weights
beta_cs,i", and an ensemble's weights sum to 1 by its own definition (section 3.1), so by default
``b_i(tau) = beta_i(tau) / sum_j beta_j(tau)`` (``normalise_beta=True``). Eq. 3 as printed has the raw
``beta_i(tau)``; with it the fit sees each member's prediction multiplied by its own fluctuating
``1 / e_s`` (the current error varies by orders of magnitude from step to step), a fixed ``gamma``
cannot undo that, and a member ten times more accurate than the others ends with only about a third
to a half of the weight. ``normalise_beta=False`` gives that printed form. Eq. 4 is the same either way.

Errors are floored at ``ERROR_FLOOR`` (in squared output units) so that a member that was exactly
right once does not get an infinite score.

:class:`EnsembleWeights` works on the members' predictions only (a pool of models can feed several
combiners: the homogeneous ensembles and the heterogeneous one share the members);
:class:`Ensemble` is an ``OnlineRegressor`` that owns its members (a list, or a batched pool) and may
carry sub-ensembles over groups of them; the forward-model experiment and the imitator both use it.

>>> import numpy as np
>>> ens = EnsembleWeights(2)
>>> for t in range(20):
...     y = np.array([np.sin(t)])
...     preds = np.array([y + 0.01 * (-1) ** t, y + 0.5])
...     _ = ens.combine(preds)
...     ens.update(preds, y)
>>> bool(ens.weights[0] > 0.9)
True
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
import scipy.linalg

from .base import OnlineRegressor, check_array

__all__ = ["EnsembleWeights", "Ensemble", "MemberList", "nnls_gram", "check_alpha", "ERROR_FLOOR", "DEFAULT_ALPHA"]

#: the paper's choice of alpha is only "> 0.5"; 0.7 is the value used by the testbed
DEFAULT_ALPHA = 0.7
#: floor on the squared errors before they are inverted (squared output units)
ERROR_FLOOR = 1e-12


def check_alpha(alpha: Any, owner: str) -> float:
    """``alpha`` of eq. 3's score as a float in the open interval (0.5, 1); ValueError otherwise."""
    a = float(alpha)
    if not 0.5 < a < 1.0:
        raise ValueError(f"{owner}: alpha must be in (0.5, 1) (more weight on the cumulative error), got {alpha!r}")
    return a


def nnls_gram(A: np.ndarray, b: np.ndarray, tol: float | None = None, max_iter: int | None = None,
              guess: np.ndarray | None = None) -> np.ndarray:
    """``argmin_{g >= 0} g^T A g - 2 b^T g`` for a symmetric positive semi-definite ``A`` (Lawson-Hanson).

    The active-set method of Lawson and Hanson ("Solving least squares problems", 1974, ch. 23) run on
    the normal equations: with ``A = Z^T Z`` and ``b = Z^T y`` it is ``scipy.optimize.nnls(Z, y)``.
    ``tol`` defaults to ``1e-12`` times the largest ``|b_i|`` and diagonal of ``A``. ``guess``: a
    boolean mask of the variables expected to be positive (the last solution's); when the solution on
    that set satisfies the optimality conditions it is returned at once, otherwise the method starts
    from scratch, so the answer does not depend on the guess.
    """
    n = len(b)
    scale = max(float(np.max(np.abs(b), initial=0.0)), float(np.max(np.diag(A), initial=0.0)))
    if scale == 0.0:
        return np.zeros(n)
    tol = 1e-12 * scale if tol is None else float(tol)
    if guess is not None and guess.any():
        idx = np.flatnonzero(guess)
        sub = A[np.ix_(idx, idx)]
        z_p = None
        try:
            L = np.linalg.cholesky(sub)
        except np.linalg.LinAlgError:
            L = None
        # only a well-conditioned set has a unique solution; otherwise let the full method pick it
        if L is not None and np.min(np.diag(L)) ** 2 > 1e-10 * np.max(np.diag(sub)):
            z_p = scipy.linalg.cho_solve((L, True), b[idx])
        if z_p is not None and np.all(z_p > 0.0):
            z = np.zeros(n)
            z[idx] = z_p
            grad = b - A @ z
            if np.all(grad[~guess] <= tol):
                return z
    max_iter = 3 * n + 10 if max_iter is None else int(max_iter)
    g = np.zeros(n)
    passive = np.zeros(n, dtype=bool)
    grad = b.copy()
    for _ in range(max_iter):
        free = ~passive
        if not free.any() or np.max(np.where(free, grad, -np.inf)) <= tol:
            break
        passive[int(np.argmax(np.where(free, grad, -np.inf)))] = True
        while True:
            z = np.zeros(n)
            idx = np.flatnonzero(passive)
            sub = A[np.ix_(idx, idx)]
            try:
                z[idx] = np.linalg.solve(sub, b[idx])
            except np.linalg.LinAlgError:
                z[idx] = np.linalg.lstsq(sub, b[idx], rcond=None)[0]
            if np.all(z[idx] > 0.0):
                g = z
                break
            # step back to the boundary: the first passive variable to reach zero leaves the set
            neg = idx[z[idx] <= 0.0]
            gap = g[neg] - z[neg]  # >= 0 since g >= 0 >= z there; 0 only where both are 0
            ratios = np.divide(g[neg], gap, out=np.zeros_like(gap), where=gap > 0.0)
            g = g + float(np.min(ratios)) * (z - g)
            g[neg[int(np.argmin(ratios))]] = 0.0  # exactly on the boundary, whatever the round-off
            passive &= g > 0.0
            g[~passive] = 0.0
            if not passive.any():
                break
        grad = b - A @ g
    return g


class EnsembleWeights:
    """The weights of eqs 2-4 over ``n_members`` predictors (module docstring).

    ``combine(preds)`` (eq. 2, ``preds`` of shape (n_members, n_out)) uses the current weights;
    ``update(preds, y)`` scores the members on the observed ``y`` and computes the next weights
    (eqs 3-4). ``normalise_beta`` picks the form of eq. 3 (module docstring). Attributes: ``weights``,
    ``beta``, ``gamma``, ``e_c`` (running mean squared errors), ``e_s`` (last squared errors), ``n_seen``.
    """

    def __init__(self, n_members: int, alpha: float = DEFAULT_ALPHA, normalise_beta: bool = True):
        if int(n_members) < 1:
            raise ValueError(f"EnsembleWeights: n_members must be >= 1, got {n_members!r}")
        self.alpha = check_alpha(alpha, "EnsembleWeights")
        self.normalise_beta = bool(normalise_beta)
        n = int(n_members)
        self.n_members = n
        self.weights = np.full(n, 1.0 / n)
        self.beta = np.ones(n)
        self.gamma = np.ones(n)
        self.e_c = np.zeros(n)
        self.e_s = np.zeros(n)
        self.sq_error_sum = np.zeros(n)
        self.gram = np.zeros((n, n))  # sum over steps of z z^T, z_i = beta_i x_i (eq. 3's running sums)
        self.moment = np.zeros(n)  # sum over steps of z x'
        self.n_seen = 0

    def _check_preds(self, preds: Any, owner: str) -> np.ndarray:
        P = check_array(preds, "preds", ndim=2, owner=owner)
        if P.shape[0] != self.n_members:
            raise ValueError(f"{owner}: preds has {P.shape[0]} rows, expected one per member ({self.n_members})")
        return P

    def combine(self, preds: Any) -> np.ndarray:
        """Eq. 2: ``sum_i w_i x_i`` with the weights of the previous update."""
        return self.weights @ self._check_preds(preds, "EnsembleWeights.combine")

    def update(self, preds: Any, y: Any) -> None:
        """Score the members on the observed ``y`` and compute the next weights (eqs 3-4)."""
        P = self._check_preds(preds, "EnsembleWeights.update")
        y = check_array(y, "y", ndim=1, shape=(P.shape[1],), owner="EnsembleWeights.update")
        self._update_checked(P, y)

    def _update_checked(self, P: np.ndarray, y: np.ndarray) -> None:
        e_s = np.mean((P - y) ** 2, axis=1)
        self.n_seen += 1
        self.sq_error_sum += e_s
        self.e_s = e_s
        self.e_c = self.sq_error_sum / self.n_seen
        a = self.alpha
        beta = a / np.maximum(self.e_c, ERROR_FLOOR) + (1.0 - a) / np.maximum(e_s, ERROR_FLOOR)
        Z = ((beta / beta.sum()) if self.normalise_beta else beta)[:, None] * P
        self.gram += Z @ Z.T
        self.moment += Z @ y
        self.beta = beta
        self.gamma = nnls_gram(self.gram, self.moment, guess=self.gamma > 0.0)
        g = self.gamma * beta
        total = float(g.sum())
        self.weights = g / total if total > 0.0 else beta / beta.sum()


class MemberList:
    """A list of online regressors seen as a pool: ``predict(x)`` stacks their predictions (one row per
    member), ``learn``, ``advance`` and ``reset_state`` pass the calls on (the last two to stateful
    members only). :class:`learners.forward_pool.ForwardPool` has the same interface, batched."""

    def __init__(self, members: Sequence[OnlineRegressor]):
        if len(members) < 1:
            raise ValueError("Ensemble: needs at least one member")
        self.members = list(members)
        n_in = {getattr(m, "n_features", None) for m in self.members}
        n_out = {getattr(m, "n_outputs", None) for m in self.members}
        if len(n_in) != 1 or len(n_out) != 1 or None in n_in or None in n_out:
            raise ValueError(f"Ensemble: members must declare the same n_features and n_outputs, got {n_in} and "
                             f"{n_out}")
        self.n_features = n_in.pop()
        self.n_outputs = n_out.pop()

    def __len__(self) -> int:
        return len(self.members)

    def predict(self, x: np.ndarray) -> np.ndarray:
        return np.stack([np.asarray(m.predict_one(x), dtype=float) for m in self.members])

    def learn(self, x: np.ndarray, y: np.ndarray) -> None:
        for m in self.members:
            m.learn_one(x, y)

    def advance(self, x: np.ndarray) -> None:
        for m in self.members:
            if hasattr(m, "advance_one"):
                m.advance_one(x)

    def reset_state(self) -> None:
        for m in self.members:
            if hasattr(m, "reset_state"):
                m.reset_state()


class Ensemble(OnlineRegressor):
    """An online regressor that owns its members and weights them by :class:`EnsembleWeights` (eqs 2-4).

    ``members``: online regressors with the same input and output sizes, or a pool that predicts them
    all in one call (:class:`learners.forward_pool.ForwardPool`; a list is wrapped in
    :class:`MemberList`). Each step the members predict once (``member_predictions``, kept until the
    step is learned or advanced, so stateful members are stepped once), ``predict_one`` combines them
    with the current weights (eq. 2), and ``learn_one`` scores the members on the observed ``y``,
    computes the next weights (eqs 3-4) and then lets the members learn the sample.

    ``groups`` (name -> member indices) adds sub-ensembles over subsets of the same members, each
    weighted by its own :class:`EnsembleWeights` on the same predictions (paper 002's homogeneous
    ensembles beside the heterogeneous one, Fig. 9); ``group_predictions`` combines them. Stateful
    members (``advance_one``, ``reset_state``) are passed those calls.
    """

    def __init__(self, members: Any, alpha: float = DEFAULT_ALPHA, normalise_beta: bool = True,
                 groups: dict[str, Sequence[int]] | None = None):
        pool = members if hasattr(members, "predict") and hasattr(members, "learn") else MemberList(members)
        self.pool = pool
        self.combiner = EnsembleWeights(len(pool), alpha=alpha, normalise_beta=normalise_beta)
        self.groups = {str(g): np.asarray(idx, dtype=np.int64) for g, idx in (groups or {}).items()}
        for g, idx in self.groups.items():
            if idx.ndim != 1 or not len(idx) or idx.min() < 0 or idx.max() >= len(pool):
                raise ValueError(f"Ensemble: group {g!r} must list member indices in [0, {len(pool)})")
        self.group_combiners = {g: EnsembleWeights(len(idx), alpha=alpha, normalise_beta=normalise_beta)
                                for g, idx in self.groups.items()}
        self.n_features = int(pool.n_features)
        self.n_outputs = int(pool.n_outputs)
        self.n_learned = 0
        self._pending_x: np.ndarray | None = None
        self._pending_preds: np.ndarray | None = None

    @classmethod
    def from_factories(cls, factory: Callable[[int], OnlineRegressor], seeds: Sequence[int],
                       alpha: float = DEFAULT_ALPHA) -> "Ensemble":
        return cls([factory(int(s)) for s in seeds], alpha=alpha)

    @property
    def members(self) -> list:
        return self.pool.members

    @property
    def weights(self) -> np.ndarray:
        return self.combiner.weights

    def __len__(self) -> int:
        return len(self.pool)

    def _check_in(self, x: Any) -> np.ndarray:
        return check_array(x, "x", ndim=1, shape=(self.n_features,), owner="Ensemble")

    def _member_preds(self, x: np.ndarray) -> np.ndarray:
        if self._pending_x is not None and np.array_equal(self._pending_x, x):
            return self._pending_preds
        preds = self.pool.predict(x)
        self._pending_x, self._pending_preds = x, preds
        return preds

    def member_predictions(self, x: Any) -> np.ndarray:
        """Every member's prediction of this step, (n_members, n_outputs); the same array until the step
        is learned or advanced."""
        return self._member_preds(self._check_in(x))

    def predict_one(self, x: Any) -> np.ndarray:
        return self.combiner.weights @ self._member_preds(self._check_in(x))

    def group_predictions(self, x: Any) -> np.ndarray:
        """Each group's combined prediction of this step, (n_groups, n_outputs) in ``groups`` order."""
        preds = self._member_preds(self._check_in(x))
        out = np.empty((len(self.groups), self.n_outputs))
        for r, (g, idx) in enumerate(self.groups.items()):
            out[r] = self.group_combiners[g].weights @ preds[idx]
        return out

    def learn_one(self, x: Any, y: Any) -> None:
        x, y = self._check_xy(self._check_in(x), y)
        preds = self._member_preds(x)
        self.combiner._update_checked(preds, y)
        for g, idx in self.groups.items():
            self.group_combiners[g]._update_checked(preds[idx], y)
        self.pool.learn(x, y)
        self.n_learned += 1
        self._pending_x = self._pending_preds = None

    def advance_one(self, x: Any) -> None:
        self.pool.advance(self._check_in(x))
        self._pending_x = self._pending_preds = None

    def reset_state(self) -> None:
        self.pool.reset_state()
        self._pending_x = self._pending_preds = None
