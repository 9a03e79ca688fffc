"""Kernels for the online multi-kernel classifiers, and the cache that keeps kernel rows of stored samples.

Kernels follow Section 3 of the OM-ELM paper (Advancing the incremental fusion of robotic sensory features
using online multi-kernel extreme learning machine): an RBF kernel ``exp(-gamma ||x - x'||^2)`` for raw
readings and geometric features, an exponential chi-square kernel ``exp(-gamma chi2(x, x'))`` for
histogram descriptors, and a linear kernel. The mistake bound of Section 3.3 assumes normalised kernels,
``k(x, x) = 1``: RBF and exponential chi-square are normalised by construction, any other kernel can be
wrapped in :class:`NormalizedKernel` (the cosine normalisation ``k(x, x') / sqrt(k(x, x) k(x', x'))``).

:class:`SupportStore` holds the samples a learner keeps (its supports) for one cue. It computes the kernel
row of a query against all stored supports in one vectorised call and remembers it, so predicting and
then learning the same sample, or adding it as a support, never evaluates a kernel pair twice.

>>> import numpy as np
>>> k = RBFKernel(gamma=0.5)
>>> float(k(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))[0, 0]) == float(np.exp(-1.0))
True
>>> store = SupportStore(k, dim=2)
>>> store.add(np.array([0.0, 0.0]))
0
>>> np.round(store.row(np.array([1.0, 0.0])), 6)
array([0.606531])
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

__all__ = [
    "Kernel",
    "RBFKernel",
    "ExpChi2Kernel",
    "LinearKernel",
    "NormalizedKernel",
    "SupportStore",
    "StackedSupportStore",
    "check_cue_dims",
    "consecutive_runs",
    "split_cues",
    "median_gamma",
]

# Histogram bins where both values are zero contribute 0/0 to chi2; they are defined as 0 (the usual
# convention for chi2 on histograms). Values below this count as an empty bin.
_CHI2_EMPTY = 1e-300
# Rows of a chi-square cross evaluation processed at once, to bound the (n, m, d) temporary to ~32 MB.
_CHI2_CHUNK_ELEMENTS = 4_000_000


def _as_2d(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return a[None, :] if a.ndim == 1 else a


class Kernel:
    """A positive semi-definite kernel. ``kernel(A, B)`` gives the (n, m) matrix for rows of ``A`` and ``B``."""

    #: True when k(x, x) = 1 for every x (the assumption of the mistake bound, Section 3.3)
    normalized: bool = False
    #: True when k(x, x) is exactly 1.0 for every x, so callers may skip evaluating it
    unit_diagonal: bool = False

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:  # pragma: no cover - protocol
        raise NotImplementedError

    def diag(self, A: np.ndarray) -> np.ndarray:
        """k(a, a) for every row ``a`` of ``A``."""
        A = _as_2d(A)
        return np.array([self(a[None, :], a[None, :])[0, 0] for a in A])

    def prepare(self, S: np.ndarray) -> np.ndarray | None:
        """Per-row quantities of stored supports that :meth:`row` can reuse (None: nothing to keep)."""
        return None

    def row(self, x: np.ndarray, S: np.ndarray, aux: np.ndarray | None = None) -> np.ndarray:
        """k(x, s_i) for one sample ``x`` against the rows of ``S`` (already validated supports), shape (n,).

        ``aux`` is ``prepare(S)`` when the caller keeps it.
        """
        return self(x[None, :], S)[0]

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items())
        return f"{type(self).__name__}({params})"


class RBFKernel(Kernel):
    """Gaussian kernel ``exp(-gamma ||x - x'||^2)`` (Section 3, the kernel example after eq 1)."""

    normalized = True
    unit_diagonal = True

    def __init__(self, gamma: float = 1.0):
        if not np.isfinite(gamma) or gamma <= 0:
            raise ValueError(f"RBFKernel: gamma must be a positive finite number, got {gamma!r}")
        self.gamma = float(gamma)

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        A, B = _as_2d(A), _as_2d(B)
        # ||a||^2 + ||b||^2 - 2 a.b: one matrix product; rounding can make it slightly negative
        d2 = np.einsum("ij,ij->i", A, A)[:, None] + np.einsum("ij,ij->i", B, B)[None, :] - 2.0 * (A @ B.T)
        np.maximum(d2, 0.0, out=d2)
        return np.exp(-self.gamma * d2)

    def prepare(self, S: np.ndarray) -> np.ndarray:
        S = _as_2d(S)
        return np.einsum("ij,ij->i", S, S)

    def row(self, x: np.ndarray, S: np.ndarray, aux: np.ndarray | None = None) -> np.ndarray:
        sq = self.prepare(S) if aux is None else aux
        d2 = sq + float(x @ x) - 2.0 * (S @ x)
        np.maximum(d2, 0.0, out=d2)
        d2 *= -self.gamma
        return np.exp(d2, out=d2)

    def diag(self, A: np.ndarray) -> np.ndarray:
        return np.ones(_as_2d(A).shape[0])


def chi2_distance(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Chi-square distance ``sum_i (a_i - b_i)^2 / (a_i + b_i)`` between non-negative rows (0/0 := 0)."""
    A, B = _as_2d(A), _as_2d(B)
    if np.any(A < 0) or np.any(B < 0):
        raise ValueError("chi-square distance: histogram values must be non-negative")
    out = np.empty((A.shape[0], B.shape[0]))
    rows = max(1, _CHI2_CHUNK_ELEMENTS // max(1, B.shape[0] * B.shape[1]))
    for start in range(0, A.shape[0], rows):
        a = A[start:start + rows, None, :]
        s = a + B[None, :, :]
        diff = a - B[None, :, :]
        out[start:start + rows] = np.sum(diff * diff / np.maximum(s, _CHI2_EMPTY), axis=2)
    return out


class ExpChi2Kernel(Kernel):
    """Exponential chi-square kernel ``exp(-gamma chi2(x, x'))`` for histograms (Section 4.1, KTH-IDOL2)."""

    normalized = True
    unit_diagonal = True

    def __init__(self, gamma: float = 1.0):
        if not np.isfinite(gamma) or gamma <= 0:
            raise ValueError(f"ExpChi2Kernel: gamma must be a positive finite number, got {gamma!r}")
        self.gamma = float(gamma)

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return np.exp(-self.gamma * chi2_distance(A, B))

    def prepare(self, S: np.ndarray) -> np.ndarray:
        return _as_2d(S).sum(axis=1)

    def row(self, x: np.ndarray, S: np.ndarray, aux: np.ndarray | None = None) -> np.ndarray:
        # the query is checked; stored supports were checked when they were queries
        if np.any(x < 0):
            raise ValueError("ExpChi2Kernel: histogram values must be non-negative")
        num = S * x  # chi2 = sum(a) + sum(b) - 4 sum(a b / (a + b)), fewer passes than (a - b)^2 / (a + b)
        den = S + x
        np.maximum(den, _CHI2_EMPTY, out=den)
        num /= den
        sums = self.prepare(S) if aux is None else aux
        chi2 = sums + x.sum() - 4.0 * num.sum(axis=1)
        np.maximum(chi2, 0.0, out=chi2)
        chi2 *= -self.gamma
        return np.exp(chi2, out=chi2)

    def diag(self, A: np.ndarray) -> np.ndarray:
        return np.ones(_as_2d(A).shape[0])


class LinearKernel(Kernel):
    """Linear kernel ``x . x'`` (not normalised; wrap it in :class:`NormalizedKernel` for the mistake bound)."""

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return _as_2d(A) @ _as_2d(B).T

    def diag(self, A: np.ndarray) -> np.ndarray:
        A = _as_2d(A)
        return np.einsum("ij,ij->i", A, A)


class NormalizedKernel(Kernel):
    """``k(x, x') / sqrt(k(x, x) k(x', x'))``, so that k(x, x) = 1 (Section 3.3 assumes normalised kernels).

    A sample with k(x, x) = 0 (the zero vector under a linear kernel) has no direction; its normalised
    kernel with anything is defined as 0.
    """

    normalized = True

    def __init__(self, base: Kernel):
        if not isinstance(base, Kernel):
            raise ValueError(f"NormalizedKernel: base must be a Kernel, got {type(base).__name__}")
        self.base = base

    def _inv_sqrt_diag(self, A: np.ndarray) -> np.ndarray:
        d = self.base.diag(A)
        out = np.zeros_like(d)
        pos = d > 0
        out[pos] = 1.0 / np.sqrt(d[pos])
        return out

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        A, B = _as_2d(A), _as_2d(B)
        return self.base(A, B) * self._inv_sqrt_diag(A)[:, None] * self._inv_sqrt_diag(B)[None, :]

    def diag(self, A: np.ndarray) -> np.ndarray:
        return (self.base.diag(A) > 0).astype(np.float64)


class SupportStore:
    """The stored samples (supports) of one cue, with a memo of the latest query's kernel row.

    ``row(x)`` returns ``k(x, s_i)`` for every stored support ``s_i`` in one vectorised call. The row of
    the latest query is kept; asking again for the same ``x`` (predict, then learn the same sample)
    returns it, computing only the entries for supports added since. ``add(x)`` stores ``x`` and hands
    back nothing to recompute: the new support's kernel row against the earlier ones is that memo.
    Storage grows by doubling, so adding a support costs amortised O(d).
    """

    def __init__(self, kernel: Kernel, dim: int, capacity: int = 64):
        if dim <= 0:
            raise ValueError(f"SupportStore: dim must be positive, got {dim}")
        self.kernel = kernel
        self.dim = int(dim)
        self._data = np.empty((max(1, int(capacity)), self.dim))
        self._aux: np.ndarray | None = None  # kernel.prepare of the stored rows, when the kernel has any
        self.n = 0
        self._memo_key: bytes | None = None
        self._memo_row = np.empty(0)
        self.n_kernel_evaluations = 0  # kernel pairs evaluated so far (to check the cache)
        self.kernel_time_s = 0.0  # wall time spent evaluating kernel rows (time.perf_counter)

    @property
    def X(self) -> np.ndarray:
        """The stored supports, shape (n, dim) (a view: do not modify)."""
        return self._data[:self.n]

    def row(self, x: np.ndarray) -> np.ndarray:
        """Kernel values of ``x`` against all stored supports, shape (n,)."""
        key = x.tobytes()
        if key == self._memo_key and self._memo_row.shape[0] <= self.n:
            have = self._memo_row.shape[0]
            if have < self.n:
                t0 = time.perf_counter()
                extra = self.kernel.row(x, self._data[have:self.n], self._aux_of(have, self.n))
                self.kernel_time_s += time.perf_counter() - t0
                self.n_kernel_evaluations += extra.shape[0]
                self._memo_row = np.concatenate([self._memo_row, extra])
            return self._memo_row
        t0 = time.perf_counter()
        row = self.kernel.row(x, self._data[:self.n], self._aux_of(0, self.n)) if self.n else np.empty(0)
        self.kernel_time_s += time.perf_counter() - t0
        self.n_kernel_evaluations += self.n
        self._memo_key = key
        self._memo_row = row
        return row

    def _aux_of(self, start: int, stop: int) -> np.ndarray | None:
        return None if self._aux is None else self._aux[start:stop]

    def add(self, x: np.ndarray) -> int:
        """Store ``x`` as a support; returns its index."""
        if self.n == self._data.shape[0]:
            grown = np.empty((2 * self._data.shape[0], self.dim))
            grown[:self.n] = self._data[:self.n]
            self._data = grown
            if self._aux is not None:
                aux = np.empty(grown.shape[0])
                aux[:self.n] = self._aux[:self.n]
                self._aux = aux
        self._data[self.n] = x
        a = self.kernel.prepare(x[None, :])
        if a is not None:
            if self._aux is None:
                self._aux = np.empty(self._data.shape[0])
            self._aux[self.n] = a[0]
        self.n += 1
        return self.n - 1

    def keep(self, index: np.ndarray) -> None:
        """Keep only the supports at ``index`` (in that order); the memo is dropped."""
        kept = self._data[np.asarray(index, dtype=int)].copy()
        self._data = kept if kept.shape[0] else np.empty((1, self.dim))
        self.n = kept.shape[0]
        aux = self.kernel.prepare(self._data[:self.n]) if self.n else None
        self._aux = None if aux is None else np.array(aux, dtype=np.float64)
        self._memo_key = None
        self._memo_row = np.empty(0)


class StackedSupportStore:
    """The stored rows of several cues side by side, and the kernel rows of a query for all cues at once.

    For learners that keep the same number of stored rows in every cue (OM-ELM's cue ELMs all learn
    the same samples, and all hold ``L`` centres after the switch to primal): row ``i`` of the store
    holds cue ``j``'s ``i``-th stored row in cue ``j``'s columns, the layout of a concatenated sample.
    :meth:`rows` evaluates every cue's kernel row against its stored rows; consecutive exponential
    chi-square cues (the histograms) share one elementwise pass over their joined columns, which
    gives the same numbers as :meth:`ExpChi2Kernel.row` cue by cue (the same operations on the same
    values; each cue's sum is taken over its own contiguous columns). The rows of the latest query
    are kept until the store changes. ``kernel_time_s`` accumulates the time spent in :meth:`rows`.
    """

    def __init__(self, kernels: Sequence[Kernel], cue_dims: Sequence[int], capacity: int = 64):
        self.kernels = list(kernels)
        self.cue_dims = check_cue_dims(cue_dims, self.kernels, "StackedSupportStore")
        self.bounds = np.cumsum([0, *self.cue_dims])
        self.dim = int(self.bounds[-1])
        self._data = np.empty((max(1, int(capacity)), self.dim))
        self._aux = [None] * len(self.kernels)  # kernel.prepare of each cue's stored rows
        self.n = 0
        # runs of consecutive exponential chi-square cues: (first cue, last cue + 1)
        self._runs = consecutive_runs([True if type(k) is ExpChi2Kernel else None for k in self.kernels])
        self._in_run = {c for a, b in self._runs for c in range(a, b)}
        # per run: its columns, and each of its cues' index, columns in the run and columns in a sample
        b = [int(v) for v in self.bounds]
        self._run_parts = [(slice(b[lo], b[hi]), [(j, slice(b[j] - b[lo], b[j + 1] - b[lo]), slice(b[j], b[j + 1]))
                                                  for j in range(lo, hi)])
                           for lo, hi in self._runs]
        self._alone = [(j, slice(b[j], b[j + 1])) for j in range(len(self.kernels)) if j not in self._in_run]
        # the stored rows' sums of a run's cues side by side, (cues, capacity); their _aux are its rows
        self._run_aux: list[np.ndarray | None] = [None] * len(self._runs)
        self._neg_gammas = [np.array([-self.kernels[j].gamma for j in range(lo, hi)])[:, None] for lo, hi in self._runs]
        self._memo: tuple | None = None  # (query bytes, n, rows)
        self.kernel_time_s = 0.0
        self.n_kernel_evaluations = 0

    def _scratch(self, n: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        buf = getattr(self, "_buffers", None)
        if buf is None or buf[0].shape[0] < n or buf[0].shape[1] != width:
            rows = max(n, self._data.shape[0])
            buf = (np.empty((rows, width)), np.empty((rows, width)))
            self._buffers = buf
        return buf[0][:n], buf[1][:n]

    def cue(self, j: int) -> np.ndarray:
        """Cue ``j``'s stored rows, shape (n, cue_dims[j]) (a view: do not modify)."""
        return self._data[:self.n, self.bounds[j]:self.bounds[j + 1]]

    def add(self, x: np.ndarray) -> None:
        """Store the concatenated sample ``x`` (one new row in every cue)."""
        if self.n == self._data.shape[0]:
            grown = np.empty((2 * self._data.shape[0], self.dim))
            grown[:self.n] = self._data[:self.n]
            self._data = grown
        self._data[self.n] = x
        for r, (lo, hi) in enumerate(self._runs):
            run_aux = self._run_aux[r]
            if run_aux is None or run_aux.shape[1] < self._data.shape[0]:
                grown = np.empty((hi - lo, self._data.shape[0]))
                if run_aux is not None:
                    grown[:, :self.n] = run_aux[:, :self.n]
                run_aux = grown
            # linked anew every time: a restored checkpoint holds copies, not views, of the run's rows
            self._set_run_aux(r, run_aux)
        for j, k in enumerate(self.kernels):
            a = k.prepare(x[None, self.bounds[j]:self.bounds[j + 1]])
            if a is not None:
                aux = self._aux[j]
                if aux is None or aux.shape[0] < self._data.shape[0]:
                    grown = np.empty(self._data.shape[0])
                    if aux is not None:
                        grown[:self.n] = aux[:self.n]
                    self._aux[j] = aux = grown
                aux[self.n] = a[0]
        self.n += 1
        self._memo = None

    def replace(self, per_cue: Sequence[np.ndarray]) -> None:
        """Replace the contents by cue ``j``'s rows ``per_cue[j]`` (all with the same number of rows)."""
        counts = {np.asarray(rows).shape[0] for rows in per_cue}
        if len(per_cue) != len(self.kernels) or len(counts) != 1:
            raise ValueError("StackedSupportStore.replace: one array per cue, all with the same number of rows")
        n = counts.pop()
        self._data = np.empty((max(1, n), self.dim))
        for j, rows in enumerate(per_cue):
            self._data[:n, self.bounds[j]:self.bounds[j + 1]] = rows
        self.n = n
        for j, k in enumerate(self.kernels):
            a = k.prepare(self.cue(j)) if n else None
            self._aux[j] = None if a is None else np.array(a, dtype=np.float64)
        for r, (lo, hi) in enumerate(self._runs):
            self._set_run_aux(r, np.vstack(self._aux[lo:hi]) if n else None)
        self._memo = None

    def _set_run_aux(self, r: int, run_aux: np.ndarray | None) -> None:
        self._run_aux[r] = run_aux
        lo, hi = self._runs[r]
        for i, j in enumerate(range(lo, hi)):
            self._aux[j] = None if run_aux is None else run_aux[i]

    def rows(self, x: np.ndarray) -> list[np.ndarray]:
        """``[k_j(x_j, s_ij) for i]`` for every cue ``j``: F arrays of shape (n,)."""
        key = x.tobytes()
        if self._memo is not None and self._memo[0] == key and self._memo[1] == self.n:
            return self._memo[2]
        t0 = time.perf_counter()
        n = self.n
        out: list = [None] * len(self.kernels)
        if n == 0:
            out = [np.empty(0) for _ in self.kernels]
        else:
            for r, (part, cues) in enumerate(self._run_parts):
                xs = x[part]
                lowest = xs.min()
                if lowest < 0:
                    raise ValueError("ExpChi2Kernel: histogram values must be non-negative")
                S = self._data[:n, part]
                # chi2 = sum(a) + sum(b) - 4 sum(a b / (a + b)), as ExpChi2Kernel.row computes it; the
                # temporaries live in buffers kept between calls (fresh ones of this size cost page faults)
                num, den = self._scratch(n, S.shape[1])
                np.multiply(S, xs, out=num)
                np.add(S, xs, out=den)
                if not lowest > _CHI2_EMPTY:  # with every query bin positive, a + b can not be 0
                    np.maximum(den, _CHI2_EMPTY, out=den)
                num /= den
                # every cue of the run at once from here: its row of (cues, n) arrays, the same operations
                sums = np.empty((len(cues), n))
                for i, (_, in_run, _) in enumerate(cues):
                    num[:, in_run].sum(axis=1, out=sums[i])
                x_sums = np.array([x[in_x].sum() for _, _, in_x in cues])
                chi2 = self._run_aux[r][:, :n] + x_sums[:, None] - 4.0 * sums
                np.maximum(chi2, 0.0, out=chi2)
                chi2 *= self._neg_gammas[r]
                np.exp(chi2, out=chi2)
                for i, (j, _, _) in enumerate(cues):
                    out[j] = chi2[i]
            for j, part in self._alone:
                aux = None if self._aux[j] is None else self._aux[j][:n]
                out[j] = self.kernels[j].row(x[part], self._data[:n, part], aux)
        self.kernel_time_s += time.perf_counter() - t0
        self.n_kernel_evaluations += n * len(self.kernels)
        self._memo = (key, n, out)
        return out


def consecutive_runs(keys: Sequence) -> list[tuple[int, int]]:
    """``(first, last + 1)`` of every run of consecutive equal keys that are not None.

    >>> consecutive_runs([None, "a", "a", None, "b", "a", "a"])
    [(1, 3), (4, 5), (5, 7)]
    """
    runs, j = [], 0
    while j < len(keys):
        if keys[j] is None:
            j += 1
            continue
        k = j + 1
        while k < len(keys) and keys[k] == keys[j]:
            k += 1
        runs.append((j, k))
        j = k
    return runs


def check_cue_dims(cue_dims: Sequence[int], kernels: Sequence[Kernel] | None, owner: str) -> tuple[int, ...]:
    """Validate the multi-cue layout: one positive length per cue and (if given) one kernel per cue."""
    dims = tuple(int(d) for d in cue_dims)
    if not dims:
        raise ValueError(f"{owner}: cue_dims must name at least one cue")
    if any(d <= 0 for d in dims):
        raise ValueError(f"{owner}: every cue length in cue_dims must be positive, got {list(dims)}")
    if kernels is not None:
        if len(kernels) != len(dims):
            raise ValueError(f"{owner}: {len(kernels)} kernel(s) given for {len(dims)} cue(s); need one per cue")
        for j, k in enumerate(kernels):
            if not isinstance(k, Kernel):
                raise ValueError(f"{owner}: kernels[{j}] is {type(k).__name__}, not a learners.kernels.Kernel")
    return dims


def split_cues(x: np.ndarray, cue_dims: Sequence[int]) -> list[np.ndarray]:
    """The F cue slices of a concatenated sample ``x`` (views, cue j has length ``cue_dims[j]``)."""
    bounds = np.cumsum([0, *cue_dims])
    return [x[bounds[j]:bounds[j + 1]] for j in range(len(cue_dims))]


def median_gamma(X: np.ndarray, distance: str = "sqeuclidean", rng: np.random.Generator | int = 0,
                 max_pairs: int = 2000) -> float:
    """``1 / median`` of the pairwise distance over random pairs of rows: a common default kernel width.

    ``distance`` is ``"sqeuclidean"`` (for :class:`RBFKernel`) or ``"chi2"`` (for :class:`ExpChi2Kernel`).
    """
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[0] < 2:
        raise ValueError("median_gamma: X must be 2-D with at least two rows")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    i = rng.integers(0, X.shape[0], size=max_pairs)
    j = rng.integers(0, X.shape[0], size=max_pairs)
    keep = i != j
    a, b = X[i[keep]], X[j[keep]]
    if distance == "sqeuclidean":
        d = np.sum((a - b) ** 2, axis=1)
    elif distance == "chi2":
        s = a + b
        d = np.sum((a - b) ** 2 / np.maximum(s, _CHI2_EMPTY), axis=1)
    else:
        raise ValueError(f"median_gamma: distance must be 'sqeuclidean' or 'chi2', got {distance!r}")
    med = float(np.median(d[d > 0])) if np.any(d > 0) else 1.0
    return 1.0 / med
