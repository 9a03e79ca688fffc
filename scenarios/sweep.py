"""``testbed sweep SCENARIO``: a scenario over seeds and grid points, every run a Ray task.

    testbed sweep babble --seeds 0-9 --quick --json runs/sweep.json
    testbed sweep identify --seeds 0-4 --quick --grid lssvm.selection_size=100,200
    testbed sweep babble --seeds 0-3 --address ray://head:10001      # an existing cluster

Each (seed, grid point) pair is one task that runs the scenario in-process exactly as ``testbed
SCENARIO --seed N --no-record --set KEY=V`` does (:func:`run_scenario`), so a run's results equal the
same run made alone, apart from its timings (:data:`TIMING_KEYS`, compared with
:func:`without_timings`). The results are gathered into one table of mean +- std over seeds per numeric
metric and grid point, and a JSON holding each run's results. A task that fails is reported with its
seed and error; the others still finish.

Ray is started locally (one CPU per task, at most ``--num-cpus``) unless ``--address`` names a
running cluster; it is always shut down at the end. Ray's workers get one BLAS thread each (the
environment of :mod:`scenarios.parallel`) and this checkout on their ``PYTHONPATH``.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from common.atomic import check_output_dir, check_output_path
from common.errors import ConfigError
from common.keyvalue import split_list
from sim.recorder import Recorder

from .base import (
    RunContext,
    _progress_factory,
    apply_config_overrides,
    check_config,
    format_table,
    merge_config,
    to_jsonable,
    write_json_atomic,
)
from .parallel import BLAS_ENV_VARS, MAX_WORKERS
from .registry import SCENARIOS, get_scenario

__all__ = ["TIMING_KEYS", "PRESENTATION_KEYS", "without_timings", "parse_seeds", "parse_grid", "run_scenario",
           "sweep", "summarise", "add_arguments", "run_cli"]

#: result keys that hold wall-clock measurements (they differ between two runs of the same seed)
TIMING_KEYS = frozenset({
    "wall_time_s", "wall_s", "realtime_factor", "timing", "fit_s", "predict_s_per_sample", "train_time_s",
    "collect_time_s", "update_ms", "predict_ms", "mean_update_time_s", "mean_predict_time_s", "elapsed_s",
})
#: printed presentation of the results (tables, notes): it quotes timings in free text, so it is left
#: out of the comparison; the numbers it shows are compared where they are stored
PRESENTATION_KEYS = frozenset({"table", "extra_tables", "notes"})
#: keys that describe how a run was made rather than what it found
_RUN_KEYS = ("scenario", "seed", "quick", "config", "recording")
#: result keys that echo what the run was asked for (the configuration), not what it found; the
#: summary leaves them out with the timings
ECHO_KEYS = frozenset({"notes_asked", "config", "grid", "overrides", "streams"})


def without_timings(results: Any) -> Any:
    """``results`` with every timing key and the printed presentation removed, at any depth."""
    if isinstance(results, dict):
        return {k: without_timings(v) for k, v in results.items()
                if k not in TIMING_KEYS and k not in PRESENTATION_KEYS}
    if isinstance(results, list):
        return [without_timings(v) for v in results]
    return results


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,7"``, ``"5"`` or a mix (``"0-2,10"``) as a list of seeds."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part[1:]:
                lo, hi = part.split("-", 1) if not part.startswith("-") else (part, "")
                a, b = int(lo), int(hi)
                if b < a:
                    raise ValueError
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ConfigError(f"--seeds {text!r}: expected seeds like 0-9 or 0,3,7 (non-negative integers, "
                              f"ranges low-high)") from None
    if not seeds or min(seeds) < 0:
        raise ValueError(f"--seeds {text!r}: expected at least one non-negative seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r}: a seed is listed twice")
    return seeds


def _parse_value(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def parse_grid(assignments: Iterable[str]) -> list[dict]:
    """``["a=1,2", "b.c=x,y"]`` -> the grid points ``[{"a": 1, "b.c": "x"}, ...]`` (all combinations).

    Values are parsed as JSON where they can be (``1`` is a number, ``[1,2]`` would be split at the
    comma: give list values with ``--set`` instead). No assignment gives one empty grid point.
    """
    keys, values = [], []
    for text in assignments:
        key, sep, raw = str(text).partition("=")
        if not sep or not key.strip() or not raw.strip():
            raise ValueError(f"--grid {text!r} must look like KEY=V1,V2 (nested keys with dots)")
        if key.strip() in keys:
            raise ValueError(f"--grid: key {key.strip()!r} is given twice")
        keys.append(key.strip())
        values.append([_parse_value(v) for v in split_list(raw, what=f"--grid {key.strip()}=")])
    return [dict(zip(keys, combo)) for combo in itertools.product(*values)]


def _grid_label(point: dict) -> str:
    return " ".join(f"{k}={json.dumps(v)}" for k, v in point.items()) or "-"


def run_scenario(name: str, seed: int = 0, *, quick: bool = False, overrides: Iterable[str] = (),
                 streams: Iterable[str] = (), workers: int = 1, data_dir: str | Path = "data",
                 show_progress: bool = False) -> dict:
    """Run scenario ``name`` in this process and return its results as the CLI's ``--json`` holds them.

    The same as ``testbed NAME --seed SEED [--quick] --set ... --stream ... --no-record --json``:
    configuration from the default, the quick overrides and ``overrides`` (``KEY=VALUE``), no
    recording; the results carry ``scenario``, ``seed``, ``quick``, ``config`` and ``wall_time_s``.
    Scenario flags other than ``--set``/``--stream`` are not read: set their configuration keys.
    """
    module = get_scenario(name)
    config = module.default_config()
    if quick:
        config = merge_config(config, module.quick_config())
    config = apply_config_overrides(config, list(overrides), scenario=name)
    streams = list(streams)
    if streams:
        if "stream_overrides" not in config:
            raise ValueError(f"testbed {name}: this scenario has no sensor streams to override")
        config["stream_overrides"] = list(config["stream_overrides"]) + streams
    started = time.perf_counter()
    with Recorder(None, app_id=f"testbed_{name}") as recorder:
        ctx = RunContext(seed=int(seed), recorder=recorder, data_dir=Path(data_dir), show_progress=show_progress,
                         workers=workers)
        results = module.run(config, ctx)
    wall_s = time.perf_counter() - started
    results.setdefault("scenario", name)
    results["seed"] = int(seed)
    results["quick"] = bool(quick)
    results["config"] = config
    results["wall_time_s"] = wall_s
    return to_jsonable(results)


def _task_body(name: str, seed: int, point: dict, quick: bool, overrides: list, streams: list,
               data_dir: str) -> dict:
    sets = list(overrides) + [f"{k}={json.dumps(v)}" for k, v in point.items()]
    return run_scenario(name, seed, quick=quick, overrides=sets, streams=streams, data_dir=data_dir)


def _flatten(value: Any, prefix: str = "") -> dict[str, float]:
    """Numeric leaves of a results dict as ``{"a.b.c": x}`` (lists of up to 8 numbers by index)."""
    out: dict[str, float] = {}
    if isinstance(value, dict):
        for k, v in value.items():
            if k in PRESENTATION_KEYS or k in TIMING_KEYS or k in ECHO_KEYS or (not prefix and k in _RUN_KEYS):
                continue
            out.update(_flatten(v, f"{prefix}{k}."))
    elif isinstance(value, list):
        if 0 < len(value) <= 8 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            for i, v in enumerate(value):
                out[f"{prefix}{i}"] = float(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out[prefix[:-1]] = float(value)
    return out


def summarise(runs: list[dict], grid: list[dict]) -> dict:
    """Table of mean +- std over the successful runs of each grid point, one row per numeric metric.

    Metrics only: timings (:data:`TIMING_KEYS`) and echoes of the configuration (:data:`ECHO_KEYS`)
    are left out; each run's own results, timings included, stay in the JSON.

    ``std`` is the sample standard deviation (ddof = 1; 0 for a single run). A metric missing from some
    runs is averaged over the runs that have it (``runs`` column).
    """
    rows = []
    for g, point in enumerate(grid):
        flats = [_flatten(r["results"]) for r in runs if r["grid_index"] == g and "results" in r]
        keys = list(dict.fromkeys(k for f in flats for k in f))
        for key in keys:
            vals = np.array([f[key] for f in flats if key in f and math.isfinite(f[key])])
            if not len(vals):
                continue
            std = float(vals.std(ddof=1)) if len(vals) > 1 else 0.0
            rows.append([_grid_label(point), key, float(vals.mean()), std, int(len(vals))])
    return {"title": "mean +- std over seeds, per grid point and metric",
            "columns": ["grid", "metric", "mean", "std", "runs"], "rows": rows}


def _ray_env() -> dict:
    root = str(Path(__file__).resolve().parent.parent)
    env = {name: "1" for name in BLAS_ENV_VARS}
    env["MUJOCO_GL"] = "egl"
    env["PYTHONPATH"] = root  # the workers import this checkout's packages, as the driver does
    return env


def sweep(name: str, seeds: list[int], grid: list[dict] | None = None, *, quick: bool = False,
          overrides: Iterable[str] = (), streams: Iterable[str] = (), address: str | None = None,
          num_cpus: int | None = None, data_dir: str | Path = "data", progress: Callable | None = None) -> dict:
    """Run ``name`` for every seed and grid point as Ray tasks; returns runs, failures and the summary table.

    ``address`` connects to a running Ray cluster; without it a local Ray is started (``num_cpus``
    CPUs, default all). Ray is shut down before returning, also on error. Each run is
    ``{"seed", "grid", "grid_index", "results"}`` or, when its task failed, ``{..., "error"}``.
    """
    import ray

    if name not in SCENARIOS:
        raise KeyError(f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIOS)}")
    get_scenario(name)  # a scenario that cannot even be imported fails here, not in every task
    grid = grid or [{}]
    overrides, streams = list(overrides), list(streams)
    # a bad --set or --grid key fails here, once, before any task starts
    module = get_scenario(name)
    base = module.default_config()
    if quick:
        base = merge_config(base, module.quick_config())
    for point in grid:
        # the checks `testbed NAME` makes before it runs: types, ranges, relations, stream overrides
        config = apply_config_overrides(copy.deepcopy(base),
                                        overrides + [f"{k}={json.dumps(v)}" for k, v in point.items()], scenario=name)
        if streams:
            if "stream_overrides" not in config:
                raise ConfigError(f"testbed sweep {name}: this scenario has no sensor streams to override")
            config["stream_overrides"] = list(config["stream_overrides"]) + streams
        try:
            check_config(config, module.default_config(), scenario=name)
        except ConfigError as exc:
            where = f" (grid point {_grid_label(point)})" if point else ""
            raise ConfigError(f"{exc}{where}") from None
    started = time.perf_counter()
    init = {"include_dashboard": False, "log_to_driver": False, "logging_level": "warning",
            "runtime_env": {"env_vars": _ray_env()}}
    if address:
        init["address"] = address
    elif num_cpus:
        init["num_cpus"] = int(num_cpus)
    t_init = time.perf_counter()
    ray.init(**init)
    ray_start_s = time.perf_counter() - t_init
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_task_body)
        jobs = [(g, point, seed) for g, point in enumerate(grid) for seed in seeds]
        refs = [task.remote(name, seed, point, quick, overrides, streams, str(data_dir)) for g, point, seed in jobs]
        index = {ref: i for i, ref in enumerate(refs)}
        runs: list[dict] = [{"seed": seed, "grid": point, "grid_index": g} for g, point, seed in jobs]
        bar = progress(total=len(refs), desc=f"sweep {name}") if progress is not None else None
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                run = runs[index[ref]]
                try:
                    run["results"] = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - any task's failure is reported, the others go on
                    cause = getattr(exc, "cause", None) or exc
                    run["error"] = f"{type(cause).__name__}: {cause}"
                if bar is not None:
                    bar.update(1)
        if bar is not None:
            bar.close()
    finally:
        ray.shutdown()
    failures = [{"seed": r["seed"], "grid": r["grid"], "error": r["error"]} for r in runs if "error" in r]
    return {"scenario": name, "seeds": list(seeds), "grid": grid, "quick": bool(quick), "overrides": overrides,
            "streams": streams, "address": address, "runs": runs, "failures": failures,
            "table": summarise(runs, grid), "ray_start_s": ray_start_s, "wall_time_s": time.perf_counter() - started}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``testbed sweep`` flags."""
    parser.add_argument("scenario", help="scenario to sweep (see `testbed list`)")
    parser.add_argument("--seeds", default="0-9", help="seeds, e.g. 0-9 or 0,3,7 (default 0-9)")
    parser.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                        help="configuration values to sweep, every combination (repeatable)")
    parser.add_argument("--address", default=None, metavar="RAY_ADDRESS",
                        help="address of a running Ray cluster (default: start a local one)")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray (default all)")
    parser.add_argument("--quick", action="store_true", help="each run at its --quick size")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="configuration override for every run (repeatable)")
    parser.add_argument("--stream", action="append", default=[], metavar="STREAM.FIELD=VALUE",
                        help="sensor stream override for every run (repeatable)")
    parser.add_argument("--data-dir", type=Path, default=Path("data"), help="where datasets are kept")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="write every run's results as JSON")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def run_cli(args: argparse.Namespace) -> int:
    """``testbed sweep``: run, print the summary and the failures, write the JSON; 1 if any task failed."""

    if args.num_cpus is not None and not 1 <= args.num_cpus <= MAX_WORKERS:
        raise ConfigError(f"--num-cpus {args.num_cpus}: give a whole number from 1 to {MAX_WORKERS}")
    if args.json:
        check_output_path(args.json, "--json")
        if Path(args.json).resolve() == Path(args.data_dir).resolve():
            raise ConfigError(f"--json {args.json} is also the --data-dir folder; give them different paths")
    check_output_dir(args.data_dir, "--data-dir")
    results = sweep(args.scenario, parse_seeds(args.seeds), parse_grid(args.grid), quick=args.quick,
                    overrides=args.set, streams=args.stream, address=args.address, num_cpus=args.num_cpus,
                    data_dir=args.data_dir, progress=_progress_factory(not args.no_progress))
    print(format_table(results["table"]))
    for failure in results["failures"]:
        print(f"failed: seed {failure['seed']} ({_grid_label(failure['grid'])}): {failure['error']}", file=sys.stderr)
    n = len(results["runs"])
    print(f"{n - len(results['failures'])} of {n} runs finished in {results['wall_time_s']:.1f} s")
    if args.json:
        write_json_atomic(args.json, results)
        print(f"results: {args.json}")
    return 1 if results["failures"] else 0
