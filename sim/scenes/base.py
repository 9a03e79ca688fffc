"""The scene: a compiled MuJoCo model, what was drawn at random to build it, and the sensor streams it declares.

A scene owns its sensors' stream specifications the way a dm_control composer entity owns its
observables: ``scene.streams`` maps a stream name to its :class:`sim.streams.StreamSpec` (modality,
rate, latency, corruption). A scene whose sensors need their own reading chains (the grasp scene's
Kinect) names them in ``sensor_factory(spec, scene, rng) -> Sensor | None``, which ``sim.run.Run``
asks before the default sensor of each modality. Builders live beside the models they compose (``sim.scenes.arm``,
``sim.scenes.grasp``, ``sim.scenes.keyboard``); ``sim.scenes`` is the registry.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import mujoco
import numpy as np

from common.atomic import atomic_write
from sim.streams import StreamSpec, select_streams

__all__ = ["Scene", "mujoco_warnings", "load_spec", "look_at_quat"]


@dataclass
class Scene:
    """A compiled scene and what was drawn to build it."""

    name: str
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    info: dict = field(default_factory=dict)
    streams: dict[str, StreamSpec] = field(default_factory=dict)
    sensor_factory: Callable | None = None

    def stream_specs(self, overrides: Iterable[str] = (), disabled: Iterable[str] = ()) -> dict[str, StreamSpec]:
        """The scene's streams with ``STREAM.FIELD=VALUE`` overrides applied and some streams turned off.

        An override naming a stream the scene does not have raises, listing the scene's streams.
        """
        return select_streams(self.streams, overrides, disabled)

    def make_data(self, keyframe: str | None = "home") -> mujoco.MjData:
        """A fresh ``MjData`` reset to ``keyframe`` (when the model has it) and forwarded."""
        data = mujoco.MjData(self.model)
        if keyframe is not None:
            key_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if key_id >= 0:
                mujoco.mj_resetDataKeyframe(self.model, data, key_id)
        mujoco.mj_forward(self.model, data)
        return data

    def write_xml(self, path: str | os.PathLike) -> Path:
        """Write the scene as one MJCF file (atomically)."""
        xml = self.spec.to_xml()
        return atomic_write(path, lambda fh: fh.write(xml.encode("utf-8")))

    def joint_qpos_indices(self, names=None) -> np.ndarray:
        """qpos addresses of the named joints (default: the scene's ``info["joints"]``)."""
        names = self.info["joints"] if names is None else names
        return np.array([self.model.jnt_qposadr[self.model.joint(n).id] for n in names], dtype=int)

    def joint_dof_indices(self, names=None) -> np.ndarray:
        """qvel addresses of the named joints (default: the scene's ``info["joints"]``)."""
        names = self.info["joints"] if names is None else names
        return np.array([self.model.jnt_dofadr[self.model.joint(n).id] for n in names], dtype=int)


_WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING))]


def mujoco_warnings(data: mujoco.MjData) -> dict[str, int]:
    """Names and counts of the MuJoCo warnings raised so far in ``data`` (empty when none)."""
    counts = data.warning.number if hasattr(data.warning, "number") else [w.number for w in data.warning]
    return {_WARNING_NAMES[i]: int(n) for i, n in enumerate(counts) if n > 0}


def load_spec(path: Path) -> mujoco.MjSpec:
    """Load an MJCF file as an MjSpec; a malformed file raises naming the file and MuJoCo's message."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def look_at_quat(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Quaternion of a MuJoCo camera at ``eye`` looking at ``target`` (camera -z forward, +y up)."""
    back = np.asarray(eye, dtype=float) - np.asarray(target, dtype=float)
    back = back / np.linalg.norm(back)
    right = np.cross(np.asarray(up, dtype=float), back)
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, cam_up, back]).flatten())
    return quat
