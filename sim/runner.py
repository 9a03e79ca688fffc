"""Run a scene under an open-loop controller and turn the physics trace into sensor streams.

The physics runs in C through ``mujoco.rollout`` in chunks; each chunk's per-step trace (joint
positions, velocities, exact accelerations and sensor readings) is sampled by every stream at its
own rate, corrupted with the stream's seeded corruption model, and stamped with its latency. Camera
streams render the state of the physics step at or just before each of their instants.

Streams of the arm scenes (``ARM_STREAMS``):

- ``proprio``: joint encoders (rad) at the physics rate, differentiated as the arm's DSP does
  (backward difference over ``window`` steps, paper 003 eq. 1.1) or taken from the simulator, then
  sampled at ``rate_hz`` (zero-order hold of the DSP output); value = [q, qdot, qddot].
- ``wrench``: the shoulder F/T sensor, [force (N), torque (N m)] in the sensor frame.
- ``depth``: metric depth image (m) of the head camera.
- ``vision``: pixel (u, v) of the hand's centroid in the head camera, from a rendered segmentation.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np
from mujoco import rollout

from .scenes import ARM_JOINTS, Scene
from .streams import (TIME_TOLERANCE_S, Corruption, StreamData, StreamSpec, apply_overrides,
                      backward_difference, interpolate_trace, sample_instants)

__all__ = ["ARM_STREAMS", "StreamedRun", "RunResult", "arm_streams", "CameraSampler"]

# ATI Mini45 (SI-145-5): resolution 1/16 N in force and 1/752 N m in torque (ATI datasheet); noise
# is taken at about one resolution step.
MINI45_FORCE_RESOLUTION_N = 1.0 / 16.0
MINI45_TORQUE_RESOLUTION_NM = 1.0 / 752.0
# iCub joint encoders: 12-bit absolute (AEA) encoders on the joint side, 2 pi / 4096 rad per count.
ENCODER_RESOLUTION_RAD = 2.0 * np.pi / 4096.0

ARM_STREAMS: dict[str, StreamSpec] = {
    "proprio": StreamSpec("proprio", "proprio", rate_hz=50.0, delay_s=0.0,
                          corruption=Corruption(quantum=ENCODER_RESOLUTION_RAD),
                          options={"derivatives": "numerical", "window": 35}),
    "wrench": StreamSpec("wrench", "wrench", rate_hz=1000.0, delay_s=0.0,
                         corruption=Corruption(noise_std=[MINI45_FORCE_RESOLUTION_N] * 3
                                               + [MINI45_TORQUE_RESOLUTION_NM] * 3)),
    "depth": StreamSpec("depth", "depth", rate_hz=10.0, delay_s=0.033,
                        corruption=Corruption(noise_std=0.002),
                        options={"camera": "head_cam", "width": 64, "height": 48}),
    "vision": StreamSpec("vision", "vision", rate_hz=10.0, delay_s=0.033,
                         corruption=Corruption(noise_std=0.5),
                         options={"camera": "head_cam", "width": 160, "height": 120, "geom_prefix": "hand"}),
}


def arm_streams(overrides: list[str] | tuple = (), disabled: tuple = ()) -> dict[str, StreamSpec]:
    """The arm's default streams with ``STREAM.FIELD=VALUE`` overrides and some streams turned off."""
    specs = apply_overrides(copy.deepcopy(ARM_STREAMS), overrides)
    return {k: v for k, v in specs.items() if v.enabled and k not in disabled}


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


class CameraSampler:
    """Renders depth images and segmentation-based pixel positions for one camera size."""

    def __init__(self, model: mujoco.MjModel, camera: str, width: int, height: int):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            cams = [model.camera(i).name for i in range(model.ncam)]
            raise ValueError(f"camera {camera!r} not in the scene; cameras: {', '.join(cams) or 'none'}")
        self.model = model
        self.camera = camera
        self.renderer = mujoco.Renderer(model, height=height, width=width)

    def depth(self, data: mujoco.MjData) -> np.ndarray:
        self.renderer.enable_depth_rendering()
        self.renderer.update_scene(data, camera=self.camera)
        out = self.renderer.render().astype(np.float32)
        self.renderer.disable_depth_rendering()
        return out

    def rgb(self, data: mujoco.MjData) -> np.ndarray:
        self.renderer.update_scene(data, camera=self.camera)
        return self.renderer.render().copy()

    def segmentation(self, data: mujoco.MjData) -> np.ndarray:
        self.renderer.enable_segmentation_rendering()
        self.renderer.update_scene(data, camera=self.camera)
        out = self.renderer.render().copy()
        self.renderer.disable_segmentation_rendering()
        return out

    def centroid(self, data: mujoco.MjData, geom_ids: np.ndarray) -> tuple[np.ndarray, int]:
        """Pixel centroid (u right, v down) of the given geoms and how many pixels they cover."""
        seg = self.segmentation(data)
        mask = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(seg[..., 0], geom_ids)
        count = int(mask.sum())
        if count == 0:
            return np.array([np.nan, np.nan]), 0
        rows, cols = np.nonzero(mask)
        return np.array([cols.mean(), rows.mean()]), count

    def close(self) -> None:
        self.renderer.close()


class StreamedRun:
    """Runs a scene with open-loop commands and samples every stream of ``specs``."""

    def __init__(self, scene: Scene, specs: dict[str, StreamSpec], rng: np.random.Generator, *,
                 joints=ARM_JOINTS, recorder=None, record_rate_hz: float = 30.0, chunk_s: float = 0.5):
        self.scene = scene
        self.model = scene.model
        self.specs = specs
        self.rng = rng
        self.joints = tuple(joints)
        self.recorder = recorder
        self.record_rate_hz = record_rate_hz
        self.dt_s = float(self.model.opt.timestep)
        self.chunk_steps = max(1, int(round(chunk_s / self.dt_s)))
        self.qpos_idx = scene.joint_qpos_indices(self.joints)
        self.dof_idx = scene.joint_dof_indices(self.joints)
        # encoders read the motor side when the transmissions are elastic (truth stays link side)
        self.encoder_joints = tuple(scene.info.get("encoder_joints", self.joints))
        self.enc_qpos_idx = scene.joint_qpos_indices(self.encoder_joints)
        self.enc_dof_idx = scene.joint_dof_indices(self.encoder_joints)
        self._state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self._ft = self._sensor_slice("ft_force", "ft_torque")
        self._cameras: dict[tuple, CameraSampler] = {}
        self._hand_geoms: dict[str, np.ndarray] = {}
        # one child generator per stream, so adding or removing a stream leaves the others unchanged
        names = sorted(specs)
        self._rngs = dict(zip(names, rng.spawn(len(names)))) if names else {}

    def _sensor_slice(self, *names: str) -> np.ndarray | None:
        idx = []
        for name in names:
            sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if sid < 0:
                return None
            adr, dim = self.model.sensor_adr[sid], self.model.sensor_dim[sid]
            idx.extend(range(adr, adr + dim))
        return np.array(idx, dtype=int)

    def _camera(self, spec: StreamSpec) -> CameraSampler:
        key = (spec.options.get("camera", "head_cam"), int(spec.options.get("width", 64)),
               int(spec.options.get("height", 48)))
        if key not in self._cameras:
            self._cameras[key] = CameraSampler(self.model, *key)
        return self._cameras[key]

    def _geoms_with_prefix(self, prefix: str) -> np.ndarray:
        if prefix not in self._hand_geoms:
            ids = [i for i in range(self.model.ngeom) if (self.model.geom(i).name or "").startswith(prefix)]
            if not ids:
                raise ValueError(f"vision stream: no geom named with prefix {prefix!r} in the scene")
            self._hand_geoms[prefix] = np.array(ids)
        return self._hand_geoms[prefix]

    def run(self, commands: Callable[[np.ndarray], np.ndarray], duration_s: float, *,
            data: mujoco.MjData | None = None, progress=None,
            applied_wrench: Callable[[np.ndarray], np.ndarray] | None = None) -> RunResult:
        """Simulate ``duration_s`` seconds; ``commands(t_s) -> (N, nu)`` gives the actuator commands.

        ``applied_wrench(t_s) -> (N, nbody, 6)``: external force (N) and torque (N m) on each body's
        centre of mass, in world coordinates (MuJoCo's ``xfrc_applied``), e.g. pushes on the arm.
        """
        model = self.model
        data = self.scene.make_data() if data is None else data
        n_total = int(round(duration_s / self.dt_s))
        nq, nv = model.nq, model.nv
        state = np.empty(mujoco.mj_stateSize(model, self._state_spec))
        mujoco.mj_getState(model, data, state, self._state_spec)
        parts: dict[str, list[StreamData]] = {name: [] for name in self.specs}
        traces = {k: [] for k in ("t", "qpos", "qvel", "qacc", "wrench", "ctrl")}
        corr_state: dict[str, dict] = {name: {} for name in self.specs}
        record_next = 0
        bar = progress(total=n_total, desc="simulating") if progress else None
        step0 = 0
        while step0 < n_total:
            n = min(self.chunk_steps, n_total - step0)
            t = (step0 + np.arange(n)) * self.dt_s
            ctrl = np.asarray(commands(t), dtype=float).reshape(n, model.nu)
            if applied_wrench is None:
                states, sensordata = rollout.rollout(model, data, state[None], ctrl[None])
            else:
                xfrc = np.asarray(applied_wrench(t), dtype=float).reshape(n, model.nbody * 6)
                spec = int(mujoco.mjtState.mjSTATE_CTRL) | int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)
                states, sensordata = rollout.rollout(model, data, state[None], np.hstack([ctrl, xfrc])[None],
                                                     control_spec=spec)
            states, sensordata = states[0], sensordata[0]
            pre = np.vstack([state[None], states[:-1]])  # the state each step started from, at time t
            qpos = pre[:, 1:1 + nq]
            qvel = pre[:, 1 + nq:1 + nq + nv]
            qvel_next = states[:, 1 + nq:1 + nq + nv]
            qacc = (qvel_next - qvel) / self.dt_s  # exact for explicit Euler (see sim.scenes)
            wrench = sensordata[:, self._ft] if self._ft is not None else np.zeros((n, 0))
            t_end = (step0 + n) * self.dt_s
            for name, spec in self.specs.items():
                parts[name].append(self._sample(spec, t, qpos, qvel, qacc, wrench, pre, t[0], t_end,
                                                corr_state[name]))
            for key, value in (("t", t), ("qpos", qpos), ("qvel", qvel), ("qacc", qacc), ("wrench", wrench),
                               ("ctrl", ctrl)):
                traces[key].append(value)
            if self.recorder is not None:
                record_next = self._record(pre, t, t_end, record_next)
            state = states[-1].copy()
            step0 += n
            if bar is not None:
                bar.update(n)
        if bar is not None:
            bar.close()
        mujoco.mj_setState(model, data, state, self._state_spec)
        mujoco.mj_forward(model, data)
        streams = {name: StreamData.concatenate(p) for name, p in parts.items() if p}
        cat = {k: np.concatenate(v) for k, v in traces.items()}
        return RunResult(streams, cat["t"], cat["qpos"], cat["qvel"], cat["qacc"], cat["wrench"], cat["ctrl"],
                         info={"dt_s": self.dt_s, "n_steps": n_total})

    # -- per-modality sampling -----------------------------------------------------------------
    def _sample(self, spec: StreamSpec, t, qpos, qvel, qacc, wrench, pre, t0, t1, cstate) -> StreamData:
        rng = self._rngs[spec.name]
        instants = sample_instants(spec.rate_hz, t0, t1)
        if spec.modality == "proprio":
            q_true = qpos[:, self.qpos_idx]
            q_sensed = qpos[:, self.enc_qpos_idx]
            # the encoder reading is corrupted at the physics (DSP) rate, before differentiation
            q_enc, _ = spec.corruption.apply(q_sensed, t, rng, drift_start=cstate.get("drift"))
            if np.any(spec.corruption.drift_std_per_sqrt_s):
                cstate["drift"] = (q_enc - q_sensed - np.asarray(spec.corruption.bias))[-1]
            truth = np.hstack([q_true, qvel[:, self.dof_idx], qacc[:, self.dof_idx]])
            if spec.options.get("derivatives", "numerical") == "numerical":
                window = int(spec.options.get("window", 35))
                hist = cstate.get("enc", np.empty((0, q_enc.shape[1])))
                full = np.vstack([hist, q_enc])
                qd_full = backward_difference(full, window, self.dt_s)
                qdd_full = backward_difference(qd_full, window, self.dt_s)
                k = hist.shape[0]
                # the first samples of a run have a shortened window; carry enough history for both passes
                cstate["enc"] = full[-(2 * window + 1):]
                value_steps = np.hstack([q_enc, qd_full[k:], qdd_full[k:]])
            else:
                value_steps = np.hstack([q_enc, qvel[:, self.enc_dof_idx], qacc[:, self.enc_dof_idx]])
            value = interpolate_trace(t, value_steps, instants, hold=True)
            tr = interpolate_trace(t, truth, instants, hold=True)
            channels = [f"{kind}_{j}" for kind in ("q", "qd", "qdd") for j in self.joints]
            return StreamData(spec.name, instants, instants + spec.delay_s, value, tr,
                              np.ones(len(instants), dtype=bool), channels)
        if spec.modality == "wrench":
            tr = interpolate_trace(t, wrench, instants)
            value, valid = spec.corruption.apply(tr, instants, rng, drift_start=cstate.get("drift"))
            if np.any(spec.corruption.drift_std_per_sqrt_s) and len(instants):
                cstate["drift"] = (value - tr - np.asarray(spec.corruption.bias))[-1]
            return StreamData(spec.name, instants, instants + spec.delay_s, value, tr, valid,
                              ["fx", "fy", "fz", "tx", "ty", "tz"])
        if spec.modality in ("depth", "vision", "rgb"):
            return self._sample_camera(spec, t, pre, instants, rng)
        raise ValueError(f"stream {spec.name!r}: modality {spec.modality!r} is not produced by arm scenes")

    def _sample_camera(self, spec: StreamSpec, t, pre, instants, rng) -> StreamData:
        camera = self._camera(spec)
        if getattr(self, "_render_data", None) is None:
            self._render_data = mujoco.MjData(self.model)
        data = self._render_data
        step_idx = np.clip(np.searchsorted(t, instants + TIME_TOLERANCE_S, side="right") - 1, 0, len(t) - 1)
        frames, stamps = [], t[step_idx]
        for k in step_idx:
            mujoco.mj_setState(self.model, data, pre[k], self._state_spec)
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_camlight(self.model, data)
            if spec.modality == "depth":
                frames.append(camera.depth(data))
            elif spec.modality == "rgb":
                frames.append(camera.rgb(data))
            else:
                uv, _ = camera.centroid(data, self._geoms_with_prefix(spec.options.get("geom_prefix", "hand")))
                frames.append(uv)
        if spec.modality == "vision":
            truth = np.array(frames).reshape(len(frames), 2)
            seen = np.all(np.isfinite(truth), axis=1)
            value, valid = spec.corruption.apply(np.where(seen[:, None], truth, 0.0), stamps, rng)
            value[~seen] = np.nan
            return StreamData(spec.name, stamps, stamps + spec.delay_s, value, truth, valid & seen, ["u_px", "v_px"])
        shape = (len(frames),) + ((int(spec.options.get("height", 48)), int(spec.options.get("width", 64)))
                                  + ((3,) if spec.modality == "rgb" else ()))
        truth = np.array(frames).reshape(shape)
        if spec.modality == "rgb":
            return StreamData(spec.name, stamps, stamps + spec.delay_s, truth.copy(), truth,
                              np.ones(len(frames), dtype=bool))
        value, valid = spec.corruption.apply(truth, stamps, rng)
        return StreamData(spec.name, stamps, stamps + spec.delay_s, value.astype(np.float32), truth, valid)

    # -- recording -----------------------------------------------------------------------------
    def _record(self, pre, t, t_end, record_next: int) -> int:
        rec = self.recorder
        if getattr(self, "_rec_data", None) is None:
            self._rec_data = mujoco.MjData(self.model)
        data = self._rec_data
        instants = sample_instants(self.record_rate_hz, t[0], t_end)
        idx = np.clip(np.searchsorted(t, instants + TIME_TOLERANCE_S, side="right") - 1, 0, len(t) - 1)
        for tk, k in zip(instants, idx):
            mujoco.mj_setState(self.model, data, pre[k], self._state_spec)
            mujoco.mj_kinematics(self.model, data)
            rec.set_time(float(tk))
            rec.log_bodies(self.model, data)
        return record_next + len(instants)

    def close(self) -> None:
        for cam in self._cameras.values():
            cam.close()
        self._cameras.clear()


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
