"""Error metrics for multi-output regression (force/torque estimation).

The normalised mean squared error (NMSE) of the force-sensing comparison (section 1.4 of
Fumagalli et al., "Learning to exploit proximal force sensing") is, per output axis, the mean
squared error divided by the variance of that axis on the evaluation set; the figure of merit is
its average over the six force/torque axes. A predictor that always outputs the evaluation mean
scores exactly 1, a perfect one 0, and the value has no unit, so forces (N) and torques (N m) can be
averaged.

>>> import numpy as np
>>> y = np.array([[0.0, 10.0], [2.0, 30.0]])
>>> float(nmse(y, np.full_like(y, y.mean(axis=0))))
1.0
>>> nmse_per_axis(y, y + np.array([1.0, 0.0]))
array([1., 0.])
"""

from __future__ import annotations

import numpy as np

__all__ = ["nmse", "nmse_per_axis", "mse_per_axis"]


def _as_2d(name: str, value: np.ndarray) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"nmse: {name} must be 1-D (samples) or 2-D (samples x axes), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"nmse: {name} contains non-finite values")
    return arr


def mse_per_axis(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """Mean squared error of each output axis (columns), in the squared unit of that axis."""
    t = _as_2d("y_true", y_true)
    p = _as_2d("y_pred", y_pred)
    if t.shape != p.shape:
        raise ValueError(f"nmse: y_true has shape {t.shape} but y_pred has shape {p.shape}")
    if t.shape[0] == 0:
        raise ValueError("nmse: no samples")
    return np.mean((t - p) ** 2, axis=0)


def nmse_per_axis(y_true: np.ndarray, y_pred: np.ndarray, variance: np.ndarray | None = None) -> np.ndarray:
    """NMSE of each output axis: MSE / variance (section 1.4).

    ``variance`` defaults to the population variance (``ddof=0``) of ``y_true`` per axis, so that the
    mean predictor scores exactly 1; pass another reference (for example the training-set variance)
    to normalise differently. An axis with zero variance raises ``ValueError``: its NMSE is undefined.
    """
    mse = mse_per_axis(y_true, y_pred)
    if variance is None:
        var = np.var(_as_2d("y_true", y_true), axis=0)
    else:
        var = np.broadcast_to(np.asarray(variance, dtype=np.float64), mse.shape)
    if np.any(~np.isfinite(var)) or np.any(var <= 0.0):
        bad = np.flatnonzero(~(var > 0.0))
        raise ValueError(f"nmse: output axes {bad.tolist()} have zero (or invalid) variance; NMSE is undefined")
    return mse / var


def nmse(y_true: np.ndarray, y_pred: np.ndarray, variance: np.ndarray | None = None) -> float:
    """Average over output axes of :func:`nmse_per_axis` (the figure of merit of section 1.4)."""
    return float(np.mean(nmse_per_axis(y_true, y_pred, variance)))
