"""Kernel extreme learning machine for one cue, solved incrementally (OM-ELM paper, eqs 5-9 and Section 3.4).

:class:`KernelELM` is the per-cue ridge solver that OM-ELM assembles. While few samples are stored it
keeps the dual (kernel) solution of eq 9, ``f(x) = k(x, S) (I/C + K)^-1 Y``, with the s x s inverse grown
by one bordered block per added sample (O(s^2), never re-solved). Once the number of stored samples
would exceed ``n_hidden`` = L it switches, as Section 3.4 describes, to the L x L primal solution
``B = (I/C + H^T H)^-1 H^T Y`` of eq 7 on a random hidden layer, updated by recursive least squares
(Sherman-Morrison, O(L^2) per sample, on one triangle of the symmetric P) from then on; the stored
samples are dropped, so the cost per sample stops growing.

The primal's hidden layer has two forms. ``hidden_layer="nystroem"`` (default): L neurons
``G(a_k, x) = k(x, a_k)`` centred on L stored samples drawn at random, whitened by ``K_AA^(-1/2)``, so
that ``h(x) . h(x')`` is the Nystroem approximation of ``k(x, x')``: exact on the span of the centres,
so the switch keeps the dual's classifier there; a sample far from every centre has ``h(x)`` near 0 and
its class cannot be learned (a stream of grasps each unlike the last shows it). Predictions use
``k(x, A) (T B)`` (T the whitening), and the recursive least squares runs on the kernel row itself
(``P_k = T P T^T``, the same solution, since ``h = k T`` is linear), so no step multiplies by T.
``hidden_layer="random"`` draws L neurons from a continuous distribution whose inner products approximate
the kernel everywhere (:mod:`learners.random_features`: random Fourier features for RBF, the same on an
explicit chi-square map for the exponential chi-square kernel): every sample keeps a unit-length ``h(x)`` and stays
learnable, but the Monte Carlo error of order ``1/sqrt(L)`` is large beside narrow kernels (on the
bottles' taxel cues, RBF widths of 1/120: test accuracy 0.65 against the dual's 0.97 on a stride-4
stream). A kernel without a known random map uses the Nystroem layer. The first primal inverse is
computed once, at the switch, from the stored samples.

Targets: ``coding="pm1"`` (default) codes a sample of class m as +1 on output m and -1 elsewhere, the
usual ELM classification coding; ``"binary"`` uses the {0, 1} one-hot of Section 3 (``y in {0, 1}^M``).
With normalised kernels the +-1 outputs have the unit scale that the OM-2 learning rate (eq 16 of the
OM-ELM paper) presumes; {0, 1} outputs are about half as large, and eq 16 then stops the weight updates
at margins well below 1. A class that appears later gets a new output column whose target is -1 (or 0)
for every earlier sample; the column is solved exactly, ``-(I/C + K)^-1 1`` in the dual and
``-P sum_i h(x_i)`` in the primal, without revisiting the samples. :class:`KernelELMClassifier` wraps one
KernelELM as an online classifier that learns every sample.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
from scipy.linalg.blas import dger, dsymv, dsyr

from .base import OnlineClassifier, as_generator
from .kernels import Kernel, SupportStore
from .random_features import FeatureMap, feature_map

__all__ = ["KernelELM", "KernelELMClassifier", "rank1_update_symmetric"]

# Eigenvalues of the centres' Gram matrix below this fraction of the largest are dropped from the
# whitening (a rank-deficient kernel, e.g. linear in fewer dimensions than centres, has exact zeros).
_EIG_RTOL = 1e-10


def rank1_update_symmetric(P: np.ndarray, v: np.ndarray, alpha: float) -> None:
    """``P += alpha v v^T`` in place for a symmetric ``P`` (BLAS dger, no temporary L x L array)."""
    if P.flags.c_contiguous:
        out = dger(alpha, v, v, a=P.T, overwrite_a=1)
        if np.shares_memory(out, P):
            return
    P += alpha * np.outer(v, v)


def _lower_matvec(P: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``P v`` for a symmetric C-ordered ``P`` of which only the lower triangle is read (BLAS dsymv)."""
    # the C-ordered lower triangle is the upper one of the Fortran-ordered transpose BLAS is given
    return dsymv(1.0, P.T, v, lower=0)


def _lower_rank1(P: np.ndarray, v: np.ndarray, alpha: float) -> None:
    """``P += alpha v v^T`` on the lower triangle of a C-ordered ``P`` only, in place (BLAS dsyr)."""
    out = dsyr(alpha, v, lower=0, a=P.T, overwrite_a=1)
    if not np.shares_memory(out, P):  # only a non-contiguous P is copied, and none is made here
        raise RuntimeError("KernelELM: the primal inverse must be a C-contiguous float64 array")


class KernelELM:
    """Incremental kernel ELM ridge solver for one cue, dual then primal (eqs 7, 9; Section 3.4).

    Parameters
    ----------
    kernel: the cue's kernel.
    dim: length of the cue vector.
    C: ridge trade-off of eq 7 (``I/C`` added to the kernel matrix).
    n_hidden: L, the number of random hidden neurons of the primal solution; the switch from the
        s x s dual to the L x L primal happens when the (L+1)-th sample is added. ``None`` never switches.
    rng: generator that draws the hidden neurons at the switch.
    hidden_layer: ``"nystroem"`` (centred on stored samples, exact on their span) or ``"random"`` (neurons
        drawn so that ``h . h'`` approximates the kernel everywhere; the Nystroem layer for a kernel with
        no known map).
    """

    def __init__(self, kernel: Kernel, dim: int, C: float = 10.0, n_hidden: int | None = 300,
                 rng: np.random.Generator | int = 0, coding: str = "pm1", hidden_layer: str = "nystroem"):
        if not np.isfinite(C) or C <= 0:
            raise ValueError(f"KernelELM: C must be a positive finite number, got {C!r}")
        if n_hidden is not None and int(n_hidden) < 1:
            raise ValueError(f"KernelELM: n_hidden must be a positive integer or None, got {n_hidden!r}")
        if coding not in ("pm1", "binary"):
            raise ValueError(f"KernelELM: coding must be 'pm1' or 'binary', got {coding!r}")
        if hidden_layer not in ("random", "nystroem"):
            raise ValueError(f"KernelELM: hidden_layer must be 'random' or 'nystroem', got {hidden_layer!r}")
        self.hidden_layer = hidden_layer
        self.coding = coding
        self._neg = -1.0 if coding == "pm1" else 0.0  # target of the classes a sample does not belong to
        self.kernel = kernel
        self.dim = int(dim)
        self.C = float(C)
        self.n_hidden = None if n_hidden is None else int(n_hidden)
        self.rng = as_generator(rng)
        self.n_outputs = 0
        self.mode = "dual"
        self.n_samples = 0  # samples learned so far (both modes)
        # dual state (eq 9): supports, Gram matrix K, Ainv = (I/C + K)^-1, targets Y, alpha = Ainv Y
        self.store = SupportStore(kernel, dim)
        cap = 16
        self._K = np.empty((cap, cap))
        self._Ainv = np.empty((cap, cap))
        self._Y = np.zeros((cap, 0))
        self._alpha = np.zeros((cap, 0))
        # primal state (eq 7): hidden layer (a random feature map, or centres in self.store with whitening
        # T), P = (I/C + H^T H)^-1 (symmetric: only its lower triangle is kept current, read it through
        # primal_inverse_), beta
        self.feature_map: FeatureMap | None = None
        self.T: np.ndarray | None = None
        self._T_pinv: np.ndarray | None = None  # Lambda^(1/2) U^T: T_pinv T = I, maps row space back to h space
        # RLS state _P, _B and _v_sum, the running sum of the learned vectors. The random layer keeps
        # them on h(x) (they are P, beta and h_sum); the Nystroem layer keeps them on the kernel row
        # k(x, A), whose map h = k T is linear: _P = T P T^T, _B = T beta, _v_sum = sum of k (h_sum =
        # _v_sum T). Learning then needs no product with T at all (one symmetric L x L pass and one
        # rank-one update), and a prediction is k(x, A) _B. P, beta and h_sum are read back through
        # the properties.
        self._P: np.ndarray | None = None
        self._B: np.ndarray | None = None
        self._v_sum: np.ndarray | None = None
        self._memo: tuple | None = None  # (key, scores) of the latest query
        self._h_memo: tuple | None = None  # (key, h(x)) of the latest query, primal mode

    # -- outputs ---------------------------------------------------------------------------
    def add_output(self) -> None:
        """Append an output column (a new class) whose target is negative for every past sample (exact)."""
        self.n_outputs += 1
        self._memo = None
        if self.mode == "dual":
            s = self.store.n
            y_col = np.zeros((self._Y.shape[0], 1))
            y_col[:s] = self._neg
            a_col = np.zeros((self._alpha.shape[0], 1))
            if s and self._neg:
                a_col[:s, 0] = self._neg * self._Ainv[:s, :s].sum(axis=1)  # Ainv is symmetric
            self._Y = np.hstack([self._Y, y_col])
            self._alpha = np.hstack([self._alpha, a_col])
        else:
            self._B = np.hstack([self._B, (self._neg * _lower_matvec(self._P, self._v_sum))[:, None]])

    # -- prediction --------------------------------------------------------------------------
    def hidden(self, x: np.ndarray, row: np.ndarray | None = None) -> np.ndarray:
        """Primal hidden-layer output h(x) (eq 6 column); only after the switch.

        ``row`` is what the caller computed already: ``k(x, centres)`` (Nystroem layer) or ``h(x)`` itself
        (random layer), see :meth:`scores`.
        """
        if self.mode != "primal":
            raise RuntimeError("KernelELM.hidden: the hidden layer exists only after the switch to primal")
        if row is not None and self.feature_map is not None:
            return row
        if row is not None:
            return row @ self.T
        key = x.tobytes()  # the hidden layer is fixed after the switch: h(x) can be kept for the latest x
        if self._h_memo is not None and self._h_memo[0] == key:
            return self._h_memo[1]
        h = self.feature_map(x) if self.feature_map is not None else self.store.row(x) @ self.T
        self._h_memo = (key, h)
        return h

    def scores(self, x: np.ndarray, row: np.ndarray | None = None) -> np.ndarray:
        """ELM outputs f(x) for every class column: eq 9 (dual) or ``h(x) B`` (primal, eq 7).

        ``row`` is the kernel row of ``x`` against the stored samples (dual) or the centres (Nystroem
        primal), exactly what ``self.store.row(x)`` would give, or ``h(x)`` (random primal), when the
        caller computes them for several cues together; nothing is memoised then (the caller keeps them).
        """
        if row is not None:
            if self.mode == "dual":
                return row @ self._alpha[:self.store.n] if self.store.n else np.zeros(self.n_outputs)
            # random primal: the row is h(x); Nystroem: k(x, A) (T B), no L x L product per prediction
            return row @ self._B
        key = (x.tobytes(), self.n_samples, self.n_outputs)
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        if self.mode == "dual":
            s = self.store.n
            out = self.store.row(x) @ self._alpha[:s] if s else np.zeros(self.n_outputs)
        else:
            out = (self.hidden(x) if self.feature_map is not None else self.store.row(x)) @ self._B
        self._memo = (key, out)
        return out

    # -- the primal solution of eq 7 ---------------------------------------------------------
    @property
    def beta(self) -> np.ndarray | None:
        """B = P H^T Y of eq 7 (primal mode), shape (L, n_outputs); ``None`` before the switch."""
        if self._B is None or self.T is None:
            return self._B
        return self._T_pinv @ self._B

    @property
    def P(self) -> np.ndarray | None:
        """The RLS matrix on h(x) (only its lower triangle is current; :attr:`primal_inverse_` is whole)."""
        if self._P is None or self.T is None:
            return self._P
        Q = np.tril(self._P) + np.tril(self._P, -1).T
        out = self._T_pinv @ Q @ self._T_pinv.T
        return 0.5 * (out + out.T)  # symmetric to the last bit, as the triangle it stands for

    @property
    def h_sum(self) -> np.ndarray | None:
        """Sum of h(x_i) over the learned samples (for the exact column of a new class)."""
        if self._v_sum is None or self.T is None:
            return self._v_sum
        return self._v_sum @ self.T

    # -- learning ----------------------------------------------------------------------------
    def target(self, index: int) -> np.ndarray:
        """Target vector of a sample of class ``index``: +1 there, -1 (or 0 for "binary") elsewhere."""
        t = np.full(self.n_outputs, self._neg)
        t[index] = 1.0
        return t

    def add(self, x: np.ndarray, target: np.ndarray, row: np.ndarray | None = None,
            scores: np.ndarray | None = None) -> None:
        """Learn one sample with target vector ``target`` (length n_outputs; see :meth:`target`).

        ``row``: the kernel row of ``x`` against the stored samples or centres, when the caller has it.
        ``scores``: ``self.scores(x, row)`` of the current state, when the caller has it (the residual
        of the update is ``target - scores``, the same product).
        """
        target = np.asarray(target, dtype=np.float64)
        if target.shape != (self.n_outputs,):
            raise ValueError(f"KernelELM.add: target has shape {target.shape}, expected ({self.n_outputs},)")
        if self.mode == "dual":
            if self.n_hidden is not None and self.store.n >= self.n_hidden:
                self._switch_to_primal(x, target, row)
            else:
                self._add_dual(x, target, row, scores)
        else:
            # the RLS vector: h(x) for the random layer, the kernel row k(x, A) for the Nystroem layer
            v = self.hidden(x, row) if self.feature_map is not None else (self.store.row(x) if row is None else row)
            self._add_primal(v, target, scores)
            self._v_sum += v
        self.n_samples += 1
        self._memo = None

    def _grow_dual(self) -> None:
        cap = self._K.shape[0]
        new = 2 * cap if self.n_hidden is None else min(2 * cap, self.n_hidden + 1)
        new = max(new, cap + 1)
        for name in ("_K", "_Ainv"):
            old = getattr(self, name)
            grown = np.empty((new, new))
            grown[:cap, :cap] = old
            setattr(self, name, grown)
        for name in ("_Y", "_alpha"):
            old = getattr(self, name)
            grown = np.zeros((new, old.shape[1]))
            grown[:cap] = old
            setattr(self, name, grown)

    def _outer_buffer(self, s: int) -> np.ndarray:
        """A C-contiguous (s, s) array in a kept buffer (contiguous, so BLAS writes into it in place)."""
        buf = getattr(self, "_scratch", None)
        if buf is None or buf.shape[0] < s * s:
            buf = np.empty(self._K.shape[0] ** 2)
            self._scratch = buf
        return buf[:s * s].reshape(s, s)

    def _kxx(self, x: np.ndarray) -> float:
        return 1.0 if self.kernel.unit_diagonal else float(self.kernel.diag(x[None, :])[0])

    def _add_dual(self, x: np.ndarray, target: np.ndarray, row: np.ndarray | None = None,
                  scores: np.ndarray | None = None) -> None:
        s = self.store.n
        k = self.store.row(x) if row is None else row  # memoised: usually computed already by scores(x)
        kxx = self._kxx(x)
        if s + 1 > self._K.shape[0]:
            self._grow_dual()
        # bordered inverse of (I/C + K): with u = Ainv k and Schur complement
        # c = kxx + 1/C - k.u, the new inverse is [[Ainv + u u^T/c, -u/c], [-u^T/c, 1/c]]
        Ainv = self._Ainv[:s, :s]
        u = Ainv @ k
        schur = kxx + 1.0 / self.C - float(k @ u)
        if schur <= 0:  # only by rounding: the matrix is positive definite for C > 0
            schur = 1.0 / self.C
        residual = target - (k @ self._alpha[:s] if scores is None or not s else scores)
        if s:
            # Ainv += outer(u, u / schur), the product formed in a kept buffer: a fresh s x s temporary
            # per sample costs page faults that outweigh the arithmetic. BLAS dger into zeros forms it
            # twice as fast as numpy's broadcast multiply, with the same numbers: each entry is one
            # rounded product (a fused multiply-add onto 0 rounds once too)
            w = u / schur
            scratch = self._outer_buffer(s)
            scratch.fill(0.0)
            if not np.shares_memory(dger(1.0, w, u, a=scratch.T, overwrite_a=1), scratch):
                np.multiply(u[:, None], w[None, :], out=scratch)
            Ainv += scratch
            self._alpha[:s] -= u[:, None] * (residual / schur)[None, :]
        self._Ainv[:s, s] = -u / schur
        self._Ainv[s, :s] = self._Ainv[:s, s]
        self._Ainv[s, s] = 1.0 / schur
        self._alpha[s] = residual / schur
        self._K[:s, s] = k
        self._K[s, :s] = k
        self._K[s, s] = kxx
        self._Y[s] = target
        self.store.add(x)

    def _switch_to_primal(self, x: np.ndarray, target: np.ndarray, row: np.ndarray | None = None) -> None:
        """Build the L random hidden neurons and the L x L primal solution once, from the stored samples."""
        s = self.store.n
        Y = np.vstack([self._Y[:s], target[None, :]])
        L = self.n_hidden
        fmap = feature_map(self.kernel, self.dim, L, self.rng) if self.hidden_layer == "random" else None
        if fmap is not None:
            H = fmap(np.vstack([self.store.X, x[None, :]]))  # hidden-layer outputs of all stored samples, eq 6
        else:
            k = self.store.row(x) if row is None else row
            K = np.empty((s + 1, s + 1))
            K[:s, :s] = self._K[:s, :s]
            K[:s, s] = k
            K[s, :s] = k
            K[s, s] = self._kxx(x)
            centres = np.sort(self.rng.choice(s + 1, size=L, replace=False))
            K_AA = K[np.ix_(centres, centres)]
            lam, U = np.linalg.eigh(K_AA)
            keep = lam > _EIG_RTOL * max(float(lam[-1]), 0.0)
            T = U[:, keep] / np.sqrt(lam[keep])[None, :]
            H = K[:, centres] @ T  # hidden-layer outputs of all stored samples, eq 6
        G = np.eye(H.shape[1]) / self.C + H.T @ H
        P = scipy.linalg.inv(G, check_finite=False)
        P = 0.5 * (P + P.T)
        beta = P @ (H.T @ Y)
        if fmap is not None:
            self._P = np.ascontiguousarray(P)
            self._B = beta
            self._v_sum = H.sum(axis=0)
            self.feature_map = fmap
            self.store.keep(np.zeros(0, dtype=int))  # the neurons do not depend on stored samples
        else:
            self.T = T
            self._T_pinv = (U[:, keep] * np.sqrt(lam[keep])[None, :]).T
            self._P = np.ascontiguousarray(T @ P @ T.T)
            self._B = T @ beta
            self._v_sum = K[:, centres].sum(axis=0)
            self.store.add(x)
            self.store.keep(centres)  # only the centres stay: they are the hidden neurons
        self.mode = "primal"
        self._K = self._Ainv = self._Y = self._alpha = None
        self._scratch = None

    def _add_primal(self, v: np.ndarray, target: np.ndarray, scores: np.ndarray | None = None) -> None:
        # recursive least squares: P <- P - P v v^T P / (1 + v^T P v), B <- B + P_new v (t - v^T B), with
        # v = h(x) (random layer) or v = k(x, A) and P = T P_h T^T, B = T B_h (Nystroem: h = k T, so every
        # product carries over). P is symmetric: one triangle is read and updated
        Pv = _lower_matvec(self._P, v)
        denom = 1.0 + float(v @ Pv)
        residual = target - (v @ self._B if scores is None else scores)
        _lower_rank1(self._P, Pv, -1.0 / denom)
        Pv /= denom
        self._B += Pv[:, None] * residual[None, :]  # np.outer's products, fewer calls

    @property
    def primal_inverse_(self) -> np.ndarray:
        """``P = (I/C + H^T H)^-1`` of eq 7 (primal mode only), the full symmetric (L, L) matrix."""
        if self.mode != "primal":
            raise RuntimeError("KernelELM.primal_inverse_: the primal solution exists only after the switch")
        P = self.P
        return P if self.T is not None else np.tril(P) + np.tril(P, -1).T

    @property
    def dual_coef_(self) -> np.ndarray:
        """alpha = (I/C + K)^-1 Y of eq 9 for the stored samples (dual mode only), shape (s, n_outputs)."""
        if self.mode != "dual":
            raise RuntimeError("KernelELM.dual_coef_: the dual solution is gone after the switch to primal")
        return self._alpha[:self.store.n].copy()


class KernelELMClassifier(OnlineClassifier):
    """A single-cue kernel ELM classifier (eq 5) that learns every sample it is given.

    Predicts ``argmax_m f(x, m)`` over the classes seen so far; ``predict_proba_one`` is the softmax of
    the ELM outputs (a ranking, not a calibrated probability). A label never seen in ``learn_one`` gets a
    new output column when it first appears; before any learning ``predict_one`` returns None.
    """

    def __init__(self, kernel: Kernel, C: float = 10.0, n_hidden: int | None = 300, coding: str = "pm1",
                 seed: Any = 0):
        if not isinstance(kernel, Kernel):
            raise ValueError(f"KernelELMClassifier: kernel must be a Kernel, got {type(kernel).__name__}")
        self.kernel = kernel
        self.C = float(C)
        self.n_hidden = n_hidden
        self.coding = coding
        self.rng = as_generator(seed)
        self.classes_: list = []
        self._index: dict = {}
        self.elm: KernelELM | None = None

    def _scores(self, x: np.ndarray) -> np.ndarray:
        return self.elm.scores(x) if self.elm is not None else np.zeros(0)

    def learn_one(self, x: Any, y: Any) -> None:
        x, y = self._check_xy(x, y)
        if self.elm is None:
            self.elm = KernelELM(self.kernel, x.shape[0], C=self.C, n_hidden=self.n_hidden,
                                 rng=int(self.rng.integers(2**63)), coding=self.coding)
        if y not in self._index:
            self._index[y] = len(self.classes_)
            self.classes_.append(y)
            self.elm.add_output()
        self.elm.add(x, self.elm.target(self._index[y]))

    def predict_one(self, x: Any) -> Any:
        x = self._check_x(x)
        if not self.classes_:
            return None
        return self.classes_[int(np.argmax(self._scores(x)))]

    def predict_proba_one(self, x: Any) -> dict:
        x = self._check_x(x)
        if not self.classes_:
            return {}
        f = self._scores(x)
        e = np.exp(f - f.max())
        return {c: float(v) for c, v in zip(self.classes_, e / e.sum())}
