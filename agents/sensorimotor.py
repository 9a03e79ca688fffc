"""Sensorimotor data from babbling: per-step (x, m, x') and the matrices S and A (paper 002, eqs. 5-6, 11-14).

Per step k (the 5 Hz sample instants of the streams, paired by time stamp):

- ``x`` = [q_1..q_M normalised by each joint's range to [0, 1] (eq. 11's normalisation), hand pixel
  u / width and v / height (eq. 12's), the mean binarised taxel pressure p (eq. 13's), the note
  sounding / 127 (eq. 14's normalised note code, 0 when silent)];
- ``m`` = the velocity command (rad/s) of eq. 10 applied from ``t_k`` to ``t_{k+1}``;
- ``x_next`` = x at step k + 1 (the forward model's target).

Per primitive i (start ``t0_i``, duration D):

- ``S`` (N x n, eq. 5) stacks S_P (eq. 11), S_V (eq. 12), S_T (eq. 13): the change of each state
  entry over the primitive's first half, ``x(t0_i + D/2) - x(t0_i)``, and S_K (eq. 14): the note
  played during the primitive (the first note-on in ``[t0_i, t0_i + D)``) / 127, or 0;
- ``A`` (M x n, eq. 6): the velocity magnitudes ``v_{j,i}`` of eq. 10.

:class:`SensorimotorData` holds all of it with the note events and saves/loads as ``.npz``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from common.atomic import atomic_write
from common.errors import DatasetError
from sim.streams import StreamData

__all__ = ["SensorimotorData", "state_from_streams", "primitive_notes", "sensory_matrix", "actuation_matrix",
           "NOTE_SCALE", "setpoint_velocity", "forward_sequences", "touch_contact", "normalise_state",
           "contact_sensory_matrix"]

#: notes are coded as note / 127 (the MIDI range), so silence (0) stays 0
NOTE_SCALE = 127.0
_PAIR_TOLERANCE_S = 1e-6


def _paired(clock: np.ndarray, stream: StreamData, column) -> np.ndarray:
    """The values of ``stream[:, column]`` at the instants ``clock`` (NaN where it has no sample then)."""
    out = np.full(len(clock), np.nan)
    if not len(stream):
        return out
    i = np.clip(np.searchsorted(stream.t_s, clock - _PAIR_TOLERANCE_S), 0, len(stream) - 1)
    hit = np.abs(stream.t_s[i] - clock) <= _PAIR_TOLERANCE_S
    vals = np.asarray(stream.value[:, column], dtype=float)
    ok = hit & np.asarray(stream.valid[i], dtype=bool)
    out[ok] = vals[i[ok]]
    return out


def state_from_streams(streams: dict[str, StreamData], joint_ranges: np.ndarray,
                       image_size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(t_s, x, names): the normalised multimodal state at each proprio sample instant.

    Streams are paired by time stamp, never by index; a stream without a sample at an instant (or an
    invalid one, e.g. the hand out of view) gives NaN there.
    """
    proprio = streams["proprio"]
    clock = np.asarray(proprio.t_s, dtype=float)
    ranges = np.asarray(joint_ranges, dtype=float)
    nj = ranges.shape[0]
    q = np.asarray(proprio.value[:, :nj], dtype=float)
    cols = [(q - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])]
    names = [f"q_{c.removeprefix('q_')}" for c in proprio.channels[:nj]]
    if "vision" in streams:
        uv = np.column_stack([_paired(clock, streams["vision"], 0), _paired(clock, streams["vision"], 1)])
        cols.append(uv / np.asarray(image_size, dtype=float))
        names += ["u", "v"]
    if "touch" in streams:
        cols.append(_paired(clock, streams["touch"], -1)[:, None])
        names += ["p"]
    if "sound" in streams:
        cols.append(_paired(clock, streams["sound"], 0)[:, None] / NOTE_SCALE)
        names += ["note"]
    return clock, np.hstack(cols), names


def setpoint_velocity(t_s: np.ndarray, command_t_s: np.ndarray, setpoints: np.ndarray) -> np.ndarray:
    """Velocity commands (rad/s) from held position set-points: ``m_k = (c(t_(k+1)) - c(t_k)) / (t_(k+1) - t_k)``.

    ``c(t)`` is the set-point in force just before ``t``: the last one issued strictly before it (a
    controller's command at ``t`` itself acts only after ``t``), or the first one before any was
    issued. Babbling's servos track ``q_home + integral of v + a constant sag`` (eq. 10), so its
    ``m`` (``v``) is exactly this rate of change of the set-point; a closed-loop controller's
    set-point history becomes the same velocity-command units this way. Returns (len(t_s) - 1, M).
    """
    t_s = np.asarray(t_s, dtype=float)
    command_t_s = np.asarray(command_t_s, dtype=float)
    setpoints = np.asarray(setpoints, dtype=float)
    if setpoints.ndim != 2 or len(setpoints) != len(command_t_s) or not len(command_t_s):
        raise ValueError(f"setpoint_velocity: {len(command_t_s)} command times for set-points of shape "
                         f"{setpoints.shape}; expected one (M,) row per time, at least one")
    if np.any(np.diff(command_t_s) < 0) or np.any(np.diff(t_s) <= 0):
        raise ValueError("setpoint_velocity: sample and command times must increase")
    i = np.searchsorted(command_t_s, t_s - _PAIR_TOLERANCE_S, side="left") - 1
    held = setpoints[np.clip(i, 0, None)]
    return np.diff(held, axis=0) / np.diff(t_s)[:, None]


def forward_sequences(x: np.ndarray, m: np.ndarray, x_next: np.ndarray,
                      min_length: int = 1) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """``(U, X_next)`` pairs with ``u_k = [x_k, m_k]`` for a forward model, split where a sample is not finite.

    A step whose x, m or x' holds a NaN (a stream without a valid sample then, e.g. the hand out of
    the camera's view) is dropped and the sequence cut there, so no model is fed a gap as if it were
    one step. Pieces shorter than ``min_length`` are dropped too. Returns (pieces, steps dropped).
    """
    x, m, x_next = (np.asarray(a, dtype=float) for a in (x, m, x_next))
    if not (len(x) == len(m) == len(x_next)):
        raise ValueError(f"forward_sequences: x, m and x_next have {len(x)}, {len(m)} and {len(x_next)} rows")
    ok = np.all(np.isfinite(x), axis=1) & np.all(np.isfinite(m), axis=1) & np.all(np.isfinite(x_next), axis=1)
    pieces = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2]):
        if stop - start >= min_length:
            pieces.append((np.hstack([x[start:stop], m[start:stop]]), x_next[start:stop].copy()))
    return pieces, int(len(x) - sum(len(p[0]) for p in pieces))


def primitive_notes(events: np.ndarray, t0_s: np.ndarray, duration_s: float) -> np.ndarray:
    """MIDI note of each primitive: the first note-on in ``[t0_i, t0_i + D)``, or 0 (eq. 14)."""
    notes = np.zeros(len(t0_s), dtype=int)
    if len(events) == 0:
        return notes
    on = events[events["on"]]
    for i, t0 in enumerate(np.asarray(t0_s, dtype=float)):
        inside = on[(on["t_s"] >= t0 - _PAIR_TOLERANCE_S) & (on["t_s"] < t0 + duration_s - _PAIR_TOLERANCE_S)]
        if len(inside):
            notes[i] = int(inside["note"][np.argmin(inside["t_s"])])
    return notes


def sensory_matrix(t_s: np.ndarray, x: np.ndarray, names: list[str], t0_s: np.ndarray, duration_s: float,
                   notes: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """S (N x n, eq. 5): ``x(t0 + D/2) - x(t0)`` for every state entry but the note (eqs. 11-13), then
    the primitive's note / 127 (eq. 14). Instants are matched by time stamp."""
    t_s = np.asarray(t_s, dtype=float)

    def at(times):
        i = np.clip(np.searchsorted(t_s, times - _PAIR_TOLERANCE_S), 0, len(t_s) - 1)
        if np.any(np.abs(t_s[i] - times) > _PAIR_TOLERANCE_S):
            bad = times[np.abs(t_s[i] - times) > _PAIR_TOLERANCE_S][0]
            raise DatasetError(f"no state sample at t = {bad:.4f} s: the primitive boundaries must fall on "
                               "the streams' sample instants (D/2 a multiple of the sample period)")
        return x[i]

    t0 = np.asarray(t0_s, dtype=float)
    keep = [k for k, n in enumerate(names) if n != "note"]
    delta = (at(t0 + duration_s / 2) - at(t0))[:, keep]
    s = np.hstack([delta, (np.asarray(notes, dtype=float) / NOTE_SCALE)[:, None]])
    return s.T, [f"d{names[k]}" for k in keep] + ["note"]


def actuation_matrix(velocities: np.ndarray) -> np.ndarray:
    """A (M x n, eq. 6) from the primitives' velocity magnitudes (n, M)."""
    return np.asarray(velocities, dtype=float).T.copy()


def touch_contact(p) -> np.ndarray:
    """Binary touch: 1 where any taxel is on (mean binarised pressure ``p > 0``), else 0.

    Paper 002's worked example treats touch as on/off ("all the variables concerning the touch
    modality ... are binary"); the mean over 60 taxels of eq. 13 is about 1/60 for a fingertip on a
    key, which a touch reference of 1 could never meet. NaN stays NaN.
    """
    p = np.asarray(p, dtype=float)
    return np.where(np.isnan(p), np.nan, (p > 0).astype(float))


def normalise_state(q_rad, uv_px, p, joint_ranges, image_size) -> np.ndarray:
    """One normalised state ``[q (by joint range), u / width, v / height, p]``, as :func:`state_from_streams`."""
    ranges = np.asarray(joint_ranges, dtype=float)
    q = (np.asarray(q_rad, dtype=float)[:ranges.shape[0]] - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])
    uv = np.asarray(uv_px, dtype=float)[:2] / np.asarray(image_size, dtype=float)
    return np.concatenate([q, uv, np.atleast_1d(np.asarray(p, dtype=float))])


def contact_sensory_matrix(data: "SensorimotorData") -> np.ndarray:
    """S of ``data`` with the touch row ``dp`` recomputed from binary touch (:func:`touch_contact`).

    The state series is rebuilt from ``x`` and ``x_next``; every other row is left as it is.
    """
    names = list(data.s_names)
    if "dp" not in names or "p" not in data.x_names:
        return np.array(data.S, dtype=float)
    t_s = np.append(np.asarray(data.t_s, dtype=float), np.asarray(data.t_s, dtype=float)[-1:] + (
        data.t_s[-1] - data.t_s[-2] if len(data.t_s) > 1 else 0.0))
    p = np.append(data.x[:, data.x_names.index("p")], data.x_next[-1:, data.x_names.index("p")])
    contact = touch_contact(p)
    t0 = np.asarray(data.primitive_t0_s, dtype=float)

    def at(times):
        i = np.clip(np.searchsorted(t_s, times - _PAIR_TOLERANCE_S), 0, len(t_s) - 1)
        if np.any(np.abs(t_s[i] - times) > _PAIR_TOLERANCE_S):
            raise DatasetError("contact_sensory_matrix: a primitive boundary has no state sample")
        return contact[i]

    S = np.array(data.S, dtype=float)
    S[names.index("dp")] = at(t0 + data.primitive_duration_s / 2) - at(t0)
    return S


@dataclass
class SensorimotorData:
    """Babbling data: per-step x, m, x' and per-primitive S, A (see the module docstring)."""

    t_s: np.ndarray
    x: np.ndarray
    m: np.ndarray
    x_next: np.ndarray
    x_names: list[str]
    m_names: list[str]
    S: np.ndarray
    A: np.ndarray
    s_names: list[str]
    primitive_t0_s: np.ndarray
    primitive_duration_s: float
    notes: np.ndarray
    events: np.ndarray
    info: dict = field(default_factory=dict)

    _ARRAYS = ("t_s", "x", "m", "x_next", "S", "A", "primitive_t0_s", "notes", "events")

    def save(self, path: str | os.PathLike) -> Path:
        """Write everything to one ``.npz`` (atomically); names and info as JSON inside it."""
        meta = {"x_names": self.x_names, "m_names": self.m_names, "s_names": self.s_names,
                "primitive_duration_s": self.primitive_duration_s, "info": self.info}
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        arrays["meta_json"] = np.array(json.dumps(meta))
        return atomic_write(path, lambda fh: np.savez(fh, **arrays))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "SensorimotorData":
        path = Path(path)
        if not path.exists():
            raise DatasetError(f"sensorimotor data {path} not found")
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in cls._ARRAYS + ("meta_json",) if k not in z.files]
            if missing:
                raise DatasetError(f"{path} is not sensorimotor data: missing {', '.join(missing)}")
            arrays = {k: z[k] for k in cls._ARRAYS}
            meta = json.loads(str(z["meta_json"]))
        return cls(**arrays, x_names=meta["x_names"], m_names=meta["m_names"], s_names=meta["s_names"],
                   primitive_duration_s=float(meta["primitive_duration_s"]), info=meta["info"])
