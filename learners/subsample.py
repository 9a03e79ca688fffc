"""Euclidean (selective) subsampling of a training set (section 1.4.3 of Fumagalli et al.).

The distance between two samples is the Euclidean distance in the standardised input space,
``D(x_i, x_j) = sqrt((x_i - x_j)^T Sigma^-1 (x_i - x_j))`` with ``Sigma`` the diagonal matrix of the
per-dimension variances of the whole set. Walking a random permutation of the set, a sample joins the
subset ``E_t`` only when its distance to every sample already in ``E_t`` is at least ``t``. To compare
with random subsets of the same size, :func:`euclidean_subset_of_size` searches ``t`` by bisection.

The greedy walk is exact and uses a k-d tree: each accepted sample removes all later samples within
distance ``t`` (a radius query), so the Python loop runs over accepted samples only.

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


def _greedy(points: np.ndarray, tree: cKDTree, threshold: float, order: np.ndarray) -> np.ndarray:
    removed = np.zeros(len(points), dtype=bool)
    accepted: list[int] = []
    for i in order:
        if removed[i]:
            continue
        accepted.append(int(i))
        if threshold > 0.0:
            near = np.asarray(tree.query_ball_point(points[i], threshold), dtype=np.intp)
            if near.size:
                # the paper keeps a sample when min D >= t, so only strictly closer ones are removed
                dist = np.sqrt(np.sum((points[near] - points[i]) ** 2, axis=1))
                removed[near[dist < threshold]] = True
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
                             max_iter: int = 60) -> tuple[np.ndarray, float]:
    """A Euclidean subset of exactly ``size`` samples and its threshold ``t``, found by bisection on ``t``.

    The subset size falls (not always strictly) as ``t`` grows. Bisection keeps a bracket
    ``t_lo < t_hi`` with ``|E_t_lo| >= size > |E_t_hi|`` and stops when ``|E_t| == size`` or the bracket
    is as narrow as floating point allows. When no threshold gives ``size`` exactly (the size jumps
    past it), the first ``size`` samples accepted at ``t_lo`` are returned: they are still pairwise at
    least ``t_lo`` apart, so the returned ``t`` is a true lower bound on every pairwise distance.
    """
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
    t_lo = 0.0
    best_lo = _greedy(points, tree, t_lo, order)
    for _ in range(max_iter):
        t_mid = 0.5 * (t_lo + t_hi)
        if not t_lo < t_mid < t_hi:
            break
        subset = _greedy(points, tree, t_mid, order)
        if len(subset) == size:
            return subset, t_mid
        if len(subset) > size:
            t_lo, best_lo = t_mid, subset
        else:
            t_hi = t_mid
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
