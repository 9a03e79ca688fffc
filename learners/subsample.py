"""Euclidean (selective) subsampling of a training set (section 1.4.3 of Fumagalli et al.).

The distance between two samples is the Euclidean distance in the standardised input space,
``D(x_i, x_j) = sqrt((x_i - x_j)^T Sigma^-1 (x_i - x_j))`` with ``Sigma`` the diagonal matrix of the
per-dimension variances of the whole set. Walking a random permutation of the set, a sample joins the
subset ``E_t`` only when its distance to every sample already in ``E_t`` is at least ``t``. To compare
with random subsets of the same size, :func:`euclidean_subset_of_size` searches ``t`` by bisection.

The greedy walk is exact and vectorised: each accepted sample removes every undecided sample closer
than ``t``, by brute-force distances while that removes a large share of them (large ``t``) and by
k-d tree radius queries once the balls are small, so the Python loop runs over accepted samples only.

>>> import numpy as np
>>> x = np.array([[0.0], [0.1], [1.0], [1.05], [2.0]])
>>> idx = euclidean_subset(x, 0.5, standardise=False, order=np.arange(5))
>>> idx.tolist()
[0, 2, 4]
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .base import as_generator, check_array

__all__ = ["standardise_inputs", "euclidean_subset", "euclidean_subset_of_size", "min_pairwise_distance"]


def standardise_inputs(x: np.ndarray) -> np.ndarray:
    """Divide each input dimension by its standard deviation over the set (``Sigma^-1/2 x``).

    A dimension with zero variance carries no distance and is left unscaled (it is constant anyway).
    """
    arr = check_array(x, "x", ndim=2, owner="euclidean_subset")
    std = arr.std(axis=0)
    return arr / np.where(std > 0.0, std, 1.0)


#: the walk switches from brute-force distances to k-d tree radius queries once an accepted sample
#: removes fewer than 1/SWITCH_RATIO of the samples still undecided (balls small compared with the rest)
SWITCH_RATIO = 16


def _greedy(points: np.ndarray, tree: cKDTree, threshold: float, order: np.ndarray) -> np.ndarray:
    if threshold <= 0.0:
        return order.copy()
    t2 = threshold * threshold
    accepted: list[int] = []
    # phase 1: while each acceptance removes a large share of the undecided samples (large t, high
    # dimension), distances to the undecided samples only are cheapest; the array shrinks fast
    alive = order.copy()
    pts = points[alive]
    while len(alive):
        accepted.append(int(alive[0]))
        # the paper keeps a sample when min D >= t, so only strictly closer ones are removed
        keep = np.sum((pts[1:] - pts[0]) ** 2, axis=1) >= t2
        n_removed = len(keep) - int(np.count_nonzero(keep))
        alive, pts = alive[1:][keep], pts[1:][keep]
        if n_removed * SWITCH_RATIO < len(alive):
            break
    if not len(alive):
        return np.asarray(accepted, dtype=np.intp)
    # phase 2: small balls: radius queries touch only the neighbours of each accepted sample
    removed = np.ones(len(points), dtype=bool)
    removed[alive] = False
    for i in alive:
        if removed[i]:
            continue
        accepted.append(int(i))
        near = np.asarray(tree.query_ball_point(points[i], threshold), dtype=np.intp)
        if near.size:
            close = np.sum((points[near] - points[i]) ** 2, axis=1) < t2
            removed[near[close]] = True
    return np.asarray(accepted, dtype=np.intp)


def _prepare(x: np.ndarray, standardise: bool, order: np.ndarray | None,
             seed: int | np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
    points = standardise_inputs(x) if standardise else check_array(x, "x", ndim=2, owner="euclidean_subset")
    n = len(points)
    if order is None:
        order = as_generator(seed).permutation(n)
    else:
        order = np.asarray(order, dtype=np.intp)
        if order.shape != (n,) or not np.array_equal(np.sort(order), np.arange(n)):
            raise ValueError(f"euclidean_subset: order must be a permutation of range({n})")
    return points, order


def euclidean_subset(x: np.ndarray, threshold: float, *, standardise: bool = True,
                     order: np.ndarray | None = None,
                     seed: int | np.random.Generator | None = None) -> np.ndarray:
    """Indices of the Euclidean subset ``E_t`` of the rows of ``x``, in the order they were accepted.

    ``threshold`` is ``t`` in standardised units (dimensionless; raw units when ``standardise`` is
    False). The walk order is ``order`` when given, otherwise a permutation drawn from ``seed``.
    Every pair of returned samples is at least ``threshold`` apart; ``threshold = 0`` keeps every sample.
    """
    if not np.isfinite(threshold) or threshold < 0.0:
        raise ValueError(f"euclidean_subset: threshold must be a finite number >= 0, got {threshold!r}")
    points, order = _prepare(x, standardise, order, seed)
    return _greedy(points, cKDTree(points), float(threshold), order)


def euclidean_subset_of_size(x: np.ndarray, size: int, *, standardise: bool = True,
                             order: np.ndarray | None = None,
                             seed: int | np.random.Generator | None = None,
                             rel_tol: float = 0.01, max_iter: int = 60) -> tuple[np.ndarray, float]:
    """A Euclidean subset of exactly ``size`` samples and its threshold ``t``, found by a bracketed search.

    The subset size falls (not always strictly) as ``t`` grows, roughly as ``t^-d`` in ``d``
    dimensions. The search keeps a bracket ``t_lo < t_hi`` with ``|E_t_lo| >= size > |E_t_hi|`` and
    proposes the next ``t`` by interpolating ``log t`` against ``log |E_t|`` (a handful of greedy passes
    instead of the few dozen of plain bisection), falling back to bisection when the interpolation
    lands near the bracket ends. It stops when ``size <= |E_t| <= (1 + rel_tol) size`` or the bracket
    is as narrow as floating point allows, and returns the first ``size`` samples accepted at that
    ``t``: the Euclidean subset of the walk cut short just after its ``size``-th acceptance. Its
    samples are pairwise at least ``t`` apart, so the returned ``t`` is a true lower bound on every
    pairwise distance. ``rel_tol = 0`` searches for a threshold that gives ``size`` exactly (the size
    curve is a staircase near the target, so this can take several times as many greedy passes;
    the default 1 % leaves at most 1 % of the walk's tail unvisited).
    """
    if not rel_tol >= 0.0:
        raise ValueError(f"euclidean_subset_of_size: rel_tol must be >= 0, got {rel_tol!r}")
    points, order = _prepare(x, standardise, order, seed)
    n = len(points)
    size = int(size)
    if not 1 <= size <= n:
        raise ValueError(f"euclidean_subset_of_size: size must be in [1, {n}], got {size}")
    tree = cKDTree(points)
    if size == n:
        return _greedy(points, tree, 0.0, order), 0.0
    # a threshold above the bounding-box diagonal admits only the first sample
    t_hi = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) * (1.0 + 1e-9) + 1e-12
    n_hi = 1
    t_lo, n_lo = 0.0, n
    best_lo = None
    for _ in range(max_iter):
        t_mid = 0.5 * (t_lo + t_hi)
        if t_lo > 0.0 and n_lo > n_hi:
            # log-log interpolation of the size curve between the bracket ends
            frac = (np.log(n_lo) - np.log(size)) / (np.log(n_lo) - np.log(n_hi))
            t_int = float(np.exp(np.log(t_lo) + frac * (np.log(t_hi) - np.log(t_lo))))
            width = t_hi - t_lo
            if t_lo + 0.05 * width < t_int < t_hi - 0.05 * width:
                t_mid = t_int
        if not t_lo < t_mid < t_hi:
            break
        subset = _greedy(points, tree, t_mid, order)
        if size <= len(subset) <= size * (1.0 + rel_tol):
            return subset[:size], t_mid
        if len(subset) > size:
            t_lo, n_lo, best_lo = t_mid, len(subset), subset
        else:
            t_hi, n_hi = t_mid, len(subset)
    if best_lo is None:
        best_lo = _greedy(points, tree, t_lo, order)
    return best_lo[:size], t_lo


def min_pairwise_distance(x: np.ndarray, *, standardise_by: np.ndarray | None = None) -> float:
    """Smallest distance between two distinct rows of ``x`` (after dividing by ``standardise_by``).

    A k-d tree nearest-neighbour query, so it is cheap enough to verify a subset of thousands.
    """
    arr = check_array(x, "x", ndim=2, owner="min_pairwise_distance")
    if standardise_by is not None:
        scale = np.asarray(standardise_by, dtype=np.float64)
        arr = arr / np.where(scale > 0.0, scale, 1.0)
    if len(arr) < 2:
        return float("inf")
    dist, _ = cKDTree(arr).query(arr, k=2)
    return float(dist[:, 1].min())
