"""The recorder: the one module of the testbed that talks to rerun.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

__all__ = [
    "Recorder",
    "EntityLog",
    "read_recording",
    "blueprint_for",
    "body_entity_paths",
    "SIM_TIMELINE",
]

_log = logging.getLogger(__name__)

SIM_TIMELINE = "sim_time"

# Half thickness of the slab that stands in for a MuJoCo plane, 1 mm: thin enough to read as a
# surface, thick enough that the viewer does not z-fight it with objects resting on it.
_PLANE_HALF_THICKNESS_M = 0.001
# Half extent drawn for an infinite plane (MuJoCo size 0): 5 m covers every arena of the testbed.
_INFINITE_PLANE_HALF_EXTENT_M = 5.0
# MuJoCo's internal default geom colour; a geom whose rgba is still this takes its material's
# colour (MJCF reference, geom/rgba: "if different from the internal default, it takes precedence
# over the material").
_MJ_DEFAULT_GEOM_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)
# Rows of body transforms and of scalars kept per entity before they are sent as one column
# batch. One ``send_columns`` per entity per batch instead of one ``log`` per entity per row makes
# ``log_bodies`` and ``log_scalars`` one to two orders of magnitude cheaper (measured on the
# development machine: ~700 us vs ~20-35 us per step for 10 bodies; ~50 us vs ~1-5 us per row of
# scalars).
_DEFAULT_BATCH_ROWS = 128
# A live viewer should not lag behind by a whole batch: flush at least this often (wall clock).
_SPAWN_FLUSH_PERIOD_S = 0.1
# How long close() waits for a live viewer to take the last data before giving up on it.
_VIEWER_FLUSH_TIMEOUT_S = 5.0

# rerun ChannelDatatype codes (rerun.encodings.ChannelDatatype) to numpy dtypes, for reading back.
_CHANNEL_DTYPES = {
    6: np.uint8, 7: np.int8, 8: np.uint16, 9: np.int16, 10: np.uint32, 11: np.int32,
    12: np.uint64, 13: np.int64, 33: np.float16, 34: np.float32, 35: np.float64,
}
# rerun ColorModel codes (rerun.encodings.ColorModel) to channel counts: L, RGB, RGBA, BGR, BGRA.
_COLOR_MODEL_CHANNELS = {1: 1, 2: 3, 3: 4, 4: 3, 5: 4}


# ----------------------------------------------------------------------------------------------
# Frame tree
# ----------------------------------------------------------------------------------------------

def _sanitize(name: str) -> str:
    """An entity-path part that needs no escaping: MuJoCo names may hold '/', spaces, etc."""
    return "".join(c if (c.isalnum() or c in "_-.") else "_" for c in name)


def body_entity_paths(model: mujoco.MjModel, root: str = "world") -> list[str]:
    """Entity path of every body of ``model`` (index = body id); the world body is ``root``.

    A body's path is its parent's path plus its sanitised name (characters other than letters,
    digits, ``_-.`` become ``_``; an unnamed body is ``body_<id>``; a clash between siblings gets
    ``_<id>`` appended).

    >>> m = mujoco.MjModel.from_xml_string(
    ...     '<mujoco><worldbody><body name="arm"><geom size=".1"/>'
    ...     '<body name="hand"><geom size=".1"/></body></body></worldbody></mujoco>')
    >>> body_entity_paths(m)
    ['world', 'world/arm', 'world/arm/hand']
    """
    root = root.strip("/")
    if not root:
        raise ValueError("the root entity path must not be empty")
    paths = [root]
    taken: set[str] = {root}
    for b in range(1, model.nbody):
        name = _sanitize(model.body(b).name) or f"body_{b}"
        parent = paths[int(model.body_parentid[b])]
        path = f"{parent}/{name}" if parent else name
        if path in taken:
            path = f"{path}_{b}"
        taken.add(path)
        paths.append(path)
    return paths


@dataclass
class _BodyLayout:
    """Which bodies are recorded under one root, and where."""

    nbody: int
    body_ids: np.ndarray  # (K,) recorded bodies, world body excluded
    parent_ids: np.ndarray  # (K,) their parents
    paths: list[str]  # (K,) entity paths of the recorded bodies


def _resolve_bodies(model: mujoco.MjModel, bodies: Iterable[str | int] | str | int) -> set[int]:
    if isinstance(bodies, (str, int, np.integer)):  # one name, not an iterable of characters
        bodies = [bodies]
    ids: set[int] = set()
    unknown: list[str] = []
    for b in bodies:
        if isinstance(b, (int, np.integer)):
            if not 0 <= int(b) < model.nbody:
                unknown.append(str(b))
            else:
                ids.add(int(b))
            continue
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, str(b))
        if bid < 0:
            unknown.append(repr(b))
        else:
            ids.add(bid)
    if unknown:
        names = [model.body(i).name for i in range(model.nbody)]
        raise ValueError(f"skip_bodies names unknown bodies {', '.join(unknown)}; the model has {names}")
    return ids


def _make_layout(model: mujoco.MjModel, root: str, skip_bodies: Iterable[str | int] = ()) -> _BodyLayout:
    skipped = _resolve_bodies(model, skip_bodies)
    if 0 in skipped:
        raise ValueError("skip_bodies cannot name the world body")
    # A skipped body takes its whole subtree with it: the children's entity paths would run
    # through it, and their transforms are relative to it.
    excluded = np.zeros(model.nbody, dtype=bool)
    for b in range(1, model.nbody):  # parents precede children in MuJoCo's body order
        excluded[b] = b in skipped or excluded[int(model.body_parentid[b])]
    paths = body_entity_paths(model, root)
    ids = np.flatnonzero(~excluded)
    ids = ids[ids > 0]
    return _BodyLayout(
        nbody=model.nbody,
        body_ids=ids,
        parent_ids=model.body_parentid[ids].astype(np.intp),
        paths=[paths[i] for i in ids],
    )


def _conj_product_tensor() -> np.ndarray:
    """T with (conj(a) b)[i] = sum_jk T[i, j, k] a[j] b[k]: a, b in MuJoCo's (w, x, y, z) order,
    the product in rerun's (x, y, z, w) order. One einsum then replaces a dozen small array ops."""
    # Hamilton product p q, p = (w1, v1), q = (w2, v2): (w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2).
    t = np.zeros((4, 4, 4))
    t[0, 0, 0] = 1.0
    for i in range(1, 4):
        t[0, i, i] = -1.0
        t[i, 0, i] = 1.0
        t[i, i, 0] = 1.0
    for i, j, k in ((1, 2, 3), (2, 3, 1), (3, 1, 2)):  # cyclic: e_i = e_j x e_k
        t[i, j, k] = 1.0
        t[i, k, j] = -1.0
    t[:, 1:, :] *= -1.0  # conjugate the left factor: negate its vector part
    return t[[1, 2, 3, 0]]  # (w, x, y, z) -> (x, y, z, w)


_CONJ_PRODUCT_XYZW = _conj_product_tensor()


def _relative_poses(
    xpos: np.ndarray, xquat: np.ndarray, xmat: np.ndarray, layout: _BodyLayout
) -> tuple[np.ndarray, np.ndarray]:
    """Pose of each recorded body in its parent's frame, from world poses of all bodies.

    ``xpos`` (..., nbody, 3), ``xquat`` (..., nbody, 4) in (w, x, y, z), ``xmat`` (..., nbody, 9)
    as in ``mjData``, with any leading batch shape. Returns translations (..., K, 3) and rerun
    (x, y, z, w) quaternions (..., K, 4) for the K recorded bodies:
    p_rel = R_parent^T (x_body - x_parent),  q_rel = conj(q_parent) q_body.
    """
    b, p = layout.body_ids, layout.parent_ids
    r_parent = xmat[..., p, :].reshape(xmat.shape[:-2] + (len(p), 3, 3))
    t_rel = np.einsum("...kji,...kj->...ki", r_parent, xpos[..., b, :] - xpos[..., p, :])
    q_rel = np.einsum("ijk,...nj,...nk->...ni", _CONJ_PRODUCT_XYZW, xquat[..., p, :], xquat[..., b, :])
    return t_rel, q_rel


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


# ----------------------------------------------------------------------------------------------
# Geometry
# ----------------------------------------------------------------------------------------------

def _rgba_u8(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.round(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)


def _geom_rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    rgba = model.geom_rgba[g]
    mat = int(model.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, _MJ_DEFAULT_GEOM_RGBA):
        rgba = model.mat_rgba[mat]
    return _rgba_u8(rgba)


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (the face cross products are twice the face areas)."""
    v0, v1, v2 = (vertices[faces[:, i]] for i in range(3))
    face_n = np.cross(v1 - v0, v2 - v0)
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, faces[:, i], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(norm > 0, norm, 1.0)


def _mesh_archetype(model: mujoco.MjModel, mesh_id: int, color: np.ndarray) -> rr.Mesh3D:
    va, vn = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    fa, fn = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    vertices = np.asarray(model.mesh_vert[va : va + vn], dtype=np.float64)
    faces = np.asarray(model.mesh_face[fa : fa + fn], dtype=np.int64)
    return rr.Mesh3D(
        vertex_positions=vertices.astype(np.float32),
        triangle_indices=faces.astype(np.uint32),
        vertex_normals=_vertex_normals(vertices, faces).astype(np.float32),
        albedo_factor=color,
    )


def _hfield_archetype(model: mujoco.MjModel, hf_id: int, color: np.ndarray) -> rr.Mesh3D:
    """Height field as a triangle grid; MuJoCo's size is (x half, y half, z top, z bottom) in m."""
    nrow, ncol = int(model.hfield_nrow[hf_id]), int(model.hfield_ncol[hf_id])
    sx, sy, sz, _ = model.hfield_size[hf_id]
    adr = int(model.hfield_adr[hf_id])
    elevation = np.asarray(model.hfield_data[adr : adr + nrow * ncol], dtype=np.float64).reshape(nrow, ncol)
    # Rows run along y, columns along x (MJCF reference, hfield).
    xs = np.linspace(-sx, sx, ncol)
    ys = np.linspace(-sy, sy, nrow)
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.stack([gx.ravel(), gy.ravel(), sz * elevation.ravel()], axis=1)
    r, c = np.meshgrid(np.arange(nrow - 1), np.arange(ncol - 1), indexing="ij")
    i00 = (r * ncol + c).ravel()
    i01, i10, i11 = i00 + 1, i00 + ncol, i00 + ncol + 1
    faces = np.concatenate([np.stack([i00, i01, i11], 1), np.stack([i00, i11, i10], 1)])
    return rr.Mesh3D(
        vertex_positions=vertices.astype(np.float32),
        triangle_indices=faces.astype(np.uint32),
        vertex_normals=_vertex_normals(vertices, faces).astype(np.float32),
        albedo_factor=color,
    )


def _geom_archetype(model: mujoco.MjModel, g: int) -> Any | None:
    """A rerun archetype for geom ``g``, in the geom frame; None for types rerun cannot draw.

    MuJoCo sizes (MJCF reference, geom/size): sphere (r), capsule and cylinder (r, half length
    along z), ellipsoid and box (three half sizes), plane (x, y half sizes; 0 means infinite).
    """
    gtype = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=np.float64)
    color = _geom_rgba(model, g)
    solid = rr.components.FillMode.Solid
    t = mujoco.mjtGeom
    if gtype == t.mjGEOM_PLANE:
        half = np.where(size[:2] > 0, size[:2], _INFINITE_PLANE_HALF_EXTENT_M)
        box = rr.Boxes3D(
            half_sizes=[[half[0], half[1], _PLANE_HALF_THICKNESS_M]],
            centers=[[0.0, 0.0, -_PLANE_HALF_THICKNESS_M]],  # top face on the plane
            colors=[color],
            fill_mode=solid,
        )
        return box
    if gtype == t.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode=solid)
    if gtype == t.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size[:3]], colors=[color], fill_mode=solid)
    if gtype == t.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size[:3]], colors=[color], fill_mode=solid)
    if gtype == t.mjGEOM_CAPSULE:
        # rerun's capsule runs from its origin to +length along z; MuJoCo's is centred.
        cap = rr.Capsules3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[color],
            fill_mode=solid,
        )
        return cap
    if gtype == t.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2.0 * size[1]], radii=[size[0]], colors=[color], fill_mode=solid)
    if gtype == t.mjGEOM_MESH:
        return _mesh_archetype(model, int(model.geom_dataid[g]), color)
    if gtype == t.mjGEOM_HFIELD:
        return _hfield_archetype(model, int(model.geom_dataid[g]), color)
    return None


# ----------------------------------------------------------------------------------------------
# Recorder
# ----------------------------------------------------------------------------------------------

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
        if names is not None and path not in self._series_named:
            names = [str(n) for n in names]
            if len(names) != arr.size:
                raise ValueError(f"{path}: {len(names)} names for {arr.size} values")
            rec.log(path, rr.SeriesLines(names=names), static=True)
            self._series_named.add(path)
        buf = self._scalar_buffers.get(path)
        if buf is None or buf.width != arr.size:
            if buf is not None:
                buf.flush(rec)
            buf = self._scalar_buffers[path] = _ScalarBuffer(path, arr.size)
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
        rec.log(path, rr.SegmentationImage(seg))

    def log_tensor(self, path: str, array: np.ndarray, dim_names: Sequence[str] | None = None) -> None:
        """Log an n-dimensional array (e.g. a taxel grid per pad) as a rerun tensor."""
        rec = self._temporal()
        if rec is None:
            return
        rec.log(path, rr.Tensor(np.asarray(array), dim_names=dim_names))

    def log_points2d(
        self, path: str, xy_px: np.ndarray, radii: float | Sequence[float] | np.ndarray | None = None
    ) -> None:
        """Log (N, 2) image points in pixels (x right, y down); ``radii`` in pixels."""
        rec = self._temporal()
        if rec is None:
            return
        xy = np.asarray(xy_px, dtype=np.float32).reshape(-1, 2)
        rec.log(path, rr.Points2D(xy, radii=radii))

    def log_text(self, path: str, text: str, level: str = "INFO") -> None:
        """Log a line of text at the current time (a text-log entry)."""
        rec = self._temporal()
        if rec is None:
            return
        rec.log(path, rr.TextLog(str(text), level=level))

    def log_bar_chart(self, path: str, values: Sequence[float] | np.ndarray) -> None:
        """Log a 1-D bar chart (e.g. ensemble weights, class probabilities) at the current time."""
        rec = self._temporal()
        if rec is None:
            return
        rec.log(path, rr.BarChart(np.asarray(values, dtype=np.float64).reshape(-1)))

    def log_curve(self, path: str, x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                  label: str | None = None, color: Sequence[int] | None = None) -> None:
        """A static 2-D curve (a line strip through ``(x, y)``), for plots whose axis is not time.

        Used for learning curves, e.g. log10 NMSE against log10 training size; open the entity in a
        2-D view. Non-finite points are dropped.
        """
        rec = self._stream()
        if rec is None:
            return
        pts = np.column_stack([np.asarray(x, dtype=np.float32), np.asarray(y, dtype=np.float32)])
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        kwargs: dict[str, Any] = {}
        if label is not None:
            kwargs["labels"] = [label]
        if color is not None:
            kwargs["colors"] = [list(color)]
        rec.log(path.strip("/"), rr.LineStrips2D([pts], **kwargs), rr.Points2D(pts, radii=0.02), static=True)

    def log_static_text(self, path: str, text: str, markdown: bool = False) -> None:
        """Log a text document that holds for the whole recording (a config, a results table)."""
        rec = self._stream()
        if rec is None:
            return
        media = "text/markdown" if markdown else "text/plain"
        rec.log(path, rr.TextDocument(str(text), media_type=media), static=True)

    def send_blueprint(self, blueprint: rrb.Blueprint) -> None:
        """Send the viewer layout (see :func:`blueprint_for`); it is stored in the file too."""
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


# ----------------------------------------------------------------------------------------------
# Blueprint
# ----------------------------------------------------------------------------------------------

DEFAULT_IMAGE_PATHS = ("sensors/rgb", "sensors/depth", "sensors/vision")


def blueprint_for(
    plots: Sequence[str | Mapping[str, Any]] = (),
    images: Sequence[str] = DEFAULT_IMAGE_PATHS,
    world: str | None = "world",
    text_logs: Sequence[str] = (),
    bar_charts: Sequence[str] = (),
) -> rrb.Blueprint:
    """A viewer layout: the 3D ``world`` on the left, camera images top right, plots below.

    ``plots`` entries are either an entity path (one time-series view of that subtree, named by
    the path) or a mapping ``{"name": str, "paths": [str, ...]}`` (one view over several paths).
    Empty groups are left out. Bar charts and text logs go to the right column under the images.

    >>> bp = blueprint_for(plots=["metrics/aer", {"name": "F/T", "paths": ["sensors/wrench"]}])
    >>> isinstance(bp, rrb.Blueprint)
    True
    """
    right: list[Any] = [rrb.Spatial2DView(origin=p, name=p.rsplit("/", 1)[-1]) for p in images]
    right += [rrb.BarChartView(origin=p, name=p) for p in bar_charts]
    right += [rrb.TextLogView(origin=p, name=p) for p in text_logs]
    plot_views: list[Any] = []
    for entry in plots:
        if isinstance(entry, str):
            plot_views.append(rrb.TimeSeriesView(origin=entry, name=entry))
            continue
        paths = [str(p).strip("/") for p in entry["paths"]]
        contents = [f"+ /{p}/**" for p in paths]
        plot_views.append(rrb.TimeSeriesView(origin="/", contents=contents, name=entry.get("name", paths[0])))

    top: list[Any] = []
    if world is not None:
        top.append(rrb.Spatial3DView(origin=world, name="3D"))
    if right:
        top.append(rrb.Grid(*right) if len(right) > 1 else right[0])
    rows: list[Any] = []
    if top:
        rows.append(rrb.Horizontal(*top, column_shares=[2, 1][: len(top)]) if len(top) > 1 else top[0])
    if plot_views:
        rows.append(rrb.Grid(*plot_views) if len(plot_views) > 1 else plot_views[0])
    if not rows:
        raise ValueError("blueprint_for needs at least one of world, images, plots, text_logs, bar_charts")
    layout = rrb.Vertical(*rows, row_shares=[3, 2][: len(rows)]) if len(rows) > 1 else rows[0]
    return rrb.Blueprint(layout, collapse_panels=False)


# ----------------------------------------------------------------------------------------------
# Reading back
# ----------------------------------------------------------------------------------------------

@dataclass
class EntityLog:
    """What one entity path holds in a recording.

    ``times_s`` are the ``sim_time`` stamps (seconds) of its temporal rows in time order (ties in
    log order); ``columns[component][i]`` is the value of ``component`` (rerun's
    ``Archetype:field`` name, e.g. ``"Scalars:scalars"``) at row ``i``, or None where that row did
    not set it. ``static`` holds the static components. Values are numpy arrays (one entry per
    instance), lists of strings, or, for struct components, lists of dicts.
    """

    path: str
    times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    columns: dict[str, list[Any]] = field(default_factory=dict)
    static: dict[str, Any] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        """Number of rows on the ``sim_time`` timeline."""
        return int(self.times_s.size)

    def components(self) -> list[str]:
        return sorted(set(self.columns) | set(self.static))

    def _stack(self, component: str) -> np.ndarray:
        rows = self.columns.get(component)
        if rows is None:
            raise KeyError(f"{self.path} has no rows of {component}; it has {self.components()}")
        if any(r is None for r in rows):
            raise ValueError(f"{self.path}: some rows do not set {component}")
        return np.stack([np.asarray(r) for r in rows]) if rows else np.zeros((0,))

    def scalars(self) -> np.ndarray:
        """(n_rows, n_series) values logged by ``log_scalars``."""
        return self._stack("Scalars:scalars").astype(np.float64)

    def translations(self) -> np.ndarray:
        """(n_rows, 3) translations of the entity's ``Transform3D`` rows, m."""
        return self._stack("Transform3D:translation").reshape(-1, 3).astype(np.float64)

    def quaternions(self) -> np.ndarray:
        """(n_rows, 4) rotations of the entity's ``Transform3D`` rows, (x, y, z, w)."""
        return self._stack("Transform3D:quaternion").reshape(-1, 4).astype(np.float64)

    def images(self) -> list[np.ndarray]:
        """The image rows (``Image``, ``DepthImage`` or ``SegmentationImage``) as numpy arrays."""
        for arch in ("Image", "DepthImage", "SegmentationImage"):
            if f"{arch}:buffer" in self.columns:
                return [
                    _decode_image(buf, fmt)
                    for buf, fmt in zip(self.columns[f"{arch}:buffer"], self.columns[f"{arch}:format"])
                ]
        raise KeyError(f"{self.path} holds no image rows; it has {self.components()}")

    def tensors(self) -> list[np.ndarray]:
        """The ``Tensor`` (or ``BarChart``) rows as numpy arrays of their logged shape."""
        for comp in ("Tensor:data", "BarChart:values"):
            if comp in self.columns:
                return [_decode_tensor(v[0]) for v in self.columns[comp]]
        raise KeyError(f"{self.path} holds no tensor rows; it has {self.components()}")


def _decode_image(buffer: Any, fmt: Any) -> np.ndarray:
    f = fmt[0]
    raw = np.asarray(buffer[0], dtype=np.uint8)
    dtype = _CHANNEL_DTYPES[int(f["channel_datatype"])]
    channels = _COLOR_MODEL_CHANNELS.get(f["color_model"], 1) if f["color_model"] is not None else 1
    img = raw.view(dtype).reshape(int(f["height"]), int(f["width"]), channels)
    return img[:, :, 0] if channels == 1 else img


def _decode_tensor(value: Mapping[str, Any]) -> np.ndarray:
    return np.asarray(value["buffer"]).reshape([int(s) for s in value["shape"]])


def _is_plain(t: pa.DataType) -> bool:
    return pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_boolean(t)


def _is_list(t: pa.DataType) -> bool:
    return pa.types.is_list(t) or pa.types.is_large_list(t)


def _split(values: np.ndarray, offsets: np.ndarray, valid: np.ndarray) -> list[Any]:
    return [values[offsets[i] : offsets[i + 1]] if valid[i] else None for i in range(len(valid))]


def _decode_column(col: pa.Array) -> list[Any]:
    """Per row: None, or the row's instances as numpy (numbers) or Python objects (others).

    Numeric columns are converted in one piece and cut at the list offsets, so reading back a
    long run stays fast.
    """
    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if not _is_list(col.type):
        return col.to_pylist()
    inner = col.type.value_type
    valid = col.is_valid().to_numpy(zero_copy_only=False)
    offsets = col.offsets.to_numpy()
    values = col.values  # offsets index into the unsliced child array
    if _is_plain(inner):
        return _split(values.to_numpy(zero_copy_only=False), offsets, valid)
    if pa.types.is_fixed_size_list(inner) and _is_plain(inner.value_type):
        flat = values.flatten().to_numpy(zero_copy_only=False).reshape(-1, inner.list_size)
        return _split(flat, offsets, valid)
    if _is_list(inner) and _is_plain(inner.value_type):
        # A list of variable-length instances per row (image buffers): one array per instance.
        flat = values.values.to_numpy(zero_copy_only=False)
        inner_off = values.offsets.to_numpy()
        instances = [flat[inner_off[j] : inner_off[j + 1]] for j in range(len(values))]
        return [instances[offsets[i] : offsets[i + 1]] if valid[i] else None for i in range(len(valid))]
    return [values[offsets[i] : offsets[i + 1]].to_pylist() if valid[i] else None for i in range(len(valid))]


def read_recording(path: str | os.PathLike[str]) -> dict[str, EntityLog]:
    """Read a ``.rrd`` file back: entity path (no leading '/') -> :class:`EntityLog`.

    Rows on timelines other than ``sim_time`` only are skipped; rerun's internal entities
    (``__properties`` and the like) are left out.
    """
    reader = RrdReader(str(path))
    pending: dict[str, list[tuple[np.ndarray, list[bytes], dict[str, list[Any]]]]] = {}
    logs: dict[str, EntityLog] = {}
    for chunk in reader.store().stream().to_chunks():
        entity = str(chunk.entity_path).strip("/")
        if entity.startswith("__"):
            continue
        log = logs.setdefault(entity, EntityLog(path=entity))
        batch = chunk.to_record_batch()
        data_names = [
            f.name for f in batch.schema
            if (f.metadata or {}).get(b"rerun:kind") == b"data"
        ]
        if chunk.is_static:
            for name in data_names:
                decoded = _decode_column(batch.column(name))
                if decoded and decoded[-1] is not None:
                    log.static[name] = decoded[-1]
            continue
        if SIM_TIMELINE not in batch.schema.names:
            continue
        times_ns = batch.column(SIM_TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False)
        row_ids = batch.column("rerun.controls.RowId").to_pylist()
        columns = {name: _decode_column(batch.column(name)) for name in data_names}
        pending.setdefault(entity, []).append((times_ns, row_ids, columns))

    for entity, parts in pending.items():
        times = np.concatenate([p[0] for p in parts])
        row_ids = [r for p in parts for r in p[1]]
        names = sorted({n for p in parts for n in p[2]})
        merged: dict[str, list[Any]] = {n: [] for n in names}
        for t, _, cols in parts:
            for n in names:
                merged[n].extend(cols.get(n, [None] * len(t)))
        # Row ids are time-ordered (TUIDs, big-endian), so they break ties in log order.
        order = sorted(range(len(times)), key=lambda i: (int(times[i]), row_ids[i]))
        log = logs[entity]
        log.times_s = times[order].astype(np.float64) * 1e-9
        log.columns = {n: [merged[n][i] for i in order] for n in names}
    return logs
