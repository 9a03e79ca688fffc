"""``testbed reproduce``: every headline claim of the four papers, run over seeds, in one scorecard.

Each row (:class:`Claim`) is one claim of a paper: the claim in a line, the paper's figure (a cited
:class:`scenarios.papers.Reference`, typed in once), the simulation's mean +- std over the seeds of a
figure measured from the scenarios' own results, the protocol and options the runs used, and a verdict
computed from a criterion written beside it:

* ``reproduced``: the criterion holds over the seeds (``holds(mean, std)``);
* ``reproduced only under option X``: it fails under the paper's protocol but holds in a run with the
  option named ``X`` (an option whose name says what a real robot would not have, or a protocol that
  leaks), run beside it;
* ``not reproduced``: otherwise. A row is never dropped because it does not reproduce.

The runs (:data:`RUNS`) are ordinary scenario runs (``testbed NAME --set ...``) with their JSON
results cached in ``OUT/cache`` by a hash of the scenario, its settings, the seed, ``--quick`` and the
testbed's source: a killed run started again picks up where it stopped, and a changed testbed runs
again. Runs go to a local Ray cluster (``--address`` for an existing one) or to ``--workers``
processes; their results are the same either way. The grasp datasets the runs read are collected
first, once.

Outputs in ``OUT``: the table in the terminal, ``REPORT.md`` (the table and one figure per paper drawn
as the paper draws it), ``scorecard.json``, and the rerun recordings of the first seed's runs.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import math
import os
import platform
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from agents.datasets import collect
from common.atomic import atomic_write, check_output_dir
from common.errors import ConfigError
from common.jsonable import to_jsonable
from common.keyvalue import split_list
from sim.recorder import Recorder

from .base import RunContext, _progress_factory, apply_config_overrides, check_config, format_table, merge_config
from .collect import dataset_dir
from .papers import PAPERS, REFERENCES
from .parallel import MAX_WORKERS, parallel_imap, parallel_map
from .registry import get_scenario
from .sweep import _ray_env, parse_seeds

__all__ = ["Run", "Claim", "RUNS", "CLAIMS", "run_scorecard", "verdict", "add_arguments", "run_cli"]

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("common", "models", "learners", "sim", "agents", "scenarios")


@dataclass(frozen=True)
class Run:
    """One scenario run: ``testbed SCENARIO --set SETS`` (``quick_sets`` added under ``--quick``)."""

    scenario: str
    sets: tuple[str, ...] = ()
    quick_sets: tuple[str, ...] = ()
    #: the grasp dataset the run reads (collected before the runs start), or None
    dataset: str | None = None

    def overrides(self, quick: bool) -> list[str]:
        return list(self.sets) + (list(self.quick_sets) if quick else [])


@dataclass(frozen=True)
class Claim:
    """One row of the scorecard (module docstring). ``measure`` maps the results of ``runs`` (name ->
    one seed's results JSON) to the simulated figure; ``holds(mean, std)`` is the criterion written in
    ``criterion``; ``alternative`` names an option and the runs that replace ``runs`` under it."""

    key: str
    claim: str
    reference: str
    runs: tuple[str, ...]
    measure: Callable[[dict], float]
    criterion: str
    holds: Callable[[float, float], bool]
    unit: str = ""
    alternative: tuple[str, tuple[str, ...]] | None = None

    @property
    def paper(self) -> str:
        return REFERENCES[self.reference].paper


# -- the runs ---------------------------------------------------------------------------------------

#: the paper's information set for imitation (hand image, binary touch, the held joint's reference)
_IMITATE_PAPER = ("proprio_reference=held",)  # the default, named so that the row says so

RUNS: dict[str, Run] = {
    "identify": Run("identify"),
    "recognize_objects10": Run("recognize", ("dataset=objects10",), dataset="objects10"),
    "recognize_bottles5": Run("recognize", ("dataset=bottles5",), dataset="bottles5"),
    "match_book": Run("match", ("object=book", "prior=uniform"), dataset="dictionary15"),
    "match_bottle_uniform": Run("match", ("object=water_bottle", "prior=uniform"), dataset="dictionary15"),
    "match_bottle_depth": Run("match", ("object=water_bottle", "prior=depth"), dataset="dictionary15"),
    "match_all": Run("match", ("all=true",), dataset="dictionary15"),
    "forward": Run("forward"),
    "imitate": Run("imitate", _IMITATE_PAPER),
    "imitate_oracle": Run("imitate", ("proprio_reference=oracle-ik",)),
    "imitate_table1": Run("imitate", _IMITATE_PAPER + ("table1=true",)),
    "imitate_sweeps": Run("imitate", _IMITATE_PAPER + ("sweeps=true",)),
    "imitate_none": Run("imitate", _IMITATE_PAPER + ("constrain=none",)),
    "imitate_pitch": Run("imitate", _IMITATE_PAPER + ("constrain=shoulder_pitch",)),
    "imitate_both": Run("imitate", _IMITATE_PAPER + ("constrain=both",)),
}


# -- what each claim measures ------------------------------------------------------------------------

def _nmse(r: dict, method: str, inputs: str, size: int) -> float:
    return float(r["nmse"][method][inputs][str(size)])


def _sizes(r: dict) -> tuple[int, int]:
    sizes = [int(n) for n in r["train_sizes"]]
    return next((n for n in sizes if n >= 10), sizes[0]), sizes[-1]


def _best_nmse(r: dict, method: str, size: int) -> float:
    return min(float(v[str(size)]) for v in r["nmse"][method].values() if v.get(str(size)) is not None)


def _subsampling_ratio(r: dict, inputs: str) -> float:
    sub = r["subsampling"][inputs]
    smallest = min(sub["random"], key=lambda k: int(k))
    return float(sub["euclidean"][smallest]) / float(sub["random"][smallest])


#: recognize's splits as the rows name them
SPLIT_LABEL = {"frame": "the paper's frame split, grasps on both sides", "instance": "unseen object instances"}


def _learners(r: dict, split: str) -> dict:
    return r["splits"][split]["learners"] if "splits" in r else r["learners"]


def _accuracy(r: dict, learner: str, split: str) -> float:
    return float(_learners(r, split)[learner]["final_test_accuracy"])


def _single_cues(r: dict, split: str) -> dict[str, float]:
    cues = r["splits"][split]["single_cues"]
    return {cue: float(v["final_test_accuracy"]) for cue, v in cues.items()}


def _oew(r: dict) -> dict:
    return r["result"]["methods"]["OEW"]


def _table1_lowest(r: dict) -> float:
    res = r["summary"]["table1"]
    return float(sum(min(res, key=lambda m: res[m]["mse_mean"][k]) == "proposed"
                     for k in ("vision_x", "vision_y", "touch")))


def _success_rate(r: dict) -> float:
    return r["summary"]["successes"] / r["summary"]["trials"]


def _primitives_error_ratio(r: dict) -> float:
    sweep = r["sweeps"]["primitives"]
    keys = sorted(sweep, key=int)
    err = [sweep[k]["error"]["vision"]["overall_mean"] for k in (keys[0], keys[-1])]
    return float(err[1] / err[0])


def _paper(reference: str) -> float:
    """The paper's figure of ``reference`` (scenarios/papers.py), for a criterion that compares with it."""
    value = REFERENCES[reference].value
    if value is None:
        raise ValueError(f"reference {reference} has no figure to compare with")
    return float(value)


def _finite(value: Any) -> float:
    return float("nan") if value is None else float(value)


CLAIMS: list[Claim] = [
    # paper 003
    Claim("003.model_few_samples", "the analytic model is accurate from about ten samples on and flat in the "
          "training-set size", "003.model_few_samples", ("identify",),
          lambda r: _nmse(r["identify"], "model_wls", "P", _sizes(r["identify"])[1])
          / _nmse(r["identify"], "model_wls", "P", _sizes(r["identify"])[0]),
          "NMSE(WLS model, P, largest set) / NMSE(at the smallest set of >= 10) within [0.5, 2]",
          lambda m, s: 0.5 <= m <= 2.0, "x"),
    Claim("003.learners_need_data", "with few samples the model beats LS-SVM and the network",
          "003.learners_need_data", ("identify",),
          lambda r: min(_nmse(r["identify"], m, "P", _sizes(r["identify"])[0]) for m in ("lssvm", "network"))
          / _nmse(r["identify"], "model_wls", "P", _sizes(r["identify"])[0]),
          "best learner's NMSE / the model's at the smallest set: mean - std > 1", lambda m, s: m - s > 1.0, "x"),
    Claim("003.learners_beat_model", "with large sets the learners beat the model (by about 10x in NMSE)",
          "003.learners_beat_model", ("identify",),
          lambda r: _best_nmse(r["identify"], "model_wls", _sizes(r["identify"])[1])
          / min(_best_nmse(r["identify"], m, _sizes(r["identify"])[1]) for m in ("lssvm", "network")),
          "model's best NMSE / best learner's at the largest set: mean - std > 1", lambda m, s: m - s > 1.0, "x"),
    Claim("003.velocity_helps", "velocity inputs help LS-SVM with enough data", "003.velocity_helps", ("identify",),
          lambda r: _nmse(r["identify"], "lssvm", "PV", _sizes(r["identify"])[1])
          / _nmse(r["identify"], "lssvm", "P", _sizes(r["identify"])[1]),
          "NMSE(PV) / NMSE(P) of LS-SVM at the largest set: mean + std < 1", lambda m, s: m + s < 1.0, "x"),
    Claim("003.acceleration_no_help", "differentiated accelerations do not help LS-SVM",
          "003.acceleration_no_help", ("identify",),
          lambda r: _nmse(r["identify"], "lssvm", "PVA", _sizes(r["identify"])[1])
          / _nmse(r["identify"], "lssvm", "PV", _sizes(r["identify"])[1]),
          "NMSE(PVA) / NMSE(PV) of LS-SVM at the largest set: mean - std > 0.8 (no clear gain)",
          lambda m, s: m - s > 0.8, "x"),
    Claim("003.euclidean_p_small", "Euclidean subsampling on P beats random subsampling for small sets",
          "003.euclidean_p_small", ("identify",), lambda r: _subsampling_ratio(r["identify"], "P"),
          "NMSE(Euclidean) / NMSE(random) of LS-SVM on P at the smallest size: mean + std < 1",
          lambda m, s: m + s < 1.0, "x"),
    Claim("003.random_pva", "random subsampling beats Euclidean subsampling on PVA", "003.random_pva", ("identify",),
          lambda r: _subsampling_ratio(r["identify"], "PVA"),
          "NMSE(Euclidean) / NMSE(random) of LS-SVM on PVA at the smallest size: mean - std > 1",
          lambda m, s: m - s > 1.0, "x"),
    Claim("003.contact_detection", "pushes on the arm are detected from x_E = x - x_I (WLS model)",
          "003.contact_detection", ("identify",),
          lambda r: _finite(r["identify"]["detection"]["methods"]["model_wls"]["smallest_reliable_force_n"]),
          "a push magnitude is detected reliably in every seed (smallest such force finite)",
          lambda m, s: math.isfinite(m), "N"),
    # paper 000: the paper's frame split (frames of one grasp on both sides) beside unseen instances
    *[Claim(f"000.fusion_{split}", f"fusing tactile and depth cues beats the best single cue (OM-ELM, objects10, "
            f"{SPLIT_LABEL[split]})", "000.fusion", ("recognize_objects10",),
            lambda r, split=split: _accuracy(r["recognize_objects10"], "OM-ELM", split)
            - max(_single_cues(r["recognize_objects10"], split).values()),
            "fused test accuracy - the best single cue's: mean - std > 0", lambda m, s: m - s > 0.0)
      for split in ("frame", "instance")],
    Claim("000.om_elm_accuracy", "OM-ELM is as accurate as the best of OM-2, OMCL, OMKC, OS-ELM (objects10, unseen "
          "instances)", "000.om_elm_accuracy", ("recognize_objects10",),
          lambda r: _accuracy(r["recognize_objects10"], "OM-ELM", "instance")
          - max(_accuracy(r["recognize_objects10"], m, "instance") for m in ("OM-2", "OMCL", "OMKC(S,D)", "OS-ELM")),
          "OM-ELM's test accuracy - the best baseline's: mean + std >= -0.02", lambda m, s: m + s >= -0.02),
    Claim("000.om_elm_cheapest", "OM-ELM trains fastest (20 epochs, objects10)", "000.om_elm_cheapest",
          ("recognize_objects10",),
          lambda r: float(_learners(r["recognize_objects10"], "instance")["OM-ELM"]["train_time_s"])
          / min(float(v["train_time_s"]) for k, v in _learners(r["recognize_objects10"], "instance").items()
                if k != "OM-ELM"),
          "OM-ELM's training time / the fastest other learner's: mean < 1", lambda m, s: m < 1.0, "x"),
    *[Claim(f"000.bdh5_accuracy_{split}", f"OM-ELM's test accuracy on the bottles (full vs empty) is the paper's "
            f"73 % ({SPLIT_LABEL[split]})", "000.bdh5_accuracy", ("recognize_bottles5",),
            lambda r, split=split: _accuracy(r["recognize_bottles5"], "OM-ELM", split),
            "|mean - the paper's 0.7319| <= 0.1", lambda m, s: abs(m - _paper("000.bdh5_accuracy")) <= 0.1)
      for split in ("frame", "instance")],
    # paper 001
    Claim("001.book", "OEW identifies the book from a uniform prior", "001.book", ("match_book",),
          lambda r: float(_oew(r["match_book"])["p_true"]), "OEW's p(book) >= 0.9 x the paper's 0.9834",
          lambda m, s: m >= 0.9 * _paper("001.book")),
    Claim("001.bottle_uniform", "from touch and a uniform prior, OEW still ranks the water bottle above the similar "
          "flask", "001.bottle_uniform", ("match_bottle_uniform",),
          lambda r: float(_oew(r["match_bottle_uniform"])["p_true"])
          - float(_oew(r["match_bottle_uniform"])["p_similar"]),
          "OEW's p(bottle) - p(most similar other): mean - std > 0 (paper: 0.5481 - 0.4371)",
          lambda m, s: m - s > 0.0),
    Claim("001.bottle_prior", "a prior from vision raises OEW's p(water bottle)", "001.bottle_prior",
          ("match_bottle_uniform", "match_bottle_depth"),
          lambda r: float(_oew(r["match_bottle_depth"])["p_true"]) - float(_oew(r["match_bottle_uniform"])["p_true"]),
          "p(bottle) with the depth prior - with a uniform prior: mean - std > 0 (paper: +0.236)",
          lambda m, s: m - s > 0.0),
    Claim("001.oew_beats_ew", "OEW beats Exponential Weights over every object of the dictionary",
          "001.oew_beats_ew", ("match_all",),
          lambda r: float(r["match_all"]["summary"]["OEW"]["mean_p_true"])
          - float(r["match_all"]["summary"]["EW"]["mean_p_true"]),
          "mean p(true) of OEW - of EW over the unknowns: mean - std > 0", lambda m, s: m - s > 0.0),
    # paper 002
    Claim("002.fig9_train", "the heterogeneous ensemble has the lowest training RMSE of all models and ensembles",
          "002.fig9_train", ("forward",), lambda r: float(r["forward"]["rank_train"]["ens-all"]),
          "its rank is 1 in every seed", lambda m, s: m == 1.0, "rank"),
    Claim("002.fig9_test", "the heterogeneous ensemble has the lowest test RMSE", "002.fig9_test", ("forward",),
          lambda r: float(r["forward"]["rank_test"]["ens-all"]), "its rank is 1 in every seed",
          lambda m, s: m == 1.0, "rank"),
    Claim("002.imitation_successes", "imitation of the two-note piece succeeds as often as on the iCub",
          "002.imitation_successes", ("imitate",), lambda r: _success_rate(r["imitate"]),
          "success rate >= 0.9 x the paper's 0.9", lambda m, s: m >= 0.9 * _paper("002.imitation_successes"),
          alternative=("proprio_reference=oracle-ik (a joint target from the simulator's own kinematics)",
                       ("imitate_oracle",))),
    Claim("002.table1", "the proposed inverse model beats the ANN and LWPR in all three columns of Table 1",
          "002.table1", ("imitate_table1",), lambda r: _table1_lowest(r["imitate_table1"]),
          "columns (vision x, vision y, touch) where the proposed MSE is lowest: 3 in every seed",
          lambda m, s: m == 3.0, "of 3"),
    Claim("002.fig12_primitives", "more babbling lowers the imitation error (Fig. 12b)", "002.fig12_primitives",
          ("imitate_sweeps",), lambda r: _primitives_error_ratio(r["imitate_sweeps"]),
          "vision error with the most primitives / with the fewest: mean + std < 1", lambda m, s: m + s < 1.0, "x"),
    Claim("002.fig13_constraints", "the task is completed under every constraint case", "002.fig13_constraints",
          ("imitate", "imitate_none", "imitate_pitch", "imitate_both"),
          lambda r: min(_success_rate(r[k]) for k in ("imitate", "imitate_none", "imitate_pitch", "imitate_both")),
          "the lowest success rate of the four cases: mean > 0", lambda m, s: m > 0.0),
]


def verdict(claim: Claim, values: Sequence[float], alternative: Sequence[float] | None = None) -> str:
    """The row's verdict from its criterion (module docstring): computed, never typed in."""
    mean, std = _mean_std(values)
    if claim.holds(mean, std):
        return "reproduced"
    if claim.alternative is not None and alternative:
        alt_mean, alt_std = _mean_std(alternative)
        if claim.holds(alt_mean, alt_std):
            return f"reproduced only under option {claim.alternative[0]}"
    return "not reproduced"


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        return float("nan"), float("nan")
    return float(arr.mean()), float(arr.std())


# -- running -----------------------------------------------------------------------------------------

def source_digest() -> str:
    """A digest of the testbed's source and models: cached results of another testbed are not reused."""
    h = hashlib.sha256()
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*")):
            if path.suffix in (".py", ".xml") and "__pycache__" not in path.parts:
                h.update(str(path.relative_to(ROOT)).encode())
                h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _task_key(name: str, seed: int, quick: bool, data_seed: int, digest: str) -> str:
    run = RUNS[name]
    text = json.dumps({"scenario": run.scenario, "sets": run.overrides(quick), "seed": seed, "quick": quick,
                       "data_seed": data_seed, "testbed": digest}, sort_keys=True)
    return f"{name}-s{seed}-{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def _config_of(name: str, quick: bool) -> dict:
    run = RUNS[name]
    module = get_scenario(run.scenario)
    config = module.default_config()
    if quick:
        config = merge_config(config, module.quick_config())
    config = apply_config_overrides(config, run.overrides(quick), scenario=run.scenario)
    check_config(config, module.default_config(), scenario=run.scenario)
    return config


def _run_task(task: dict) -> dict:
    """One scenario run (in a worker): its results JSON, also written to the cache file."""
    run = RUNS[task["name"]]
    module = get_scenario(run.scenario)
    config = _config_of(task["name"], task["quick"])
    recording = Path(task["recording"]) if task["recording"] else None
    started = time.perf_counter()
    with Recorder(recording, app_id=f"testbed_reproduce_{task['name']}") as recorder:
        ctx = RunContext(seed=int(task["seed"]), recorder=recorder, data_dir=Path(task["data_dir"]),
                         data_seed=int(task["data_seed"]), show_progress=False)
        results = module.run(config, ctx)
    results = to_jsonable({**results, "scenario": run.scenario, "seed": int(task["seed"]), "quick": task["quick"],
                           "config": config, "wall_time_s": time.perf_counter() - started})
    text = json.dumps(results) + "\n"
    atomic_write(task["cache"], lambda fh: fh.write(text.encode("utf-8")))
    return results


def _needed_runs(claims: Sequence[Claim]) -> list[str]:
    names: list[str] = []
    for claim in claims:
        for name in claim.runs + (claim.alternative[1] if claim.alternative else ()):
            if name not in names:
                names.append(name)
    return names


def _execute(tasks: list[dict], workers: int | None, address: str | None, progress) -> None:
    if not tasks:
        return
    if workers is not None or address is None and len(tasks) == 1:
        parallel_map(_run_task, tasks, workers or 1, progress=progress, desc="reproduce")
        return
    import ray  # heavy, and only for runs on a Ray cluster

    init = {"include_dashboard": False, "log_to_driver": False, "logging_level": "warning",
            "runtime_env": {"env_vars": _ray_env()}}
    if address:
        init["address"] = address
    ray.init(**init)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(_run_task)
        refs = [remote.remote(t) for t in tasks]
        bar = progress(total=len(refs), desc="reproduce") if progress is not None else None
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            ray.get(done)
            if bar is not None:
                bar.update(len(done))
        if bar is not None:
            bar.close()
    finally:
        ray.shutdown()


def run_scorecard(out_dir: Path, *, papers: Sequence[str] = tuple(PAPERS), seeds: Sequence[int] = (0, 1, 2, 3, 4),
                  quick: bool = False, workers: int | None = None, address: str | None = None, data_seed: int = 0,
                  progress=None, claims: Sequence[Claim] | None = None) -> dict:
    """Run (or read back from the cache) every run the claims of ``papers`` need, for every seed, and
    compute the scorecard. Returns it as a dict (``rows``, ``table``, ``protocol``, ...)."""
    started = time.perf_counter()
    claims = [c for c in (CLAIMS if claims is None else claims) if c.paper in papers]
    out_dir = Path(out_dir)
    cache = out_dir / "cache"
    recordings = out_dir / "recordings"
    for folder in (out_dir, cache, recordings):
        folder.mkdir(parents=True, exist_ok=True)
    names = _needed_runs(claims)
    for name in names:
        _config_of(name, quick)  # a run that cannot be configured fails here, before any work
    data_dir = out_dir / "data"
    collected = set()
    for name in names:
        if RUNS[name].dataset is None:
            continue
        config = _config_of(name, quick)
        small, streams = bool(config.get("dataset_quick", False)), list(config.get("stream_overrides", []))
        where = dataset_dir(data_dir, config["dataset"], small, streams)
        if where not in collected:
            # collected on the worker processes (byte-identical to one process), then checked and loaded
            episode_map = functools.partial(parallel_imap, workers=workers) if workers and workers > 1 else None
            collect(config["dataset"], where, quick=small, seed=data_seed, streams=streams, episode_map=episode_map)
            collected.add(where)
    digest = source_digest()
    tasks, cached = [], 0
    for seed in seeds:
        for name in names:
            key = _task_key(name, seed, quick, data_seed, digest)
            path = cache / f"{key}.json"
            recording = recordings / f"{name}-seed{seed}.rrd" if seed == seeds[0] else None
            if path.exists():
                cached += 1
                continue
            tasks.append({"name": name, "seed": int(seed), "quick": bool(quick), "data_seed": int(data_seed),
                          "data_dir": str(data_dir), "cache": str(path),
                          "recording": str(recording) if recording else ""})
    collect_s = time.perf_counter() - started
    _execute(tasks, workers, address, progress)
    files = {(name, seed): cache / f"{_task_key(name, seed, quick, data_seed, digest)}.json"
             for seed in seeds for name in names}
    results = {key: json.loads(path.read_text()) for key, path in files.items()}
    rows = [_row(claim, results, seeds) for claim in claims]
    return {"rows": rows, "seeds": list(seeds), "papers": list(papers), "quick": bool(quick),
            "runs": {name: {"scenario": RUNS[name].scenario, "sets": RUNS[name].overrides(quick),
                            "results_file": str(files[(name, seeds[0])])} for name in names},
            "tasks_run": len(tasks), "tasks_cached": cached, "wall_time_s": time.perf_counter() - started,
            "made": {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": machine_line(),
                     "wall_time_s": time.perf_counter() - started, "datasets_s": collect_s, "workers": workers,
                     "address": address},
            "table": _table(rows, seeds, quick)}


def _protocol(claim: Claim, results: dict, seed: int) -> str:
    parts = []
    for name in claim.runs:
        r = results[(name, seed)]
        sets = RUNS[name].sets
        parts.append(f"{RUNS[name].scenario}" + (f" {' '.join(sets)}" if sets else "")
                     + (" --quick" if r.get("quick") else ""))
    return "; ".join(dict.fromkeys(parts))


def _row(claim: Claim, results: dict, seeds: Sequence[int]) -> dict:
    values = [claim.measure({name: results[(name, seed)] for name in claim.runs}) for seed in seeds]
    alt = None
    if claim.alternative is not None:
        label, alt_runs = claim.alternative
        mapping = dict(zip(claim.runs, alt_runs)) if len(alt_runs) == len(claim.runs) else {}
        alt = [claim.measure({name: results[(mapping.get(name, name), seed)] for name in claim.runs})
               for seed in seeds]
    mean, std = _mean_std(values)
    ref = REFERENCES[claim.reference]
    out = {"key": claim.key, "paper": claim.paper, "claim": claim.claim, "reference": ref.text,
           "paper_figure": ref.cite(), "values": values, "mean": mean, "std": std, "unit": claim.unit,
           "criterion": claim.criterion, "protocol": _protocol(claim, results, seeds[0]),
           "verdict": verdict(claim, values, alt)}
    if alt is not None:
        out["option"] = {"name": claim.alternative[0], "values": alt, "mean": _mean_std(alt)[0],
                         "std": _mean_std(alt)[1]}
    return out


def _fmt(mean: float, std: float, unit: str) -> str:
    if not math.isfinite(mean):
        return "n/a"
    return f"{mean:.3g} +- {std:.2g}" + (f" {unit}" if unit else "")


def _table(rows: list[dict], seeds: Sequence[int], quick: bool) -> dict:
    return {"title": f"testbed reproduce: {len(rows)} claims over seeds {', '.join(map(str, seeds))}"
                     + (" (--quick sizes)" if quick else ""),
            "columns": ["paper", "claim", "paper's figure", "simulation", "criterion", "verdict"],
            "rows": [[r["paper"], r["claim"], r["paper_figure"], _fmt(r["mean"], r["std"], r["unit"]), r["criterion"],
                      r["verdict"]] for r in rows]}


# -- the report ---------------------------------------------------------------------------------------

def machine_line() -> str:
    """The machine a scorecard was made on: cores and CPU model (Linux ``/proc/cpuinfo``)."""
    model = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
                 if line.startswith("model name")]
        model = names[0] if names else model
    return f"{os.cpu_count()} cores, {model}, Python {platform.python_version()}"


def write_report(card: dict, out_dir: Path, *, command: str = "", doc: Path | None = None) -> Path:
    """``REPORT.md`` (when, where and how it was made, the table, each row's protocol, one figure per
    paper) and ``scorecard.json`` in ``out_dir``; with ``doc``, the same report as ``doc`` with its
    figures in a folder beside it (``docs/REPRODUCTION.md`` and ``docs/reproduction/``)."""
    out_dir = Path(out_dir)
    figures = _figures(card, out_dir)
    made = card.get("made", {})
    lines = [f"# {card['table']['title']}", "",
             f"Made {made.get('date', '?')} on {made.get('machine', '?')}, in {made.get('wall_time_s', 0.0):.0f} s of "
             f"wall time ({made.get('datasets_s', 0.0):.0f} s of it making or checking the datasets; "
             f"{card['tasks_run']} runs made, {card['tasks_cached']} read from the cache)"
             + (f", by `{command}`" if command else "") + ".", "",
             "| paper | claim | paper's figure | simulation (mean +- std) | criterion | verdict |",
             "|---|---|---|---|---|---|"]
    for r in card["rows"]:
        lines.append(f"| {r['paper']} | {r['claim']} | {r['paper_figure']} | {_fmt(r['mean'], r['std'], r['unit'])} "
                     f"| {r['criterion']} | **{r['verdict']}** |")
    lines += ["", "## Protocols", ""]
    lines += [f"- `{r['key']}`: {r['protocol']}" + (f"; option: {r['option']['name']} gives "
                                                     f"{_fmt(r['option']['mean'], r['option']['std'], r['unit'])}"
                                                     if "option" in r else "") for r in card["rows"]]
    figure_lines = ["", "## Figures", ""] if figures else []
    atomic_write(out_dir / "scorecard.json", lambda fh: fh.write((json.dumps(to_jsonable(card), indent=2) + "\n")
                                                                   .encode("utf-8")))
    text = "\n".join(lines + figure_lines + [f"![{name}]({path.name})" for name, path in figures.items()]) + "\n"
    report = atomic_write(out_dir / "REPORT.md", lambda fh: fh.write(text.encode("utf-8")))
    if doc is not None:
        doc = Path(doc)
        folder = doc.parent / doc.stem.lower()
        folder.mkdir(parents=True, exist_ok=True)
        for path in figures.values():
            shutil.copyfile(path, folder / path.name)
        text = "\n".join(lines + figure_lines + [f"![{name}]({folder.name}/{path.name})"
                                                  for name, path in figures.items()]) + "\n"
        atomic_write(doc, lambda fh: fh.write(text.encode("utf-8")))
    return report


def _figures(card: dict, out_dir: Path) -> dict[str, Path]:
    """One figure per paper, drawn from the first seed's cached results (matplotlib, no display)."""
    import matplotlib  # heavy, and only for the report

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def load(name: str) -> dict | None:
        path = card["runs"].get(name, {}).get("results_file")
        return json.loads(Path(path).read_text()) if path and Path(path).exists() else None

    out: dict[str, Path] = {}
    drawers = {"003": (("identify",), _draw_003), "000": (("recognize_objects10",), _draw_000),
               "001": (("match_book",), _draw_001), "002": (("forward", "imitate"), _draw_002)}
    for paper, (names, draw) in drawers.items():
        if paper not in card["papers"]:
            continue
        results = [load(name) for name in names]
        if any(r is None for r in results):
            continue
        fig = draw(plt, *results)
        path = out_dir / f"paper{paper}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        out[f"paper {paper}"] = path
    return out


def _draw_003(plt, r: dict):
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    sizes = [int(n) for n in r["train_sizes"]]
    for method, by_input in r["nmse"].items():
        axes[0].loglog(sizes, [by_input["P"][str(n)] for n in sizes], marker="o", label=method)
    axes[0].set(title="NMSE vs training size, input P (Fig. 1.3)", xlabel="training samples", ylabel="NMSE")
    axes[0].legend(fontsize=7)
    for k, (inputs, sub) in enumerate(r["subsampling"].items()):
        ns = sorted(sub["random"], key=int)
        colour = f"C{k}"
        axes[1].loglog([int(n) for n in ns], [sub["random"][n] for n in ns], "--", marker="s", color=colour,
                       label=f"random {inputs}")
        axes[1].loglog([int(n) for n in ns], [sub["euclidean"][n] for n in ns], marker="o", color=colour,
                       label=f"Euclidean {inputs}")
    axes[1].set(title="LS-SVM: random vs Euclidean subsampling (Fig. 1.7)", xlabel="training samples")
    axes[1].legend(fontsize=7)
    return fig


def _draw_000(plt, r: dict):
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, res in r["learners"].items():
        aer = res.get("aer_curve")
        if isinstance(aer, dict) and aer.get("aer"):
            axes[0].plot(aer["n_samples"], aer["aer"], label=name)
        acc = res.get("test_accuracy")
        if acc:
            axes[1].plot(range(1, len(acc) + 1), acc, marker=".", label=name)
    axes[0].set(title="average online error rate vs samples (Fig. 5a)", xlabel="training samples", ylabel="AER")
    axes[1].set(title="test accuracy vs epochs (Fig. 7a)", xlabel="epoch", ylabel="accuracy")
    axes[0].legend(fontsize=7)
    return fig


def _draw_001(plt, r: dict):
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for method, belief in r["result"].get("belief_over_rounds", {}).items():
        ax.plot(range(1, len(belief) + 1), [row[0] for row in belief], label=method)
    ax.set(title=f"p({r['result']['object']}) over rounds (Fig. 5)", xlabel="round", ylabel="probability")
    ax.legend(fontsize=7)
    return fig


def _draw_002(plt, r: dict, imitation: dict):
    fig, (ax, ax11) = plt.subplots(1, 2, figsize=(13, 3.8), gridspec_kw={"width_ratios": [3, 2]})
    for mod, err in imitation.get("error_over_time", {}).items():
        if err:
            ax11.plot(err["mean"], label=mod)
    ax11.set(title="imitation: tracking error per modality (Fig. 11)", xlabel="reference point", ylabel="error")
    ax11.legend(fontsize=7)
    rows = list(r["rmse_train"])
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["rmse_train"][k] for k in rows], 0.4, label="training")
    ax.bar(x + 0.2, [r["rmse_test"][k] for k in rows], 0.4, label="test")
    ax.set_xticks(x, rows, rotation=70, fontsize=7)
    ax.set(title="RMSE of the models and ensembles (Fig. 9)", ylabel="RMSE")
    ax.legend(fontsize=7)
    return fig


# -- the command line ------------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``testbed reproduce`` flags."""
    parser.add_argument("--quick", action="store_true", help="quick sizes (and 2 seeds unless --seeds is given)")
    parser.add_argument("--papers", default=",".join(PAPERS), help="papers to score, e.g. 000,003 (default all)")
    parser.add_argument("--seeds", default=None, help="seeds, e.g. 0-4 (default 0-4; 0-1 with --quick)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="run on N local processes instead of a local Ray cluster")
    parser.add_argument("--address", default=None, metavar="RAY_ADDRESS", help="address of a running Ray cluster")
    parser.add_argument("--out", type=Path, default=Path("runs/reproduce"),
                        help="folder of the report, scorecard, cache and recordings (default runs/reproduce)")
    parser.add_argument("--data-seed", type=int, default=0, help="seed of the grasp datasets (default 0)")
    parser.add_argument("--doc", type=Path, default=None, metavar="PATH",
                        help="also write the report as PATH (e.g. docs/REPRODUCTION.md), its figures beside it")
    parser.add_argument("--no-progress", action="store_true", help="hide progress bars")


def run_cli(args: argparse.Namespace) -> int:
    papers = split_list(args.papers, what="--papers")
    unknown = [p for p in papers if p not in PAPERS]
    if unknown or not papers:
        raise ConfigError(f"--papers {args.papers}: valid papers are {', '.join(PAPERS)}")
    seeds = parse_seeds(args.seeds if args.seeds is not None else ("0-1" if args.quick else "0-4"))
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise ConfigError(f"--workers {args.workers}: give a whole number from 1 to {MAX_WORKERS}")
    if args.workers is not None and args.address:
        raise ConfigError("give --workers or --address, not both")
    check_output_dir(args.out, "--out")
    card = run_scorecard(args.out, papers=papers, seeds=seeds, quick=args.quick, workers=args.workers,
                         address=args.address, data_seed=args.data_seed,
                         progress=_progress_factory(not args.no_progress))
    command = " ".join(["testbed reproduce"] + (["--quick"] if args.quick else []) + ["--papers", ",".join(papers),
                        "--seeds", ",".join(map(str, seeds))]
                       + (["--workers", str(args.workers)] if args.workers is not None else [])
                       + (["--address", args.address] if args.address else []))
    report = write_report(card, args.out, command=command, doc=args.doc)
    print(format_table(card["table"]))
    counts = {v: sum(r["verdict"].startswith(v) for r in card["rows"])
              for v in ("reproduced", "not reproduced")}
    print(f"{counts['reproduced']} reproduced (some only under an option), {counts['not reproduced']} not; "
          f"{card['tasks_run']} runs made, {card['tasks_cached']} read from the cache in {args.out / 'cache'}; "
          f"report: {report}")
    return 0
