"""The grasp controller of the Barrett-style hand and the grasp episode: tactile, depth and RGB data.

The scene is :func:`sim.scenes.grasp.build_grasp_scene`. The grasp is a closed loop:
``GraspController.act(now_s, obs)`` sees only what the robot observes (``HandObservation``: the latest
tactile reading, hand joint positions, velocities and servo efforts, the wrist force and the arm's own
commanded position) and returns an ``Action`` (proximal and distal servo targets, the mount position the
arm is sent to, ``done``). Phases: a guarded approach with the palm facing the object and the hand
preshaped (it stops at the first palm-pad load), close (each finger's motor turns until its fingertip
pad reads a load or its distal link stalls; a proximal link blocked on the way stops at the TorqueSwitch
breakaway while its distal link keeps closing, so the hand wraps the object and loads the fingertip
pads), squeeze with torque targets, lift 10 cm, hold, release. Finger 3 squeezes with twice the torque
of fingers 1 and 2, which it opposes together. As a BH8-280 closing to its motors' torque stops, the
squeeze does not depend on the load: the grip-load coupling of human grasping (the grip force rising
with the load felt at the wrist) is an option (``GraspSettings.grip_load_coupling``), off by default,
because it lets the hand feel an object's weight through its own squeeze. Each simulated "individual"
(paper 001: "person A generally grasping objects more firmly than person B, or person A experiencing
more hand tremors") has a grip-strength factor, a tremor and a slow drift. ``run_grasp_episode`` runs
the grasp scene in a ``sim.run.Run`` with the controller in the loop (``GraspPrimitive``, 250 Hz, one
tick per pad scan): the hand observes the scene's streams (``grasp_streams``: the pads scanned at 250 Hz
through their cells' reading chain, the finger encoders and servo efforts, the wrist force), never the
simulator; the episode records the tactile stream at its ``rate_hz`` (the newest scan at each instant)
and keeps the Kinect's depth and RGB frames.

Windows (what the tactile arrays of an episode cover):
* ``"contact_to_lift"``: from the first contact until the lift ends (paper 000, section 4.1, 25 Hz);
* ``"contact_to_release"``: from the first contact until the hold ends (the BDH-5 recordings span the
  grasp and its hold: 8.2-18 s at 25 Hz, 205-450 frames);
* ``"close_to_release"``: from the moment the fingers start to close until the hold ends: the frames
  before and during the closing are kept, so a sequence holds the empty frames and the first sparse
  contacts of paper 000's Fig. 6 (BDH-5);
* ``"hold"``: a stable hold of ``hold_s`` seconds (paper 001, section III: 4 s at 250 Hz = 1000 samples).

A grasp counts as lifted only if the object rose with the hand (at least 5 cm, still within 20 cm of
the palm at the end of the hold) and the pads carried its weight: the vertical force that the taxel
caps exert on the object, averaged over the hold, is at least ``PAD_SUPPORT_MIN_REL`` (half) of its
weight.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from agents.primitives import minimum_jerk
from sim.run import Action as RunAction
from sim.run import Run
from sim.scenes.base import Scene
from sim.scenes.grasp import (
    CAMERA_NAME,
    DEPTH_SIZE_PX,
    FINGER_JOINTS,
    FINGERS,
    HAND_PREFIX,
    OBJECT_PREFIX,
    PHYSICS_DT_S,
    RGB_SIZE_PX,
    build_grasp_scene,
    episode_streams,
    object_class,
    object_extent,
)
from sim.sensors.kinect import KINECT_OPTIONS, KinectDepthModel
from sim.sensors.tactile import CELL_OPTIONS, PADS, TactileCellModel, TactileReader
from sim.streams import Corruption, StreamData

__all__ = [
    "PHASES", "WINDOWS", "GraspEpisode", "run_grasp_episode", "individual_profile", "GraspController", "GraspPlan",
    "HandObservation", "Action", "GraspPrimitive", "bh8_transmission", "replay_physics", "GraspSettings",
    "at_or_before",
]


PHASES = ("approach", "close", "lift", "hold", "release")



WINDOWS = ("contact_to_lift", "contact_to_release", "close_to_release", "hold")



# Physics-side numbers of the primitive (estimates for a BH8-280 on a position-controlled arm)
SETTLE_S = 0.3                 # object settles on the table before the approach



APPROACH_S = 1.0



APPROACH_CLEARANCE_M = 0.06    # palm starts this far in front of the object



PALM_PRESS_M = 0.004           # guarded palm move aims this far past the near face



CLOSE_SPEED_RAD_S = 1.5        # BH8-280 closes 140 deg in about 1 s



CLOSE_TIMEOUT_S = 2.5



CONTACT_FORCE_N = 0.05         # pad force that counts as a touch



CELL_TOUCH_N = 0.03            # a cell counts toward the pad force above this (3 x its noise)



STALL_SPEED_RAD_S = 0.2        # ... when it has (nearly) stopped



SQUEEZE_SETTLE_S = 0.8



GRASP_HEIGHT_REL = 0.45       # grasp at 45 % of the object's height by default ...
GRASP_Z_MAX_M = 0.09          # ... at most this high



LIFT_S = 3.0                   # a slow, careful lift by the arm



GRASP_Z_MIN_M = 0.04          # palm half height 35 mm + 5 mm above the table



LIFT_HEIGHT_M = 0.10



RELEASE_S = 0.6



OPEN_SPEED_RAD_S = 3.0         # fingers open faster than they close (BH8-280 opens in about 0.5 s)



FLEX_MAX_RAD = 2.44            # 140 deg, the flexion limit (bhand.xml)



DIST_MAX_RAD = 0.8377          # 48 deg, the distal limit (bhand.xml)



PRESHAPE_RAD = 0.8             # motor angle of the open hand on the approach: fingers 46 deg up, tips 17 cm apart



DIST_STALL_TORQUE_NM = 0.15    # distal servo effort that counts as a distal link blocked by the object



DIST_LEVER_M = 0.03            # distal joint to the pad centre (56 mm / 2)



MAX_DIST_TORQUE_NM = 0.95      # below the distal servos' 1.0 N m force range



IN_HAND_M = 0.2                # object origin within this distance of the palm: still in the hand



PARK_POS_M = (-0.5, 0.0, 0.3)  # hand out of the way while the object settles



GRIP_LEVER_M = 0.10            # flexion axis to the pad centre, about (70 mm + 56 mm / 2)



BASE_GRIP_FORCE_N = 4.0        # nominal squeeze per finger



GRIP_SPREAD_REL = 0.10         # log-normal spread of the squeeze from grasp to grasp (estimate)



GRIP_LOAD_RATIO = 0.6          # extra grip force per newton of load, per finger (the grip-load coupling option)



# finger 3 opposes fingers 1 and 2 together: twice their torque balances the squeeze on the object
OPPOSITION = np.array([1.0, 1.0, 2.0])



MAX_GRIP_TORQUE_NM = 1.45      # below the proximal servos' 1.5 N m range (the breakaway torque)



PERCEPTION_STD_M = 0.002       # error of the object position the hand is sent to (from the depth camera)



LIFT_SUCCESS_M = 0.05          # "lifted": the object rose at least this much and stayed in the hand ...



# ... and the pads carried its weight: the taxel caps' mean vertical force on the object over the hold
# is at least this share of m g, i.e. the pads carry the larger part (the rest may pass through the
# proximal links or the palm housing, which carry no taxels; a grasp held mostly by those is not a
# grasp its tactile data describes)
PAD_SUPPORT_MIN_REL = 0.5



PAD_LOADED_N = 0.05            # a fingertip pad is loaded when its true taxel sum exceeds this ...



PAD_LOADED_SHARE = 0.9         # ... in at least this share of the hold samples



GRAVITY_M_S2 = 9.81



#: the hand's control loop acts on each pad scan: between two scans it has no new touch to react to
CONTROL_RATE_HZ = 250.0



#: control period of the hand loop, s
CONTROL_DT_S = 1.0 / CONTROL_RATE_HZ



HOLD_CHECK_S = 0.04            # the lift check samples the hold every 40 ms



@functools.lru_cache(maxsize=None)
def individual_profile(individual: int) -> dict[str, float]:
    """Grip style of simulated individual ``individual`` (0 = the nominal robot controller).

    ``grip_scale`` multiplies the squeeze (paper 001: people grip harder or softer), ``tremor_rel`` and
    ``tremor_hz`` give a physiological tremor (8-12 Hz), ``drift_rel`` and ``drift_hz`` a slow loosening
    and firming of the grip (paper 001, Fig. 4: "the grasp can become loose or firm along the way").
    Deterministic in ``individual``.
    """
    if individual < 0:
        raise ValueError(f"individual must be >= 0, got {individual}")
    if individual == 0:
        return {"grip_scale": 1.0, "tremor_rel": 0.01, "tremor_hz": 10.0, "drift_rel": 0.0, "drift_hz": 0.25}
    rng = np.random.default_rng(np.random.SeedSequence([int(individual), 0x6D7D]))
    return {
        "grip_scale": float(rng.uniform(0.6, 1.7)),
        "tremor_rel": float(rng.uniform(0.02, 0.10)),
        "tremor_hz": float(rng.uniform(8.0, 12.0)),
        "drift_rel": float(rng.uniform(0.05, 0.25)),
        "drift_hz": float(rng.uniform(0.15, 0.5)),
    }



def _min_jerk(s: float) -> float:
    """Position factor of the minimum-jerk profile at normalised time ``s`` (clipped to [0, 1])."""
    return float(minimum_jerk(np.asarray(s, dtype=float))[0])



def bh8_transmission(motor_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint targets (proximal, distal) of the finger motors at ``motor_rad`` (proximal units).

    The BH8-280 drives both joints of a finger from one motor: the distal joint turns at 1/3 of the
    proximal (``models/bhand/README.md``). The TorqueSwitch lives in the model: the proximal servo's
    force range is the breakaway torque, so a blocked proximal link stops while the distal one keeps
    following the motor.
    """
    m = np.asarray(motor_rad, dtype=float)
    return np.clip(m, 0.0, FLEX_MAX_RAD), np.clip(m / 3.0, 0.0, DIST_MAX_RAD)



@dataclass
class HandObservation:
    """What the robot has at a control tick: its sensors and its own commands, nothing else.

    ``tactile_n`` (4, 3, 8) the latest tactile reading (after the cell model), N; ``flex_pos_rad``,
    ``dist_pos_rad`` (3,) the proximal and distal joint encoders, ``flex_vel_rad_s`` and
    ``dist_vel_rad_s`` their rates, ``flex_effort_nm`` and ``dist_effort_nm`` the servo efforts (N m);
    ``wrist_force_n`` (3,) the wrist F/T force in world axes (the arm knows its pose), N;
    ``mount_pos_m`` (3,) where the arm was last sent.
    """

    t_s: float
    tactile_n: np.ndarray
    flex_pos_rad: np.ndarray
    flex_vel_rad_s: np.ndarray
    flex_effort_nm: np.ndarray
    dist_pos_rad: np.ndarray
    dist_vel_rad_s: np.ndarray
    dist_effort_nm: np.ndarray
    wrist_force_n: np.ndarray
    mount_pos_m: np.ndarray



@dataclass
class Action:
    """Proximal and distal servo targets (3,) rad each, the mount position (3,) m (None: keep), done."""

    flex_target_rad: np.ndarray
    dist_target_rad: np.ndarray
    mount_pos_m: np.ndarray | None = None
    done: bool = False



@dataclass
class GraspPlan:
    """Where the arm takes the hand (from the perceived object) and how hard the hand squeezes."""

    start_m: np.ndarray
    stop_m: np.ndarray
    base_force_n: float
    hold_s: float
    flex_kp_nm_per_rad: np.ndarray    # the servos' stiffness (the robot's own actuator data)
    dist_kp_nm_per_rad: np.ndarray
    profile: dict
    tremor_phase_rad: float
    drift_phase_rad: float
    preshape_rad: float = 0.0
    #: extra squeeze per newton of load felt at the wrist (0: a BH8 at its torque stop; GRIP_LOAD_RATIO: coupled)
    grip_load_ratio: float = 0.0
    control_dt_s: float = CONTROL_DT_S   # the controller's tick period (its motor ramps step by it)
    #: (4, 3, 8) N: a cell counts as touched above this (3 noise deviations, and more than one count)
    cell_touch_n: np.ndarray = field(default_factory=lambda: np.full((len(PADS), 3, 8), CELL_TOUCH_N))



class GraspController:
    """Closed-loop grasp primitive: ``act(now_s, obs) -> Action`` (phases in ``PHASES``).

    ``now_s`` counts from the start of the approach. Reacts only to ``HandObservation``: a guarded
    approach (stops at the first palm-pad load), per-finger contact when its fingertip pad reads a load
    or its distal link stalls against the object (the proximal link may have stopped long before: the
    TorqueSwitch), a squeeze with torque targets on both joints that does not depend on the load unless
    the plan asks for grip-load coupling (``grip_load_ratio``) on the wrist force.
    ``phase`` (index into ``PHASES``) and the phase times are exposed for logging.
    """

    def __init__(self, plan: GraspPlan):
        self.plan = plan
        self.phase = 0
        self.t_phase = 0.0
        self.motor_rad = np.full(3, plan.preshape_rad)
        self.contact_q = np.full(3, np.nan)
        self.squeeze_since = np.nan
        self.tare_n: np.ndarray | None = None
        self.lift_start_m: np.ndarray | None = None
        self.lift_end_s = np.nan
        self.hold_end_s = np.nan
        self.grip_force_n = plan.base_force_n
        self.load_log_n: list[float] = []
        self.flex_target, self.dist_target = bh8_transmission(self.motor_rad)

    def pad_force(self, tactile_n: np.ndarray) -> np.ndarray:
        """Per-pad load (4,) N: the sum of the cells above their touch threshold (noise stays out)."""
        t = np.asarray(tactile_n).reshape(len(PADS), -1)
        return np.add.reduce(np.where(t > self.plan.cell_touch_n.reshape(len(PADS), -1), t, 0.0), axis=1)

    def _squeeze(self, obs: HandObservation) -> None:
        sq = ~np.isnan(self.contact_q)
        n_squeezing = np.count_nonzero(sq)
        if n_squeezing == 0:
            return
        force = self.grip_force_n * OPPOSITION
        tau_dist = np.clip(force * DIST_LEVER_M, 0.0, MAX_DIST_TORQUE_NM)
        tau_flex = np.clip(force * GRIP_LEVER_M, 0.0, MAX_GRIP_TORQUE_NM)
        if n_squeezing == len(sq):
            # every finger squeezes (the lift and the hold): the same sums without the masks
            self.flex_target[:] = obs.flex_pos_rad + tau_flex / self.plan.flex_kp_nm_per_rad
            self.dist_target[:] = obs.dist_pos_rad + tau_dist / self.plan.dist_kp_nm_per_rad
            return
        self.flex_target[sq] = obs.flex_pos_rad[sq] + tau_flex[sq] / self.plan.flex_kp_nm_per_rad[sq]
        self.dist_target[sq] = obs.dist_pos_rad[sq] + tau_dist[sq] / self.plan.dist_kp_nm_per_rad[sq]

    def _enter(self, phase: int, now_s: float) -> None:
        self.phase, self.t_phase = phase, now_s

    def _action(self, mount=None, done: bool = False) -> Action:
        return Action(self.flex_target.copy(), self.dist_target.copy(), mount, done)

    def act(self, now_s: float, obs: HandObservation) -> Action:
        plan = self.plan
        pad = self.pad_force(obs.tactile_n)
        name = PHASES[self.phase]
        mount = None
        if name == "approach":
            s = _min_jerk((now_s - self.t_phase) / APPROACH_S)
            palm_touch = pad[3] > CONTACT_FORCE_N
            if not palm_touch:
                mount = plan.start_m + s * (plan.stop_m - plan.start_m)
            if s >= 1.0 or palm_touch:
                self._enter(1, now_s)
                self.tare_n = obs.wrist_force_n.copy()
        elif name == "close":
            free = np.isnan(self.contact_q)
            stalled = (obs.dist_effort_nm > DIST_STALL_TORQUE_NM) & (np.abs(obs.dist_vel_rad_s) < STALL_SPEED_RAD_S)
            touched = free & ((pad[:3] > CONTACT_FORCE_N) | stalled)
            self.contact_q[touched] = obs.flex_pos_rad[touched]
            free &= ~touched
            self.motor_rad[free] = np.minimum(self.motor_rad[free] + CLOSE_SPEED_RAD_S * plan.control_dt_s,
                                              FLEX_MAX_RAD)
            flex, dist = bh8_transmission(self.motor_rad)
            self.flex_target[free], self.dist_target[free] = flex[free], dist[free]
            self._squeeze(obs)
            if np.all(~np.isnan(self.contact_q)) and np.isnan(self.squeeze_since):
                self.squeeze_since = now_s
            if (not np.isnan(self.squeeze_since) and now_s - self.squeeze_since >= SQUEEZE_SETTLE_S) or \
                    now_s - self.t_phase >= CLOSE_TIMEOUT_S:
                self._enter(2, now_s)
                self.lift_start_m = obs.mount_pos_m.copy()
        elif name in ("lift", "hold"):
            if name == "lift":
                s = _min_jerk((now_s - self.t_phase) / LIFT_S)
                mount = self.lift_start_m + s * np.array([0.0, 0.0, LIFT_HEIGHT_M])
                if s >= 1.0:
                    self._enter(3, now_s)
                    self.lift_end_s = now_s
            elif now_s - self.t_phase >= plan.hold_s:
                self._enter(4, now_s)
                self.hold_end_s = now_s
            # the load is the wrist force change since the tare, along gravity (coupled only if the plan asks)
            load_n = abs(float(obs.wrist_force_n[2] - self.tare_n[2])) if self.tare_n is not None else 0.0
            self.load_log_n.append(load_n)
            prof = plan.profile
            tremor = prof["tremor_rel"] * np.sin(2 * np.pi * prof["tremor_hz"] * now_s + plan.tremor_phase_rad)
            drift = prof["drift_rel"] * np.sin(2 * np.pi * prof["drift_hz"] * now_s + plan.drift_phase_rad)
            grip_n = plan.base_force_n + plan.grip_load_ratio * load_n * prof["grip_scale"]
            self.grip_force_n = grip_n * (1 + tremor + drift)
            self._squeeze(obs)
        elif name == "release":
            step = OPEN_SPEED_RAD_S * plan.control_dt_s
            self.flex_target = np.maximum(self.flex_target - step, 0.0)
            self.dist_target = np.maximum(self.dist_target - step / 3.0, 0.0)
            if now_s - self.t_phase >= RELEASE_S:
                return self._action(None, True)
        return self._action(mount)



@dataclass
class GraspEpisode:
    """One grasp: tactile, camera and joint series with the phase of the controller at each sample.

    Times are seconds since the approach began (the object has settled on the table by then). Camera
    frames run at ``CAMERA_RATE_HZ`` from the start of the approach to the end of the tactile window
    (the frames before contact are what the depth modality sees before touch, paper 000).
    ``link_force_n`` is the normal contact force on each pad's link (``mj_contactForce``, independent of
    the taxels); ``depth_true_m`` and ``tactile_n`` are the truths behind ``depth_m`` and
    ``tactile_reading``.
    """

    object_name: str
    object_class: str
    individual: int
    seed: int
    tactile_t_s: np.ndarray        # (T,) s
    tactile_n: np.ndarray          # (T, 4, 3, 8) true taxel normal force, N
    tactile_reading: np.ndarray    # (T, 4, 3, 8) sensor reading, N
    phase: np.ndarray              # (T,) int index into PHASES
    camera_t_s: np.ndarray         # (F,) s
    depth_m: np.ndarray            # (F, 50, 50) float32, m, Kinect reading (0 = no reading)
    rgb: np.ndarray                # (F, H, W, 3) uint8, camera reading
    joint_t_s: np.ndarray          # (P,) s, the tactile instants
    joint_pos_rad: np.ndarray      # (P, n_joints) rad, hand joints in model order
    joint_names: list[str]
    lifted: bool
    info: dict = field(default_factory=dict)
    link_force_n: np.ndarray | None = None   # (T, 4) N
    depth_true_m: np.ndarray | None = None   # (F, 50, 50) float32, m
    # with keep_replay: what steps the episode's physics again without its sensors and controller
    replay: dict | None = None
    # with keep_streams: every stream's samples over the whole episode (``sim.streams.StreamData`` by
    # name) and the controller's phase at each control tick (``tick_t_s``, ``tick_phase``)
    run_log: dict | None = None



def _object_support(model: mujoco.MjModel, data: mujoco.MjData, obj_id: int, taxel_of_geom: np.ndarray) -> float:
    """Upward force (N, world z) that the taxel caps exert on the object (``mj_contactForce``)."""
    up = 0.0
    wrench = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:
            continue
        g1, g2 = con.geom1, con.geom2
        if taxel_of_geom[g1] >= 0 and model.geom_bodyid[g2] == obj_id:
            sign = 1.0    # the contact force acts on geom2 along +normal
        elif taxel_of_geom[g2] >= 0 and model.geom_bodyid[g1] == obj_id:
            sign = -1.0
        else:
            continue
        mujoco.mj_contactForce(model, data, i, wrench)
        up += sign * float(con.frame.reshape(3, 3).T[2] @ wrench[:3])
    return up



def _cell_touch_threshold(model: TactileCellModel) -> np.ndarray:
    """Per-cell touch threshold (4, 3, 8) N of a reading chain: above 3 noise deviations and one count."""
    quantum = model.resolution_n_per_cm2 * np.broadcast_to(np.asarray(model.cell_area_cm2, float), (len(PADS), 3, 8))
    return np.maximum(np.maximum(3.0 * model.noise_std_n, CELL_TOUCH_N), 1.01 * quantum)



class GraspPrimitive:
    """The grasp controller in a run's loop (``sim.run.Controller``): every ``1 / rate_hz`` it builds a
    :class:`HandObservation` from the streams the robot has (the newest tactile scan, the proprio
    encoders and servo efforts, the wrist force turned into world axes with the pose the arm holds the
    hand in) and its own last commands, asks :class:`GraspController`, and returns the servo targets
    and the mount position as a ``sim.run.Action``.

    ``stop_when(controller)``: the advance ends (``done``) at the first tick it holds, once, so the
    episode can stop rendering frames it will not keep; ``finished`` tells the controller's own end.
    The phase and the mount command of every tick are logged (``log_t_s``, ``log_phase``, ``log_mount_m``).
    """

    def __init__(self, controller: GraspController, model: mujoco.MjModel, data: mujoco.MjData, *,
                 flex_act: np.ndarray, dist_act: np.ndarray, mocap_id: int, wrist_rot: np.ndarray,
                 rate_hz: float = CONTROL_RATE_HZ, stop_when=None):
        self.controller = controller
        self.rate_hz = float(rate_hz)
        self.flex_act, self.dist_act, self.mocap_id = flex_act, dist_act, int(mocap_id)
        self.wrist_rot = np.asarray(wrist_rot, dtype=float).reshape(3, 3)
        self._ctrl = data.ctrl.copy()
        self._mocap = data.mocap_pos.copy()
        self.stop_when = stop_when
        self.stopped = False
        self.finished = False
        self.log_t_s: list[float] = []
        self.log_phase: list[int] = []
        self.log_mount_m: list[np.ndarray] = []

    def observe(self, now_s: float, obs) -> HandObservation:
        """The hand's observation at ``now_s`` from the run's streams (zeros before their first sample)."""
        tactile = obs.latest("tactile")
        tactile = np.zeros((len(PADS), 3, 8)) if tactile is None else tactile
        proprio = obs.latest("proprio")
        n = len(FINGER_JOINTS)
        n_joints = (len(proprio) - n) // 3 if proprio is not None else n
        proprio = np.zeros(3 * n_joints + n) if proprio is None else proprio
        q, qd = proprio[:n_joints], proprio[n_joints:2 * n_joints]
        effort = np.abs(proprio[3 * n_joints:3 * n_joints + n])
        wrench = obs.latest("wrench")
        wrist = self.wrist_rot @ (np.zeros(3) if wrench is None else wrench[:3])
        return HandObservation(t_s=now_s, tactile_n=tactile, flex_pos_rad=q[0:3].copy(), flex_vel_rad_s=qd[0:3].copy(),
                               flex_effort_nm=effort[0:3], dist_pos_rad=q[3:6].copy(), dist_vel_rad_s=qd[3:6].copy(),
                               dist_effort_nm=effort[3:6], wrist_force_n=wrist,
                               mount_pos_m=self._mocap[self.mocap_id].copy())

    def act(self, now_s: float, obs) -> RunAction:
        action = self.controller.act(now_s, self.observe(now_s, obs))
        self.log_t_s.append(float(now_s))
        self.log_phase.append(int(self.controller.phase))
        if action.done:
            self.finished = True
            self.log_mount_m.append(self._mocap[self.mocap_id].copy())
            return RunAction(done=True)
        self._ctrl[self.flex_act] = action.flex_target_rad
        self._ctrl[self.dist_act] = action.dist_target_rad
        if action.mount_pos_m is not None:
            self._mocap[self.mocap_id] = action.mount_pos_m
        self.log_mount_m.append(self._mocap[self.mocap_id].copy())
        stop = self.stop_when is not None and not self.stopped and bool(self.stop_when(self.controller))
        self.stopped |= stop
        return RunAction(ctrl=self._ctrl.copy(), mocap_pos=self._mocap.copy(), done=stop)



def at_or_before(times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index of the last entry of sorted ``times`` at or before each ``t`` (0 before the first)."""
    return np.clip(np.searchsorted(times, np.asarray(t) + 1e-9, side="right") - 1, 0, max(len(times) - 1, 0))


#: the finger servos' force ranges in models/bhand/bhand.xml, N m (proximal: the TorqueSwitch breakaway)
FLEX_TORQUE_LIMIT_NM = 1.5
DIST_TORQUE_LIMIT_NM = 1.0


@dataclass
class GraspSettings:
    """The hand's settings a grasp episode may be given: each finger's servo torque limits (N m), in
    finger order f1, f2, f3. ``flex_torque_limit_nm`` is the proximal servo's force range (the
    TorqueSwitch breakaway: a proximal link blocked at it stops while its distal link keeps closing);
    ``dist_torque_limit_nm`` the distal servo's. The defaults are the model's; lower values model a
    weaker or worn motor. The controller still asks for its own torques: a limit below them caps what the
    finger pushes with. ``grip_load_coupling`` adds ``GRIP_LOAD_RATIO`` N of squeeze per N of load felt
    at the wrist during the lift and hold (human-like; a BH8-280 at its torque stop has no such coupling,
    so it is off by default). ``grasp_height_rel`` is the range (low, high) the grasp height is drawn
    from per grasp, as a share of the object's height (clipped to what the hand reaches)."""

    flex_torque_limit_nm: list[float] = field(default_factory=lambda: [FLEX_TORQUE_LIMIT_NM] * len(FINGERS))
    dist_torque_limit_nm: list[float] = field(default_factory=lambda: [DIST_TORQUE_LIMIT_NM] * len(FINGERS))
    grip_load_coupling: bool = False
    grasp_height_rel: list[float] = field(default_factory=lambda: [GRASP_HEIGHT_REL, GRASP_HEIGHT_REL])

    def __post_init__(self) -> None:
        for name, top in (("flex_torque_limit_nm", FLEX_TORQUE_LIMIT_NM),
                          ("dist_torque_limit_nm", DIST_TORQUE_LIMIT_NM)):
            values = [float(v) for v in getattr(self, name)]
            if len(values) != len(FINGERS) or not all(np.isfinite(v) and 0 < v <= top for v in values):
                raise ValueError(f"{name} must be {len(FINGERS)} torques in (0, {top:g}] N m (one per finger), "
                                 f"got {getattr(self, name)!r}")
            setattr(self, name, values)
        lo_hi = [float(v) for v in self.grasp_height_rel]
        if len(lo_hi) != 2 or not (0.0 < lo_hi[0] <= lo_hi[1] < 1.0):
            raise ValueError(f"grasp_height_rel must be [low, high] with 0 < low <= high < 1 (shares of the "
                             f"object's height), got {self.grasp_height_rel!r}")
        self.grasp_height_rel = lo_hi
        self.grip_load_coupling = bool(self.grip_load_coupling)

    def apply(self, model: mujoco.MjModel) -> None:
        """Set the finger servos' force ranges of a grasp-scene ``model`` (in place)."""
        for f, finger in enumerate(FINGERS):
            for joint, limit in (("flex", self.flex_torque_limit_nm[f]), ("dist", self.dist_torque_limit_nm[f])):
                act = model.actuator(f"{HAND_PREFIX}{finger}_{joint}").id
                model.actuator_forcerange[act] = (-limit, limit)


def run_grasp_episode(object_name: str, *, seed: int, individual: int = 0, tactile_rate_hz: float = 25.0,
                      window: str = "contact_to_lift", hold_s: float = 4.0, camera: bool = True,
                      recorder=None, corruption: Corruption | None = None,
                      depth_model: KinectDepthModel | None = None,
                      tactile_model: TactileCellModel | None = None, stream_overrides=(),
                      keep_replay: bool = False, settings: GraspSettings | None = None,
                      keep_streams: bool = False) -> GraspEpisode:
    """Simulate one grasp of ``object_name`` and return its streams (see the module docstring).

    The episode is a ``sim.run.Run`` of the grasp scene with :class:`GraspPrimitive` in the loop. Its
    streams are :func:`episode_streams` (``tactile_rate_hz``: the rate the tactile frames are recorded
    at; ``stream_overrides``: ``STREAM.FIELD=VALUE`` texts, e.g. ``"tactile.rate_hz=12.5"``). The
    pads are scanned at ``tactile.scan_rate_hz`` (250 Hz) through their cells' reading chain, and the
    controller reacts to each scan; a recorded tactile frame is the newest scan at its instant.
    ``tactile_model`` (a ``TactileCellModel``) replaces the chain's figures; ``corruption`` (a
    ``sim.streams.Corruption``) instead corrupts the recorded truth after the episode, and the
    controller then sees the truth. ``depth_model`` (a ``KinectDepthModel``) replaces the Kinect
    chain's figures. ``seed`` fixes everything random in the episode (scene draw, perception error,
    tremor, sensor noise); ``individual`` picks the grip style (``individual_profile``). With
    ``recorder`` (``sim.recorder.Recorder``) the hand, object and camera are logged in 3D, the pads as
    tensors, the frames and the phase. ``keep_replay`` keeps, in ``replay``, the episode's model and, at
    every pad scan, its full physics state, controls and mount target (:func:`replay_physics` steps them
    again: the bare physics cost of the same contacts). ``settings`` (:class:`GraspSettings`) sets the
    finger servos' torque limits; ``keep_streams`` keeps, in ``run_log``, every stream's samples of the
    whole episode and the controller's phase at every tick.
    """
    if window not in WINDOWS:
        raise ValueError(f"window must be one of {', '.join(WINDOWS)}, got {window!r}")
    if tactile_rate_hz <= 0 or hold_s <= 0:
        raise ValueError(f"tactile_rate_hz and hold_s must be > 0, got {tactile_rate_hz}, {hold_s}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x67A5]))
    scene_rng, ctrl_rng, noise_rng, tac_rng = (np.random.default_rng(s) for s in rng.bit_generator.seed_seq.spawn(4))
    profile = individual_profile(int(individual))
    settings = GraspSettings() if settings is None else settings
    scene = build_grasp_scene(scene_rng, object_name)
    model = scene.model
    settings.apply(model)
    data = scene.make_data(keyframe=None)
    if abs(model.opt.timestep - PHYSICS_DT_S) > 1e-12:
        raise ValueError(f"the grasp episode runs at the physics step {PHYSICS_DT_S} s; the model has "
                         f"{model.opt.timestep} s")
    specs, record_rate_hz, scan_rate_hz = _episode_specs(
        scene, tactile_rate_hz=tactile_rate_hz, camera=camera or recorder is not None, overrides=stream_overrides,
        tactile_model=tactile_model, corruption=corruption, depth_model=depth_model)
    reader = TactileReader(model)
    options = specs["tactile"].options
    cells = TactileCellModel(cell_area_cm2=reader.cell_area_cm2,
                             **{k: float(options[k]) for k in CELL_OPTIONS if k in options})
    ids = _HandIds(model, object_name)
    pose = _place_hand(model, data, ids, ctrl_rng, settings.grasp_height_rel)

    # grasp-to-grasp spread of the squeeze: torque control of a cable/worm drive repeats to about 10 %
    base_force = BASE_GRIP_FORCE_N * profile["grip_scale"] * float(np.exp(ctrl_rng.normal(0.0, GRIP_SPREAD_REL)))
    plan = GraspPlan(start_m=pose["start"], stop_m=pose["stop"], base_force_n=base_force, hold_s=hold_s,
                     flex_kp_nm_per_rad=model.actuator_gainprm[ids.flex_act, 0].copy(),
                     dist_kp_nm_per_rad=model.actuator_gainprm[ids.dist_act, 0].copy(), profile=profile,
                     preshape_rad=PRESHAPE_RAD, cell_touch_n=_cell_touch_threshold(cells),
                     grip_load_ratio=GRIP_LOAD_RATIO if settings.grip_load_coupling else 0.0,
                     tremor_phase_rad=float(ctrl_rng.uniform(0, 2 * np.pi)),
                     drift_phase_rad=float(ctrl_rng.uniform(0, 2 * np.pi)), control_dt_s=1.0 / CONTROL_RATE_HZ)
    controller = GraspController(plan)

    def window_over(ctrl: GraspController) -> bool:
        return not np.isnan(ctrl.lift_end_s if window == "contact_to_lift" else ctrl.hold_end_s)

    keep_frames = "depth" in specs and recorder is None and not keep_streams
    primitive = GraspPrimitive(controller, model, data, flex_act=ids.flex_act, dist_act=ids.dist_act,
                               mocap_id=ids.mocap, wrist_rot=pose["wrist_rot"],
                               stop_when=window_over if keep_frames else None)
    total_s = APPROACH_S + CLOSE_TIMEOUT_S + LIFT_S + hold_s + RELEASE_S + 2.0
    with Run(scene, specs, rng=tac_rng, data=data, keep_trace=False) as run:
        run.advance(total_s, primitive)
        if primitive.stopped and not primitive.finished:
            # the frames after the window are not kept: stop rendering them
            for name in ("depth", "rgb"):
                if name in run.sensors:
                    run.sensors[name].active = False
            run.advance(total_s, primitive)
        scans = run.samples("tactile")
        frames = {name: run.samples(name) for name in ("depth", "rgb") if name in specs}
        trace = _EpisodeTrace(model, data, run.sensors["tactile"], primitive, ids.mocap, scans.t_s)
        episode_s = run.now_s
        streams_kept = {name: run.samples(name) for name in run.specs} if keep_streams else None
        warnings_seen = run.warnings()

    first_contact_t, instants = _recording_window(window, scans, trace, controller, hold_s, record_rate_hz,
                                                  episode_s)
    k_rec = at_or_before(trace.scan_t, instants) if len(trace.scan_t) else np.zeros(0, dtype=int)
    tactile_t = np.asarray(instants, dtype=np.float64)
    tactile_n = np.asarray(scans.truth[k_rec], dtype=np.float64).reshape(-1, len(PADS), 3, 8)
    phase = (trace.tick_phase[at_or_before(trace.tick_t, tactile_t)] if len(trace.tick_t)
             else np.zeros(len(tactile_t), dtype=np.int64))
    joint_pos = trace.states[k_rec][:, 1 + ids.hand_qadr] if len(k_rec) else np.zeros((0, len(ids.hand_joints)))
    link_force = np.array([reader.link_normal_force(model, trace.at_scan(k)) for k in k_rec]).reshape(-1, len(PADS))
    if corruption is not None:
        reading_arr, valid = corruption.apply(tactile_n, tactile_t, noise_rng)
    else:
        reading_arr = np.asarray(scans.value[k_rec], dtype=np.float64).reshape(-1, len(PADS), 3, 8)
        valid = np.asarray(scans.valid[k_rec], dtype=bool)
    check = _lift_check(model, scans, trace, controller, reader, ids, pose["obj_z0"], episode_s)

    if recorder is not None:
        _record_episode(recorder, model, frames, scans, trace.tick_t, trace.tick_phase, trace.at_scan)
    camera_t, depth_true, depth_m, rgb = _kept_frames(frames if camera else {}, tactile_t)
    info = dict(scene.info)
    info.update(
        individual_profile=profile, grip_force_base_n=base_force, grasp_height_m=pose["grasp_z"],
        grip_load_coupling=settings.grip_load_coupling,
        first_contact_s=float(first_contact_t), lift_end_s=float(controller.lift_end_s),
        hold_start_s=float(controller.lift_end_s), hold_end_s=float(controller.hold_end_s), hold_s=float(hold_s),
        contact_flex_rad=[float(v) for v in controller.contact_q], window=window,
        tactile_rate_hz=float(record_rate_hz), tactile_scan_rate_hz=float(scan_rate_hz),
        rose_with_hand=check["rose"], pad_support_rel=check["support_rel"],
        fingertips_loaded=check["fingertips_loaded"],
        reading_valid=valid, max_load_n=float(max(controller.load_log_n, default=0.0)), episode_s=float(episode_s),
        mujoco_warnings=warnings_seen,
    )
    return GraspEpisode(
        object_name=object_name, object_class=object_class(object_name), individual=int(individual),
        seed=int(seed), tactile_t_s=tactile_t, tactile_n=tactile_n, tactile_reading=reading_arr, phase=phase,
        camera_t_s=camera_t, depth_m=depth_m, rgb=rgb, joint_t_s=tactile_t,
        joint_pos_rad=np.asarray(joint_pos).reshape(len(tactile_t), len(ids.hand_joints)),
        joint_names=[n[len(HAND_PREFIX):] for n in ids.hand_joints], lifted=check["lifted"], info=info,
        link_force_n=np.asarray(link_force, dtype=np.float64).reshape(-1, len(PADS)), depth_true_m=depth_true,
        replay=trace.replay(episode_s) if keep_replay else None,
        run_log=None if streams_kept is None else {
            "streams": streams_kept, "tick_t_s": trace.tick_t.copy(), "tick_phase": trace.tick_phase.copy()})


def _episode_specs(scene: Scene, *, tactile_rate_hz: float, camera: bool, overrides, tactile_model, corruption,
                   depth_model) -> tuple[dict, float, float]:
    """The episode's streams, the rate it records the tactile frames at and the rate it scans the pads at:
    the run scans the pads (keeping each scan's state), the episode records the scans at the tactile
    stream's rate."""
    specs = episode_streams(tactile_rate_hz=tactile_rate_hz, camera=camera, overrides=overrides, base=scene.streams)
    tac_spec = specs["tactile"]
    options = dict(tac_spec.options)
    if tactile_model is not None:
        options.update({"reading_chain": "cells", **{k: float(getattr(tactile_model, k)) for k in CELL_OPTIONS}})
    if corruption is not None:
        options.pop("reading_chain", None)
    options["keep_states"] = True
    record_rate_hz = float(tac_spec.rate_hz)
    scan_rate_hz = max(float(options.pop("scan_rate_hz", record_rate_hz)), record_rate_hz)
    specs["tactile"] = replace(tac_spec, rate_hz=scan_rate_hz, options=options)
    if depth_model is not None and "depth" in specs:
        kin = {k: getattr(depth_model, k) for k in KINECT_OPTIONS}
        specs["depth"] = replace(specs["depth"], options={**specs["depth"].options, "reading_chain": "kinect", **kin})
        specs["rgb"] = replace(specs["rgb"], corruption=replace(specs["rgb"].corruption,
                                                                 noise_std=depth_model.rgb_noise_std))
    return specs, record_rate_hz, scan_rate_hz


class _HandIds:
    """Indices of the grasp scene's bodies, joints and actuators that the episode uses."""

    def __init__(self, model: mujoco.MjModel, object_name: str):
        self.obj = model.body(OBJECT_PREFIX + object_name).id
        self.obj_qadr = model.jnt_qposadr[model.joint(OBJECT_PREFIX + "free").id]
        self.mocap = model.body_mocapid[model.body("mount").id]
        self.carrier_qadr = model.jnt_qposadr[model.joint("carrier_free").id]
        self.carrier_vadr = model.jnt_dofadr[model.joint("carrier_free").id]
        self.wrist_site = model.site("wrist").id
        self.palm = model.body(HAND_PREFIX + "palm").id
        self.flex_act = np.array([model.actuator(HAND_PREFIX + f"{f}_flex").id for f in FINGERS])
        self.dist_act = np.array([model.actuator(HAND_PREFIX + f"{f}_dist").id for f in FINGERS])
        self.flex_q = np.array([model.jnt_qposadr[model.joint(HAND_PREFIX + f"{f}_flex").id] for f in FINGERS])
        self.dist_q = np.array([model.jnt_qposadr[model.joint(HAND_PREFIX + f"{f}_dist").id] for f in FINGERS])
        self.hand_joints = [model.joint(j).name for j in range(model.njnt)
                            if model.joint(j).name.startswith(HAND_PREFIX)]
        self.hand_qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in self.hand_joints])
        self.weight_n = float(model.body_subtreemass[self.obj]) * GRAVITY_M_S2


def _place_hand(model: mujoco.MjModel, data: mujoco.MjData, ids: _HandIds, ctrl_rng: np.random.Generator,
                height_rel: list[float]) -> dict:
    """Settle the object, then place the preshaped hand in front of it at its perceived position.

    Power grasp: a guarded move brings the palm onto the object's near face (it stops at the first
    palm-pad load); the fingers then wrap it, the TorqueSwitch letting the distal links close on it.
    Returns the approach's ``start`` and ``stop`` (m), ``grasp_z`` (m), the object's settled height
    ``obj_z0`` (m) and ``wrist_rot``, the wrist sensor's axes in the world (the arm's own kinematics).
    """
    dt = model.opt.timestep
    data.mocap_pos[ids.mocap] = PARK_POS_M
    data.qpos[ids.carrier_qadr:ids.carrier_qadr + 3] = data.mocap_pos[ids.mocap]
    for _ in range(int(round(SETTLE_S / dt))):
        mujoco.mj_step(model, data)
    lo, hi = object_extent(model, data, ids.obj)
    seen_centre = 0.5 * (lo + hi) + ctrl_rng.normal(0.0, PERCEPTION_STD_M, size=3)
    grasp_z = float(np.clip(ctrl_rng.uniform(*height_rel) * hi[2], GRASP_Z_MIN_M, GRASP_Z_MAX_M))
    near_face = lo[0] + (seen_centre[0] - 0.5 * (lo[0] + hi[0]))
    x_stop = near_face + PALM_PRESS_M
    start = np.array([x_stop - APPROACH_CLEARANCE_M, seen_centre[1], grasp_z])
    stop = np.array([x_stop, seen_centre[1], grasp_z])
    q = ids.carrier_qadr
    data.mocap_pos[ids.mocap] = start
    data.qpos[q:q + 3] = start
    data.qpos[q + 3:q + 7] = data.mocap_quat[ids.mocap]
    data.qvel[ids.carrier_vadr:ids.carrier_vadr + 6] = 0.0
    # the hand was preshaped while parked
    pre_flex, pre_dist = bh8_transmission(np.full(3, PRESHAPE_RAD))
    data.qpos[ids.flex_q], data.qpos[ids.dist_q] = pre_flex, pre_dist
    data.ctrl[ids.flex_act], data.ctrl[ids.dist_act] = pre_flex, pre_dist
    # the episode's clock starts with the approach (the object has settled)
    data.time = 0.0
    mujoco.mj_forward(model, data)
    return {"start": start, "stop": stop, "grasp_z": grasp_z, "obj_z0": float(data.qpos[ids.obj_qadr + 2]),
            "wrist_rot": data.site_xmat[ids.wrist_site].reshape(3, 3).copy()}


class _EpisodeTrace:
    """What the episode kept of its run for the ground truth: every pad scan's physics state and
    controls, and the controller's phase and mount command at every tick."""

    def __init__(self, model, data, tac_sensor, primitive, mocap_id: int, scan_t: np.ndarray):
        self.model, self.data, self.mocap_id, self.scan_t = model, data, int(mocap_id), scan_t
        n_state = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.states = np.concatenate(tac_sensor.states) if tac_sensor.states else np.zeros((0, n_state))
        self.ctrls = np.concatenate(tac_sensor.ctrls) if tac_sensor.ctrls else np.zeros((0, model.nu))
        self.tick_t = np.asarray(primitive.log_t_s)
        self.tick_phase = np.asarray(primitive.log_phase, dtype=np.int64)
        self.tick_mount = np.asarray(primitive.log_mount_m).reshape(-1, 3)
        self._probe = mujoco.MjData(model)

    def at_scan(self, k: int, forward: bool = True) -> mujoco.MjData:
        """The physics as it was at scan ``k`` (state, controls and mount command), forwarded."""
        model, probe = self.model, self._probe
        mujoco.mj_setState(model, probe, self.states[k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        probe.ctrl[:] = self.ctrls[k]
        probe.mocap_pos[:] = self.data.mocap_pos
        probe.mocap_quat[:] = self.data.mocap_quat
        if len(self.tick_t):
            probe.mocap_pos[self.mocap_id] = self.tick_mount[at_or_before(self.tick_t, self.scan_t[k])]
        (mujoco.mj_forward if forward else mujoco.mj_kinematics)(model, probe)
        return probe

    def replay(self, episode_s: float) -> dict:
        """What :func:`replay_physics` steps again: the model, every scan's state, controls and mount."""
        if len(self.tick_t):
            mount = self.tick_mount[at_or_before(self.tick_t, self.scan_t)]
        else:
            mount = np.repeat(self.data.mocap_pos[None, self.mocap_id], len(self.scan_t), axis=0)
        return {"model": self.model, "states": self.states, "ctrl": self.ctrls, "mount_m": mount,
                "mocap_id": self.mocap_id, "mocap_pos": self.data.mocap_pos.copy(),
                "mocap_quat": self.data.mocap_quat.copy(), "scan_t_s": np.asarray(self.scan_t, dtype=np.float64),
                "episode_s": float(episode_s)}


def _recording_window(window: str, scans: StreamData, trace: _EpisodeTrace, controller: GraspController,
                      hold_s: float, record_rate_hz: float, episode_s: float) -> tuple[float, np.ndarray]:
    """The first contact (s) and the window's instants ``t_a + n / rate``, each recording the newest scan."""
    pad_sums = scans.truth.reshape(len(scans), -1).sum(axis=1)
    touched = np.flatnonzero(pad_sums > CONTACT_FORCE_N)
    first_contact_t = float(trace.scan_t[touched[0]]) if len(touched) else np.nan
    lifting = np.flatnonzero(trace.tick_phase >= PHASES.index("lift"))
    lift_start_t = float(trace.tick_t[lifting[0]]) if len(lifting) else np.nan
    closing = np.flatnonzero(trace.tick_phase >= PHASES.index("close"))
    if window == "hold":
        t_a = controller.lift_end_s
    elif window == "close_to_release":
        t_a = float(trace.tick_t[closing[0]]) if len(closing) else np.nan
    elif not np.isnan(first_contact_t) and not first_contact_t > lift_start_t:
        t_a = first_contact_t
    else:
        t_a = lift_start_t
    if np.isnan(t_a):
        instants = np.zeros(0)
    elif window == "hold":
        instants = t_a + np.arange(int(round(hold_s * record_rate_hz))) / record_rate_hz
    else:
        end = controller.lift_end_s if window == "contact_to_lift" else controller.hold_end_s
        end = episode_s if np.isnan(end) else end
        # the window closes as the lift (the hold) ends: a frame at that very tick is the next phase's
        n_frames = int(np.ceil((end - t_a) * record_rate_hz - 1e-6)) if end > t_a else 0
        instants = t_a + np.arange(n_frames) / record_rate_hz
    return first_contact_t, instants[instants <= episode_s + 1e-9]


def _lift_check(model, scans: StreamData, trace: _EpisodeTrace, controller: GraspController, reader: TactileReader,
                ids: _HandIds, obj_z0: float, episode_s: float) -> dict:
    """The lift check: pad support and fingertip loads through the hold, every 40 ms, and whether the
    object rose with the hand (module docstring)."""
    hold_support, hold_pads = [], []
    hold_end = None
    scan_t = trace.scan_t
    if not np.isnan(controller.lift_end_s):
        hold_stop = controller.hold_end_s if not np.isnan(controller.hold_end_s) else episode_s
        checks = controller.lift_end_s + np.arange(0.0, hold_stop - controller.lift_end_s - 1e-9, HOLD_CHECK_S)
        for k in at_or_before(scan_t, checks):
            hold_support.append(_object_support(model, trace.at_scan(k), ids.obj, reader.taxel_of_geom))
            hold_pads.append(scans.truth[k].reshape(len(PADS), -1).sum(axis=1))
    if not np.isnan(controller.hold_end_s):
        end_state = trace.at_scan(int(at_or_before(scan_t, controller.hold_end_s)), forward=False)
        hold_end = (end_state.xpos[ids.obj].copy(), end_state.xpos[ids.palm].copy())
    support = np.asarray(hold_support)
    pads_hold = np.asarray(hold_pads).reshape(-1, len(PADS))
    support_rel = float(support.mean() / ids.weight_n) if len(support) else 0.0
    loaded_share = (pads_hold[:, :3] > PAD_LOADED_N).mean(axis=0) if len(pads_hold) else np.zeros(3)
    rose = False
    if hold_end is not None:
        obj_pos_end, palm_pos_end = hold_end
        in_hand = float(np.linalg.norm(obj_pos_end - palm_pos_end)) < IN_HAND_M
        rose = bool(obj_pos_end[2] - obj_z0 > LIFT_SUCCESS_M and in_hand)
    return {"rose": rose, "support_rel": support_rel,
            "fingertips_loaded": bool(np.all(loaded_share >= PAD_LOADED_SHARE)),
            "lifted": bool(rose and support_rel >= PAD_SUPPORT_MIN_REL)}


def _kept_frames(frames: dict, tactile_t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The camera frames up to the last tactile frame: times (s), true and read depth (m), RGB."""
    if "depth" in frames and len(frames["depth"]):
        depth, rgb_frames = frames["depth"], frames["rgb"]
        end_t = tactile_t[-1] if len(tactile_t) else depth.t_s[-1]
        keep = depth.t_s <= end_t + 1e-9
        return (np.asarray(depth.t_s[keep], dtype=np.float64), np.asarray(depth.truth[keep], dtype=np.float32),
                np.asarray(depth.value[keep], dtype=np.float32),
                np.asarray(rgb_frames.value[:len(depth)][keep], dtype=np.uint8))
    empty_depth = np.zeros((0, *DEPTH_SIZE_PX), dtype=np.float32)
    return np.zeros(0), empty_depth, empty_depth.copy(), np.zeros((0, *RGB_SIZE_PX, 3), dtype=np.uint8)


def replay_physics(replay: dict, data: mujoco.MjData | None = None) -> int:
    """Step an episode's physics again from its kept scan states (``run_grasp_episode(keep_replay=True)``).

    From each scan's full state, with that scan's controls and mount target, ``mj_step`` runs to the next
    scan, so the steps meet the contacts the episode met; no sensor, controller or stream runs. (For can_1
    at seed 0, stepped in order, 2252 of 2430 scan intervals land on the next scan's state bit for bit;
    the kept state leaves out the solver's warm start, so a scan replayed alone lands within about 4e-5.)
    Returns the number of steps taken (the episode's, from its first scan to its end).
    """
    model = replay["model"]
    d = mujoco.MjData(model) if data is None else data
    d.mocap_pos[:] = replay["mocap_pos"]
    d.mocap_quat[:] = replay["mocap_quat"]
    states, ctrl, mount, mid = replay["states"], replay["ctrl"], replay["mount_m"], replay["mocap_id"]
    ends = np.append(replay["scan_t_s"][1:], replay["episode_s"])
    counts = np.maximum(np.rint((ends - replay["scan_t_s"]) / model.opt.timestep).astype(int), 0)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    for k in range(len(states)):
        mujoco.mj_setState(model, d, states[k], full)
        d.ctrl[:] = ctrl[k]
        d.mocap_pos[mid] = mount[k]
        for _ in range(int(counts[k])):
            mujoco.mj_step(model, d)
    return int(counts.sum())



def _record_episode(rec, model: mujoco.MjModel, frames: dict, scans: StreamData, tick_t: np.ndarray,
                    tick_phase: np.ndarray, at_scan) -> None:
    """Log the episode at each camera frame: bodies, depth (also inside the 3D view), RGB, the pads, the phase."""
    rec.log_model(model, root="world")
    cam_path = rec.log_camera(model, CAMERA_NAME, width_px=DEPTH_SIZE_PX[1], height_px=DEPTH_SIZE_PX[0])
    depth, rgb = frames.get("depth"), frames.get("rgb")
    if depth is None or not len(scans):
        return
    for i, t in enumerate(depth.t_s):
        k = int(at_or_before(scans.t_s, t))
        reading = scans.value[k]
        rec.set_time(float(t))
        rec.log_bodies(model, at_scan(k, forward=False), root="world")
        rec.log_depth("sensors/depth", depth.truth[i])
        if cam_path is not None:
            rec.log_depth(f"{cam_path}/depth", depth.truth[i])   # drawn inside the 3D view
        rec.log_scalars("sensors/tactile/pad_sum_n", reading.reshape(4, -1).sum(axis=1), names=list(PADS))
        if rgb is not None and i < len(rgb):
            rec.log_image("sensors/rgb", rgb.truth[i])
        for p, pad in enumerate(PADS):
            rec.log_tensor(f"sensors/tactile/{pad}", reading[p])
        phase = PHASES[int(tick_phase[at_or_before(tick_t, t)])] if len(tick_t) else PHASES[0]
        rec.log_text("sensors/grasp/phase", phase)
