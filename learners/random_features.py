"""Random hidden layers whose inner products approximate a cue's kernel (OM-ELM paper, eq 6 and Section 3.4).

The primal solution of a kernel ELM, ``B = (I/C + H^T H)^-1 H^T Y`` (eq 7), needs L hidden neurons
``G(a_k, b_k, x)`` whose parameters "can be randomly produced as long as it obeys a certain continuous
probability distribution" (Section 3, after eq 6). For the switch from the dual (eq 9, kernel K) to the
primal (Section 3.4) to keep the same classifier, ``H H^T`` must approximate ``K``. These maps draw such
neurons, for every x and not only on the span of samples seen so far:

* RBF ``exp(-gamma ||x - x'||^2)``: random Fourier features ``h_k(x) = sqrt(2/L) cos(a_k . x + b_k)``,
  ``a_k ~ N(0, 2 gamma I)``, ``b_k ~ U(0, 2 pi)`` (Rahimi and Recht 2007); ``E[h(x) . h(x')] = k(x, x')``
  with a Monte Carlo error of order ``1/sqrt(L)``.
* Exponential chi-square ``exp(-gamma chi2(x, x'))``: ``chi2(x, x') = ||psi(x) - psi(x')||^2`` for the
  explicit feature map ``psi`` of the additive chi-square kernel ``sum_i 2 x_i x'_i / (x_i + x'_i)``
  (Vedaldi and Zisserman 2012: the kernel is ``sqrt(x x') sech(log(x/x') / 2)``, whose spectrum
  ``sech(pi w)`` is sampled at ``n_terms`` multiples of ``period``), then random Fourier features of
  ``exp(-gamma ||psi - psi'||^2)`` on top. With the defaults (4 terms, period 0.5; 9 features per bin)
  ``psi`` reproduces chi2 on 16-108-bin histograms within a median 0.1-0.4 % (largest error 1e-2), far below
  the 1/sqrt(L) of the random part.
* Linear: the input itself when L >= dim (exact), else a Gaussian projection scaled by ``1/sqrt(L)``.
* Cosine-normalised kernels: the base kernel's map, each ``h(x)`` scaled to unit length.

``feature_map(kernel, dim, n_features, rng)`` returns None for a kernel with no known map; the kernel
ELM then falls back to Nystroem neurons on stored samples (see :mod:`learners.kelm`).

>>> import numpy as np
>>> from learners.kernels import RBFKernel
>>> rng = np.random.default_rng(0)
>>> X = rng.normal(size=(50, 3))
>>> h = feature_map(RBFKernel(0.5), 3, 20000, rng=1)
>>> bool(np.abs(h(X) @ h(X).T - RBFKernel(0.5)(X, X)).max() < 0.05)
True
"""

from __future__ import annotations

import time

import numpy as np

from .base import as_generator
from .kernels import ExpChi2Kernel, Kernel, LinearKernel, NormalizedKernel, RBFKernel, consecutive_runs

__all__ = ["FeatureMap", "RandomFourierFeatures", "AdditiveChi2Map", "StackedFeatureMaps", "feature_map"]


class FeatureMap:
    """``h(x)`` for one sample (shape (n_out,)) or for the rows of a matrix (shape (n, n_out))."""

    n_out: int

    def __call__(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - protocol
        raise NotImplementedError


class RandomFourierFeatures(FeatureMap):
    """``sqrt(2/L) cos(x A + b)`` with ``A ~ N(0, 2 gamma)`` (dim x L) and ``b ~ U(0, 2 pi)``: ``h . h'`` is an
    unbiased estimate of ``exp(-gamma ||x - x'||^2)``. ``pre``: a fixed map applied to x first."""

    def __init__(self, dim: int, n_features: int, gamma: float, rng, pre: FeatureMap | None = None):
        rng = as_generator(rng)
        self.pre = pre
        d_in = pre.n_out if pre is not None else int(dim)
        self.n_out = int(n_features)
        self.A = rng.normal(0.0, np.sqrt(2.0 * gamma), size=(d_in, self.n_out))
        self.b = rng.uniform(0.0, 2.0 * np.pi, size=self.n_out)
        self.scale = np.sqrt(2.0 / self.n_out)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.project(self.pre(X) if self.pre is not None else X)

    def project(self, Z: np.ndarray) -> np.ndarray:
        """The neurons' outputs for inputs already passed through ``pre``."""
        Z = Z @ self.A
        Z += self.b
        np.cos(Z, out=Z)
        Z *= self.scale
        return Z


class AdditiveChi2Map(FeatureMap):
    """Explicit map of ``sum_i 2 x_i y_i / (x_i + y_i)`` on non-negative x (Vedaldi and Zisserman 2012).

    Per bin value x > 0: ``sqrt(x w_0)`` and, for j = 1..n_terms, ``sqrt(x w_j)`` times ``cos`` and ``sin`` of
    ``j period log x``, with ``w_0 = period`` and ``w_j = 2 period sech(pi j period)``; an empty bin maps to
    zeros. ``||psi(x)||^2 = sum(x) sum_j w_j``, with ``sum_j w_j`` = 1.0065 at the defaults, so
    ``||psi(x) - psi(y)||^2`` approximates the chi-square distance of :mod:`learners.kernels`.
    """

    def __init__(self, dim: int, n_terms: int = 4, period: float = 0.5):
        self.dim = int(dim)
        self.n_terms = int(n_terms)
        self.period = float(period)
        self.n_out = self.dim * (2 * self.n_terms + 1)
        j = np.arange(1, self.n_terms + 1)
        self._freq = j * self.period
        self._root0 = np.sqrt(self.period)
        self._amp = np.sqrt(2.0 * self.period / np.cosh(np.pi * self._freq))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        one = X.ndim == 1
        X2 = X[None, :] if one else X
        lowest = X2.min() if X2.size else 0.0
        if lowest < 0:
            raise ValueError("AdditiveChi2Map: histogram values must be non-negative")
        n = X2.shape[0]
        width = 2 * self.n_terms + 1
        out = np.empty((n, self.dim, width))
        # the same elementwise operations in the same order whatever the path, so one sample and a
        # matrix of them map bit for bit alike; the temporaries of one sample are kept between calls
        # the temporaries are term-major, (n_terms, n, dim), so every inner loop runs over the bins
        phase, trig, amp = self._buffers(n)
        root = np.sqrt(X2)
        log_x = np.log(X2) if lowest > 0 else np.log(np.where(X2 > 0, X2, 1.0))
        np.multiply(self._freq[:, None, None], log_x, out=phase)
        np.multiply(root, self._root0, out=out[:, :, 0])
        np.multiply(self._amp[:, None, None], root, out=amp)
        np.cos(phase, out=trig)
        np.multiply(amp, trig, out=out[:, :, 1::2].transpose(2, 0, 1))
        np.sin(phase, out=trig)
        np.multiply(amp, trig, out=out[:, :, 2::2].transpose(2, 0, 1))
        out = out.reshape(n, self.n_out)
        return out[0] if one else out

    def _buffers(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape = (self.n_terms, n, self.dim)
        if n != 1:
            return np.empty(shape), np.empty(shape), np.empty(shape)
        buf = getattr(self, "_one", None)
        if buf is None:
            buf = self._one = (np.empty(shape), np.empty(shape), np.empty(shape))
        return buf


class _Identity(FeatureMap):
    def __init__(self, dim: int):
        self.n_out = int(dim)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return np.array(X, dtype=np.float64)


class _GaussianProjection(FeatureMap):
    def __init__(self, dim: int, n_features: int, rng):
        self.n_out = int(n_features)
        self.A = as_generator(rng).normal(size=(int(dim), self.n_out)) / np.sqrt(self.n_out)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(X, dtype=np.float64) @ self.A


class _UnitLength(FeatureMap):
    def __init__(self, base: FeatureMap):
        self.base = base
        self.n_out = base.n_out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        H = self.base(X)
        norm = np.linalg.norm(H, axis=-1, keepdims=True)
        return np.divide(H, norm, out=np.zeros_like(H), where=norm > 0)


def feature_map(kernel: Kernel, dim: int, n_features: int, rng) -> FeatureMap | None:
    """Random hidden neurons for ``kernel`` on ``dim``-long inputs (see the module docstring); None if unknown."""
    n_features = int(n_features)
    if n_features < 1:
        raise ValueError(f"feature_map: n_features must be a positive integer, got {n_features!r}")
    if type(kernel) is RBFKernel:
        return RandomFourierFeatures(dim, n_features, kernel.gamma, rng)
    if type(kernel) is ExpChi2Kernel:
        return RandomFourierFeatures(dim, n_features, kernel.gamma, rng, pre=AdditiveChi2Map(dim))
    if type(kernel) is LinearKernel:
        return _Identity(dim) if n_features >= dim else _GaussianProjection(dim, n_features, rng)
    if type(kernel) is NormalizedKernel:
        base = feature_map(kernel.base, dim, n_features, rng)
        return None if base is None else _UnitLength(base)
    return None


class StackedFeatureMaps:
    """Every cue's hidden output ``h_j(x_j)`` from one concatenated sample, for learners whose cues all have maps.

    Consecutive cues whose maps are random Fourier features on additive chi-square maps of the same
    settings (the histogram cues) get their ``psi`` in one elementwise pass over their joined bins; each
    cue's projection then reads its own contiguous part. The outputs of the latest sample are kept, so
    predicting and then learning it maps it once. ``kernel_time_s`` accumulates the time spent in
    :meth:`rows` (starting from ``kernel_time_s``, e.g. that of the kernel rows it replaces).
    """

    def __init__(self, maps: list, cue_dims: list[int], kernel_time_s: float = 0.0):
        self.kernel_time_s = float(kernel_time_s)
        self.maps = list(maps)
        self.bounds = np.cumsum([0, *[int(d) for d in cue_dims]])
        b = [int(v) for v in self.bounds]
        keys = [self._chi2_key(m) for m in self.maps]
        self._runs = [(lo, hi, AdditiveChi2Map(b[hi] - b[lo], *keys[lo])) for lo, hi in consecutive_runs(keys)]
        self._in_run = {c for lo, hi, _ in self._runs for c in range(lo, hi)}
        # the slices of a sample each run's joined map reads, and of its output each cue's projection reads
        self._run_parts = [(slice(b[lo], b[hi]), joined, [(j, slice((b[j] - b[lo]) * (2 * joined.n_terms + 1),
                                                                    (b[j + 1] - b[lo]) * (2 * joined.n_terms + 1)))
                                                          for j in range(lo, hi)])
                           for lo, hi, joined in self._runs]
        self._alone = [(j, slice(b[j], b[j + 1])) for j in range(len(self.maps)) if j not in self._in_run]
        # when every cue's neurons are random Fourier features of one width (those outside a run taking the
        # cue itself), the offsets, cosines and scales of all cues are applied at once: the same elementwise
        # operations on the same numbers as RandomFourierFeatures.project cue by cue
        same = (all(type(m) is RandomFourierFeatures for m in self.maps)
                and len({(m.n_out, m.scale) for m in self.maps}) == 1
                and all(self.maps[j].pre is None for j, _ in self._alone))
        self._offsets = np.vstack([m.b for m in self.maps]) if same else None
        self._memo: tuple | None = None

    @staticmethod
    def _chi2_key(m) -> tuple | None:
        if isinstance(m, RandomFourierFeatures) and isinstance(m.pre, AdditiveChi2Map):
            return (m.pre.n_terms, m.pre.period)
        return None

    def rows(self, x: np.ndarray) -> list[np.ndarray]:
        """``[h_j(x_j) for every cue j]`` (the interface of :class:`learners.kernels.StackedSupportStore`)."""
        key = x.tobytes()
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        t0 = time.perf_counter()
        maps = self.maps
        if self._offsets is not None:
            Z = np.empty(self._offsets.shape)
            for part, joined, cues in self._run_parts:
                psi = joined(x[part])
                for j, cut in cues:
                    np.matmul(psi[cut], maps[j].A, out=Z[j])
            for j, part in self._alone:
                np.matmul(x[part], maps[j].A, out=Z[j])
            Z += self._offsets
            np.cos(Z, out=Z)
            Z *= maps[0].scale
            out = list(Z)
        else:
            out = [None] * len(maps)
            for part, joined, cues in self._run_parts:
                psi = joined(x[part])
                for j, cut in cues:
                    out[j] = maps[j].project(psi[cut])
            for j, part in self._alone:
                out[j] = maps[j](x[part])
        self._memo = (key, out)
        self.kernel_time_s += time.perf_counter() - t0
        return out
