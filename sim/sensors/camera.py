"""Camera streams: metric depth, colour and the 2-D position of a tracked body (``vision``).

Each frame renders the state of the physics step at or just before its instant with the process's
shared :func:`sim.render.camera_renderer` (one renderer per model and image size, reused across
streams, runs and episodes). Options: ``camera`` (name in the scene), ``width``/``height`` (px),
``shadows`` and ``reflections`` (default off, see ``sim.render``); for ``vision`` also ``geom_prefix``: the tracked
body's geoms, whose pixel centroid in a rendered segmentation is the sample (NaN and invalid when the
body is out of view). ``depth_range_m = (near, far)`` reports 0 (no reading) outside it, as a
structured-light camera does.
"""

from __future__ import annotations

import cv2
import mujoco
import numpy as np

from common.errors import ConfigError

from ..render import camera_id, camera_renderer
from .base import PhysicsChunk, Sensor

__all__ = ["DepthSensor", "RgbSensor", "VisionSensor", "TRACKERS", "project_points", "tracker_stats"]


class _CameraSensor(Sensor):
    default_size = (64, 48)

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        self.camera = spec.options.get("camera", "head_cam")
        self.camera_id = camera_id(scene.model, self.camera)
        self.width = int(spec.options.get("width", self.default_size[0]))
        self.height = int(spec.options.get("height", self.default_size[1]))
        self.shadows = bool(spec.options.get("shadows", False))
        self.reflections = bool(spec.options.get("reflections", False))
        self._data = mujoco.MjData(scene.model)
        self._state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS

    @property
    def renderer(self):
        return camera_renderer(self.model, self.width, self.height, shadows=self.shadows,
                               reflections=self.reflections)

    def _frames(self, chunk: PhysicsChunk, render) -> tuple[np.ndarray, list]:
        instants = self.instants(chunk)
        frames = []
        for k in self.step_index(chunk, instants):
            mujoco.mj_setState(self.model, self._data, chunk.state[k], self._state_spec)
            mujoco.mj_kinematics(self.model, self._data)
            mujoco.mj_camlight(self.model, self._data)
            frames.append(render(self._data))
        return instants, frames


class DepthSensor(_CameraSensor):
    modality = "depth"
    value_dtype = np.float32

    @property
    def value_shape(self) -> tuple[int, ...]:
        return (self.height, self.width)

    def sample(self, chunk: PhysicsChunk):
        instants, frames = self._frames(chunk, lambda d: self.renderer.depth(d, self.camera_id))
        truth = np.array(frames, dtype=np.float32).reshape(len(frames), self.height, self.width)
        value, valid = self.corruption.apply(truth, instants)
        value = value.astype(np.float32)
        near_far = self.spec.options.get("depth_range_m")
        if near_far is not None:
            value[(value < near_far[0]) | (value > near_far[1])] = 0.0
        return self.stream_data(instants, value, truth, valid)


class RgbSensor(_CameraSensor):
    modality = "rgb"
    default_size = (80, 60)
    value_dtype = np.uint8

    @property
    def value_shape(self) -> tuple[int, ...]:
        return (self.height, self.width, 3)

    def sample(self, chunk: PhysicsChunk):
        instants, frames = self._frames(chunk, lambda d: self.renderer.rgb(d, self.camera_id))
        truth = np.array(frames, dtype=np.uint8).reshape(len(frames), self.height, self.width, 3)
        if self.spec.corruption.is_identity:
            return self.stream_data(instants, truth.copy(), truth, np.ones(len(frames), dtype=bool))
        value, valid = self.corruption.apply(truth.astype(float), instants)
        return self.stream_data(instants, np.clip(np.round(value), 0, 255).astype(np.uint8), truth, valid)


#: ``vision`` trackers: the mean of feature points followed by pyramidal Lucas-Kanade optical flow on the
#: rendered colour images (paper 002, sec. 4), or the centroid of the body's rendered segmentation
TRACKERS = ("optical_flow", "segmentation")
#: the optical-flow tracker's settings: corners (Shi-Tomasi), Lucas-Kanade window (15 px), pyramid levels (2)
#: and the interval of new detections (every 5 frames) as OpenCV's own sample (samples/python/lk_track.py,
#: ``detect_interval``) has them; here a detection replaces the points (a point kept for good on the
#: hand's silhouette sticks to the keys behind it: the mean drifted 9 px from the hand over 160 s of
#: babbling), and comes early when fewer than ``LK_MIN_POINTS`` remain. The sample's forward-backward
#: check is left out: at 5 Hz it dropped most points of a moving hand every frame.
LK_MAX_CORNERS = 30
LK_QUALITY = 0.01
LK_MIN_DISTANCE_PX = 3
LK_WINDOW_PX = 15
LK_LEVELS = 2
LK_MIN_POINTS = 8
LK_DETECT_INTERVAL = 5


class VisionSensor(_CameraSensor):
    """The 2-D position of a body in the image (px). ``tracker`` (option, :data:`TRACKERS`):

    - ``optical_flow``: the mean of feature points tracked from frame to frame by pyramidal Lucas-Kanade
      optical flow (OpenCV ``calcOpticalFlowPyrLK``) on the rendered colour image. Points are detected
      (``goodFeaturesToTrack``) on the body's pixels every :data:`LK_DETECT_INTERVAL` frames, and
      sooner when fewer than :data:`LK_MIN_POINTS` remain (the detection is where the simulation knows
      the hand; the tracking in between is the image's alone, so points that slip off the hand's edges
      move the mean).
    - ``segmentation``: the centroid of the body's pixels in a rendered segmentation.

    ``truth``: the segmentation centroid, or with the optical-flow tracker and a ``truth_site`` option
    that site projected into the image (the hand's true projected position, no rendering); the
    optical-flow tracker's error against it is :attr:`tracker_error_px` (per sample). With
    ``keep_frames`` = N > 0 every N-th frame's image and tracked points are kept in :attr:`kept` (at most
    ``keep_max``, default 60) for recordings.
    """

    modality = "vision"
    default_size = (160, 120)

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        prefix = spec.options.get("geom_prefix", "hand")
        ids = [i for i in range(scene.model.ngeom) if (scene.model.geom(i).name or "").startswith(prefix)]
        if not ids:
            raise ValueError(f"stream {spec.name!r}: no geom named with prefix {prefix!r} in the scene")
        self.tracker = str(spec.options.get("tracker", "segmentation"))
        if self.tracker not in TRACKERS:
            raise ConfigError(f"stream {spec.name!r}: tracker must be one of {', '.join(TRACKERS)}, "
                              f"got {self.tracker!r}")
        self.geom_ids = np.array(ids)
        self.channels = ["u_px", "v_px"]
        site = spec.options.get("truth_site")
        self.truth_site = None if site is None else int(scene.model.site(site).id)
        self.keep_frames = int(spec.options.get("keep_frames", 0))
        self.keep_max = int(spec.options.get("keep_max", 60))
        self.kept: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.tracker_error_px: list[float] = []
        self.tracker_offsets_px: list[np.ndarray] = []
        self.n_detections = 0
        self._prev: np.ndarray | None = None
        self._points: np.ndarray | None = None
        self._n_frames = 0
        self._chunk_frame = 0
        self._since_detection = 0

    def _projected(self, data) -> np.ndarray:
        """The true image position of the tracked body: its ``truth_site`` projected (pinhole), NaN out of view."""
        if self.truth_site is None:
            return self.renderer.centroid(data, self.camera_id, self.geom_ids)[0]
        uv = project_points(self.model, data, self.camera_id, data.site_xpos[self.truth_site], self.width,
                            self.height)
        inside = np.all(np.isfinite(uv)) and 0 <= uv[0] < self.width and 0 <= uv[1] < self.height
        return uv if inside else np.array([np.nan, np.nan])

    def _track(self, data) -> tuple[np.ndarray, np.ndarray]:
        """(mean of the tracked points, the points (K, 2)) of this frame; NaN when none is tracked."""
        rgb = self.renderer.rgb(data, self.camera_id)
        gray = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
        pts = self._points
        if self._prev is not None and pts is not None and len(pts):
            p0 = pts.reshape(-1, 1, 2).astype(np.float32)
            new, status, _ = cv2.calcOpticalFlowPyrLK(self._prev, gray, p0, None,
                                                      winSize=(LK_WINDOW_PX, LK_WINDOW_PX), maxLevel=LK_LEVELS)
            new = new.reshape(-1, 2)
            ok = status.ravel() == 1
            ok &= (new[:, 0] >= 0) & (new[:, 0] < self.width) & (new[:, 1] >= 0) & (new[:, 1] < self.height)
            pts = new[ok]
        if pts is None or len(pts) < LK_MIN_POINTS or self._since_detection >= LK_DETECT_INTERVAL:
            mask = self.renderer.mask(data, self.camera_id, self.geom_ids).astype(np.uint8)
            found = None
            if mask.any():
                found = cv2.goodFeaturesToTrack(gray, LK_MAX_CORNERS, LK_QUALITY, LK_MIN_DISTANCE_PX, mask=mask)
            pts = np.zeros((0, 2), dtype=np.float32) if found is None else found.reshape(-1, 2)
            self.n_detections += 1
            self._since_detection = 0
        self._since_detection += 1
        self._prev, self._points = gray, pts
        if self.keep_frames > 0 and self._n_frames % self.keep_frames == 0 and len(self.kept) < self.keep_max:
            self.kept.append((float(self._chunk_frame), rgb.copy(), pts.copy()))  # the instant is set by sample()
        self._n_frames += 1
        self._chunk_frame += 1
        centre = pts.mean(axis=0) if len(pts) else np.array([np.nan, np.nan])
        return centre, pts

    def sample(self, chunk: PhysicsChunk):
        if self.tracker == "segmentation":
            instants, frames = self._frames(chunk,
                                            lambda d: self.renderer.centroid(d, self.camera_id, self.geom_ids)[0])
            truth = np.array(frames, dtype=float).reshape(len(frames), 2)
            measured = truth
        else:
            n_kept, self._chunk_frame = len(self.kept), 0
            instants, frames = self._frames(chunk, lambda d: (self._projected(d), self._track(d)[0]))
            truth = np.array([f[0] for f in frames], dtype=float).reshape(len(frames), 2)
            measured = np.array([f[1] for f in frames], dtype=float).reshape(len(frames), 2)
            for j in range(n_kept, len(self.kept)):  # the frames kept in this chunk: their instants
                k, img, pts = self.kept[j]
                self.kept[j] = (float(instants[int(k)]), img, pts)
            err = measured - truth
            for e in err:
                if np.all(np.isfinite(e)):
                    self.tracker_offsets_px.append(e.copy())
                    self.tracker_error_px.append(float(np.hypot(*e)))
        seen = np.all(np.isfinite(measured), axis=1)
        value, valid = self.corruption.apply(np.where(seen[:, None], measured, 0.0), instants)
        value[~seen] = np.nan
        return self.stream_data(instants, value, truth, valid & seen)


def project_points(model: mujoco.MjModel, data: mujoco.MjData, camera: int | str, points_m: np.ndarray,
                   width: int, height: int) -> np.ndarray:
    """Pinhole projection (px, u right and v down from the top-left corner, as the rendered images) of
    world points (m, shape (..., 3)) into ``camera`` at ``width`` x ``height``; ``data`` must hold the
    camera's pose (``mj_kinematics`` and ``mj_camlight`` done). NaN for points behind the camera."""
    cam = model.camera(camera).id if isinstance(camera, str) else int(camera)
    pos = data.cam_xpos[cam]
    R = data.cam_xmat[cam].reshape(3, 3)
    f = (height / 2.0) / np.tan(np.deg2rad(model.cam_fovy[cam]) / 2.0)
    pc = (np.asarray(points_m, dtype=float) - pos) @ R  # camera frame: x right, y up, looking along -z
    depth = -pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = width / 2.0 + f * pc[..., 0] / depth
        v = height / 2.0 - f * pc[..., 1] / depth
    out = np.stack([u, v], axis=-1)
    out[depth <= 0] = np.nan
    return out


def tracker_stats(sensor: VisionSensor) -> dict:
    """The vision tracker's error against the body's true image position (its stream's truth), px:
    mean, median, 95th percentile and max of its length, the mean and std of its u and v parts, how many
    frames and how many (re)detections of points (0 for the segmentation tracker, whose error is 0)."""
    e = np.asarray(sensor.tracker_error_px, dtype=float)
    o = np.asarray(sensor.tracker_offsets_px, dtype=float).reshape(-1, 2)
    out = {"tracker": sensor.tracker, "frames": int(e.size), "detections": int(sensor.n_detections)}
    if e.size:
        out.update({"mean_px": float(e.mean()), "median_px": float(np.median(e)),
                    "p95_px": float(np.percentile(e, 95)), "max_px": float(e.max()),
                    "offset_mean_px": o.mean(axis=0).tolist(), "offset_std_px": o.std(axis=0).tolist()})
    return out
