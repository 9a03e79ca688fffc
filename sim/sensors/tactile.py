"""Touch on the hands: the Barrett hand's tactile pads (``tactile``) and skin taxels (``touch``).

``TactileSensor`` uses :class:`TactileReader` (the taxel caps' contact sensors and the
spread kernel) on the sensor readings of each sampled step; value = (4, 3, 8) taxel forces in N, pads
``PADS``. With ``options["reading_chain"] = "cells"`` the value is the reading of the pads'
capacitive cells (:class:`TactileCellModel`: per-cell gain spread and dead cells drawn
once per sensor, white noise, hysteresis, saturation at full scale, quantisation), with the fields of
that model as options (``gain_spread_rel``, ``noise_std_n``, ``hysteresis_rel``, ``dead_cell_prob``,
``full_scale_n_per_cm2``, ``resolution_n_per_cm2``) and each cell's own area; the chain's state (the
hysteresis of every cell, its noise generator) is carried from sample to sample and chunk to chunk, so
a continued run reads what one long run reads. The stream's ``Corruption`` then applies on top of it
(identity by default). ``TouchSensor`` reads a list of skin taxels (the arm's hand in the keyboard
scene) and binarises them, as paper 002 does (eqs. 11-13).

Taxel forces (``TactileReader``). Each pad (the three distal links and the palm) is a 3 x 8 grid of box
caps that tile the link's inner face (``models/bhand/bhand.xml``). Each cap has a MuJoCo ``contact``
sensor (``geom1`` = the cap, ``data="force"``, up to 8 contacts): a taxel reads the sum of the normal
components of the contacts on its own cap. A contact belongs to exactly one geom of the hand, so every
contact on a pad's face passes through exactly one taxel and the summed taxel force is the normal
contact force on the face; and since the value is in ``sensordata``, it is in every recorded physics
trace (``taxels_from_sensordata``). (MuJoCo ``touch`` sites were used before; a touch sensor counts a
contact whose normal ray crosses its site, so a box edge lying across two caps was counted by both and a
load below the first row by none.) ``link_normal_force`` computes the normal force on each pad's whole
link independently with ``mj_contactForce``, contact by contact, for the dataset's audit.

Rigid taxel caps make a small indenter light only the one or two caps it touches. A real pad is covered
by an elastomer skin that spreads a point load over neighbouring cells; the reader models this with a
point-spread kernel over the taxel grid: a load on taxel ``s`` is shared by the taxels ``t`` with
``|row_t - row_s| <= 1`` and ``|col_t - col_s| <= 1`` in proportion to
``exp(-d_ts^2 / (2 sigma^2))`` (``d`` in taxel pitches), renormalised over the taxels that exist, so the
total normal force is preserved exactly (a load at the pad edge is not lost off the grid).

Pad order everywhere: ``PADS = ("f1", "f2", "f3", "palm")``. Rows run across the pad (3), columns
along it (8): on a finger from the distal joint to the tip, on the palm from finger 3 toward fingers 1/2.

The cells' reading chain (``TactileCellModel``): , the capacitive pads of the BH8-280 (Pressure Profile Systems cells):
full scale 10 N/cm^2 and a resolution of 0.01 N/cm^2 (Barrett BH8-280 specification), converted to
newtons with each cell's area; a per-cell gain drawn once per sensor (log-normal spread
``gain_spread_rel``, estimate 5 %: capacitive cells are calibrated per pad, not per cell), white
noise of ``noise_std_n``, hysteresis as a play operator of half width ``hysteresis_rel`` of full scale
(estimate 2 %: the elastomer dielectric's loading and unloading curves differ by a few percent of full
scale), saturation at full scale, quantisation to the resolution, and optional dead cells that read 0.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import mujoco
import numpy as np

from ..streams import all_valid
from .base import PhysicsChunk, Sensor, sensor_slice

__all__ = ["TactileSensor", "TouchSensor", "HandTactileSensor", "CELL_OPTIONS", "cell_chain", "PADS", "N_ROWS",
           "N_COLS", "TactileReader", "read_taxels", "spread_kernel", "link_normal_force", "TactileCellModel",
           "TactileCellStream"]


class TactileSensor(Sensor):
    modality = "tactile"

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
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
    """The :class:`sim.sensors.tactile.TactileCellModel` a tactile stream's options describe."""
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


PADS = ("f1", "f2", "f3", "palm")



N_ROWS = 3



N_COLS = 8



# Skin spread width in taxel pitches. 0.7 lets a 1 cm sphere light a 3 x 3 blob while a flat plate's
# image stays flat (chosen by measurement, see models/bhand/README.md).
DEFAULT_SPREAD_SIGMA_TAXELS = 0.7



def spread_kernel(sigma_taxels: float = DEFAULT_SPREAD_SIGMA_TAXELS, n_rows: int = N_ROWS,
                  n_cols: int = N_COLS) -> np.ndarray:
    """Point-spread matrix ``K`` (n, n) with ``n = n_rows * n_cols``: ``spread = K @ raw``.

    Column ``s`` holds the share of a load on taxel ``s`` that each taxel reports; every column sums to 1.
    ``sigma_taxels = 0`` gives the identity (rigid taxels, no skin).
    """
    if sigma_taxels < 0:
        raise ValueError(f"spread_kernel: sigma_taxels must be >= 0, got {sigma_taxels}")
    n = n_rows * n_cols
    if sigma_taxels == 0:
        return np.eye(n)
    r, c = np.divmod(np.arange(n), n_cols)
    dr = r[:, None] - r[None, :]
    dc = c[:, None] - c[None, :]
    k = np.exp(-(dr**2 + dc**2) / (2.0 * sigma_taxels**2))
    k[(np.abs(dr) > 1) | (np.abs(dc) > 1)] = 0.0
    return k / k.sum(axis=0, keepdims=True)



class TactileReader:
    """Reads the four tactile pads of a model that contains ``models/bhand/bhand.xml``.

    The hand may be attached under a name prefix (``"hand/"``); the reader finds it from the sensor
    names. Sensor addresses are looked up once, so ``read`` is a single gather and one matrix product.
    """

    def __init__(self, model: mujoco.MjModel, spread_sigma_taxels: float = DEFAULT_SPREAD_SIGMA_TAXELS):
        self.prefix = self._find_prefix(model)
        geom_ids = np.empty((len(PADS), N_ROWS * N_COLS), dtype=np.int64)
        sensor_adr = np.empty_like(geom_ids)
        n_slots = None
        for p, pad in enumerate(PADS):
            for i in range(N_ROWS):
                for j in range(N_COLS):
                    name = f"{self.prefix}{pad}_tax_{i}_{j}"
                    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
                    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
                    if gid < 0 or sid < 0:
                        raise ValueError(f"TactileReader: model has no taxel geom and sensor named {name!r}")
                    if model.sensor_type[sid] != mujoco.mjtSensor.mjSENS_CONTACT or model.sensor_dim[sid] % 3:
                        raise ValueError(f"TactileReader: sensor {name!r} is not a contact sensor of forces")
                    slots = int(model.sensor_dim[sid]) // 3
                    if n_slots not in (None, slots):
                        raise ValueError(f"TactileReader: sensor {name!r} has {slots} contact slots, not {n_slots}")
                    n_slots = slots
                    geom_ids[p, i * N_COLS + j] = gid
                    sensor_adr[p, i * N_COLS + j] = model.sensor_adr[sid]
        self.geom_ids = geom_ids
        self.sensor_adr = sensor_adr
        #: sensordata index of every slot's normal force, (4, 24, slots)
        self.normal_idx = sensor_adr[..., None] + 3 * np.arange(n_slots)
        # geom id -> flat taxel index (pad * 24 + cell), -1 for every other geom
        self.taxel_of_geom = np.full(model.ngeom, -1, dtype=np.int64)
        self.taxel_of_geom[geom_ids.ravel()] = np.arange(geom_ids.size)
        self.pad_site_ids = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{self.prefix}{pad}_pad") for pad in PADS])
        if np.any(self.pad_site_ids < 0):
            raise ValueError("TactileReader: model lacks the pad frame sites <pad>_pad")
        self.pad_body_ids = np.array([model.geom_bodyid[geom_ids[p, 0]] for p in range(len(PADS))])
        self.spread_sigma_taxels = float(spread_sigma_taxels)
        self.kernel = spread_kernel(spread_sigma_taxels)
        self._kernel_t = np.ascontiguousarray(self.kernel.T)
        self.centres_m = self._pad_centres(model)
        # face area of each cap, cm^2 (fingers: the cap's y-z face; palm: its x-y face)
        size = model.geom_size[geom_ids]
        area_m2 = np.where(np.array([pad == "palm" for pad in PADS])[:, None],
                           4.0 * size[..., 0] * size[..., 1], 4.0 * size[..., 1] * size[..., 2])
        self.cell_area_cm2 = (area_m2 * 1e4).reshape(len(PADS), N_ROWS, N_COLS)

    @staticmethod
    def _find_prefix(model: mujoco.MjModel) -> str:
        suffix = "f1_tax_0_0"
        for sid in range(model.nsensor):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, sid) or ""
            if name.endswith(suffix):
                return name[: -len(suffix)]
        raise ValueError("TactileReader: no taxel sensors (…f1_tax_0_0) in the model; "
                         "is models/bhand/bhand.xml part of it?")

    def _pad_centres(self, model: mujoco.MjModel) -> np.ndarray:
        """Taxel centres (4, 3, 8, 2) in metres in each pad's 2-D frame (row axis, column axis).

        Finger pads: row axis = link y (across), column axis = link z (along). Palm: row axis = palm y,
        column axis = palm x. Origin at the pad frame site.
        """
        out = np.empty((len(PADS), N_ROWS, N_COLS, 2))
        for p in range(len(PADS)):
            site_pos = model.site_pos[self.pad_site_ids[p]]
            rel = model.geom_pos[self.geom_ids[p]] - site_pos
            axes = (1, 0) if PADS[p] == "palm" else (1, 2)
            out[p] = rel[:, axes].reshape(N_ROWS, N_COLS, 2)
        return out

    def taxels_from_sensordata(self, sensordata: np.ndarray) -> np.ndarray:
        """Rigid per-taxel normal force (..., 4, 24) in N from sensordata rows (..., nsensordata)."""
        return np.add.reduce(np.asarray(sensordata)[..., self.normal_idx], axis=-1)

    def read_raw(self, data: mujoco.MjData) -> np.ndarray:
        """Rigid per-taxel normal force (4, 3, 8) in N, before the skin spread."""
        return self.taxels_from_sensordata(data.sensordata).reshape(len(PADS), N_ROWS, N_COLS)

    def read(self, data: mujoco.MjData) -> np.ndarray:
        """Taxel normal force (4, 3, 8) in N after the skin point-spread; sums equal the raw sums."""
        raw = self.read_raw(data).reshape(len(PADS), -1)
        return (raw @ self._kernel_t).reshape(len(PADS), N_ROWS, N_COLS)

    def link_normal_force(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Normal contact force (4,) in N on the link that carries each pad, from ``mj_contactForce``.

        Independent of the taxel path: every contact that involves any geom of the pad's body (the
        link box as well as the caps) is summed, so a load that misses the pad shows as a difference.
        """
        return link_normal_force(model, data, self.pad_body_ids)

    def taxel_world_pos(self, data: mujoco.MjData) -> np.ndarray:
        """World positions (4, 3, 8, 3) of the taxel caps' centres, in m."""
        return data.geom_xpos[self.geom_ids].reshape(len(PADS), N_ROWS, N_COLS, 3)

    def to_pad_frame(self, data: mujoco.MjData, pad: int, world_xyz: np.ndarray) -> np.ndarray:
        """A world point in pad ``pad``'s 2-D frame (row axis, column axis), m (for tests and plots)."""
        sid = self.pad_site_ids[pad]
        local = data.site_xmat[sid].reshape(3, 3).T @ (np.asarray(world_xyz) - data.site_xpos[sid])
        return local[[1, 0]] if PADS[pad] == "palm" else local[[1, 2]]



def link_normal_force(model: mujoco.MjModel, data: mujoco.MjData, body_ids: np.ndarray) -> np.ndarray:
    """Sum of the normal contact forces (``mj_contactForce``, first component) on each body, N."""
    body_ids = np.asarray(body_ids)
    out = np.zeros(len(body_ids))
    wrench = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:
            continue
        b1, b2 = model.geom_bodyid[con.geom1], model.geom_bodyid[con.geom2]
        hit = (body_ids == b1) | (body_ids == b2)
        if hit.any():
            mujoco.mj_contactForce(model, data, i, wrench)
            out[hit] += wrench[0]
    return out



_READERS: "weakref.WeakKeyDictionary[mujoco.MjModel, TactileReader]" = weakref.WeakKeyDictionary()



def read_taxels(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Taxel normal force (4, 3, 8) in N, pads (f1, f2, f3, palm); a cached ``TactileReader`` per model."""
    try:
        reader = _READERS[model]
    except KeyError:
        reader = _READERS[model] = TactileReader(model)
    except TypeError:  # a model type that cannot be weakly referenced: no cache
        reader = TactileReader(model)
    return reader.read(data)


@dataclass
class TactileCellModel:
    """Capacitive taxel reading chain at BH8-280 figures (see the module docstring).

    ``cell_area_cm2`` is broadcast against one sample's shape (pads, rows, cols), e.g. (4, 1, 1).
    ``apply`` draws the per-cell gains and dead cells from ``rng`` (one sensor), then corrupts the series.
    """

    cell_area_cm2: np.ndarray | float = 0.5
    full_scale_n_per_cm2: float = 10.0
    resolution_n_per_cm2: float = 0.01
    gain_spread_rel: float = 0.05
    noise_std_n: float = 0.01
    hysteresis_rel: float = 0.02
    dead_cell_prob: float = 0.0

    def __post_init__(self) -> None:
        if np.any(np.asarray(self.cell_area_cm2, dtype=float) <= 0):
            raise ValueError(f"TactileCellModel.cell_area_cm2 must be > 0, got {self.cell_area_cm2!r}")
        for name in ("gain_spread_rel", "noise_std_n", "hysteresis_rel", "resolution_n_per_cm2"):
            if getattr(self, name) < 0:
                raise ValueError(f"TactileCellModel.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.dead_cell_prob < 1.0:
            raise ValueError(f"TactileCellModel.dead_cell_prob must be in [0, 1), got {self.dead_cell_prob}")

    def full_scale_n(self) -> np.ndarray:
        return self.full_scale_n_per_cm2 * np.asarray(self.cell_area_cm2, dtype=float)

    def stream(self, cells: tuple, rng: np.random.Generator) -> "TactileCellStream":
        """A reading chain for one sensor of ``cells`` taxels, read one sample at a time."""
        return TactileCellStream(self, tuple(cells), rng)

    def apply(self, force_n: np.ndarray, t_s: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Reading (T, *cells) in N of true normal forces ``force_n`` (T, *cells); ``(reading, valid)``.

        ``valid`` (T,) is all True (the pads do not drop samples); ``t_s`` is accepted for the
        ``sim.streams.Corruption`` signature. The truth is not modified.
        """
        f = np.asarray(force_n, dtype=np.float64)
        chain = self.stream(f.shape[1:], rng)
        out = np.empty_like(f)
        for k in range(len(f)):
            out[k] = chain.read(f[k])
        return out, np.ones(len(f), dtype=bool)



class TactileCellStream:
    """State of one tactile sensor's reading chain: per-cell gains and dead cells drawn once, the
    hysteresis state carried from sample to sample."""

    def __init__(self, model: TactileCellModel, cells: tuple, rng: np.random.Generator):
        self.model = model
        self.rng = rng
        self.full_scale_n = np.broadcast_to(model.full_scale_n(), cells).copy()
        self.quantum_n = model.resolution_n_per_cm2 * np.broadcast_to(
            np.asarray(model.cell_area_cm2, dtype=float), cells)
        self.gain = np.exp(rng.normal(0.0, model.gain_spread_rel, size=cells))
        self.dead = rng.random(cells) < model.dead_cell_prob
        self.half_width_n = model.hysteresis_rel * self.full_scale_n
        self.state = np.zeros(cells)    # the pad starts unloaded

    def read_series(self, force_n: np.ndarray) -> np.ndarray:
        """Readings (T, cells) of the forces ``force_n`` (T, cells): bit for bit ``read`` of each in turn
        (the noise is drawn in the same order), with only the play operator stepped sample by sample."""
        x = np.asarray(force_n, dtype=np.float64) * self.gain
        state = self.state
        if x.shape[0] == 1:
            # one scan (a closed loop's tick): the played state is the series
            state = np.minimum(np.maximum(state, x[0] - self.half_width_n), x[0] + self.half_width_n)
            played = state[None]
        else:
            played = np.empty_like(x)
            for k in range(x.shape[0]):
                state = np.minimum(np.maximum(state, x[k] - self.half_width_n), x[k] + self.half_width_n)
                played[k] = state
        self.state = state
        y = played + self.rng.standard_normal(x.shape) * self.model.noise_std_n
        y = np.minimum(np.maximum(y, 0.0), self.full_scale_n)
        if self._quantised:
            y = (y / self.quantum_n).round() * self.quantum_n
        if self._any_dead:
            y[:, self.dead] = 0.0
        return y

    @property
    def _quantised(self) -> bool:
        flag = getattr(self, "_quantised_flag", None)
        if flag is None:
            flag = self._quantised_flag = bool(np.any(self.quantum_n > 0))
        return flag

    @property
    def _any_dead(self) -> bool:
        # read each sample: a pad without dead cells skips the masked write (the mask is drawn once)
        flag = getattr(self, "_dead_flag", None)
        if flag is None or flag[0] is not self.dead:
            flag = self._dead_flag = (self.dead, bool(np.any(self.dead)))
        return flag[1]

    def read(self, force_n: np.ndarray) -> np.ndarray:
        """One reading (cells) in N of the true forces ``force_n`` (cells)."""
        x = np.asarray(force_n, dtype=np.float64) * self.gain
        # play (backlash) operator: the output follows the input once it has moved by the half width
        self.state = np.clip(self.state, x - self.half_width_n, x + self.half_width_n)
        y = self.state + self.rng.standard_normal(x.shape) * self.model.noise_std_n
        y = np.clip(y, 0.0, self.full_scale_n)
        if np.any(self.quantum_n > 0):
            y = np.round(y / self.quantum_n) * self.quantum_n
        y[self.dead] = 0.0
        return y


class HandTactileSensor(TactileSensor):
    """The pads' stream, keeping the physics state and controls of every scan (``options["keep_states"]``),
    so that the episode can compute its ground truth (contact forces on the links and the object) at the
    scanned instants."""

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        self.states: list[np.ndarray] = []
        self.ctrls: list[np.ndarray] = []

    def sample(self, chunk):
        part = super().sample(chunk)
        if len(part):
            self.states.append(chunk.state[self.last_rows])
            self.ctrls.append(chunk.ctrl[self.last_rows])
        return part
