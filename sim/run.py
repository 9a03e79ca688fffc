"""A run: one scene's physics, its sensors' state and the clock, advanced open loop or closed loop.

The flow is model -> scene (with its streams) -> run -> observations -> learner. ``StreamedRun`` is
the shorthand of a fresh open-loop run from t = 0 that returns its :class:`RunResult`. A :class:`Run`
owns the model, the ``MjData``, every stream's sensor (with its filters, drift, noise generators and
next sample index) and the time. ``advance(until_s, ...)`` steps the physics in C with
``mujoco.rollout`` and hands the trace of each chunk to every sensor:

- open loop: ``advance(t, commands=f)`` with ``f(t_s) -> (N, nu)`` actuator commands for whole chunks
  (babbling, minimum-jerk moves), optionally ``applied_wrench(t_s) -> (N, nbody, 6)``;
- closed loop: ``advance(t, controller)`` calls ``controller.act(now_s, observations)`` at the
  controller's own ``rate_hz`` (ticks at ``k / rate_hz``) and holds its :class:`Action` (actuator
  commands, mocap targets, applied wrenches) until the next tick; an action with ``done=True`` ends
  the advance early.

``observations()`` returns what a robot would have by now: the samples whose ``t_available_s =
t_s + delay_s`` has passed, as :class:`sim.streams.StreamData` (``value`` corrupted; ``truth`` kept
beside it for evaluation, never for control). A sample is measured during the physics step that
starts at its instant, so a controller acting at ``t`` sees samples measured before ``t``: a digital
loop's minimum latency of one physics step.

A run can be continued: ``advance(t1)`` then ``advance(t2)`` gives bit for bit the samples and the
physics of one ``advance(t2)`` (time, noise, drift, filters and the solver's warm start all
continue). Every chunk is checked: non-finite or exploding joint state, a MuJoCo warning, or a
stream whose values turn non-finite stops the run with a :class:`common.errors.SimulationError` or
:class:`common.errors.StreamError` naming the time, the quantity and a likely cause.

>>> import numpy as np
>>> from sim.scenes import build_scene
>>> scene = build_scene("identify", np.random.default_rng(0))
>>> run = Run(scene, scene.stream_specs(disabled=("depth", "vision")), rng=np.random.default_rng(1))
>>> hold = scene.make_data().ctrl.copy()
>>> _ = run.advance(0.1, commands=lambda t: np.tile(hold, (len(t), 1)))
>>> len(run.samples("proprio")), len(run.samples("wrench"))
(5, 100)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import mujoco
import numpy as np
from mujoco import rollout

from common.errors import SimulationError, StreamError
from sim.scenes.base import Scene, mujoco_warnings
from sim.sensors import PhysicsChunk, Sensor, make_sensor, sensor_slice
from sim.streams import TIME_TOLERANCE_S, StreamData, StreamSpec, sample_instants

__all__ = ["StreamedRun", "Run", "Action", "Controller", "Observations", "RunResult", "MAX_JOINT_SPEED"]

#: joint speed (rad/s or m/s) above which a run counts as exploded: far beyond any robot in the testbed
MAX_JOINT_SPEED = 1.0e3

# an int: the bindings convert an enum argument on every call, and a short chunk makes several
_STATE = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)


@dataclass
class Action:
    """What a controller commands until its next tick.

    ``ctrl``: actuator commands (nu,); ``mocap_pos`` (nmocap, 3) and ``mocap_quat`` (nmocap, 4): targets
    of mocap bodies (a position-controlled mount); ``xfrc_applied`` (nbody, 6): external force (N) and
    torque (N m) at each body's centre of mass in world coordinates. ``None`` keeps the current value.
    ``done``: the controller has finished; the advance stops at this tick.
    """

    ctrl: np.ndarray | None = None
    mocap_pos: np.ndarray | None = None
    mocap_quat: np.ndarray | None = None
    xfrc_applied: np.ndarray | None = None
    done: bool = False


class Controller(Protocol):
    """A closed-loop controller: called every ``1 / rate_hz`` seconds with what the robot observes."""

    rate_hz: float

    def act(self, now_s: float, observations: "Observations") -> Action | np.ndarray:  # pragma: no cover
        ...


class _SampleBuffer:
    """A stream's samples so far, in amortised-growth arrays (closed loops read it every tick)."""

    _KEYS = ("t_s", "t_available_s", "value", "truth", "valid")

    def __init__(self, name: str):
        self.name = name
        self.n = 0
        self.channels: list[str] = []
        self._arrays: dict[str, np.ndarray] | None = None
        # the same arrays in _KEYS order, and the newest sample's availability time as a float: a
        # closed loop appends one or two samples and counts the available ones every tick
        self._columns: tuple[np.ndarray, ...] = ()
        self._last_available_s = -np.inf

    def append(self, part: StreamData) -> None:
        m = len(part)
        if self._arrays is None:
            self.channels = list(part.channels)
            self._arrays = {k: np.empty((max(16, 2 * m),) + getattr(part, k).shape[1:], getattr(part, k).dtype)
                            for k in self._KEYS}
            self._columns = tuple(self._arrays.values())
        if m == 0:
            return
        n = self.n
        if n + m > self._columns[0].shape[0]:
            cap = max(2 * self._columns[0].shape[0], n + m)
            for k, arr in self._arrays.items():
                grown = np.empty((cap,) + arr.shape[1:], arr.dtype)
                grown[:n] = arr[:n]
                self._arrays[k] = grown
            self._columns = tuple(self._arrays.values())
        t_s, t_available_s, value, truth, valid = self._columns
        t_s[n:n + m] = part.t_s
        t_available_s[n:n + m] = part.t_available_s
        value[n:n + m] = part.value
        truth[n:n + m] = part.truth
        valid[n:n + m] = part.valid
        self.n = n + m
        self._last_available_s = float(t_available_s[n + m - 1])

    def view(self, n: int | None = None) -> StreamData:
        n = self.n if n is None else n
        if self._arrays is None:
            empty = np.zeros(0)
            return StreamData(self.name, empty, empty, empty, empty, np.zeros(0, dtype=bool), [])
        a = self._arrays
        return StreamData(self.name, a["t_s"][:n], a["t_available_s"][:n], a["value"][:n], a["truth"][:n],
                          a["valid"][:n], list(self.channels))

    def count_available(self, now_s: float) -> int:
        if self._arrays is None or self.n == 0:
            return 0
        # availability times only grow (instants k / rate plus a fixed delay): when the newest sample
        # has arrived, all have
        if self._last_available_s <= now_s + TIME_TOLERANCE_S:
            return self.n
        return int(np.searchsorted(self._columns[1][:self.n], now_s + TIME_TOLERANCE_S, side="right"))

    def value_at(self, i: int) -> np.ndarray:
        """The value of sample ``i`` (a view)."""
        return self._columns[2][i]

    def time_at(self, i: int) -> float:
        return float(self._columns[0][i])


class Observations:
    """What the robot has received by ``now_s``: per stream, the samples available by then.

    ``obs["tactile"]`` is a :class:`StreamData` of every available sample (views, do not modify);
    ``obs.latest("tactile")`` the newest value (or ``None``); ``obs.latest_time("tactile")`` its
    measurement time; ``obs.events("sound")`` the events of an event stream that have arrived. Truth is in
    the StreamData for evaluation; a controller should read ``value``.
    """

    def __init__(self, now_s: float, buffers: dict[str, _SampleBuffer], sensors: dict | None = None):
        self.now_s = float(now_s)
        self._buffers = buffers
        self._sensors = sensors or {}
        self._counts = {name: buf.count_available(now_s) for name, buf in buffers.items()}

    def __contains__(self, name: str) -> bool:
        return name in self._buffers

    def __iter__(self):
        return iter(self._buffers)

    def keys(self):
        return self._buffers.keys()

    def _check(self, name: str) -> None:
        if name not in self._buffers:
            raise KeyError(f"no stream {name!r} in this run; streams: {', '.join(self._buffers) or 'none'}")

    def __getitem__(self, name: str) -> StreamData:
        self._check(name)
        return self._buffers[name].view(self._counts[name])

    def count(self, name: str) -> int:
        self._check(name)
        return self._counts[name]

    def latest(self, name: str) -> np.ndarray | None:
        """The newest available value of stream ``name`` (a copy), or ``None`` before its first sample."""
        self._check(name)
        n = self._counts[name]
        return None if n == 0 else self._buffers[name].value_at(n - 1).copy()

    def events(self, name: str) -> list:
        """The events of an event stream (``sound``: note on/off) that have arrived by now, oldest first."""
        self._check(name)
        sensor = self._sensors.get(name)
        if sensor is None or not hasattr(sensor, "events"):
            raise KeyError(f"stream {name!r} has no events; event streams: "
                           f"{', '.join(n for n, s in self._sensors.items() if hasattr(s, 'events')) or 'none'}")
        return [e for e in sensor.events if e.t_available_s <= self.now_s + TIME_TOLERANCE_S]

    def latest_time(self, name: str) -> float:
        """Measurement time of the newest available sample of ``name`` (NaN before the first)."""
        self._check(name)
        n = self._counts[name]
        return float("nan") if n == 0 else self._buffers[name].time_at(n - 1)


@dataclass
class RunResult:
    """Everything a run produced: sampled streams and the physics-rate ground truth."""

    streams: dict[str, StreamData]
    t_s: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    wrench: np.ndarray
    ctrl: np.ndarray
    info: dict = field(default_factory=dict)


class Run:
    """A scene's physics with its streams' sensors and the clock; see the module docstring.

    ``streams``: the stream specs to sample (default: every stream the scene declares). ``rng``: the
    generator every stream's corruption is drawn from (one child per stream, by name, so adding a
    stream leaves the others unchanged). ``data``: start from this state (default: the scene's
    ``home`` key). ``recorder``: body poses are logged at ``record_rate_hz``. ``keep_trace``: keep the
    physics-rate truth (time, qpos, qvel, qacc, ctrl, sensordata) for :meth:`result`.
    ``sensor_factory(spec, scene, rng)``: builds a stream's sensor (a scene's own reading chain, e.g.
    the grasp scene's Kinect; default: the scene's ``sensor_factory``); it may return ``None`` for the
    default :func:`sim.sensors.make_sensor`.
    ``python_steps_below``: chunks shorter than this many steps (a closed loop's ticks) are stepped
    with ``mj_step`` from Python, which gives the same states and sensor readings as
    ``mujoco.rollout`` without its per-call set-up cost.
    """

    def __init__(self, scene: Scene, streams: dict[str, StreamSpec] | None = None, *,
                 rng: np.random.Generator, data: mujoco.MjData | None = None, recorder=None,
                 record_rate_hz: float = 30.0, chunk_s: float = 0.5, keep_trace: bool = True,
                 check_stability: bool = True, max_joint_speed: float = MAX_JOINT_SPEED,
                 sensor_factory: Callable[..., Sensor | None] | None = None, python_steps_below: int = 16):
        self.scene = scene
        self.model = scene.model
        self.specs = dict(scene.streams if streams is None else streams)
        self.data = scene.make_data() if data is None else data
        self.dt_s = float(self.model.opt.timestep)
        self.chunk_steps = max(1, int(round(chunk_s / self.dt_s)))
        names = sorted(self.specs)
        children = dict(zip(names, rng.spawn(len(names)))) if names else {}
        factory = sensor_factory if sensor_factory is not None else getattr(scene, "sensor_factory", None)
        self.sensors = {name: self._make_sensor(factory, self.specs[name], children[name])
                        for name in self.specs}
        self.python_steps_below = int(python_steps_below)
        self._buffers = {name: _SampleBuffer(name) for name in self.specs}
        self.recorder = recorder if (recorder is not None and getattr(recorder, "enabled", True)) else None
        self.record_rate_hz = float(record_rate_hz)
        self.keep_trace = keep_trace
        self.check_stability = check_stability
        self.max_joint_speed = float(max_joint_speed)
        self._step = int(round(self.data.time / self.dt_s))
        self._state = np.empty(mujoco.mj_stateSize(self.model, _STATE))
        mujoco.mj_getState(self.model, self.data, self._state, _STATE)
        self._warmstart = self.data.qacc_warmstart.copy()
        self._trace: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "qpos", "qvel", "qacc", "ctrl", "sensordata")}
        self._ticks: dict[int, int] = {}
        self._record_k: int | None = None
        self._rec_data: mujoco.MjData | None = None
        self._warned: dict[str, int] = {}
        self._rollout = None
        self.done = False
        nm = self.model.nmocap
        self._action_fields = tuple((name, shape, math.prod(shape)) for name, shape in (
            ("ctrl", (self.model.nu,)), ("mocap_pos", (nm, 3)), ("mocap_quat", (nm, 4)),
            ("xfrc_applied", (self.model.nbody, 6))))
        self._aranges: dict[int, np.ndarray] = {}
        self._warning_counts = b""
        self._control_spec = int(mujoco.mjtState.mjSTATE_CTRL) | int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)
        if nm:
            self._control_spec |= int(mujoco.mjtState.mjSTATE_MOCAP_POS) | int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)
        self._control_spec_no_xfrc = self._control_spec & ~int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)

    def _make_sensor(self, factory, spec: StreamSpec, rng: np.random.Generator) -> Sensor:
        sensor = factory(spec, self.scene, rng) if factory is not None else None
        return make_sensor(spec, self.scene, rng) if sensor is None else sensor

    # -- clock -----------------------------------------------------------------------------------
    @property
    def now_s(self) -> float:
        """Simulated time reached (s): an exact multiple of the physics step."""
        return self._step * self.dt_s

    def _steps_until(self, t_s: float) -> int:
        return math.ceil(t_s / self.dt_s - 1e-6)

    # -- stepping --------------------------------------------------------------------------------
    def advance(self, until_s: float, controller: Controller | None = None, *,
                commands: Callable[[np.ndarray], np.ndarray] | None = None,
                applied_wrench: Callable[[np.ndarray], np.ndarray] | None = None, progress=None) -> "Run":
        """Simulate up to ``until_s`` (s) under a controller, open-loop commands, or the held controls."""
        if controller is not None and commands is not None:
            raise ValueError("Run.advance: give a controller or open-loop commands, not both")
        if not np.isfinite(until_s):
            raise ValueError(f"Run.advance: until_s must be finite, got {until_s!r}")
        target = int(round(until_s / self.dt_s))
        if target < self._step:
            raise ValueError(f"Run.advance: until_s={until_s} s is before the run's time {self.now_s} s")
        bar = progress(total=target - self._step, desc="simulating") if progress else None
        self.done = False
        rate = None
        if controller is not None:
            rate = float(controller.rate_hz)
            if not (rate > 0 and np.isfinite(rate)):
                raise ValueError(f"controller rate_hz must be a positive number, got {controller.rate_hz!r}")
            key = id(controller)
            if key not in self._ticks:
                self._ticks[key] = int(np.ceil(self.now_s * rate - 1e-6))
        while self._step < target and not self.done:
            end = min(target, self._step + self.chunk_steps)
            if controller is not None:
                k = self._ticks[key]
                tick_step = self._steps_until(k / rate)
                if tick_step <= self._step:
                    self._apply(controller.act(self.now_s, self.observations()))
                    self._ticks[key] = k + 1
                    if self.done:
                        break
                    tick_step = self._steps_until((k + 1) / rate)
                end = min(end, max(tick_step, self._step + 1))
            n0 = self._step
            self._roll(end - self._step, commands, applied_wrench)
            if bar is not None:
                bar.update(self._step - n0)
        if bar is not None:
            bar.close()
        mujoco.mj_setState(self.model, self.data, self._state, _STATE)
        mujoco.mj_forward(self.model, self.data)
        return self

    def _apply(self, action: Action | np.ndarray | None) -> None:
        if action is None:
            return
        if not isinstance(action, Action):
            action = Action(ctrl=np.asarray(action, dtype=float))
        d = self.data
        for name, shape, size in self._action_fields:
            value = getattr(action, name)
            if value is None:
                continue
            value = np.asarray(value, dtype=float)
            if value.size != size:
                raise ValueError(f"controller action {name} has shape {value.shape}, expected {shape}")
            if not (math.isfinite(np.add.reduce(value, axis=None)) or np.isfinite(value).all()):
                raise ValueError(f"controller action {name} is not finite at t = {self.now_s:.4f} s: {value}")
            getattr(d, name)[...] = value.reshape(shape)
        self.done = bool(action.done)

    def _controls(self, t: np.ndarray, commands, applied_wrench, xfrc: bool = True) -> np.ndarray:
        """The rollout's control rows: ctrl, then (with ``xfrc``) the applied wrenches, then mocap targets."""
        n = len(t)
        m, d = self.model, self.data
        width = m.nu + (m.nbody * 6 if xfrc else 0) + m.nmocap * 7
        out = np.empty((n, width))
        if commands is not None:
            out[:, :m.nu] = np.asarray(commands(t), dtype=float).reshape(n, m.nu)
        else:
            out[:, :m.nu] = d.ctrl
        col = m.nu
        if xfrc:
            if applied_wrench is not None:
                out[:, col:col + m.nbody * 6] = np.asarray(applied_wrench(t), dtype=float).reshape(n, m.nbody * 6)
            else:
                out[:, col:col + m.nbody * 6] = d.xfrc_applied.reshape(-1)
            col += m.nbody * 6
        if m.nmocap:
            out[:, col:col + m.nmocap * 3] = d.mocap_pos.reshape(-1)
            out[:, col + m.nmocap * 3:] = d.mocap_quat.reshape(-1)
        return out

    def _roll(self, n: int, commands, applied_wrench) -> None:
        model = self.model
        steps = self._aranges.get(n)
        if steps is None:
            steps = self._aranges[n] = np.arange(n)
        t = (self._step + steps) * self.dt_s
        # without applied wrenches the rollout's own zero xfrc_applied is the same physics, and each step
        # sets (and copies) nbody x 6 fewer numbers
        xfrc = applied_wrench is not None or bool(np.count_nonzero(self.data.xfrc_applied))
        controls = self._controls(t, commands, applied_wrench, xfrc)
        spec = self._control_spec if xfrc else self._control_spec_no_xfrc
        # row 0: the state the chunk starts from; rows 1..n: the states the steps reach (written in
        # place, so the states each step started from are a view, not a stacked copy)
        track = np.empty((n + 1, self._state.shape[0]))
        track[0] = self._state
        if n < self.python_steps_below:
            # held controls are the data's own: setting them before each step would change nothing
            held = commands is None and applied_wrench is None
            sensordata = self._step_python(controls, spec, track[1:], set_controls=not held)
        else:
            sensordata = np.empty((n, model.nsensordata))
            if self._rollout is None:
                self._rollout = rollout.Rollout(nthread=0)
            self._rollout.rollout([model], [self.data], self._state[None], controls[None], control_spec=spec,
                                  skip_checks=True, nstep=n, initial_warmstart=self._warmstart[None],
                                  state=track[1:][None], sensordata=sensordata[None])
        states, pre = track[1:], track[:-1]
        nq, nv = model.nq, model.nv
        qacc = (track[1:, 1 + nq:1 + nq + nv] - track[:-1, 1 + nq:1 + nq + nv]) / self.dt_s
        self._check_physics(t, states)
        chunk = PhysicsChunk(model, t, float((self._step + n) * self.dt_s), pre, sensordata,
                             controls[:, :model.nu], qacc)
        buffers = self._buffers
        for name, sensor in self.sensors.items():
            part = sensor.sample(chunk)
            self._check_stream(part)
            buffers[name].append(part)
        if self.keep_trace:
            for key, value in (("t", t), ("qpos", chunk.qpos), ("qvel", chunk.qvel), ("qacc", qacc),
                               ("ctrl", np.array(controls[:, :model.nu])), ("sensordata", sensordata)):
                self._trace[key].append(value)
        if self.recorder is not None:
            self._record(chunk)
        self._state = states[-1].copy()
        self._warmstart = self.data.qacc_warmstart.copy()
        self._step += n

    def _step_python(self, controls: np.ndarray, spec: int, states: np.ndarray,
                     set_controls: bool = True) -> np.ndarray:
        """What the rollout computes for these controls, stepped one ``mj_step`` at a time: the states
        are written into ``states`` (n, nstate); the sensor data are returned. ``set_controls=False``:
        the data already hold the controls (every row equals them)."""
        m, d = self.model, self.data
        n = controls.shape[0]
        mujoco.mj_setState(m, d, self._state, _STATE)
        d.qacc_warmstart[:] = self._warmstart
        sensordata = np.empty((n, m.nsensordata))
        for i in range(n):
            if set_controls:
                mujoco.mj_setState(m, d, controls[i], spec)
            mujoco.mj_step(m, d)
            mujoco.mj_getState(m, d, states[i], _STATE)
            sensordata[i] = d.sensordata
        return sensordata

    # -- checks ----------------------------------------------------------------------------------
    def _check_physics(self, t: np.ndarray, states: np.ndarray) -> None:
        # the counts are compared as bytes first: a chunk without a new warning costs one copy
        number = getattr(self.data.warning, "number", None)
        counts = None if number is None else number.tobytes()
        if counts is None or counts != self._warning_counts:
            self._warning_counts = counts
            warnings = mujoco_warnings(self.data)
            new = {k: v for k, v in warnings.items() if v > self._warned.get(k, 0)}
            self._warned.update(warnings)
        else:
            new = {}
        if not self.check_stability:
            return
        nq, nv = self.model.nq, self.model.nv
        q = states[:, 1:1 + nq]
        v = states[:, 1 + nq:1 + nq + nv]
        # one reduction each in the common case (the ufuncs themselves: the methods wrap them in Python);
        # NaN fails every comparison
        if nv == 0 or (math.isfinite(np.add.reduce(q, axis=None)) and
                       -self.max_joint_speed <= np.minimum.reduce(v, axis=None) and
                       np.maximum.reduce(v, axis=None) <= self.max_joint_speed):
            if new:
                self._raise_warnings(t, new)
            return
        bad = ~np.all(np.isfinite(q), axis=1) | ~np.all(np.isfinite(v), axis=1)
        fast = np.max(np.abs(np.nan_to_num(v, nan=0.0)), axis=1) > self.max_joint_speed
        if np.any(bad | fast):
            i = int(np.argmax(bad | fast))
            what = "non-finite joint state" if bad[i] else (
                f"joint speed {np.max(np.abs(v[i])):.3g} (limit {self.max_joint_speed:g}) in dof "
                f"{int(np.argmax(np.abs(v[i])))}")
            raise SimulationError(f"simulation diverged at t = {t[i] + self.dt_s:.4f} s: {what}; likely cause: "
                                  "a start pose or command far outside the joint ranges, or forces too large "
                                  "for the time step")
        if new:
            self._raise_warnings(t, new)

    def _raise_warnings(self, t: np.ndarray, new: dict[str, int]) -> None:
        if new:
            names = ", ".join(f"{k} (x{v})" for k, v in new.items())
            raise SimulationError(f"MuJoCo warned during the chunk ending at t = {t[-1] + self.dt_s:.4f} s: {names}; "
                                  "likely cause: the simulation is unstable (too large forces or time step) "
                                  "or the scene exceeds a MuJoCo buffer")

    def _check_stream(self, part: StreamData) -> None:
        if len(part) == 0 or not self.check_stability:
            return
        value = np.asarray(part.value)
        # a finite sum has no NaN or infinity in it (one reduction; an overflowing sum checks in full)
        if value.dtype.kind != "f" or math.isfinite(np.add.reduce(value, axis=None)) or np.isfinite(value).all():
            return
        valid = np.asarray(part.valid, dtype=bool)
        finite = np.isfinite(value.reshape(len(part), -1)).all(axis=1)
        truth_finite = np.isfinite(np.asarray(part.truth, dtype=float).reshape(len(part), -1)).all(axis=1)
        bad = valid & truth_finite & ~finite
        if np.any(bad):
            i = int(np.argmax(bad))
            raise StreamError(f"stream {part.name!r} produced non-finite values from t = {part.t_s[i]:.4f} s; "
                              f"likely cause: a non-finite corruption setting ({self.specs[part.name].corruption})")

    # -- what the robot has ------------------------------------------------------------------------
    def observations(self, now_s: float | None = None) -> Observations:
        """The samples available by ``now_s`` (default: the run's time)."""
        return Observations(self.now_s if now_s is None else now_s, self._buffers, self.sensors)

    def samples(self, name: str) -> StreamData:
        """Every sample of stream ``name`` measured so far (available or not yet), with truth."""
        if name not in self._buffers:
            raise KeyError(f"no stream {name!r} in this run; streams: {', '.join(self._buffers) or 'none'}")
        return self._buffers[name].view()

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings counted so far in this run."""
        return dict(self._warned)

    def trace(self) -> dict[str, np.ndarray]:
        """Physics-rate truth so far: t (s), qpos, qvel, qacc, ctrl, sensordata (needs ``keep_trace``)."""
        m = self.model
        widths = {"qpos": m.nq, "qvel": m.nv, "qacc": m.nv, "ctrl": m.nu, "sensordata": m.nsensordata}
        return {k: (np.concatenate(v) if v else np.zeros((0,) + ((widths[k],) if k in widths else ())))
                for k, v in self._trace.items()}

    def result(self, wrench_sensors: tuple[str, ...] = ("ft_force", "ft_torque")) -> RunResult:
        """The run so far as a :class:`RunResult` (streams and physics-rate truth)."""
        tr = self.trace()
        try:
            idx = sensor_slice(self.model, *wrench_sensors)
            wrench = tr["sensordata"][:, idx]
        except ValueError:
            wrench = np.zeros((len(tr["t"]), 0))
        streams = {name: self.samples(name) for name in self.specs}
        return RunResult(streams, tr["t"], tr["qpos"], tr["qvel"], tr["qacc"], wrench, tr["ctrl"],
                         info={"dt_s": self.dt_s, "n_steps": len(tr["t"]), "mujoco_warnings": self.warnings()})

    # -- recording -------------------------------------------------------------------------------
    def _record(self, chunk: PhysicsChunk) -> None:
        if self._rec_data is None:
            self._rec_data = mujoco.MjData(self.model)
        instants = sample_instants(self.record_rate_hz, chunk.t_s[0], chunk.t_end_s)
        for tk, k in zip(instants, Sensor.step_index(chunk, instants)):
            mujoco.mj_setState(self.model, self._rec_data, chunk.state[k], _STATE)
            mujoco.mj_kinematics(self.model, self._rec_data)
            self.recorder.set_time(float(tk))
            self.recorder.log_bodies(self.model, self._rec_data)

    def close(self) -> None:
        for sensor in self.sensors.values():
            sensor.close()

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class StreamedRun:
    """Runs a scene with open-loop commands from t = 0 and samples every stream of ``specs``."""

    def __init__(self, scene: Scene, specs: dict[str, StreamSpec], rng: np.random.Generator, *,
                 recorder=None, record_rate_hz: float = 30.0, chunk_s: float = 0.5):
        self.scene = scene
        self.specs = specs
        self.rng = rng
        self.recorder = recorder
        self.record_rate_hz = record_rate_hz
        self.chunk_s = chunk_s

    def run(self, commands: Callable[[np.ndarray], np.ndarray], duration_s: float, *,
            data: mujoco.MjData | None = None, progress=None,
            applied_wrench: Callable[[np.ndarray], np.ndarray] | None = None) -> RunResult:
        """Simulate ``duration_s`` seconds; ``commands(t_s) -> (N, nu)`` gives the actuator commands.

        ``applied_wrench(t_s) -> (N, nbody, 6)``: external force (N) and torque (N m) on each body's
        centre of mass, in world coordinates (MuJoCo's ``xfrc_applied``), e.g. pushes on the arm.
        """
        data = self.scene.make_data() if data is None else data
        data.time = 0.0
        run = Run(self.scene, self.specs, rng=self.rng, data=data, recorder=self.recorder,
                  record_rate_hz=self.record_rate_hz, chunk_s=self.chunk_s)
        run.advance(duration_s, commands=commands, applied_wrench=applied_wrench, progress=progress)
        return run.result()

    def close(self) -> None:
        """Nothing to release: renderers are shared per process (``sim.render``)."""
