"""The imitation experiment of paper 002 (3.2-3.3, 5.2): demonstration, trials, sweeps and Table 1.

The pieces, in the order a trial uses them:

- :func:`demonstrate`: the scripted :class:`agents.demonstrator.Demonstrator` plays the notes; the imitator
  receives only what paper 002 gives its robot: the demonstrator's hand image trajectory (its
  ``vision`` stream, resampled to ``n_target`` points, 135 by default, over the demonstration), a
  synthetic touch reference (``p* = 1`` while a key should be down, else 0: section 4, "designed as a
  piece-wise constant reference") and, for a constrained joint, its start angle. The notes the
  demonstrator's sound stream heard are the ground truth. The demonstrator's encoder log at the same
  points is kept too (:attr:`Demonstration.q_rad`). By default (``proprio_reference="held"``) the
  imitator's error vector has the paper's k = 4 rows: hand u, v, binary touch and the held joint's
  constant reference (section 4, ``eps_P = q_eta(t) - q_eta*``); nothing it reads comes from the
  simulator's kinematics, true positions or the demonstrator's joint log. The option
  ``proprio_reference="oracle-ik"`` turns the joint log, re-solved with the held joint by the scene's
  own kinematics (:func:`demonstrated_joint_reference`), into a target for every joint: an oracle a
  robot imitating from its camera does not have, labelled so in every output (:data:`ORACLE_IK_LABEL`).
- :class:`agents.imitator.Experience`: what babbling gave (``S`` of eq. 5 with a binary touch row, ``A`` of eq. 6) and
  the forward-model ensemble (eqs 2-4) learned on the babbling steps; built once per run
  (:func:`experience_from_babbling`) and copied by every trial.
- :class:`agents.imitator.Imitator`: the closed-loop controller (``rate_hz``, ``act(now_s, obs)``). It reads the
  run's observations only (proprio, vision, touch, and the sound events for bookkeeping), never the
  simulator's state. At each reference point k it forms ``eps = r_k - x`` over the referenced
  dimensions (hand u, v, binary touch, and the proprioceptive row of every constrained joint, whose
  reference is its start angle; with a joint reference, every joint's row, the constrained ones still
  referenced to their start angles), asks the inverse model for ``v*`` (eqs 7-9), and moves the position
  servos' set-points by ``v* T`` (the iCub's velocity interface, as babbling does). Algorithm 1 runs
  beside it (:class:`learners.inverse_model.ImitationSupervisor`).
- :func:`imitation_trial`: one trial from the scene's home pose (babbling's start pose); success when
  the note-ons heard (repeats merged) equal the demonstrated ones.
- :class:`ImitationExperiment` and :func:`run_imitation_experiment`: the whole experiment as
  ``testbed imitate`` runs it (babble once, learn the forward ensemble, demonstrate, then the trials,
  Fig. 12's sweeps or Table 1's comparison), from one settings object whose defaults are the
  scenario's; :func:`summarise_trials`, :func:`error_over_time` and :func:`placement_over_trials`
  reduce the trials to the figures the scenario reports.

The imitator's own choices (where the paper is silent) are in :mod:`agents.imitator`.
"""

from __future__ import annotations

import copy
import time
import warnings
from dataclasses import dataclass, field, fields, replace
from typing import Iterable, Sequence

import mujoco
import numpy as np
import scipy.optimize

from agents.babbling import run_keyboard_babbling
from agents.demonstrator import Demonstrator, play_notes
from agents.imitator import (
    CONSTRAINTS,
    EVENT_TOLERANCE_S,
    Experience,
    ImitationSettings,
    Imitator,
    constrained_joints,
    experience_from_babbling,
    fit_direct_inverse,
)
from agents.sensorimotor import SensorimotorData, touch_contact
from common.errors import ConfigError, SimulationError
from learners.inverse_model import RangeSearchInverseModel
from sim.run import Run
from sim.scenes.arm import ARM_JOINTS
from sim.scenes.base import Scene
from sim.sensors.camera import tracker_stats
from sim.scenes.keyboard import (
    HOVER_M,
    NEIGHBOUR_CLEARANCE_M,
    build_keyboard_scene,
    gravity_setpoint,
    key_press_point,
)

__all__ = ["FAILURE_CAUSES", "STARTS", "feasible_start", "Demonstration", "demonstrate", "TrialResult",
           "imitation_trial", "merge_repeats",
           "fingertip_placement", "LATERAL_CLEARANCE_M", "reach_with_held_joints", "PROPRIO_REFERENCES",
           "ORACLE_IK_LABEL", "JointReference",
           "demonstrated_joint_reference", "referenced_rows", "ImitationExperiment", "ImitationResults",
           "IMITATOR_KEYS", "run_imitation_experiment", "summarise_trials", "error_over_time",
           "placement_over_trials", "MODALITIES"]


def merge_repeats(notes: Sequence[int]) -> list[int]:
    """The note sequence with consecutive repeats merged ([64, 64, 67] -> [64, 67])."""
    out: list[int] = []
    for n in notes:
        if not out or out[-1] != int(n):
            out.append(int(n))
    return out


# -- the demonstration ----------------------------------------------------------------------------

@dataclass
class Demonstration:
    """What the imitator receives, and the ground truth.

    ``reference`` (n_target, 3): hand u / width, v / height and the touch reference p* at each point;
    ``t_s`` (n_target,): the demonstration time of each point; ``notes``: the note-ons the
    demonstrator's sound stream heard (repeats merged; the ground truth); ``vision_t_s`` /
    ``vision_uv``: the raw demonstrated vision samples (normalised); ``press_intervals_s``: where p* = 1;
    ``hover_end_s``: when the demonstrator, settled at the hover point above each key, started to press;
    ``q_rad`` (n_target, M): the demonstrator's encoder angles (its ``proprio`` stream, rad) at each
    point, interpolated in time as the vision is: the recorded joint trajectory that a synthetic
    proprioceptive reference is made of (:func:`demonstrated_joint_reference`); empty when not logged.
    """

    reference: np.ndarray
    t_s: np.ndarray
    notes: list[int]
    notes_asked: list[int]
    duration_s: float
    vision_t_s: np.ndarray
    vision_uv: np.ndarray
    press_intervals_s: list[tuple[float, float]]
    hover_end_s: list[float] = field(default_factory=list)
    q_rad: np.ndarray = field(default_factory=lambda: np.zeros((0, len(ARM_JOINTS))))
    tracker: dict = field(default_factory=dict)
    eye_frames: list = field(default_factory=list, repr=False)

    @property
    def n_target(self) -> int:
        return int(self.reference.shape[0])


#: every how many vision frames the demonstration and a recorded trial keep the eye image and tracked points
EYE_FRAME_EVERY = 5


def demonstrate(scene: Scene, notes: Sequence[int], *, n_target: int = 135, seed: int = 0,
                stream_overrides: Iterable[str] = (), move_s: float = 9.0, press_s: float = 2.5,
                hold_timeout_s: float = 1.0, rate_hz: float = 50.0) -> Demonstration:
    """Run the demonstrator on ``notes`` and resample its hand image trajectory to ``n_target`` points.

    The demonstrator moves slowly (``move_s`` from key to key, ``press_s`` down and up) so that two
    notes take about 30 s, as paper 002's demonstration (135 points, "approximately 30 seconds").
    The touch reference is 1 from the middle of each press ramp to the middle of its release ramp
    (the demonstrator's phase log), 0 elsewhere. Raises :class:`ConfigError` for a note off the
    keyboard or out of reach (naming the reachable keys), and :class:`SimulationError` when the
    demonstrator itself did not sound the notes.
    """
    if int(n_target) < 2:
        raise ConfigError(f"n_target must be >= 2 reference points, got {n_target!r}")
    result = play_notes(scene, list(notes), seed=seed,
                        stream_overrides=list(stream_overrides) + [f"vision.option.keep_frames={EYE_FRAME_EVERY}"],
                        demonstrator_options={"move_s": float(move_s), "press_s": float(press_s),
                                              "hold_timeout_s": float(hold_timeout_s), "rate_hz": float(rate_hz)})
    run = result.run
    if "vision" not in run.specs:
        raise ConfigError("the imitation reference is the demonstrator's vision stream; do not disable it")
    vis = run.samples("vision")
    prop = run.samples("proprio")
    tracker, eye_frames = tracker_stats(run.sensors["vision"]), list(run.sensors["vision"].kept)
    width = float(run.specs["vision"].options.get("width", 320))
    height = float(run.specs["vision"].options.get("height", 240))
    run.close()
    uv = np.asarray(vis.value, dtype=float) / np.array([width, height])
    ok = np.asarray(vis.valid, dtype=bool) & np.all(np.isfinite(uv), axis=1)
    if ok.sum() < 2:
        raise SimulationError("the demonstrator's hand was not seen in the vision stream (fewer than 2 samples)")
    log = result.demonstrator.log
    end_s = next((t for t, phase, _ in log if phase == "done"), float(vis.t_s[ok][-1]))
    t_ref = np.linspace(0.0, end_s, int(n_target))
    ref = np.column_stack([np.interp(t_ref, vis.t_s[ok], uv[ok, 0]), np.interp(t_ref, vis.t_s[ok], uv[ok, 1]),
                           np.zeros(len(t_ref))])
    starts = {"press": [], "hold": [], "release": [], "after": []}
    for i, (t, phase, _) in enumerate(log):
        if phase in ("press", "hold", "release"):
            starts[phase].append(float(t))
            if phase == "release":
                starts["after"].append(float(log[i + 1][0]) if i + 1 < len(log) else end_s)
    intervals = [((p + h) / 2, (r + a) / 2) for p, h, r, a in
                 zip(starts["press"], starts["hold"], starts["release"], starts["after"])]
    for a, b in intervals:
        ref[(t_ref >= a) & (t_ref <= b), 2] = 1.0
    nj = len(ARM_JOINTS)
    q_log = np.asarray(prop.value, dtype=float)[:, :nj]
    q_ok = np.asarray(prop.valid, dtype=bool) & np.all(np.isfinite(q_log), axis=1)
    if q_ok.sum() < 2:
        raise SimulationError("the demonstrator's encoders gave fewer than 2 valid proprio samples")
    q_ref = np.column_stack([np.interp(t_ref, prop.t_s[q_ok], q_log[q_ok, j]) for j in range(nj)])
    heard = merge_repeats(result.notes_played)
    if heard != merge_repeats(notes):
        raise SimulationError(f"the demonstrator was asked for {list(notes)} and its sound stream heard "
                              f"{result.notes_played}: no ground truth to imitate")
    return Demonstration(reference=ref, t_s=t_ref, notes=heard, notes_asked=[int(n) for n in notes],
                         duration_s=float(end_s), vision_t_s=np.asarray(vis.t_s[ok]), vision_uv=uv[ok],
                         press_intervals_s=intervals, hover_end_s=list(starts["press"]), q_rad=q_ref,
                         tracker=tracker, eye_frames=eye_frames)


# -- where the fingertip went (evaluation only) ---------------------------------------------------

#: how far the fingertip's centre may be from a white key's centre line, across the key row, while it
#: presses the key below its neighbours' tops without touching them: the key pitch (23.5 mm) minus the
#: key's half width (11 mm, models/keyboard) minus the finger's radius (7 mm, sim.scenes.keyboard)
LATERAL_CLEARANCE_M = NEIGHBOUR_CLEARANCE_M


def fingertip_placement(scene: Scene, demo: Demonstration, steps: list[dict], joint_ranges: np.ndarray,
                        image_size: Sequence[float]) -> list[dict]:
    """Per demonstrated note: where the imitator's fingertip was when it first touched, and at the hover before.

    Evaluation only, never seen by the imitator: the fingertip and the hand centre are computed by
    forward kinematics of the encoder reading logged with each step (``x``), the key's centre line and
    the demonstrator's hover point from the scene. For press ``i`` (the ``i``-th interval where
    p* = 1): ``contact`` is the first step whose reference is in the interval (or the settle steps
    after it) with the hand touching; ``lateral_mm`` its fingertip's offset across the key row from
    the key's centre line (world y, + toward the lower neighbour), ``image_error_px`` the hand image
    error then. ``hover`` is the last step whose reference point precedes the demonstrator's press from
    its hover point (``hover_end_s``; the interval's start without it): the fingertip's offset from the
    demonstrator's hover point split along the eye camera's line of sight to that point and across
    it, and the image error (px) of the hand there. ``within_clearance``: |lateral| <=
    :data:`LATERAL_CLEARANCE_M`. ``press_depth_mm``: how far below the key's resting top the fingertip
    went in the interval (and the settle steps after it), beside ``demonstrated_depth_mm``, where the
    demonstrator aims (past the bottom of the key's travel there), and ``demonstrator_reached_mm``, how
    deep the demonstrator's own fingertip went over the same reference points (forward kinematics of its
    encoder log, :attr:`Demonstration.q_rad`; None without it).
    """
    model = scene.model
    data = mujoco.MjData(model)
    qi = scene.joint_qpos_indices()
    ranges = np.asarray(joint_ranges, dtype=float)
    site = scene.info["fingertip_site"]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)  # camera poses
    cam = data.cam("head_cam").xpos.copy()
    w, h = (float(v) for v in image_size)

    def tip(xn):
        data.qpos[qi] = ranges[:, 0] + np.asarray(xn[:len(ARM_JOINTS)]) * (ranges[:, 1] - ranges[:, 0])
        mujoco.mj_kinematics(model, data)
        return data.site(site).xpos.copy()

    def tip_rad(q):
        data.qpos[qi] = q
        mujoco.mj_kinematics(model, data)
        return data.site(site).xpos.copy()

    def image_px(s):
        return float(np.hypot((s["x"][4] - s["reference"][0]) * w, (s["x"][5] - s["reference"][1]) * h))

    out = []
    k_of = np.searchsorted(demo.t_s, [a for a, _ in demo.press_intervals_s])
    k_end = np.searchsorted(demo.t_s, [b for _, b in demo.press_intervals_s], side="right")
    for i, note in enumerate(demo.notes_asked[:len(demo.press_intervals_s)]):
        press = key_press_point(scene, note)
        hover_pt = key_press_point(scene, note, depth_m=-HOVER_M)
        ka, kb = int(k_of[i]), int(k_end[i])
        last = kb + (int(k_of[i + 1]) - kb if i + 1 < len(k_of) else len(demo.t_s)) // 2
        entry: dict = {"note": int(note), "contact": None, "hover": None}
        window = [s for s in steps if ka <= s["k"] < last]
        contact = next((s for s in window if s["x"][6] > 0.5), None)
        top_z = float(key_press_point(scene, note, depth_m=0.0)[2])
        entry["press_depth_mm"] = max(((top_z - tip(s["x"])[2]) * 1e3 for s in window), default=None)
        entry["demonstrated_depth_mm"] = float(top_z - press[2]) * 1e3
        logged = demo.q_rad[ka:last] if demo.q_rad.shape[0] == demo.n_target else demo.q_rad[:0]
        entry["demonstrator_reached_mm"] = (max((top_z - tip_rad(q)[2]) * 1e3 for q in logged)
                                            if len(logged) else None)
        if contact is not None:
            ft = tip(contact["x"])
            lat = float(ft[1] - press[1])
            entry["contact"] = {"k": int(contact["k"]), "t_s": float(contact["t_s"]), "fingertip_m": ft.tolist(),
                                "lateral_mm": lat * 1e3, "within_clearance": abs(lat) <= LATERAL_CLEARANCE_M,
                                "image_error_px": image_px(contact)}
        k_hover = ka if i >= len(demo.hover_end_s) else int(np.searchsorted(demo.t_s, demo.hover_end_s[i], "right"))
        before = [s for s in steps if s["k"] < min(k_hover, ka)]
        if before:
            s = before[-1]
            d = tip(s["x"]) - hover_pt
            ray = (hover_pt - cam) / np.linalg.norm(hover_pt - cam)
            along = float(d @ ray)
            entry["hover"] = {"k": int(s["k"]), "offset_mm": (d * 1e3).tolist(), "along_ray_mm": along * 1e3,
                              "across_ray_mm": float(np.linalg.norm(d - along * ray)) * 1e3,
                              "lateral_mm": float(d[1]) * 1e3, "image_error_px": image_px(s),
                              "ray_key_row_component": float(abs(ray[1]))}
        out.append(entry)
    return out


class _FreeJointFit:
    """Free joints (inside their ranges) that bring the ``fingertip`` site closest to a point, held joints fixed.

    Forward kinematics of the scene's model and a bounded least-squares fit on the free joints; the
    held joints keep the angles of ``q_rad`` passed to :meth:`fit`.
    """

    def __init__(self, scene: Scene, held: Sequence[str]):
        self._mujoco = mujoco
        self.model = scene.model
        self.data = mujoco.MjData(scene.model)
        self.qi = scene.joint_qpos_indices()
        self.ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
        self.free = [i for i, j in enumerate(ARM_JOINTS) if j not in set(held)]
        self.site = scene.info["fingertip_site"]

    def tip(self, q_rad: np.ndarray) -> np.ndarray:
        self.data.qpos[self.qi] = q_rad
        self._mujoco.mj_kinematics(self.model, self.data)
        return self.data.site(self.site).xpos.copy()

    def fit(self, target_m: np.ndarray, q_rad: np.ndarray, start: np.ndarray | None = None
            ) -> tuple[np.ndarray, float]:
        """(joint angles, distance in m from the fingertip to ``target_m``); ``start``: the free joints' first guess."""
        q0 = np.asarray(q_rad, dtype=float).copy()
        free = self.free
        if not free:
            return q0, float(np.linalg.norm(self.tip(q0) - target_m))

        def residual(z):
            q = q0.copy()
            q[free] = z
            return self.tip(q) - target_m

        lo, hi = self.ranges[free, 0], self.ranges[free, 1]
        z0 = np.clip(q0[free] if start is None else np.asarray(start, dtype=float), lo, hi)
        fit = scipy.optimize.least_squares(residual, z0, bounds=(lo, hi))
        q0[free] = fit.x
        return q0, float(np.linalg.norm(fit.fun))


def reach_with_held_joints(scene: Scene, notes: Sequence[int], held: Sequence[str],
                           q_held: np.ndarray | None = None) -> dict[int, dict[str, float]]:
    """How close the fingertip can come to each key's hover and press points with ``held`` joints fixed.

    Geometry only (forward kinematics; no image, no learning): the free joints, inside their ranges,
    minimise the distance from the ``fingertip`` site to the demonstrator's targets
    (:func:`sim.scenes.keyboard.key_press_point`, hover ``HOVER_M`` above it). ``q_held``: the angles of every
    joint, of which the held ones are used (default: the scene's home pose, where a trial starts).
    Returns per note the smallest distances in mm, ``{"hover_mm": .., "press_mm": ..}``; 0 when reachable.
    """
    q0 = np.asarray(scene.info["home_qpos"] if q_held is None else q_held, dtype=float)
    fitter = _FreeJointFit(scene, held)

    def closest(target: np.ndarray) -> float:
        return fitter.fit(target, q0)[1]

    return {int(n): {"hover_mm": closest(key_press_point(scene, n, depth_m=-HOVER_M)) * 1e3,
                     "press_mm": closest(key_press_point(scene, n)) * 1e3} for n in notes}


#: ``start`` choices: where the trials start (:func:`feasible_start`)
STARTS = ("feasible", "home")
#: a held joint leaves a key within reach when the fingertip comes this close to its press point (m)
REACH_TOLERANCE_M = 1e-3


def feasible_start(scene: Scene, notes: Sequence[int], held: Sequence[str]) -> tuple[np.ndarray, dict]:
    """A start pose from which ``held`` joints, kept at their start angles, leave the ``notes`` playable.

    The scene's home pose when the free joints reach every note's press point from it (within
    :data:`REACH_TOLERANCE_M`); else the held joints' angles (inside their ranges; a bounded least-squares
    fit from a grid of starts) that bring the fingertip closest to every press point with the free joints
    fitted, and the free joints that put the fingertip at the first note's hover point from there.
    Geometry only (forward kinematics of the scene's model): it chooses where the robot starts, before
    babbling's experience is used; the imitator reads nothing of it. Returns (joint angles in rad,
    ``{"moved": bool, "press_mm": {note: distance}, "hover_mm": ...}``).
    """
    held = constrained_joints(held)
    home = np.asarray(scene.info["home_qpos"], dtype=float)
    reach = reach_with_held_joints(scene, notes, held, home) if held else {}
    if all(r["press_mm"] <= REACH_TOLERANCE_M * 1e3 for r in reach.values()):
        return home, {"moved": False, "reach": reach}
    fitter = _FreeJointFit(scene, held)
    hidx = [ARM_JOINTS.index(j) for j in held]
    lo, hi = fitter.ranges[hidx, 0], fitter.ranges[hidx, 1]
    press = [key_press_point(scene, n) for n in notes]

    def residual(z):
        q = home.copy()
        q[hidx] = z
        return np.array([fitter.fit(p, q, home[fitter.free])[1] for p in press])

    grids = np.meshgrid(*[np.linspace(a, b, 5) for a, b in zip(lo, hi)])
    best = None
    for z0 in np.stack([g.ravel() for g in grids], axis=1):
        fit = scipy.optimize.least_squares(residual, z0, bounds=(lo, hi))
        if best is None or fit.cost < best.cost:
            best = fit
    q = home.copy()
    q[hidx] = best.x
    q, _ = fitter.fit(key_press_point(scene, notes[0], depth_m=-HOVER_M), q, home[fitter.free])
    return q, {"moved": True, "reach": reach_with_held_joints(scene, notes, held, q)}


#: ``proprio_reference`` choices: what the proprioceptive rows of the imitation error are referenced to
PROPRIO_REFERENCES = ("held", "oracle-ik")
#: what every output of an ``oracle-ik`` run says about it
ORACLE_IK_LABEL = ("oracle-ik: every joint referenced to a pose solved by the simulator's own inverse kinematics; "
                   "a robot imitating from its camera has no such target")


@dataclass
class JointReference:
    """The synthetic joint-angle target of ``proprio_reference="oracle-ik"``, before any trial.

    ``q_rad`` (n_target, M): the target angles; ``normalised``: the same by joint range, as the rows
    ``dq_*`` of S are (:func:`agents.sensorimotor.normalise_state`); ``held``: the joints held at their
    start angle; ``resolved``: True when the free joints were re-solved for a held joint;
    ``fingertip_gap_mm`` (n_target,): how far the target pose's fingertip is from the demonstrator's
    (0 where nothing was re-solved).
    """

    q_rad: np.ndarray
    normalised: np.ndarray
    held: tuple[str, ...]
    resolved: bool
    fingertip_gap_mm: np.ndarray

    def to_json(self) -> dict:
        gap = self.fingertip_gap_mm
        return {"normalised": self.normalised.tolist(), "held": list(self.held), "resolved": self.resolved,
                "fingertip_gap_mm": {"mean": float(np.mean(gap)), "max": float(np.max(gap))} if gap.size else None}


def demonstrated_joint_reference(scene: Scene, demo: Demonstration, held: Sequence[str], joint_ranges: np.ndarray,
                                 q_start_rad: np.ndarray | None = None) -> JointReference:
    """The demonstrator's joint trajectory as a synthetic proprioceptive target (paper 002, section 4).

    The paper leaves the acquisition of a joint-angle reference out of scope ("could be acquired for
    example from motion capture systems") and inputs "synthetic target trajectories"; its Fig. 11
    plots the proprioception error against the target trajectory's points. Here the recorded
    trajectory is the demonstrator's own encoder log (:attr:`Demonstration.q_rad`), a recording made
    before any trial; nothing of a trial's simulator state enters it.

    A held joint cannot follow it: the scripted demonstrator solves its poses with all four joints
    (:func:`sim.scenes.keyboard.fingertip_ik`), and plays E4 and G4 with the shoulder yaw about 0.06 rad
    (2.5 % of its range) away from the home angle where a trial holds it. Keeping the demonstrator's
    angles for the free joints with the held one at its start angle would put the fingertip 14 mm on
    average (18 mm at most) from where the demonstrator's was, a pose nobody demonstrated (notes 64, 67,
    seed 0; the clearance to a neighbour key is 5.5 mm). So with ``held``
    joints the target is the demonstration re-solved with them held, as a motion-capture trajectory
    is retargeted onto a robot: at each point the free joints (inside their ranges) that bring the
    fingertip closest to the demonstrator's fingertip there (forward kinematics of its logged angles),
    the held ones at ``q_start_rad`` (default: the scene's home pose, where a trial starts; the
    imitator itself references a held joint to its first encoder reading, as without this reference).
    Each point's fit starts from the previous point's solution, so the trajectory stays on one branch.
    Without held joints the target is the log itself.
    """
    held = constrained_joints(held)
    if demo.q_rad.shape != (demo.n_target, len(ARM_JOINTS)):
        raise ConfigError(f"the demonstration holds no joint log at its {demo.n_target} reference points "
                          f"(q_rad has shape {demo.q_rad.shape}); record it with demonstrate()")
    ranges = np.asarray(joint_ranges, dtype=float)
    q_demo = np.asarray(demo.q_rad, dtype=float)
    q_out = q_demo.copy()
    gap = np.zeros(len(q_demo))
    if held:
        fitter = _FreeJointFit(scene, held)
        q_start = np.asarray(scene.info["home_qpos"] if q_start_rad is None else q_start_rad, dtype=float)
        hidx = [ARM_JOINTS.index(j) for j in held]
        start = None
        for k, q in enumerate(q_demo):
            q_k = q.copy()
            q_k[hidx] = q_start[hidx]
            q_out[k], dist = fitter.fit(fitter.tip(q), q_k, start)
            start = q_out[k, fitter.free]
            gap[k] = dist * 1e3
    normalised = (q_out - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])
    return JointReference(q_rad=q_out, normalised=normalised, held=held, resolved=bool(held),
                          fingertip_gap_mm=gap)


# -- a trial --------------------------------------------------------------------------------------

#: why a trial failed (:attr:`TrialResult.failure_cause`)
FAILURE_CAUSES = ("neighbour key sounded", "key touched, not sounded", "wrong order", "no contact")

@dataclass
class TrialResult:
    """One trial: notes heard (imitating / exploring), success, counts, the per-step log.

    ``success``: the note-ons heard while imitating (repeats merged) are the demonstrated ones;
    ``demonstrated_in_order``: they contain the demonstrated ones in order, other notes allowed (a
    neighbour sounded with the target fails ``success`` but not this).
    ``steps``: per imitation step the reference, the state the command was computed from (``x``), the
    state reached (``x_reached``), ``e_r``, ``e_p``, the command, the neighbours found and the
    confidences. ``placement``: per demonstrated note, the fingertip at first contact and at the hover
    before it (:func:`fingertip_placement`, evaluation only). ``errors``: per step the vision error
    (Euclidean, normalised image units), the touch
    error |p* - p| and the referenced joints' error (normalised, Euclidean): the constrained joints, or
    every joint with a joint reference (``proprio_reference="oracle-ik"``); None when no joint is referenced.
    """

    seed: int
    notes_played: list[int]
    notes_exploring: list[int]
    notes_demonstrated: list[int]
    success: bool
    success_all_notes: bool
    empty_searches: int
    n_steps: int
    n_explorations: int
    n_columns_added: int
    duration_s: float
    steps: list[dict] = field(repr=False)
    errors: dict = field(repr=False)
    events: list[dict] = field(repr=False)
    placement: list[dict] = field(repr=False, default_factory=list)
    demonstrated_in_order: bool = False
    touch_t_s: list[float] = field(repr=False, default_factory=list)
    touch_p: list[float] = field(repr=False, default_factory=list)
    referenced: list[str] = field(default_factory=list)
    algorithm1: dict = field(default_factory=dict)
    tracker: dict = field(default_factory=dict)
    eye_frames: list = field(repr=False, default_factory=list)

    @property
    def failure_cause(self) -> str | None:
        """None for a success, else one of :data:`FAILURE_CAUSES`: another key sounded while imitating
        (``neighbour key sounded``), a demonstrated note missed though its key was touched (``key touched,
        not sounded``) or never touched (``no contact``), or the demonstrated notes all sounded but not
        as demonstrated (``wrong order``)."""
        if self.success:
            return None
        if any(n not in self.notes_demonstrated for n in self.notes_played):
            return FAILURE_CAUSES[0]
        missed = [i for i, n in enumerate(self.notes_demonstrated) if n not in self.notes_played]
        if not missed:
            return FAILURE_CAUSES[2]
        touched = any(i < len(self.placement) and self.placement[i].get("contact") is not None for i in missed)
        return FAILURE_CAUSES[1] if touched else FAILURE_CAUSES[3]

    def mse(self) -> dict[str, float]:
        """Mean squared error per referenced column over the imitation steps: vision x, vision y, touch."""
        e = np.array([s["e_r"][:3] for s in self.steps if s["e_r"] is not None])
        if e.size == 0:
            return {"vision_x": float("nan"), "vision_y": float("nan"), "touch": float("nan")}
        m = np.mean(e ** 2, axis=0)
        return {"vision_x": float(m[0]), "vision_y": float(m[1]), "touch": float(m[2])}

    def to_json(self, with_steps: bool = True) -> dict:
        out = {k: getattr(self, k) for k in ("seed", "notes_played", "notes_exploring", "notes_demonstrated",
                                             "success", "success_all_notes", "demonstrated_in_order",
                                             "empty_searches", "n_steps",
                                             "n_explorations", "n_columns_added", "duration_s", "referenced",
                                             "algorithm1", "failure_cause", "tracker")}
        out["mse"] = self.mse()
        out["errors"] = self.errors
        out["placement"] = self.placement
        if with_steps:
            out["steps"] = self.steps
            out["events"] = self.events
        return out


def referenced_rows(s_names: Sequence[str], constrained: Sequence[str], *, every_joint: bool = False) -> list[int]:
    """Rows of S searched by the inverse model: hand u, v, touch, then the referenced joints in arm order.

    The referenced joints are the constrained ones (``proprio_reference="held"``) or, with
    ``every_joint``, all of them (``"oracle-ik"``: every joint has a target).
    """
    names = list(s_names)
    joints = [j for j in ARM_JOINTS if every_joint or j in constrained]
    return [names.index(n) for n in ("du", "dv", "dp")] + [names.index(f"dq_{j}") for j in joints]


def _errors(steps: list[dict], n_referenced_joints: int) -> dict:
    vis, touch, prop = [], [], []
    for s in steps:
        e = s["e_r"]
        if e is None:
            vis.append(None), touch.append(None), prop.append(None)
            continue
        vis.append(float(np.hypot(e[0], e[1])))
        touch.append(float(abs(e[2])))
        prop.append(float(np.linalg.norm(e[3:])) if n_referenced_joints else None)
    return {"vision": vis, "touch": touch, "proprio": prop}


def _in_order(wanted: list[int], heard: list[int]) -> bool:
    """True when ``wanted`` occurs in ``heard`` in order, other notes allowed between and around."""
    it = iter(heard)
    return all(any(n == h for h in it) for n in wanted)


def imitation_trial(scene: Scene, demo: Demonstration, experience: Experience, *, seed: int,
                    constrain: str | Iterable[str] = "shoulder_yaw", settings: ImitationSettings | None = None,
                    model=None, stream_overrides: Iterable[str] = (), recorder=None,
                    record_rate_hz: float = 10.0, joint_reference: JointReference | None = None,
                    keep_eye_frames: bool = False, start_qpos: np.ndarray | None = None) -> TrialResult:
    """One imitation trial from the scene's home pose, or ``start_qpos`` (rad), (module docstring).

    ``experience`` is copied (S, A and the forward ensemble), so trials are independent; ``seed``
    draws the streams' noise and the exploration primitives. ``model``: a direct inverse model
    (:class:`DirectInverse`, Table 1) instead of the range search, used without online learning or
    exploration. ``joint_reference``: a target for every joint's proprioceptive row
    (:func:`demonstrated_joint_reference`; ``proprio_reference="oracle-ik"``); None references only
    the constrained joints, to their start angles.
    """
    settings = settings or ImitationSettings()
    joints = constrained_joints(constrain)
    specs = scene.stream_specs(list(stream_overrides)
                               + ([f"vision.option.keep_frames={EYE_FRAME_EVERY}"] if keep_eye_frames else []))
    for needed in ("proprio", "vision", "touch", "sound"):
        if needed not in specs:
            raise ConfigError(f"the imitator reads the {needed!r} stream; do not disable it")
    rate_hz = float(specs["proprio"].rate_hz)
    for name in ("vision", "touch"):
        if abs(float(specs[name].rate_hz) - rate_hz) > 1e-9:
            raise ConfigError(f"the imitator pairs samples by time: the {name} rate ({specs[name].rate_hz} Hz) "
                              f"must equal the proprio rate ({rate_hz} Hz)")
    rng_streams, rng_explore = np.random.default_rng(seed).spawn(2)
    names = experience.s_names
    rows = referenced_rows(names, joints, every_joint=joint_reference is not None)
    fwd = None
    if model is None:
        S, A = experience.S, experience.A
        if settings.mirror_primitives:
            S, A = np.hstack([S, -S]), np.hstack([A, -A])
            S[names.index("note"), experience.S.shape[1]:] = experience.S[names.index("note")]
        model = RangeSearchInverseModel(S.copy(), A.copy(), radius=settings.radius, rows=rows, rcond=settings.rcond)
        fwd = copy.deepcopy(experience.forward) if settings.learn_online else None
    else:
        settings = copy.copy(settings)
        settings.learn_online = False
    data = scene.make_data()
    if start_qpos is not None:  # a start pose other than home (feasible_start), servos offset for gravity
        data.qpos[scene.joint_qpos_indices()] = start_qpos
        data.ctrl[:] = gravity_setpoint(scene, np.asarray(start_qpos, dtype=float))
        mujoco.mj_forward(scene.model, data)
    ctrl_range = np.array([scene.model.actuator(j).ctrlrange for j in ARM_JOINTS])
    imitator = Imitator(model, demo.reference, experience=experience, constrained=joints, settings=settings,
                        ctrl0=np.asarray(data.ctrl, dtype=float), ctrl_range=ctrl_range, rate_hz=rate_hz,
                        rng=rng_explore, forward=fwd,
                        joint_reference=None if joint_reference is None else joint_reference.normalised)
    run = Run(scene, specs, rng=rng_streams, data=data, recorder=recorder, record_rate_hz=record_rate_hz,
              keep_trace=False)
    # the reference, the settle steps and at most one exploration per kappa_bar steps, with margin
    n_ticks = demo.n_target + settings.settle_steps + 4
    explore_ticks = settings.explore_duration_s * rate_hz * settings.n_explore
    max_s = (n_ticks + (n_ticks / max(1, settings.kappa_bar) + 1) * explore_ticks) / rate_hz
    try:
        run.advance(max_s, imitator)
        run.advance(run.now_s + 0.3)  # the last release reaches the switches
        sound = run.sensors["sound"]
        touch = run.samples("touch")
        tracker, eye_frames = tracker_stats(run.sensors["vision"]), list(run.sensors["vision"].kept)
    finally:
        run.close()
    on = [e for e in sound.events if e.on]

    def exploring(t):
        return any(a - EVENT_TOLERANCE_S <= t < b for a, b in imitator.explorations)

    placement = fingertip_placement(scene, demo, imitator.steps, experience.joint_ranges, experience.image_size)
    played = merge_repeats([e.note for e in on if not exploring(e.t_s)])
    exploring_notes = [int(e.note) for e in on if exploring(e.t_s)]
    steps = imitator.steps
    sup = imitator.supervisor
    algorithm1 = {"steps": int(sup.n_steps), "threshold": float(sup.threshold), "sigma": float(sup.sigma),
                  "kappa_bar": int(sup.kappa_bar),
                  "low_C_r": int(sum(h.C_r < sup.threshold for h in sup.history)),
                  "low_C_p": int(sum(h.C_p is not None and h.C_p < sup.threshold for h in sup.history)),
                  "triggers": int(sup.n_babbles), "explorations": len(imitator.explorations)}
    return TrialResult(
        seed=int(seed), notes_played=played, notes_exploring=exploring_notes, notes_demonstrated=list(demo.notes),
        success=played == list(demo.notes), success_all_notes=merge_repeats([e.note for e in on]) == list(demo.notes),
        demonstrated_in_order=_in_order(list(demo.notes), played),
        empty_searches=int(imitator.empty_searches), n_steps=len(steps), n_explorations=len(imitator.explorations),
        n_columns_added=int(imitator.n_columns_added), duration_s=float(run.now_s), steps=steps,
        errors=_errors(steps, len(imitator.r_idx)),
        events=[{"t_s": float(e.t_s), "note": int(e.note), "on": bool(e.on), "exploring": exploring(e.t_s)}
                for e in sound.events],
        placement=placement, referenced=[names[i] for i in rows], algorithm1=algorithm1, tracker=tracker,
        eye_frames=eye_frames,
        touch_t_s=np.asarray(touch.t_s, dtype=float).tolist(),
        touch_p=touch_contact(np.asarray(touch.value, dtype=float)[:, -1]).tolist())


# -- the experiment -------------------------------------------------------------------------------

#: the imitator's settings (:class:`agents.imitator.ImitationSettings`) that the experiment exposes
IMITATOR_KEYS = ("radius", "kappa_bar", "n_explore", "explore_duration_s", "command_gain", "max_speed_rad_s",
                 "settle_steps", "step_columns")
#: the modalities of Fig. 11's tracking error
MODALITIES = ("vision", "touch", "proprio")


@dataclass
class ImitationExperiment:
    """Everything the imitation experiment is run with; the defaults are paper 002's protocol where it
    gives one (``testbed imitate``'s configuration is built from them).

    ``notes``: the demonstrated piece (MIDI; 64 then 67); ``repeat``: trials (the paper's 50);
    ``constrain``: the joint(s) held at the start angle (:data:`agents.imitator.CONSTRAINTS`; Fig. 11
    holds the shoulder yaw); ``proprio_reference``: what the joint rows of eps are referenced to
    (:data:`PROPRIO_REFERENCES`: ``"held"``, the default and the paper's information set, only the
    constrained joint, to its start angle; ``"oracle-ik"``, every joint to the demonstrator's joint log
    re-solved by the simulator's inverse kinematics with the held joint at its start angle, an oracle);
    ``primitives``: babbling
    primitives (80, the paper's 1600 points); ``n_target``: reference points (135);
    ``forward_families``: the forward ensemble's families (the full pool of 20, esn, oesgp, rarx and
    lwpr, costs ~16 ms per step; ESN + RARX ~4 ms); ``demo_move_s`` / ``demo_press_s``: the
    demonstrator's pace (two notes in about 30 s, as the paper's demonstration); ``sweeps`` with
    ``sweep_radii``, ``sweep_primitives``, ``sweep_repeat``: Fig. 12; ``table1`` with
    ``table1_repeat`` and ``ann_hidden_units``: Table 1 instead of the trials; ``babbling_path``:
    babbling saved as .npz to reuse; ``camera_eye_m`` / ``camera_target_m``: a viewpoint experiment
    (not the iCub's head; ``[]`` keeps the model's left eye); ``layout``: the keyboard scene's layout
    (:data:`sim.scenes.keyboard.LAYOUTS`: ``front``, the paper's Figs. 1 and 6, or ``side``, the former
    layout beside the shoulder); ``start``: where the trials start (:data:`STARTS`: ``feasible``, the
    scene's home pose unless the held joints leave a demonstrated key out of reach from it, then the
    pose of :func:`feasible_start`; ``home``, always the home pose); ``imitator``: the controller's settings.
    """

    notes: list = field(default_factory=lambda: [64, 67])
    repeat: int = 50
    constrain: str = "shoulder_yaw"
    proprio_reference: str = "held"
    primitives: int = 80
    n_target: int = 135
    forward_families: list = field(default_factory=lambda: ["esn", "rarx"])
    demo_move_s: float = 9.0
    demo_press_s: float = 2.5
    sweeps: bool = False
    sweep_radii: list = field(default_factory=lambda: [0.05, 0.1, 0.2, 0.3, 0.5])
    sweep_primitives: list = field(default_factory=lambda: [20, 50, 80])
    sweep_repeat: int = 10
    table1: bool = False
    table1_repeat: int = 10
    ann_hidden_units: int = 10
    babbling_path: str = ""
    stream_overrides: list = field(default_factory=list)
    camera_eye_m: list = field(default_factory=list)
    camera_target_m: list = field(default_factory=list)
    layout: str = "front"
    start: str = "feasible"
    imitator: ImitationSettings = field(default_factory=ImitationSettings)

    def flat(self) -> dict:
        """The settings as one flat dict: the experiment's fields, then :data:`IMITATOR_KEYS`."""
        out = {f.name: copy.deepcopy(getattr(self, f.name)) for f in fields(self) if f.name != "imitator"}
        out.update({k: getattr(self.imitator, k) for k in IMITATOR_KEYS})
        return out

    @classmethod
    def from_flat(cls, config: dict) -> "ImitationExperiment":
        """The experiment of a flat dict as :meth:`flat` gives (other keys are ignored)."""
        names = [f.name for f in fields(cls) if f.name != "imitator"]
        imitator = ImitationSettings(**{k: config[k] for k in IMITATOR_KEYS if k in config})
        return cls(**{k: copy.deepcopy(config[k]) for k in names if k in config}, imitator=imitator)

    def settings(self, **over) -> ImitationSettings:
        """The imitator's settings with ``over`` replaced (a sweep's radius)."""
        return replace(self.imitator, **over)

    def check(self) -> dict:
        """Refuse settings the experiment cannot run, naming them; returns the camera view options."""
        if self.constrain not in CONSTRAINTS:
            constrained_joints(self.constrain)  # names the valid choices
        if self.proprio_reference not in PROPRIO_REFERENCES:
            raise ConfigError(f"imitate: proprio_reference must be one of {', '.join(PROPRIO_REFERENCES)}, "
                              f"got {self.proprio_reference!r}")
        view = {}
        for key in ("camera_eye_m", "camera_target_m"):
            value = getattr(self, key)
            if value:
                if len(value) != 3:
                    raise ConfigError(f"imitate: {key} must be [x, y, z] in metres (world), got {value!r}")
                view[key] = [float(v) for v in value]
        if view and self.babbling_path:
            raise ConfigError("imitate: babbling_path holds babbling seen from the model's eye; with camera_eye_m "
                              "or camera_target_m set, leave babbling_path empty so the run babbles with the moved "
                              "camera")
        return view


@dataclass
class ImitationResults:
    """What :func:`run_imitation_experiment` gives back for the tables and the recording.

    ``trials``: the trials of the default run (empty with ``table1``); ``joint_reference``: the joint
    target they used (None with ``proprio_reference="held"``); ``sweeps``: ``{"radius": {r: trials},
    "primitives": {n: trials}}`` with ``sweeps``; ``table1``: ``{method: trials}`` with ``table1``;
    ``babbling``: the babbling's counts (``n_primitives``, ``primitives_touching``,
    ``primitives_with_note``, ``notes``); ``n_primitives_babbled``; ``image_size`` (px);
    ``reach``: per note, how close the held joints let the fingertip come (mm); ``timing_s``.
    """

    scene: Scene
    demo: Demonstration
    babbling: dict
    n_primitives_babbled: int
    image_size: tuple
    trials: list = field(default_factory=list)
    joint_reference: JointReference | None = None
    sweeps: dict | None = None
    table1: dict | None = None
    reach: dict | None = None
    start: dict | None = None
    timing_s: dict = field(default_factory=dict)


def _bar(progress, items, desc):
    return progress(items, desc=desc) if progress is not None else items


def _joint_reference(exp: ImitationExperiment, scene: Scene, demo: Demonstration, experience: Experience,
                     constrain: str) -> JointReference | None:
    """The synthetic joint-angle target of ``proprio_reference="oracle-ik"`` (None for ``"held"``)."""
    if exp.proprio_reference != "oracle-ik":
        return None
    return demonstrated_joint_reference(scene, demo, constrained_joints(constrain), experience.joint_ranges)


def _trials(exp: ImitationExperiment, scene: Scene, demo: Demonstration, experience: Experience, seeds,
            progress, desc: str, *, constrain: str, joint_reference: JointReference | None, model=None,
            keep_frames: bool = False, start_qpos: np.ndarray | None = None, **over) -> list[TrialResult]:
    settings = exp.settings(**over)
    return [imitation_trial(scene, demo, experience, seed=int(seed), constrain=constrain, settings=settings,
                            model=model, stream_overrides=exp.stream_overrides, joint_reference=joint_reference,
                            keep_eye_frames=keep_frames and i == 0, start_qpos=start_qpos)
            for i, seed in enumerate(_bar(progress, list(seeds), desc))]


def _babbling(exp: ImitationExperiment, scene: Scene, n_prim: int, data_seed: int, progress) -> SensorimotorData:
    if exp.babbling_path:
        data = SensorimotorData.load(exp.babbling_path)
        if data.info.get("layout", "side") != exp.layout:
            raise ConfigError(f"babbling_path {exp.babbling_path}: babbled in the keyboard layout "
                              f"{data.info.get('layout', 'side')!r}; this run uses {exp.layout!r}")
        if int(data.info.get("n_primitives", 0)) != n_prim or int(data.info.get("seed", -1)) != data_seed:
            raise ConfigError(f"babbling_path {exp.babbling_path}: holds {data.info.get('n_primitives')} "
                              f"primitives of data seed {data.info.get('seed')}; this run needs {n_prim} of data "
                              f"seed {data_seed}")
        return data
    data, run = run_keyboard_babbling(data_seed, n_prim, scene=scene, stream_overrides=exp.stream_overrides,
                                      progress=progress)
    run.close()
    return data


def _table1(exp, scene, demo, experience, seeds, progress) -> dict:
    """Table 1: the proposed method, the ANN and LWPR as direct inverse models, no joint held, no joint target."""
    data = experience.babbling
    hidden = int(exp.ann_hidden_units)
    fits = {"proposed": None,
            "ann": lambda s: fit_direct_inverse(data, "ann", seed=s, hidden_units=hidden),
            "lwpr": lambda s: fit_direct_inverse(data, "lwpr", seed=s)}
    out = {}
    for name, fit in fits.items():
        trials = []
        for seed in _bar(progress, list(seeds), f"table 1: {name}"):
            model = None if fit is None else fit(int(seed))
            # image and touch only (k = 3), as the paper's Table 1, whatever proprio_reference says
            trials.extend(_trials(exp, scene, demo, experience, [seed], progress, name, constrain="none",
                                  joint_reference=None, model=model))
        out[name] = trials
    return out


def _sweeps(exp, scene, demo, experience, seeds, progress, joint_ref) -> dict:
    """Fig. 12: the trials over the search radius and over the babbling size."""
    sweeps: dict = {"radius": {}, "primitives": {}}
    sweep_seeds = seeds[: int(exp.sweep_repeat)]
    for r in exp.sweep_radii:
        sweeps["radius"][str(r)] = _trials(exp, scene, demo, experience, sweep_seeds, progress, f"radius {r}",
                                           constrain=exp.constrain, joint_reference=joint_ref, radius=float(r))
    for n in exp.sweep_primitives:
        exp_n = experience.first(int(n)) if experience.babbling is not None else experience
        sweeps["primitives"][str(n)] = _trials(exp, scene, demo, exp_n, sweep_seeds, progress, f"primitives {n}",
                                               constrain=exp.constrain, joint_reference=joint_ref)
    return sweeps


def run_imitation_experiment(exp: ImitationExperiment, rng: np.random.Generator, *, seed: int, data_seed: int,
                             progress=None) -> ImitationResults:
    """Babble once (``data_seed``), learn the forward ensemble, demonstrate, then run the trials (each
    with a seed drawn from ``rng``), Fig. 12's sweeps with ``exp.sweeps``, or Table 1 alone with
    ``exp.table1``. ``progress(iterable, desc=...)`` wraps long loops (a progress bar)."""
    view = exp.check()
    notes = [int(n) for n in exp.notes]
    rng_scene, rng_seeds = rng.spawn(2)
    scene = build_keyboard_scene(rng_scene, layout=exp.layout, **view)
    Demonstrator(scene, notes)  # a note off the keyboard or out of reach fails here, before any work
    started = time.perf_counter()
    n_prim = int(exp.primitives)
    if exp.sweeps:
        n_prim = max([n_prim] + [int(n) for n in exp.sweep_primitives])
    data = _babbling(exp, scene, n_prim, data_seed, progress)
    babble_s = time.perf_counter() - started
    t0 = time.perf_counter()
    experience = experience_from_babbling(data, forward_families=exp.forward_families, seed=seed, progress=progress)
    if n_prim != int(exp.primitives):
        experience = experience.first(int(exp.primitives))
    forward_s = time.perf_counter() - t0
    demo = demonstrate(scene, notes, n_target=int(exp.n_target), seed=seed, stream_overrides=exp.stream_overrides,
                       move_s=float(exp.demo_move_s), press_s=float(exp.demo_press_s))
    results = ImitationResults(
        scene=scene, demo=demo, n_primitives_babbled=n_prim, image_size=experience.image_size,
        babbling={**{k: data.info[k] for k in ("n_primitives", "primitives_touching", "primitives_with_note", "notes")},
                  "vision_tracker": data.info.get("vision_tracker")},
        timing_s={"babbling": babble_s, "forward_ensemble": forward_s})
    if exp.table1:
        seeds = rng_seeds.integers(0, 2**31 - 1, size=int(exp.table1_repeat))
        results.table1 = _table1(exp, scene, demo, experience, seeds, progress)
        return results
    seeds = rng_seeds.integers(0, 2**31 - 1, size=int(exp.repeat))
    # the re-solve (a least-squares fit per reference point) is made once, for every trial
    joint_ref = _joint_reference(exp, scene, demo, experience, exp.constrain)
    t0 = time.perf_counter()
    held = constrained_joints(exp.constrain)
    start_qpos = None
    if held and exp.start == "feasible":
        start_qpos, info = feasible_start(scene, notes, held)
        results.start = {"moved": info["moved"], "qpos_rad": start_qpos.tolist(), "reach": info["reach"]}
        if not info["moved"]:
            start_qpos = None
    results.trials = _trials(exp, scene, demo, experience, seeds, progress, "trials", constrain=exp.constrain,
                             joint_reference=joint_ref, keep_frames=True, start_qpos=start_qpos)
    results.timing_s["trials"] = time.perf_counter() - t0
    results.joint_reference = joint_ref
    if exp.sweeps:
        results.sweeps = _sweeps(exp, scene, demo, experience, seeds, progress, joint_ref)
    if held:
        results.reach = reach_with_held_joints(scene, notes, held, start_qpos)
    return results


def summarise_trials(trials: Sequence[TrialResult]) -> dict:
    """Successes (imitating, with every note, demonstrated in order), empty searches, explorations, the
    notes heard and the MSE per referenced column (mean and std over trials)."""
    keys = ("vision_x", "vision_y", "touch")
    mse = np.array([[t.mse()[k] for k in keys] for t in trials])
    return {"trials": len(trials), "successes": int(sum(t.success for t in trials)),
            "successes_all_notes": int(sum(t.success_all_notes for t in trials)),
            "demonstrated_in_order": int(sum(t.demonstrated_in_order for t in trials)),
            "empty_searches": int(sum(t.empty_searches for t in trials)),
            "explorations": int(sum(t.n_explorations for t in trials)),
            "explorations_per_trial": [int(t.n_explorations) for t in trials],
            "failures": {c: int(sum(t.failure_cause == c for t in trials)) for c in FAILURE_CAUSES},
            "low_confidence_steps": int(sum(t.algorithm1.get("low_C_r", 0) + t.algorithm1.get("low_C_p", 0)
                                            for t in trials)),
            "notes_played": [t.notes_played for t in trials],
            "notes_exploring": [t.notes_exploring for t in trials],
            "tracker_mean_px": (float(np.mean([t.tracker["mean_px"] for t in trials if "mean_px" in t.tracker]))
                                if any("mean_px" in t.tracker for t in trials) else None),
            "mse_mean": {k: float(np.nanmean(mse[:, i])) for i, k in enumerate(keys)},
            "mse_std": {k: float(np.nanstd(mse[:, i])) for i, k in enumerate(keys)}}


def _finite_or_none(a) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(a, dtype=float)]


def error_over_time(trials: Sequence[TrialResult], n_target: int) -> dict:
    """Mean and std over trials of each modality's error at each reference point (None where unknown)."""
    out = {}
    for mod in MODALITIES:
        E = np.full((len(trials), n_target), np.nan)
        for i, t in enumerate(trials):
            for s, e in zip(t.steps, t.errors[mod]):
                if e is not None and s["k"] < n_target:
                    E[i, s["k"]] = e
        if np.all(np.isnan(E)):
            out[mod] = None
            continue
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a reference point no trial reached
            out[mod] = {"mean": _finite_or_none(np.nanmean(E, axis=0)), "std": _finite_or_none(np.nanstd(E, axis=0)),
                        "overall_mean": float(np.nanmean(E))}
    return out


def placement_over_trials(trials: Sequence[TrialResult]) -> dict:
    """Per demonstrated note over trials: the fingertip at first contact and at the hover before it
    (:func:`fingertip_placement`; evaluation only)."""
    out = {}
    for i, note in enumerate(trials[0].notes_demonstrated if trials else []):
        ps = [t.placement[i] for t in trials if i < len(t.placement)]
        con = [p["contact"] for p in ps if p["contact"] is not None]
        hov = [p["hover"] for p in ps if p["hover"] is not None]

        def stat(rows, key):
            v = np.array([r[key] for r in rows], dtype=float)
            return {"mean": float(np.mean(v)), "std": float(np.std(v))} if v.size else None

        depth = [p["press_depth_mm"] for p in ps if p.get("press_depth_mm") is not None]
        out[str(note)] = {"trials": len(ps), "touched": len(con),
                          "press_depth_mm": ({"mean": float(np.mean(depth)), "std": float(np.std(depth))}
                                             if depth else None),
                          "demonstrated_depth_mm": ps[0].get("demonstrated_depth_mm") if ps else None,
                          "demonstrator_reached_mm": ps[0].get("demonstrator_reached_mm") if ps else None,
                          "within_clearance": int(sum(c["within_clearance"] for c in con)),
                          "contact_lateral_mm": stat(con, "lateral_mm"),
                          "contact_image_error_px": stat(con, "image_error_px"),
                          "hover_along_ray_mm": stat(hov, "along_ray_mm"),
                          "hover_across_ray_mm": stat(hov, "across_ray_mm"),
                          "hover_lateral_mm": stat(hov, "lateral_mm"),
                          "hover_image_error_px": stat(hov, "image_error_px"),
                          "ray_key_row_component": stat(hov, "ray_key_row_component")}
    return out

