"""``testbed recognize DATASET``: online multi-kernel fusion of tactile and depth cues (paper 000).

Every learner sees the same stream of grasp frames (``objects10``: raw taxels + two depth
gradient-orientation histograms + two hue histograms of the jet-coded depth image, whole frame and 3 x 1
decomposition, five kernels, paper 000's; ``--cues objects10_rgb`` takes the hue of the RGB frame instead,
a cue paper 000 does not have; ``bottles5``: one tactile cue per finger, three kernels). RBF kernels on
tactile cues, exponential chi-square on histograms, each width 1 / the median distance over the first 200
training samples (in the JSON, ``kernel_widths``). About 65 % of each class goes to training, the rest to
test, under each split of ``splits`` (default: ``frame`` beside ``instance``): ``frame`` is paper 000's
(Table 1 counts frames, so frames of one grasp fall on both sides and the test measures recall of seen
grasps), ``grasp`` holds out whole grasps, ``instance`` whole object instances. The training grasps are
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

from agents.cues import CUE_SETS, NOT_IN_PAPER_000, recognition_cues, uses_images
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
from .papers import RECOGNITION_TEST_ACCURACY
from .parallel import parallel_map

LEARNERS = ("OM-ELM", "OM-2", "OMCL", "OMKC(S,D)", "OS-ELM")
HISTOGRAM_CUES = ("depth_grad", "depth_hue", "rgb_hue")  # exponential chi-square kernels; everything else RBF
SPLITS = ("frame", "grasp", "instance")
CUE_SET_CHOICES = ("default", *CUE_SETS)
#: paper 000's test accuracies after 20 epochs, where its text gives them (BDH-5: Fig. 7(d), OM-ELM 73.19 %;
#: BDH-KDC-10's Fig. 7(a) is given as a curve only: OM-ELM and OM-2 close, OM-2 slightly ahead from the third pass)
PAPER = RECOGNITION_TEST_ACCURACY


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
        "splits": ["frame", "instance"],  # paper 000's frame split beside unseen instances ("grasp": unseen grasps)
        "cue_set": "default",     # agents.cues.CUE_SETS: default = paper 000's (objects10: tactile + 4 depth cues)
        "single_cues": True,      # also run OM-ELM on each cue alone (does fusion help?)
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
    parser.add_argument("--split", choices=SPLITS, default=None,
                        help="one split only: frame (paper 000's: frames of a grasp on both sides), grasp (unseen "
                             "grasps), instance (unseen objects); default: frame beside instance")
    parser.add_argument("--cues", default=None, choices=["default", *CUE_SETS],
                        help="cue set (objects10_rgb: hue of the RGB frame, not in paper 000)")


def config_from_args(config: dict, args) -> dict:
    if getattr(args, "dataset", None):
        config["dataset"] = args.dataset
    if getattr(args, "learners", None) is not None:
        config["learners"] = split_list(args.learners, what="--learners", error=ConfigError)
    if getattr(args, "p", None) is not None:
        config["p"] = args.p
    if getattr(args, "split", None):
        config["splits"] = [args.split]
    if getattr(args, "cues", None):
        config["cue_set"] = args.cues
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
    """One learner's evaluation (a pool task): ``(name, p, cue)``, ``cue`` the index of the one cue it sees
    (its kernel as in the fusion) or ``None`` for all."""
    Xtr, ytr, Xte, yte, cue_dims, kernels, config, seed, rng = shared
    name, p, cue = task
    if cue is not None:
        bounds = np.cumsum([0, *cue_dims])
        cols = slice(bounds[cue], bounds[cue + 1])
        Xtr, Xte, cue_dims, kernels = Xtr[:, cols], Xte[:, cols], [cue_dims[cue]], [kernels[cue]]
    learner = make_learner(name, cue_dims, kernels, config, seed, p=p)
    out = _evaluate(learner, Xtr, ytr, Xte, yte, config["epochs"], rng, None, name)
    out["kernel_weights"] = getattr(learner, "kernel_weights_", None)
    return out


def _split(split: str, y: np.ndarray, seq: np.ndarray, instance: np.ndarray, fraction: float, rng):
    """Train and test indices of one split: ``frame`` (paper 000: a share of each class's frames, so frames
    of one grasp fall on both sides), ``grasp`` (whole grasps held out) or ``instance`` (whole physical
    objects held out: every test grasp is of an object never touched in training). A physical object whose
    grasps carry several labels (a bottle grasped empty and full) is held out whole: ``fraction`` of the
    objects, drawn at random, go to training."""
    if split == "instance" and any(len(np.unique(y[instance == i])) > 1 for i in np.unique(instance)):
        objects = np.unique(instance)
        perm = rng.permutation(len(objects))
        n_train = min(max(int(round(fraction * len(objects))), 1), len(objects) - 1)
        train_objects = objects[perm[:n_train]]
        in_train = np.isin(instance, train_objects)
        return np.flatnonzero(in_train), np.flatnonzero(~in_train)
    groups = {"frame": None, "grasp": seq, "instance": instance}[split]
    return stratified_split(y, fraction, rng=rng, groups=groups)


def _run_split(split: str, data: tuple, config: dict, ctx: RunContext, rng_split, rng_learn, primary: bool) -> dict:
    """Every evaluation of one split: the learners, OM-ELM on each cue alone, and (primary split) the p sweep."""
    X, y, seq, instance, cue_dims, cue_names = data
    train_idx, test_idx = _split(split, y, seq, instance, config["train_fraction"], rng_split)
    train_idx = stream_order(train_idx, seq, config["order"], rng=rng_split)
    Xtr, ytr, Xte, yte = X[train_idx], y[train_idx], X[test_idx], y[test_idx]
    seed = int(rng_learn.integers(2**31))
    kernels = make_kernels(Xtr, cue_dims, cue_names, seed)
    # every evaluation is independent (the passes are chronological: rng_learn is not drawn from), so
    # they run in the process pool, in this order: the learners, OM-ELM on each cue alone, the p sweep
    singles = config["single_cues"] and "OM-ELM" in config["learners"] and len(cue_dims) > 1
    tasks = ([(n, config["p"], None) for n in config["learners"]]
             + ([("OM-ELM", config["p"], j) for j in range(len(cue_dims))] if singles else [])
             + [("OM-ELM", p, None) for p in (config["p_sweep"] if primary and "OM-ELM" in config["learners"]
                                               else [])])
    outs = parallel_map(_evaluation_task, tasks, getattr(ctx, "workers", 1), progress=ctx.progress,
                        desc=f"learners ({split} split)",
                        shared=(Xtr, ytr, Xte, yte, cue_dims, kernels, config, seed, rng_learn))
    results: dict = {}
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
    rest = outs[len(config["learners"]):]
    single = {}
    if singles:
        for cue in cue_names:
            out = rest.pop(0)
            single[cue] = {"final_aer": out["pv"]["final_aer"], "final_test_accuracy": out["test_accuracy"][-1]}
    p_sweep = {}
    for (_, p, _), out in zip(tasks[len(tasks) - len(rest):], rest):
        p_sweep[str(p)] = {"final_aer": out["pv"]["final_aer"], "final_test_accuracy": out["test_accuracy"][-1]}
    widths = [{"cue": c, "kernel": type(k).__name__, "gamma": float(k.gamma)} for c, k in zip(cue_names, kernels)]
    return {"split": split, "n_train": int(len(Xtr)), "n_test": int(len(Xte)),
            "n_train_grasps": int(len(np.unique(seq[train_idx]))), "n_test_grasps": int(len(np.unique(seq[test_idx]))),
            "test_grasps_seen_in_training": int(len(np.intersect1d(seq[train_idx], seq[test_idx]))),
            "test_instances_seen_in_training": int(len(np.intersect1d(instance[train_idx], instance[test_idx]))),
            "learners": results, "single_cues": single, "p_sweep": p_sweep, "kernel_widths": widths,
            "_outs": outs, "_ytr": ytr}


def run(config: dict, ctx: RunContext) -> dict:
    unknown = sorted(set(config["learners"]) - set(LEARNERS))
    if unknown:
        raise ValueError(f"unknown learners {unknown}; valid: {', '.join(LEARNERS)}")
    name = config["dataset"]
    cue_set = name if config["cue_set"] == "default" else config["cue_set"]
    if cue_set not in CUE_SETS or (name == "bottles5") != cue_set.startswith("bottles5"):
        valid = [c for c in CUE_SETS if (name == "bottles5") == c.startswith("bottles5")]
        raise ConfigError(f"cue_set {cue_set!r} does not fit dataset {name}; valid: default, {', '.join(valid)}")
    streams = list(config["stream_overrides"])
    dataset = ensure(name, dataset_dir(ctx.data_dir, name, config["dataset_quick"], streams),
                     quick=config["dataset_quick"], streams=streams,
                     seed=ctx.data_seed, progress=ctx.progress,
                     camera_frame="newest" if config["image_frames"] == "newest" else 0)
    X, y, cue_dims, cue_names, seq = recognition_cues(dataset, cue_set, image_frames=config["image_frames"])
    instance = _physical_objects(dataset)[seq]
    if config["frame_stride"] > 1:
        keep = np.concatenate([np.nonzero(seq == s)[0][::config["frame_stride"]] for s in np.unique(seq)])
        keep.sort()
        X, y, seq, instance = X[keep], y[keep], seq[keep], instance[keep]
    rng_split, rng_learn = ctx.rng.spawn(2)
    splits = list(dict.fromkeys(config["splits"]))
    honest = [s for s in splits if s != "frame"]
    primary = honest[0] if honest else splits[0]
    data = (X, y, seq, instance, cue_dims, cue_names)
    by_split = {}
    for split, (r_split, r_learn) in zip(splits, zip(rng_split.spawn(len(splits)), rng_learn.spawn(len(splits)))):
        by_split[split] = _run_split(split, data, config, ctx, r_split, r_learn, split == primary)
    main_run = by_split[primary]
    rec = ctx.recorder
    if rec.enabled:
        for learner_name, out in zip(config["learners"], main_run["_outs"]):
            _record_learner(rec, learner_name, out, main_run["_ytr"])
        first = config["learners"][0].lower().replace("(", "").replace(")", "").replace(",", "_")
        rec.send_blueprint(blueprint_for(
            plots=[{"name": f"Fig. 5 AER vs samples ({primary} split)", "paths": ["metrics/aer"]},
                   {"name": "Fig. 7 test accuracy per epoch (x: samples at each epoch's end; timeline epoch)",
                    "paths": ["metrics/test_accuracy"]},
                   {"name": f"{config['learners'][0]}: fused prediction vs true class",
                    "paths": [f"learners/{first}"]}],
            images=(), world=None, timeline="samples"))
    for r in by_split.values():
        r.pop("_outs")
        r.pop("_ytr")
    results = main_run["learners"]
    tables = _tables(name, cue_set, cue_names, config, by_split, primary)
    frames = {"newest": "the newest camera frame at each tactile frame", "episode": "one camera frame per grasp"}
    notes = []
    if cue_set in NOT_IN_PAPER_000:
        notes.append(f"cue set {cue_set}: hue histograms of the RGB frame, not in paper 000 (its depth images "
                     "only); object colour is drawn per instance")
    if uses_images(cue_names):
        notes.append(f"image cues: {frames[config['image_frames']]}; depth hue histograms of the jet-coded "
                     "depth image")
    if "frame" in by_split:
        notes.append(_frame_leak_note(by_split["frame"]))
        if not PAPER.get(name):
            notes.append("paper 000 gives BDH-KDC-10's test accuracy as a curve only (Fig. 7(a): OM-ELM and OM-2 "
                         "close, OM-2 slightly ahead from the third pass), so paper_test_acc is empty")
    for split, r in by_split.items():
        notes += [f"[{split} split] {n}" for n in _notes(r["learners"], r["single_cues"], r["p_sweep"], name)]
    return {"dataset": name, "cue_set": cue_set, "not_in_paper_000": cue_set in NOT_IN_PAPER_000,
            "cues": {"names": cue_names, "dims": cue_dims, "image_frames": config["image_frames"]},
            "primary_split": primary, "splits": by_split,
            "n_train": main_run["n_train"], "n_test": main_run["n_test"], "learners": results,
            "single_cues": main_run["single_cues"], "p_sweep": main_run["p_sweep"],
            "kernel_widths": main_run["kernel_widths"], "paper": PAPER.get(name),
            "table": tables[0], "extra_tables": tables[1:], "notes": notes}


def _physical_objects(dataset) -> np.ndarray:
    """(episodes,) the physical object of each grasp: its instance, or for bottles5 the bottle (its empty and
    full versions are one shell, so holding out one version while training on the other is no unseen object)."""
    names = [str(n) for n in dataset.object_names]
    keys = [n.rsplit("_", 1)[0] if dataset.name == "bottles5" else n for n in names]
    key_id = {k: i for i, k in enumerate(dict.fromkeys(keys))}
    return np.array([key_id[keys[o]] for o in np.asarray(dataset.objects, dtype=np.int64)], dtype=np.int64)


def _frame_leak_note(r: dict) -> str:
    return (f"frame split (paper 000's, Table 1: about 65 % of each category's samples): "
            f"{r['test_grasps_seen_in_training']} of {r['n_test_grasps']} test grasps also have frames in training "
            "(neighbouring frames of one grasp are near copies), so its test accuracy measures recall of "
            "seen grasps, not recognition of new ones")


def _tables(name: str, cue_set: str, cue_names: list, config: dict, by_split: dict, primary: str) -> list[dict]:
    splits = list(by_split)
    paper = PAPER.get(name) or {}
    rows = []
    for learner in config["learners"]:
        row = [learner]
        for split in splits:
            r = by_split[split]["learners"][learner]
            row += [r["final_aer"], r["final_test_accuracy"]]
            if split == "frame":
                row.append(paper.get(learner, "-"))
        rows.append(row)
    single = by_split[splits[0]]["single_cues"]
    for cue in single:
        row = [f"OM-ELM {cue} alone"]
        for split in splits:
            r = by_split[split]["single_cues"][cue]
            row += [r["final_aer"], r["final_test_accuracy"]]
            if split == "frame":
                row.append("-")
        rows.append(row)
    columns = ["learner"]
    for split in splits:
        columns += [f"{split}_AER", f"{split}_test_acc"] + (["paper_test_acc"] if split == "frame" else [])
    sizes = ", ".join(f"{s}: {by_split[s]['n_train']} training / {by_split[s]['n_test']} test frames" for s in splits)
    label = " (not in paper 000)" if cue_set in NOT_IN_PAPER_000 else ""
    main_table = {"title": f"{name}: {len(cue_names)} cues{label} ({', '.join(cue_names)}), {config['epochs']} "
                           f"epochs; {sizes}", "columns": columns, "rows": rows}
    r = by_split[primary]
    detail = [[n, v["final_aer"], v["final_test_accuracy"], v["train_time_s"], v["update_ms"], v["predict_ms"],
               "-" if v["kernel_weights"] is None else " ".join(f"{w:.2f}" for w in v["kernel_weights"])]
              for n, v in r["learners"].items()]
    tables = [main_table,
              {"title": f"{primary} split: like Table 2 (time) with the learned kernel weights",
               "columns": ["learner", "final_AER", "test_acc", f"train_s_{config['epochs']}ep", "update_ms",
                           "predict_ms", "kernel_weights"], "rows": detail},
              {"title": "kernel widths from the training stream (1 / median distance over its first 200 samples)",
               "columns": ["split"] + [w["cue"] for w in r["kernel_widths"]],
               "rows": [[s] + [f"{w['kernel'][:-6]} {w['gamma']:.3g}" for w in by_split[s]["kernel_widths"]]
                        for s in splits]}]
    if r["p_sweep"]:
        tables.append({"title": f"OM-ELM over p ({primary} split)", "columns": ["p", "final_AER", "test_acc"],
                       "rows": [[k, v["final_aer"], v["final_test_accuracy"]] for k, v in r["p_sweep"].items()]})
    return tables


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
    if extra and "OM-ELM" in acc:
        best = max(extra, key=lambda c: extra[c]["final_test_accuracy"])
        b = extra[best]["final_test_accuracy"]
        verdict = "better than" if acc["OM-ELM"] > b else "not better than"
        notes.append(f"fusion: OM-ELM {acc['OM-ELM']:.3f}, {verdict} its best single cue ({best} {b:.3f}; "
                     "paper: fusion better)")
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
    if dataset == "bottles5" and "OM-ELM" in acc:
        notes.append(f"bottles5: OM-ELM {acc['OM-ELM']:.3f} (paper BDH-5, Fig. 7(d): 0.732)")
    return notes
