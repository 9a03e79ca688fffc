"""Online multi-kernel extreme learning machine, OM-ELM (the algorithm of Section 3.4 of the OM-ELM paper).

F kernel ELM classifiers (one per cue, :class:`learners.kelm.KernelELM`, eqs 5-9) give per-class scores
``s_j(x, m)``; they are combined linearly, eq 10, ``f(x, m) = sum_j w_{m,j} s_j(x, m)``. The weights
``W' = (w_{m,j})`` are learned online by the p-norm follow-the-regularised-leader update of eqs 13-16:

* loss, eq 4: ``max(0, 1 - f(x, y) + max_{m != y} f(x, m))``; the model is updated whenever it is
  positive, also when the prediction is right;
* sub-gradient, eq 14: ``dL = B (h(x, y) - h(x, m_hat))``, i.e. the cue scores ``+s_j(x, y)`` in row y
  and ``-s_j(x, m_hat)`` in row ``m_hat`` (the best wrong class);
* learning rate, eq 16: ``eta = min(1, 1 - 2 W'.dL / ||dL||_{2,q}^2)`` (the OM-2 rate; with normalised
  kernels this is DOGMA's ``1 - (m_y - m_yhat) / F^(2/q)``);
* dual update, line 9: ``gamma <- gamma + eta dL``;
* weights from the dual, eq 15: ``w_.j = (1/q) (||gamma_j||_2 / ||gamma||_{2,q})^(q-2) gamma_j``.

The weights live on the non-negative orthant (the simplex constraint of eq 11, ``W' >= 0``). The
regularised-leader problem restricted to ``W' >= 0`` is solved exactly by applying eq 15 to the positive
part of gamma, because the (2, p) group norm depends only on absolute values; so W' never goes negative
even where gamma does.

The sample set S of the algorithm (the samples that once had a positive loss) is exactly what the cue
ELMs are trained on: a sample is added to every cue's ELM after the weight update, when its loss was
positive. Each ELM switches from its dual to its L x L primal solution when S grows past ``n_hidden``
(Section 3.4), so the cost per sample stops growing with the number of updates. The switch keeps the
classifier where the primal's L hidden neurons reproduce the kernel (see :mod:`learners.kelm` for the
two hidden layers and what each loses); L should be large enough for S to cover the stream's variety
before the switch.

``p`` defaults to ``2 ln F / (2 ln F - 1)`` (the value of the mistake bound, Section 3.3), which is in
(1, 2] only for F >= 3 cues; with one or two cues the default is p = 2 (q = 2), the nearest value the
bound allows. ``weight_sharing="class"`` (default) learns one weight per class and cue as eq 2 writes;
``"cue"`` shares one weight per cue among the classes (the OM-2 form of the combination).

Unseen classes: a label seen for the first time in ``learn_one`` gets zero weights and a new, all-zero
output column in every cue ELM (solved exactly, see :mod:`learners.kelm`). While only one class is known, the loss is
taken against an unseen class of score 0, so the first class's samples are learned too. Only classes
seen in ``learn_one`` can be predicted; ``predict_one`` before any learning returns None.

Example: two cues, the second one pure noise; the weight of the informative cue ends up larger.

>>> import numpy as np
>>> from learners.kernels import RBFKernel
>>> rng = np.random.default_rng(0)
>>> y = rng.integers(0, 2, 300)
>>> X = np.hstack([y[:, None] + 0.1 * rng.normal(size=(300, 1)), rng.normal(size=(300, 1))])
>>> model = OMELM(cue_dims=[1, 1], kernels=[RBFKernel(2.0), RBFKernel(2.0)], seed=0)
>>> mistakes = 0
>>> for x, label in zip(X, y):
...     mistakes += model.predict_one(x) != label
...     model.learn_one(x, label)
>>> bool(mistakes < 15), model.predict_one(np.array([1.0, 0.0]))
(True, 1)
>>> w = model.kernel_weights_
>>> bool(w[0] > w[1] >= 0)
True
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .base import ScoreClassifier, as_generator
from .kelm import KernelELM
from .kernels import Kernel, StackedSupportStore, check_cue_dims, split_cues
from .random_features import StackedFeatureMaps

__all__ = ["OMELM", "default_p", "grad_conjugate_group_norm"]


def default_p(n_kernels: int) -> float:
    """``p = 2 ln F / (2 ln F - 1)`` for F >= 3 kernels (Section 3.3), else 2 (the formula leaves (1, 2])."""
    if n_kernels >= 3:
        return 2.0 * np.log(n_kernels) / (2.0 * np.log(n_kernels) - 1.0)
    return 2.0


def grad_conjugate_group_norm(theta: np.ndarray, q: float) -> np.ndarray:
    """Eq 15: ``(1/q) (||theta_j||_2 / ||theta||_{2,q})^(q-2) theta_j`` for every column j of ``theta``.

    Columns are the groups (one per kernel); a zero column stays zero.
    """
    norms = np.sqrt((theta * theta).sum(axis=0))
    total = float((norms ** q).sum()) ** (1.0 / q) if norms.max(initial=0.0) > 0 else 0.0
    if total == 0.0:
        return np.zeros_like(theta)
    nz = norms > 0
    if nz.all():  # the usual case, without the masked copies
        return theta * ((norms / total) ** (q - 2.0) / q)[None, :]
    out = np.zeros_like(theta)
    out[:, nz] = theta[:, nz] * ((norms[nz] / total) ** (q - 2.0) / q)[None, :]
    return out


def _group_norm_sq(G: np.ndarray, q: float) -> float:
    """``||G||_{2,q}^2`` with columns as groups (eq 3)."""
    norms = np.sqrt((G * G).sum(axis=0))
    if not norms.max(initial=0.0) > 0:
        return 0.0
    return float((norms ** q).sum()) ** (2.0 / q)


class OMELM(ScoreClassifier):
    """OM-ELM: F kernel ELMs combined by online p-norm multi-kernel weights (Section 3.4, eqs 4, 10, 14-16).

    Parameters
    ----------
    cue_dims: length of each cue; a sample is the concatenation of the F cues.
    kernels: one kernel per cue (normalised kernels are what the mistake bound assumes).
    C: ridge trade-off of every cue ELM (eq 7); 10 was chosen on the testbed's synthetic streams.
    n_hidden: L, hidden neurons of each cue ELM after the dual-to-primal switch (Section 3.4).
    p: the norm of eq 12, 1 < p <= 2 (default :func:`default_p`); q = p / (p - 1).
    weight_sharing: ``"class"`` (w_{m,j}, eq 2) or ``"cue"`` (one weight per cue).
    coding: target coding of the cue ELMs, ``"pm1"`` (+1/-1, default) or ``"binary"`` ({0, 1}, Section 3).
    seed: int or Generator for the hidden neurons.
    hidden_layer: the cue ELMs' primal hidden layer, ``"nystroem"`` (default; centred on L samples of S,
        exact on their span) or ``"random"`` (neurons whose inner products approximate the cue kernel
        everywhere, so grasps unlike S stay learnable, at the price of a Monte Carlo error), see
        :mod:`learners.kelm`.
    stacked_rows: compute the kernel rows of all cues together (:class:`learners.kernels.StackedSupportStore`:
        the histogram cues in one pass) and hand them to the cue ELMs; ``False`` lets every cue ELM
        compute its own rows. Both give the same numbers (the benchmark and the tests compare them).
    """

    def __init__(self, cue_dims: Sequence[int], kernels: Sequence[Kernel], C: float = 10.0,
                 n_hidden: int | None = 300, p: float | None = None, weight_sharing: str = "class",
                 coding: str = "pm1", seed: Any = 0, stacked_rows: bool = True, hidden_layer: str = "nystroem"):
        self.cue_dims = check_cue_dims(cue_dims, kernels, "OMELM")
        self.kernels = list(kernels)
        self.n_features = int(sum(self.cue_dims))
        F = len(self.cue_dims)
        self.p = default_p(F) if p is None else float(p)
        if not (1.0 < self.p <= 2.0 + 1e-12) and p is not None:
            raise ValueError(f"OMELM: p must lie in (1, 2], got {p!r}")
        self.q = self.p / (self.p - 1.0)
        if weight_sharing not in ("class", "cue"):
            raise ValueError(f"OMELM: weight_sharing must be 'class' or 'cue', got {weight_sharing!r}")
        self.weight_sharing = weight_sharing
        self.C = float(C)
        self.n_hidden = n_hidden
        self.rng = as_generator(seed)
        # one generator per cue ELM, so a restored checkpoint (which copies each one) draws the same
        self.elms = [KernelELM(k, d, C=C, n_hidden=n_hidden, rng=int(self.rng.integers(2**63)),
                               coding=coding, hidden_layer=hidden_layer)
                     for k, d in zip(self.kernels, self.cue_dims)]
        self.classes_: list = []
        self._index: dict = {}
        rows = 1 if weight_sharing == "cue" else 0
        self.gamma_ = np.zeros((rows, F))  # dual variable of eq 15 (line 9 of the algorithm)
        self.W_ = np.zeros((rows, F))  # W' of eq 2, non-negative
        self.n_updates = 0  # |S|: samples with positive loss, each learned by every cue ELM
        self.n_seen = 0
        # the cue ELMs all learn the same samples, so their stored rows can sit side by side
        self._rows = StackedSupportStore(self.kernels, self.cue_dims) if stacked_rows else None
        # after the switch the stacked store holds the Nystroem centres, or is replaced by the stacked
        # feature maps of random hidden neurons (both give rows(x) for every cue at once)
        self._rows_primal = False
        self._score_memo: tuple | None = None  # (rows, n_updates, n_classes, S) of the latest query

    # -- helpers -------------------------------------------------------------------------------
    def _cue_scores(self, x: np.ndarray) -> np.ndarray:
        """(M, F) matrix of the cue ELM outputs s_j(x, m)."""
        if self._rows is None:
            return np.column_stack([elm.scores(xc) for elm, xc in zip(self.elms, split_cues(x, self.cue_dims))])
        rows = self._rows.rows(x)  # kept for the latest x: predicting then learning it computes them once
        memo = self._score_memo
        if memo is not None and memo[0] is rows and memo[1] == self.n_updates and memo[2] == len(self.classes_):
            return memo[3]
        S = np.empty((len(self.classes_), len(self.elms)))
        for j, (elm, row) in enumerate(zip(self.elms, rows)):
            S[:, j] = elm.scores(None, row)
        self._score_memo = (rows, self.n_updates, len(self.classes_), S)
        return S

    def _learn_cues(self, x: np.ndarray, yi: int, S: np.ndarray) -> None:
        """Every cue ELM learns ``x`` (class index ``yi``), with the rows of the stacked store when there is one.

        ``S`` is :meth:`_cue_scores` of ``x`` in the current state: each ELM's residual is its column.
        """
        parts = split_cues(x, self.cue_dims)
        target = self.elms[0].target(yi)  # the same coding and classes in every cue ELM; none changes it
        if self._rows is None:
            for j, (elm, xc) in enumerate(zip(self.elms, parts)):
                elm.add(xc, target, scores=S[:, j])
            return
        rows = self._rows.rows(x)
        for j, (elm, xc, row) in enumerate(zip(self.elms, parts, rows)):
            elm.add(xc, target, row=row, scores=S[:, j])
        if self._rows_primal:
            return  # the centres are fixed after the switch
        if all(elm.mode == "dual" for elm in self.elms):
            self._rows.add(x)
        elif all(elm.feature_map is not None for elm in self.elms):
            # random hidden neurons: no kernel rows from now on; all cues are mapped together instead
            self._rows = StackedFeatureMaps([elm.feature_map for elm in self.elms], self.cue_dims,
                                            kernel_time_s=self._rows.kernel_time_s)
            self._rows_primal = True
        else:  # the switch to a Nystroem primal kept L centres per cue: they are the stored rows from now on
            self._rows.replace([elm.store.X for elm in self.elms])
            self._rows_primal = True

    def _combine(self, S: np.ndarray) -> np.ndarray:
        """Eq 10: f(x, m) = sum_j w_{m,j} s_j(x, m)."""
        return S @ self.W_[0] if self.weight_sharing == "cue" else (self.W_ * S).sum(axis=1)

    def _add_class(self, y: Any) -> None:
        self._index[y] = len(self.classes_)
        self.classes_.append(y)
        for elm in self.elms:
            elm.add_output()
        if self.weight_sharing == "class":
            self.gamma_ = np.vstack([self.gamma_, np.zeros((1, self.gamma_.shape[1]))])
            self.W_ = np.vstack([self.W_, np.zeros((1, self.W_.shape[1]))])

    # -- protocol ------------------------------------------------------------------------------
    def decision_function(self, x: Any) -> np.ndarray:
        """f(x, m) of eq 10 for every known class (order of ``classes_``)."""
        x = self._check_x(x)
        return self._combine(self._cue_scores(x)) if self.classes_ else np.zeros(0)

    def learn_one(self, x: Any, y: Any) -> None:
        x, y = self._check_xy(x, y)
        if y not in self._index:
            self._add_class(y)
        yi = self._index[y]
        S = self._cue_scores(x)
        f = self._combine(S)
        M = len(self.classes_)
        if M >= 2:
            others = f.copy()
            others[yi] = -np.inf
            m_hat = int(np.argmax(others))
            margin = float(f[yi] - f[m_hat])
        else:  # against an unseen class whose score is 0
            m_hat = -1
            margin = float(f[yi])
        self.n_seen += 1
        loss = max(0.0, 1.0 - margin)  # eq 4
        if loss <= 0.0:
            return  # line 12: discard
        # eq 14: the sub-gradient lives in rows y and m_hat
        if self.weight_sharing == "cue":
            G = (S[yi] - (S[m_hat] if m_hat >= 0 else 0.0))[None, :]
        else:
            G = np.zeros_like(S)
            G[yi] = S[yi]
            if m_hat >= 0:
                G[m_hat] = -S[m_hat]
        norm_sq = _group_norm_sq(G, self.q)
        if norm_sq > 0.0:
            eta = min(1.0, 1.0 - 2.0 * margin / norm_sq)  # eq 16 (W'.dL is the margin)
            if eta > 0.0:
                self.gamma_ += eta * G  # line 9
                self.W_ = grad_conjugate_group_norm(np.maximum(self.gamma_, 0.0), self.q)  # eq 15 on W' >= 0
        # the sample joins the update set S: every cue ELM learns it
        self._learn_cues(x, yi, S)
        self.n_updates += 1

    # -- learned weights -----------------------------------------------------------------------
    @property
    def weight_matrix_(self) -> np.ndarray:
        """W' as an (n_classes, F) array (rows in ``classes_`` order; one shared row for ``"cue"``)."""
        if self.weight_sharing == "cue":
            return np.repeat(self.W_, max(1, len(self.classes_)), axis=0)
        return self.W_.copy()

    @property
    def kernel_weights_(self) -> np.ndarray:
        """The weight of each kernel, ``||w_.j||_2`` (eq 3's group norms); non-negative, shape (F,)."""
        return np.sqrt(np.sum(self.W_ * self.W_, axis=0))
