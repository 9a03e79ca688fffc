"""Reading chains of the grasp scene's sensors: a Kinect-v1-like depth/RGB camera and capacitive taxels.

Both models take the simulator's true signal and a ``numpy.random.Generator`` and return a new array
(the truth is never modified in place), so a dataset can keep the truth beside the reading.

Kinect v1 depth (``KinectDepthModel``), a structured-light sensor that measures disparity:

* axial noise: standard deviation ``sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2`` m, the fit that
  Nguyen, Izadi and Lovell (2012, "Modeling Kinect sensor noise for improved 3D reconstruction and
  tracking", eq. 1) measured for a Kinect v1 on surfaces up to 60 deg from the view axis;
* disparity quantisation: depth comes from disparity ``d = f b / z`` counted in 1/8 pixel
  (Khoshelham and Oude Elberink 2012, "Accuracy and resolution of Kinect depth data", section 2.2:
  focal length f = 580 px at 640 x 480, base b = 75 mm), so the depth steps are ``z^2 / (8 f b)``
  (about 1 mm at 0.6 m, 3.7 mm at 1.2 m);
* missing pixels: 0 (no reading) outside the 0.4-4 m range (near mode lower limit, default-mode upper
  limit of the public specification), at depth discontinuities (the projector's shadow and the mixed
  pixels at object edges: a pixel whose 3 x 3 neighbourhood spans more than ``edge_jump_m`` is lost with
  probability ``edge_dropout_prob``) and at random with ``dropout_prob``;
* RGB: white noise of ``rgb_noise_std`` counts per channel (an estimate for the Kinect's
  Bayer-pattern colour camera indoors), clipped to 0-255.

Taxels (``TactileCellModel``), the capacitive pads of the BH8-280 (Pressure Profile Systems cells):
full scale 10 N/cm^2 and a resolution of 0.01 N/cm^2 (Barrett BH8-280 specification), converted to
newtons with each cell's area; a per-cell gain drawn once per sensor (log-normal spread
``gain_spread_rel``, estimate 5 %: capacitive cells are calibrated per pad, not per cell), white
noise of ``noise_std_n``, hysteresis as a play operator of half width ``hysteresis_rel`` of full scale
(estimate 2 %: the elastomer dielectric's loading and unloading curves differ by a few percent of full
scale), saturation at full scale, quantisation to the resolution, and optional dead cells that read 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["KinectDepthModel", "TactileCellModel", "TactileCellStream", "kinect_axial_std_m", "KINECT_FOCAL_PX",
           "KINECT_BASELINE_M"]

#: Kinect v1 IR camera focal length at 640 x 480, px, and projector-camera base, m (Khoshelham 2012)
KINECT_FOCAL_PX = 580.0
KINECT_BASELINE_M = 0.075
#: disparity is counted in 1/8 pixel (Khoshelham 2012)
KINECT_DISPARITY_STEP_PX = 1.0 / 8.0


def kinect_axial_std_m(z_m: np.ndarray) -> np.ndarray:
    """Axial noise standard deviation of a Kinect v1 at distance ``z_m`` (Nguyen et al. 2012, eq. 1), m."""
    z = np.asarray(z_m, dtype=float)
    return 0.0012 + 0.0019 * (z - 0.4) ** 2


@dataclass
class KinectDepthModel:
    """Kinect-v1-like depth and RGB reading chain (see the module docstring for every number's source)."""

    noise: bool = True
    quantise: bool = True
    min_m: float = 0.4
    max_m: float = 4.0
    edge_jump_m: float = 0.02
    edge_dropout_prob: float = 0.5
    dropout_prob: float = 0.002
    rgb_noise_std: float = 3.0

    def __post_init__(self) -> None:
        if not 0.0 < self.min_m < self.max_m:
            raise ValueError(f"KinectDepthModel: need 0 < min_m < max_m, got {self.min_m}, {self.max_m}")
        for name in ("edge_dropout_prob", "dropout_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"KinectDepthModel.{name} must be in [0, 1], got {getattr(self, name)}")
        if self.rgb_noise_std < 0 or self.edge_jump_m <= 0:
            raise ValueError("KinectDepthModel: rgb_noise_std must be >= 0 and edge_jump_m > 0")

    def depth(self, depth_true_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Reading of true z-depth frames (..., H, W) in m; 0 where the sensor gives no reading."""
        z = np.asarray(depth_true_m, dtype=np.float64)
        valid = (z >= self.min_m) & (z <= self.max_m)
        out = z.copy()
        if self.noise:
            out = out + rng.standard_normal(z.shape) * kinect_axial_std_m(z)
        if self.quantise:
            fb = KINECT_FOCAL_PX * KINECT_BASELINE_M
            disparity = np.round(fb / np.maximum(out, 1e-6) / KINECT_DISPARITY_STEP_PX) * KINECT_DISPARITY_STEP_PX
            out = fb / np.maximum(disparity, KINECT_DISPARITY_STEP_PX)
        if z.ndim >= 2 and self.edge_dropout_prob > 0:
            pad = [(0, 0)] * (z.ndim - 2) + [(1, 1), (1, 1)]
            zp = np.pad(z, pad, mode="edge")
            h, w = z.shape[-2:]
            shifts = [zp[..., 1 + dy:1 + dy + h, 1 + dx:1 + dx + w] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
            span = np.max(shifts, axis=0) - np.min(shifts, axis=0)
            edge = span > self.edge_jump_m
            valid &= ~(edge & (rng.random(z.shape) < self.edge_dropout_prob))
        if self.dropout_prob > 0:
            valid &= rng.random(z.shape) >= self.dropout_prob
        out = np.where(valid & (out >= self.min_m) & (out <= self.max_m), out, 0.0)
        return out.astype(np.asarray(depth_true_m).dtype if np.asarray(depth_true_m).dtype.kind == "f" else np.float32)

    def rgb(self, rgb_true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Reading of true uint8 RGB frames (..., H, W, 3)."""
        img = np.asarray(rgb_true)
        if self.rgb_noise_std == 0:
            return img.copy()
        noisy = img.astype(np.float64) + rng.normal(0.0, self.rgb_noise_std, size=img.shape)
        return np.clip(np.round(noisy), 0, 255).astype(np.uint8)


@dataclass
class TactileCellModel:
    """Capacitive taxel reading chain at BH8-280 figures (see the module docstring).

    ``cell_area_cm2`` is broadcast against one sample's shape (pads, rows, cols), e.g. (4, 1, 1).
    ``apply`` draws the per-cell gains and dead cells from ``rng`` (one sensor), then corrupts the series.
    """

    cell_area_cm2: np.ndarray | float = 0.5
    full_scale_n_per_cm2: float = 10.0
    resolution_n_per_cm2: float = 0.01
    gain_spread_rel: float = 0.05
    noise_std_n: float = 0.01
    hysteresis_rel: float = 0.02
    dead_cell_prob: float = 0.0

    def __post_init__(self) -> None:
        if np.any(np.asarray(self.cell_area_cm2, dtype=float) <= 0):
            raise ValueError(f"TactileCellModel.cell_area_cm2 must be > 0, got {self.cell_area_cm2!r}")
        for name in ("gain_spread_rel", "noise_std_n", "hysteresis_rel", "resolution_n_per_cm2"):
            if getattr(self, name) < 0:
                raise ValueError(f"TactileCellModel.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.dead_cell_prob < 1.0:
            raise ValueError(f"TactileCellModel.dead_cell_prob must be in [0, 1), got {self.dead_cell_prob}")

    def full_scale_n(self) -> np.ndarray:
        return self.full_scale_n_per_cm2 * np.asarray(self.cell_area_cm2, dtype=float)

    def stream(self, cells: tuple, rng: np.random.Generator) -> "TactileCellStream":
        """A reading chain for one sensor of ``cells`` taxels, read one sample at a time."""
        return TactileCellStream(self, tuple(cells), rng)

    def apply(self, force_n: np.ndarray, t_s: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Reading (T, *cells) in N of true normal forces ``force_n`` (T, *cells); ``(reading, valid)``.

        ``valid`` (T,) is all True (the pads do not drop samples); ``t_s`` is accepted for the
        ``sim.streams.Corruption`` signature. The truth is not modified.
        """
        f = np.asarray(force_n, dtype=np.float64)
        chain = self.stream(f.shape[1:], rng)
        out = np.empty_like(f)
        for k in range(len(f)):
            out[k] = chain.read(f[k])
        return out, np.ones(len(f), dtype=bool)


class TactileCellStream:
    """State of one tactile sensor's reading chain: per-cell gains and dead cells drawn once, the
    hysteresis state carried from sample to sample."""

    def __init__(self, model: TactileCellModel, cells: tuple, rng: np.random.Generator):
        self.model = model
        self.rng = rng
        self.full_scale_n = np.broadcast_to(model.full_scale_n(), cells).copy()
        self.quantum_n = model.resolution_n_per_cm2 * np.broadcast_to(
            np.asarray(model.cell_area_cm2, dtype=float), cells)
        self.gain = np.exp(rng.normal(0.0, model.gain_spread_rel, size=cells))
        self.dead = rng.random(cells) < model.dead_cell_prob
        self.half_width_n = model.hysteresis_rel * self.full_scale_n
        self.state = np.zeros(cells)    # the pad starts unloaded

    def read_series(self, force_n: np.ndarray) -> np.ndarray:
        """Readings (T, cells) of the forces ``force_n`` (T, cells): bit for bit ``read`` of each in turn
        (the noise is drawn in the same order), with only the play operator stepped sample by sample."""
        x = np.asarray(force_n, dtype=np.float64) * self.gain
        state = self.state
        if x.shape[0] == 1:
            # one scan (a closed loop's tick): the played state is the series
            state = np.minimum(np.maximum(state, x[0] - self.half_width_n), x[0] + self.half_width_n)
            played = state[None]
        else:
            played = np.empty_like(x)
            for k in range(x.shape[0]):
                state = np.minimum(np.maximum(state, x[k] - self.half_width_n), x[k] + self.half_width_n)
                played[k] = state
        self.state = state
        y = played + self.rng.standard_normal(x.shape) * self.model.noise_std_n
        y = np.minimum(np.maximum(y, 0.0), self.full_scale_n)
        if self._quantised:
            y = (y / self.quantum_n).round() * self.quantum_n
        if self._any_dead:
            y[:, self.dead] = 0.0
        return y

    @property
    def _quantised(self) -> bool:
        flag = getattr(self, "_quantised_flag", None)
        if flag is None:
            flag = self._quantised_flag = bool(np.any(self.quantum_n > 0))
        return flag

    @property
    def _any_dead(self) -> bool:
        # read each sample: a pad without dead cells skips the masked write (the mask is drawn once)
        flag = getattr(self, "_dead_flag", None)
        if flag is None or flag[0] is not self.dead:
            flag = self._dead_flag = (self.dead, bool(np.any(self.dead)))
        return flag[1]

    def read(self, force_n: np.ndarray) -> np.ndarray:
        """One reading (cells) in N of the true forces ``force_n`` (cells)."""
        x = np.asarray(force_n, dtype=np.float64) * self.gain
        # play (backlash) operator: the output follows the input once it has moved by the half width
        self.state = np.clip(self.state, x - self.half_width_n, x + self.half_width_n)
        y = self.state + self.rng.standard_normal(x.shape) * self.model.noise_std_n
        y = np.clip(y, 0.0, self.full_scale_n)
        if np.any(self.quantum_n > 0):
            y = np.round(y / self.quantum_n) * self.quantum_n
        y[self.dead] = 0.0
        return y
