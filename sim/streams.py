"""Sensor streams: rate, latency and a seeded corruption model per modality.

A physics run produces a per-step *trace* (time stamps and true signals at the physics rate). A
stream samples that trace at its own rate ``rate_hz`` on the exact instants ``k / rate_hz`` (rates
need not divide the physics rate: values between physics steps are interpolated linearly, or held
for discrete signals), corrupts the samples with its :class:`Corruption`, and stamps them with the
time they become available to a learner, ``t_available_s = t_s + delay_s``. The truth is kept beside
the corrupted value, never mixed into it.

Everything here is vectorised over whole traces, so streaming costs a few numpy calls per chunk of
physics steps rather than Python work per step.

>>> import numpy as np
>>> spec = StreamSpec("wrench", "wrench", rate_hz=3.0, delay_s=0.01)
>>> t = np.arange(1, 1001) * 1e-3           # 1 s of physics at 1 kHz
>>> trace = np.stack([t, 2 * t], axis=1)     # two channels
>>> data = sample_stream(spec, t, trace, np.random.default_rng(0), t_start_s=0.0, t_end_s=1.0)
>>> data.t_s
array([0.        , 0.33333333, 0.66666667])
>>> data.t_available_s - data.t_s
array([0.01, 0.01, 0.01])
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Iterable

import numpy as np

from common.keyvalue import literal, split_assignment

__all__ = [
    "all_valid",
    "Corruption",
    "CorruptionState",
    "StreamSpec",
    "StreamData",
    "MODALITIES",
    "sample_instants",
    "interpolate_trace",
    "sample_stream",
    "backward_difference",
    "backward_difference_error_bound",
    "apply_overrides",
    "parse_override",
    "select_streams",
]

#: every modality the testbed knows, with what one sample holds
MODALITIES = {
    "proprio": "joint positions (rad), velocities (rad/s), accelerations (rad/s^2), motor-side readings",
    "wrench": "6-axis force (N) and torque (N m) in the sensor frame",
    "tactile": "per-pad taxel arrays of normal force (N, or sensor counts after quantisation)",
    "depth": "metric depth image (m) from a camera",
    "rgb": "colour image (uint8) from a camera",
    "vision": "2-D pixel position of a tracked body in a camera image, from segmentation",
    "sound": "MIDI note events (note number, velocity) from key presses",
    "touch": "binarised pressure (0/1) of skin taxels and their mean (paper 002, eqs. 11-13)",
}


def all_valid(n: int) -> np.ndarray:
    """``n`` True validity flags (filled in place: half the cost of ``np.ones`` for the one or two samples
    a closed loop's tick makes, in every sensor, every tick)."""
    valid = np.empty(n, dtype=bool)
    valid.fill(True)
    return valid


def _as_float_array(value: Any) -> np.ndarray | float:
    return value if np.isscalar(value) else np.asarray(value, dtype=float)


@dataclass(frozen=True)
class Corruption:
    """Seeded corruption of a sensor signal; each field a float or an array broadcastable to a sample.

    Applied in this order (what a real acquisition chain does): constant ``bias``, random-walk drift
    (increments with standard deviation ``drift_std_per_sqrt_s * sqrt(dt)``), white Gaussian noise
    ``noise_std``, clipping to ``saturation = (low, high)``, quantisation to multiples of ``quantum``
    (0 = none), and dropout: with probability ``dropout_prob`` a sample is lost and the reading holds
    the last valid value (the returned mask says which samples were fresh).
    """

    noise_std: Any = 0.0
    bias: Any = 0.0
    drift_std_per_sqrt_s: Any = 0.0
    quantum: Any = 0.0
    saturation: tuple | None = None
    dropout_prob: float = 0.0

    def __post_init__(self) -> None:
        for name in ("noise_std", "drift_std_per_sqrt_s", "quantum"):
            if np.any(np.asarray(getattr(self, name), dtype=float) < 0):
                raise ValueError(f"Corruption.{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0.0 <= float(self.dropout_prob) < 1.0:
            raise ValueError(f"Corruption.dropout_prob must be in [0, 1), got {self.dropout_prob!r}")
        if self.saturation is not None:
            if len(self.saturation) != 2:
                raise ValueError(f"Corruption.saturation must be (low, high) or None, got {self.saturation!r}")
            if np.any(np.asarray(self.saturation[0], dtype=float) > np.asarray(self.saturation[1], dtype=float)):
                raise ValueError(f"Corruption.saturation low > high: {self.saturation!r}")

    @property
    def is_identity(self) -> bool:
        """True when applying it returns the input unchanged."""
        zero = all(not np.any(np.asarray(getattr(self, n), dtype=float))
                   for n in ("noise_std", "bias", "drift_std_per_sqrt_s", "quantum"))
        return zero and self.saturation is None and self.dropout_prob == 0.0

    def apply(self, values: np.ndarray, t_s: np.ndarray, rng: np.random.Generator,
              drift_start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Corrupt the series ``values`` (T, *shape) sampled at ``t_s`` (T,).

        Returns ``(corrupted, valid)``: float array like ``values`` and a (T,) boolean mask.
        ``drift_start`` continues a drift random walk from an earlier chunk (its last drift value).
        The random numbers are drawn in a fixed order, so the same generator state gives the same result.
        For a stream that continues over chunks use :class:`CorruptionState`.
        """
        state = CorruptionState(self, rng)
        if drift_start is not None and len(t_s):
            state._drift = np.asarray(drift_start, dtype=float)
            state._drift_t = float(t_s[0])
        return state.apply(values, t_s)


class CorruptionState:
    """A stream's corruption carried across chunks of a run, so a run can be continued.

    Noise, drift and dropout draw from three generators of their own (spawned from the stream's
    generator), so the numbers a sample gets do not depend on how the run was cut into chunks: two
    chunks of n1 and n2 samples give bit for bit what one chunk of n1 + n2 gives. The random-walk drift
    and the held value of a dropped sample continue from the previous chunk.
    """

    def __init__(self, corruption: Corruption, rng: np.random.Generator):
        self.corruption = corruption
        self._noise_rng, self._drift_rng, self._dropout_rng = rng.spawn(3)
        self._drift: np.ndarray | None = None
        self._last: np.ndarray | None = None
        self._settings_of: Corruption | None = None

    def _settings(self) -> tuple:
        # the settings as arrays and which stages are on, resolved once per corruption (a stream applies
        # them to every chunk; resolving them per call cost more than the arithmetic on a chunk)
        c = self.corruption
        if self._settings_of is not c:
            quantum = _as_float_array(c.quantum)
            quantum_on = np.asarray(quantum) > 0
            self._resolved = (_as_float_array(c.bias), _as_float_array(c.drift_std_per_sqrt_s),
                              bool(np.any(_as_float_array(c.drift_std_per_sqrt_s))),
                              _as_float_array(c.noise_std), bool(np.any(_as_float_array(c.noise_std))),
                              None if c.saturation is None else (_as_float_array(c.saturation[0]),
                                                                 _as_float_array(c.saturation[1])),
                              bool(np.any(quantum)), bool(np.all(quantum_on)), quantum_on,
                              np.where(quantum_on, quantum, 1.0), float(c.dropout_prob))
            self._settings_of = c
        return self._resolved

    def apply(self, values: np.ndarray, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corrupt the next ``values`` (T, *shape) at ``t_s`` (T,); returns (corrupted, fresh mask)."""
        (bias, drift_std, drift_on, noise_std, noise_on, saturation, quantum_any, quantum_all, quantum_on,
         quantum_div, dropout_prob) = self._settings()
        values = np.asarray(values, dtype=float)
        t_s = np.asarray(t_s, dtype=float)
        n = values.shape[0]
        if t_s.shape != (n,):
            raise ValueError(f"CorruptionState.apply: t_s has shape {t_s.shape}, expected ({n},)")
        out = values + bias
        if n == 0:
            return out, np.ones(0, dtype=bool)
        if drift_on:
            prev_t = self._drift_t if self._drift is not None else t_s[0]
            dt = np.diff(np.concatenate([[prev_t], t_s]))
            steps = self._drift_rng.standard_normal(values.shape) * (
                np.sqrt(np.maximum(dt, 0.0)).reshape((n,) + (1,) * (values.ndim - 1)) * drift_std)
            if self._drift is not None:
                # accumulate onto the previous chunk's drift, in the order one long chunk would
                drift = np.cumsum(np.concatenate([self._drift[None], steps]), axis=0)[1:]
            else:
                drift = np.cumsum(steps, axis=0)
            self._drift = drift[-1].copy()
            self._drift_t = float(t_s[-1])
            out = out + drift
        if noise_on:
            out = out + self._noise_rng.standard_normal(values.shape) * noise_std
        if saturation is not None:
            out = np.clip(out, saturation[0], saturation[1])
        if quantum_any:
            if quantum_all:
                out = (out / quantum_div).round() * quantum_div
            else:
                out = np.where(quantum_on, (out / quantum_div).round() * quantum_div, out)
        valid = all_valid(n)
        if dropout_prob > 0:
            valid = self._dropout_rng.random(n) >= dropout_prob
            if self._last is None:
                valid[0] = True  # the first reading of a run always arrives; there is nothing to hold before it
            held = np.concatenate([self._last[None], out]) if self._last is not None else out
            offset = 1 if self._last is not None else 0
            idx = np.where(valid, np.arange(n) + offset, 0)
            last = np.maximum.accumulate(idx)
            out = held[last]
        self._last = out[-1].copy()
        return out, valid


@dataclass(frozen=True)
class StreamSpec:
    """One sensor stream: its name, modality, rate (Hz), latency (s) and corruption.

    ``options`` holds modality-specific settings (for ``proprio``: ``derivatives`` = "simulator" or
    "numerical", ``window`` = differentiation window in physics steps; for cameras: ``width``,
    ``height``, ``camera``).
    """

    name: str
    modality: str
    rate_hz: float
    delay_s: float = 0.0
    corruption: Corruption = field(default_factory=Corruption)
    enabled: bool = True
    options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.modality not in MODALITIES:
            raise ValueError(f"stream {self.name!r}: unknown modality {self.modality!r}; "
                             f"valid: {', '.join(MODALITIES)}")
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise ValueError(f"stream {self.name!r}: rate_hz must be a positive number, got {self.rate_hz!r}")
        if not (self.delay_s >= 0 and math.isfinite(self.delay_s)):
            raise ValueError(f"stream {self.name!r}: delay_s must be >= 0, got {self.delay_s!r}")


@dataclass
class StreamData:
    """The samples of one stream over a run (or a chunk of it).

    ``t_s`` is when each sample was measured, ``t_available_s = t_s + delay_s`` when a learner may
    see it; ``value`` is what the learner sees, ``truth`` the uncorrupted signal at ``t_s``.
    """

    name: str
    t_s: np.ndarray
    t_available_s: np.ndarray
    value: np.ndarray
    truth: np.ndarray
    valid: np.ndarray
    channels: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def visible_at(self, now_s: float) -> "StreamData":
        """The samples a learner could have received by time ``now_s`` (latency respected)."""
        keep = self.t_available_s <= now_s + 1e-12
        return StreamData(self.name, self.t_s[keep], self.t_available_s[keep], self.value[keep],
                          self.truth[keep], self.valid[keep], list(self.channels))

    @staticmethod
    def concatenate(parts: list["StreamData"]) -> "StreamData":
        if not parts:
            raise ValueError("StreamData.concatenate needs at least one part")
        first = parts[0]
        return StreamData(first.name, *(np.concatenate([getattr(p, a) for p in parts]) for a in
                                        ("t_s", "t_available_s", "value", "truth", "valid")),
                          channels=list(first.channels))


#: two times closer than this are the same instant (s)
TIME_TOLERANCE_S = 1e-9


def sample_instants(rate_hz: float, t_start_s: float, t_end_s: float) -> np.ndarray:
    """Nominal sample instants ``k / rate_hz`` with ``t_start_s <= t < t_end_s``.

    Computed from integer k (no accumulated floating-point drift), so a 10 s run at ``rate_hz``
    holds exactly ``round(10 * rate_hz)`` samples whatever the physics step.
    """
    # a tolerance of a nanosecond keeps an instant that sits exactly on a chunk boundary in one chunk only
    eps = TIME_TOLERANCE_S
    k0 = math.ceil(t_start_s * rate_hz - eps * rate_hz)
    k1 = math.ceil(t_end_s * rate_hz - eps * rate_hz)
    return np.arange(k0, k1, dtype=np.int64) / rate_hz


def interpolate_trace(trace_t_s: np.ndarray, trace: np.ndarray, instants_s: np.ndarray,
                      hold: bool = False) -> np.ndarray:
    """Values of a per-step ``trace`` (N, ...) at ``instants_s``: linear between steps, or zero-order hold.

    Instants before the first step take the first value (the state the run started from). An
    instant within a nanosecond of a step counts as that step (``k / rate`` and ``n dt`` computed in
    floating point may differ by an ulp where they are the same time).
    """
    trace_t_s = np.asarray(trace_t_s, dtype=float)
    trace = np.asarray(trace)
    idx = np.searchsorted(trace_t_s, np.asarray(instants_s) + TIME_TOLERANCE_S, side="right")
    lo = np.clip(idx - 1, 0, len(trace_t_s) - 1)
    if hold:
        return trace[lo]
    hi = np.clip(idx, 0, len(trace_t_s) - 1)
    span = trace_t_s[hi] - trace_t_s[lo]
    w = np.where(span > 0, (instants_s - trace_t_s[lo]) / np.where(span > 0, span, 1.0), 0.0)
    w = np.where(np.abs(instants_s - trace_t_s[lo]) <= TIME_TOLERANCE_S, 0.0, w)
    w = np.clip(w, 0.0, 1.0).reshape((-1,) + (1,) * (trace.ndim - 1))
    return trace[lo] * (1.0 - w) + trace[hi] * w


def sample_stream(spec: StreamSpec, trace_t_s: np.ndarray, trace: np.ndarray, rng: np.random.Generator, *,
                  t_start_s: float, t_end_s: float, hold: bool = False, channels: Iterable[str] = (),
                  drift_start: np.ndarray | None = None) -> StreamData:
    """Sample ``trace`` at the stream's instants in [t_start_s, t_end_s), corrupt, and stamp with latency."""
    instants = sample_instants(spec.rate_hz, t_start_s, t_end_s)
    truth = interpolate_trace(trace_t_s, trace, instants, hold=hold)
    value, valid = spec.corruption.apply(truth, instants, rng, drift_start=drift_start)
    return StreamData(spec.name, instants, instants + spec.delay_s, value, truth, valid, list(channels))


def backward_difference(x: np.ndarray, window: int, dt_s: float) -> np.ndarray:
    """Derivative by the backward difference over ``window`` samples, as an embedded DSP computes it.

    Paper 003, eq. (1.1): ``xdot_t = (x_t - x_{t-W}) / (W dt)``. For ``t < W`` the window is shortened
    to the samples available (``xdot_0 = 0``). Vectorised over the first axis.
    """
    if window < 1:
        raise ValueError(f"backward_difference: window must be >= 1 sample, got {window}")
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    n = x.shape[0]
    if n <= 1:
        return out
    lag = np.minimum(np.arange(n), window)
    past = x[np.arange(n) - lag]
    denom = np.where(lag > 0, lag, 1).reshape((-1,) + (1,) * (x.ndim - 1)) * dt_s
    return (x - past) / denom


def backward_difference_error_bound(window: int, dt_s: float, max_second_derivative: float,
                                    max_third_derivative: float = 0.0, quantum: float = 0.0) -> float:
    """Worst-case error of :func:`backward_difference` against the true derivative at time t.

    The W-sample backward difference equals the derivative at the window's midpoint, ``h/2`` earlier
    (h = W dt), up to ``h^2/24 max|x'''|``; the lag costs ``h/2 max|x''|``; quantisation of x to
    ``quantum`` adds up to ``quantum / h``.
    """
    h = window * dt_s
    return 0.5 * h * max_second_derivative + h * h / 24.0 * max_third_derivative + quantum / h


# -- configuration overrides ("wrench.rate_hz=500", "proprio.noise_std=0.001") -----------------------

_SPEC_FIELDS = {f.name for f in fields(StreamSpec)} - {"name", "modality", "corruption", "options"}
_CORRUPTION_FIELDS = {f.name for f in fields(Corruption)}


def parse_override(text: str) -> tuple[str, str, Any]:
    """Split ``"stream.field=value"`` into (stream, field, parsed value) (``common.keyvalue``, as ``--set``)."""
    parts, raw = split_assignment(text, what="stream override", min_parts=2,
                                  form="STREAM.FIELD=VALUE, e.g. wrench.rate_hz=500")
    stream, name = parts[0], ".".join(parts[1:])
    value = literal(raw)
    if isinstance(value, list) and name == "saturation":
        value = tuple(value)
    return stream, name, value


def apply_overrides(specs: dict[str, StreamSpec], overrides: Iterable[str]) -> dict[str, StreamSpec]:
    """New spec dict with ``STREAM.FIELD=VALUE`` overrides applied; unknown names raise with the valid ones."""
    out = dict(specs)
    for text in overrides:
        stream, name, value = parse_override(text)
        if stream not in out:
            raise ValueError(f"stream override {text!r}: unknown stream {stream!r}; valid: {', '.join(out)}")
        spec = out[stream]
        if name in _SPEC_FIELDS:
            out[stream] = replace(spec, **{name: value})
        elif name in _CORRUPTION_FIELDS:
            out[stream] = replace(spec, corruption=replace(spec.corruption, **{name: value}))
        elif name in spec.options or name.startswith("option."):
            key = name.removeprefix("option.")
            opts = dict(spec.options)
            opts[key] = int(value) if isinstance(value, float) and value.is_integer() else value
            out[stream] = replace(spec, options=opts)
        else:
            valid = sorted(_SPEC_FIELDS | _CORRUPTION_FIELDS | set(spec.options))
            raise ValueError(f"stream override {text!r}: unknown field {name!r}; valid: {', '.join(valid)}")
    return out


def select_streams(specs: dict[str, StreamSpec], overrides: Iterable[str] = (),
                   disabled: Iterable[str] = ()) -> dict[str, StreamSpec]:
    """A copy of ``specs`` with ``STREAM.FIELD=VALUE`` overrides applied, without disabled or named-off streams."""
    # a deep copy: callers may edit a spec's options without touching the declared defaults
    out = apply_overrides(copy.deepcopy(specs), list(overrides))
    disabled = set(disabled)
    return {k: v for k, v in out.items() if v.enabled and k not in disabled}
