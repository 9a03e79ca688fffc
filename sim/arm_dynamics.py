"""Analytic rigid-body model of the 4-DoF arm's shoulder force/torque sensor (Pinocchio).

The six-axis F/T sensor between shoulder and upper arm reads the internal wrench of the links after it
(F/T paper, eq. 1.2 with x_E = 0): ``x = [f; tau] = M(q) qdd + C(q, qd) qd + G(q)``. That wrench is
linear in the links' inertial parameters (eq. 1.3, ``x = D(q, qd, qdd) eta``); this module builds
``D`` exactly from the same MJCF that MuJoCo simulates, reads the true ``eta`` from a (possibly
perturbed, possibly payload-carrying) MuJoCo model, and reduces ``D`` to the identifiable base
parameters ``phi`` (``x = D_hat phi``, the minimal set used by the weighted least squares of
eqs. 1.9-1.11).

Conventions (the same as MuJoCo's ``force``/``torque`` sensors at site ``ft_sensor``): the wrench the
body before the sensor (``shoulder_3``) exerts on the body after it (``upper_arm``) and its subtree,
force in newtons and torque in newton metres about the site origin, both in the site frame. Gravity
is included. Inertial parameters per link, about the link's body origin and in its body frame, in
Pinocchio's order ``[m, m*cx, m*cy, m*cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` (kg, kg m, kg m^2).

A "link" is a rigid group after the sensor: a MuJoCo body that carries a joint (or the sensor's own
body) together with every body welded to it without a joint. Pinocchio merges such jointless bodies
into the parent joint's inertia, so the regressor is assembled per link from body regressors instead
of from Pinocchio's joint inertias.

>>> dyn = ArmDynamics()
>>> dyn.link_names
('upper_arm', 'forearm')
>>> q, v, a = dyn.home_qpos(), np.zeros(4), np.zeros(4)
>>> bool(np.allclose(dyn.sensor_regressor(q, v, a) @ dyn.true_parameters(), dyn.sensor_wrench(q, v, a)))
True
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import scipy.linalg

from models import model_path

__all__ = ["ArmDynamics", "BaseParameters", "ARM4_XML", "N_PARAMS_PER_LINK", "link_parameters"]

ARM4_XML = model_path("arm4")
#: inertial parameters per rigid link: mass, first moments (3), inertia about the origin (6)
N_PARAMS_PER_LINK = 10


def link_parameters(mass_kg: float, com_m: np.ndarray, inertia_com_kgm2: np.ndarray) -> np.ndarray:
    """The 10 parameters of one rigid body about its frame origin, in Pinocchio's order.

    ``com_m`` is the centre of mass and ``inertia_com_kgm2`` the 3x3 inertia about it, both in the
    frame the parameters are expressed in; the inertia is moved to the origin by Steiner's theorem.

    >>> p = link_parameters(2.0, np.array([0.0, 0.0, 0.5]), np.zeros((3, 3)))
    >>> p.tolist()  # m, m c, then m (|c|^2 1 - c c^T) = diag(0.5, 0.5, 0)
    [2.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0]
    """
    c = np.asarray(com_m, dtype=float)
    i_o = np.asarray(inertia_com_kgm2, dtype=float) + mass_kg * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass_kg, *(mass_kg * c),
                     i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2], i_o[2, 2]])


@dataclass(frozen=True)
class BaseParameters:
    """Identifiable base parameters of the sensor regressor (the ``phi`` of eq. 1.3's reduced form).

    ``columns`` are the indices of the full-parameter columns kept (the independent ones found by
    column-pivoted QR), ``mapping`` the ``(rank, n_full)`` matrix with ``phi = mapping @ eta``, so that
    ``D[:, columns] @ (mapping @ eta) == D @ eta`` for every full parameter vector ``eta``.
    """

    columns: np.ndarray
    mapping: np.ndarray
    names: tuple[str, ...]

    @property
    def rank(self) -> int:
        return int(self.columns.size)

    def regressor(self, full_regressor: np.ndarray) -> np.ndarray:
        """``D_hat``: the base columns of a full regressor of shape (..., 6, n_full)."""
        return np.asarray(full_regressor)[..., self.columns]

    def parameters(self, full_parameters: np.ndarray) -> np.ndarray:
        """``phi = mapping @ eta``."""
        return self.mapping @ np.asarray(full_parameters, dtype=float)


_PARAM_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


class ArmDynamics:
    """Pinocchio model of the arm built from its MJCF, with the sensor wrench and its regressor.

    ``mjcf_path`` is loaded by both Pinocchio and MuJoCo. Pinocchio's MJCF reader places its root at
    the MJCF root body (the ``chest``) and drops that body's pose in the world, so gravity is rotated
    into the chest frame here, from the chest orientation and ``opt.gravity`` of ``mj_model`` (a
    compiled model that mounts this arm, e.g. a scene) or, when it is None, of ``mjcf_path`` itself.
    The chest must be welded to the world in that model. ``prefix`` is the name prefix the arm's
    elements carry in ``mj_model`` (as given to MjSpec ``attach``); it also applies to models passed
    to ``true_parameters``.
    """

    def __init__(self, mjcf_path: str | Path = ARM4_XML, mj_model: mujoco.MjModel | None = None,
                 sensor_site: str = "ft_sensor", root_body: str = "chest", prefix: str = ""):
        self.mjcf_path = Path(mjcf_path)
        if not self.mjcf_path.exists():
            raise FileNotFoundError(f"ArmDynamics: MJCF file {self.mjcf_path} not found")
        self.model = pin.buildModelFromMJCF(str(self.mjcf_path))
        self.data = self.model.createData()
        self.mj_model = mujoco.MjModel.from_xml_path(str(self.mjcf_path)) if mj_model is None else mj_model
        mj = self.mj_model
        self.prefix = prefix

        self.joint_names = tuple(self.model.names[1:])
        missing = [prefix + n for n in self.joint_names
                   if mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, prefix + n) < 0]
        if missing:
            raise ValueError(f"ArmDynamics: joints {missing} of {self.mjcf_path} are not in the MuJoCo model")
        self.nq = self.model.nq

        root_id = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, prefix + root_body)
        if root_id < 0:
            raise ValueError(f"ArmDynamics: root body '{prefix + root_body}' not in the MuJoCo model")
        if mj.body_weldid[root_id] != 0:
            raise ValueError(f"ArmDynamics: root body '{prefix + root_body}' must be welded to the world "
                             "(gravity in its frame would otherwise depend on the state)")
        mj_data = mujoco.MjData(mj)
        mujoco.mj_kinematics(mj, mj_data)
        r_world_chest = mj_data.xmat[root_id].reshape(3, 3)
        # the chest is welded to the world, so its orientation does not depend on qpos
        self.gravity_chest_mps2 = r_world_chest.T @ mj.opt.gravity
        self.model.gravity = pin.Motion(self.gravity_chest_mps2, np.zeros(3))

        if not self.model.existFrame(sensor_site):
            raise ValueError(f"ArmDynamics: site '{sensor_site}' not found in {self.mjcf_path}")
        self.sensor_frame_id = self.model.getFrameId(sensor_site)
        site_id = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, prefix + sensor_site)
        if site_id < 0:
            raise ValueError(f"ArmDynamics: site '{prefix + sensor_site}' not in the MuJoCo model")
        self.link_names = tuple(name[len(prefix):] for name in
                                self._links_after(mj, int(mj.site_bodyid[site_id])))
        self.sensor_body = self.link_names[0]
        self.link_frame_ids = []
        for name in self.link_names:
            if not self.model.existFrame(name, pin.FrameType.BODY):
                raise ValueError(f"ArmDynamics: link body '{name}' has no Pinocchio body frame")
            self.link_frame_ids.append(self.model.getFrameId(name, pin.FrameType.BODY))
        self.n_links = len(self.link_names)
        self.n_params = N_PARAMS_PER_LINK * self.n_links
        self.parameter_names = tuple(f"{link}.{p}" for link in self.link_names for p in _PARAM_NAMES)

    # ------------------------------------------------------------------------------------------------
    @staticmethod
    def _links_after(mj: mujoco.MjModel, sensor_body: int) -> tuple[str, ...]:
        """The sensor's body, then every jointed body in its subtree (rigid-group roots), in tree order."""
        links = [sensor_body]
        for b in range(sensor_body + 1, mj.nbody):
            if ArmDynamics._in_subtree(mj, b, sensor_body) and mj.body_jntnum[b] > 0:
                links.append(b)
        return tuple(mj.body(b).name for b in links)

    @staticmethod
    def _in_subtree(mj: mujoco.MjModel, body: int, root: int) -> bool:
        while body > root:
            body = int(mj.body_parentid[body])
        return body == root

    def home_qpos(self) -> np.ndarray:
        """The ``home`` keyframe's joint positions (rad) of the MuJoCo model, in Pinocchio's joint order."""
        key = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_KEY, self.prefix + "home")
        if key < 0:
            key = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_KEY, "home")
        qpos = self.mj_model.key_qpos[key] if key >= 0 else self.mj_model.qpos0
        return np.array([qpos[self.mj_model.jnt_qposadr[self.mj_model.joint(self.prefix + n).id]]
                         for n in self.joint_names])

    def _check(self, q, v, a) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out = []
        for name, x in (("q", q), ("v", v), ("a", a)):
            arr = np.asarray(x, dtype=float)
            if arr.shape != (self.nq,):
                raise ValueError(f"ArmDynamics: {name} must have shape ({self.nq},), got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ArmDynamics: {name} contains NaN or inf")
            out.append(arr)
        return out[0], out[1], out[2]

    def _sensor_placement(self) -> pin.SE3:
        return self.data.oMf[self.sensor_frame_id]

    # ------------------------------------------------------------------------------------------------
    def sensor_regressor(self, q, v, a) -> np.ndarray:
        """``D(q, qd, qdd)`` of eq. 1.3: the (6, 10*B) matrix with sensor wrench = D @ eta.

        Each link's body regressor (Newton-Euler of one rigid body, with gravity entering as a base
        acceleration) is mapped from the link frame to the sensor frame with the dual action of the
        sensor-from-link placement, and the links are concatenated column-wise.
        """
        q, v, a = self._check(q, v, a)
        return self._regressor(q, v, a)

    def _regressor(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        model, data = self.model, self.data
        # rnea fills the joint velocities and gravity-including accelerations (data.v, data.a_gf) but
        # not the world placements (data.oMi), hence the forward kinematics first
        pin.forwardKinematics(model, data, q)
        pin.rnea(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        o_m_s = self._sensor_placement()
        blocks = []
        for frame_id in self.link_frame_ids:
            y_link = pin.frameBodyRegressor(model, data, frame_id)
            s_m_link = o_m_s.actInv(data.oMf[frame_id])
            blocks.append(s_m_link.toDualActionMatrix() @ y_link)
        return np.hstack(blocks)

    def sensor_regressor_batch(self, Q, V, A) -> np.ndarray:
        """``D`` for N samples at once: Q, V, A of shape (N, nq) give (N, 6, 10*B)."""
        arrays = [np.asarray(x, dtype=float) for x in (Q, V, A)]
        for name, arr in zip(("Q", "V", "A"), arrays):
            if arr.ndim != 2 or arr.shape[1] != self.nq or arr.shape[0] != arrays[0].shape[0]:
                raise ValueError(f"ArmDynamics: {name} must have shape (N, {self.nq}) with a common N, "
                                 f"got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ArmDynamics: {name} contains NaN or inf")
        out = np.empty((arrays[0].shape[0], 6, self.n_params))
        for i, (q, v, a) in enumerate(zip(*arrays)):
            out[i] = self._regressor(q, v, a)
        return out

    def sensor_wrench(self, q, v, a) -> np.ndarray:
        """Sensor wrench [f (N); tau (N m)] for the inertias Pinocchio parsed from the MJCF, by RNEA.

        Independent of the regressor (eq. 1.2 with x_E = 0): the RNEA subtree force ``f_j`` of every
        joint whose parent body is after the sensor, plus ``I a + v x* I v`` of every body welded
        after the sensor (Pinocchio keeps their inertias on FIXED_JOINT frames), all mapped to the
        sensor frame. Changing ``self.model.inertias`` or those frames' inertias changes the result.
        """
        q, v, a = self._check(q, v, a)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        pin.rnea(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        o_m_s = self._sensor_placement()
        wrench = pin.Force.Zero()
        for frame_id in self._welded_frames_after_sensor():
            frame = model.frames[frame_id]
            j_m_f = frame.placement
            v_f = j_m_f.actInv(data.v[frame.parentJoint])
            a_f = j_m_f.actInv(data.a_gf[frame.parentJoint])
            f_body = frame.inertia * a_f + v_f.cross(frame.inertia * v_f)
            wrench += o_m_s.actInv(data.oMf[frame_id]).act(f_body)
        for joint_id in self._child_joints_after_sensor():
            wrench += o_m_s.actInv(data.oMi[joint_id]).act(data.f[joint_id])
        return np.concatenate([wrench.linear, wrench.angular])

    def _after_sensor_body(self, frame_id: int) -> bool:
        """Whether a frame hangs below the sensor's body frame in Pinocchio's frame tree."""
        sensor_body = self.link_frame_ids[0]
        while frame_id != 0:
            if frame_id == sensor_body:
                return True
            frame_id = self.model.frames[frame_id].parentFrame
        return False

    def _welded_frames_after_sensor(self) -> list[int]:
        sensor_joint = self.model.frames[self.link_frame_ids[0]].parentJoint
        out = []
        for i, frame in enumerate(self.model.frames):
            if frame.type != pin.FrameType.FIXED_JOINT or frame.parentJoint != sensor_joint:
                continue
            # the sensor body's own fixed-joint frame is its parent frame; others hang below the body
            if i == self.model.frames[self.link_frame_ids[0]].parentFrame or self._after_sensor_body(i):
                out.append(i)
        return out

    def _child_joints_after_sensor(self) -> list[int]:
        sensor_joint = self.model.frames[self.link_frame_ids[0]].parentJoint
        out = []
        for i, frame in enumerate(self.model.frames):
            if (frame.type == pin.FrameType.JOINT and self.model.parents[frame.parentJoint] == sensor_joint
                    and self._after_sensor_body(i)):
                out.append(frame.parentJoint)
        return out

    # ------------------------------------------------------------------------------------------------
    def true_parameters(self, model: mujoco.MjModel | None = None) -> np.ndarray:
        """``eta``: the (10*B,) inertial parameters of the links after the sensor, read from MuJoCo.

        Each link sums every body of its rigid group (the link body and all bodies welded to it
        without a joint, e.g. a payload attached to the forearm), expressed about the link body's
        origin in its frame. ``model`` defaults to the model this object was built from; a model
        with different inertias or extra welded bodies gives that model's parameters.
        """
        mj = self.mj_model if model is None else model
        data = mujoco.MjData(mj)
        mujoco.mj_kinematics(mj, data)
        params = []
        for link in self.link_names:
            link_id = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, self.prefix + link)
            if link_id < 0:
                raise ValueError(f"ArmDynamics.true_parameters: body '{self.prefix + link}' "
                                 "not in the given model")
            p_link, r_link = data.xpos[link_id], data.xmat[link_id].reshape(3, 3)
            total = np.zeros(N_PARAMS_PER_LINK)
            for b in range(link_id, mj.nbody):
                if mj.body_weldid[b] != mj.body_weldid[link_id] or not self._in_subtree(mj, b, link_id):
                    continue
                r_inertia = r_link.T @ data.ximat[b].reshape(3, 3)
                com = r_link.T @ (data.xipos[b] - p_link)
                inertia_com = r_inertia @ np.diag(mj.body_inertia[b]) @ r_inertia.T
                total += link_parameters(float(mj.body_mass[b]), com, inertia_com)
            params.append(total)
        return np.concatenate(params)

    # ------------------------------------------------------------------------------------------------
    def sample_states(self, rng: np.random.Generator, n_samples: int, velocity_std_rad_s: float = 1.0,
                      acceleration_std_rad_s2: float = 5.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Random (Q, V, A): positions uniform within the joint limits, Gaussian velocities/accelerations."""
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        Q = rng.uniform(lo, hi, size=(n_samples, self.nq))
        V = rng.normal(0.0, velocity_std_rad_s, size=(n_samples, self.nq))
        A = rng.normal(0.0, acceleration_std_rad_s2, size=(n_samples, self.nq))
        return Q, V, A

    def base_parameters(self, rng: np.random.Generator, n_samples: int = 200,
                        rel_tol: float = 1e-8) -> BaseParameters:
        """Identifiable base parameters by column-pivoted QR of a stacked random-sample regressor.

        ``W P = Q R`` with ``W`` the (6 n_samples, 10 B) stack of ``D``; the rank r counts the diagonal
        entries of R above ``rel_tol * |R_00|``; the first r pivoted columns are the base columns and
        the others are exactly ``W_b K`` with ``K = R_11^{-1} R_12``, so ``phi = eta_b + K eta_d``
        (the reduced form ``x = D_hat phi`` after eq. 1.3).
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError("ArmDynamics.base_parameters: rng must be a numpy.random.Generator")
        Q, V, A = self.sample_states(rng, n_samples)
        w = self.sensor_regressor_batch(Q, V, A).reshape(-1, self.n_params)
        _, r, perm = scipy.linalg.qr(w, mode="economic", pivoting=True)
        diag = np.abs(np.diag(r))
        rank = int(np.sum(diag > rel_tol * diag[0]))
        base, dependent = perm[:rank], perm[rank:]
        k = scipy.linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:])
        mapping = np.zeros((rank, self.n_params))
        mapping[:, base] = np.eye(rank)
        mapping[:, dependent] = k
        order = np.argsort(base)  # keep the base columns in the natural parameter order
        return BaseParameters(columns=base[order], mapping=mapping[order],
                              names=tuple(self.parameter_names[i] for i in base[order]))
