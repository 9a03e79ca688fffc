"""Data for internal-force identification from the shoulder F/T sensor (paper 003, section 1.4).

``collect_identification_data`` drives the arm through random point-to-point moves with bell-shaped
velocity profiles, avoiding self-collision, and returns what the arm's DSP reports at 50 Hz: joint
positions from the encoders, velocities and accelerations by numerical differentiation (eq. 1.1,
W = 35 at 1 kHz), and the F/T reading; the ground truth (link-side state, uncorrupted wrench) is
returned beside it. ``push_schedule`` makes random external pushes for the contact-detection
experiment (``x_E = x - x_I``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from agents.primitives import MinimumJerkPointToPoint
from sim.run import StreamedRun
from sim.scenes import ARM_JOINTS, Scene, build_arm_scene
from sim.scenes.arm import MINI45_FORCE_RESOLUTION_N, MINI45_TORQUE_RESOLUTION_NM, arm_streams
from sim.streams import TIME_TOLERANCE_S, Corruption, interpolate_trace

__all__ = ["ARM_PRESETS", "IdentificationData", "collect_identification_data", "Push", "push_schedule",
           "identification_streams", "collision_free_move"]

#: scene options and stream settings of the two arms the experiment runs on
ARM_PRESETS: dict[str, dict] = {
    # the rigid-body model is exact: derivatives from the simulator, no sensor corruption
    "rigid": {"scene": {"series_elastic": False, "cable": False, "payload_kg": 0.0, "inertia_perturbation": 0.0},
              "derivatives": "simulator", "ft_corruption": False, "encoder_quantisation": False},
    # what a real arm adds: elastic transmissions, a cable across the sensor, a hidden payload and
    # link parameters off their CAD values, sensor bias/drift/noise, DSP differentiation
    "realistic": {"scene": {"series_elastic": True, "cable": True, "payload_kg": 0.15,
                            "inertia_perturbation": 0.1},
                  "derivatives": "numerical", "ft_corruption": True, "encoder_quantisation": True},
}

# ATI Mini45 strain-gauge offsets: a bias of the order of a newton after a tare drifts with
# temperature; drift chosen as about 0.5 N (0.01 N m) over a 15-minute run.
FT_BIAS_STD_N = 0.5
FT_BIAS_STD_NM = 0.01
FT_DRIFT_N_PER_SQRT_S = 0.5 / np.sqrt(900.0)
FT_DRIFT_NM_PER_SQRT_S = 0.01 / np.sqrt(900.0)


def identification_streams(preset: dict, rng: np.random.Generator, rate_hz: float = 50.0,
                           window: int = 35, overrides=()) -> dict:
    """Proprio and wrench streams at ``rate_hz`` (paper: 50 Hz), corrupted as the preset says."""
    if preset["ft_corruption"]:
        bias = np.concatenate([rng.normal(0.0, FT_BIAS_STD_N, 3), rng.normal(0.0, FT_BIAS_STD_NM, 3)])
        ft = Corruption(noise_std=[MINI45_FORCE_RESOLUTION_N] * 3 + [MINI45_TORQUE_RESOLUTION_NM] * 3,
                        bias=bias, drift_std_per_sqrt_s=[FT_DRIFT_N_PER_SQRT_S] * 3 + [FT_DRIFT_NM_PER_SQRT_S] * 3,
                        quantum=[MINI45_FORCE_RESOLUTION_N] * 3 + [MINI45_TORQUE_RESOLUTION_NM] * 3)
    else:
        ft = Corruption()
    base = [f"proprio.rate_hz={rate_hz}", f"wrench.rate_hz={rate_hz}",
            f"proprio.derivatives={preset['derivatives']}", f"proprio.window={window}"]
    specs = arm_streams(base + list(overrides), disabled=("depth", "vision"))
    from dataclasses import replace

    specs["wrench"] = replace(specs["wrench"], corruption=ft)
    if not preset["encoder_quantisation"]:
        specs["proprio"] = replace(specs["proprio"], corruption=Corruption())
    return specs


def collision_free_move(scene: Scene, n_checks: int = 12):
    """A validity check for point-to-point moves: no contact at ``n_checks`` poses along the path."""
    model = scene.model
    data = mujoco.MjData(model)
    qidx = scene.joint_qpos_indices()
    motor_idx = scene.joint_qpos_indices(scene.info.get("encoder_joints", ARM_JOINTS))

    def check(start: np.ndarray, target: np.ndarray) -> bool:
        for s in np.linspace(0.0, 1.0, n_checks):
            q = start + s * (target - start)
            data.qpos[qidx] = q
            data.qpos[motor_idx] = q
            mujoco.mj_fwdPosition(model, data)
            if data.ncon > 0:
                return False
        return True

    return check


@dataclass
class IdentificationData:
    """Samples of (q, qdot, qddot) as measured and the F/T reading, with their ground truth."""

    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    wrench: np.ndarray
    q_true: np.ndarray
    qd_true: np.ndarray
    qdd_true: np.ndarray
    wrench_true: np.ndarray
    info: dict = field(default_factory=dict)

    def inputs(self, kind: str, truth: bool = False) -> np.ndarray:
        """Input matrix for ``P`` (q), ``PV`` (q, qd), ``PVA`` (q, qd, qdd) or ``PA`` (q, qdd)."""
        q, qd, qdd = (self.q_true, self.qd_true, self.qdd_true) if truth else (self.q, self.qd, self.qdd)
        parts = {"P": (q,), "PV": (q, qd), "PVA": (q, qd, qdd), "PA": (q, qdd)}
        if kind not in parts:
            raise ValueError(f"unknown input space {kind!r}; valid: {', '.join(parts)}")
        return np.hstack(parts[kind])

    def state(self, kind: str, truth: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) as the rigid-body model sees them for an input space (missing parts are zero)."""
        q, qd, qdd = (self.q_true, self.qd_true, self.qdd_true) if truth else (self.q, self.qd, self.qdd)
        zero = np.zeros_like(q)
        return q, (qd if "V" in kind else zero), (qdd if "A" in kind else zero)

    def subset(self, index: np.ndarray) -> "IdentificationData":
        return IdentificationData(*(getattr(self, k)[index] for k in
                                    ("t_s", "q", "qd", "qdd", "wrench", "q_true", "qd_true", "qdd_true",
                                     "wrench_true")), info=dict(self.info))


def _from_run(result) -> IdentificationData:
    """Pair each proprio sample with the wrench at the same measurement instant ``t_s``.

    Streams are paired by time, never by index. Where the wrench stream has a sample at the proprio
    instant (its rate a multiple of the proprio rate, as at the default 50 Hz or at 500 Hz) that sample
    is taken as it is; between wrench samples (rates that do not divide) the wrench reading and its
    truth are interpolated linearly to the proprio instant. Proprio samples outside the wrench
    stream's time span are dropped rather than extrapolated.
    """
    nj = len(ARM_JOINTS)
    prop, wr = result.streams["proprio"], result.streams["wrench"]
    inside = ((prop.t_s >= wr.t_s[0] - TIME_TOLERANCE_S) & (prop.t_s <= wr.t_s[-1] + TIME_TOLERANCE_S)
              if len(wr) else np.zeros(len(prop), dtype=bool))
    t_s = prop.t_s[inside]
    v, tr = prop.value[inside], prop.truth[inside]
    wrench = interpolate_trace(wr.t_s, wr.value, t_s)
    wrench_true = interpolate_trace(wr.t_s, wr.truth, t_s)
    return IdentificationData(t_s, v[:, :nj], v[:, nj:2 * nj], v[:, 2 * nj:], wrench,
                              tr[:, :nj], tr[:, nj:2 * nj], tr[:, 2 * nj:], wrench_true)


def collect_identification_data(preset_name: str, n_samples: int, rng: np.random.Generator, *,
                                rate_hz: float = 50.0, move_duration_s: float = 4.0, margin_rad: float = 0.1,
                                window: int = 35, progress=None, scene: Scene | None = None,
                                stream_overrides=(), applied_wrench=None, settle_s: float = 1.0,
                                specs: dict | None = None):
    """Run random point-to-point moves and return ``(IdentificationData, scene, specs)``.

    The first ``settle_s`` seconds (the arm settling and the differentiation window filling) are
    dropped. ``applied_wrench`` adds external pushes (see :func:`push_schedule`). Pass the returned
    ``scene`` and ``specs`` to a later call to continue with the same arm and the same sensor (its
    bias included).
    """
    if preset_name not in ARM_PRESETS:
        raise ValueError(f"unknown arm preset {preset_name!r}; valid: {', '.join(ARM_PRESETS)}")
    preset = ARM_PRESETS[preset_name]
    rng_scene, rng_moves, rng_streams, rng_bias = rng.spawn(4)
    if scene is None:
        scene = build_arm_scene(rng_scene, actuator_mode="position", **preset["scene"])
    if specs is None:
        specs = identification_streams(preset, rng_bias, rate_hz, window, stream_overrides)
    model = scene.model
    ranges = np.array([model.joint(j).range for j in ARM_JOINTS])
    data = scene.make_data()
    q0 = data.qpos[scene.joint_qpos_indices()].copy()
    moves = MinimumJerkPointToPoint(rng_moves, ranges, move_duration_s=move_duration_s, margin_rad=margin_rad,
                                    q_start=q0, is_valid=collision_free_move(scene))
    duration_s = settle_s + n_samples / rate_hz
    runner = StreamedRun(scene, specs, rng_streams, chunk_s=2.0)
    result = runner.run(lambda t: moves.commands(np.maximum(t - settle_s, 0.0), "position"), duration_s,
                        data=data, progress=progress, applied_wrench=applied_wrench)
    runner.close()
    for stream in result.streams.values():
        mask = stream.t_s >= settle_s - 1e-9
        for attr in ("t_s", "t_available_s", "value", "truth", "valid"):
            setattr(stream, attr, getattr(stream, attr)[mask])
    out = _from_run(result)
    out.info = {"preset": preset_name, "scene": dict(scene.info), "rate_hz": rate_hz,
                "move_duration_s": move_duration_s, "window": window, "n_moves": len(moves._targets) - 1}
    return out, scene, specs


@dataclass
class Push:
    """An external push: a constant force (N, world frame) through a link's centre of mass."""

    body: str
    t_start_s: float
    duration_s: float
    force_n: np.ndarray


def push_schedule(scene: Scene, rng: np.random.Generator, duration_s: float, *, n_pushes: int,
                  magnitudes_n=(0.5, 1.0, 2.0, 4.0, 8.0), push_duration_s: float = 0.6,
                  bodies=("upper_arm", "forearm"), start_s: float = 1.0, min_gap_s: float = 1.0):
    """Random pushes at random times on random links after the sensor, in random directions.

    Returns ``(pushes, applied_wrench)``, ``applied_wrench(t_s) -> (N, nbody, 6)`` being MuJoCo's
    ``xfrc_applied`` schedule. Each push acts through the link's centre of mass (so it needs no
    lever arm that would change as the arm moves during the push); its place varies by link.
    """
    model = scene.model
    slots = np.arange(start_s, duration_s - push_duration_s - min_gap_s, push_duration_s + min_gap_s)
    if len(slots) < n_pushes:
        raise ValueError(f"{n_pushes} pushes of {push_duration_s} s with {min_gap_s} s gaps do not fit "
                         f"in {duration_s} s")
    starts = np.sort(rng.choice(slots, size=n_pushes, replace=False))
    pushes = []
    for t0 in starts:
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        pushes.append(Push(str(rng.choice(bodies)), float(t0), push_duration_s,
                           float(rng.choice(magnitudes_n)) * direction))
    body_ids = {p.body: model.body(p.body).id for p in pushes}

    def applied_wrench(t_s: np.ndarray) -> np.ndarray:
        out = np.zeros((len(t_s), model.nbody, 6))
        for p in pushes:
            on = (t_s >= p.t_start_s) & (t_s < p.t_start_s + p.duration_s)
            out[on, body_ids[p.body], :3] = p.force_n
        return out

    return pushes, applied_wrench
