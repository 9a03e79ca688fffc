"""Identification of the linear-in-parameters wrench model ``x = D(q, qdot, qddot) phi`` (eqs 1.3-1.12).

Fumagalli et al., "Learning to exploit proximal force sensing", section 1.3.1: the wrench
``x_i = [f; tau]`` measured by the F/T sensor at sample ``i`` is ``D_i phi`` with ``D_i`` the (6 x P)
regressor of the links beyond the sensor and ``phi`` the base (identifiable) dynamic parameters.
``phi`` is estimated by weighted least squares (eqs 1.10-1.11) with the diagonal weight
``omega = diag(1 / sigma_a^2)`` over the six axes ``a`` (eq 1.9). The paper does not say where the
variances come from; here they are estimated from the data in the usual two-stage way:

1. ordinary least squares on the stacked regressor ``Delta`` and wrenches ``Y`` (eq 1.12);
2. ``sigma_a^2`` = residual variance of axis ``a`` of that fit;
3. weighted least squares with ``omega`` from step 2 (eq 1.11).

Forces (N) and torques (N m) have different units and noise levels, so the weighting is what makes the
six axes commensurable. Known sensor variances can be passed instead of estimating them.

:class:`RecursiveLeastSquares` is the online version: it follows the learner protocol with
``learn_one(x=D.ravel(), y=w)`` (the row-major flattened 6 x P regressor as the input vector, the
measured wrench as the target) and ``predict_one(x=D.ravel()) -> D phi``. With the same per-axis
weights, no forgetting and a large initial covariance it converges to the batch WLS estimate; the
exact relation is that it minimises the WLS cost plus ``|phi - phi0|^2 / initial_cov``.

Everything takes plain arrays: the regressor comes from the arm model (Pinocchio), never from here.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> D = rng.normal(size=(20, 6, 4)); phi = np.array([1.0, -2.0, 0.5, 3.0])
>>> fit = weighted_least_squares(D, D @ phi)
>>> bool(np.allclose(fit.params, phi))
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .base import OnlineRegressor, check_array

__all__ = ["LinearIdResult", "weighted_least_squares", "ordinary_least_squares", "residual_variance",
           "independent_columns", "RecursiveLeastSquares", "rls_update", "rls_block_update"]

#: relative floor on an estimated axis variance (fraction of the largest one): an axis that the
#: model fits exactly would otherwise get an infinite weight and swamp the others.
VARIANCE_FLOOR_REL = 1e-12


def _check_regressors(D: np.ndarray, w: np.ndarray | None, owner: str) -> tuple[np.ndarray, np.ndarray | None]:
    D = check_array(D, "D", ndim=3, owner=owner)
    if w is not None:
        w = check_array(w, "w", ndim=2, shape=(D.shape[0], D.shape[1]), owner=owner)
    if D.shape[0] == 0:
        raise ValueError(f"{owner}: no samples")
    return D, w


def _select(D: np.ndarray, columns: np.ndarray | None, owner: str) -> np.ndarray:
    if columns is None:
        return D
    cols = np.asarray(columns, dtype=np.intp)
    if cols.ndim != 1 or cols.size == 0 or cols.min() < 0 or cols.max() >= D.shape[-1]:
        raise ValueError(f"{owner}: columns must be a non-empty list of indices into the {D.shape[-1]} "
                         f"regressor columns, got {np.asarray(columns).tolist()}")
    return D[..., cols]


@dataclass(frozen=True)
class LinearIdResult:
    """A fitted linear wrench model.

    ``params`` are the estimated base parameters (one per selected column), ``columns`` the indices of
    those columns in the full regressor (None: all), ``noise_var`` the per-axis noise variances used for
    the weights (squared units of each axis: N^2 for forces, (N m)^2 for torques), ``weights`` their
    inverses (eq 1.9), ``n_samples`` the number of time samples it was fitted on.
    """

    params: np.ndarray
    columns: np.ndarray | None
    noise_var: np.ndarray
    weights: np.ndarray
    n_samples: int

    def predict(self, D: np.ndarray) -> np.ndarray:
        """Wrenches ``D_i phi`` for a stack of full regressors ``D`` of shape (l, 6, P_full) or (6, P_full)."""
        arr = np.asarray(D, dtype=np.float64)
        single = arr.ndim == 2
        arr = check_array(arr[None] if single else arr, "D", ndim=3, owner="LinearIdResult.predict")
        out = _select(arr, self.columns, "LinearIdResult.predict") @ self.params
        return out[0] if single else out


def independent_columns(D: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """Indices of a maximal set of linearly independent columns of the stacked regressor.

    QR with column pivoting of ``Delta`` (eq 1.12); a column is kept when its pivot is above ``rtol``
    times the largest. Use it on an exciting data set to pick the base-parameter columns when the
    arm model does not provide them. Returned sorted ascending.
    """
    D = check_array(D, "D", owner="independent_columns")
    delta = D.reshape(-1, D.shape[-1])
    _, r, piv = scipy.linalg.qr(delta, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    if diag.size == 0 or diag[0] == 0.0:
        return np.zeros(0, dtype=np.intp)
    rank = int(np.count_nonzero(diag > rtol * diag[0]))
    return np.sort(piv[:rank]).astype(np.intp)


def ordinary_least_squares(D: np.ndarray, w: np.ndarray, columns: np.ndarray | None = None) -> np.ndarray:
    """Unweighted least squares ``argmin sum_i |w_i - D_i phi|^2`` (eq 1.10 with ``omega = I``)."""
    D, w = _check_regressors(D, w, "ordinary_least_squares")
    Ds = _select(D, columns, "ordinary_least_squares")
    params, *_ = np.linalg.lstsq(Ds.reshape(-1, Ds.shape[-1]), w.reshape(-1), rcond=None)
    return params


def residual_variance(D: np.ndarray, w: np.ndarray, params: np.ndarray,
                      columns: np.ndarray | None = None) -> np.ndarray:
    """Per-axis residual variance of a fit (step 2 above), in squared units of each axis.

    ``sum_i r_ia^2 / (l - P/m)`` for ``m`` axes and ``P`` parameters: the ``P`` degrees of freedom used by
    the fit are spread evenly over the axes. The correction is common to all axes, so it changes the
    reported variances but not the WLS estimate (which is invariant to a common scale of ``omega``).
    """
    D, w = _check_regressors(D, w, "residual_variance")
    Ds = _select(D, columns, "residual_variance")
    res = w - Ds @ np.asarray(params, dtype=np.float64)
    n, m, p = Ds.shape
    dof = n - p / m
    return np.sum(res**2, axis=0) / (dof if dof > 0 else n)


def weighted_least_squares(D: np.ndarray, w: np.ndarray, columns: np.ndarray | None = None,
                           noise_var: np.ndarray | None = None) -> LinearIdResult:
    """Weighted least squares estimate of the base parameters (eqs 1.9-1.11).

    ``D``: (l, 6, P) regressors (any number of axes m works), ``w``: (l, 6) measured wrenches,
    ``columns``: indices of the base-parameter columns of ``D`` (None: all; see
    :func:`independent_columns`), ``noise_var``: per-axis noise variances; when None they are estimated
    from an ordinary least-squares fit first (two-stage procedure in the module docstring).

    The solution ``phi = (Delta^T Omega Delta)^-1 Delta^T Omega Y`` (eq 1.11) is computed as the least
    squares solution of ``Omega^1/2 Delta phi = Omega^1/2 Y`` (same minimiser, better conditioned than
    forming the normal equations). A rank-deficient ``Delta`` gives the minimum-norm solution.
    """
    D, w = _check_regressors(D, w, "weighted_least_squares")
    n, m, _ = D.shape
    Ds = _select(D, columns, "weighted_least_squares")
    if noise_var is None:
        ols = ordinary_least_squares(D, w, columns)
        var = residual_variance(D, w, ols, columns)
        floor = VARIANCE_FLOOR_REL * max(float(var.max()), np.finfo(float).tiny)
        var = np.maximum(var, floor)
    else:
        var = check_array(np.broadcast_to(np.asarray(noise_var, dtype=np.float64), (m,)), "noise_var",
                          owner="weighted_least_squares")
        if np.any(var <= 0.0):
            raise ValueError("weighted_least_squares: noise_var must be > 0 on every axis")
    weights = 1.0 / var
    sqrt_w = np.sqrt(weights)
    a = (Ds * sqrt_w[None, :, None]).reshape(-1, Ds.shape[-1])
    b = (w * sqrt_w[None, :]).reshape(-1)
    params, *_ = np.linalg.lstsq(a, b, rcond=None)
    cols = None if columns is None else np.asarray(columns, dtype=np.intp).copy()
    return LinearIdResult(params=params, columns=cols, noise_var=var, weights=weights, n_samples=n)


def rls_update(params: np.ndarray, cov: np.ndarray, D: np.ndarray, y: np.ndarray, forgetting: float = 1.0,
               noise_var: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One recursive least-squares step with forgetting; returns the new ``(params, cov)``.

    ``D`` is the (r x p) regressor of the sample, ``y`` its r measurements, ``noise_var`` the r per-row
    variances ``omega^-1`` (None: ones) and ``forgetting`` the factor ``lam`` in (0, 1]:

        K = P D^T (lam omega^-1 + D P D^T)^-1
        params <- params + K (y - D params)
        P <- (P - K D P) / lam

    ``params`` may also be a (p x k) matrix with ``y`` of shape (r, k): k outputs that share the regressor
    and the covariance (each column is then its own least-squares problem with the same ``P``), which is
    how an ARX model with several outputs is fitted. A single row (r = 1) is solved by a division. Inputs
    are not validated here; the callers do that once.
    """
    lam = float(forgetting)
    PDt = cov @ D.T
    if D.shape[0] == 1:
        gain = PDt / (lam * (1.0 if noise_var is None else float(noise_var[0])) + float(D[0] @ PDt[:, 0]))
    else:
        S = D @ PDt
        S[np.diag_indices_from(S)] += lam * (np.ones(D.shape[0]) if noise_var is None else noise_var)
        # S is symmetric positive definite (omega^-1 > 0, P >= 0): a Cholesky solve is cheapest and stable
        gain = scipy.linalg.cho_solve(scipy.linalg.cho_factor(S), PDt.T).T
    params = params + gain @ (y - D @ params)
    new_cov = (cov - gain @ PDt.T) / lam
    return params, 0.5 * (new_cov + new_cov.T)  # keep P symmetric against round-off drift


def rls_block_update(params: np.ndarray, cov: np.ndarray, D: np.ndarray, y: np.ndarray, forgetting: float = 1.0,
                     noise_var: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``B`` steps of :func:`rls_update` at once (samples ``D[0]``, ..., ``D[B-1]`` in that order).

    ``D`` is (B, r, p), ``y`` (B, r), ``noise_var`` the r per-row variances (None: ones). After the B
    steps the information matrix is ``lam^B (P^-1 + sum_i lam^-(i+1) D_i^T omega D_i)``: sample i of
    the block counts as one with noise covariance ``R_i = lam^(i+1) omega^-1`` added to the prior
    ``P``. The Woodbury identity gives that as one update with the stacked (B r x p) regressor ``D``
    and ``R = diag(R_0, ..., R_(B-1))``:

        K = P D^T (R + D P D^T)^-1
        params <- params + K (y - D params)
        P <- (P - K D P) / lam^B

    (B = 1 is :func:`rls_update`). The same estimate as the B single steps in exact arithmetic, with
    one (B r x B r) Cholesky factorisation instead of B small ones.
    """
    lam = float(forgetting)
    B, r, _ = D.shape
    rows = D.reshape(B * r, -1)
    var = np.ones(r) if noise_var is None else np.asarray(noise_var, dtype=np.float64)
    PDt = cov @ rows.T
    S = rows @ PDt
    # R_i = lam^(i+1) omega^-1 on the diagonal, sample by sample
    S[np.diag_indices_from(S)] += ((lam ** np.arange(1, B + 1))[:, None] * var[None, :]).ravel()
    gain = scipy.linalg.cho_solve(scipy.linalg.cho_factor(S), PDt.T).T
    params = params + gain @ (y.reshape(B * r) - rows @ params)
    new_cov = cov - gain @ PDt.T
    if lam != 1.0:
        new_cov /= lam ** B
    return params, 0.5 * (new_cov + new_cov.T)


class RecursiveLeastSquares(OnlineRegressor):
    """Recursive weighted least squares on the linear wrench model, one sample (6 rows) at a time.

    Input ``x`` is ``D.ravel()`` of the full (n_outputs x n_regressors) regressor (row-major), target
    ``y`` the measured wrench. With ``omega = diag(weights)`` (eq 1.9), forgetting factor
    ``lam`` in (0, 1], covariance ``P`` and estimate ``phi``, each sample does

        K = P D^T (lam omega^-1 + D P D^T)^-1
        phi <- phi + K (y - D phi)
        P <- (P - K D P) / lam

    which minimises ``sum_i lam^(l-i) (y_i - D_i phi)^T omega (y_i - D_i phi) + lam^l |phi - phi0|^2 /
    initial_cov`` exactly after ``l`` samples (a recursive form of eq 1.11). With ``lam = 1`` and a
    large ``initial_cov`` it converges to :func:`weighted_least_squares` with the same weights; pass
    ``weights=fit.weights`` from a batch fit to use its per-axis noise estimates. ``lam < 1`` tracks
    slowly changing parameters (payload, sensor drift) with a memory of about ``1/(1-lam)`` samples.

    ``columns`` selects the base-parameter columns; ``seed`` is accepted for the common learner
    signature and unused (the learner is deterministic).
    """

    def __init__(self, n_regressors: int, n_outputs: int = 6, weights: np.ndarray | None = None,
                 forgetting: float = 1.0, initial_cov: float = 1e8, columns: np.ndarray | None = None,
                 initial_params: np.ndarray | None = None, seed: int | None = None):
        if int(n_regressors) < 1 or int(n_outputs) < 1:
            raise ValueError("RecursiveLeastSquares: n_regressors and n_outputs must be >= 1")
        if not 0.0 < float(forgetting) <= 1.0:
            raise ValueError(f"RecursiveLeastSquares: forgetting must be in (0, 1], got {forgetting!r}")
        if not float(initial_cov) > 0.0:
            raise ValueError(f"RecursiveLeastSquares: initial_cov must be > 0, got {initial_cov!r}")
        self.n_regressors = int(n_regressors)
        self.n_outputs = int(n_outputs)
        self.n_features = self.n_regressors * self.n_outputs
        if columns is None:
            self.columns = np.arange(self.n_regressors, dtype=np.intp)
        else:
            probe = np.zeros((1, 1, self.n_regressors))
            _select(probe, columns, "RecursiveLeastSquares")
            self.columns = np.asarray(columns, dtype=np.intp).copy()
        n_params = len(self.columns)
        if weights is None:
            self.weights = np.ones(self.n_outputs)
        else:
            self.weights = check_array(np.broadcast_to(np.asarray(weights, dtype=np.float64), (self.n_outputs,)),
                                       "weights", owner="RecursiveLeastSquares")
            if np.any(self.weights <= 0.0):
                raise ValueError("RecursiveLeastSquares: weights must be > 0 on every axis")
        self.forgetting = float(forgetting)
        self.params = (np.zeros(n_params) if initial_params is None else
                       check_array(initial_params, "initial_params", shape=(n_params,), owner="RecursiveLeastSquares"))
        self.cov = np.eye(n_params) * float(initial_cov)
        self.n_seen = 0

    def _regressor(self, x: np.ndarray) -> np.ndarray:
        return x.reshape(self.n_outputs, self.n_regressors)[:, self.columns]

    def learn_one(self, x: np.ndarray, y: np.ndarray) -> None:
        x, y = self._check_xy(x, y)
        self.params, self.cov = rls_update(self.params, self.cov, self._regressor(x), y, self.forgetting,
                                           1.0 / self.weights)
        self.n_seen += 1

    def learn_block(self, D: np.ndarray, y: np.ndarray, block: int = 16, single_first: int = 0) -> None:
        """``learn_one`` on every sample of ``D`` (l, n_outputs, n_regressors), ``y`` (l, n_outputs), in order.

        The samples are taken ``block`` at a time by :func:`rls_block_update` (the same estimate and
        covariance as the per-sample updates in exact arithmetic, with one factorisation per block);
        use it where only the state after the last sample is wanted. The first ``single_first`` samples
        seen are taken one at a time: while the prior covariance dominates, ``R + D P D^T`` is badly
        conditioned and a block's rounding differs from that of the single steps by more (about 1e-10
        relative in the estimate after 10 samples, against 1e-12 after 20 000).
        """
        D = check_array(D, "D", ndim=3, shape=(None, self.n_outputs, self.n_regressors),
                        owner="RecursiveLeastSquares.learn_block")
        y = check_array(y, "y", ndim=2, shape=(len(D), self.n_outputs), owner="RecursiveLeastSquares.learn_block")
        if int(block) < 1:
            raise ValueError(f"RecursiveLeastSquares.learn_block: block must be >= 1, got {block!r}")
        Ds = D[..., self.columns]
        noise_var = 1.0 / self.weights
        first = min(max(int(single_first) - self.n_seen, 0), len(Ds))
        for i in range(first):
            self.params, self.cov = rls_update(self.params, self.cov, Ds[i], y[i], self.forgetting, noise_var)
        for start in range(first, len(Ds), int(block)):
            stop = start + int(block)
            self.params, self.cov = rls_block_update(self.params, self.cov, Ds[start:stop], y[start:stop],
                                                     self.forgetting, noise_var)
        self.n_seen += len(Ds)

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        x = self._check_x(x)
        return self._regressor(x) @ self.params

    def predict(self, D: np.ndarray) -> np.ndarray:
        """Wrenches for a stack of full regressors ``D`` of shape (l, n_outputs, n_regressors)."""
        D = check_array(D, "D", ndim=3, shape=(None, self.n_outputs, self.n_regressors),
                        owner="RecursiveLeastSquares.predict")
        return D[..., self.columns] @ self.params
