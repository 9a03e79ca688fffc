"""What every sensor shares: the physics trace it samples and the state it carries across chunks.

A run hands each sensor, chunk after chunk, the trace of the physics steps it simulated
(:class:`PhysicsChunk`: the state every step started from, the sensor readings MuJoCo computed at
that state, the controls applied during the step). A sensor samples that trace at its stream's
instants ``k / rate_hz``, corrupts the samples with its seeded corruption model and stamps them with
their latency. Everything a sensor needs to continue (the next sample index, filters, drift, held
values) lives on the sensor, so cutting a run into chunks anywhere gives bit for bit the samples of
one long chunk.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from ..streams import TIME_TOLERANCE_S, CorruptionState, StreamData, StreamSpec

__all__ = ["PhysicsChunk", "Sensor", "sensor_slice"]


@dataclass
class PhysicsChunk:
    """The physics steps of one chunk: row i is the state step i started from, at time ``t_s[i]``.

    ``sensordata[i]`` is what MuJoCo's sensors read at that state (computed within the step, under
    the control ``ctrl[i]`` applied during it); ``t_end_s`` is the time after the last step.
    """

    model: mujoco.MjModel
    t_s: np.ndarray
    t_end_s: float
    state: np.ndarray
    sensordata: np.ndarray
    ctrl: np.ndarray
    qacc: np.ndarray

    @property
    def n(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def t_list(self) -> list[float]:
        """``t_s`` as a list of floats (computed once: every sensor of a short chunk searches it)."""
        times = self.__dict__.get("_t_list")
        if times is None:
            times = self.__dict__["_t_list"] = self.t_s.tolist()
        return times

    @property
    def qpos(self) -> np.ndarray:
        return self.state[:, 1:1 + self.model.nq]

    @property
    def qvel(self) -> np.ndarray:
        nq = self.model.nq
        return self.state[:, 1 + nq:1 + nq + self.model.nv]


def sensor_slice(model: mujoco.MjModel, *names: str, owner: str = "stream") -> np.ndarray:
    """sensordata addresses of the named MuJoCo sensors, in order; a missing name raises, listing them."""
    idx: list[int] = []
    for name in names:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid < 0:
            known = [model.sensor(i).name for i in range(model.nsensor)]
            shown = ", ".join(known[:20]) + (" ..." if len(known) > 20 else "")
            raise ValueError(f"{owner}: the scene has no sensor {name!r}; sensors: {shown or 'none'}")
        adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
        idx.extend(range(adr, adr + dim))
    return np.array(idx, dtype=int)


class Sensor:
    """Base of the per-modality sensors: sample instants, the step behind each, corruption state.

    Subclasses implement :meth:`sample`. ``channels`` names the entries of one sample's value.
    """

    modality: ClassVar[str] = ""

    def __init__(self, spec: StreamSpec, scene, rng: np.random.Generator):
        if spec.modality != self.modality:
            raise ValueError(f"stream {spec.name!r}: modality {spec.modality!r} given to a {self.modality} sensor")
        self.spec = spec
        self.scene = scene
        self.model = scene.model
        self.rng = rng
        self.corruption = CorruptionState(spec.corruption, rng)
        self.channels: list[str] = []
        self._next_k: int | None = None

    @property
    def value_shape(self) -> tuple[int, ...]:
        """Shape of one sample's value."""
        return (len(self.channels),)

    value_dtype: ClassVar[type] = np.float64

    def _instant_range(self, chunk: PhysicsChunk) -> tuple[int, int]:
        """``(k0, k1)``: the instants ``k / rate_hz``, k0 <= k < k1, within the chunk and not sampled before
        (the stream's clock moves past them)."""
        rate = self.spec.rate_hz
        eps = TIME_TOLERANCE_S * rate
        k0 = math.ceil(chunk.t_s[0] * rate - eps) if self._next_k is None else self._next_k
        k1 = math.ceil(chunk.t_end_s * rate - eps)
        self._next_k = max(k0, k1)
        return k0, k1

    def instants(self, chunk: PhysicsChunk) -> np.ndarray:
        """This stream's sample instants ``k / rate_hz`` that fall within the chunk, not sampled before."""
        k0, k1 = self._instant_range(chunk)
        if k1 <= k0:
            return np.empty(0)   # no instant in this chunk (a slow stream between a closed loop's ticks)
        return np.arange(k0, k1, dtype=np.int64) / self.spec.rate_hz

    #: at most this many instants in a chunk of at most this many steps are placed from Python (a
    #: closed loop's ticks: a few numpy calls per chunk cost more than the search itself)
    _FEW = 8

    def instants_and_rows(self, chunk: PhysicsChunk) -> tuple[np.ndarray, np.ndarray]:
        """``instants(chunk)`` and ``step_index(chunk, instants)`` together, bit for bit; a short chunk
        is placed with Python floats (the same IEEE divisions, sums and comparisons)."""
        if type(self).instants is not Sensor.instants:
            instants = self.instants(chunk)
            return instants, self.step_index(chunk, instants)
        rate = self.spec.rate_hz
        k0, k1 = self._instant_range(chunk)
        n = chunk.n
        if k1 - k0 > self._FEW or n > self._FEW:
            instants = np.arange(k0, k1, dtype=np.int64) / rate
            return instants, self.step_index(chunk, instants)
        times = chunk.t_list
        values = [k / rate for k in range(k0, k1)]
        rows = [min(max(bisect_right(times, v + TIME_TOLERANCE_S) - 1, 0), n - 1) for v in values]
        return np.array(values, dtype=np.float64), np.array(rows, dtype=np.int64)

    @staticmethod
    def step_index(chunk: PhysicsChunk, instants: np.ndarray) -> np.ndarray:
        """Row of the chunk whose state a sample at each instant sees (the step at or just before it)."""
        idx = np.searchsorted(chunk.t_s, instants + TIME_TOLERANCE_S, side="right") - 1
        # in place: np.clip's argument checks cost more than the clipping of a chunk's indices
        np.maximum(idx, 0, out=idx)
        return np.minimum(idx, chunk.n - 1, out=idx)

    def stream_data(self, instants: np.ndarray, value: np.ndarray, truth: np.ndarray,
                    valid: np.ndarray) -> StreamData:
        return StreamData(self.spec.name, instants, instants + self.spec.delay_s, value, truth, valid,
                          list(self.channels))

    def sample(self, chunk: PhysicsChunk) -> StreamData:  # pragma: no cover - protocol
        raise NotImplementedError

    def close(self) -> None:
        """Release what the sensor holds (renderers are shared and kept)."""
