"""Locally weighted projection regression (LWPR), after Vijayakumar, D'Souza and Schaal (2005).

S. Vijayakumar, A. D'Souza and S. Schaal, "Incremental online learning in high dimensions", Neural
Computation 17(12), 2602-2634 (2005), section 3: each output dimension is a normalised weighted mean of
local linear models,

    y_hat = sum_k w_k y_hat_k / sum_k w_k,      w_k = exp(-1/2 (x - c_k)^T D_k (x - c_k)),

where every receptive field k has a fixed centre ``c_k`` (placed on the sample that created it), a
distance metric ``D_k = M_k^T M_k`` and a local model fitted by incremental locally weighted partial
least squares (the paper's Table 3: projections ``u_r``, loadings ``p_r``, coefficients ``beta_r``,
forgetting factor ``lambda``). ``M_k`` follows the stochastic gradient of the penalised leave-one-out
cross-validation cost

    J = 1/W sum_i w_i ||y_i - y_hat_{i,-i}||^2 + penalty / N sum_ij D_ij^2,   M <- M - alpha dJ/dM,

computed incrementally from the sufficient statistics ``W, E, H, r`` of the paper's Table 4. A new field
is made where no field is activated above ``w_gen``; when two fields of one output respond above
``w_prune`` the narrower one (the larger trace of D) is removed; the complete procedure is the paper's
Table 5. The rules are cited by the paper's section and tables (its pseudocode), not by equation
number; the constants and the numerical safeguards the paper leaves out are those of the authors' library (Klanke,
Vijayakumar and Schaal, LWPR library 1.2.6, MATLAB and C versions, LGPL), re-derived here in numpy:

- defaults: ``init_D = 25 I``, ``init_alpha = 50``, ``w_gen = 0.1``, ``penalty = 1e-6``,
  ``lambda`` annealed ``lambda <- tau lambda + (1 - tau) final`` from 0.999 towards 0.99999 with tau
  0.9999, ``init_S2 = 1e-10``, ``add_threshold = 0.5``, a diagonal metric, the Gaussian kernel, and
  meta-learning off (``meta=False``, ``meta_rate = 250``);
- ``meta=True``: the library's second-order adaptation of the metric's learning rates by Sutton's
  (1992) Incremental Delta-Bar-Delta (Vijayakumar et al. 2005, section 3.3 and appendix; the library's
  ``lwpr_aux_update_distance_metric``, diagonal case): per metric element, with ``dJ/dM`` and the
  second derivative ``d2J/dM2`` of the same cost,
  ``b <- clip(b - clip(meta_rate trans dJ/dM h, +-0.1), +-10)``, ``alpha = exp(b)``,
  ``h <- h max(0, 1 - alpha d2J/dM2 trans) - alpha trans dJ/dM``, before the step on ``M``; a new
  field starts with ``b = log(alpha + 1e-10)`` and ``h = 0``;
- not ported from the library: full (non-diagonal) distance matrices (``diag_only = 0``), a fixed
  metric (``update_D = 0``; an ``init_alpha`` near 0 comes close), the bisquare kernel, and the
  confidence bounds (below);
- ``w_prune = 1.0``, the value the library's code sets (``lwpr_init``), which in effect disables
  pruning for the Gaussian kernel (w < 1 except at the centre). The library's supplementary
  documentation lists 0.9 as the default in one place; pass ``w_prune=0.9`` for that behaviour;
- only fields with ``w > 0.001`` are updated; a field predicts once it has seen more than ``2 N`` samples
  (``trustworthy``); the newest PLS direction is left out of predictions until it has seen ``2 N``;
  errors are accumulated, and the metric adapted, only once ``n_data (1 - lambda) > 0.1``; the step on
  ``M`` is scaled by the transient multiplier ``min(1, (sum_e2 / E)^4)`` and an element whose step would
  exceed 0.1 max|M| is not moved but has its learning rate halved; the projection statistics
  ``SXresYres`` forget with ``0.9 + 0.1 lambda``; a new PLS direction is added when its cross-validated
  error falls below ``add_threshold`` times the previous one's;
- a new field copies ``D``, ``alpha``, ``beta0`` and the PLS size of the most active field when that one
  is trustworthy and activated above ``0.1 w_gen``, else starts from ``init_D`` with ``beta0 = y``;
- the library's confidence bounds (and the statistics ``SSp``, per-field ``var_x`` kept only for them)
  are not implemented: the forward-model ensemble uses point predictions;
- inputs are divided by ``norm_in`` and outputs by ``norm_out`` before learning, and predictions
  multiplied back, as the library does; both default to 1 (the library's defaults) and are set with
  :meth:`LWPR.set_normalization` to the expected scale of each input and output.

Where the library's MATLAB and C versions differ in a detail, this follows the C version (the one its
Python module wraps): ``sum_w`` is updated before the cross-validation terms, ``W = sum_w[0]``, and the
cross-validated error ``E`` is that of the newest trusted PLS direction. Pruning follows the MATLAB
version and the documentation (remove the field with the larger trace of D); the C version compares
the other way round under a "CHECK" remark.

Prediction is vectorised over receptive fields and over output dimensions (all fields of all outputs
sit in one set of arrays with an output index); the update is vectorised over the fields a sample
activates. LWPR has no randomness: ``seed`` is accepted so a pool of learners is built uniformly.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> model = LWPR(1, 1)
>>> X = rng.uniform(-1, 1, (2000, 1))
>>> for x in X:
...     model.learn_one(x, np.sin(3 * x))
>>> grid = np.linspace(-0.9, 0.9, 19)[:, None]
>>> err = model.predict_batch(grid)[:, 0] - np.sin(3 * grid[:, 0])
>>> bool(np.abs(err).max() < 0.1), model.n_fields.tolist()
(True, [5])
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from common.errors import ConfigError

from .base import OnlineRegressor, as_generator, check_array

__all__ = ["LWPR", "bench_lwpr", "UPDATE_MIN_ACTIVATION", "INIT_S2", "ADD_THRESHOLD"]

#: fields activated at or below this weight are not updated by a sample (library: ``w > 0.001``)
UPDATE_MIN_ACTIVATION = 0.001
#: initial value of the PLS variance statistics ``SSs2`` (library ``init_S2``)
INIT_S2 = 1e-10
#: a new PLS direction is added when its CV error is below this fraction of the previous one's
ADD_THRESHOLD = 0.5
#: initial accumulated weight and data count of a field (library: 1e-10, avoids 0/0)
_TINY_COUNT = 1e-10

_FIELD_KEYS = ("out", "c", "M", "D", "alpha", "b", "hm", "mean_x", "beta0", "sum_e2", "nreg", "trust",
               "U", "P", "SXresYres", "SSXres", "beta", "SSs2", "SSYres", "H", "r", "sum_w", "sum_e_cv2",
               "n_data", "lam", "s", "slope", "icpt", "Dc", "cDc")


#: what an update reads (the rest it writes afresh) and what it writes (centre and output stay)
_GATHERED = tuple(k for k in _FIELD_KEYS if k not in ("s", "slope", "icpt", "Dc", "cDc"))
_UPDATED = tuple(k for k in _FIELD_KEYS if k not in ("out", "c"))


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"LWPR: {name} must be a number, got {value!r}") from exc
    if not np.isfinite(v) or v <= 0:
        raise ConfigError(f"LWPR: {name} must be a positive finite number, got {value!r}")
    return v


def _diag_param(name: str, value: Any, n_in: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"LWPR: {name} must be a number or a vector of numbers, got {value!r}") from exc
    if arr.ndim == 0:
        arr = np.full(n_in, float(arr))
    if arr.shape != (n_in,):
        raise ConfigError(f"LWPR: {name} must be a scalar or a vector of {n_in} diagonal entries, "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ConfigError(f"LWPR: {name} must be positive and finite, got {arr.tolist()}")
    return arr.copy()


class LWPR(OnlineRegressor):
    """LWPR with a diagonal distance metric, one set of receptive fields per output dimension.

    Parameters
    ----------
    n_in, n_out: input and output dimensions.
    init_D: initial diagonal distance metric of a new field (scalar or ``n_in`` values; 25 I in the library).
    init_alpha: learning rate of the metric's gradient step (scalar or ``n_in`` values).
    w_gen: a sample that activates no field of an output above this weight creates one there, in (0, 1).
    w_prune: when the second most active field of an output responds above this, the narrower of the
        two most active is removed; ``>= 1`` disables pruning (the library's code default, 1.0; its
        documentation gives 0.9 in one place).
    penalty: gamma of the cost's smoothness penalty ``gamma / N sum D_ij^2`` (>= 0).
    init_lambda, final_lambda, tau_lambda: forgetting factor schedule
        ``lambda <- tau lambda + (1 - tau) final`` starting at ``init_lambda`` (per field and direction).
    meta, meta_rate: the library's IDBD adaptation of the metric's learning rates (module docstring),
        off and 250 by default (the library's defaults).
    seed: accepted for a uniform learner protocol; LWPR draws no random numbers.
    """

    #: receptive fields below this activation do not contribute to a prediction (library: argument, 0 in
    #: its Python module)
    cutoff: float = 0.0

    def __init__(self, n_in: int, n_out: int, *, init_D: Any = 25.0, init_alpha: Any = 50.0, w_gen: float = 0.1,
                 w_prune: float = 1.0, penalty: float = 1e-6, init_lambda: float = 0.999,
                 final_lambda: float = 0.99999, tau_lambda: float = 0.9999, meta: bool = False,
                 meta_rate: float = 250.0, seed: Any = 0):
        for name, value in (("n_in", n_in), ("n_out", n_out)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ConfigError(f"LWPR: {name} must be a positive integer, got {value!r}")
        n_in, n_out = int(n_in), int(n_out)
        init_D = _diag_param("init_D", init_D, n_in)
        init_alpha = _diag_param("init_alpha", init_alpha, n_in)
        w_gen = _positive("w_gen", w_gen)
        if w_gen >= 1.0:
            raise ConfigError(f"LWPR: w_gen must lie in (0, 1) (a Gaussian activation never exceeds 1), got {w_gen!r}")
        w_prune = _positive("w_prune", w_prune)
        if w_prune <= w_gen:
            raise ConfigError(f"LWPR: w_prune ({w_prune}) must exceed w_gen ({w_gen}), or new fields would be "
                             f"pruned as soon as they are made")
        try:
            penalty = float(penalty)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"LWPR: penalty must be a number, got {penalty!r}") from exc
        if not np.isfinite(penalty) or penalty < 0:
            raise ConfigError(f"LWPR: penalty must be a non-negative finite number, got {penalty!r}")
        for name, value in (("init_lambda", init_lambda), ("final_lambda", final_lambda)):
            v = _positive(name, value)
            if v > 1.0:
                raise ConfigError(f"LWPR: {name} must lie in (0, 1], got {value!r}")
        try:
            tau = float(tau_lambda)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"LWPR: tau_lambda must be a number, got {tau_lambda!r}") from exc
        if not np.isfinite(tau) or not 0.0 <= tau < 1.0:
            raise ConfigError(f"LWPR: tau_lambda must lie in [0, 1), got {tau_lambda!r}")
        self.n_in = n_in
        self.n_out = n_out
        self.n_features = n_in
        self.n_outputs = n_out
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.penalty = penalty
        self.init_lambda = float(init_lambda)
        self.final_lambda = float(final_lambda)
        self.tau_lambda = tau
        if not isinstance(meta, (bool, np.bool_)):
            raise ConfigError(f"LWPR: meta must be True or False, got {meta!r}")
        self.meta = bool(meta)
        self.meta_rate = _positive("meta_rate", meta_rate)
        self.rng = as_generator(seed)
        self.norm_in = np.ones(n_in)
        self.norm_out = np.ones(n_out)
        # model-level statistics of the raw inputs, for information (as the library keeps them)
        self.n_data = 0
        self.mean_x = np.zeros(n_in)
        self.var_x = np.zeros(n_in)
        self.n_pruned = np.zeros(n_out, dtype=np.int64)
        self._R = n_in  # at most one PLS direction per input dimension
        # receptive fields of all outputs in preallocated rows (grown by doubling), the first _n_rf in use
        self._store = self._empty_fields(16)
        self._n_rf = 0

    # -- configuration ----------------------------------------------------------------------------
    def set_normalization(self, norm_in: Any = None, norm_out: Any = None) -> None:
        """Set the input and output scales (the expected standard deviation of each); before learning only."""
        if self.n_data:
            raise ConfigError("LWPR: set_normalization must be called before the first learn_one")
        if norm_in is not None:
            self.norm_in = _diag_param("norm_in", norm_in, self.n_in)
        if norm_out is not None:
            self.norm_out = _diag_param("norm_out", norm_out, self.n_out)

    # -- receptive field storage ------------------------------------------------------------------
    def _empty_fields(self, k: int) -> dict:
        N, R = self.n_in, self._R
        return {"out": np.zeros(k, np.int64), "c": np.zeros((k, N)), "M": np.zeros((k, N)), "D": np.zeros((k, N)),
                "alpha": np.zeros((k, N)), "b": np.zeros((k, N)), "hm": np.zeros((k, N)), "mean_x": np.zeros((k, N)),
                "beta0": np.zeros(k), "sum_e2": np.zeros(k), "nreg": np.zeros(k, np.int64),
                "trust": np.zeros(k, bool), "U": np.zeros((k, N, R)), "P": np.zeros((k, N, R)),
                "SXresYres": np.zeros((k, N, R)), "SSXres": np.zeros((k, N, R)), "beta": np.zeros((k, R)),
                "SSs2": np.zeros((k, R)), "SSYres": np.zeros((k, R)), "H": np.zeros((k, R)), "r": np.zeros((k, R)),
                "sum_w": np.zeros((k, R)), "sum_e_cv2": np.zeros((k, R)), "n_data": np.zeros((k, R)),
                "lam": np.zeros((k, R)), "s": np.zeros((k, R)), "slope": np.zeros((k, N)), "icpt": np.zeros(k),
                "Dc": np.zeros((k, N)), "cDc": np.zeros(k)}

    def _new_field(self, o: int, xn: np.ndarray, yn: float, template: int | None) -> dict:
        """One fresh field for output ``o`` centred on ``xn`` (paper Table 5: 'create a new RF at c = x')."""
        f = self._empty_fields(1)
        rf = self._store  # the template is a row in use
        if template is None:
            f["D"][0] = self.init_D
            f["M"][0] = np.sqrt(self.init_D)
            f["alpha"][0] = self.init_alpha
            f["beta0"][0] = yn
            nreg = min(2, self.n_in)  # two directions to compare when there is more than one input
        else:
            for key in ("D", "M", "alpha", "beta0"):
                f[key][0] = rf[key][template]
            nreg = int(rf["nreg"][template])
        f["b"][0] = np.log(f["alpha"][0] + 1e-10)  # the library's lwpr_aux_init_rf; h starts at 0
        f["out"][0] = o
        f["c"][0] = xn
        f["Dc"][0] = f["D"][0] * xn
        f["cDc"][0] = np.dot(f["Dc"][0], xn)
        f["nreg"][0] = nreg
        j = np.arange(nreg)
        f["U"][0, j, j] = 1.0
        f["P"][0, j, j] = 1.0
        f["SSs2"][0] = INIT_S2
        f["sum_w"][0, :nreg] = _TINY_COUNT
        f["n_data"][0, :nreg] = _TINY_COUNT
        f["lam"][0] = self.init_lambda
        return f

    @property
    def _rf(self) -> dict:
        """Views of the rows in use of every receptive-field array (writes go to the storage)."""
        n = self._n_rf
        return {key: value[:n] for key, value in self._store.items()}

    @property
    def n_fields(self) -> np.ndarray:
        """Number of receptive fields per output dimension."""
        return np.bincount(self._rf["out"], minlength=self.n_out)

    def centres(self, output: int = 0) -> np.ndarray:
        """Centres of the receptive fields of one output, in the caller's (unnormalised) input units."""
        sel = self._rf["out"] == output
        return self._rf["c"][sel] * self.norm_in

    def activations(self, x: Any) -> np.ndarray:
        """Activation ``w_k`` of every receptive field (all outputs, storage order) for one input."""
        xn = self._check_x(x) / self.norm_in
        dx = xn - self._rf["c"]
        return np.exp(-0.5 * np.einsum("kd,kd->k", self._rf["D"], dx * dx))

    # -- PLS projections (paper Table 3) ----------------------------------------------------------
    @staticmethod
    def _project(xmz: np.ndarray, U: np.ndarray, P: np.ndarray, n_dir: int, keep_residuals: bool = False):
        """Loadings ``s_r = u_r^T x_r`` with ``x_{r+1} = x_r - p_r s_r`` for stacked fields.

        ``xmz``: (..., N) mean-free inputs per field, ``U``, ``P``: (..., N, R). Directions beyond a
        field's own count have zero ``u`` and ``p`` and so give ``s = 0``. Returns ``s`` (..., R) and,
        when asked, the residual inputs (..., N, R) that each direction saw.
        """
        R = U.shape[-1]
        s = np.zeros(xmz.shape[:-1] + (R,))
        xres = np.zeros(xmz.shape + (R,)) if keep_residuals else None
        cur = xmz
        for j in range(n_dir):
            if keep_residuals:
                xres[..., j] = cur
            sj = (U[..., j] * cur).sum(axis=-1)
            s[..., j] = sj
            if j + 1 < n_dir:
                cur = cur - P[..., j] * sj[..., None]
        return s, xres

    # -- learning ---------------------------------------------------------------------------------
    def learn_one(self, x: Any, y: Any) -> None:
        """Update every field the sample activates, then add or prune fields (paper Table 5)."""
        x, y = self._check_xy(x, y)
        xn, yn = self._count_sample(x, y)
        st = self._store
        K = self._n_rf
        dx = xn - st["c"][:K]
        w_all = np.exp(-0.5 * np.einsum("kd,kd->k", st["D"][:K], dx * dx))
        act = np.flatnonzero(w_all > UPDATE_MIN_ACTIVATION)
        if act.size:
            g = {key: np.take(st[key], act, axis=0) for key in _GATHERED}  # take: faster than st[key][act]
            self._update_fields(g, xn, yn[g["out"]], w_all[act], dx[act])
            for key in _UPDATED:
                st[key][act] = g[key]
        self._add_or_prune(xn, yn, w_all)

    def _count_sample(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Count a (validated) sample in the model-level input statistics; its normalised ``x`` and ``y``."""
        self.n_data += 1
        # Welford's update: the exact population mean and variance (the library's variant is approximate)
        mean_old = self.mean_x
        self.mean_x = mean_old + (x - mean_old) / self.n_data
        self.var_x = self.var_x + ((x - mean_old) * (x - self.mean_x) - self.var_x) / self.n_data
        return x / self.norm_in, y / self.norm_out

    def _update_fields(self, g: dict, xn: np.ndarray, y: np.ndarray, w: np.ndarray, dx: np.ndarray) -> None:
        """Means, PLS regression, distance metric, new directions and forgetting for the active fields."""
        N, R = self.n_in, self._R
        K = w.shape[0]
        ar = np.arange(K)
        lam, nreg = g["lam"], g["nreg"]
        pmask = np.arange(R)[None, :] < nreg[:, None]
        pm = pmask.astype(float)
        last = nreg - 1
        n_dir = int(nreg.max())

        # weighted means of x and y with forgetting (Table 3, step 1: x0, beta0)
        swl = g["sum_w"][:, 0] * lam[:, 0]
        inv = 1.0 / (swl + w)
        mean_x = (swl[:, None] * g["mean_x"] + w[:, None] * xn) * inv[:, None]
        xmz = xn - mean_x
        g["mean_x"] = mean_x
        beta0 = (swl * g["beta0"] + w * y) * inv
        g["beta0"] = beta0
        ymz = y - beta0

        # incremental locally weighted PLS (Table 3, steps 2-3)
        s_old, xres = self._project(xmz, g["U"], g["P"], n_dir, keep_residuals=True)
        yres = np.cumsum(g["beta"] * s_old, axis=1)
        sum_w = np.where(pmask, g["sum_w"] * lam + w[:, None], g["sum_w"])
        g["sum_w"] = sum_w
        e_cv = ymz[:, None] - yres  # leave-one-out residual after each direction, before this update
        ytarget = np.empty_like(e_cv)
        ytarget[:, 0] = ymz
        ytarget[:, 1:] = e_cv[:, :-1]
        lam_slow = 0.9 + 0.1 * lam
        SXY = g["SXresYres"] * lam_slow[:, None, :] + (w[:, None] * ytarget * pm)[:, None, :] * xres
        g["SXresYres"] = SXY
        unorm2 = (SXY * SXY).sum(axis=1)
        ok = unorm2 > 1e-24
        g["U"] = np.where(ok[:, None, :], SXY / np.sqrt(np.where(ok, unorm2, 1.0))[:, None, :], g["U"])
        ws = w[:, None] * s_old * pm
        SSs2 = np.where(pmask, lam * g["SSs2"] + ws * s_old, g["SSs2"])
        SSYres = np.where(pmask, lam * g["SSYres"] + ws * ytarget, g["SSYres"])
        SSXres = np.where(pmask[:, None, :], lam[:, None, :] * g["SSXres"] + ws[:, None, :] * xres, g["SSXres"])
        inv_SSs2 = 1.0 / SSs2
        g["SSs2"], g["SSYres"], g["SSXres"] = SSs2, SSYres, SSXres
        g["beta"] = np.where(pmask, SSYres * inv_SSs2, g["beta"])
        g["P"] = np.where(pmask[:, None, :], SSXres * inv_SSs2[:, None, :], g["P"])

        s, _ = self._project(xmz, g["U"], g["P"], n_dir)
        g["s"] = s
        n_data = g["n_data"]
        full = n_data[ar, last] > 2 * N  # the newest direction has seen enough data to be used
        use = pmask & ~((~full)[:, None] & (np.arange(R)[None, :] == last[:, None]))
        ypred = (g["beta"] * s * use).sum(axis=1)
        i_cv = np.where(full, last, np.maximum(last - 1, 0))
        e_cv_R = e_cv[ar, i_cv]
        e = ymz - ypred
        enough = n_data[:, 0] * (1.0 - lam[:, 0]) > 0.1
        g["sum_e2"] = np.where(enough, g["sum_e2"] * lam[ar, last] + w * e * e, g["sum_e2"])
        sum_e_cv2 = np.where(enough[:, None] & pmask, g["sum_e_cv2"] * lam + w[:, None] * e_cv * e_cv,
                             g["sum_e_cv2"])
        g["sum_e_cv2"] = sum_e_cv2
        g["trust"] = g["trust"] | (n_data[:, 0] > 2 * N)

        # distance metric: stochastic gradient of the penalised leave-one-out cost (Table 4)
        dok = (n_data * (1.0 - lam[:, :1]) > 0.1) & pmask
        upd = dok[:, 0]
        if upd.any():
            M, D, alpha = g["M"], g["D"], g["alpha"]
            Ps = np.where(dok, s * inv_SSs2, 0.0)
            h = w * (Ps * s).sum(axis=1)
            W = sum_w[:, 0]
            E = sum_e_cv2[ar, i_cv]
            trans = np.minimum(1.0, (g["sum_e2"] / (E + 1e-10)) ** 4)
            Pse = e[:, None] * Ps
            dJ1dw = (-E / W + e_cv_R ** 2 - (2.0 * Pse * g["H"] + 2.0 * Ps * Ps * g["r"]).sum(axis=1)) / W
            dwdq = -0.5 * w
            dwdM = dx * dx * 2.0 * M * dwdq[:, None]
            dJ2dM = 2.0 * (self.penalty / N) * D * 2.0 * M
            dJdM = (w / W)[:, None] * dJ2dM + dwdM * dJ1dw[:, None]
            if self.meta:
                alpha = self._idbd(g, upd, w, W, E, e, e_cv_R, h, Ps, Pse, dx, dwdM, dJ1dw, dJdM, trans)
            max_M = np.abs(M).max(axis=1)
            delta = alpha * trans[:, None] * dJdM
            blocked = delta > 0.1 * max_M[:, None]
            sel = upd[:, None]
            g["alpha"] = np.where(sel & blocked, alpha * 0.5, alpha)
            M_new = np.where(sel & ~blocked, M - delta, M)
            g["M"] = M_new
            g["D"] = M_new * M_new
            one_h = 1.0 - h
            coef_H = (w / one_h * e_cv_R * trans)[:, None]
            coef_r = (w * w * e_cv_R ** 2 / one_h * trans)[:, None]
            g["H"] = np.where(dok, lam * g["H"] + coef_H * s, g["H"])
            g["r"] = np.where(dok, lam * g["r"] + coef_r * s * s, g["r"])

        # one more PLS direction when the newest one clearly reduced the CV error (Table 5)
        cand = nreg < N
        if cand.any():
            prev = np.maximum(last - 1, 0)
            mse_n = sum_e_cv2[ar, last] / sum_w[ar, last] + 1e-10
            mse_p = sum_e_cv2[ar, prev] / sum_w[ar, prev] + 1e-10
            add = (cand & (mse_n < ADD_THRESHOLD * mse_p) & (n_data[ar, last] > 0.99 * n_data[:, 0])
                   & (n_data[ar, last] * (1.0 - lam[ar, last]) > 0.5))
            if add.any():
                rows = np.flatnonzero(add)
                cols = nreg[rows]
                for key in ("beta", "SSYres", "H", "r", "sum_e_cv2", "n_data", "s"):
                    g[key][rows, cols] = 0.0
                for key in ("SXresYres", "SSXres", "U", "P"):
                    g[key][rows, :, cols] = 0.0
                g["U"][rows, cols, cols] = 1.0
                g["P"][rows, cols, cols] = 1.0
                g["SSs2"][rows, cols] = INIT_S2
                g["sum_w"][rows, cols] = _TINY_COUNT
                g["lam"][rows, cols] = self.init_lambda
                g["nreg"] = nreg = nreg + add
                pmask = np.arange(R)[None, :] < nreg[:, None]

        # data counts and the annealed forgetting factor (Table 5)
        lam = g["lam"]
        g["n_data"] = np.where(pmask, g["n_data"] * lam + 1.0, g["n_data"])
        g["lam"] = np.where(pmask, self.tau_lambda * lam + self.final_lambda * (1.0 - self.tau_lambda), lam)
        g["Dc"] = Dc = g["D"] * g["c"]  # q = D.x^2 - 2 Dc.x + cDc: predictions as two products
        g["cDc"] = (Dc * g["c"]).sum(axis=1)
        g["slope"] = slope = self._slope(g)
        g["icpt"] = g["beta0"] - (slope * g["mean_x"]).sum(axis=1)  # y_k = icpt + slope . x

    def _idbd(self, g: dict, upd: np.ndarray, w, W, E, e, e_cv, h, Ps, Pse, dx, dwdM, dJ1dw, dJdM,
              trans) -> np.ndarray:
        """Incremental Delta-Bar-Delta on the metric's learning rates (module docstring), the library's
        diagonal case; updates ``b`` and ``hm`` of the fields in ``upd`` and returns every field's ``alpha``.

        Second derivatives (Gaussian kernel): ``d2w/dM2 = d2w/dq2 (dq/dM)^2 + 2 dw/dq dx^2`` with
        ``dq/dM = 2 M dx^2``, ``dw/dq = -w / 2``, ``d2w/dq2 = w / 4``; ``d2J2/dM2 = 2 penalty / N (2 D + 4 M^2)``;
        ``d2J1/dw2 = (2 (e^2 h / w - e_cv^2 / W) + E / W^2 + 4 sum_r (Pse_r / W + Ps_r S) H_r) / W`` with
        ``S = sum_r s_r Pse_r``; ``d2J/dM2 = w / W d2J2/dM2 + d2w/dM2 dJ1/dw + (dw/dM)^2 d2J1/dw2``.
        """
        N = self.n_in
        M, D, s = g["M"], g["D"], g["s"]
        dqdM = dx * dx * 2.0 * M
        ddwdMdM = (0.25 * w)[:, None] * dqdM * dqdM + (-w)[:, None] * dx * dx
        ddJ2dMdM = (2.0 * self.penalty / N) * (2.0 * D + 4.0 * M * M)
        sPse = (s * Pse).sum(axis=1)
        ddJ1dwdw = 2.0 * (e * e * h / w - e_cv * e_cv / W) + E / (W * W)
        ddJ1dwdw = (ddJ1dwdw + (4.0 * (Pse / W[:, None] + Ps * sPse[:, None]) * g["H"]).sum(axis=1)) / W
        ddJdMdM = (w / W)[:, None] * ddJ2dMdM + ddwdMdM * dJ1dw[:, None] + dwdM * dwdM * ddJ1dwdw[:, None]
        tr = trans[:, None]
        step = np.clip(self.meta_rate * tr * dJdM * g["hm"], -0.1, 0.1)
        b = np.clip(g["b"] - step, -10.0, 10.0)
        alpha = np.exp(b)
        hm = g["hm"] * np.maximum(1.0 - alpha * ddJdMdM * tr, 0.0) - alpha * tr * dJdM
        sel = upd[:, None]
        g["b"] = np.where(sel, b, g["b"])
        g["hm"] = np.where(sel, hm, g["hm"])
        return np.where(sel, alpha, g["alpha"])

    def _slope(self, g: dict) -> np.ndarray:
        """The local model as one linear map: ``y_k = beta0 + slope . (x - mean_x)`` (the library's ``slope``).

        With ``s_r = u_r^T x_r`` and ``x_{r+1} = x_r - p_r s_r``, ``s_r = g_r^T x`` for
        ``g_r = u_r - sum_{i<r} (u_r . p_i) g_i``, so the slope is ``sum_r beta_r g_r`` over the
        directions a prediction uses (the newest one only once it has seen more than ``2 N`` samples).
        """
        N = self.n_in
        nreg = g["nreg"]
        K = nreg.shape[0]
        last = nreg - 1
        full = g["n_data"][np.arange(K), last] > 2 * N
        n_used = np.where(full, nreg, nreg - 1)
        U, P, beta = g["U"], g["P"], g["beta"]
        slope = np.zeros((K, N))
        gs: list = []
        for j in range(int(n_used.max()) if K else 0):
            gj = U[:, :, j].copy()
            for i in range(j):
                gj -= (U[:, :, j] * P[:, :, i]).sum(axis=1)[:, None] * gs[i]
            gs.append(gj)
            slope += (beta[:, j] * (j < n_used))[:, None] * gj
        return slope

    def _add_or_prune(self, xn: np.ndarray, yn: np.ndarray, w_all: np.ndarray) -> None:
        """Per output: a new field if no activation exceeds ``w_gen``, else prune past ``w_prune``."""
        rf = self._store  # rows below _n_rf only are read here
        out = rf["out"][:self._n_rf]
        new_fields: list = []
        drop = []
        for o in range(self.n_out):
            idx = np.flatnonzero(out == o)
            if idx.size == 0:
                new_fields.append(self._new_field(o, xn, float(yn[o]), None))
                continue
            wo = w_all[idx]
            order = np.argsort(wo, kind="stable")
            i_max = idx[order[-1]]
            w_max = wo[order[-1]]
            if w_max <= self.w_gen:
                template = i_max if (w_max > 0.1 * self.w_gen and rf["trust"][i_max]) else None
                new_fields.append(self._new_field(o, xn, float(yn[o]), template))
            elif idx.size > 1 and wo[order[-2]] > self.w_prune:
                i_sec = idx[order[-2]]
                # remove the narrower of the two (larger trace of D); on a tie the most active one goes
                victim = i_sec if rf["D"][i_sec].sum() > rf["D"][i_max].sum() else i_max
                drop.append(victim)
                self.n_pruned[o] += 1
        store = self._store
        K = self._n_rf
        for victim in sorted(drop, reverse=True):
            for value in store.values():  # shift the later rows up: the order of the others is kept
                value[victim:K - 1] = value[victim + 1:K]
                value[K - 1] = 0  # a freed row is an empty field (untrusted), whoever reads past _n_rf
            K -= 1
        if new_fields:
            need = K + len(new_fields)
            capacity = store["out"].shape[0]
            if need > capacity:
                grown = self._empty_fields(max(need, 2 * capacity))
                for key, value in store.items():
                    grown[key][:K] = value[:K]
                self._store = store = grown
            for f in new_fields:
                for key, value in f.items():
                    store[key][K] = value[0]
                K += 1
        self._n_rf = K

    # -- prediction -------------------------------------------------------------------------------
    def _predict_normalised(self, Xn: np.ndarray) -> np.ndarray:
        """Weighted mean of the trustworthy local models for rows of normalised inputs (n, N) -> (n, n_out).

        Each local model is kept as ``y_k = icpt_k + slope_k . x`` (its PLS projections folded into one
        linear map after every update), so a prediction is two products over all fields at once.
        """
        st = self._store
        K = self._n_rf
        c, D, out = st["c"][:K], st["D"][:K], st["out"][:K]
        if Xn.shape[0] == 1:  # the common online case, without a sample axis
            xn = Xn[0]
            q = D @ (xn * xn) - 2.0 * (st["Dc"][:K] @ xn) + st["cDc"][:K]
            w = np.exp(-0.5 * np.maximum(q, 0.0))
            w = w * (((w > self.cutoff) & st["trust"][:K]) if self.cutoff > 0.0 else st["trust"][:K])
            yk = st["slope"][:K] @ xn + st["icpt"][:K]
            den = np.bincount(out, w, minlength=self.n_out)
            num = np.bincount(out, w * yk, minlength=self.n_out)
            return np.divide(num, den, out=np.zeros(self.n_out), where=den > 0.0)[None, :]
        dx = Xn[:, None, :] - c[None, :, :]
        w = np.exp(-0.5 * np.einsum("kd,nkd->nk", D, dx * dx))
        w = np.where((w > self.cutoff) & st["trust"][:K][None, :], w, 0.0)
        yk = Xn @ st["slope"][:K].T + st["icpt"][:K][None, :]
        onehot = np.zeros((K, self.n_out))
        onehot[np.arange(K), out] = 1.0
        num = (w * yk) @ onehot
        den = w @ onehot
        return np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)

    def predict_one(self, x: Any) -> np.ndarray:
        """Prediction for one input (zeros where no trustworthy field covers it, as in the library)."""
        xn = self._check_x(x) / self.norm_in
        return self._predict_normalised(xn[None, :])[0] * self.norm_out

    def predict_batch(self, X: Any) -> np.ndarray:
        """Predictions for the rows of ``X`` (n, n_in): ``predict_one`` on each row, up to rounding."""
        X = check_array(X, "X", ndim=2, owner="LWPR")
        if X.shape[1] != self.n_in:
            raise ValueError(f"LWPR: X has {X.shape[1]} columns, expected {self.n_in}")
        return self._predict_normalised(X / self.norm_in) * self.norm_out


def bench_lwpr(n_in: int = 8, n_out: int = 6, n_latent: int = 2, n_train: int = 2000, n_timed: int = 500,
               seed: int = 0) -> dict:
    """Microseconds per ``predict_one`` and per ``learn_one`` of a trained LWPR with default settings.

    Inputs lie on a smooth ``n_latent``-dimensional surface in ``n_in`` dimensions (as a forward
    model's ``[x, m]`` lies on the babbled trajectories), ``x = tanh(Z W)`` with ``Z ~ U(-1, 1)``, and the
    targets are ``y = sin(x A) + 0.01 noise``. The model learns ``n_train`` samples, then ``n_timed``
    predict-then-learn steps are timed, by the wall clock and by the process's CPU time (the latter
    less disturbed by other work on a shared machine). Returns the figures,
    the fields per output and the mean number of fields a sample activates above 0.001. Not a test:
    speed is reported by the benchmark, as ratios within one run.
    """
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(n_latent, n_in))
    A = rng.normal(size=(n_in, n_out)) / np.sqrt(n_in)
    X = np.tanh(rng.uniform(-1.0, 1.0, (n_train + n_timed, n_latent)) @ W)
    Y = np.sin(X @ A) + 0.01 * rng.normal(size=(len(X), n_out))
    model = LWPR(n_in, n_out, seed=seed)
    for x, y in zip(X[:n_train], Y[:n_train]):
        model.learn_one(x, y)
    t_pred = t_learn = c_pred = c_learn = 0.0
    active = 0
    for x, y in zip(X[n_train:], Y[n_train:]):
        t0, c0 = time.perf_counter(), time.process_time()
        model.predict_one(x)
        t1, c1 = time.perf_counter(), time.process_time()
        model.learn_one(x, y)
        t2, c2 = time.perf_counter(), time.process_time()
        t_pred += t1 - t0
        t_learn += t2 - t1
        c_pred += c1 - c0
        c_learn += c2 - c1
        active += int(np.count_nonzero(model.activations(x) > UPDATE_MIN_ACTIVATION))
    return {"predict_us": 1e6 * t_pred / n_timed, "learn_us": 1e6 * t_learn / n_timed,
            "predict_cpu_us": 1e6 * c_pred / n_timed, "learn_cpu_us": 1e6 * c_learn / n_timed,
            "fields_per_output": model.n_fields.tolist(), "mean_active_fields": active / n_timed,
            "n_in": n_in, "n_out": n_out, "n_latent": n_latent}
