"""``testbed grasp``: one grasp of one object by the hand's controller, run and watched.

The episode is the one every grasp dataset is made of (``agents.grasp.run_grasp_episode``: the grasp
scene in a ``sim.run.Run`` with ``GraspController`` in the loop at 250 Hz, acting on the scene's
streams), of ``--object NAME`` (any object of ``models/objects/``) grasped by ``--individual N``
(0 = the nominal controller; others grip harder or softer, with more tremor and drift), its hold
``hold_s`` long. Nothing is written to a dataset: the scenario keeps every stream of the whole episode
and reports

* each phase of the controller (approach, close, lift, hold, release) with its start and duration;
* whether the object was lifted (the dataset's test: it rose at least 5 cm with the hand and the pads
  carried at least half its weight) and held (still in the hand when the hold ended), with the share of
  its weight the pads carried;
* per pad the peak and the hold's mean of the summed taxel readings (what the sensor reports) beside the
  true normal contact force on the pad's link (``mj_contactForce``, which does not go through the taxels);
* contacts of the object with hand links that carry no taxels (proximal links, the palm housing, the
  distal links' backs): peak force and the share of the hold they touched;
* slip of the object in the hand during the hold: how far its origin moved in the palm's frame and how
  far it turned, from the start of the hold to its end (ground truth, for evaluation only);
* the cameras' frame counts against ``duration x rate``.

The ground truth is computed from the physics state the pads' stream keeps at every scan (the
episode's ``keep_replay``), each state forwarded again; the robot's controller never sees it.
``--set hand.flex_torque_limit_nm=[1.5,1.5,0.8]`` lowers a finger's servo torque limit
(``agents.grasp.GraspSettings``). The recording shows the hand and the object in 3D, each pad's taxels as a
heat map (``sensors/tactile/<pad>``), the Kinect's depth and RGB frames, the finger joint angles and servo
torques, the pad forces against the true contact forces and the phases (``sensors/grasp/phase``) on
``sim_time``.
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np

from agents.grasp import IN_HAND_M, PHASES, GraspSettings, at_or_before, run_grasp_episode
from common.errors import ConfigError
from sim.recorder import grasp_blueprint, model_bounds
from sim.scenes.grasp import (
    CAMERA_NAME,
    CAMERA_RATE_HZ,
    DATASET_OBJECTS,
    DEPTH_SIZE_PX,
    FINGER_JOINTS,
    HAND_PREFIX,
    OBJECT_PREFIX,
)
from sim.sensors.tactile import PADS, TactileReader

from .base import RunContext

#: every object of models/objects/, by the set it belongs to (``agents.grasp.DATASET_OBJECTS``)
DEFAULT_OBJECT = "can_1"
#: the taxel heat maps are drawn on this scale, N per cell (full colour at and above it)
HEAT_MAP_MAX_N = 1.0
#: a contact on an untaxeled link counts when its normal force exceeds this, N
UNTAXELED_CONTACT_N = 0.05
# viridis at nine stops (matplotlib's table, 0 to 1): a cell without load stays visibly coloured
_VIRIDIS = np.array([[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
                     [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]], dtype=np.float64)


def _objects() -> dict[str, list[str]]:
    return DATASET_OBJECTS


def object_names() -> list[str]:
    """Every object instance the grasp scene can hold, in the order of the object sets."""
    return [name for names in _objects().values() for name in names]


def __getattr__(name: str):
    # OBJECT_NAMES (the choices scenarios.limits names) is read from the models when first asked for
    if name == "OBJECT_NAMES":
        return tuple(object_names())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def default_config() -> dict:
    return {
        "object": DEFAULT_OBJECT,
        "individual": 0,
        # the stable hold after the lift, s (paper 001's window: 4 s)
        "hold_s": 4.0,
        # heat maps and 3D poses in the recording per second of simulated time (the streams themselves
        # are recorded at their own rates)
        "record_rate_hz": 50.0,
        # the hand's settings (agents.grasp.GraspSettings): each finger's servo torque limits, N m
        "hand": asdict(GraspSettings()),
        "stream_overrides": [],
    }


def quick_config() -> dict:
    return {"hold_s": 1.0, "record_rate_hz": 25.0}


def add_arguments(parser) -> None:
    parser.add_argument("--object", default=None, metavar="NAME",
                        help=f"object to grasp (default {DEFAULT_OBJECT}); any of models/objects/, e.g. can_1, "
                             f"mug_0, box_2, bottle3_full, tea_box")
    parser.add_argument("--individual", default=None, metavar="N",
                        help="who grasps: 0 the nominal controller (default), 1, 2, ... simulated individuals")


def _check_object(name) -> str:
    names = object_names()
    if not isinstance(name, str) or name not in names:
        sets = "; ".join(f"{key}: {', '.join(objs)}" for key, objs in _objects().items())
        raise ConfigError(f"grasp: unknown object {name!r}; objects: {sets}")
    return name


def _check_individual(value) -> int:
    text = str(value).strip()
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or isinstance(value, bool) or n < 0:
        raise ConfigError(f"grasp --individual {text}: an individual is a whole number >= 0 "
                          f"(0 = the nominal controller)")
    return n


def config_from_args(config: dict, args) -> dict:
    config = dict(config)
    if args.object is not None:
        config["object"] = _check_object(args.object)
    if args.individual is not None:
        config["individual"] = _check_individual(args.individual)
    return config


def hand_settings(config: dict):
    """The ``GraspSettings`` of ``config["hand"]`` (a ``ConfigError`` naming the key otherwise)."""
    try:
        return GraspSettings(**config["hand"])
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"grasp: hand.{exc}") from None


# -- ground truth at every pad scan --------------------------------------------------------------

def _episode_truth(episode, progress=None) -> dict:
    """Per pad scan: the true normal force on each pad's link, the object's contacts with untaxeled hand
    links (normal force per hand body), the object's pose in the palm frame."""
    import mujoco


    replay = episode.replay
    model = replay["model"]
    reader = TactileReader(model)
    obj_id = model.body(OBJECT_PREFIX + episode.object_name).id
    palm_id = model.body(HAND_PREFIX + "palm").id
    hand_bodies = [b for b in range(model.nbody) if model.body(b).name.startswith(HAND_PREFIX)]
    is_hand = np.zeros(model.nbody, dtype=bool)
    is_hand[hand_bodies] = True
    pad_of_body = np.full(model.nbody, -1)
    pad_of_body[reader.pad_body_ids] = np.arange(len(PADS))
    states, ctrl, mount, mid = replay["states"], replay["ctrl"], replay["mount_m"], replay["mocap_id"]
    n = len(states)
    d = mujoco.MjData(model)
    d.mocap_pos[:] = replay["mocap_pos"]
    d.mocap_quat[:] = replay["mocap_quat"]
    link = np.zeros((n, len(PADS)))
    untaxeled = np.zeros((n, model.nbody))
    obj_in_palm = np.zeros((n, 3))
    obj_rot_in_palm = np.zeros((n, 3, 3))
    wrench = np.zeros(6)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    for k in (range(n) if progress is None else progress(range(n), total=n, desc="grasp: ground truth")):
        mujoco.mj_setState(model, d, states[k], full)
        d.ctrl[:] = ctrl[k]
        d.mocap_pos[mid] = mount[k]
        mujoco.mj_forward(model, d)
        for i in range(d.ncon):
            con = d.contact[i]
            if con.efc_address < 0:
                continue
            b1, b2 = model.geom_bodyid[con.geom1], model.geom_bodyid[con.geom2]
            hit1, hit2 = pad_of_body[b1], pad_of_body[b2]
            on_object = obj_id in (b1, b2)
            hand_geom = con.geom1 if is_hand[b1] else con.geom2 if is_hand[b2] else -1
            if hit1 < 0 and hit2 < 0 and not (on_object and hand_geom >= 0):
                continue
            mujoco.mj_contactForce(model, d, i, wrench)
            if hit1 >= 0:
                link[k, hit1] += wrench[0]
            if hit2 >= 0 and hit2 != hit1:
                link[k, hit2] += wrench[0]
            if on_object and hand_geom >= 0 and reader.taxel_of_geom[hand_geom] < 0:
                untaxeled[k, model.geom_bodyid[hand_geom]] += wrench[0]
        rot = d.xmat[palm_id].reshape(3, 3)
        obj_in_palm[k] = rot.T @ (d.xpos[obj_id] - d.xpos[palm_id])
        obj_rot_in_palm[k] = rot.T @ d.xmat[obj_id].reshape(3, 3)
    touched = np.flatnonzero(untaxeled.max(axis=0) > 0)
    return {"t_s": np.asarray(replay["scan_t_s"]), "link_n": link,
            "untaxeled_n": {model.body(b).name[len(HAND_PREFIX):]: untaxeled[:, b] for b in touched},
            "obj_in_palm_m": obj_in_palm, "obj_rot_in_palm": obj_rot_in_palm}


def _phase_times(run_log: dict, episode_s: float) -> list[dict]:
    t, phase = np.asarray(run_log["tick_t_s"]), np.asarray(run_log["tick_phase"])
    starts = {PHASES[p]: float(t[np.argmax(phase == p)]) for p in range(len(PHASES)) if np.any(phase == p)}
    rows = []
    for p, name in enumerate(PHASES):
        if name not in starts:
            rows.append({"phase": name, "start_s": None, "duration_s": None})
            continue
        later = [starts[q] for q in PHASES[p + 1:] if q in starts]
        end = later[0] if later else float(episode_s)
        rows.append({"phase": name, "start_s": starts[name], "duration_s": end - starts[name]})
    return rows


def _rotation_deg(r: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))


def _window(t: np.ndarray, start: float, end: float) -> np.ndarray:
    if not (np.isfinite(start) and np.isfinite(end)):
        return np.zeros(len(t), dtype=bool)
    return (t >= start - 1e-9) & (t < end - 1e-9)


def summarise(episode, truth: dict, *, hold_s: float) -> dict:
    """The episode's results (the table's rows and the JSON) from the episode and its ground truth."""
    info, log = episode.info, episode.run_log
    streams = log["streams"]
    episode_s = float(info["episode_s"])
    hold_start, hold_end = float(info["lift_end_s"]), float(info["hold_end_s"])
    tac = streams["tactile"]
    tac_t = np.asarray(tac.t_s)
    reading = np.asarray(tac.value, dtype=np.float64).reshape(len(tac_t), len(PADS), -1).sum(axis=2)
    taxel_truth = np.asarray(tac.truth, dtype=np.float64).reshape(len(tac_t), len(PADS), -1).sum(axis=2)
    in_hold_tac = _window(tac_t, hold_start, hold_end)
    scan_t = truth["t_s"]
    in_hold = _window(scan_t, hold_start, hold_end)
    link = truth["link_n"]

    def mean(x, mask):
        return float(x[mask].mean()) if mask.any() else None

    pads = {}
    for p, pad in enumerate(PADS):
        pads[pad] = {"taxel_peak_n": float(reading[:, p].max()) if len(reading) else None,
                     "taxel_hold_mean_n": mean(reading[:, p], in_hold_tac),
                     "taxel_truth_hold_mean_n": mean(taxel_truth[:, p], in_hold_tac),
                     "contact_peak_n": float(link[:, p].max()) if len(link) else None,
                     "contact_hold_mean_n": mean(link[:, p], in_hold)}
    untaxeled = {}
    for body, force in truth["untaxeled_n"].items():
        untaxeled[body] = {"peak_n": float(force.max()),
                           "hold_mean_n": mean(force, in_hold),
                           "hold_share": mean((force > UNTAXELED_CONTACT_N).astype(float), in_hold),
                           "touched_s": float(np.count_nonzero(force > UNTAXELED_CONTACT_N)
                                              * np.median(np.diff(scan_t)))
                           if len(scan_t) > 1 else 0.0}
    slip = {"displacement_mm": None, "max_displacement_mm": None, "rotation_deg": None, "vertical_mm": None}
    if in_hold.any():
        k = np.flatnonzero(in_hold)
        pos = truth["obj_in_palm_m"][k]
        shift = np.linalg.norm(pos - pos[0], axis=1)
        slip = {"displacement_mm": 1e3 * float(shift[-1]), "max_displacement_mm": 1e3 * float(shift.max()),
                "rotation_deg": _rotation_deg(truth["obj_rot_in_palm"][k[0]].T @ truth["obj_rot_in_palm"][k[-1]]),
                "vertical_mm": 1e3 * float(pos[-1, 1] - pos[0, 1])}
    held = None
    if in_hold.any():
        held = bool(np.linalg.norm(truth["obj_in_palm_m"][np.flatnonzero(in_hold)[-1]]) < IN_HAND_M)
    cameras = {}
    for name in ("depth", "rgb"):
        if name in streams:
            s = streams[name]
            cameras[name] = {"frames": len(s), "rate_hz": float(CAMERA_RATE_HZ),
                             "expected": int(np.floor(episode_s * CAMERA_RATE_HZ + 1e-9)) + 1}
    return {
        "object": episode.object_name, "object_class": episode.object_class, "individual": episode.individual,
        "mass_kg": info["mass_kg"], "friction": info["friction"], "grip_force_base_n": info["grip_force_base_n"],
        "phases": _phase_times(log, episode_s), "episode_s": episode_s, "hold_s": float(hold_s),
        "first_contact_s": info["first_contact_s"],
        "lifted": bool(episode.lifted), "rose_with_hand": bool(info["rose_with_hand"]), "held": held,
        "pad_support_rel": info["pad_support_rel"], "fingertips_loaded": bool(info["fingertips_loaded"]),
        "pads": pads, "untaxeled_contacts": untaxeled, "slip": slip, "cameras": cameras,
        "stream_samples": {name: len(s) for name, s in streams.items()},
        "mujoco_warnings": info.get("mujoco_warnings"),
    }


def _tables(s: dict) -> tuple[dict, list[dict]]:
    def fmt(v, spec=".2f"):
        return "-" if v is None else format(v, spec)

    head = (f"grasp: {s['object']} ({s['mass_kg'] * 1e3:.0f} g, friction {s['friction']:.2f}), individual "
            f"{s['individual']}: {'lifted' if s['lifted'] else 'NOT lifted'}, "
            f"{'held' if s['held'] else 'not held'} ({s['pad_support_rel']:.0%} of its weight on the pads)")
    phases = {"title": head, "columns": ["phase", "start (s)", "duration (s)"],
              "rows": [[p["phase"], p["start_s"], p["duration_s"]] for p in s["phases"]]}
    pads = {"title": "force per pad (N): taxel readings summed, true normal contact force on the pad's link",
            "columns": ["pad", "taxels peak", "taxels hold mean", "contact peak", "contact hold mean"],
            "rows": [[pad, s["pads"][pad]["taxel_peak_n"], s["pads"][pad]["taxel_hold_mean_n"],
                      s["pads"][pad]["contact_peak_n"], s["pads"][pad]["contact_hold_mean_n"]] for pad in PADS]}
    untaxeled = {"title": "object contacts on hand links without taxels",
                 "columns": ["link", "peak (N)", "hold mean (N)", "share of hold", "touched (s)"],
                 "rows": [[b, u["peak_n"], u["hold_mean_n"], u["hold_share"], u["touched_s"]]
                          for b, u in sorted(s["untaxeled_contacts"].items())] or [["(none)", None, None, None, None]]}
    sl = s["slip"]
    other = {"title": "slip in the hand during the hold; camera frames",
             "columns": ["quantity", "value"],
             "rows": [["slip at hold end (mm)", fmt(sl["displacement_mm"])],
                      ["largest slip in hold (mm)", fmt(sl["max_displacement_mm"])],
                      ["turn in hold (deg)", fmt(sl["rotation_deg"])],
                      *[[f"{name} frames (of {c['expected']} at {c['rate_hz']:g} Hz)", c["frames"]]
                        for name, c in s["cameras"].items()]]}
    return phases, [pads, untaxeled, other]


# -- recording -----------------------------------------------------------------------------------

def heat_map(taxels_n: np.ndarray, max_n: float = HEAT_MAP_MAX_N) -> np.ndarray:
    """An (rows, cols) taxel grid (N) as an RGB uint8 image on the viridis scale, 0 to ``max_n``."""
    x = np.clip(np.asarray(taxels_n, dtype=np.float64) / max_n, 0.0, 1.0) * (len(_VIRIDIS) - 1)
    lo = np.floor(x).astype(int)
    hi = np.minimum(lo + 1, len(_VIRIDIS) - 1)
    w = (x - lo)[..., None]
    return np.round((1 - w) * _VIRIDIS[lo] + w * _VIRIDIS[hi]).astype(np.uint8)


def _record(rec, episode, truth: dict, summary: dict, record_rate_hz: float) -> None:
    import mujoco


    replay, log = episode.replay, episode.run_log
    streams = log["streams"]
    model = replay["model"]
    rec.log_model(model, root="world")
    cam_path = rec.log_camera(model, CAMERA_NAME, width_px=DEPTH_SIZE_PX[1], height_px=DEPTH_SIZE_PX[0])
    scan_t = truth["t_s"]
    # 3D poses and heat maps at record_rate_hz
    d = mujoco.MjData(model)
    d.mocap_pos[:] = replay["mocap_pos"]
    d.mocap_quat[:] = replay["mocap_quat"]
    instants = np.arange(0.0, float(replay["episode_s"]) + 1e-9, 1.0 / record_rate_hz)
    tac = streams["tactile"]
    for t, k, j in zip(instants, at_or_before(scan_t, instants), at_or_before(np.asarray(tac.t_s), instants)):
        mujoco.mj_setState(model, d, replay["states"][k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        d.mocap_pos[replay["mocap_id"]] = replay["mount_m"][k]
        mujoco.mj_kinematics(model, d)
        rec.set_time(float(t))
        rec.log_bodies(model, d, root="world")
        reading = np.asarray(tac.value[j], dtype=np.float64).reshape(len(PADS), 3, 8)
        for p, pad in enumerate(PADS):
            rec.log_image(f"sensors/tactile/{pad}", heat_map(reading[p]))
    # the cameras at their frames
    for name in ("depth", "rgb"):
        s = streams.get(name)
        for i in range(len(s) if s is not None else 0):
            rec.set_time(float(s.t_s[i]))
            if name == "depth":
                rec.log_depth("sensors/depth", np.asarray(s.value[i], dtype=np.float32))
                if cam_path is not None:
                    rec.log_depth(f"{cam_path}/depth", np.asarray(s.truth[i], dtype=np.float32))
            else:
                rec.log_image("sensors/rgb", np.asarray(s.value[i], dtype=np.uint8))
    # streams as whole series
    tac_t = np.asarray(tac.t_s)
    rec.log_series("sensors/tactile/pad_sum_n", tac_t,
                   np.asarray(tac.value, dtype=np.float64).reshape(len(tac_t), len(PADS), -1).sum(axis=2),
                   names=[f"{p} taxels" for p in PADS])
    rec.log_series("metrics/grasp/contact_force_n", scan_t, truth["link_n"], names=[f"{p} contact" for p in PADS])
    prop = streams["proprio"]
    n_joints = (prop.value.shape[1] - len(FINGER_JOINTS)) // 3
    finger = len(FINGER_JOINTS)
    names = [j[len(HAND_PREFIX):] for j in FINGER_JOINTS]
    rec.log_series("sensors/proprio/q", prop.t_s, np.asarray(prop.value)[:, :finger], names=names)
    rec.log_series("sensors/proprio/effort_nm", prop.t_s, np.asarray(prop.value)[:, 3 * n_joints:3 * n_joints + finger],
                   names=names)
    if "wrench" in streams:
        w = streams["wrench"]
        rec.log_series("sensors/wrench/force", w.t_s, np.asarray(w.value)[:, :3], names=["fx", "fy", "fz"])
    # the phases: a text line where each begins, and the phase index as a step series
    for row in summary["phases"]:
        if row["start_s"] is not None:
            rec.set_time(row["start_s"])
            rec.log_text("sensors/grasp/phase", f"{row['phase']} begins")
    rec.log_series("sensors/grasp/phase_index", np.asarray(log["tick_t_s"])[::5],
                   np.asarray(log["tick_phase"], dtype=np.float64)[::5],
                   names=["phase (" + ", ".join(f"{i} {p}" for i, p in enumerate(PHASES)) + ")"])
    rec.send_blueprint(grasp_blueprint(list(PADS), world_bounds=model_bounds(model, moving_only=True)))


# -- the scenario --------------------------------------------------------------------------------

def run(config: dict, ctx: RunContext) -> dict:
    name = _check_object(config["object"])
    individual = _check_individual(config["individual"])
    settings = hand_settings(config)
    stages = ctx.progress(total=3, desc=f"grasp {name}")
    started = time.perf_counter()
    try:
        stages.set_postfix_str("episode")
        episode = run_grasp_episode(name, seed=ctx.seed, individual=individual, hold_s=float(config["hold_s"]),
                                    window="contact_to_release", camera=True, keep_replay=True, keep_streams=True,
                                    settings=settings, stream_overrides=list(config["stream_overrides"]))
        stages.update(1)
        stages.set_postfix_str("ground truth")
        truth = _episode_truth(episode)
        stages.update(1)
        summary = summarise(episode, truth, hold_s=float(config["hold_s"]))
        if ctx.recorder.enabled:
            stages.set_postfix_str("recording")
            _record(ctx.recorder, episode, truth, summary, float(config["record_rate_hz"]))
        stages.update(1)
    finally:
        stages.close()
    summary["wall_time_episode_s"] = time.perf_counter() - started
    summary["hand"] = asdict(settings)
    table, extra = _tables(summary)
    summary["table"], summary["extra_tables"] = table, extra
    notes = []
    if not summary["lifted"]:
        notes.append("the grasp did not lift the object (a dataset keeps such a grasp and flags it)")
    for body, u in summary["untaxeled_contacts"].items():
        if u["hold_mean_n"] and u["hold_mean_n"] > 0.5:
            notes.append(f"{body} (no taxels) carried {u['hold_mean_n']:.2f} N on average during the hold: "
                         f"the tactile data does not see that part of the grip")
    summary["notes"] = notes
    return summary
