"""``testbed babble``: motor babbling with velocity primitives (paper 002, eq. 10) on a scene.

Each primitive drives every joint at ``+v`` for ``D/2`` and ``-v`` for ``D/2`` with ``v`` drawn
uniformly per joint. Paper 002 babbles 80 primitives and gathers 1600 points at 5 Hz, so its D is
1600 / 5 / 80 = 4 s; it gives no speed range.

``--scene arm`` (default; ``identify`` is kept as its former name for one release): the arm alone;
all arm streams (proprioception, shoulder F/T, head-camera depth and the hand's pixel position from
segmentation) are sampled, corrupted and recorded. The summary reports how many samples each stream
produced against its rate, and what the streams saw.

``--scene keyboard``: the paper's setting (sections 4-5): the arm before the MIDI keyboard, the
fingertip starting 2 cm above E4, n = 80 primitives of D = 4 s with speeds uniform in +-0.1 rad/s
(``keyboard.*`` in the configuration), streams proprio, vision, touch and sound at 5 Hz. The results
hold the per-stream sample counts, how many primitives touched a key / moved one / sounded a note,
the distinct notes heard, and the shapes of S (eq. 5) and A (eq. 6); ``keyboard.save_npz`` writes the
sensorimotor data (``agents.sensorimotor.SensorimotorData``). The recording shows the velocity commands,
joint angles, key angles, notes, touch and the hand's trajectory in the image (paper 002, Fig. 4).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from agents.babbling import run_keyboard_babbling
from agents.primitives import VelocityPrimitiveBabbling
from common.errors import ConfigError
from sim.recorder import blueprint_for, log_stream_data
from sim.run import StreamedRun
from sim.scenes import ARM_JOINTS, SCENE_ALIASES, build_arm_scene, mujoco_warnings
from sim.scenes.arm import arm_streams
from sim.scenes.keyboard import build_keyboard_scene

from .base import RunContext

#: the scenes babble runs in, and their former names (``sim.scenes.SCENE_ALIASES``) kept for one release
SCENES = ("arm", "keyboard")
SCENE_CHOICES = SCENES + tuple(old for old, new in SCENE_ALIASES.items() if new in SCENES)


def default_config() -> dict:
    return {
        "scene": "arm",
        "duration_s": 60.0,
        # D of eq. 10 for the arm alone: 1 s (paper 002's is 4 s, see the module docstring; the
        # keyboard babbling uses it). The paper gives no speed range: +-0.6 rad/s for 0.5 s moves a
        # joint by up to 0.3 rad, inside every joint's range from the start pose
        "primitive_duration_s": 1.0,
        "v_min_rad_s": -0.6,
        "v_max_rad_s": 0.6,
        # the paper commands joint velocities; the iCub's velocity interface integrates them into
        # position set-points of its joint servos, which hold the arm against gravity ("velocity"
        # drives pure velocity servos instead, under which the arm sags)
        "actuator_mode": "position",
        "start_pose_rad": [-0.6, 0.6, 0.3, 0.9],  # arm raised in front of the head camera
        "payload_kg": 0.0,
        "record_rate_hz": 30.0,
        "stream_overrides": [],        # e.g. ["wrench.rate_hz=500", "depth.enabled=false"]
        "keyboard": {
            "n_primitives": 80,            # paper 002: 80 primitives, 1600 points at 5 Hz
            "primitive_duration_s": 4.0,   # D = 1600 / 5 Hz / 80
            "v_max_rad_s": 0.1,            # v ~ U(-0.1, 0.1) rad/s: at most 0.2 rad per half primitive
            "key_rate_hz": 100.0,          # key angles for the recording and the moved-key count
            "save_npz": "",                # path of the sensorimotor data (S, A, x, m, x'); "" = not saved
        },
    }


def quick_config() -> dict:
    return {"duration_s": 4.0, "keyboard": {"n_primitives": 8}}


def add_arguments(parser) -> None:
    parser.add_argument("--scene", default=None, help=f"scene to babble in: {', '.join(SCENES)} (default arm)")


def config_from_args(config: dict, args) -> dict:
    if getattr(args, "scene", None):
        config = dict(config, scene=args.scene)
    return config


def run(config: dict, ctx: RunContext) -> dict:
    if config["scene"] not in SCENE_CHOICES:
        raise ConfigError(f"babble: unknown scene {config['scene']!r}; scenes: {', '.join(SCENES)}")
    if SCENE_ALIASES.get(config["scene"], config["scene"]) == "keyboard":
        return run_keyboard(config, ctx)
    rng_scene, rng_ctrl, rng_streams = ctx.rng.spawn(3)
    scene = build_arm_scene(rng_scene, actuator_mode=config["actuator_mode"], payload_kg=config["payload_kg"])
    specs = arm_streams(config["stream_overrides"])
    model = scene.model
    if config["duration_s"] < model.opt.timestep:
        raise ConfigError(f"babble: duration_s={config['duration_s']} s is shorter than one physics step "
                          f"({model.opt.timestep} s): nothing would be simulated")
    ranges = np.array([model.joint(j).range for j in ARM_JOINTS])
    data = scene.make_data()
    data.qpos[scene.joint_qpos_indices()] = config["start_pose_rad"]
    if config["actuator_mode"] == "position":
        data.ctrl[:] = config["start_pose_rad"]
    mujoco.mj_forward(model, data)
    q0 = data.qpos[scene.joint_qpos_indices()].copy()
    babble = VelocityPrimitiveBabbling(rng_ctrl, ranges, v_min=config["v_min_rad_s"], v_max=config["v_max_rad_s"],
                                       duration_s=config["primitive_duration_s"], q_start=q0)
    mode = config["actuator_mode"]
    rec = ctx.recorder
    rec.log_model(model)
    plots = [{"name": "joint positions (rad)", "paths": ["sensors/proprio/q"]},
             {"name": "shoulder F/T force (N)", "paths": ["sensors/wrench/force"]},
             {"name": "shoulder F/T torque (N m)", "paths": ["sensors/wrench/torque"]}]
    images = []
    if "depth" in specs:
        images.append({"name": "head camera depth (m)", "origin": "sensors/depth", "paths": ["sensors/depth"]})
        if "vision" in specs:
            images.append({"name": "vision: hand point on the head camera", "origin": "sensors/depth",
                           "paths": ["sensors/depth", "sensors/depth/hand"]})
    elif "vision" in specs:
        images.append({"name": "vision: hand point (px)", "origin": "sensors/vision"})
    rec.send_blueprint(blueprint_for(plots=plots, images=images, world_bounds=rec.world_bounds_m,
                                     world_name="arm (3D)"))
    runner = StreamedRun(scene, specs, rng_streams, recorder=rec if rec.enabled else None,
                         record_rate_hz=config["record_rate_hz"])
    started = time.perf_counter()
    result = runner.run(lambda t: babble.commands(t, mode), config["duration_s"], data=data, progress=ctx.progress)
    sim_wall_s = time.perf_counter() - started
    runner.close()
    sizes = {n: (int(sp.options["width"]), int(sp.options["height"])) for n, sp in specs.items()
             if "width" in sp.options and "height" in sp.options}
    counts = log_stream_data(rec, result.streams, ARM_JOINTS, camera_sizes_px=sizes)
    n_prim = int(np.ceil(config["duration_s"] / config["primitive_duration_s"]))
    rows = []
    for name, stream in result.streams.items():
        spec = specs[name]
        expected = int(round(config["duration_s"] * spec.rate_hz))
        err = stream.value - stream.truth
        if spec.modality == "proprio" and len(stream):
            nj = len(ARM_JOINTS)
            # positions, velocities and accelerations have different units and error sizes
            rms = " / ".join(f"{part} {np.sqrt(np.mean(err[:, i * nj:(i + 1) * nj] ** 2)):.2g}"
                             for i, part in enumerate(("q", "qd", "qdd")))
        else:
            rms = float(np.sqrt(np.nanmean(err**2))) if len(stream) else float("nan")
        rows.append([name, spec.modality, spec.rate_hz, spec.delay_s, len(stream), expected,
                     float(np.mean(stream.valid)), rms])
    summary: dict = {"samples": counts, "primitives": n_prim,
                     "mujoco_warnings": mujoco_warnings(data),
                     "realtime_factor": config["duration_s"] / sim_wall_s if sim_wall_s > 0 else None}
    if "wrench" in result.streams:
        force = result.streams["wrench"].truth[:, :3]
        summary["force_norm_n"] = {"mean": float(np.linalg.norm(force, axis=1).mean()),
                                   "max": float(np.linalg.norm(force, axis=1).max())}
    if "vision" in result.streams:
        uv = result.streams["vision"].truth
        seen = np.all(np.isfinite(uv), axis=1)
        summary["hand_visible_fraction"] = float(seen.mean())
        if seen.any():
            summary["hand_pixel_range"] = {"u": [float(uv[seen, 0].min()), float(uv[seen, 0].max())],
                                           "v": [float(uv[seen, 1].min()), float(uv[seen, 1].max())]}
    q = result.qpos[:, scene.joint_qpos_indices()]
    summary["joint_range_covered_rad"] = {j: [float(q[:, i].min()), float(q[:, i].max())]
                                          for i, j in enumerate(ARM_JOINTS)}
    notes = []
    if summary["mujoco_warnings"]:
        notes.append(f"MuJoCo raised warnings: {summary['mujoco_warnings']}")
    return {
        "summary": summary,
        "primitives_rad_s": babble.primitives(n_prim),
        "table": {"title": f"babble: {config['duration_s']:.1f} s, {n_prim} primitives, "
                           f"{summary['realtime_factor']:.1f}x real time",
                  "columns": ["stream", "modality", "rate_hz", "delay_s", "samples", "expected", "valid",
                              "rms_error"],
                  "rows": rows},
        "notes": notes,
    }


def _log_keyboard(rec, data, run, duration_s: float) -> None:
    """Fig. 4 of paper 002: commands, joint angles, key angles, notes, touch, hand path in the image."""
    joints = ARM_JOINTS
    proprio = run.samples("proprio")
    keys = run.samples("keys")
    names = [n.removeprefix("q_") for n in keys.channels[:len(run.scene.info["notes"])]]
    for i in range(len(keys)):
        rec.set_time(float(keys.t_s[i]))
        rec.log_scalars("sensors/keys/angle", keys.truth[i, :len(names)], names=names)
    for i in range(len(proprio)):
        rec.set_time(float(proprio.t_s[i]))
        rec.log_scalars("sensors/proprio/q", proprio.value[i, :len(joints)], names=list(joints))
    for i, t in enumerate(data.t_s):
        rec.set_time(float(t))
        rec.log_scalars("commands/velocity", data.m[i], names=list(joints))
    if "touch" in run.specs:
        touch = run.samples("touch")
        for i in range(len(touch)):
            rec.set_time(float(touch.t_s[i]))
            rec.log_scalars("sensors/touch/p", touch.value[i, -1:], names=["p"])
            rec.log_bar_chart("sensors/touch/taxels", touch.value[i, :-1])
    sound = run.samples("sound")
    for i in range(len(sound)):
        rec.set_time(float(sound.t_s[i]))
        rec.log_scalars("sensors/sound/note", sound.value[i], names=["note"])
    for e in data.events:
        rec.set_time(float(e["t_s"]))
        rec.log_text("sensors/sound/events", f"{'note_on' if e['on'] else 'note_off'} {int(e['note'])} "
                                             f"velocity {int(e['velocity'])}")
    if "vision" in run.specs:
        vision = run.samples("vision")
        d = data.primitive_duration_s
        for i in range(len(vision)):
            rec.set_time(float(vision.t_s[i]))
            start = np.searchsorted(vision.t_s, np.floor(vision.t_s[i] / d) * d - 1e-9)
            path = vision.value[start:i + 1]
            path = path[np.all(np.isfinite(path), axis=1)]
            if len(path):
                rec.log_points2d("sensors/vision/hand_path", path, radii=-5.0, color=(220, 30, 30))


def run_keyboard(config: dict, ctx: RunContext) -> dict:
    """Babbling on the keyboard (see the module docstring)."""
    from pathlib import Path


    kb = config["keyboard"]
    rec = ctx.recorder
    scene = build_keyboard_scene(np.random.default_rng(ctx.seed))
    if rec.enabled:
        rec.log_model(scene.model)
    started = time.perf_counter()
    data, run_ = run_keyboard_babbling(ctx.seed, int(kb["n_primitives"]), scene=scene,
                                       primitive_duration_s=float(kb["primitive_duration_s"]),
                                       v_max_rad_s=float(kb["v_max_rad_s"]),
                                       stream_overrides=config["stream_overrides"],
                                       key_rate_hz=float(kb["key_rate_hz"]),
                                       recorder=rec if rec.enabled else None,
                                       record_rate_hz=config["record_rate_hz"], progress=ctx.progress)
    sim_wall_s = time.perf_counter() - started
    duration_s = int(kb["n_primitives"]) * float(kb["primitive_duration_s"])
    if rec.enabled:
        rec.send_blueprint(blueprint_for(
            plots=[{"name": "velocity commands (rad/s)", "paths": ["commands/velocity"]},
                   {"name": "joint angles (rad)", "paths": ["sensors/proprio/q"]},
                   {"name": "key angles (rad)", "paths": ["sensors/keys/angle"]},
                   {"name": "touch and notes", "paths": ["sensors/touch/p", "sensors/sound/note"]}],
            images=[{"name": "vision: hand path in the head camera (px)", "origin": "sensors/vision",
                     "history": True, "size_px": (run_.specs["vision"].options.get("width", 320),
                                 run_.specs["vision"].options.get("height", 240))}] if "vision" in run_.specs else [],
            # the note events' log only when a note sounded (a short run may play none)
            text_logs=["sensors/sound/events"] if len(data.events) else [],
            world_bounds=rec.world_bounds_m, world_name="arm and keyboard (3D)"))
        _log_keyboard(rec, data, run_, duration_s)
    counts = {k: len(run_.samples(k)) for k in run_.specs}
    seen = float(np.mean(run_.samples("vision").valid)) if "vision" in run_.specs else None
    rows = [[k, spec.modality, spec.rate_hz, counts[k], int(round(duration_s * spec.rate_hz))]
            for k, spec in run_.specs.items()]
    run_.close()
    info = data.info
    saved = None
    if kb["save_npz"]:
        saved = str(data.save(Path(kb["save_npz"])))
    summary = {"samples": counts, "primitives": int(kb["n_primitives"]), "mujoco_warnings": info["mujoco_warnings"],
               "realtime_factor": duration_s / sim_wall_s if sim_wall_s > 0 else None,
               "hand_visible_fraction": seen}
    notes = []
    if info["mujoco_warnings"]:
        notes.append(f"MuJoCo raised warnings: {info['mujoco_warnings']}")
    notes.append(f"keys touched in {info['primitives_touching']} and moved in {info['primitives_keys_moved']} of "
                 f"{kb['n_primitives']} primitives (paper 002: the keyboard was hit in 32 of 80); notes sounded in "
                 f"{info['primitives_with_note']} primitives: {info['notes']}")
    vt = info.get("vision_tracker")
    if vt and "mean_px" in vt:
        notes.append(f"vision tracker {vt['tracker']}: error against the hand's true image position (the hand site "
                     f"projected) {vt['mean_px']:.1f} px mean, {vt['p95_px']:.1f} px 95th percentile, "
                     f"{vt['detections']} detections in {vt['frames']} frames")
    summary["vision_tracker"] = vt
    return {
        "summary": summary,
        "keyboard": {k: info[k] for k in ("primitives_touching", "primitives_keys_moved", "primitives_with_note",
                                          "notes")},
        "S_shape": list(data.S.shape), "A_shape": list(data.A.shape),
        "mujoco_warnings": info["mujoco_warnings"],
        "sensorimotor_npz": saved,
        "primitives_rad_s": data.A.T,
        "table": {"title": f"babble keyboard: {kb['n_primitives']} primitives of {kb['primitive_duration_s']} s, "
                           f"{summary['realtime_factor']:.1f}x real time",
                  "columns": ["stream", "modality", "rate_hz", "samples", "expected"], "rows": rows},
        "notes": notes,
    }
