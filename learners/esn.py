"""Echo state network forward model: a leaky tanh reservoir with a recursive least-squares readout.

Paper 002 (section 3.1) uses ESNs (Jaeger 2001, "The echo state approach to analysing and training
recurrent neural networks", ref. [72]) as one of the four base models of its ensemble: only the output
weights are learned, online. Here the reservoir follows the leaky-integrator update

    s(t+1) = (1 - lr) s(t) + lr tanh(W s(t) + W_in u(t) + b)

with ``W`` a sparse random matrix rescaled to a given spectral radius (largest eigenvalue modulus),
``W_in`` and ``b`` uniform in ``[-input_scaling, input_scaling]`` and ``[-bias_scaling, bias_scaling]``,
and the prediction is the readout of paper 002 (section 3.1, "the prediction is then obtained by
``tanh(w_out x(t))``") and of its reference (Jaeger 2001, section 2: output units
``y = f_out(W_out x)`` with ``f_out = tanh``, trained by linear regression of ``f_out^-1`` of the
teacher on the states): ``y = tanh(W_out [s(t+1); 1])`` with ``W_out`` fitted by recursive least
squares (``learners.linear_id.rls_update``) to ``arctanh(y)``, the targets clipped to
``+-TANH_TARGET_BOUND`` first (a binary touch of 1 would otherwise be an infinite target), so after
``n`` samples ``W_out`` equals ridge regression of ``arctanh(y)`` on the stored ``[s; 1]`` with
regulariser ``forgetting^n / initial_cov`` (``readout="tanh"``, the default). ``readout="linear"``
predicts ``W_out [s(t+1); 1]`` fitted to ``y`` itself (the former readout: exactly a ridge solution
on the targets, not confined to (-1, 1)).

The network is stateful. ``predict_one(u)`` computes the next reservoir state from the committed one and
keeps it; ``learn_one(u, y)`` commits that state (recomputing it when ``u`` was not the last predicted
input) and updates the readout, so predict-then-learn advances the reservoir once. ``advance_one(u)``
commits the next state without learning (test runs), ``reset_state()`` zeroes the reservoir between
independent sequences and keeps the readout.

>>> import numpy as np
>>> esn = ESN(2, 1, n_units=20, seed=0)
>>> u = np.array([0.1, -0.2])
>>> y_hat = esn.predict_one(u)
>>> esn.learn_one(u, np.array([0.5]))
>>> esn.n_seen
1
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse

from .base import OnlineRegressor, as_generator, check_array
from .linear_id import rls_update

try:  # the kernel behind scipy's CSR matrix-vector product, without its per-call argument handling
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - another scipy layout: the public product is used
    _csr_matvec = None


class SparseStep:
    """``A @ x`` for a fixed CSR matrix ``A``, by scipy's own kernel called directly when it is found.

    Either way each row's non-zero terms are summed from zero in column order, so a matrix that
    stacks rows of several such matrices gives each row's result exactly (``learners.forward_pool``).
    The direct call is checked once against ``A @ x`` and used only when it agrees.
    """

    def __init__(self, A: scipy.sparse.csr_matrix):
        self.A = A
        self._parts = (A.shape[0], A.shape[1], A.indptr, A.indices, A.data)
        probe = np.random.default_rng(0).uniform(-1.0, 1.0, A.shape[1])
        self._fast = False
        if _csr_matvec is not None:
            try:
                self._fast = bool(np.array_equal(self._direct(probe), A @ probe))
            except (TypeError, ValueError):  # another kernel signature
                self._fast = False

    def _direct(self, x: np.ndarray) -> np.ndarray:
        y = np.zeros(self._parts[0])
        _csr_matvec(*self._parts, x, y)
        return y

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._direct(x) if self._fast else self.A @ x

    def split_columns(self, k: int) -> tuple["SparseStep", "SparseStep"] | None:
        """``(A[:, :k], A[:, k:])`` such that ``y = first(x[:k])`` then ``second.accumulate(x[k:], y)`` gives
        ``self(x)`` bit for bit; None where that cannot be promised.

        The kernel sums each row from ``y``'s value on, term after term in column order, so carrying
        on from the partial sums over the first ``k`` columns adds the same terms in the same order.
        That holds for the direct kernel alone (``A @ x`` may sum otherwise) and for rows whose columns
        are sorted, which a probe checks against the whole product.
        """
        if not self._fast or not self.A.has_sorted_indices:
            return None
        first, second = SparseStep(self.A[:, :k].tocsr()), SparseStep(self.A[:, k:].tocsr())
        if not (first._fast and second._fast):
            return None
        probe = np.random.default_rng(1).uniform(-1.0, 1.0, self.A.shape[1])
        y = first(probe[:k])
        second.accumulate(probe[k:], y)
        return (first, second) if np.array_equal(y, self(probe)) else None

    def accumulate(self, x: np.ndarray, y: np.ndarray) -> None:
        """``y += A @ x`` in place, each row's terms added to ``y`` one by one in column order (direct kernel
        only: :meth:`split_columns` hands out steps that have it)."""
        _csr_matvec(*self._parts, x, y)

__all__ = ["Reservoir", "ESN", "StatefulRegressor", "ReservoirModel", "SparseStep", "check_leak_rate"]


def check_leak_rate(leak_rate: float, owner: str) -> float:
    """``leak_rate`` as a float in (0, 1] (1: no leak, the state is replaced every step); ValueError otherwise."""
    lr = float(leak_rate)
    if not 0.0 < lr <= 1.0:
        raise ValueError(f"{owner}: leak_rate must be in (0, 1], got {leak_rate!r} (OTL's leak_rate weighs "
                         "the old state instead: its 0.9 is leak_rate 0.1 here)")
    return lr


class Reservoir:
    """The fixed random part of an ESN: ``W`` (n x n), ``W_in`` (n x n_in), ``b`` (n,) and the leak rate.

    ``connectivity`` is the share of non-zero entries of ``W`` (drawn standard normal before the
    spectral-radius rescaling). Build it from a seed, or pass the matrices (``Reservoir.from_matrices``)
    to reproduce another library's reservoir exactly.
    """

    def __init__(self, n_in: int, n_units: int, *, spectral_radius: float = 0.9, connectivity: float = 0.1,
                 input_scaling: float = 1.0, bias_scaling: float = 0.0, leak_rate: float = 1.0,
                 seed: int | np.random.Generator = 0, owner: str = "Reservoir"):
        n_in, n_units = int(n_in), int(n_units)
        if n_in < 1 or n_units < 1:
            raise ValueError(f"{owner}: n_in and n_units must be >= 1, got {n_in} and {n_units}")
        if not 0.0 < float(connectivity) <= 1.0:
            raise ValueError(f"{owner}: connectivity must be in (0, 1], got {connectivity!r}")
        if not float(spectral_radius) >= 0.0:
            raise ValueError(f"{owner}: spectral_radius must be >= 0, got {spectral_radius!r}")
        self.leak_rate = check_leak_rate(leak_rate, owner)
        rng = as_generator(seed)
        W = rng.standard_normal((n_units, n_units)) * (rng.random((n_units, n_units)) < float(connectivity))
        radius = float(np.max(np.abs(np.linalg.eigvals(W)))) if n_units > 1 or W[0, 0] != 0 else 0.0
        self.W = W * (float(spectral_radius) / radius) if radius > 0.0 else W
        self.W_in = rng.uniform(-1.0, 1.0, (n_units, n_in)) * float(input_scaling)
        self.b = rng.uniform(-1.0, 1.0, n_units) * float(bias_scaling)

    @classmethod
    def from_matrices(cls, W: Any, W_in: Any, b: Any, leak_rate: float = 1.0) -> "Reservoir":
        """A reservoir with the given matrices (checked for shape and finiteness)."""
        W = check_array(W, "W", ndim=2, owner="Reservoir")
        n = W.shape[0]
        W = check_array(W, "W", shape=(n, n), owner="Reservoir")
        W_in = check_array(W_in, "W_in", ndim=2, shape=(n, None), owner="Reservoir")
        b = check_array(np.broadcast_to(np.asarray(b, dtype=float), (n,)), "b", owner="Reservoir")
        obj = cls.__new__(cls)
        obj.leak_rate = check_leak_rate(leak_rate, "Reservoir")
        obj.W, obj.W_in, obj.b = W, W_in, b
        return obj

    @property
    def n_units(self) -> int:
        return self.W.shape[0]

    @property
    def step_matrix(self) -> scipy.sparse.csr_matrix:
        """``[W  W_in]`` as a sparse matrix: ``W s + W_in u`` is one product with ``[s; u]``.

        Kept sparse because ``W`` is (connectivity 0.1), and shared with ``learners.forward_pool``, which
        stacks the members' matrices: a sparse row sums its non-zero terms in column order, the same in
        either, so a pool of reservoirs steps exactly as each one alone. Built on first use; ``W`` and
        ``W_in`` are fixed after construction.
        """
        return self._step().A

    def _step(self) -> SparseStep:
        step = getattr(self, "_sparse_step", None)
        if step is None:
            A = scipy.sparse.hstack([scipy.sparse.csr_matrix(self.W), scipy.sparse.csr_matrix(self.W_in)],
                                    format="csr")
            step = self._sparse_step = SparseStep(A)
        return step

    def next_state(self, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The leaky update ``(1 - lr) s + lr tanh(W s + W_in u + b)`` (no validation: callers check ``u``)."""
        pre = self._step()(np.concatenate([s, u]))
        pre += self.b
        if self.leak_rate == 1.0:
            return np.tanh(pre)
        return (1.0 - self.leak_rate) * s + self.leak_rate * np.tanh(pre)

    def run(self, U: np.ndarray, s0: np.ndarray | None = None) -> np.ndarray:
        """States ``s(1..T)`` after each row of ``U`` (T x n_in), starting from ``s0`` (zeros)."""
        s = np.zeros(self.n_units) if s0 is None else np.array(s0, dtype=float)
        out = np.empty((len(U), self.n_units))
        for t, u in enumerate(U):
            s = self.next_state(s, u)
            out[t] = s
        return out


class StatefulRegressor(OnlineRegressor):
    """Shared bookkeeping of the stateful models (reservoirs, ARX histories): a committed state and the
    cached next one.

    Subclasses define ``_next(u)`` (the next internal state from the committed one, no validation),
    ``_readout(state)`` (the prediction) and ``_fit(state, y)`` (the learning step), and hold the
    committed state in ``self.state``.
    """

    def _check_u(self, u: Any) -> np.ndarray:
        return check_array(u, "x", ndim=1, shape=(self.n_features,), owner=type(self).__name__)

    def _cached_next(self, u: np.ndarray) -> np.ndarray:
        if self._pending_u is not None and np.array_equal(self._pending_u, u):
            return self._pending_state
        nxt = self._next(u)
        self._pending_u, self._pending_state = u, nxt
        return nxt

    def predict_one(self, x: Any) -> np.ndarray:
        return self._predict_checked(self._check_u(x))

    def _predict_checked(self, u: np.ndarray) -> np.ndarray:
        return self._readout(self._cached_next(u))

    def learn_one(self, x: Any, y: Any) -> None:
        u = self._check_u(x)
        target = check_array(y, "y", owner=type(self).__name__)
        target = np.atleast_1d(target)
        if target.shape != (self.n_outputs,):
            raise ValueError(f"{type(self).__name__}: y has shape {target.shape}, expected ({self.n_outputs},)")
        self._learn_checked(u, target)

    def _learn_checked(self, u: np.ndarray, y: np.ndarray) -> None:
        nxt = self._cached_next(u)
        self._fit(nxt, y)
        self.state = nxt
        self._pending_u = self._pending_state = None
        self.n_seen += 1

    def advance_one(self, x: Any) -> None:
        """Commit the next internal state after input ``x`` without learning (a test run)."""
        self._advance_checked(self._check_u(x))

    def _advance_checked(self, u: np.ndarray) -> None:
        self.state = self._cached_next(u)
        self._pending_u = self._pending_state = None

    def reset_state(self) -> None:
        """Zero the internal state (a new, independent sequence starts); learned weights are kept."""
        self.state = np.zeros_like(self.state)
        self._pending_u = self._pending_state = None

    def predict_sequence(self, U: Any) -> np.ndarray:
        """Predictions along the sequence ``U`` (T x n_in), advancing the state and learning nothing.

        The same as ``predict_one`` then ``advance_one`` on every row.
        """
        U = check_array(U, "U", ndim=2, shape=(None, self.n_features), owner=type(self).__name__)
        out = np.empty((len(U), self.n_outputs))
        for t, u in enumerate(U):
            out[t] = self._predict_checked(u)
            self._advance_checked(u)
        return out

    # the reservoir is a plain object: store its arrays so checkpoints stay plain data
    def state_dict(self) -> dict:
        state = super().state_dict()
        r = getattr(self, "reservoir", None)
        if r is not None:
            state["attributes"]["reservoir"] = {"W": r.W.copy(), "W_in": r.W_in.copy(), "b": r.b.copy(),
                                                "leak_rate": r.leak_rate}
        return state

    @classmethod
    def from_state(cls, state: dict) -> "StatefulRegressor":
        attrs = dict(state["attributes"])
        r = attrs.pop("reservoir", None)
        obj = super().from_state({"attributes": attrs})
        if r is not None:
            obj.reservoir = Reservoir.from_matrices(r["W"], r["W_in"], r["b"], r["leak_rate"])
        return obj


class ReservoirModel(StatefulRegressor):
    """A stateful model whose internal state is a :class:`Reservoir` driven by the input (ESN, OESGP).

    ``_init_reservoir`` sets the reservoir, the sizes, a zero state, no samples seen and no cached next
    state; the next state is the reservoir's leaky update of the committed one. Subclasses add the
    readout (``_readout``) and its learning step (``_fit``).
    """

    def _init_reservoir(self, reservoir: Reservoir, n_in: int, n_out: int) -> None:
        self.reservoir = reservoir
        self.n_features = int(n_in)
        self.n_outputs = int(n_out)
        self.state = np.zeros(reservoir.n_units)
        self.n_seen = 0
        self._pending_u: np.ndarray | None = None
        self._pending_state: np.ndarray | None = None

    def _next(self, u: np.ndarray) -> np.ndarray:
        return self.reservoir.next_state(self.state, u)


#: ``readout`` choices of :class:`ESN`
READOUTS = ("tanh", "linear")
#: with the tanh readout, targets are clipped to this magnitude before ``arctanh`` (arctanh(0.999) = 3.8)
TANH_TARGET_BOUND = 0.999


class ESN(ReservoirModel):
    """Leaky echo state network with a recursive least-squares readout on ``[s; 1]`` (module docstring).

    ``n_in``: input size (``u = [x, m]``), ``n_out``: target size, ``n_units``: reservoir size (paper 002
    varies it over its five ESNs without giving the sizes), ``leak_rate`` in (0, 1], ``forgetting`` in (0, 1]
    for the readout,
    ``initial_cov``: the readout's initial covariance ``P0 = initial_cov I`` (ridge regulariser
    ``1 / initial_cov``), ``readout``: ``"tanh"`` (Jaeger's output unit, default) or ``"linear"``.
    """

    def __init__(self, n_in: int, n_out: int, n_units: int = 100, *, spectral_radius: float = 0.9,
                 connectivity: float = 0.1, input_scaling: float = 1.0, bias_scaling: float = 0.2,
                 leak_rate: float = 1.0, forgetting: float = 1.0, initial_cov: float = 1e3, readout: str = "tanh",
                 seed: int | np.random.Generator = 0, reservoir: Reservoir | None = None):
        if readout not in READOUTS:
            raise ValueError(f"ESN: readout must be one of {', '.join(READOUTS)}, got {readout!r}")
        if int(n_out) < 1:
            raise ValueError(f"ESN: n_out must be >= 1, got {n_out!r}")
        if not 0.0 < float(forgetting) <= 1.0:
            raise ValueError(f"ESN: forgetting must be in (0, 1], got {forgetting!r}")
        if not float(initial_cov) > 0.0:
            raise ValueError(f"ESN: initial_cov must be > 0, got {initial_cov!r}")
        if reservoir is None:
            reservoir = Reservoir(n_in, n_units, spectral_radius=spectral_radius, connectivity=connectivity,
                                  input_scaling=input_scaling, bias_scaling=bias_scaling, leak_rate=leak_rate,
                                  seed=seed, owner="ESN")
        elif reservoir.W_in.shape[1] != int(n_in):
            raise ValueError(f"ESN: the reservoir takes {reservoir.W_in.shape[1]} inputs, n_in is {n_in}")
        self._init_reservoir(reservoir, n_in, n_out)
        self.forgetting = float(forgetting)
        self.initial_cov = float(initial_cov)
        self.readout = str(readout)
        n = reservoir.n_units
        self.W_out = np.zeros((n + 1, self.n_outputs))  # [s; 1] -> y, as columns per output
        self.cov = np.eye(n + 1) * self.initial_cov

    def _readout(self, s: np.ndarray) -> np.ndarray:
        z = s @ self.W_out[:-1] + self.W_out[-1]
        return np.tanh(z) if self.readout == "tanh" else z

    def target(self, y: np.ndarray) -> np.ndarray:
        """What the readout's least squares fits for the target ``y``: ``arctanh`` of the clipped ``y``
        (tanh readout) or ``y``."""
        if self.readout == "tanh":
            return np.arctanh(np.clip(y, -TANH_TARGET_BOUND, TANH_TARGET_BOUND))
        return y

    def _fit(self, s: np.ndarray, y: np.ndarray) -> None:
        phi = np.append(s, 1.0)[None, :]
        self.W_out, self.cov = rls_update(self.W_out, self.cov, phi, self.target(y)[None, :], self.forgetting)
