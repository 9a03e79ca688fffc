"""``testbed collect DATASET``: grasp datasets with the Barrett-style hand, written to disk.

``objects10`` (ten classes, tactile + depth + RGB, like BDH-KDC-10), ``bottles5`` (five bottles, empty
or full, tactile, like BDH-5) and ``dictionary15`` (paper 001: 15 objects x individuals, 4 s holds at
250 Hz). Episodes are compressed numpy files with a JSON manifest in ``--dir`` (default
``data/DATASET``, or ``data/DATASET-quick`` with ``--quick``); an interrupted collection resumes where
it stopped; ``--repair`` collects corrupt or missing episodes again. The dataset's seed is
``--data-seed`` (default 0), apart from the run's ``--seed``. ``--stream STREAM.FIELD=VALUE`` changes
the episodes' sensor streams (``tactile.rate_hz=12.5``: tactile frames at 12.5 Hz); the manifest records
the streams, and data collected with overrides lives in its own directory (``data/DATASET-quick.tactile.rate_hz=12.5``,
see :func:`dataset_dir`), where ``recognize`` and ``match`` given the same ``--stream`` find it.
The summary reports grasp success per class and the collection time. With ``--workers N`` the episodes
run in a process pool of N workers and are written in order as they finish; every episode's seed comes
from the plan, so the dataset is the same, byte for byte, for any N. Recording the episodes needs one
worker (``--no-record`` otherwise).
"""

from __future__ import annotations

import functools
import hashlib
import re
import time
from collections import defaultdict
from pathlib import Path

from agents.datasets import DATASETS, collect
from sim.recorder import blueprint_for, model_bounds

from .base import RunContext
from .parallel import check_workers, parallel_imap


def default_config() -> dict:
    return {"dataset": "objects10", "quick": False, "dir": None, "repair": False, "stream_overrides": []}


def quick_config() -> dict:
    return {"quick": True}


def add_arguments(parser) -> None:
    parser.add_argument("dataset", choices=list(DATASETS), help="which dataset to collect")
    parser.add_argument("--dir", type=Path, default=None,
                        help="dataset directory (default data/DATASET, data/DATASET-quick with --quick)")
    parser.add_argument("--repair", action="store_true", help="re-collect episodes whose files are corrupt")


def config_from_args(config: dict, args) -> dict:
    config["dataset"] = args.dataset
    if args.dir is not None:
        config["dir"] = str(args.dir)
    if args.repair:
        config["repair"] = True
    return config


def dataset_dir(data_dir: Path, name: str, quick: bool, streams=()) -> Path:
    """Where a dataset lives by default: ``data_dir/name`` (``name-quick`` for the quick size), with the
    ``STREAM.FIELD=VALUE`` stream overrides it was collected with appended (``.tactile.rate_hz=12.5``;
    a long list by its hash), so data made with other sensor streams gets a directory of its own."""
    key = name + ("-quick" if quick else "")
    streams = [str(s).strip() for s in streams]
    if streams:
        text = "+".join(streams)
        if len(text) > 80 or not re.fullmatch(r"[A-Za-z0-9_.,=+\-]+", text):
            text = "streams-" + hashlib.sha256("\n".join(streams).encode("utf-8")).hexdigest()[:12]
        key += "." + text
    return Path(data_dir) / key


def run(config: dict, ctx: RunContext) -> dict:
    name = config["dataset"]
    streams = list(config["stream_overrides"])
    directory = Path(config["dir"]) if config["dir"] else dataset_dir(ctx.data_dir, name, config["quick"], streams)
    workers = check_workers(getattr(ctx, "workers", 1), "collect --workers")
    # episodes simulated in other processes cannot log to this recording: it then holds the summary only
    record_episodes = ctx.recorder.enabled and workers == 1
    if ctx.recorder.enabled and not record_episodes:
        ctx.log.warning("collect --workers %d: the episodes run in other processes and are not recorded; the "
                        "recording holds the per-episode summary (--workers 1 records them)", workers)
    episode_map = functools.partial(parallel_imap, workers=workers) if workers > 1 else None
    started = time.perf_counter()
    manifest = collect(name, directory, quick=config["quick"], seed=ctx.data_seed, progress=ctx.progress,
                       recorder=ctx.recorder if record_episodes else None, repair=config["repair"],
                       streams=streams, episode_map=episode_map)
    elapsed_s = time.perf_counter() - started
    rec = ctx.recorder
    if rec.enabled and rec.world_bounds_m is not None:  # episodes were recorded (not all resumed from disk)
        rec.send_blueprint(blueprint_for(
            plots=[{"name": "tactile: total force per pad (N)", "paths": ["sensors/tactile/pad_sum_n"]}],
            images=[{"name": "Kinect RGB", "origin": "sensors/rgb"},
                    {"name": "Kinect depth (m)", "origin": "sensors/depth"}],
            # framed on what moves (hand and object), not on the table
            world_bounds=model_bounds(rec.world_model, moving_only=True), world_name="hand and object (3D)"))
    per_class: dict = defaultdict(lambda: [0, 0])
    for episode in manifest.episodes:
        per_class[episode["class"]][0] += int(bool(episode["lifted"]))
        per_class[episode["class"]][1] += 1
    if rec.enabled and rec.world_bounds_m is None:
        _record_summary(rec, manifest.episodes)
    rows = [[c, ok, n, ok / n if n else None] for c, (ok, n) in sorted(per_class.items())]
    notes = []
    failed = [c for c, (ok, n) in per_class.items() if ok < n]
    if failed:
        notes.append(f"grasps that did not lift the object are kept on disk and flagged: {', '.join(sorted(failed))}")
    tactile = manifest.config.get("streams", {}).get("tactile", {})
    return {"dataset": name, "directory": str(directory), "n_episodes": len(manifest.episodes),
            "n_tactile_frames": sum(int(e["n_tactile_frames"]) for e in manifest.episodes),
            "tactile_rate_hz": tactile.get("rate_hz"),
            "n_failed": manifest.n_failed, "complete": manifest.complete, "collect_time_s": elapsed_s,
            "success_by_class": {c: {"lifted": ok, "episodes": n} for c, (ok, n) in per_class.items()},
            "table": {"title": f"{name}: {len(manifest.episodes)} episodes in {directory} ({elapsed_s:.1f} s)",
                      "columns": ["class", "lifted", "episodes", "success"], "rows": rows},
            "notes": notes}


def _record_summary(rec, episodes: list[dict]) -> None:
    """Without recorded episodes: whether each episode lifted and its tactile frames, on the ``samples``
    timeline by episode index (and one text line per episode on ``sim_time``)."""
    rec.set_time(0.0)
    for e in episodes:
        rec.log_text("dataset/episodes", f"episode {e['index']}: {e['object']}, individual {e['individual']}, "
                                         f"{'lifted' if e['lifted'] else 'not lifted'}, "
                                         f"{e['n_tactile_frames']} tactile frames")
    index = [e["index"] for e in episodes]
    rec.log_series("dataset/lifted", index, [float(bool(e["lifted"])) for e in episodes], names=["lifted"],
                   timeline="samples")
    rec.log_series("dataset/tactile_frames", index, [e["n_tactile_frames"] for e in episodes],
                   names=["tactile frames"], timeline="samples")
    rec.send_blueprint(blueprint_for(
        plots=[{"name": "lifted (1) per episode", "paths": ["dataset/lifted"]},
               {"name": "tactile frames per episode", "paths": ["dataset/tactile_frames"]}],
        images=(), world=None, timeline="samples"))
