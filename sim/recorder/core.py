"""The :class:`Recorder`: the one place of the testbed that talks to rerun.

Everything a run shows in the viewer goes through a :class:`Recorder`. It wraps one
``rerun.RecordingStream`` (never rerun's module-level global recording), so several recorders can
live in one process and tests can record in parallel.

Entity paths
------------
* ``world/...``: the 3D scene. Entity paths mirror MuJoCo's kinematic tree: a body whose parent is
  the world body is ``world/<body>``, its child is ``world/<body>/<child>``, and so on. Each body
  entity carries a ``Transform3D`` relative to its parent body (rerun composes transforms down the
  entity path), so hiding an entity in the viewer hides the whole subtree (a finger, the arm).
  The geometry of a body lives under ``<body path>/geoms/<geom>``, static, with the geom's pose in
  the body frame. :func:`body_entity_paths` gives the path of every body.
* ``sensors/<stream>/...``, ``metrics/...``, ``learners/<name>/...``: everything else.

Time is the ``sim_time`` timeline (a duration, seconds of simulated time, stored in whole
nanoseconds). Rerun's wall-clock ``log_time`` and ``log_tick`` timelines are switched off, so what
a recording holds depends only on what the simulation did (the files are still not byte-identical
between runs: rerun stamps rows and chunks with time-based ids). A recording starts at
``sim_time = 0``.

Cost: body transforms and scalars are kept per entity and sent as column batches
(``batch_rows``), which makes :meth:`Recorder.log_bodies` and :meth:`Recorder.log_scalars` one to
two orders of magnitude cheaper than one rerun ``log`` call per entity and step. Images are
logged at once.

Sinks: a file (written to a temporary file next to the target, renamed onto the target by
:meth:`Recorder.close`, so no half-written ``.rrd`` is ever left at the target path), a spawned
viewer, both, or neither. With neither, the recorder is a *null recorder*: every call returns at
once, so scenario code calls it unconditionally.

Reading back: :func:`read_recording` returns, per entity path, the rows logged on ``sim_time``
and their decoded component values; tests use it to check what a run wrote.

Example:

>>> import tempfile, pathlib
>>> from sim.recorder import read_recording
>>> folder = tempfile.TemporaryDirectory()
>>> out = pathlib.Path(folder.name) / "demo.rrd"
>>> with Recorder(out, app_id="demo") as rec:
...     for step in range(3):
...         rec.set_time(0.5 * step)
...         rec.log_scalars("metrics/error", [1.0 / (step + 1)])
>>> log = read_recording(out)["metrics/error"]
>>> log.times_s.tolist(), log.scalars()[:, 0].tolist()
([0.0, 0.5, 1.0], [1.0, 0.5, 0.3333333333333333])
>>> folder.cleanup()
"""

from __future__ import annotations

import logging
import os
import time
import uuid
import warnings
import weakref
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .blueprints import views_without_data
from .frames import (
    _BodyLayout,
    _geom_archetype,
    _geom_rgba,
    _make_layout,
    _relative_poses,
    _sanitize,
    body_entity_paths,
    model_bounds,
)
from .timelines import SIM_TIMELINE

_log = logging.getLogger(__name__)

# batch. One ``send_columns`` per entity per batch instead of one ``log`` per entity per row makes
# ``log_bodies`` and ``log_scalars`` one to two orders of magnitude cheaper (measured on the
# development machine: ~700 us vs ~20-35 us per step for 10 bodies; ~50 us vs ~1-5 us per row of
# scalars).
_DEFAULT_BATCH_ROWS = 128
# A live viewer should not lag behind by a whole batch: flush at least this often (wall clock).
_SPAWN_FLUSH_PERIOD_S = 0.1
# How long close() waits for a live viewer to take the last data before giving up on it.
_VIEWER_FLUSH_TIMEOUT_S = 5.0

class _BodyBuffer:
    """World poses of all bodies over the last few steps; at flush they become parent-relative
    transforms, sent to rerun as one column batch per body. Copying ``mjData``'s arrays is all a
    step costs; the pose algebra runs once per batch."""

    def __init__(self, layout: _BodyLayout, capacity: int):
        nb = layout.nbody
        self.layout = layout
        self.capacity = capacity
        self.time_ns = np.zeros(capacity, dtype=np.int64)
        self.xpos = np.zeros((capacity, nb, 3))
        self.xquat = np.zeros((capacity, nb, 4))
        self.xmat = np.zeros((capacity, nb, 9))
        self.n = 0

    def append(self, time_ns: int, data: mujoco.MjData) -> None:
        i = self.n
        self.time_ns[i] = time_ns
        self.xpos[i] = data.xpos
        self.xquat[i] = data.xquat
        self.xmat[i] = data.xmat
        self.n = i + 1

    def flush(self, rec: rr.RecordingStream) -> None:
        n = self.n
        if n == 0:
            return
        translation, quaternion = _relative_poses(self.xpos[:n], self.xquat[:n], self.xmat[:n], self.layout)
        translation = translation.astype(np.float32)
        quaternion = quaternion.astype(np.float32)
        index = [rr.TimeColumn(SIM_TIMELINE, duration=self.time_ns[:n].astype("timedelta64[ns]"))]
        for j, path in enumerate(self.layout.paths):
            rec.send_columns(
                path,
                indexes=index,
                columns=rr.Transform3D.columns(translation=translation[:, j], quaternion=quaternion[:, j]),
            )
        self.n = 0


class _ScalarBuffer:
    """Scalar rows of one entity, sent as one column batch; every row has ``width`` values."""

    def __init__(self, path: str, width: int):
        self.path = path
        self.width = width
        self.time_ns: list[int] = []
        self.values: list[np.ndarray] = []

    def flush(self, rec: rr.RecordingStream) -> None:
        n = len(self.time_ns)
        if n == 0:
            return
        index = [rr.TimeColumn(SIM_TIMELINE, duration=np.array(self.time_ns, dtype="timedelta64[ns]"))]
        flat = np.concatenate(self.values)
        columns = rr.Scalars.columns(scalars=flat).partition(np.full(n, self.width))
        rec.send_columns(self.path, indexes=index, columns=columns)
        self.time_ns.clear()
        self.values.clear()


class RecordingLayoutWarning(UserWarning):
    """A view of the layout sent to a recording has nothing to draw on the timeline it opens on."""


class _Sent:
    """What the recorder sent to one entity path: components per timeline and static components.
    It answers what :func:`sim.recorder.views_without_data` asks of a read-back ``EntityLog``."""

    def __init__(self) -> None:
        self.timelines: dict[str, int] = {}
        self.static: dict[str, bool] = {}
        self._on: dict[str, set[str]] = {}

    def rows_with(self, component: str, timeline: str) -> bool:
        return component in self._on.get(timeline, ())

    def note(self, component: str, timelines: Iterable[str] | None, n: int = 1) -> None:
        if timelines is None:
            self.static[component] = True
            return
        for tl in timelines:
            self.timelines[tl] = self.timelines.get(tl, 0) + n
            self._on.setdefault(tl, set()).add(component)


def _discard(rec: rr.RecordingStream, tmp_path: Path | None) -> None:
    """Drop an unfinished recording: disconnect its sinks and delete the temporary file."""
    try:
        rec.disconnect()
    finally:
        if tmp_path is not None:
            tmp_path.unlink(missing_ok=True)


class Recorder:
    """Writes one run to a ``.rrd`` file and/or a live viewer; a no-op when given neither.

    Parameters
    ----------
    path:
        Target ``.rrd`` file, or None. The parent folder is created. Data goes to a hidden
        temporary file beside it that :meth:`close` renames onto ``path``.
    app_id:
        rerun application id (the viewer groups recordings by it), e.g. the scenario name.
    spawn:
        Start a rerun viewer and stream to it (as well as to ``path`` when given).
    recording_id:
        rerun recording id; give the same one to several recorders to merge them in the viewer.
        Default: a fresh random id.
    batch_rows:
        How many rows :meth:`log_bodies` and :meth:`log_scalars` keep per entity before sending
        them as one batch (all kept rows are also sent by :meth:`flush` and :meth:`close`, and
        every 0.1 s of wall time when a viewer is attached).

    Use as a context manager: leaving the block normally closes the recording; leaving it by an
    exception discards it, so nothing is left at ``path``.
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | None,
        app_id: str,
        spawn: bool = False,
        recording_id: str | None = None,
        *,
        batch_rows: int = _DEFAULT_BATCH_ROWS,
    ):
        if batch_rows < 1:
            raise ValueError(f"batch_rows must be >= 1, got {batch_rows}")
        self.app_id = app_id
        self.path: Path | None = Path(path) if path is not None else None
        self.spawn = bool(spawn)
        self._closed = False
        self._tmp_path: Path | None = None
        self._rec: rr.RecordingStream | None = None
        self._time_s = 0.0
        self._time_ns = 0
        self._rr_time_ns: int | None = None  # the time rerun was last told
        self._batch_rows = int(batch_rows)
        #: seconds added to every ``set_time`` (see there)
        self.time_offset_s = 0.0
        self._layouts: dict[str, _BodyLayout] = {}
        self._buffers: dict[str, _BodyBuffer] = {}
        self._scalar_buffers: dict[str, _ScalarBuffer] = {}
        self._series_named: set[str] = set()
        #: (lower, upper) corners (m) of what :meth:`log_model` drew, planes left out; None before
        self.world_bounds_m: tuple[np.ndarray, np.ndarray] | None = None
        #: the model :meth:`log_model` drew last, or None
        self.world_model: mujoco.MjModel | None = None
        #: the last layout sent, or None
        self.blueprint: rrb.Blueprint | None = None
        self._sent: dict[str, _Sent] = {}
        self._last_flush_wall_s = time.monotonic()
        if self.path is None and not self.spawn:
            self._finalizer = None
            return

        rec = rr.RecordingStream(app_id, recording_id=recording_id)
        # Only simulated time matters: wall-clock timelines would make two runs of the same
        # seed differ and clutter the time panel.
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        sinks: list[Any] = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._tmp_path = self.path.with_name(f".{self.path.name}.{uuid.uuid4().hex[:8]}.part")
            sinks.append(rr.FileSink(str(self._tmp_path)))
        if self.spawn:
            # Start the viewer without connecting, then stream to it next to the file (if any).
            rec.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        rec.set_sinks(*sinks)
        self._rec = rec
        # A recorder dropped without close() leaves no temporary file behind.
        self._finalizer = weakref.finalize(self, _discard, rec, self._tmp_path)

    # -- state ---------------------------------------------------------------------------------

    @property
    def enabled(self) -> bool:
        """False for a null recorder and after close."""
        return self._rec is not None

    @property
    def time_s(self) -> float:
        """The current ``sim_time`` in seconds."""
        return self._time_s

    def _note(self, path: str, component: str, timelines: Iterable[str] | None = (SIM_TIMELINE,), n: int = 1) -> None:
        """Remember that ``component`` was sent to ``path`` (on ``timelines``; None: static)."""
        self._sent.setdefault(path.strip("/"), _Sent()).note(component, timelines, n)

    def layout_problems(self) -> list[str]:
        """Views of the last layout sent that have nothing to draw on its timeline (see
        :func:`sim.recorder.views_without_data`); checked against what this recorder sent."""
        if self.blueprint is None:
            return []
        return views_without_data(self.blueprint, self._sent)

    def _stream(self) -> rr.RecordingStream | None:
        rec = self._rec
        if rec is None and self._closed:
            raise RuntimeError(f"recorder for {self.path} is closed")
        return rec

    def _temporal(self) -> rr.RecordingStream | None:
        """The stream, with rerun's time brought up to ours (None for a null recorder).

        rerun's ``set_time`` costs tens of microseconds, and frames that only log body
        transforms (sent later as columns with their own stamps) do not need it.
        """
        rec = self._stream()
        if rec is not None and self._rr_time_ns != self._time_ns:
            rec.set_time(SIM_TIMELINE, duration=np.timedelta64(int(self._time_ns), "ns"))
            self._rr_time_ns = self._time_ns
        return rec

    def set_time(self, sim_time_s: float) -> None:
        """Set the ``sim_time`` of everything logged next (seconds of simulated time).

        ``time_offset_s`` is added: runs that each start at 0 (grasp episodes of a dataset) are laid
        one after the other on one timeline by raising it between runs.
        """
        rec = self._stream()
        if rec is None:
            return
        t = float(sim_time_s) + self.time_offset_s
        if not np.isfinite(t):
            raise ValueError(f"sim_time_s must be finite, got {sim_time_s}")
        self._time_s = t
        # Whole nanoseconds, the timeline's resolution; rounded once here so that body
        # transforms (sent as columns later) and directly logged rows share the same stamp.
        self._time_ns = int(round(t * 1e9))

    # -- 3D ------------------------------------------------------------------------------------

    def log_model(
        self,
        model: mujoco.MjModel,
        root: str = "world",
        skip_bodies: Iterable[str | int] = (),
        geom_groups: Sequence[int] = (0, 1, 2),
    ) -> None:
        """Log the static geometry of ``model`` once: each visible geom in its body's frame.

        A geom is drawn when its group is in ``geom_groups`` (default 0-2, what MuJoCo's viewer
        shows; collision geoms of Menagerie-style models sit in group 3) and its alpha is above
        zero. Colours come from the geom rgba, or its material when the rgba is left at MuJoCo's
        default. Planes become thin boxes (5 m half extent when infinite), meshes and height
        fields become triangle meshes; SDF geoms are left out with a warning.

        ``skip_bodies`` (names or ids) leaves those bodies and their subtrees out of the recording
        altogether; later :meth:`log_bodies` calls under the same ``root`` skip them too.
        """
        rec = self._stream()
        if rec is None:
            return
        root = root.strip("/")
        layout = _make_layout(model, root, skip_bodies)
        self._set_layout(root, layout)
        paths = body_entity_paths(model, root)
        recorded = np.zeros(model.nbody, dtype=bool)
        recorded[0] = True
        recorded[layout.body_ids] = True

        rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # MuJoCo's world is z-up
        self._note(root, "ViewCoordinates:xyz", None)
        self.world_bounds_m = model_bounds(model, skip=~recorded, geom_groups=geom_groups)
        self.world_model = model
        groups = set(int(g) for g in geom_groups)
        taken: set[str] = set()
        for g in range(model.ngeom):
            body = int(model.geom_bodyid[g])
            if not recorded[body] or int(model.geom_group[g]) not in groups:
                continue
            if _geom_rgba(model, g)[3] == 0:
                continue
            archetype = _geom_archetype(model, g)
            if archetype is None:
                warnings.warn(
                    f"geom {model.geom(g).name or g} of type {mujoco.mjtGeom(int(model.geom_type[g])).name} "
                    "has no rerun counterpart and is not drawn",
                    stacklevel=2,
                )
                continue
            name = _sanitize(model.geom(g).name) or f"geom_{g}"
            path = f"{paths[body]}/geoms/{name}"
            if path in taken:
                path = f"{path}_{g}"
            taken.add(path)
            self._note(path, "geometry", None)
            q = model.geom_quat[g]
            rec.log(
                path,
                rr.Transform3D(translation=model.geom_pos[g], quaternion=[q[1], q[2], q[3], q[0]]),
                archetype,
                static=True,
            )

    def log_camera(
        self,
        model: mujoco.MjModel,
        camera: str | int,
        width_px: int | None = None,
        height_px: int | None = None,
        root: str = "world",
        image_plane_distance_m: float = 0.1,
    ) -> str | None:
        """Log a MuJoCo camera as a static pinhole in its body's frame; returns its entity path.

        The path is ``<body path>/cameras/<camera>``: images logged there are drawn inside the 3D
        view (projected from the camera); the frustum alone shows where the camera looks. The
        focal length is ``f = (height / 2) / tan(fovy / 2)`` pixels (MuJoCo's ``fovy`` is the
        vertical field of view); a camera given by ``sensorsize``/``focal`` uses
        ``f_x = width * focal_x / sensor_x`` (and likewise for y). The size defaults to the
        camera's ``resolution``, else the model's offscreen buffer size. MuJoCo cameras look
        along -z with y up (rerun's RUB). Only the pose of a ``fixed`` camera is exact; tracking
        cameras are drawn at their model pose. Returns None for a null recorder.
        """
        rec = self._stream()
        if rec is None:
            return None
        cam = int(camera) if isinstance(camera, (int, np.integer)) else mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_CAMERA, str(camera))
        if not 0 <= cam < model.ncam:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise ValueError(f"unknown camera {camera!r}; the model has {names}")
        res = model.cam_resolution[cam]
        if width_px is None or height_px is None:
            if res[0] > 1 and res[1] > 1:
                width_px, height_px = int(res[0]), int(res[1])
            else:
                width_px, height_px = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        sensor = model.cam_sensorsize[cam]
        if sensor[0] > 0 and sensor[1] > 0:
            focal = [width_px * model.cam_intrinsic[cam][0] / sensor[0],
                     height_px * model.cam_intrinsic[cam][1] / sensor[1]]
        else:
            f = 0.5 * height_px / np.tan(0.5 * np.deg2rad(model.cam_fovy[cam]))
            focal = [f, f]
        body = int(model.cam_bodyid[cam])
        name = _sanitize(model.camera(cam).name) or f"camera_{cam}"
        path = f"{body_entity_paths(model, root)[body]}/cameras/{name}"
        q = model.cam_quat[cam]
        rec.log(
            path,
            rr.Transform3D(translation=model.cam_pos[cam], quaternion=[q[1], q[2], q[3], q[0]]),
            rr.Pinhole(
                width=width_px,
                height=height_px,
                focal_length=focal,
                camera_xyz=rr.ViewCoordinates.RUB,
                image_plane_distance=image_plane_distance_m,
            ),
            static=True,
        )
        return path

    def _set_layout(self, root: str, layout: _BodyLayout) -> None:
        buf = self._buffers.pop(root, None)
        if buf is not None and self._rec is not None:
            buf.flush(self._rec)
        self._layouts[root] = layout

    def log_bodies(self, model: mujoco.MjModel, data: mujoco.MjData, root: str = "world") -> None:
        """Log every recorded body's pose (relative to its parent body) at the current time.

        Reads ``data.xpos``, ``data.xquat`` and ``data.xmat`` once (call after ``mj_step`` or
        ``mj_kinematics``). The rows are kept and sent in batches, see ``batch_rows``.
        """
        rec = self._stream()
        if rec is None:
            return
        root = root.strip("/")
        layout = self._layouts.get(root)
        if layout is None or layout.nbody != model.nbody:
            layout = _make_layout(model, root)
            self._set_layout(root, layout)
        if data.xpos.shape[0] != layout.nbody:
            raise ValueError(f"data has {data.xpos.shape[0]} bodies, the model has {layout.nbody}")
        buf = self._buffers.get(root)
        if buf is None:
            buf = self._buffers[root] = _BodyBuffer(layout, self._batch_rows)
        buf.append(self._time_ns, data)
        if buf.n == 1:
            for path in layout.paths:
                self._note(path, "Transform3D:translation")
        if buf.n == buf.capacity:
            buf.flush(rec)
        elif self.spawn:
            self._flush_if_due(rec)

    def _flush_if_due(self, rec: rr.RecordingStream) -> None:
        """Keep a live viewer no more than a tenth of a second behind the simulation."""
        now = time.monotonic()
        if now - self._last_flush_wall_s > _SPAWN_FLUSH_PERIOD_S:
            self._last_flush_wall_s = now
            self._send_buffers(rec)

    def _send_buffers(self, rec: rr.RecordingStream) -> None:
        for buf in self._buffers.values():
            buf.flush(rec)
        for sbuf in self._scalar_buffers.values():
            sbuf.flush(rec)

    # -- time series and sensors ---------------------------------------------------------------

    def log_scalars(
        self,
        path: str,
        values: float | Sequence[float] | np.ndarray | Mapping[str, float],
        names: Sequence[str] | None = None,
    ) -> None:
        """Log one or more scalars at ``path`` (one plot series each) at the current time.

        ``names`` labels the series (sent once per path, static); a mapping gives names and
        values together. Rows are kept and sent in batches, see ``batch_rows``.
        """
        rec = self._stream()
        if rec is None:
            return
        if isinstance(values, Mapping):
            names = list(values.keys())
            values = list(values.values())
        arr = np.array(values, dtype=np.float64).reshape(-1)  # a copy: the caller may reuse its array
        self._name_series(rec, path, names, arr.size)
        buf = self._scalar_buffers.get(path)
        if buf is None or buf.width != arr.size:
            if buf is not None:
                buf.flush(rec)
            buf = self._scalar_buffers[path] = _ScalarBuffer(path, arr.size)
        if not buf.time_ns:
            self._note(path, "Scalars:scalars")
        buf.time_ns.append(self._time_ns)
        buf.values.append(arr)
        if len(buf.time_ns) >= self._batch_rows:
            buf.flush(rec)
        elif self.spawn:
            self._flush_if_due(rec)

    def log_image(self, path: str, rgb_uint8: np.ndarray) -> None:
        """Log an (H, W, 3) RGB or (H, W, 4) RGBA ``uint8`` image, e.g. from ``mujoco.Renderer``."""
        rec = self._temporal()
        if rec is None:
            return
        img = np.asarray(rgb_uint8)
        if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] not in (3, 4):
            raise ValueError(f"{path}: expected an (H, W, 3|4) uint8 image, got {img.dtype} {img.shape}")
        self._note(path, "Image:buffer")
        rec.log(path, rr.Image(img, color_model="RGB" if img.shape[2] == 3 else "RGBA"))

    def log_depth(self, path: str, depth_m: np.ndarray) -> None:
        """Log an (H, W) depth image in metres (``meter=1``)."""
        rec = self._temporal()
        if rec is None:
            return
        depth = np.asarray(depth_m)
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(
                f"{path}: expected an (H, W) float depth image in m, got {depth.dtype} {depth.shape}"
            )
        self._note(path, "DepthImage:buffer")
        rec.log(path, rr.DepthImage(depth.astype(np.float32, copy=False), meter=1.0))

    def log_segmentation(self, path: str, ids: np.ndarray) -> None:
        """Log an (H, W) integer segmentation image.

        Ids below 0 (MuJoCo's background, -1) are logged as 0, which rerun draws transparent; pass
        ``ids + 1`` to keep object 0 apart from the background.
        """
        rec = self._temporal()
        if rec is None:
            return
        seg = np.asarray(ids)
        if seg.ndim != 2 or not np.issubdtype(seg.dtype, np.integer):
            raise ValueError(f"{path}: expected an (H, W) integer id image, got {seg.dtype} {seg.shape}")
        if seg.size and seg.max() > np.iinfo(np.uint16).max:
            seg = np.maximum(seg, 0).astype(np.uint32)
        else:
            seg = np.maximum(seg, 0).astype(np.uint16)
        self._note(path, "SegmentationImage:buffer")
        rec.log(path, rr.SegmentationImage(seg))

    def log_tensor(self, path: str, array: np.ndarray, dim_names: Sequence[str] | None = None) -> None:
        """Log an n-dimensional array (e.g. a taxel grid per pad) as a rerun tensor."""
        rec = self._temporal()
        if rec is None:
            return
        self._note(path, "Tensor:data")
        rec.log(path, rr.Tensor(np.asarray(array), dim_names=dim_names))

    def log_points2d(
        self, path: str, xy_px: np.ndarray, radii: float | Sequence[float] | np.ndarray | None = None,
        color: Sequence[int] | None = None,
    ) -> None:
        """Log (N, 2) image points in pixels (x right, y down); ``radii`` in pixels (negative:
        screen pixels, the same size at any zoom); ``color`` RGB(A) 0-255 for all of them."""
        rec = self._temporal()
        if rec is None:
            return
        xy = np.asarray(xy_px, dtype=np.float32).reshape(-1, 2)
        self._note(path, "Points2D:positions")
        rec.log(path, rr.Points2D(xy, radii=radii, colors=None if color is None else [list(color)]))

    def log_text(self, path: str, text: str, level: str = "INFO", sequence: tuple[str, int] | None = None) -> None:
        """Log a line of text at the current time (a text-log entry); ``sequence=(timeline, n)`` stamps
        it at step ``n`` of that integer timeline as well, so a layout opening there shows it."""
        self._log_archetype(path, "TextLog:text", rr.TextLog(str(text), level=level), sequence)

    def log_bar_chart(self, path: str, values: Sequence[float] | np.ndarray,
                      sequence: tuple[str, int] | None = None) -> None:
        """Log a 1-D bar chart (e.g. ensemble weights, class probabilities) at the current time;
        ``sequence`` as for :meth:`log_text`."""
        self._log_archetype(path, "BarChart:values", rr.BarChart(np.asarray(values, dtype=np.float64).reshape(-1)),
                            sequence)

    def _log_archetype(self, path: str, component: str, archetype: Any, sequence: tuple[str, int] | None) -> None:
        rec = self._temporal()
        if rec is None:
            return
        if sequence is None:
            self._note(path, component)
            rec.log(path, archetype)
            return
        timeline, n = sequence
        self._note(path, component, (SIM_TIMELINE, timeline))
        rec.set_time(timeline, sequence=int(n))
        rec.log(path, archetype)
        # later rows belong to sim_time alone
        rec.disable_timeline(timeline)

    def log_series(
        self,
        path: str,
        index: Sequence[float] | np.ndarray,
        values: Sequence[float] | np.ndarray,
        names: Sequence[str] | None = None,
        timeline: str = SIM_TIMELINE,
        also: Mapping[str, Sequence[int] | np.ndarray] | None = None,
    ) -> None:
        """Send a whole series at once, column-wise: row ``i`` holds ``values[i]`` at ``index[i]``.

        ``values`` is (n,) or (n, k) (k plot series, labelled by ``names``). On ``sim_time`` the
        index is in seconds (``time_offset_s`` added); any other timeline is an integer sequence
        (``samples``, ``epoch``, ``train_size``, ``round``), for curves whose axis is not time.
        ``also`` gives the same rows on further timelines, so that one entity draws on each of
        them. Non-finite rows are dropped. One ``send_columns`` call instead of one per row.
        """
        rec = self._stream()
        if rec is None:
            return
        vals = np.asarray(values, dtype=np.float64)
        vals = vals.reshape(len(vals), -1)
        keep = np.all(np.isfinite(vals), axis=1)
        indexes = [self._index_column(timeline, index, keep, vals.shape[0])]
        for other, idx in (also or {}).items():
            indexes.append(self._index_column(other, idx, keep, vals.shape[0]))
        self._name_series(rec, path, names, vals.shape[1])
        vals = vals[keep]
        if not len(vals):
            return
        columns = rr.Scalars.columns(scalars=vals.reshape(-1)).partition(np.full(len(vals), vals.shape[1]))
        rec.send_columns(path, indexes=indexes, columns=columns)
        self._note(path, "Scalars:scalars", [timeline, *(also or {})], len(vals))

    def _index_column(self, timeline: str, index, keep: np.ndarray, n: int) -> rr.TimeColumn:
        idx = np.asarray(index)
        if idx.shape != (n,):
            raise ValueError(f"{timeline}: index has shape {idx.shape}, the values have {n} rows")
        if timeline == SIM_TIMELINE:
            t = idx.astype(np.float64)[keep] + self.time_offset_s
            if not np.all(np.isfinite(t)):
                raise ValueError("sim_time index must be finite")
            return rr.TimeColumn(SIM_TIMELINE, duration=np.round(t * 1e9).astype("timedelta64[ns]"))
        if not np.issubdtype(idx.dtype, np.integer):
            if not np.all(np.isfinite(idx)) or not np.all(idx == np.round(idx)):
                raise ValueError(f"timeline {timeline!r} is an integer sequence; got index values {idx[:5]}...")
        return rr.TimeColumn(timeline, sequence=idx.astype(np.int64)[keep])

    def _name_series(self, rec: rr.RecordingStream, path: str, names: Sequence[str] | None, width: int) -> None:
        if names is None or path in self._series_named:
            return
        names = [str(n) for n in names]
        if len(names) != width:
            raise ValueError(f"{path}: {len(names)} names for {width} values")
        rec.log(path, rr.SeriesLines(names=names), static=True)
        self._series_named.add(path)

    def log_points2d_series(self, path: str, times_s: np.ndarray, xy_px: np.ndarray,
                            radii: float | None = None) -> None:
        """One image point per row, (n, 2) pixels at ``times_s`` on ``sim_time``, sent column-wise;
        rows with a non-finite point are dropped."""
        rec = self._stream()
        if rec is None:
            return
        xy = np.asarray(xy_px, dtype=np.float32).reshape(-1, 2)
        keep = np.all(np.isfinite(xy), axis=1)
        if not keep.any():
            return
        index = [self._index_column(SIM_TIMELINE, np.asarray(times_s), keep, len(xy))]
        kwargs: dict[str, Any] = {"positions": xy[keep]}
        if radii is not None:
            kwargs["radii"] = np.full(int(keep.sum()), float(radii), dtype=np.float32)
        n = int(keep.sum())
        rec.send_columns(path, indexes=index, columns=rr.Points2D.columns(**kwargs).partition(np.ones(n, dtype=int)))
        self._note(path, "Points2D:positions", n=n)

    def log_static_text(self, path: str, text: str, markdown: bool = False) -> None:
        """Log a text document that holds for the whole recording (a config, a results table)."""
        rec = self._stream()
        if rec is None:
            return
        media = "text/markdown" if markdown else "text/plain"
        rec.log(path, rr.TextDocument(str(text), media_type=media), static=True)
        self._note(path, "TextDocument:text", None)

    def send_blueprint(self, blueprint: rrb.Blueprint) -> None:
        """Send the viewer layout (see :func:`blueprint_for`); it is stored in the file too and kept
        as :attr:`blueprint` (what tests check the recording against)."""
        self.blueprint = blueprint
        rec = self._stream()
        if rec is None:
            return
        rec.send_blueprint(blueprint, make_active=True, make_default=True)

    # -- lifetime ------------------------------------------------------------------------------

    def flush(self) -> None:
        """Send batched body transforms and wait until rerun has written everything so far."""
        rec = self._stream()
        if rec is None:
            return
        self._send_buffers(rec)
        self._flush_sinks(rec)

    def _flush_sinks(self, rec: rr.RecordingStream) -> None:
        if not self.spawn:
            rec.flush()
            return
        try:
            rec.flush(timeout_sec=_VIEWER_FLUSH_TIMEOUT_S)
        except RuntimeError as err:
            # A viewer that never came up or was closed must not cost the file recording.
            _log.warning("viewer did not take the recording (%s); the file sink is unaffected", err)

    def close(self) -> None:
        """Finish the recording: flush, close the sinks, move the file onto ``path``. Idempotent."""
        rec = self._rec
        if rec is None:
            self._closed = True
            return
        problems = self.layout_problems()
        if problems:
            warnings.warn(RecordingLayoutWarning(
                f"{self.path}: views of the layout with nothing to draw: {'; '.join(problems)}"), stacklevel=2)
        try:
            self._send_buffers(rec)
            self._flush_sinks(rec)
            rec.disconnect()  # closes the file sink, which then writes its footer
        except BaseException:
            self.abort()
            raise
        self._rec = None
        self._closed = True
        if self._finalizer is not None:
            self._finalizer.detach()
        if self._tmp_path is not None and self.path is not None:
            os.replace(self._tmp_path, self.path)
            _log.info("recording written to %s", self.path)

    def abort(self) -> None:
        """Drop the recording: nothing is written to ``path`` (a previous file there is kept)."""
        rec = self._rec
        self._rec = None
        self._closed = True
        self._buffers.clear()
        self._scalar_buffers.clear()
        if self._finalizer is not None:
            self._finalizer.detach()
        if rec is not None:
            _discard(rec, self._tmp_path)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False

    def __repr__(self) -> str:
        sink = "null" if not (self.path or self.spawn) else f"path={self.path}, spawn={self.spawn}"
        return f"Recorder({self.app_id!r}, {sink}, closed={self._closed})"
