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


def run_bench(seed: int = 0, quick: bool = False) -> dict:
    duration_s = 2.0 if quick else 10.0
    repeats = 2 if quick else 3
    rows = _bench_arm(duration_s, repeats, seed)
    try:
        from sim import grasp  # noqa: F401  (the grasp scene is benchmarked when it is installed)
        has_grasp = hasattr(grasp, "bench_grasp_steps")
    except ImportError:
        has_grasp = False
    if has_grasp:
        rows.extend(grasp.bench_grasp_steps(duration_s=duration_s / 2, repeats=repeats, seed=seed))
    target = 0.8
    streamed = next(r for r in rows if r["run"] == "streamed, no images")
    notes = [f"streamed run without images at {streamed['ratio_to_raw']:.2f} of raw mj_step "
             f"({'meets' if streamed['ratio_to_raw'] >= target else 'misses'} the {target} target)"]
    table = {"title": f"bench sim ({duration_s:.0f} s of simulated time, best of {repeats})",
             "columns": ["scene", "run", "steps/s", "ratio to raw"],
             "rows": [[r["scene"], r["run"], r["steps_per_s"], r["ratio_to_raw"]] for r in rows]}
    return {"benchmark": "sim", "rows": rows, "table": table, "notes": notes}
