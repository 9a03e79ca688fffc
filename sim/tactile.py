"""Tactile pads of the Barrett-style hand: taxel forces from the contacts on the taxel caps.

Each pad (the three distal links and the palm) is a 3 x 8 grid of box caps that tile the link's inner
face (``models/bhand/bhand.xml``). Each cap has a MuJoCo ``contact`` sensor (``geom1`` = the cap,
``data="force"``, up to 8 contacts): a taxel reads the sum of the normal components of the contacts on
its own cap. A contact belongs to exactly one geom of the hand, so every contact on a pad's face passes
through exactly one taxel and the summed taxel force is the normal contact force on the face; and since
the value is in ``sensordata``, it is in every recorded physics trace (``taxels_from_sensordata``).
(MuJoCo ``touch`` sites were used before; a touch sensor counts a contact whose normal ray crosses its
site, so a box edge lying across two caps was counted by both and a load below the first row by none.)
``link_normal_force`` computes the normal force on each pad's whole link independently with
``mj_contactForce``, contact by contact, for the dataset's audit.

Rigid taxel caps make a small indenter light only the one or two caps it touches. A real pad is covered
by an elastomer skin that spreads a point load over neighbouring cells; the reader models this with a
point-spread kernel over the taxel grid: a load on taxel ``s`` is shared by the taxels ``t`` with
``|row_t - row_s| <= 1`` and ``|col_t - col_s| <= 1`` in proportion to
``exp(-d_ts^2 / (2 sigma^2))`` (``d`` in taxel pitches), renormalised over the taxels that exist, so the
total normal force is preserved exactly (a load at the pad edge is not lost off the grid).

Pad order everywhere: ``PADS = ("f1", "f2", "f3", "palm")``. Rows run across the pad (3), columns
along it (8): on a finger from the distal joint to the tip, on the palm from finger 3 toward fingers 1/2.
"""

from __future__ import annotations

import weakref

import mujoco
import numpy as np

__all__ = ["PADS", "N_ROWS", "N_COLS", "TactileReader", "read_taxels", "spread_kernel", "link_normal_force"]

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
