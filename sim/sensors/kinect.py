"""The Kinect v1 of the grasp scene: its depth reading chain and its depth and colour streams.

The reading chain (``KinectDepthModel``) takes the simulator's true signal and a
``numpy.random.Generator`` and returns a new array (the truth is never modified in place), so a dataset
can keep the truth beside the reading.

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

The streams (``KinectDepthSensor``, ``KinectRgbSensor``) render the scene's camera through
:mod:`sim.sensors.camera` and can pause rendering once an episode keeps no more frames;
``KinectCamera`` grabs one frame pair from a model and data outside a run (tests, figures).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.sensors.camera import DepthSensor, RgbSensor
from sim.streams import StreamData, StreamSpec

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


# Kinect v1 depth range, m (public specification: 0.8-4 m default mode, 0.4 m in near mode)
DEPTH_MIN_M = 0.4


DEPTH_MAX_M = 4.0


#: the Kinect reading chain's settings a depth stream's options may carry (``KinectDepthModel`` fields)
KINECT_OPTIONS = ("noise", "quantise", "min_m", "max_m", "edge_jump_m", "edge_dropout_prob", "dropout_prob")


def _kinect_model(spec: StreamSpec) -> KinectDepthModel:
    params = {k: spec.options[k] for k in KINECT_OPTIONS if k in spec.options}
    try:
        return KinectDepthModel(**params)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"stream {spec.name!r}: {exc}") from None


class _Pausable:
    """A camera stream that can stop rendering (``active = False``) once its frames are no longer kept,
    and that returns at once from a chunk (a control tick) without a frame of its own."""

    active = True
    _given: np.ndarray | None = None

    def instants(self, chunk) -> np.ndarray:
        return self._given if self._given is not None else super().instants(chunk)

    def _frames_of(self, chunk, sample) -> StreamData:
        instants = super().instants(chunk)
        if not len(instants) or not self.active:
            # most chunks are control ticks without a frame: one set of empty arrays serves them all
            empties = self.__dict__.get("_empties")
            if empties is None:
                empty = np.zeros((0,) + tuple(self.value_shape), dtype=self.value_dtype)
                empties = self._empties = (empty, empty.copy(), np.zeros(0, dtype=bool))
            return self.stream_data(instants[:0], *empties)
        self._given = instants
        try:
            return sample(chunk)
        finally:
            self._given = None


class KinectDepthSensor(_Pausable, DepthSensor):
    """The Kinect's depth stream: rendered z-depth (truth: 0 outside the 0.4-4 m range, where the
    sensor measures nothing) read through :class:`KinectDepthModel` frame by frame
    (so a continued run draws the same noise as one long run)."""

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        self.kinect = _kinect_model(spec)
        self._kinect_rng = rng.spawn(1)[0]

    def sample(self, chunk):
        return self._frames_of(chunk, self._read)

    def _read(self, chunk) -> StreamData:
        frames = super().sample(chunk)
        truth = np.array(frames.truth, dtype=np.float32)
        near, far = self.spec.options.get("depth_range_m", (DEPTH_MIN_M, DEPTH_MAX_M))
        truth[(truth < near) | (truth > far)] = 0.0
        value = np.empty_like(truth)
        for k in range(len(truth)):
            value[k] = self.kinect.depth(truth[k], self._kinect_rng)
        if not self.spec.corruption.is_identity:
            value, _ = self.corruption.apply(value, frames.t_s)
            value = value.astype(np.float32)
        return self.stream_data(frames.t_s, value, truth, frames.valid)


class KinectRgbSensor(_Pausable, RgbSensor):
    """The Kinect's colour stream (``sim.sensors.camera.RgbSensor``), pausable."""

    def sample(self, chunk):
        return self._frames_of(chunk, super().sample)


