"""Offscreen camera rendering: one renderer per model and image size per process, reused by every run.

Creating an OpenGL context and an ``MjrContext`` costs a few tenths of a second on a software (Mesa
EGL) renderer, most of it MuJoCo's default 4096 x 4096 shadow map; a run that created them per camera
stream per run spent more time there than in physics. :func:`camera_renderer` keeps one
``CameraRenderer`` per (model, size) for as long as the model lives, so the streams of a run, the runs
of a scene and the recorder share it.

Shadows and reflections are off unless a stream asks for them (``shadows=True``,
``reflections=True``): a camera stream that feeds a recogniser needs the objects' colours and shapes,
not the lamp's shadow or the floor's mirror image, and shadow maps made RGB frames about 20 times
slower here (327 ms against 17 ms for a 64 x 48 frame of the arm scene, measured on this 2-core
machine under load). Without them, colour images lose the cast shadows under the arm and objects;
depth and segmentation are unchanged (neither draws shadows). Depth, colour and segmentation are separate
passes of ``mujoco.Renderer`` (segmentation draws every geom in a flat identifying colour; depth is read
from that pass's depth buffer), so one state costs one pass per modality asked for.
"""

from __future__ import annotations

import weakref

import mujoco
import numpy as np

__all__ = ["CameraRenderer", "camera_renderer", "camera_id"]


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """Id of camera ``camera``; a missing camera raises, listing the model's cameras."""
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cid < 0:
        cams = [model.camera(i).name for i in range(model.ncam)]
        raise ValueError(f"camera {camera!r} not in the scene; cameras: {', '.join(cams) or 'none'}")
    return cid


class CameraRenderer:
    """Renders colour, metric depth and segmentation of one model's cameras at one image size.

    ``hidden_groups``: geom and site groups a real camera does not see (collision-only geoms in group 3,
    sites). Use :func:`camera_renderer` to get the shared instance for a model and size.
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int, *, shadows: bool = False,
                 reflections: bool = False, hidden_groups: tuple[int, ...] = (3, 4, 5)):
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"image {width} x {height} px exceeds the model's offscreen buffer "
                             f"{model.vis.global_.offwidth} x {model.vis.global_.offheight}; raise "
                             "<visual><global offwidth=... offheight=.../></visual>")
        self.model = model
        self.width, self.height = int(width), int(height)
        self.shadows = bool(shadows)
        self.reflections = bool(reflections)
        shadowsize = int(model.vis.quality.shadowsize)
        if not self.shadows:
            model.vis.quality.shadowsize = 0  # no shadow map to allocate when shadows are not drawn
        try:
            self._renderer = mujoco.Renderer(model, height=self.height, width=self.width)
        finally:
            model.vis.quality.shadowsize = shadowsize
        self._option = mujoco.MjvOption()
        for group in hidden_groups:
            self._option.geomgroup[group] = 0
            self._option.sitegroup[group] = 0
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self.reflections

    def _update(self, data: mujoco.MjData, camera: str | int) -> None:
        cid = camera if isinstance(camera, int) else camera_id(self.model, camera)
        self._renderer.update_scene(data, camera=cid, scene_option=self._option)

    def render(self, data: mujoco.MjData, camera: str | int, *, rgb: bool = True,
               depth: bool = False) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(rgb (H, W, 3) uint8 or None, depth (H, W) float32 m or None) of the current state."""
        self._update(data, camera)
        out_rgb = self._renderer.render() if rgb else None
        out_depth = None
        if depth:
            self._renderer.enable_depth_rendering()
            try:
                out_depth = self._renderer.render()
            finally:
                self._renderer.disable_depth_rendering()
        return out_rgb, out_depth

    def depth(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """Metric depth (H, W) float32 along the optical axis, m."""
        return self.render(data, camera, rgb=False, depth=True)[1]

    def rgb(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """Colour image (H, W, 3) uint8."""
        return self.render(data, camera, rgb=True, depth=False)[0]

    def segmentation(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """(H, W, 2) int32: object id and object type of each pixel, -1 where nothing is seen."""
        self._update(data, camera)
        self._renderer.enable_segmentation_rendering()
        try:
            return self._renderer.render()
        finally:
            self._renderer.disable_segmentation_rendering()

    def _colour_codes(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """(H, W) uint32: the segmentation pass's colour code of each pixel, ``segid + 1`` of the scene geom
        drawn there (0: nothing). The same pass and readback as :meth:`segmentation`, without mapping every
        pixel to its object."""
        self._update(data, camera)
        flags = self._renderer.scene.flags
        saved = flags.copy()
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            rgb = self._renderer.render()
        finally:
            np.copyto(flags, saved)
        # the code is r + 256 g + 65536 b: the three bytes and a zero read as one little-endian integer
        padded = np.zeros(rgb.shape[:2] + (4,), dtype=np.uint8)
        padded[..., :3] = rgb
        return padded.view("<u4")[..., 0]

    def centroid(self, data: mujoco.MjData, camera: str | int, geom_ids: np.ndarray) -> tuple[np.ndarray, int]:
        """Pixel centroid (u right, v down) of the given geoms and how many pixels they cover."""
        mask = self.mask(data, camera, geom_ids)
        count = int(mask.sum())
        if count == 0:
            return np.array([np.nan, np.nan]), 0
        rows, cols = np.nonzero(mask)
        return np.array([cols.mean(), rows.mean()]), count

    def mask(self, data: mujoco.MjData, camera: str | int, geom_ids: np.ndarray) -> np.ndarray:
        """(H, W) bool: the pixels where one of the given geoms is drawn."""
        codes = self._colour_codes(data, camera)
        scene = self._renderer.scene
        wanted = {int(i) for i in np.asarray(geom_ids).ravel()}
        geom = int(mujoco.mjtObj.mjOBJ_GEOM)
        # a lookup from colour code to "one of the geoms"; codes past the scene's geoms are not among them
        lut = np.zeros(scene.ngeom + 2, dtype=bool)
        for g in scene.geoms[:scene.ngeom]:
            if g.segid != -1 and g.objtype == geom and g.objid in wanted:
                lut[g.segid + 1] = True
        return lut.take(codes, mode="clip")

    def close(self) -> None:
        self._renderer.close()


_RENDERERS: "weakref.WeakKeyDictionary[mujoco.MjModel, dict]" = weakref.WeakKeyDictionary()


def camera_renderer(model: mujoco.MjModel, width: int, height: int, *, shadows: bool = False,
                    reflections: bool = False) -> CameraRenderer:
    """The process's shared :class:`CameraRenderer` for ``model`` at ``width`` x ``height`` px."""
    per_model = _RENDERERS.setdefault(model, {})
    key = (int(width), int(height), bool(shadows), bool(reflections))
    if key not in per_model:
        per_model[key] = CameraRenderer(model, width, height, shadows=shadows, reflections=reflections)
    return per_model[key]
