"""``testbed bench sim``: physics and streaming speed per scene, as ratios to raw stepping.

Baselines measured in the same run, on the same scene and the same commands:

- ``raw mj_step``: a Python loop of ``mujoco.mj_step`` writing ``ctrl`` each step (what a user would
  write by hand);
- ``raw rollout``: the same steps through ``mujoco.rollout`` (C loop), no streams.

Measured: the streamed run with every non-image stream on (proprio with DSP differentiation and
wrench at 1 kHz, corrupted), and with the camera streams (depth, vision) on at their default rates.
Ratios are steps per second of a measured run over steps per second of ``raw mj_step``.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from sim.controllers import VelocityPrimitiveBabbling
from sim.runner import StreamedRun, arm_streams
from sim.scenes import ARM_JOINTS, build_identify_scene


def _best_of(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _bench_arm(duration_s: float, repeats: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    scene = build_identify_scene(rng, actuator_mode="velocity")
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
            runner = StreamedRun(scene, specs, np.random.default_rng(seed))
            runner.run(lambda tt: babble.commands(tt, "velocity"), duration_s)
            runner.close()
        return go

    no_images = arm_streams(disabled=("depth", "vision"))
    with_images = arm_streams()
    raw_s = _best_of(raw_step, repeats)
    rows = [{"scene": "identify", "run": "raw mj_step (baseline)", "seconds": raw_s}]
    rows.append({"scene": "identify", "run": "raw rollout", "seconds": _best_of(raw_rollout, repeats)})
    rows.append({"scene": "identify", "run": "streamed, no images", "seconds": _best_of(streamed(no_images), repeats)})
    rows.append({"scene": "identify", "run": "streamed, depth+vision 10 Hz",
                 "seconds": _best_of(streamed(with_images), max(1, repeats - 1))})
    for row in rows:
        row["steps"] = n
        row["steps_per_s"] = n / row["seconds"]
        row["ratio_to_raw"] = raw_s / row["seconds"]
    return rows


def _bench_grasp(repeats: int, seed: int) -> list[dict]:
    """The grasp scene: raw mj_step under random commands vs a closed-loop grasp episode (tactile at
    25 Hz, no camera), per physics step; the episode's controller and tactile reads run in Python."""
    from sim.grasp import build_grasp_scene, run_grasp_episode

    scene = build_grasp_scene(np.random.default_rng(seed), "can_1")
    model = scene.model
    episode = run_grasp_episode("can_1", seed=seed, camera=False)
    n = int(round(episode.info["episode_s"] / model.opt.timestep))
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    ctrl = np.random.default_rng(seed).uniform(lo, hi, size=(n // 100 + 1, model.nu))

    def raw_step():
        d = scene.make_data()
        for k in range(n):
            d.ctrl[:] = ctrl[k // 100]
            mujoco.mj_step(model, d)

    raw_s = _best_of(raw_step, repeats)
    episode_s = _best_of(lambda: run_grasp_episode("can_1", seed=seed, camera=False), repeats)
    camera_s = _best_of(lambda: run_grasp_episode("can_1", seed=seed, camera=True), max(1, repeats - 1))
    rows = [{"scene": "grasp", "run": "raw mj_step (baseline)", "seconds": raw_s},
            {"scene": "grasp", "run": "grasp episode, tactile 25 Hz", "seconds": episode_s},
            {"scene": "grasp", "run": "grasp episode + depth/RGB 15 Hz", "seconds": camera_s}]
    for row in rows:
        row["steps"] = n
        row["steps_per_s"] = n / row["seconds"]
        row["ratio_to_raw"] = raw_s / row["seconds"]
    return rows


def run_bench(seed: int = 0, quick: bool = False) -> dict:
    duration_s = 2.0 if quick else 10.0
    repeats = 2 if quick else 3
    rows = _bench_arm(duration_s, repeats, seed)
    rows.extend(_bench_grasp(repeats, seed))
    target = 0.8
    streamed = next(r for r in rows if r["run"] == "streamed, no images")
    notes = [f"streamed run without images at {streamed['ratio_to_raw']:.2f} of raw mj_step "
             f"({'meets' if streamed['ratio_to_raw'] >= target else 'misses'} the {target} target)"]
    table = {"title": f"bench sim (identify: {duration_s:.0f} s of simulated time; grasp: one episode; "
                      f"best of {repeats})",
             "columns": ["scene", "run", "steps/s", "ratio to raw"],
             "rows": [[r["scene"], r["run"], r["steps_per_s"], r["ratio_to_raw"]] for r in rows]}
    return {"benchmark": "sim", "rows": rows, "table": table, "notes": notes}
