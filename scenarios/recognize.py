"""``testbed recognize DATASET``: online multi-kernel fusion of tactile and depth cues (paper 000).

Every learner sees the same stream of grasp frames (``objects10``: raw taxels + two depth
gradient-orientation histograms + two RGB hue histograms, whole frame and 3 x 1 decomposition, five
kernels; ``bottles5``: one tactile cue per finger, three kernels). Whole grasp sequences are split per
class, about 65 % for training and the rest for test, as the paper does. The training grasps are
streamed in a seeded interleaved order (``order="interleaved"``, each grasp's frames together and in
time order; ``learners.evaluation.stream_order``), so classes alternate as a robot meets them;
``--set order=class_major`` streams them class by class, where every multi-kernel learner ends with
an AER of about (classes / N). Each tactile frame comes with the image cues of the newest camera
frame taken by then (``image_frames="newest"``: the hand closing around the object, as a robot sees
it during the grasp); ``--set image_frames=episode`` gives every frame of a grasp its first camera
frame instead, a cue that never changes within a grasp. For each learner:

- the average online error rate (AER) against the number of samples, by progressive validation on
  the first pass (predict, score, then learn);
- test accuracy after each of 20 epochs (passes over the training stream in its order);
- total training time for the 20 epochs and mean update / prediction time per sample;
- the learned kernel weights where the learner has them.

Learners: ``OM-ELM`` (section 3.4), ``OM-2``, ``OMCL``, ``OMKC(S,D)`` and an ``OS-ELM`` ensemble
(eq. 17). The dataset is collected first when it is not on disk and reused when it is.
"""

from __future__ import annotations

import time

import numpy as np

from agents.cues import recognition_cues, uses_images
from agents.datasets import ensure
from common.errors import ConfigError
from common.keyvalue import split_list
from learners.evaluation import accuracy, epoch_accuracy, progressive_validation, stratified_split, stream_order
from learners.kernels import ExpChi2Kernel, RBFKernel, median_gamma
from learners.om2 import OM2
from learners.om_elm import OMELM
from learners.omcl import OMCL
from learners.omkc import OMKC
from learners.oselm import OSELMEnsemble
from sim.recorder import blueprint_for

from .base import RunContext
from .collect import dataset_dir
from .parallel import parallel_map

LEARNERS = ("OM-ELM", "OM-2", "OMCL", "OMKC(S,D)", "OS-ELM")
HISTOGRAM_CUES = ("depth_grad", "rgb_hue")  # exponential chi-square kernels; everything else RBF


def default_config() -> dict:
    return {
        "dataset": "objects10",
        "dataset_quick": False,
        "stream_overrides": [],   # --stream STREAM.FIELD=VALUE: the grasp episodes' sensor streams
        "learners": list(LEARNERS),
        "epochs": 20,
        "train_fraction": 0.65,
        "order": "interleaved",   # grasps streamed in a seeded random order; "class_major": class by class
        "frame_stride": 1,        # keep every k-th tactile frame of a grasp (1: all, as the paper)
        "image_frames": "newest",  # image cues of the newest camera frame; "episode": the grasp's first frame
        "p": None,                # OM-ELM sparsity parameter; None: 2 ln F / (2 ln F - 1)
        "p_sweep": [1.2, 1.5, 1.8, 2.0],   # extra OM-ELM runs (AER and accuracy) over p
        "tactile_only": True,     # also run OM-ELM on the tactile cue alone (does fusion help?)
        "om_elm_hidden": 1000,    # L: at 300 the switch came before the update set covered the bottles' grasps
                                  # (bottles5: AER 0.32); 2000 covers more but costs 4x per update
        "om_elm_hidden_layer": "nystroem",  # or "random": neurons that keep grasps unlike S learnable (blurrier)
        "oselm_hidden": 2000,     # L = 2000 in the paper (section 4.2)
        "curve_points": 400,      # AER curve points kept in the JSON
    }


def quick_config() -> dict:
    return {"dataset_quick": True, "epochs": 3, "frame_stride": 4, "p_sweep": [], "om_elm_hidden": 100,
            "oselm_hidden": 200}


def add_arguments(parser) -> None:
    parser.add_argument("dataset", nargs="?", choices=["objects10", "bottles5"], default=None,
                        help="dataset (default objects10); collected first when not on disk")
    parser.add_argument("--learners", default=None, help="comma-separated subset of " + ",".join(LEARNERS))
    parser.add_argument("--p", type=float, default=None, help="OM-ELM sparsity parameter p")


def config_from_args(config: dict, args) -> dict:
    if getattr(args, "dataset", None):
        config["dataset"] = args.dataset
    if getattr(args, "learners", None) is not None:
        config["learners"] = split_list(args.learners, what="--learners", error=ConfigError)
    if getattr(args, "p", None) is not None:
        config["p"] = args.p
    return config


def make_kernels(X: np.ndarray, cue_dims: list[int], cue_names: list[str], seed: int, n_calibration: int = 200):
    """One kernel per cue: exponential chi-square for histograms, RBF otherwise; width 1 / median distance
    over the first ``n_calibration`` training samples (what an online learner has seen early on)."""
    bounds = np.cumsum([0, *cue_dims])
    head = X[:n_calibration]
    kernels = []
    for j, name in enumerate(cue_names):
        cue = head[:, bounds[j]:bounds[j + 1]]
        if name.startswith(HISTOGRAM_CUES):
            kernels.append(ExpChi2Kernel(median_gamma(cue, "chi2", rng=seed)))
        else:
            kernels.append(RBFKernel(median_gamma(cue, "sqeuclidean", rng=seed)))
    return kernels


def make_learner(name: str, cue_dims, kernels, config: dict, seed: int, p: float | None = None):
    if name == "OM-ELM":
        return OMELM(cue_dims, kernels, C=10.0, n_hidden=config["om_elm_hidden"], p=p, seed=seed,
                     hidden_layer=config.get("om_elm_hidden_layer", "nystroem"))
    if name == "OM-2":
        return OM2(cue_dims, kernels, seed=seed)
    if name == "OMCL":
        return OMCL(cue_dims, kernels, eta=0.1, C=1.0, seed=seed)
    if name == "OMKC(S,D)":
        return OMKC(cue_dims, kernels, beta=0.8, delta=0.01, seed=seed)
    if name == "OS-ELM":
        return OSELMEnsemble(cue_dims, n_hidden=config["oselm_hidden"], C=100.0, n_initial=50, seed=seed)
    raise ValueError(f"unknown learner {name!r}; valid: {', '.join(LEARNERS)}")


def _thin(curve: list, points: int) -> tuple[list, list]:
    n = len(curve)
    idx = np.unique(np.linspace(0, n - 1, min(points, n)).astype(int)) if n else np.zeros(0, int)
    return (idx + 1).tolist(), [float(curve[i]) for i in idx]


def _evaluate(learner, Xtr, ytr, Xte, yte, epochs: int, rng, progress, desc: str) -> dict:
    t0 = time.perf_counter()
    pv = progressive_validation(learner, Xtr, ytr, progress=progress, desc=desc)
    acc = [accuracy(learner, Xte, yte)]
    train_s = pv["train_time_s"]
    if epochs > 1:
        rest = epoch_accuracy(learner, Xtr, ytr, Xte, yte, epochs=epochs - 1, rng=rng)
        acc += list(rest["test_accuracy"])
        train_s += rest["train_time_s"]
    return {"pv": pv, "test_accuracy": acc, "train_time_s": train_s, "wall_s": time.perf_counter() - t0}


def _evaluation_task(shared: tuple, task: tuple) -> dict:
    """One learner's evaluation (a pool task): ``(name, p, tactile_only)``."""
    Xtr, ytr, Xte, yte, cue_dims, kernels, tactile_kernels, config, seed, rng = shared
    name, p, tactile = task
    if tactile:
        d0 = cue_dims[0]
        Xtr, Xte, cue_dims, kernels = Xtr[:, :d0], Xte[:, :d0], [d0], tactile_kernels
    learner = make_learner(name, cue_dims, kernels, config, seed, p=p)
    out = _evaluate(learner, Xtr, ytr, Xte, yte, config["epochs"], rng, None, name)
    out["kernel_weights"] = getattr(learner, "kernel_weights_", None)
    return out


def run(config: dict, ctx: RunContext) -> dict:
    unknown = sorted(set(config["learners"]) - set(LEARNERS))
    if unknown:
        raise ValueError(f"unknown learners {unknown}; valid: {', '.join(LEARNERS)}")
    name = config["dataset"]
    streams = list(config["stream_overrides"])
    dataset = ensure(name, dataset_dir(ctx.data_dir, name, config["dataset_quick"], streams),
                     quick=config["dataset_quick"], streams=streams,
                     seed=ctx.data_seed, progress=ctx.progress,
                     camera_frame="newest" if config["image_frames"] == "newest" else 0)
    X, y, cue_dims, cue_names, seq = recognition_cues(dataset, name, image_frames=config["image_frames"])
    if config["frame_stride"] > 1:
        keep = np.concatenate([np.nonzero(seq == s)[0][::config["frame_stride"]] for s in np.unique(seq)])
        keep.sort()
        X, y, seq = X[keep], y[keep], seq[keep]
    rng_split, rng_learn = ctx.rng.spawn(2)
    train_idx, test_idx = stratified_split(y, config["train_fraction"], rng=rng_split, groups=seq)
    train_idx = stream_order(train_idx, seq, config["order"], rng=rng_split)
    Xtr, ytr, Xte, yte = X[train_idx], y[train_idx], X[test_idx], y[test_idx]
    seed = int(rng_learn.integers(2**31))
    kernels = make_kernels(Xtr, cue_dims, cue_names, seed)
    rec = ctx.recorder
    results: dict = {}
    # every evaluation is independent (the passes are chronological: rng_learn is not drawn from), so
    # they run in the process pool, in this order: the learners, OM-ELM on tactile alone, the p sweep
    tactile = config["tactile_only"] and "OM-ELM" in config["learners"] and len(cue_dims) > 1 and name == "objects10"
    tk = make_kernels(Xtr[:, :cue_dims[0]], [cue_dims[0]], cue_names[:1], seed) if tactile else None
    tasks = ([(n, config["p"], False) for n in config["learners"]]
             + ([("OM-ELM", config["p"], True)] if tactile else [])
             + [("OM-ELM", p, False) for p in (config["p_sweep"] if "OM-ELM" in config["learners"] else [])])
    outs = parallel_map(_evaluation_task, tasks, getattr(ctx, "workers", 1), progress=ctx.progress, desc="learners",
                        shared=(Xtr, ytr, Xte, yte, cue_dims, kernels, tk, config, seed, rng_learn))
    for learner_name, out in zip(config["learners"], outs):
        weights = out["kernel_weights"]
        x, aer = _thin(out["pv"]["aer"], config["curve_points"])
        results[learner_name] = {
            "final_aer": out["pv"]["final_aer"], "aer_curve": {"n_samples": x, "aer": aer},
            "test_accuracy": out["test_accuracy"], "final_test_accuracy": out["test_accuracy"][-1],
            "train_time_s": out["train_time_s"], "update_ms": 1e3 * out["pv"]["mean_update_time_s"],
            "predict_ms": 1e3 * out["pv"]["mean_predict_time_s"],
            "fused_predict_learn": out["pv"]["fused_predict_learn"],
            "kernel_weights": None if weights is None else np.asarray(weights).tolist()}
        if rec.enabled:
            _record_learner(rec, learner_name, out, ytr)
    if rec.enabled:
        first = config["learners"][0].lower().replace("(", "").replace(")", "").replace(",", "_")
        rec.send_blueprint(blueprint_for(
            plots=[{"name": "Fig. 5 AER vs samples", "paths": ["metrics/aer"]},
                   {"name": "Fig. 7 test accuracy per epoch (x: samples at each epoch's end; timeline epoch)",
                    "paths": ["metrics/test_accuracy"]},
                   {"name": f"{config['learners'][0]}: fused prediction vs true class",
                    "paths": [f"learners/{first}"]}],
            images=(), world=None, timeline="samples"))
    extra_runs: dict = {}
    rest = outs[len(config["learners"]):]
    if tactile:
        out = rest.pop(0)
        extra_runs["OM-ELM tactile only"] = {"final_aer": out["pv"]["final_aer"],
                                             "final_test_accuracy": out["test_accuracy"][-1]}
    p_sweep = {}
    for (_, p, _), out in zip(tasks[len(tasks) - len(rest):], rest):
        p_sweep[str(p)] = {"final_aer": out["pv"]["final_aer"], "final_test_accuracy": out["test_accuracy"][-1]}
    rows = [[n, r["final_aer"], r["final_test_accuracy"], r["train_time_s"], r["update_ms"], r["predict_ms"],
             "-" if r["kernel_weights"] is None else " ".join(f"{w:.2f}" for w in r["kernel_weights"])]
            for n, r in results.items()]
    table = {"title": f"{name}: {len(Xtr)} training / {len(Xte)} test frames, {len(cue_dims)} cues "
                      f"({', '.join(cue_names)}), {config['epochs']} epochs",
             "columns": ["learner", "final_AER", "test_acc", f"train_s_{config['epochs']}ep", "update_ms",
                         "predict_ms", "kernel_weights"], "rows": rows}
    extra = []
    if extra_runs or p_sweep:
        extra.append({"title": "OM-ELM variants", "columns": ["run", "final_AER", "test_acc"],
                      "rows": [[k, v["final_aer"], v["final_test_accuracy"]] for k, v in extra_runs.items()]
                      + [[f"p = {k}", v["final_aer"], v["final_test_accuracy"]] for k, v in p_sweep.items()]})
    frames = {"newest": "the newest camera frame at each tactile frame", "episode": "one camera frame per grasp"}
    image_note = f"image cues: {frames[config['image_frames']]}" if uses_images(cue_names) else None
    return {"dataset": name, "cues": {"names": cue_names, "dims": cue_dims, "image_frames": config["image_frames"]},
            "n_train": int(len(Xtr)), "n_test": int(len(Xte)), "learners": results,
            "tactile_only": extra_runs, "p_sweep": p_sweep, "table": table, "extra_tables": extra,
            "notes": ([image_note] if image_note else []) + _notes(results, extra_runs, p_sweep, name)}


def _record_learner(rec, name: str, out: dict, y_train) -> None:
    base = f"learners/{name.lower().replace('(', '').replace(')', '').replace(',', '_')}"
    preds = out["pv"]["predictions"]
    aer = np.asarray(out["pv"]["aer"], dtype=float)
    n = np.arange(1, len(aer) + 1)  # training samples seen
    rec.log_series(f"metrics/aer/{base.rsplit('/', 1)[-1]}", n, aer, names=[f"{name} AER"], timeline="samples")
    pred = np.array([float(p) if p is not None else -1.0 for p in preds])
    rec.log_series(f"{base}/prediction", n, np.column_stack([pred, np.asarray(y_train[:len(n)], dtype=float)]),
                   names=[f"{name} prediction", "true class"], timeline="samples")
    # per-epoch accuracy also on the samples timeline (epoch e ends after e passes), so it draws with the rest
    ep = np.arange(1, len(out["test_accuracy"]) + 1)
    rec.log_series(f"metrics/test_accuracy/{base.rsplit('/', 1)[-1]}", ep * len(aer), out["test_accuracy"],
                   names=[f"{name} test accuracy"], timeline="samples", also={"epoch": ep})


def _notes(results: dict, extra: dict, p_sweep: dict, dataset: str) -> list[str]:
    notes = []
    acc = {n: r["final_test_accuracy"] for n, r in results.items()}
    if "OM-ELM" in acc and "OM-2" in acc:
        notes.append(f"OM-ELM test accuracy {acc['OM-ELM']:.3f} vs OM-2 {acc['OM-2']:.3f} "
                     "(paper: about as accurate as OM-2)")
    for other in ("OMKC(S,D)", "OS-ELM"):
        if "OM-ELM" in acc and other in acc:
            verdict = "better than" if acc["OM-ELM"] > acc[other] else "not better than"
            notes.append(f"OM-ELM {verdict} {other} ({acc['OM-ELM']:.3f} vs {acc[other]:.3f}; paper: better)")
    if "OM-ELM tactile only" in extra and "OM-ELM" in acc:
        t = extra["OM-ELM tactile only"]["final_test_accuracy"]
        notes.append(f"fusion of tactile and depth/RGB: OM-ELM {acc['OM-ELM']:.3f} vs tactile alone {t:.3f} "
                     "(paper: fusion better)")
    fused = [n for n, r in results.items() if r.get("fused_predict_learn")]
    if fused:
        notes.append(f"{', '.join(fused)} learned in blocks of samples (learn_predict_many: the predictions and "
                     "state of predict_one then learn_one, sample by sample, computed with matrix-matrix "
                     "products): train_s and update_ms include its predictions before learning, predict_ms is 0")
    times = {n: r["train_time_s"] for n, r in results.items()}
    if len(times) > 1:
        cheapest = min(times, key=times.get)
        notes.append(f"cheapest training: {cheapest} ({times[cheapest]:.2f} s; paper: OM-ELM)")
    if p_sweep:
        best = max(p_sweep, key=lambda k: p_sweep[k]["final_test_accuracy"])
        notes.append(f"OM-ELM best p on test accuracy: {best} (paper: larger p, 1.8-2, preferred)")
    if dataset == "bottles5":
        notes.append("bottles5 in simulation: full bottles load the grip through grip-load coupling, so the "
                     "tactile sums separate empty from full more clearly than the paper's real bottles (73 %)")
    return notes
