"""Reading a ``.rrd`` recording back into numpy: what tests use to check what a run wrote."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from .timelines import SIM_TIMELINE

# rerun ChannelDatatype codes (rerun.encodings.ChannelDatatype) to numpy dtypes, for reading back.
_CHANNEL_DTYPES = {
    6: np.uint8, 7: np.int8, 8: np.uint16, 9: np.int16, 10: np.uint32, 11: np.int32,
    12: np.uint64, 13: np.int64, 33: np.float16, 34: np.float32, 35: np.float64,
}
# rerun ColorModel codes (rerun.encodings.ColorModel) to channel counts: L, RGB, RGBA, BGR, BGRA.
_COLOR_MODEL_CHANNELS = {1: 1, 2: 3, 3: 4, 4: 3, 5: 4}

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
    #: rows per timeline (any timeline, ``sim_time`` included)
    timelines: dict[str, int] = field(default_factory=dict)
    #: per timeline other than ``sim_time``: (index values, {component: per-row values}) in index order
    other: dict[str, tuple[np.ndarray, dict[str, list[Any]]]] = field(default_factory=dict)
    _components_on: dict[str, set[str]] = field(default_factory=dict, repr=False)

    def rows_with(self, component: str, timeline: str) -> bool:
        """Whether some row on ``timeline`` sets ``component``."""
        return component in self._components_on.get(timeline, set())

    def series(self, timeline: str) -> tuple[np.ndarray, np.ndarray]:
        """(index, values (n, k)) of the ``Scalars`` rows on a timeline other than ``sim_time``."""
        if timeline not in self.other:
            raise KeyError(f"{self.path} has no rows on {timeline!r}; it has {sorted(self.timelines)}")
        index, cols = self.other[timeline]
        rows = cols.get("Scalars:scalars")
        if rows is None:
            raise KeyError(f"{self.path} has no Scalars rows on {timeline!r}")
        return index, np.stack([np.asarray(r, dtype=np.float64) for r in rows])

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

    ``times_s``/``columns`` hold the rows on ``sim_time``; rows on other timelines are in
    ``EntityLog.other`` (see :meth:`EntityLog.series`). rerun's internal entities
    (``__properties`` and the like) are left out.
    """
    reader = RrdReader(str(path))
    pending: dict[str, list[tuple[np.ndarray, list[bytes], dict[str, list[Any]]]]] = {}
    logs: dict[str, EntityLog] = {}
    other_parts: dict[tuple[str, str], list[tuple[np.ndarray, dict[str, list[Any]]]]] = {}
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
        index_names = [f.name for f in batch.schema if (f.metadata or {}).get(b"rerun:kind") == b"index"]
        columns = {name: _decode_column(batch.column(name)) for name in data_names}
        set_here = {name for name, rows in columns.items() if any(r is not None for r in rows)}
        for tl in index_names:
            log.timelines[tl] = log.timelines.get(tl, 0) + batch.num_rows
            log._components_on.setdefault(tl, set()).update(set_here)
            if tl != SIM_TIMELINE:
                idx = batch.column(tl).cast(pa.int64()).to_numpy(zero_copy_only=False)
                other_parts.setdefault((entity, tl), []).append((idx, columns))
        if SIM_TIMELINE not in index_names:
            continue
        times_ns = batch.column(SIM_TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False)
        row_ids = batch.column("rerun.controls.RowId").to_pylist()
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
    for (entity, tl), parts in other_parts.items():
        idx = np.concatenate([p[0] for p in parts])
        names = sorted({n for p in parts for n in p[1]})
        merged = {n: [v for p in parts for v in p[1].get(n, [None] * len(p[0]))] for n in names}
        order = np.argsort(idx, kind="stable")
        logs[entity].other[tl] = (idx[order], {n: [merged[n][i] for i in order] for n in names})
    return logs
