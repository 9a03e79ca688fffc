"""Touch on the hands: the Barrett hand's tactile pads (``tactile``) and skin taxels (``touch``).

``TactileSensor`` uses :class:`sim.tactile.TactileReader` (the taxel caps' contact sensors and the
spread kernel) on the sensor readings of each sampled step; value = (4, 3, 8) taxel forces in N, pads
``sim.tactile.PADS``. With ``options["reading_chain"] = "cells"`` the value is the reading of the pads'
capacitive cells (:class:`sim.sensor_models.TactileCellModel`: per-cell gain spread and dead cells drawn
once per sensor, white noise, hysteresis, saturation at full scale, quantisation), with the fields of
that model as options (``gain_spread_rel``, ``noise_std_n``, ``hysteresis_rel``, ``dead_cell_prob``,
``full_scale_n_per_cm2``, ``resolution_n_per_cm2``) and each cell's own area; the chain's state (the
hysteresis of every cell, its noise generator) is carried from sample to sample and chunk to chunk, so
a continued run reads what one long run reads. The stream's ``Corruption`` then applies on top of it
(identity by default). ``TouchSensor`` reads a list of skin taxels (the arm's hand in the keyboard
scene) and binarises them, as paper 002 does (eqs. 11-13).
"""

from __future__ import annotations

import numpy as np

from ..streams import all_valid
from .base import PhysicsChunk, Sensor

__all__ = ["TactileSensor", "TouchSensor", "CELL_OPTIONS", "cell_chain"]


class TactileSensor(Sensor):
    modality = "tactile"

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        from ..tactile import PADS, TactileReader

        kwargs = {}
        if "spread_sigma_taxels" in spec.options:
            kwargs["spread_sigma_taxels"] = float(spec.options["spread_sigma_taxels"])
        self.reader = TactileReader(scene.model, **kwargs)
        self.shape = self.reader.sensor_adr.shape
        self.channels = list(PADS)
        self.cells = None
        self._plain = spec.corruption.is_identity
        #: rows of the last chunk that the last samples read (for subclasses that keep more of the state)
        self.last_rows = np.zeros(0, dtype=np.int64)
        chain = spec.options.get("reading_chain")
        if chain == "cells":
            self.cells = cell_chain(spec, self.reader.cell_area_cm2).stream(self.value_shape, rng.spawn(1)[0])
        elif chain is not None:
            raise ValueError(f"stream {spec.name!r}: reading_chain must be 'cells' or absent, got {chain!r}")

    @property
    def value_shape(self) -> tuple[int, ...]:
        return (self.shape[0],) + tuple(self.reader.centres_m.shape[1:3])

    def sample(self, chunk: PhysicsChunk):
        instants, self.last_rows = self.instants_and_rows(chunk)
        if len(self.last_rows) == 1:
            # one scan: its row is read in place (copying the whole sensordata row costs more than the taxels)
            raw = self.reader.taxels_from_sensordata(chunk.sensordata[int(self.last_rows[0])])[None]
        else:
            raw = self.reader.taxels_from_sensordata(chunk.sensordata[self.last_rows])
        spread = raw @ self.reader._kernel_t
        truth = spread.reshape((len(instants), self.shape[0]) + tuple(self.reader.centres_m.shape[1:3]))
        if self.cells is None:
            value, valid = self.corruption.apply(truth, instants)
            return self.stream_data(instants, value, np.asarray(truth), valid)
        reading = self.cells.read_series(truth)
        if self._plain:
            return self.stream_data(instants, reading, np.asarray(truth), all_valid(len(instants)))
        value, valid = self.corruption.apply(reading, instants)
        return self.stream_data(instants, value, np.asarray(truth), valid)


#: the options of ``reading_chain = "cells"`` and their defaults (``TactileCellModel``'s BH8-280 figures)
CELL_OPTIONS = ("full_scale_n_per_cm2", "resolution_n_per_cm2", "gain_spread_rel", "noise_std_n", "hysteresis_rel",
                "dead_cell_prob")


def cell_chain(spec, cell_area_cm2: np.ndarray):
    """The :class:`sim.sensor_models.TactileCellModel` a tactile stream's options describe."""
    from ..sensor_models import TactileCellModel

    params = {k: float(spec.options[k]) for k in CELL_OPTIONS if k in spec.options}
    try:
        return TactileCellModel(cell_area_cm2=cell_area_cm2, **params)
    except ValueError as exc:
        raise ValueError(f"stream {spec.name!r}: {exc}") from None


class TouchSensor(Sensor):
    """Skin touch (paper 002, eqs. 11-13): binarised pressure of each taxel and their mean.

    Reads the MuJoCo ``touch`` sensors named in ``options["taxels"]`` (default the scene's
    ``info["taxels"]``): the normal force (N) of the contacts inside each taxel's site. A taxel is
    pressed (1) when its force exceeds ``options["threshold_n"]`` (default 0.05 N, a light touch),
    else 0; the value is ``[p_1, ..., p_n, p]`` with ``p = (1/n) sum_l p_l`` (eq. 13's p).
    Corruption applies to the forces before the threshold; truth is the binarised true force.
    """

    modality = "touch"

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        from .base import sensor_slice

        names = list(spec.options.get("taxels") or scene.info.get("taxels", []))
        if not names:
            raise ValueError(f"stream {spec.name!r}: no taxels (set options['taxels'] or scene.info['taxels'])")
        self.idx = sensor_slice(scene.model, *names, owner=f"stream {spec.name!r}")
        self.threshold_n = float(spec.options.get("threshold_n", 0.05))
        if not self.threshold_n > 0:
            raise ValueError(f"stream {spec.name!r}: threshold_n must be > 0 N, got {self.threshold_n}")
        self.channels = list(names) + ["p_mean"]

    def _binarise(self, force: np.ndarray) -> np.ndarray:
        pressed = (force > self.threshold_n).astype(float)
        return np.hstack([pressed, pressed.mean(axis=1, keepdims=True)])

    def sample(self, chunk: PhysicsChunk):
        instants = self.instants(chunk)
        force = chunk.sensordata[self.step_index(chunk, instants)][:, self.idx]
        sensed, valid = self.corruption.apply(force, instants)
        return self.stream_data(instants, self._binarise(sensed), self._binarise(force), valid)
