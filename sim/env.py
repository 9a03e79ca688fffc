"""A ``dm_env.Environment`` view of every scene, so agent code written for dm_control runs unchanged.

``make_env("grasp", seed=0, control_hz=50)`` builds the scene and a :class:`sim.run.Run` over its
declared streams. The observation is, per stream, the newest sample a robot would have by the end of
the control period (``value`` after latency and corruption; zeros before the first arrives) and its
measurement time ``<stream>_t_s`` (NaN before the first); the action is one command per actuator,
bounded by the actuators' ``ctrlrange``; ``step`` advances one control period. With
``mocap_action=True`` the action also carries the position (m) of every mocap body after the actuators'
commands (the grasp scene's position-controlled mount: the arm that carries the hand), unbounded. Rewards are 0: the
testbed's scenarios measure learners, not returns; wrap the environment to add a task.

    import numpy as np
    from sim.env import make_env
    env = make_env("grasp", seed=0)
    spec, rng, ts = env.action_spec(), np.random.default_rng(0), env.reset()
    while not ts.last():
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_env import specs

from sim.run import Run
from sim.scenes import build_scene

__all__ = ["SceneEnvironment", "make_env"]


class SceneEnvironment(dm_env.Environment):
    """One scene as a dm_env environment; see the module docstring."""

    def __init__(self, scene_name: str, *, seed: int = 0, control_hz: float = 50.0, episode_s: float = 10.0,
                 stream_overrides: tuple[str, ...] = (), disabled_streams: tuple[str, ...] = (),
                 mocap_action: bool = False, **scene_options: Any):
        if not control_hz > 0:
            raise ValueError(f"control_hz must be > 0, got {control_hz!r}")
        if not episode_s > 0:
            raise ValueError(f"episode_s must be > 0, got {episode_s!r}")
        self.scene_name = scene_name
        self.control_hz = float(control_hz)
        self.episode_s = float(episode_s)
        self._seed_seq = np.random.SeedSequence(int(seed))
        self._stream_overrides = tuple(stream_overrides)
        self._disabled = tuple(disabled_streams)
        self._mocap_action = bool(mocap_action)
        self._scene_options = scene_options
        self._episode = 0
        self._run: Run | None = None
        self._build()
        self._reset_next = True

    def _build(self) -> None:
        scene_seed, stream_seed = self._seed_seq.spawn(1)[0].spawn(2)
        self.scene = build_scene(self.scene_name, np.random.default_rng(scene_seed), **self._scene_options)
        self._specs = self.scene.stream_specs(self._stream_overrides, self._disabled)
        self._run = Run(self.scene, self._specs, rng=np.random.default_rng(stream_seed), keep_trace=False)
        self._period_steps = max(1, int(round(1.0 / (self.control_hz * self._run.dt_s))))

    def _observation(self) -> dict[str, np.ndarray]:
        obs = self._run.observations()
        out: dict[str, np.ndarray] = {}
        for name, sensor in self._run.sensors.items():
            latest = obs.latest(name)
            if latest is None:
                latest = np.zeros(sensor.value_shape, dtype=sensor.value_dtype)
            out[name] = np.asarray(latest, dtype=sensor.value_dtype).reshape(sensor.value_shape)
            out[f"{name}_t_s"] = np.asarray(obs.latest_time(name), dtype=np.float64)
        return out

    def reset(self) -> dm_env.TimeStep:
        if self._episode > 0:
            self._build()
        self._episode += 1
        self._reset_next = False
        return dm_env.restart(self._observation())

    def step(self, action) -> dm_env.TimeStep:
        if self._reset_next:
            return self.reset()
        m = self.scene.model
        n_mocap = 3 * m.nmocap if self._mocap_action else 0
        action = np.asarray(action, dtype=float).reshape(m.nu + n_mocap)
        ctrl = action[:m.nu]
        lo, hi = m.actuator_ctrlrange.T
        limited = m.actuator_ctrllimited.astype(bool)
        ctrl = np.where(limited, np.clip(ctrl, lo, hi), ctrl)
        self._run.data.ctrl[:] = ctrl
        if n_mocap:
            if not np.all(np.isfinite(action[m.nu:])):
                raise ValueError(f"mocap positions must be finite, got {action[m.nu:]}")
            self._run.data.mocap_pos[:] = action[m.nu:].reshape(m.nmocap, 3)
        run = self._run
        until = run.now_s + self._period_steps * run.dt_s
        run.advance(until)
        obs = self._observation()
        if run.now_s >= self.episode_s - 1e-9:
            self._reset_next = True
            return dm_env.truncation(0.0, obs)
        return dm_env.transition(0.0, obs)

    def observation_spec(self) -> dict[str, specs.Array]:
        out: dict[str, specs.Array] = {}
        for name, sensor in self._run.sensors.items():
            out[name] = specs.Array(sensor.value_shape, sensor.value_dtype, name=name)
            out[f"{name}_t_s"] = specs.Array((), np.float64, name=f"{name}_t_s")
        return out

    def action_spec(self) -> specs.BoundedArray:
        m = self.scene.model
        lo, hi = m.actuator_ctrlrange.T.copy()
        unlimited = ~m.actuator_ctrllimited.astype(bool)
        lo[unlimited], hi[unlimited] = -np.inf, np.inf
        if self._mocap_action:
            lo, hi = np.r_[lo, np.full(3 * m.nmocap, -np.inf)], np.r_[hi, np.full(3 * m.nmocap, np.inf)]
        return specs.BoundedArray(lo.shape, np.float64, lo, hi, name="ctrl")

    def close(self) -> None:
        if self._run is not None:
            self._run.close()


def make_env(scene_name: str, seed: int = 0, control_hz: float = 50.0, **config: Any) -> SceneEnvironment:
    """The scene registered as ``scene_name`` as a ``dm_env.Environment`` (see the module docstring).

    ``config``: ``episode_s``, ``stream_overrides`` (``["STREAM.FIELD=VALUE", ...]``),
    ``disabled_streams``, ``mocap_action`` (mocap positions in the action), and the scene builder's own
    options.
    """
    return SceneEnvironment(scene_name, seed=seed, control_hz=control_hz, **config)
