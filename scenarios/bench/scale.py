"""``testbed bench scale``: one seed sweep run serially, on two worker processes and on Ray.

The same runs (``babble --quick`` for consecutive seeds, no recording) are made three ways: one
after the other in one process (the baseline), through :func:`scenarios.parallel.parallel_map` with
two workers, and as Ray tasks on a local Ray with two CPUs (:func:`scenarios.sweep.sweep`). The
table gives each way's wall time and its speed-up against the serial baseline measured in the same
run, and checks that every run's results are equal across the three, apart from timings
(:func:`scenarios.sweep.without_timings`). Starting the worker processes (a fresh interpreter each,
importing numpy, MuJoCo and the testbed) and starting Ray are part of the measured time, since a
user pays them too; Ray's start is also shown on its own.
"""

from __future__ import annotations

import time

from ..parallel import parallel_map
from ..sweep import run_scenario, sweep, without_timings

__all__ = ["run_bench"]


def _one(item: tuple) -> dict:
    scenario, seed = item
    return run_scenario(scenario, seed, quick=True)


def run_bench(seed: int = 0, quick: bool = False, scenario: str = "babble", n_seeds: int | None = None,
              workers: int = 2) -> dict:
    """Time a sweep of ``n_seeds`` seeds (default 2 with ``quick``, 6 without) three ways; see the module doc."""
    n = int(n_seeds if n_seeds is not None else (2 if quick else 6))
    seeds = list(range(seed, seed + n))
    items = [(scenario, s) for s in seeds]
    t0 = time.perf_counter()
    serial = parallel_map(_one, items, workers=1)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    pooled = parallel_map(_one, items, workers=workers)
    t_pool = time.perf_counter() - t0
    t0 = time.perf_counter()
    on_ray = sweep(scenario, seeds, quick=True, num_cpus=workers)
    t_ray = time.perf_counter() - t0
    ray_runs = [r.get("results") for r in on_ray["runs"]]
    reference = [without_timings(r) for r in serial]
    equal_pool = [without_timings(r) for r in pooled] == reference
    equal_ray = [None if r is None else without_timings(r) for r in ray_runs] == reference
    rows = [["serial (1 process)", 1, t_serial, 1.0, "reference"],
            ["process pool", workers, t_pool, t_serial / t_pool, equal_pool],
            [f"Ray (local, {workers} CPUs)", workers, t_ray, t_serial / t_ray, equal_ray]]
    notes = [f"{n} runs of `{scenario} --quick` (seeds {seeds[0]}-{seeds[-1]}); speed-up = serial time / time, "
             "measured in this run; wall times include starting the workers "
             f"(Ray's start alone: {on_ray['ray_start_s']:.1f} s).",
             "results equal: every run's results, timings left out, are the same as the serial run's"
             + ("" if equal_pool and equal_ray else " -- NOT EQUAL: see per_run"),
             ]
    if on_ray["failures"]:
        notes.append(f"Ray tasks failed: {on_ray['failures']}")
    return {"benchmark": "scale", "scenario": scenario, "seeds": seeds, "workers": workers,
            "serial_s": t_serial, "pool_s": t_pool, "ray_s": t_ray, "ray_start_s": on_ray["ray_start_s"],
            "speedup_pool": t_serial / t_pool, "speedup_ray": t_serial / t_ray,
            "results_equal": {"pool": equal_pool, "ray": equal_ray},
            "table": {"title": f"seed sweep of {scenario} --quick, {n} seeds: wall time and speed-up against one "
                               "process", "columns": ["how", "workers", "wall_s", "speedup", "results_equal"],
                      "rows": rows},
            "notes": notes}
