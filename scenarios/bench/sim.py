"""``testbed bench sim``: physics and streaming speed per scene, as ratios to raw stepping.

Baselines measured in the same run, on the same scene and the same commands:

- ``raw mj_step``: a Python loop of ``mujoco.mj_step`` writing ``ctrl`` each step (what a user would
  write by hand);
- ``raw rollout``: the same steps through ``mujoco.rollout`` (C loop), no streams.

- ``raw rollout + bare renders``: the rollout plus rendering the same camera frames (the states at the
  streams' instants, set and rendered with a renderer made beforehand): what the camera streams
  cannot avoid.

Measured: the testbed's run (``sim.run.Run``) with every non-image stream on (proprio with DSP
differentiation and wrench at 1 kHz, corrupted), and with the camera streams (depth, vision) on at
their default rates. Ratios are steps per second of a measured run over steps per second of the
baseline named in the row, from wall-clock time and (for the arm rows) from the process's CPU
time; the real-time factor is simulated over wall-clock seconds.

Each time is the best of several repeats, and the repeats of a baseline and of the runs compared with it
alternate (baseline, run, baseline, run, ...), so a change of the machine's load during the bench
slows both alike rather than one of them. Every renderer draws a frame before the timing starts: the
first frames of a new context (shader compilation) are not a cost any later frame pays. The load
average before and after is reported: on a shared machine the ratios are what carries over, not the
steps per second.
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np

from agents.grasp import replay_physics, run_grasp_episode
from agents.primitives import VelocityPrimitiveBabbling
from sim.render import camera_renderer
from sim.run import Run
from sim.scenes import ARM_JOINTS, build_arm_scene
from sim.scenes.grasp import build_grasp_scene
from sim.streams import sample_instants


def _best_of(fn, repeats: int) -> float:
    return _best_of_each({"fn": fn}, repeats)[0]["fn"]


def _best_of_each(fns: dict, repeats: int) -> tuple[dict[str, float], dict[str, float]]:
    """Best wall-clock and best CPU time (s) of each function over ``repeats`` rounds, the functions
    alternating within a round. CPU time is the process's, all threads (the software renderer's too):
    what other work on the machine changes least."""
    wall = {name: np.inf for name in fns}
    cpu = {name: np.inf for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[name] = min(wall[name], time.perf_counter() - t0)
            cpu[name] = min(cpu[name], time.process_time() - c0)
    return wall, cpu


def _load_average() -> float:
    try:
        return float(os.getloadavg()[0])
    except OSError:   # not every platform reports one
        return float("nan")


def _bench_arm(duration_s: float, repeats: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    scene = build_arm_scene(rng, actuator_mode="velocity")
    model = scene.model
    ranges = np.array([model.joint(j).range for j in ARM_JOINTS])
    data0 = scene.make_data()
    q0 = data0.qpos[scene.joint_qpos_indices()].copy()
    babble = VelocityPrimitiveBabbling(np.random.default_rng(seed), ranges, duration_s=1.0, q_start=q0)
    n = int(round(duration_s / model.opt.timestep))
    t = np.arange(n) * model.opt.timestep
    ctrl = babble.commands(t, "velocity")

    def raw_step():
        d = scene.make_data()
        for k in range(n):
            d.ctrl[:] = ctrl[k]
            mujoco.mj_step(model, d)

    def raw_rollout():
        from mujoco import rollout

        d = scene.make_data()
        state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        rollout.rollout(model, d, state[None], ctrl[None])

    def streamed(specs):
        def go():
            run = Run(scene, specs, rng=np.random.default_rng(seed))
            run.advance(duration_s, commands=lambda tt: babble.commands(tt, "velocity"))
        return go

    no_images = scene.stream_specs(disabled=("depth", "vision"))
    with_images = scene.stream_specs()
    # the frames the camera streams render: states at their instants, rendered by a ready renderer
    from mujoco import rollout

    d0 = scene.make_data()
    state0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, d0, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.vstack([state0[None], rollout.rollout(model, d0, state0[None], ctrl[None])[0][0][:-1]])
    cams = {name: spec for name, spec in with_images.items() if spec.modality in ("depth", "vision")}
    frames = {name: np.clip(np.round(sample_instants(spec.rate_hz, 0.0, duration_s) / model.opt.timestep).astype(int),
                            0, n - 1) for name, spec in cams.items()}
    renderers = {name: camera_renderer(model, int(spec.options["width"]), int(spec.options["height"]))
                 for name, spec in cams.items()}
    hand = np.array([i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("hand")])
    rdata = mujoco.MjData(model)

    def bare_renders():
        for name, spec in cams.items():
            for k in frames[name]:
                mujoco.mj_setState(model, rdata, states[k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
                mujoco.mj_kinematics(model, rdata)
                mujoco.mj_camlight(model, rdata)
                if spec.modality == "depth":
                    renderers[name].depth(rdata, "head_cam")
                else:
                    renderers[name].centroid(rdata, "head_cam", hand)

    for name in cams:   # a context's first frames compile its shaders: not a per-frame cost
        mujoco.mj_setState(model, rdata, states[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(model, rdata)
        renderers[name].depth(rdata, "head_cam")
        renderers[name].centroid(rdata, "head_cam", hand)
    # the cheap runs get more repeats: a 2-core machine shared with other work needs them for a stable best
    plain, plain_cpu = _best_of_each({"raw": raw_step, "rollout": raw_rollout, "testbed": streamed(no_images)},
                                     10 * repeats)
    imaged, imaged_cpu = _best_of_each({"renders": bare_renders, "testbed": streamed(with_images)}, 2 * repeats + 1)
    raw_s, rollout_s, renders_s = plain["raw"], plain["rollout"], imaged["renders"]
    raw_cpu, camera_cpu = plain_cpu["raw"], plain_cpu["rollout"] + imaged_cpu["renders"]
    rows = [{"scene": "arm", "run": "raw mj_step (baseline)", "seconds": raw_s, "baseline_s": raw_s,
             "cpu_s": raw_cpu, "baseline_cpu_s": raw_cpu},
            {"scene": "arm", "run": "raw rollout", "seconds": rollout_s, "baseline_s": raw_s,
             "cpu_s": plain_cpu["rollout"], "baseline_cpu_s": raw_cpu},
            {"scene": "arm", "run": "testbed run, no images", "seconds": plain["testbed"], "baseline_s": raw_s,
             "cpu_s": plain_cpu["testbed"], "baseline_cpu_s": raw_cpu},
            {"scene": "arm", "run": "raw rollout + bare renders (camera baseline)",
             "seconds": rollout_s + renders_s, "baseline_s": rollout_s + renders_s,
             "cpu_s": camera_cpu, "baseline_cpu_s": camera_cpu},
            {"scene": "arm", "run": "testbed run, depth+vision 10 Hz",
             "seconds": imaged["testbed"], "baseline_s": rollout_s + renders_s,
             "cpu_s": imaged_cpu["testbed"], "baseline_cpu_s": camera_cpu}]
    for row in rows:
        row["steps"] = n
        row["steps_per_s"] = n / row["seconds"]
        row["ratio_to_baseline"] = row["baseline_s"] / row["seconds"]
        row["cpu_ratio_to_baseline"] = row["baseline_cpu_s"] / row["cpu_s"]
        row["realtime_factor"] = duration_s / row["seconds"]
    return rows


def _bench_grasp(repeats: int, seed: int) -> list[dict]:
    """The grasp scene: a closed-loop grasp episode (tactile at 25 Hz, with and without the Kinect) per
    physics step, against bare ``mj_step`` of the same episode's contacts (replayed from its scan states,
    :func:`sim.scenes.grasp.replay_physics`: the baseline) and, for scale, against ``mj_step`` of the scene
    under random commands, where the hand meets nothing and a step costs a fifth as much."""
    scene = build_grasp_scene(np.random.default_rng(seed), "can_1")
    model = scene.model
    episode = run_grasp_episode("can_1", seed=seed, camera=False, keep_replay=True)
    n = int(round(episode.info["episode_s"] / model.opt.timestep))
    replay = episode.replay
    n_replay = replay_physics(replay)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    ctrl = np.random.default_rng(seed).uniform(lo, hi, size=(n // 100 + 1, model.nu))

    def raw_step():
        d = scene.make_data()
        for k in range(n):
            d.ctrl[:] = ctrl[k // 100]
            mujoco.mj_step(model, d)

    raw_s = _best_of(raw_step, repeats)
    replay_s = _best_of(lambda: replay_physics(replay), repeats) * n / n_replay  # per step, over the episode
    episode_s = _best_of(lambda: run_grasp_episode("can_1", seed=seed, camera=False), repeats)
    camera_s = _best_of(lambda: run_grasp_episode("can_1", seed=seed, camera=True), max(1, repeats - 1))
    rows = [{"scene": "grasp", "run": "mj_step replaying the episode's contacts (baseline)", "seconds": replay_s},
            {"scene": "grasp", "run": "grasp episode, tactile 25 Hz", "seconds": episode_s},
            {"scene": "grasp", "run": "grasp episode + depth/RGB 15 Hz", "seconds": camera_s},
            {"scene": "grasp", "run": "mj_step, random commands, no contact", "seconds": raw_s}]
    for row in rows:
        row["steps"] = n
        row["steps_per_s"] = n / row["seconds"]
        row["ratio_to_baseline"] = replay_s / row["seconds"]
        row["realtime_factor"] = n * model.opt.timestep / row["seconds"]
    return rows


def run_bench(seed: int = 0, quick: bool = False) -> dict:
    duration_s = 4.0 if quick else 10.0
    repeats = 2 if quick else 3
    load_before = _load_average()
    rows = _bench_arm(duration_s, repeats, seed)
    rows.extend(_bench_grasp(repeats, seed))
    load_after = _load_average()
    by_run = {r["run"]: r for r in rows}
    plain = by_run["testbed run, no images"]
    cams = by_run["testbed run, depth+vision 10 Hz"]
    notes = [f"testbed run without images at {plain['ratio_to_baseline']:.2f} of raw mj_step "
             f"({'meets' if plain['ratio_to_baseline'] >= 0.9 else 'misses'} the 0.9 aim)",
             f"with cameras at {cams['ratio_to_baseline']:.2f} of raw rollout + bare renders of the same frames "
             f"({'meets' if cams['ratio_to_baseline'] >= 0.8 else 'misses'} the 0.8 aim)",
             f"babble-sized run with every arm stream at {cams['realtime_factor']:.1f}x real time "
             f"({'meets' if cams['realtime_factor'] >= 15 else 'misses'} the 15x aim; rendering dominates, "
             "software OpenGL here)",
             f"by CPU time (less sensitive to other work on the machine): without images "
             f"{plain['cpu_ratio_to_baseline']:.2f} of raw mj_step, with cameras {cams['cpu_ratio_to_baseline']:.2f} "
             "of raw rollout + bare renders",
             f"grasp episode at {by_run['grasp episode, tactile 25 Hz']['ratio_to_baseline']:.2f} of bare mj_step "
             f"replaying its own contacts ({by_run['grasp episode + depth/RGB 15 Hz']['ratio_to_baseline']:.2f} "
             "with the Kinect); the controller and pad scans at 250 Hz run in Python between 2-step chunks",
             f"1-minute load average {load_before:.2f} before the bench, {load_after:.2f} after "
             f"({os.cpu_count()} CPUs)"]
    table = {"title": f"bench sim (arm: {duration_s:.0f} s of simulated time, best of {10 * repeats} "
                      f"without images, {2 * repeats + 1} with; grasp: one episode, best of {repeats})",
             "columns": ["scene", "run", "steps/s", "ratio to baseline", "ratio by CPU time", "x real time"],
             "rows": [[r["scene"], r["run"], r["steps_per_s"], r["ratio_to_baseline"],
                       r.get("cpu_ratio_to_baseline", float("nan")), r["realtime_factor"]] for r in rows]}
    return {"benchmark": "sim", "rows": rows, "table": table, "notes": notes,
            "load_average": {"before": load_before, "after": load_after}}
