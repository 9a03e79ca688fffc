"""Range-search inverse model over the multimodal sensory matrix, and Algorithm 1's bookkeeping (paper 002).

Paper 002, section 3.2: ``n`` exploration movements give the ``N x n`` multimodal sensory matrix ``S``
(eq. 5; column ``i`` is the change of every sensory dimension during primitive ``i``) and the ``M x n``
actuation primitives matrix ``A`` (eq. 6; column ``i`` the joint velocities of primitive ``i``). For the
imitation error ``eps`` on the referenced dimensions (eq. 7) the columns of ``S`` within a radius of
``eps`` are found by a kd-tree range search, giving ``S~`` and the matching columns ``A~``; then

    w  = pinv(S~) eps     (eq. 8, the minimum-norm least-squares solution of S~ w = eps)
    v* = A~ w             (eq. 9)

is the velocity command, a combination of explored primitives found without a Jacobian.

Conventions the paper leaves open, fixed here:

- **Sign.** ``eps = r - x`` (reference minus current) for every modality, touch included, as eq. 7
  writes it. The paper's worked example for vision, touch and proprioception writes ``x - x*`` and
  ``|p - p*|`` instead; with ``S`` holding changes ``x_end - x_start`` only ``r - x`` moves the arm
  towards the reference, so that sign is used throughout (and touch is signed, not an absolute value).
- **Time scale.** ``S`` holds changes over ``D/2`` of a primitive held at velocity ``v`` (eqs 10-13).
  ``v*`` is therefore the velocity that, held for ``D/2``, produces ``S~ w`` (= ``eps`` when ``eps`` is
  in the span of ``S~``). The command is used as a velocity, unscaled: held for a control step of
  length ``T`` it is expected to produce ``(T / (D/2)) S~ w`` (:func:`expected_change`), i.e. each step
  closes the fraction ``T / (D/2)`` of the error, capped at 1. Scaling ``v*`` up by ``(D/2) / T`` to
  close the whole error in one short step would ask for velocities beyond the explored range, where
  ``S`` says nothing.
- **Constrained joints.** A joint held still (a faulty joint, Fig. 11) keeps its proprioceptive row in
  the search (its reference is its held angle, so columns that move it are far from ``eps``) and gets a
  zero command.
- **No neighbour.** An empty range search is not an error: the command is zero and ``explore`` is set,
  asking for more babbling (section 5.2: "a void search would then correspond to the robot staying
  still").

:class:`ImitationSupervisor` is Algorithm 1 (section 3.3) as plain bookkeeping: confidences
``C = exp(-e^2 / (2 sigma^2))`` with ``sigma = 0.4`` for the tracking error ``e_r`` and the prediction
error ``e_p``, threshold ``c_bar = 0.6``, counters ``kappa_r``, ``kappa_p`` of low-confidence steps, and
a "babble now" signal when either reaches ``kappa_bar`` (not given in the paper; 5 by default), after
which both counters restart at zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.spatial

from common.errors import ConfigError

from .base import check_array

__all__ = ["RangeSearchInverseModel", "InverseCommand", "expected_change", "ImitationSupervisor",
           "SupervisorStep", "confidence", "CONFIDENCE_SIGMA", "CONFIDENCE_THRESHOLD", "DEFAULT_KAPPA_BAR"]

#: sigma of the confidence ``C = exp(-e^2 / (2 sigma^2))`` on normalised errors (paper 002, section 3.3)
CONFIDENCE_SIGMA = 0.4
#: confidence threshold c_bar (paper 002, section 3.3: "set to 0.6, ... approximately 1 sigma")
CONFIDENCE_THRESHOLD = 0.6
#: low-confidence steps before exploration is triggered (kappa_bar; the paper gives no value)
DEFAULT_KAPPA_BAR = 5


@dataclass(frozen=True)
class InverseCommand:
    """One answer of the inverse model.

    ``v``: the command (M,), eq. 9, zero for constrained joints and when ``explore`` is set;
    ``w``: the weights over the neighbours (eq. 8); ``neighbours``: the column indices of ``S`` found by
    the range search (sorted); ``explore``: True when the search found no column within the radius;
    ``S_tilde``: the selected columns of the referenced rows, so ``S_tilde @ w`` is the change the
    command is expected to produce over ``D/2``.
    """

    v: np.ndarray
    w: np.ndarray
    neighbours: np.ndarray
    explore: bool
    S_tilde: np.ndarray


def expected_change(command: InverseCommand, step_s: float, half_duration_s: float) -> np.ndarray:
    """Change of the referenced dimensions expected when ``command.v`` is held for ``step_s`` seconds.

    ``S`` holds changes over ``half_duration_s`` (D/2) of a primitive, so a velocity held for ``T``
    gives ``(T / (D/2)) S~ w`` in the linear regime the range search selects; ``T > D/2`` is capped at
    ``D/2`` because the explored changes say nothing beyond it.
    """
    step_s = float(step_s)
    half_duration_s = float(half_duration_s)
    if not np.isfinite(step_s) or step_s <= 0:
        raise ConfigError(f"expected_change: step_s must be a positive number of seconds, got {step_s!r}")
    if not np.isfinite(half_duration_s) or half_duration_s <= 0:
        raise ConfigError(f"expected_change: half_duration_s must be a positive number of seconds, "
                         f"got {half_duration_s!r}")
    if command.explore:
        return np.zeros(command.S_tilde.shape[0])
    return min(1.0, step_s / half_duration_s) * (command.S_tilde @ command.w)


class RangeSearchInverseModel:
    """The inverse model of eqs 5-9: kd-tree range search over columns of ``S``, then ``v* = A~ pinv(S~) eps``.

    Parameters
    ----------
    S: (N, n) multimodal sensory matrix, normalised per dimension (eq. 5).
    A: (M, n) actuation primitives matrix (eq. 6), the same ``n`` columns.
    radius: range of the search, in the normalised units of ``S`` (``r`` of Fig. 12a); > 0.
    rows: indices of the rows of ``S`` that have a reference (the modalities searched); None: all rows.
    rcond: relative cut-off of small singular values in the pseudo-inverse (numpy's default when None).
    """

    def __init__(self, S: Any, A: Any, *, radius: float, rows: Any = None, rcond: float | None = None):
        S = check_array(S, "S", ndim=2, owner="RangeSearchInverseModel")
        A = check_array(A, "A", ndim=2, owner="RangeSearchInverseModel")
        if S.shape[1] != A.shape[1]:
            raise ValueError(f"RangeSearchInverseModel: S has {S.shape[1]} columns and A has {A.shape[1]}; "
                             f"every primitive needs one column in each")
        if A.shape[0] < 1:
            raise ValueError("RangeSearchInverseModel: A must have at least one row (one joint)")
        self.radius = self._check_radius(radius)
        if rows is None:
            rows = np.arange(S.shape[0])
        rows_arr = np.asarray(rows)
        if rows_arr.dtype == bool:
            if rows_arr.shape != (S.shape[0],):
                raise ConfigError(f"RangeSearchInverseModel: a boolean rows mask needs {S.shape[0]} entries, "
                                 f"got shape {rows_arr.shape}")
            rows_arr = np.flatnonzero(rows_arr)
        if (rows_arr.ndim != 1 or rows_arr.size == 0 or not np.issubdtype(rows_arr.dtype, np.integer)
                or rows_arr.min() < 0 or rows_arr.max() >= S.shape[0] or np.unique(rows_arr).size != rows_arr.size):
            raise ConfigError(f"RangeSearchInverseModel: rows must be distinct indices into the {S.shape[0]} rows "
                             f"of S (or a boolean mask), got {np.asarray(rows).tolist()}")
        self.rows = rows_arr.astype(np.intp)
        self.rcond = rcond
        self.S = S
        self.A = A
        self._rebuild()

    @staticmethod
    def _check_radius(radius: Any) -> float:
        try:
            r = float(radius)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"RangeSearchInverseModel: radius must be a number, got {radius!r}") from exc
        if not np.isfinite(r) or r <= 0:
            raise ConfigError(f"RangeSearchInverseModel: radius must be positive and finite, got {radius!r}")
        return r

    def _rebuild(self) -> None:
        # the tree holds one point per primitive: the column of S restricted to the referenced rows
        self._points = np.ascontiguousarray(self.S[self.rows].T)
        self._tree = scipy.spatial.cKDTree(self._points) if self._points.shape[0] else None

    @property
    def n_columns(self) -> int:
        return int(self.S.shape[1])

    @property
    def n_joints(self) -> int:
        return int(self.A.shape[0])

    def add_columns(self, dS: Any, dA: Any) -> None:
        """Append new experience (executed steps or babbling): ``dS`` (N, k) changes, ``dA`` (M, k) commands."""
        dS = check_array(dS, "dS", owner="RangeSearchInverseModel")
        dA = check_array(dA, "dA", owner="RangeSearchInverseModel")
        if dS.ndim == 1:
            dS = dS[:, None]
        if dA.ndim == 1:
            dA = dA[:, None]
        if dS.ndim != 2 or dS.shape[0] != self.S.shape[0]:
            raise ValueError(f"RangeSearchInverseModel: dS must have {self.S.shape[0]} rows, got shape {dS.shape}")
        if dA.ndim != 2 or dA.shape[0] != self.A.shape[0]:
            raise ValueError(f"RangeSearchInverseModel: dA must have {self.A.shape[0]} rows, got shape {dA.shape}")
        if dS.shape[1] != dA.shape[1]:
            raise ValueError(f"RangeSearchInverseModel: dS has {dS.shape[1]} columns and dA has {dA.shape[1]}")
        self.S = np.hstack([self.S, dS])
        self.A = np.hstack([self.A, dA])
        self._rebuild()

    def neighbours(self, eps: Any) -> np.ndarray:
        """Sorted indices of the columns of ``S`` (referenced rows) within ``radius`` of ``eps`` (Euclidean)."""
        eps = self._check_eps(eps)
        if self._tree is None:
            return np.zeros(0, dtype=np.intp)
        return np.array(sorted(self._tree.query_ball_point(eps, r=self.radius)), dtype=np.intp)

    def _check_eps(self, eps: Any) -> np.ndarray:
        return check_array(eps, "eps", ndim=1, shape=(self.rows.size,), owner="RangeSearchInverseModel")

    def _check_constrained(self, constrained: Any) -> np.ndarray:
        M = self.n_joints
        if constrained is None:
            return np.zeros(M, bool)
        arr = np.asarray(constrained)
        if arr.dtype == bool:
            if arr.shape != (M,):
                raise ValueError(f"RangeSearchInverseModel: constrained mask needs {M} entries (one per joint), "
                                 f"got shape {arr.shape}")
            return arr.copy()
        arr = np.atleast_1d(arr)
        if arr.size == 0:
            return np.zeros(M, bool)
        if (arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer) or arr.min() < 0 or arr.max() >= M):
            raise ValueError(f"RangeSearchInverseModel: constrained must be joint indices in [0, {M}) or a "
                             f"boolean mask, got {np.asarray(constrained).tolist()}")
        mask = np.zeros(M, bool)
        mask[arr] = True
        return mask

    def command(self, eps: Any, constrained: Any = None) -> InverseCommand:
        """The command for the imitation error ``eps = r - x`` on the referenced rows (eqs 7-9).

        ``constrained``: joints held still (indices or a boolean mask over the M joints); their command
        is zero while their rows stay in the search.
        """
        eps = self._check_eps(eps)
        mask = self._check_constrained(constrained)
        idx = self.neighbours(eps)
        M = self.n_joints
        if idx.size == 0:
            return InverseCommand(v=np.zeros(M), w=np.zeros(0), neighbours=idx, explore=True,
                                  S_tilde=np.zeros((self.rows.size, 0)))
        S_tilde = self.S[np.ix_(self.rows, idx)]
        if self.rcond is None:
            w = np.linalg.pinv(S_tilde) @ eps  # eq. 8
        else:
            w = np.linalg.pinv(S_tilde, rcond=self.rcond) @ eps
        v = self.A[:, idx] @ w  # eq. 9
        v[mask] = 0.0
        return InverseCommand(v=v, w=w, neighbours=idx, explore=False, S_tilde=S_tilde)


def confidence(error: Any, sigma: float = CONFIDENCE_SIGMA) -> float:
    """``C = exp(-e^2 / (2 sigma^2))`` for a normalised error (section 3.3).

    A vector error (several referenced dimensions) is reduced to its root mean square, so that ``e``
    stays in [0, 1] when every normalised component lies in [-1, 1], as the paper assumes, and the
    threshold 0.6 keeps meaning "about one sigma" per dimension.
    """
    e = check_array(error, "error", owner="confidence")
    if e.ndim > 1:
        raise ValueError(f"confidence: error must be a scalar or a vector, got shape {e.shape}")
    e2 = float(np.mean(e * e)) if e.size else 0.0
    return float(np.exp(-e2 / (2.0 * sigma * sigma)))


@dataclass(frozen=True)
class SupervisorStep:
    """What Algorithm 1 decided after one step: the confidences, the counters and whether to babble now."""

    C_r: float
    C_p: float | None
    kappa_r: int
    kappa_p: int
    babble: bool


@dataclass
class ImitationSupervisor:
    """Algorithm 1 (paper 002): count low-confidence steps, ask for exploration at ``kappa_bar`` of them.

    ``step(e_r, e_p)`` takes the tracking error ``e_r = x* - x_r`` and the prediction error
    ``e_p = x' - x_r`` over the referenced, normalised dimensions (``e_p`` None when no forward model
    prediction is available). A confidence below ``threshold`` increments its counter; when either
    counter reaches ``kappa_bar`` the returned step has ``babble`` set and both counters are reset
    (the caller then babbles, updates the forward model and the inverse model). Executing ``m*`` and
    adding every step's ``(dx, m)`` to ``S``, ``A`` and the forward ensemble is the caller's part.
    """

    kappa_bar: int = DEFAULT_KAPPA_BAR
    threshold: float = CONFIDENCE_THRESHOLD
    sigma: float = CONFIDENCE_SIGMA
    kappa_r: int = 0
    kappa_p: int = 0
    n_steps: int = 0
    n_babbles: int = 0
    history: list = field(default_factory=list)

    def __post_init__(self) -> None:
        if isinstance(self.kappa_bar, bool) or not isinstance(self.kappa_bar, (int, np.integer)) or self.kappa_bar < 1:
            raise ConfigError(f"ImitationSupervisor: kappa_bar must be an integer >= 1, got {self.kappa_bar!r}")
        if not np.isfinite(self.threshold) or not 0.0 < self.threshold < 1.0:
            raise ConfigError(f"ImitationSupervisor: threshold must lie in (0, 1), got {self.threshold!r}")
        if not np.isfinite(self.sigma) or self.sigma <= 0:
            raise ConfigError(f"ImitationSupervisor: sigma must be positive, got {self.sigma!r}")
        self.kappa_bar = int(self.kappa_bar)

    def step(self, e_r: Any, e_p: Any = None) -> SupervisorStep:
        C_r = confidence(e_r, self.sigma)
        C_p = None if e_p is None else confidence(e_p, self.sigma)
        if C_r < self.threshold:
            self.kappa_r += 1
        if C_p is not None and C_p < self.threshold:
            self.kappa_p += 1
        self.n_steps += 1
        babble = self.kappa_r >= self.kappa_bar or self.kappa_p >= self.kappa_bar
        out = SupervisorStep(C_r=C_r, C_p=C_p, kappa_r=self.kappa_r, kappa_p=self.kappa_p, babble=babble)
        if babble:
            self.n_babbles += 1
            self.kappa_r = 0
            self.kappa_p = 0
        self.history.append(out)
        return out

    def reset(self) -> None:
        """Start a new trial: counters and history cleared."""
        self.kappa_r = self.kappa_p = self.n_steps = self.n_babbles = 0
        self.history = []
