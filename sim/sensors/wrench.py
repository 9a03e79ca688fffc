"""Force/torque sensing: MuJoCo ``force``/``torque`` site sensors read by a sampling ADC.

Each sample holds the reading of the physics step at or just before its instant (a sample-and-hold
converter on the sensor's own clock), so a stream at any rate pairs with proprioception by time.
Value = [fx, fy, fz, tx, ty, tz] (N, N m) in the sensor site frame, or [fx, fy, fz] when the scene
names only a force sensor (``options["torque_sensor"] = None``).
"""

from __future__ import annotations

import numpy as np

from .base import PhysicsChunk, Sensor, sensor_slice

__all__ = ["WrenchSensor"]


class WrenchSensor(Sensor):
    modality = "wrench"

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        force = spec.options.get("force_sensor", "ft_force")
        torque = spec.options.get("torque_sensor", "ft_torque")
        names = [force] + ([torque] if torque else [])
        self.idx = sensor_slice(scene.model, *names, owner=f"stream {spec.name!r}")
        self.channels = ["fx", "fy", "fz"] + (["tx", "ty", "tz"] if torque else [])
        # adjacent sensors (the usual force-then-torque pair) are one slice of sensordata: one gather per chunk
        adjacent = len(self.idx) and np.array_equal(self.idx, np.arange(self.idx[0], self.idx[0] + len(self.idx)))
        self._columns = slice(int(self.idx[0]), int(self.idx[0]) + len(self.idx)) if adjacent else self.idx

    def sample(self, chunk: PhysicsChunk):
        instants, rows = self.instants_and_rows(chunk)
        truth = chunk.sensordata[rows, self._columns] if isinstance(self._columns, slice) else \
            chunk.sensordata[rows][:, self._columns]
        value, valid = self.corruption.apply(truth, instants)
        return self.stream_data(instants, value, truth, valid)
