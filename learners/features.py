"""Features the recognition learners read from grasp datasets (all vectorised numpy).

Tactile (paper 000, section 4.1):

* :func:`raw_taxels`: "we concatenate the readings from the fingers and the palm": 4 pads x 3 x 8
  = 96 values per frame, in the order finger1, finger2, finger3, palm, each pad row-major.
* :func:`pad_cues`: the fingers coded separately, one cue of 24 values per finger (BDH-5).
* :class:`HMPTactileEncoder`: 1-layer hierarchical matching pursuit: 3 x 3 patches of a pad are
  sparse coded by orthogonal matching pursuit over a dictionary learned by K-SVD, and the absolute
  codes are max-pooled over a two-level spatial pyramid.

Images (paper 000 describes its 50 x 50 Kinect depth images by SIFT and local hue histograms, each over
the whole frame and over a 3 x 1 horizontal decomposition: four image cues, all of the depth image). A
depth image has hue once it is colour-coded, as depth images are shown and stored: :func:`colour_coded_depth`
maps each frame's valid depths (2nd to 98th percentile) through the jet colour map (near blue, far red), and
the hue histograms
are taken of that image. The hue histograms of the RGB frame are an extra cue the paper does not have:

* :func:`gradient_orientation_histogram`: SIFT/HOG-like histogram of gradient orientations weighted
  by gradient magnitude, with linear interpolation between orientation bins, per spatial cell,
  L2-normalised per region, clipped at 0.2 and renormalised (Lowe's SIFT normalisation).
* :func:`hue_histogram`: saturation-weighted hue histogram (hue is unstable where saturation is low,
  so weak colours weigh little), circular linear interpolation between bins, L1-normalised per region.

``regions=(3, 1)`` splits the frame into three horizontal bands (top, middle, bottom) and
concatenates the bands' descriptors in that order.

:func:`image_cues` computes the four image cues of an episode's frames. The assembly of a dataset into
per-frame samples (cue sets, paper 001's dictionary) is :mod:`agents.cues`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import as_generator

__all__ = [
    "N_PADS",
    "PAD_SHAPE",
    "raw_taxels",
    "pad_cues",
    "pad_pressure",
    "gradient_orientation_histogram",
    "hue_saturation",
    "hue_histogram",
    "jet_colormap",
    "colour_coded_depth",
    "omp",
    "ksvd",
    "HMPTactileEncoder",
    "image_cues",
]

#: a tactile frame: 4 pads (three fingers, then the palm) of 3 x 8 taxels
N_PADS = 4
PAD_SHAPE = (3, 8)


def _tactile(tactile: Any) -> np.ndarray:
    arr = np.asarray(tactile, dtype=np.float64)
    if arr.shape[-3:] != (N_PADS, *PAD_SHAPE):
        raise ValueError(f"tactile frames must end in shape (4, 3, 8) (pads x rows x columns), "
                         f"got {arr.shape}")
    return arr


def raw_taxels(tactile: Any) -> np.ndarray:
    """(..., 4, 3, 8) -> (..., 96): finger1's 24 taxels first, the palm's last, each pad row-major."""
    arr = _tactile(tactile)
    return arr.reshape(*arr.shape[:-3], N_PADS * PAD_SHAPE[0] * PAD_SHAPE[1])


def pad_cues(tactile: Any, pads: tuple[int, ...] = (0, 1, 2)) -> list[np.ndarray]:
    """One (..., 24) cue per pad in ``pads`` (default the three fingers, as for BDH-5)."""
    arr = _tactile(tactile)
    return [arr[..., p, :, :].reshape(*arr.shape[:-3], PAD_SHAPE[0] * PAD_SHAPE[1]) for p in pads]


def pad_pressure(tactile: Any) -> np.ndarray:
    """(..., 4, 3, 8) -> (..., 4): total normal force on each pad, N (the glove-like channels)."""
    return _tactile(tactile).sum(axis=(-2, -1))


# -- images ---------------------------------------------------------------------------------------
def _images(images: Any, name: str, ndim_single: int) -> tuple[np.ndarray, bool]:
    arr = np.asarray(images)
    single = arr.ndim == ndim_single
    if single:
        arr = arr[None]
    if arr.ndim != ndim_single + 1:
        raise ValueError(f"{name}: expected one image of {ndim_single} dimensions or a batch, "
                         f"got shape {arr.shape}")
    return arr, single


def _band_index(n: int, n_regions: int, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Region and cell index of each of ``n`` pixel rows (or columns): regions split the axis as
    evenly as integers allow, and cells split each region likewise."""
    pos = np.arange(n)
    region = pos * n_regions // n
    start = (np.arange(n_regions) * n + n_regions - 1) // n_regions   # first pixel of each region
    stop = np.append(start[1:], n)
    size = (stop - start)[region]
    if np.any(size < n_cells):
        raise ValueError(f"{n} pixels cannot be split into {n_regions} regions of {n_cells} cells")
    cell = (pos - start[region]) * n_cells // size
    return region, cell


def _region_normalise(hist: np.ndarray, norm: str, clip: float | None) -> np.ndarray:
    """Normalise (N, R, D) histograms per region; all-zero regions stay zero."""
    if norm == "l1":
        total = hist.sum(axis=-1, keepdims=True)
        return np.divide(hist, total, out=np.zeros_like(hist), where=total > 0)
    length = np.linalg.norm(hist, axis=-1, keepdims=True)
    out = np.divide(hist, length, out=np.zeros_like(hist), where=length > 0)
    if clip is not None:
        out = np.minimum(out, clip)
        length = np.linalg.norm(out, axis=-1, keepdims=True)
        out = np.divide(out, length, out=np.zeros_like(out), where=length > 0)
    return out


def _spatial_histogram(values: np.ndarray, weights: np.ndarray, n_bins: int, cells: tuple[int, int],
                       regions: tuple[int, int], norm: str, clip: float | None) -> np.ndarray:
    """Circular, linearly interpolated histogram of ``values`` (N, H, W) in bin units [0, n_bins),
    weighted by ``weights``, accumulated per (region, cell) and normalised per region."""
    n, h, w = values.shape
    (ry, rx), (cy, cx) = regions, cells
    row_region, row_cell = _band_index(h, ry, cy)
    col_region, col_cell = _band_index(w, rx, cx)
    region = row_region[:, None] * rx + col_region[None, :]                 # (H, W)
    cell = row_cell[:, None] * cx + col_cell[None, :]
    base = (region * (cy * cx) + cell) * n_bins                             # (H, W)
    per_image = ry * rx * cy * cx * n_bins
    lower = np.floor(values)
    frac = values - lower
    b0 = lower.astype(np.int64) % n_bins
    b1 = (b0 + 1) % n_bins
    offset = (np.arange(n) * per_image)[:, None, None] + base[None]
    size = n * per_image
    hist = np.bincount((offset + b0).ravel(), weights=(weights * (1.0 - frac)).ravel(), minlength=size)
    hist += np.bincount((offset + b1).ravel(), weights=(weights * frac).ravel(), minlength=size)
    hist = hist.reshape(n, ry * rx, cy * cx * n_bins)
    return _region_normalise(hist, norm, clip).reshape(n, per_image)


def gradient_orientation_histogram(images: Any, *, n_bins: int = 8, cells: tuple[int, int] = (4, 4),
                                   regions: tuple[int, int] = (1, 1), clip: float | None = 0.2) -> np.ndarray:
    """SIFT/HOG-like descriptor of (H, W) or (N, H, W) images (depth in m, or intensity).

    Gradients by central differences (one-sided at the border); orientation ``atan2(gy, gx)`` in image
    coordinates (x to the right, y down), signed over [0, 2 pi) as in SIFT, bin ``k`` centred on
    ``2 pi k / n_bins`` (bin 0: gradient pointing +x, i.e. a vertical edge, dark to bright to the right).
    Each pixel votes its gradient magnitude, shared linearly between the two nearest bins, into its
    cell of its region. Output (N, ry*rx*cy*cx*n_bins), regions in row-major order, each region's
    block L2-normalised, clipped at ``clip`` and renormalised (an image without gradient gives zeros).
    """
    arr, single = _images(images, "gradient_orientation_histogram", 2)
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError("gradient_orientation_histogram: images contain NaN or inf")
    gy, gx = np.gradient(arr, axis=(1, 2))
    magnitude = np.hypot(gx, gy)
    angle = np.mod(np.arctan2(gy, gx), 2.0 * np.pi)
    out = _spatial_histogram(angle * (n_bins / (2.0 * np.pi)), magnitude, n_bins, cells, regions, "l2", clip)
    return out[0] if single else out


def hue_saturation(rgb: Any) -> tuple[np.ndarray, np.ndarray]:
    """Hue in [0, 1) (0 red, 1/3 green, 2/3 blue; the HSV hexcone) and saturation (max - min) / max
    of (..., 3) uint8 or [0, 1] float RGB."""
    arr = np.asarray(rgb)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"rgb images must end in 3 channels, got shape {arr.shape}")
    x = arr.astype(np.float64) / 255.0 if arr.dtype == np.uint8 else arr.astype(np.float64)
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    hi = x.max(axis=-1)
    chroma = hi - x.min(axis=-1)
    safe = np.where(chroma > 0, chroma, 1.0)
    sector = np.where(hi == r, np.mod((g - b) / safe, 6.0),
                      np.where(hi == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0))
    hue = np.where(chroma > 0, sector / 6.0, 0.0)
    saturation = np.divide(chroma, hi, out=np.zeros_like(hi), where=hi > 0)
    return np.mod(hue, 1.0), saturation


def hue_histogram(rgb: Any, *, n_bins: int = 12, regions: tuple[int, int] = (1, 1)) -> np.ndarray:
    """Saturation-weighted hue histogram of (H, W, 3) or (N, H, W, 3) RGB images.

    Bin ``k`` is centred on hue ``k / n_bins`` (with 12 bins: red in bin 0, green in bin 4, blue in
    bin 8); each pixel votes its saturation, shared linearly between the two nearest bins (circular).
    Output (N, ry*rx*n_bins), each region's block L1-normalised (a grey region gives zeros).

    >>> red = np.zeros((4, 6, 3), np.uint8)
    >>> red[..., 0] = 255
    >>> hue_histogram(red)[:5]
    array([1., 0., 0., 0., 0.])
    >>> top_red_bottom_blue = np.concatenate([red, red[..., ::-1]])
    >>> np.flatnonzero(hue_histogram(top_red_bottom_blue, regions=(2, 1)))
    array([ 0, 20])
    """
    arr, single = _images(rgb, "hue_histogram", 3)
    hue, saturation = hue_saturation(arr)
    out = _spatial_histogram(hue * n_bins, saturation, n_bins, (1, 1), regions, "l1", None)
    return out[0] if single else out


def jet_colormap(x: Any) -> np.ndarray:
    """The jet colour map (MATLAB's, piecewise linear) of values ``x`` in [0, 1]: (..., 3) RGB in [0, 1],
    dark blue at 0, cyan, yellow, dark red at 1.

    >>> jet_colormap(np.array([0.0, 0.5, 1.0])).round(2)
    array([[0. , 0. , 0.5],
           [0.5, 1. , 0.5],
           [0.5, 0. , 0. ]])
    """
    v = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)[..., None]
    centres = np.array([3.0, 2.0, 1.0])                           # red, green, blue ramps of 4 v
    return np.clip(1.5 - np.abs(4.0 * v - centres), 0.0, 1.0)


#: the share of a frame's valid depths below (above) which the colour scale saturates: a few stray far or near
#: readings (the Kinect's edge pixels) would otherwise stretch the scale and paint the object one colour
DEPTH_CODING_PERCENTILES = (2.0, 98.0)


def colour_coded_depth(depth_m: Any) -> np.ndarray:
    """(H, W) or (N, H, W) depth frames, m (0 = no reading) -> (..., H, W, 3) RGB in [0, 1]: each frame's
    valid depths scaled from its 2nd (0) to its 98th (1) percentile (:data:`DEPTH_CODING_PERCENTILES`),
    clipped, and passed through :func:`jet_colormap`; pixels without a reading are black (no hue: they weigh
    nothing in a hue histogram).
    """
    arr, single = _images(depth_m, "colour_coded_depth", 2)
    arr = arr.astype(np.float64)
    valid = np.isfinite(arr) & (arr > 0)
    rgb = np.zeros((*arr.shape, 3))
    for k in range(len(arr)):
        v = arr[k][valid[k]]
        if v.size == 0:
            continue
        lo, hi = np.percentile(v, DEPTH_CODING_PERCENTILES)
        span = hi - lo if hi > lo else 1.0
        rgb[k][valid[k]] = jet_colormap((v - lo) / span)
    return rgb[0] if single else rgb


# -- 1-layer HMP ----------------------------------------------------------------------------------
def omp(dictionary: np.ndarray, signals: np.ndarray, sparsity: int) -> np.ndarray:
    """Orthogonal matching pursuit of every row of ``signals`` (n, d) over the unit-norm atoms (rows)
    of ``dictionary`` (K, d), ``sparsity`` atoms each, all signals at once. Returns codes (n, K).

    At each step the atom most correlated with the residual joins the support and the coefficients
    are the least-squares fit on the support (the orthogonal projection), so the residual is
    orthogonal to every chosen atom.
    """
    D = np.asarray(dictionary, dtype=np.float64)
    X = np.asarray(signals, dtype=np.float64)
    n, K = X.shape[0], D.shape[0]
    s = min(int(sparsity), K)
    rows = np.arange(n)
    support = np.zeros((n, s), dtype=np.int64)
    chosen = np.zeros((n, K), dtype=bool)
    residual = X.copy()
    coef = np.zeros((n, 0))
    for j in range(s):
        corr = np.abs(residual @ D.T)
        corr[chosen] = -1.0
        pick = np.argmax(corr, axis=1)
        support[:, j] = pick
        chosen[rows, pick] = True
        A = D[support[:, :j + 1]]                                   # (n, j+1, d)
        gram = A @ A.transpose(0, 2, 1) + 1e-12 * np.eye(j + 1)
        rhs = A @ X[:, :, None]
        coef = np.linalg.solve(gram, rhs)[..., 0]                   # (n, j+1)
        residual = X - np.einsum("nj,njd->nd", coef, A)
    codes = np.zeros((n, K))
    if s:
        codes[rows[:, None], support] = coef
    return codes


def ksvd(signals: np.ndarray, n_atoms: int, sparsity: int, n_iter: int,
         seed: int | np.random.Generator) -> np.ndarray:
    """K-SVD dictionary learning (Aharon, Elad, Bruckstein 2006) on rows of ``signals`` (n, d).

    Initial atoms are distinct non-zero signals drawn with the seeded generator (Gaussian atoms fill
    up when there are too few); each iteration codes all signals by :func:`omp`, then replaces each
    atom and its coefficients by the rank-1 SVD of the residual of the signals that use it. An unused
    atom is replaced by the worst-represented signal. Atoms are unit-norm rows, sign fixed so the
    largest-magnitude component is positive. Returns (n_atoms, d).
    """
    rng = as_generator(seed)
    X = np.asarray(signals, dtype=np.float64)
    d = X.shape[1]
    norms = np.linalg.norm(X, axis=1)
    candidates = np.unique(X[norms > 1e-12], axis=0)
    take = min(n_atoms, len(candidates))
    D = np.empty((n_atoms, d))
    if take:
        D[:take] = candidates[rng.choice(len(candidates), size=take, replace=False)]
    D[take:] = rng.normal(size=(n_atoms - take, d))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    for _ in range(int(n_iter)):
        codes = omp(D, X, sparsity)
        for k in range(n_atoms):
            users = np.flatnonzero(codes[:, k])
            if users.size == 0:
                err = np.linalg.norm(X - codes @ D, axis=1)
                worst = int(np.argmax(err))
                if err[worst] > 1e-12:
                    D[k] = X[worst] / np.linalg.norm(X[worst])
                continue
            E = X[users] - codes[users] @ D + np.outer(codes[users, k], D[k])
            U, S, Vt = np.linalg.svd(E, full_matrices=False)
            D[k] = Vt[0]
            codes[users, k] = S[0] * U[:, 0]
        _replace_duplicate_atoms(D, X, codes)
    sign = np.sign(D[np.arange(n_atoms), np.argmax(np.abs(D), axis=1)])
    return D * np.where(sign == 0, 1.0, sign)[:, None]


def _replace_duplicate_atoms(D: np.ndarray, X: np.ndarray, codes: np.ndarray, max_cos: float = 0.99) -> None:
    """Replace (in place) each atom nearly parallel to an earlier one by the signal worst represented
    so far, each such signal used once (the dictionary clearing of Rubinstein's K-SVD package): two
    atoms that merge into one direction is K-SVD's usual local minimum."""
    cos = np.abs(D @ D.T)
    np.fill_diagonal(cos, 0.0)
    duplicate = np.flatnonzero(np.triu(cos > max_cos).any(axis=0))
    if duplicate.size == 0:
        return
    err = np.linalg.norm(X - codes @ D, axis=1)
    for k, worst in zip(duplicate, np.argsort(-err, kind="stable")):
        if err[worst] <= 1e-12:
            break
        D[k] = X[worst] / np.linalg.norm(X[worst])


@dataclass
class HMPTactileEncoder:
    """1-layer spatial HMP of 3 x 8 tactile pads (Bo, Ren, Fox; as used for tactile data by Madry
    et al., cited in paper 000 section 4.2: one layer suffices for low-dimensional tactile data).

    ``fit(pads)`` learns a dictionary of ``n_atoms`` atoms over all 3 x 3 patches (stride 1: six per
    pad) of the (n, 3, 8) pads by :func:`ksvd` on at most ``max_patches`` seeded-sampled patches;
    ``transform(pads)`` codes every patch by :func:`omp` and max-pools the absolute codes over the
    whole pad and over its two halves (patch positions 0-2 and 3-5): (n, 3 * n_atoms).
    """

    n_atoms: int = 32
    sparsity: int = 2
    n_iter: int = 5
    max_patches: int = 4000
    seed: int = 0
    dictionary: np.ndarray | None = None

    PATCH = (3, 3)

    @staticmethod
    def patches(pads: Any) -> np.ndarray:
        """(n, 3, 8) -> (n, 6, 9): the 3 x 3 patches of each pad, left to right, row-major."""
        arr = np.asarray(pads, dtype=np.float64)
        if arr.shape[-2:] != PAD_SHAPE:
            raise ValueError(f"pads must end in shape (3, 8), got {arr.shape}")
        windows = np.lib.stride_tricks.sliding_window_view(arr, HMPTactileEncoder.PATCH, axis=(-2, -1))
        return windows.reshape(arr.shape[0], -1, HMPTactileEncoder.PATCH[0] * HMPTactileEncoder.PATCH[1])

    def fit(self, pads: Any) -> "HMPTactileEncoder":
        rng = np.random.default_rng(self.seed)
        flat = self.patches(pads).reshape(-1, 9)
        if len(flat) > self.max_patches:
            flat = flat[np.sort(rng.choice(len(flat), size=self.max_patches, replace=False))]
        self.dictionary = ksvd(flat, self.n_atoms, self.sparsity, self.n_iter, rng)
        return self

    def transform(self, pads: Any) -> np.ndarray:
        if self.dictionary is None:
            raise ValueError("HMPTactileEncoder.transform before fit: no dictionary learned")
        p = self.patches(pads)
        n, n_pos, _ = p.shape
        codes = np.abs(omp(self.dictionary, p.reshape(-1, 9), self.sparsity)).reshape(n, n_pos, -1)
        half = n_pos // 2
        return np.concatenate([codes.max(axis=1), codes[:, :half].max(axis=1), codes[:, half:].max(axis=1)],
                              axis=1)


def image_cues(depth_m: np.ndarray | None, rgb: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The image cues per camera frame. Paper 000's four, all of the depth frame: gradient histograms
    (``depth_grad``, whole: 4 x 4 cells x 8 bins = 128; ``depth_grad_3x1``, 3 x 1 bands of 2 x 4 cells: 192)
    and hue histograms of the colour-coded depth image (:func:`colour_coded_depth`; ``depth_hue``, whole:
    12 bins; ``depth_hue_3x1``: 36). With ``rgb``, also the hue histograms of the RGB frame (``rgb_hue``,
    ``rgb_hue_3x1``), which paper 000 does not have."""
    if depth_m is None:
        raise ValueError("image cues need depth frames; this dataset is tactile only")
    coded = colour_coded_depth(depth_m)
    out = {
        "depth_grad": gradient_orientation_histogram(depth_m, cells=(4, 4), regions=(1, 1)),
        "depth_grad_3x1": gradient_orientation_histogram(depth_m, cells=(2, 4), regions=(3, 1)),
        "depth_hue": hue_histogram(coded, regions=(1, 1)),
        "depth_hue_3x1": hue_histogram(coded, regions=(3, 1)),
    }
    if rgb is not None:
        out["rgb_hue"] = hue_histogram(rgb, regions=(1, 1))
        out["rgb_hue_3x1"] = hue_histogram(rgb, regions=(3, 1))
    return out


