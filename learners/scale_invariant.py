"""Scale-invariant batch loss between a streaming grasp and a dictionary of reference grasps.

Eq. (1) of the OEW paper (``shared/seeds/001``, section II-A): for a batch of ``M`` samples
``x_s`` (one pressure vector per sample) and the ``M`` samples ``y_{s,k}`` of reference ``k`` at
the same indices,

    l_t(k) = min_alpha sum_s ||x_s - alpha y_{s,k}||^2
           = sum_s ||x_s||^2 - (sum_s <x_s, y_{s,k}>)^2 / sum_s ||y_{s,k}||^2 .

The minimiser is ``alpha* = sum <x, y> / sum ||y||^2``; the loss is zero when the batch is a
positive (or any) multiple of the reference over the batch, so a person who grips harder or softer
than the reference's individual is not penalised for it. The right-hand side of eq. (1) is used (one
matrix-vector product per round; the reference energies can be computed once per dictionary); where
it is below ``1e-6 sum ||x||^2`` it has lost digits to cancellation and those references are
recomputed as ``sum ||x - alpha* y||^2``, its exact equal. Where a reference is zero over the whole
batch (no contact), every alpha gives the same value ``sum ||x||^2``, which is the loss.

The paper bounds the loss by one by dividing the loss vector by its infinity norm in every round
(end of section II-A); :func:`normalised_object_loss` does that after combining the references of
each object.

Example: a batch that is twice reference 0 has zero loss against it.

>>> import numpy as np
>>> y = np.array([[[1.0, 2.0], [2.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]]])   # 2 references, M=2, C=2
>>> x = 2.0 * y[0]
>>> np.round(scale_invariant_loss(x, y), 12)
array([ 0., 32.])
>>> normalised_object_loss(x, y, np.array([0, 1]), 2)
array([0., 1.])
"""

from __future__ import annotations

import numpy as np

__all__ = ["scale_invariant_loss", "optimal_scale", "combine_by_object", "normalise_inf", "normalised_object_loss"]


def optimal_scale(batch: np.ndarray, references: np.ndarray) -> np.ndarray:
    """The minimising scale ``alpha*`` of eq. (1) per reference, shape ``(N,)``.

    ``batch`` is ``(M, C)``, ``references`` ``(N, M, C)``. A reference that is zero over the batch
    gets ``alpha* = 0`` (any value is a minimiser there).
    """
    sxy = np.einsum("mc,nmc->n", batch, references)
    syy = np.einsum("nmc,nmc->n", references, references)
    alpha = np.zeros_like(sxy)
    np.divide(sxy, syy, out=alpha, where=syy > 0.0)
    return alpha


#: below this fraction of the batch energy the closed form is recomputed from the residual
_CANCELLATION_FRACTION = 1e-6


def scale_invariant_loss(batch: np.ndarray, references: np.ndarray,
                         reference_energy: np.ndarray | None = None) -> np.ndarray:
    """Unnormalised eq. (1) loss of one batch against every reference, shape ``(N,)``.

    ``batch``: ``(M, C)`` samples of the unknown grasp in round t (C taxels or pads).
    ``references``: ``(N, M, C)`` the samples of each of N dictionary entries at the same indices.
    ``reference_energy``: optional ``(N,)`` precomputed ``sum_s ||y_{s,k}||^2`` over the batch.
    The minimum is over all real alpha, as in eq. (1); for pressures (non-negative) the minimiser is
    non-negative anyway. Cost O(N M C), the paper's O(MK) per round.
    """
    n = references.shape[0]
    flat = references.reshape(n, -1)
    sxx = float(np.dot(batch.ravel(), batch.ravel()))
    sxy = flat @ batch.ravel()
    syy = np.einsum("nj,nj->n", flat, flat) if reference_energy is None else reference_energy
    explained = np.zeros(n)
    np.divide(sxy * sxy, syy, out=explained, where=syy > 0.0)
    loss = sxx - explained
    close = np.flatnonzero(loss <= _CANCELLATION_FRACTION * sxx)
    if close.size:
        alpha = np.zeros(close.size)
        np.divide(sxy[close], syy[close], out=alpha, where=syy[close] > 0.0)
        residual = batch[None, :, :] - alpha[:, None, None] * references[close]
        loss[close] = np.einsum("nmc,nmc->n", residual, residual)
    return loss


def combine_by_object(entry_loss: np.ndarray, entry_object: np.ndarray, n_objects: int,
                      how: str = "min") -> np.ndarray:
    """Combine per-reference losses ``(N,)`` into per-object losses ``(K,)``.

    ``entry_object[n]`` is the object index (0..K-1) of reference ``n``. ``how="min"`` takes the
    best-matching individual of each object (the unknown is compared with the reference grasp it
    resembles most); ``how="mean"`` averages over the object's references. An object without any
    reference raises ``ValueError``.
    """
    if how == "min":
        out = np.full(n_objects, np.inf)
        np.minimum.at(out, entry_object, entry_loss)
    elif how == "mean":
        total = np.zeros(n_objects)
        np.add.at(total, entry_object, entry_loss)
        count = np.bincount(entry_object, minlength=n_objects)
        out = np.full(n_objects, np.inf)
        np.divide(total, count, out=out, where=count > 0)
    else:
        raise ValueError(f"combine_by_object: how must be 'min' or 'mean', got {how!r}")
    if not np.all(np.isfinite(out)):
        missing = np.flatnonzero(~np.isfinite(out)).tolist()
        raise ValueError(f"combine_by_object: object index(es) {missing} have no reference entry")
    return out


def normalise_inf(loss: np.ndarray) -> np.ndarray:
    """``loss / ||loss||_inf`` (end of section II-A), so every round's loss lies in [0, 1].

    An all-zero loss (the batch matches every object perfectly, e.g. no contact anywhere) stays
    zero: such a round carries no information and must not move the belief.
    """
    peak = float(np.max(np.abs(loss))) if loss.size else 0.0
    if peak == 0.0:
        return np.zeros_like(loss)
    return loss / peak


def normalised_object_loss(batch: np.ndarray, references: np.ndarray, entry_object: np.ndarray,
                           n_objects: int, how: str = "min") -> np.ndarray:
    """Eq. (1) against every reference, combined per object, then divided by its infinity norm, ``(K,)``."""
    return normalise_inf(combine_by_object(scale_invariant_loss(batch, references), entry_object, n_objects, how))
