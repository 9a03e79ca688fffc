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

import mujoco
import numpy as np

from ..render import camera_id, camera_renderer
from .base import PhysicsChunk, Sensor

__all__ = ["DepthSensor", "RgbSensor", "VisionSensor", "project_points"]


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


class VisionSensor(_CameraSensor):
    modality = "vision"
    default_size = (160, 120)

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        prefix = spec.options.get("geom_prefix", "hand")
        ids = [i for i in range(scene.model.ngeom) if (scene.model.geom(i).name or "").startswith(prefix)]
        if not ids:
            raise ValueError(f"stream {spec.name!r}: no geom named with prefix {prefix!r} in the scene")
        self.geom_ids = np.array(ids)
        self.channels = ["u_px", "v_px"]

    def sample(self, chunk: PhysicsChunk):
        instants, frames = self._frames(chunk, lambda d: self.renderer.centroid(d, self.camera_id, self.geom_ids)[0])
        truth = np.array(frames, dtype=float).reshape(len(frames), 2)
        seen = np.all(np.isfinite(truth), axis=1)
        value, valid = self.corruption.apply(np.where(seen[:, None], truth, 0.0), instants)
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
