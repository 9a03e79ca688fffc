"""Open-loop runs of the arm scenes, kept as a thin layer over :class:`sim.run.Run`.

``StreamedRun(scene, specs, rng).run(commands, duration_s)`` simulates a fresh run from ``data`` (or the
scene's ``home`` key) with open-loop commands and returns a :class:`sim.run.RunResult`; for closed
loops and runs that continue, use :class:`sim.run.Run` directly. ``arm_streams`` gives the arm scene's
declared streams with overrides (``sim.scenes.arm.ARM_STREAMS``).
"""

from __future__ import annotations

from typing import Callable

import mujoco
import numpy as np

from sim.run import Run, RunResult
from sim.scenes.arm import (  # noqa: F401
    ARM_JOINTS,
    ARM_STREAMS,
    ENCODER_RESOLUTION_RAD,
    MINI45_FORCE_RESOLUTION_N,
    MINI45_TORQUE_RESOLUTION_NM,
)
from sim.scenes.base import Scene
from sim.streams import StreamData, StreamSpec, select_streams

__all__ = ["ARM_STREAMS", "StreamedRun", "RunResult", "arm_streams", "log_streams"]


def arm_streams(overrides: list[str] | tuple = (), disabled: tuple = ()) -> dict[str, StreamSpec]:
    """The arm's default streams with ``STREAM.FIELD=VALUE`` overrides and some streams turned off."""
    return select_streams(ARM_STREAMS, overrides, disabled)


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


def log_streams(recorder, streams: dict[str, StreamData], joints=ARM_JOINTS) -> dict[str, int]:
    """Log every stream sample under ``sensors/<stream>/...`` at its measurement time; returns counts."""
    counts: dict[str, int] = {}
    for name, data in streams.items():
        base = f"sensors/{name}"
        nj = len(joints)
        for i in range(len(data)):
            recorder.set_time(float(data.t_s[i]))
            value = data.value[i]
            if data.channels and data.channels[0].startswith("q_"):
                recorder.log_scalars(f"{base}/q", value[:nj], names=list(joints))
                recorder.log_scalars(f"{base}/qd", value[nj:2 * nj], names=list(joints))
                recorder.log_scalars(f"{base}/qdd", value[2 * nj:3 * nj], names=list(joints))
            elif data.channels == ["fx", "fy", "fz", "tx", "ty", "tz"]:
                recorder.log_scalars(f"{base}/force", value[:3], names=["fx", "fy", "fz"])
                recorder.log_scalars(f"{base}/torque", value[3:], names=["tx", "ty", "tz"])
            elif data.channels == ["u_px", "v_px"]:
                if np.all(np.isfinite(value)):
                    recorder.log_points2d(f"{base}/hand", value[None, :])
            elif value.ndim == 3:
                recorder.log_image(base, value)
            elif value.ndim == 2:
                recorder.log_depth(base, value)
            else:
                recorder.log_scalars(base, np.atleast_1d(value), names=data.channels or None)
        counts[name] = len(data)
    return counts
