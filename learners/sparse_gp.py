"""Sparse online Gaussian process regression (Csato and Opper 2002), the regressor inside OESGP.

L. Csato and M. Opper, "Sparse on-line Gaussian processes", Neural Computation 14(3), 2002. The
posterior after ``t`` samples is represented on a set of basis vectors ``BV`` (at most ``capacity``) by

* ``alpha`` (|BV| x n_out): the predictive mean is ``mu(x) = k_x^T alpha``,
* ``C`` (|BV| x |BV|): the predictive (latent) variance is ``sigma^2(x) = k(x, x) + k_x^T C k_x``,
* ``Q`` = ``K_BV^-1``, the inverse Gram matrix of the basis,

with ``k_x = k(BV, x)``. For a sample ``(x, y)`` with Gaussian noise variance ``noise_var`` (their
eqs 5-9 with the Gaussian likelihood):

    q = (y - mu(x)) / (noise_var + sigma^2(x)),    r = -1 / (noise_var + sigma^2(x))
    e = Q k_x,    gamma = k(x, x) - k_x^T e        (novelty: squared distance of k(x, .) from span BV)

* full update when ``gamma >= eps k(x, x)``: ``x`` joins the basis, with ``s = [C k_x; 1]``,
  ``alpha <- [alpha; 0] + s q^T``, ``C <- [C 0; 0 0] + r s s^T``,
  ``Q <- [Q 0; 0 0] + [e; -1][e; -1]^T / gamma``;
* otherwise the sparse update projects ``k(x, .)`` onto the basis: ``s = C k_x + e``,
  ``alpha <- alpha + s q^T``, ``C <- C + r s s^T``.

With ``"csato_opper"``, when the basis exceeds ``capacity`` the vector with the least score
``|alpha_i|^2 / (Q_ii + C_ii)`` is removed (their eq. 31, summed over outputs; when that is the new
vector, the sparse update is taken instead, which is the same thing) by their eqs 29-30: with
``a*, c*, q*`` the row ``i`` of ``alpha``, the entry ``C_ii``, ``Q_ii`` and ``C*, Q*`` the rest of column ``i``,

    alpha <- alpha - Q* a* / q*
    C <- C + c* Q* Q*^T / q*^2 - (Q* C*^T + C* Q*^T) / q*
    Q <- Q - Q* Q*^T / q*

The outputs share the kernel and the noise, so ``C`` and ``Q`` are shared and only ``alpha`` has a
column per output (as in Soh's OTL library).

Two rules (``update_rule``):

* ``"otl"`` (default): the update as the OESGP authors' library computes it (H. Soh, OTL,
  ``SOGP::train`` and ``SOGP::reduceBasisVectorSet`` in ``src/libOTL/otl_sogp.cpp``). The latent
  variance ``sigma^2(x)`` is floored at ``OTL_VARIANCE_FLOOR`` (1e-12) before ``q`` and ``r`` are
  formed; the sparse (non-novel) update is scaled by ``eta = 1 / (1 + gamma r)`` (Csato and Opper
  2002, eq. 23, the projection's correction to the step; with ``r < 0`` and ``0 <= gamma < 1 / |r|``,
  ``eta >= 1``),

      alpha <- alpha + eta s q^T,    C <- C + eta r s s^T,    s = C k_x + e;

  a novel sample always joins the basis first, and when the basis then exceeds ``capacity`` the
  vector of least score ``|alpha_i|^2 / (Q_ii + C_ii)`` is removed by OTL's formulas (Csato and Opper
  2002, eqs 29-30 in the form OTL codes them), with ``a*``, ``c*``, ``q*``, ``C*``, ``Q*`` as below,

      alpha <- alpha - (Q* + C*) a*^T / (q* + c*)
      C <- C + Q* Q*^T / q* - (Q* + C*)(Q* + C*)^T / (q* + c*)
      Q <- Q - Q* Q*^T / q*,

  the last basis vector taking the removed one's place (OTL's order);
* ``"csato_opper"``: the rule this module had before, named after the equations it follows: no
  ``eta`` factor, no variance floor, removal by the formulas below, and a novel sample that would be
  the one removed takes the sparse update instead. With ``eps = 0`` and a capacity that never fills, every
sample joins the basis and the model is the exact full GP posterior: mean ``k_x^T (K + noise_var I)^-1 y``
and variance ``k(x, x) - k_x^T (K + noise_var I)^-1 k_x``. A novelty below ``GAMMA_FLOOR k(x, x)`` always
takes the sparse update, since ``1 / gamma`` would otherwise blow up for a repeated input.

>>> import numpy as np
>>> gp = SparseOnlineGP(1, 1, length_scale=1.0, noise_var=0.01, eps=0.0, capacity=10)
>>> for x in (0.0, 1.0, 2.0):
...     gp.learn_one(np.array([x]), np.array([np.sin(x)]))
>>> round(float(gp.predict_one(np.array([1.0]))[0]), 2)
0.83
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import OnlineRegressor, check_array

__all__ = ["SparseOnlineGP", "GAMMA_FLOOR", "OTL_VARIANCE_FLOOR", "OTL_GAMMA_ZERO", "UPDATE_RULES", "check_capacity"]

#: relative novelty below which a sample never joins the basis (numerical safety for repeated inputs)
GAMMA_FLOOR = 1e-10
#: OTL's floor on the latent variance ``sigma^2(x)`` before ``q`` and ``r`` (otl_sogp.cpp, ``s2 < 1e-12``)
OTL_VARIANCE_FLOOR = 1e-12
#: OTL sets a novelty below this to 0 after computing ``eta`` (otl_sogp.cpp, ``gamma < 1e-12``)
OTL_GAMMA_ZERO = 1e-12
#: the update rules (module docstring)
UPDATE_RULES = ("otl", "csato_opper")


def check_capacity(capacity: Any, owner: str) -> int:
    """``capacity`` as an int >= 1; ValueError otherwise."""
    cap = int(capacity)
    if cap != capacity or cap < 1:
        raise ValueError(f"{owner}: capacity must be an integer >= 1, got {capacity!r}")
    return cap


class SparseOnlineGP(OnlineRegressor):
    """Csato-Opper sparse online GP with an RBF kernel (module docstring for the update equations).

    ``length_scale`` and ``signal_var`` parametrise the kernel, ``noise_var`` is the observation noise
    variance, ``eps`` the relative novelty threshold (>= 0), ``capacity`` the largest basis size (>= 1),
    ``update_rule`` one of :data:`UPDATE_RULES`.
    """

    def __init__(self, n_in: int, n_out: int, *, length_scale: float = 1.0, signal_var: float = 1.0,
                 noise_var: float = 0.01, eps: float = 1e-3, capacity: int = 200, update_rule: str = "otl",
                 seed: int | None = None):
        if update_rule not in UPDATE_RULES:
            raise ValueError(f"SparseOnlineGP: update_rule must be one of {', '.join(UPDATE_RULES)}, "
                             f"got {update_rule!r}")
        self.update_rule = str(update_rule)
        if int(n_in) < 1 or int(n_out) < 1:
            raise ValueError(f"SparseOnlineGP: n_in and n_out must be >= 1, got {n_in} and {n_out}")
        for name, value in (("length_scale", length_scale), ("signal_var", signal_var), ("noise_var", noise_var)):
            if not float(value) > 0.0:
                raise ValueError(f"SparseOnlineGP: {name} must be > 0, got {value!r}")
        if not float(eps) >= 0.0:
            raise ValueError(f"SparseOnlineGP: eps must be >= 0, got {eps!r}")
        self.capacity = check_capacity(capacity, "SparseOnlineGP")
        self.n_features = int(n_in)
        self.n_outputs = int(n_out)
        self.length_scale = float(length_scale)
        self.signal_var = float(signal_var)
        self.noise_var = float(noise_var)
        self.eps = float(eps)
        self.basis = np.zeros((0, self.n_features))
        self.basis_sq_norm = np.zeros(0)
        self.alpha = np.zeros((0, self.n_outputs))
        self.C = np.zeros((0, 0))
        self.Q = np.zeros((0, 0))
        self.n_seen = 0
        self.n_full_updates = 0
        self.n_removed = 0

    # -- the model, without validation ----------------------------------------------------------
    def _k(self, x: np.ndarray) -> np.ndarray:
        # |a - x|^2 = |a|^2 - 2 a.x + |x|^2 with the basis norms kept: one matrix-vector product per call
        d2 = self.basis_sq_norm - 2.0 * (self.basis @ x) + float(x @ x)
        np.maximum(d2, 0.0, out=d2)
        d2 *= -0.5 / (self.length_scale * self.length_scale)
        return self.signal_var * np.exp(d2)

    def _mean(self, x: np.ndarray) -> np.ndarray:
        return self._k(x) @ self.alpha

    def _mean_var(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        k = self._k(x)
        return k @ self.alpha, self.signal_var + float(k @ self.C @ k)

    def _update(self, x: np.ndarray, y: np.ndarray) -> None:
        if self.update_rule == "otl":
            self._update_otl(x, y)
        else:
            self._update_csato_opper(x, y)

    def _update_otl(self, x: np.ndarray, y: np.ndarray) -> None:
        """One sample as OTL's ``SOGP::train`` computes it (module docstring)."""
        k = self._k(x)
        kxx = self.signal_var
        Ck = self.C @ k
        mean = k @ self.alpha
        s2 = max(kxx + float(k @ Ck), OTL_VARIANCE_FLOOR)
        r = -1.0 / (s2 + self.noise_var)
        q = (y - mean) * (-r)
        e = self.Q @ k
        gamma = kxx - float(k @ e)
        eta = 1.0 / (1.0 + gamma * r)
        if gamma < OTL_GAMMA_ZERO:
            gamma = 0.0
        # OTL adds when gamma >= eps k(x, x); a novelty within GAMMA_FLOOR of 0 would divide by ~0 (eps = 0)
        if gamma >= self.eps * kxx and gamma > GAMMA_FLOOR * kxx:
            if len(k) + 1 > self.capacity and self._drop_new_otl(k, Ck, e, q, r, gamma):
                return
            self._add_basis(x, k, Ck, e, q, r, gamma)
            if len(self.basis) > self.capacity:
                self._remove_otl(int(np.argmin(self.scores())))
        else:
            s = Ck + e
            self.alpha = self.alpha + np.outer(s, q * eta)
            self.C = self.C + (r * eta) * np.outer(s, s)

    def _drop_new_otl(self, k, Ck, e, q, r, gamma) -> bool:
        """When the vector a full update would add is the one OTL then removes, the two steps in closed form.

        The extended basis's scores come from its diagonals alone (O(n)); the new vector (last) has the
        least score when its score is below every other one (``argmin`` takes the first minimum). Then,
        with ``v = r C k - e / gamma`` (the removed column of ``Q + C``) and ``d = 1 / gamma + r``
        (``q* + c*``), adding and removing it give ``alpha <- alpha + (C k - v / d) q^T``,
        ``C <- C + r C k (C k)^T + e e^T / gamma - v v^T / d`` and ``Q`` unchanged
        (``Q + e e^T / gamma - e e^T / gamma``), equal to the two steps up to round-off. Returns whether it
        applied.
        """
        alpha_ext = self.alpha + np.outer(Ck, q)
        diag = np.diag(self.Q) + e * e / gamma + np.diag(self.C) + r * Ck * Ck
        d = 1.0 / gamma + r
        score_new = float(q @ q) / d
        if not len(k) or not score_new < float(np.min(np.sum(alpha_ext**2, axis=1) / diag)):
            return False
        v = r * Ck - e / gamma
        self.alpha = alpha_ext - np.outer(v / d, q)
        self.C = self.C + r * np.outer(Ck, Ck) + np.outer(e, e) / gamma - np.outer(v, v) / d
        self.n_full_updates += 1
        self.n_removed += 1
        return True

    def _add_basis(self, x, k, Ck, e, q, r, gamma) -> None:
        """The full update: ``x`` joins the basis (module docstring)."""
        n = len(k)
        s = np.append(Ck, 1.0)
        alpha = np.zeros((n + 1, self.n_outputs))
        alpha[:n] = self.alpha
        C = np.zeros((n + 1, n + 1))
        C[:n, :n] = self.C
        Q = np.zeros((n + 1, n + 1))
        Q[:n, :n] = self.Q
        e_ext = np.append(e, -1.0)
        self.alpha = alpha + np.outer(s, q)
        self.C = C + r * np.outer(s, s)
        self.Q = Q + np.outer(e_ext, e_ext) / gamma
        self.basis = np.vstack([self.basis, x[None, :]])
        self.basis_sq_norm = np.append(self.basis_sq_norm, float(x @ x))
        self.n_full_updates += 1

    def _remove_otl(self, i: int) -> None:
        """OTL's ``reduceBasisVectorSet(i)``: the last vector takes row ``i``, then eqs 29-30 as OTL codes them.

        In place on the arrays that the full update has just made (nothing else holds them); the rest is
        views of their first ``n - 1`` rows (and columns).
        """
        n = len(self.basis)
        last = n - 1
        A, C, Q, B, bsq = self.alpha, self.C, self.Q, self.basis, self.basis_sq_norm
        a_star = A[i].copy()
        c_star = C[i, i]
        q_star = Q[i, i]
        C_col = C[:, i].copy()
        Q_col = Q[:, i].copy()
        if i < last:
            C_col[i], Q_col[i] = C_col[last], Q_col[last]
            A[i] = A[last]
            for M in (C, Q):
                M[i, :] = M[last, :]
                M[:, i] = M[:, last]  # M[i, i] = M[last, last], as the row copy left it
            B[i] = B[last]
            bsq[i] = bsq[last]
        C_col, Q_col = C_col[:last], Q_col[:last]
        qc = Q_col + C_col
        A = A[:last]
        A -= np.outer(qc / (q_star + c_star), a_star)
        C = C[:last, :last]
        C += np.outer(Q_col, Q_col) / q_star
        C -= np.outer(qc, qc) / (q_star + c_star)
        Q = Q[:last, :last]
        Q -= np.outer(Q_col, Q_col) / q_star
        self.alpha, self.C, self.Q, self.basis, self.basis_sq_norm = A, C, Q, B[:last], bsq[:last]
        self.n_removed += 1

    def _update_csato_opper(self, x: np.ndarray, y: np.ndarray) -> None:
        k = self._k(x)
        kxx = self.signal_var  # the RBF kernel is signal_var on the diagonal
        Ck = self.C @ k
        mean = k @ self.alpha
        denom = self.noise_var + kxx + float(k @ Ck)
        q = (y - mean) / denom
        r = -1.0 / denom
        e = self.Q @ k
        gamma = kxx - float(k @ e)
        full = gamma >= self.eps * kxx and gamma > GAMMA_FLOOR * kxx
        drop = -1
        if full and len(k) + 1 > self.capacity:
            # scores of the extended basis from its diagonals alone (O(n)): when the new vector would be
            # the one removed, adding then removing it is exactly the sparse update (Csato-Opper), so
            # take that instead of growing and shrinking the matrices
            s_ext = np.append(Ck, 1.0)
            e_ext = np.append(e, -1.0)
            alpha_ext = np.vstack([self.alpha, np.zeros((1, self.n_outputs))]) + np.outer(s_ext, q)
            diag = np.append(np.diag(self.Q) + np.diag(self.C), 0.0) + e_ext**2 / gamma + r * s_ext**2
            drop = int(np.argmin(np.sum(alpha_ext**2, axis=1) / diag))
            if drop == len(k):
                full = False
                self.n_full_updates += 1
                self.n_removed += 1
        if full:
            self._add_basis(x, k, Ck, e, q, r, gamma)
            if len(self.basis) > self.capacity:
                self._remove(drop)
        else:
            s = Ck + e
            self.alpha = self.alpha + np.outer(s, q)
            self.C = self.C + r * np.outer(s, s)

    def scores(self) -> np.ndarray:
        """Removal score ``sum_out alpha_i^2 / (Q_ii + C_ii)`` of every basis vector (Csato-Opper eq. 31)."""
        return np.sum(self.alpha**2, axis=1) / (np.diag(self.Q) + np.diag(self.C))

    def _remove(self, i: int) -> None:
        keep = np.arange(len(self.basis)) != i
        a_star = self.alpha[i]
        c_star = self.C[i, i]
        q_star = self.Q[i, i]
        C_col = self.C[keep, i]
        Q_col = self.Q[keep, i]
        self.alpha = self.alpha[keep] - np.outer(Q_col, a_star) / q_star
        C = self.C[np.ix_(keep, keep)] + c_star * np.outer(Q_col, Q_col) / q_star**2 \
            - (np.outer(Q_col, C_col) + np.outer(C_col, Q_col)) / q_star
        self.C = 0.5 * (C + C.T)
        Q = self.Q[np.ix_(keep, keep)] - np.outer(Q_col, Q_col) / q_star
        self.Q = 0.5 * (Q + Q.T)
        self.basis = self.basis[keep]
        self.basis_sq_norm = self.basis_sq_norm[keep]
        self.n_removed += 1

    # -- protocol -----------------------------------------------------------------------------
    def _check_in(self, x: Any) -> np.ndarray:
        return check_array(x, "x", ndim=1, shape=(self.n_features,), owner=type(self).__name__)

    def learn_one(self, x: Any, y: Any) -> None:
        x, y = self._check_xy(self._check_in(x), y)
        self._update(x, y)
        self.n_seen += 1

    def predict_one(self, x: Any) -> np.ndarray:
        return self._mean(self._check_in(x))

    def predict_var_one(self, x: Any) -> tuple[np.ndarray, float]:
        """Predictive mean and the latent variance ``sigma^2(x)`` (add ``noise_var`` for a new observation)."""
        return self._mean_var(self._check_in(x))

    def predict_many(self, X: Any) -> tuple[np.ndarray, np.ndarray]:
        """Means (n x n_out) and latent variances (n,) for every row of ``X``, vectorised."""
        X = check_array(X, "X", ndim=2, shape=(None, self.n_features), owner=type(self).__name__)
        d2 = (np.sum(X**2, axis=1)[:, None] + np.sum(self.basis**2, axis=1)[None, :] - 2.0 * X @ self.basis.T)
        K = self.signal_var * np.exp(-0.5 * np.maximum(d2, 0.0) / self.length_scale**2)
        return K @ self.alpha, self.signal_var + np.einsum("ij,jk,ik->i", K, self.C, K)
