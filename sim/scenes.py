"""Scenes: arenas, robots and props composed in code with MjSpec, with seeded randomisation.

``build_scene(name, rng, **options)`` returns a :class:`Scene` (the edited spec, the compiled model
and what was drawn at random). ``SCENES`` is the explicit registry; ``testbed scene NAME --xml OUT``
writes the compiled scene for ``python -m mujoco.viewer``.
"""

from __future__ import annotations

import importlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import mujoco
import numpy as np

from models import model_path

__all__ = ["Scene", "SCENES", "build_scene", "build_identify_scene", "ARM_JOINTS", "set_actuator_mode",
           "mujoco_warnings"]

#: joint names of the 4-DoF arm, in qpos order
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")

# Velocity-servo gain (N m s/rad): with the armature below, the joint-space inertias are 0.02-0.08
# kg m^2, so kv dt / I stays below 0.1 (explicitly stable) and a velocity step settles in ~20 ms.
VELOCITY_KV_NMS_PER_RAD = 2.0
# Reflected rotor inertia (kg m^2) of each arm joint: the iCub shoulder/elbow use frameless brushless
# motors (rotor inertia about 1e-6 kg m^2) behind 100:1 harmonic drives, i.e. about 1e-6 * 100^2.
# The URDF omits it; it changes the joint-space inertia only, not what the F/T sensor measures.
ARM_ARMATURE_KG_M2 = 0.01


@dataclass
class Scene:
    """A compiled scene and what was drawn to build it."""

    name: str
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    info: dict = field(default_factory=dict)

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
        path = Path(path)
        xml = self.spec.to_xml()
        fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=path.name, suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(xml)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    def joint_qpos_indices(self, names=ARM_JOINTS) -> np.ndarray:
        return np.array([self.model.jnt_qposadr[self.model.joint(n).id] for n in names], dtype=int)

    def joint_dof_indices(self, names=ARM_JOINTS) -> np.ndarray:
        return np.array([self.model.jnt_dofadr[self.model.joint(n).id] for n in names], dtype=int)


def mujoco_warnings(data: mujoco.MjData) -> dict[str, int]:
    """Names and counts of the MuJoCo warnings raised so far in ``data`` (empty when none)."""
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number > 0}


def load_spec(path: Path) -> mujoco.MjSpec:
    """Load an MJCF file as an MjSpec; a malformed file raises naming the file and MuJoCo's message."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def set_actuator_mode(spec: mujoco.MjSpec, mode: str, joints=ARM_JOINTS) -> None:
    """Make the joint actuators position servos, velocity servos or plain torque motors.

    ``ctrl`` is then the target angle (rad), the target velocity (rad/s) or the torque (N m).
    Position servos keep the gains of the model file.
    """
    valid = ("position", "velocity", "torque")
    if mode not in valid:
        raise ValueError(f"actuator_mode {mode!r} unknown; valid: {', '.join(valid)}")
    by_target = {a.target: a for a in spec.actuators}
    for joint in joints:
        act = by_target.get(joint)
        if act is None:
            raise ValueError(f"no actuator drives joint {joint!r}")
        jnt = spec.joint(joint)
        if mode == "position":
            act.ctrlrange = np.array(jnt.range, dtype=float)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        elif mode == "velocity":
            act.set_to_velocity(kv=VELOCITY_KV_NMS_PER_RAD)
            # joint speed limit of the iCub shoulder/elbow motors: about 3 rad/s (datasheet 170 deg/s)
            act.ctrlrange = np.array([-3.0, 3.0])
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        else:
            act.set_to_motor()
            act.ctrlrange = np.array(act.forcerange, dtype=float)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _exact_acceleration_integrator(spec: mujoco.MjSpec) -> None:
    # Explicit Euler without implicit damping: qvel[k+1] = qvel[k] + dt * qacc[k] holds exactly, so the
    # true joint acceleration behind each F/T reading is recoverable from the velocity trace.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP


def build_identify_scene(rng: np.random.Generator, *, actuator_mode: str = "position",
                         payload_kg: float | list = 0.0, payload_radius_m: float = 0.03,
                         inertia_perturbation: float = 0.0, light_jitter: float = 0.1,
                         armature_kg_m2: float = ARM_ARMATURE_KG_M2) -> Scene:
    """The 4-DoF arm on its fixed torso with the head camera (``models/arm4/scene.xml``).

    ``payload_kg``: a sphere of this mass held in the hand (a [low, high] pair draws it uniformly).
    ``inertia_perturbation``: relative standard deviation of multiplicative noise on each link's mass
    and inertia (the simulated arm then differs from the nominal CAD values the analytic model uses).
    ``light_jitter``: relative random change of light intensity and direction.
    ``armature_kg_m2``: reflected rotor inertia on each arm joint (keeps explicit Euler stable).
    """
    spec = load_spec(model_path("arm4", "scene.xml"))
    _exact_acceleration_integrator(spec)
    for joint in ARM_JOINTS:
        spec.joint(joint).armature = armature_kg_m2
    set_actuator_mode(spec, actuator_mode)
    info: dict[str, Any] = {"actuator_mode": actuator_mode}
    if isinstance(payload_kg, (list, tuple)):
        payload_kg = float(rng.uniform(payload_kg[0], payload_kg[1]))
    info["payload_kg"] = float(payload_kg)
    if inertia_perturbation > 0:
        scales = {}
        for body in spec.bodies:
            if body.name in ("world", "") or body.mass <= 0:
                continue
            s = float(np.exp(rng.normal(0.0, inertia_perturbation)))
            body.mass = body.mass * s
            body.inertia = np.asarray(body.inertia) * s
            body.fullinertia = np.asarray(body.fullinertia) * s
            scales[body.name] = s
        info["inertia_scale"] = scales
    if payload_kg > 0:
        hand = spec.site("hand")
        forearm = spec.body("forearm")
        payload = forearm.add_body(name="payload", pos=np.asarray(hand.pos, dtype=float))
        # a solid sphere: I = 2/5 m r^2 about its centre
        inertia = 0.4 * payload_kg * payload_radius_m**2
        payload.mass = payload_kg
        payload.inertia = np.array([inertia, inertia, inertia])
        payload.ipos = np.zeros(3)
        payload.explicitinertial = True
        payload.add_geom(name="payload_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[payload_radius_m, 0, 0],
                         rgba=[0.9, 0.5, 0.1, 1.0], contype=0, conaffinity=0, mass=0)
    if light_jitter > 0:
        for light in spec.lights:
            light.diffuse = np.clip(np.asarray(light.diffuse) * (1 + light_jitter * rng.uniform(-1, 1)), 0, 1)
            direction = np.asarray(light.dir, dtype=float) + light_jitter * rng.normal(size=3)
            light.dir = direction / np.linalg.norm(direction)
    model = spec.compile()
    return Scene("identify", spec, model, info)


def _grasp_builder(rng: np.random.Generator, **options: Any) -> Scene:
    module = importlib.import_module("sim.grasp")
    return module.build_grasp_scene(rng, **options)


#: scene name -> (builder, description)
SCENES: dict[str, tuple[Callable[..., Scene], str]] = {
    "identify": (build_identify_scene, "4-DoF arm with shoulder F/T sensor on a fixed torso, head camera, payload"),
    "grasp": (_grasp_builder, "Barrett-style hand on a position-controlled mount above a table, one object, depth camera"),
}


def build_scene(name: str, rng: np.random.Generator, **options: Any) -> Scene:
    """Build the scene registered as ``name`` (KeyError listing the valid names otherwise)."""
    if name not in SCENES:
        raise KeyError(f"unknown scene {name!r}; valid scenes: {', '.join(SCENES)}")
    return SCENES[name][0](rng, **options)
