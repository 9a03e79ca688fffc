"""Proprioception: joint encoders read at the physics rate, differentiated as an embedded DSP does.

The encoder reading (motor side when the transmissions are elastic, ``scene.info["encoder_joints"]``)
is corrupted at the physics rate, then differentiated twice by the backward difference over
``window`` steps (paper 003, eq. 1.1) or taken from the simulator (``derivatives="simulator"``), and
sampled at ``rate_hz`` by zero-order hold of the DSP output. Value = [q, qdot, qddot] (rad, rad/s,
rad/s^2) per joint, plus actuator efforts (N m) when ``effort_sensors`` names MuJoCo sensors
(motor-side readings, e.g. ``actuatorfrc``); truth is the link-side joint state.
"""

from __future__ import annotations

import numpy as np

from ..streams import all_valid
from .base import PhysicsChunk, Sensor, sensor_slice

__all__ = ["ProprioSensor"]


class ProprioSensor(Sensor):
    modality = "proprio"

    def __init__(self, spec, scene, rng):
        super().__init__(spec, scene, rng)
        joints = list(spec.options.get("joints") or scene.info.get("joints", []))
        if not joints:
            raise ValueError(f"stream {spec.name!r}: no joints (set options['joints'] or scene.info['joints'])")
        encoders = list(spec.options.get("encoder_joints") or scene.info.get("encoder_joints", joints))
        self.joints = joints
        self.qpos_idx = scene.joint_qpos_indices(joints)
        self.dof_idx = scene.joint_dof_indices(joints)
        self.enc_qpos_idx = scene.joint_qpos_indices(encoders)
        self.enc_dof_idx = scene.joint_dof_indices(encoders)
        self.derivatives = spec.options.get("derivatives", "numerical")
        if self.derivatives not in ("numerical", "simulator"):
            raise ValueError(f"stream {spec.name!r}: derivatives must be 'numerical' or 'simulator', "
                             f"got {self.derivatives!r}")
        self.window = int(spec.options.get("window", 35))
        if self.window < 1:
            raise ValueError(f"stream {spec.name!r}: window must be >= 1 physics step, got {self.window}")
        efforts = list(spec.options.get("effort_sensors", []))
        self.effort_idx = sensor_slice(scene.model, *efforts, owner=f"stream {spec.name!r}") if efforts else None
        self.channels = [f"{kind}_{j}" for kind in ("q", "qd", "qdd") for j in joints]
        if efforts:
            self.channels += [f"effort_{j}" for j in joints[:len(self.effort_idx)]]
        self._history = np.empty((0, len(joints)))
        self.dt_s = float(scene.model.opt.timestep)
        # columns of a physics state row (time, qpos, qvel, ...) that the sample reads
        nq = scene.model.nq
        self._enc_cols = 1 + self.enc_qpos_idx
        self._enc_vel_cols = 1 + nq + self.enc_dof_idx
        self._truth_cols = np.concatenate([1 + self.qpos_idx, 1 + nq + self.dof_idx])

    def sample(self, chunk: PhysicsChunk) -> "StreamData":  # noqa: F821
        instants, idx = self.instants_and_rows(chunk)
        q_sensed = chunk.state[:, self._enc_cols]
        # the encoder is read (and quantised, noisy) at the DSP rate, before differentiation; every step
        # is corrupted (drift, noise and held values run per step) but only the sampled steps' DSP
        # outputs are evaluated: the zero-order hold reads nothing else
        q_enc, _ = self.corruption.apply(q_sensed, chunk.t_s)
        if self.derivatives == "numerical":
            full = np.concatenate([self._history, q_enc]) if len(self._history) else q_enc
            k = self._history.shape[0]
            qd, qdd = self._differences(full, k + idx)
            # the differences of the next chunk reach 2 windows back
            self._history = full[-(2 * self.window + 1):]
        # value and truth are filled in place, block by block: [q, qd, qdd(, effort)], the value's of the
        # encoders (ne of them), the truth's of the joints (nj; the link side of elastic transmissions)
        m, ne, nj = len(idx), len(self.enc_qpos_idx), len(self.joints)
        n_effort = 0 if self.effort_idx is None else len(self.effort_idx)
        value = np.empty((m, 3 * ne + n_effort))
        truth = np.empty((m, 3 * nj + n_effort))
        rows = chunk.state[idx]
        qacc = chunk.qacc[idx]
        value[:, :ne] = q_enc[idx]
        if self.derivatives == "numerical":
            value[:, ne:2 * ne] = qd
            value[:, 2 * ne:3 * ne] = qdd
        else:
            value[:, ne:2 * ne] = rows[:, self._enc_vel_cols]
            value[:, 2 * ne:3 * ne] = qacc[:, self.enc_dof_idx]
        truth[:, :2 * nj] = rows[:, self._truth_cols]
        truth[:, 2 * nj:3 * nj] = qacc[:, self.dof_idx]
        if n_effort:
            value[:, 3 * ne:] = truth[:, 3 * nj:] = chunk.sensordata[idx[:, None], self.effort_idx]
        return self.stream_data(instants, value, truth, all_valid(m))

    def _differences(self, x: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First and second backward differences of ``x`` at ``rows``, as
        ``backward_difference(backward_difference(x, W, dt), W, dt)[rows]`` gives them (paper 003,
        eq. 1.1, applied twice), computed on the rows those values reach only."""
        if x.shape[0] <= 1:
            zeros = np.zeros((len(rows), x.shape[1]))
            return zeros, zeros.copy()
        w = self.window
        lag = np.minimum(rows, w)
        inner = np.concatenate([rows, rows - lag])      # the first differences the second one takes
        inner_lag = np.minimum(inner, w)
        denom = (np.where(inner_lag > 0, inner_lag, 1) * self.dt_s)[:, None]
        qd = (x[inner] - x[inner - inner_lag]) / denom
        m = len(rows)
        return qd[:m], (qd[:m] - qd[m:]) / denom[:m]
