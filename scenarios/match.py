"""``testbed match``: Optimistic Exponential Weights over a grasp dictionary (paper 001).

The ``dictionary15`` dataset holds a 4 s stable grasp (1000 samples at 250 Hz) of 15 objects by
several simulated individuals who grip harder or softer. One individual is held out: its grasp of
``--object`` is the unknown, streamed in batches of M samples; the other individuals' grasps form
the dictionary. The belief p_t over objects comes from

- ``OEW`` (Algorithm 1, eq. 2) with the scale-invariant loss (eq. 1) from a prior p'_0 that is
  uniform, a user vector (``--prior FILE``: .npy/.json/.txt with one weight per object), or given
  by another modality (``--prior depth``: a logistic regression on the depth and RGB descriptors of
  the dictionary grasps, applied to the unknown grasp's camera frame);
- ``EW``: Exponential Weights with the same loss;
- offline baselines trained on the dictionary samples and applied to every unknown sample, turned
  into probabilities by the one-vs-rest vote of section III-B: ``L-SVM``, ``P-SVM`` (polynomial),
  ``G-SVM`` (Gaussian, kernel parameter searched over [0.001, 1000] on a held-out individual of the
  dictionary) and ``LR``.

``--all`` runs every object as the unknown once and reports identification accuracy, mean final
probability of the true object and time per method.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from agents.cues import dictionary_arrays
from agents.datasets import PADS, ensure
from common.errors import ConfigError
from common.keyvalue import split_list
from learners.evaluation import stream_order
from learners.oew import ExponentialWeights, OptimisticExponentialWeights
from learners.offline import (
    PAPER_GAMMA_RANGE,
    KernelSVM,
    LinearSVM,
    LogisticRegression,
    dictionary_samples,
    select_kernel_parameter,
)
from sim.recorder import blueprint_for

from .base import RunContext
from .collect import dataset_dir
from .papers import OEW_P_TRUE

ONLINE = ("OEW", "EW")
OFFLINE = ("L-SVM", "P-SVM", "G-SVM", "LR")
IMAGE_CUES = ("depth_grad", "depth_grad_3x1", "rgb_hue", "rgb_hue_3x1")
#: the paper's OEW probability of the true object, by (object, uniform prior?) (Tables I and II)
PAPER_OEW_P_TRUE = {key: f"{p:g} " + ("from a uniform prior, Table I" if key[0] == "book" else
                                       "from a uniform prior, Table II" if key[1] else
                                       "with a prior favouring it, Table II")
                    for key, p in OEW_P_TRUE.items()}


def default_config() -> dict:
    return {
        "dataset": "dictionary15",
        "dataset_quick": False,    # the tiny version of the dataset (fewer individuals)
        "stream_overrides": [],    # --stream STREAM.FIELD=VALUE: the grasp episodes' sensor streams
        "object": "book",          # the unknown (an object name of the dataset, or its index)
        "individual": -1,          # the held-out individual (-1: the last)
        "M": 20,                   # samples per round (the paper uses 10 and 20)
        "prior": "uniform",        # uniform | depth | path to a file of weights
        # taxels: the 96 taxel forces; pads: total force per pad (4 channels), which mostly reflects the
        # grasp controller's force targets rather than the object (measured: near-identical pad ratios)
        "channels": "taxels",
        "methods": list(ONLINE + OFFLINE),
        "all": False,
        # --all: the unknowns are run in a seeded random order ("interleaved") or by object index
        # ("class_major"); each run starts from its prior, so the order changes no figure, only the log
        "order": "interleaved",
        "offline": {"max_train": 1000, "gammas": list(np.logspace(np.log10(PAPER_GAMMA_RANGE[0]),
                                                                  np.log10(PAPER_GAMMA_RANGE[1]), 7)),
                    "degrees": [2, 3, 4]},
        "top_objects": 3,
    }


def quick_config() -> dict:
    return {"dataset_quick": True, "offline": {"max_train": 300, "gammas": [0.01, 1.0, 100.0], "degrees": [2, 3]}}


def add_arguments(parser) -> None:
    parser.add_argument("--object", default=None, help="the unknown object (name or index; default book)")
    parser.add_argument("--individual", type=int, default=None, help="held-out individual (default: the last)")
    parser.add_argument("--M", type=int, choices=[10, 20], default=None, help="samples per round")
    parser.add_argument("--prior", default=None, help="uniform, depth, or a file with one weight per object")
    parser.add_argument("--all", action="store_true", help="every object as the unknown once")
    parser.add_argument("--methods", default=None, help="comma-separated subset of " + ",".join(ONLINE + OFFLINE))


def config_from_args(config: dict, args) -> dict:
    for key in ("object", "individual", "M", "prior"):
        if getattr(args, key, None) is not None:
            config[key] = getattr(args, key)
    if getattr(args, "all", False):
        config["all"] = True
    if getattr(args, "methods", None) is not None:
        config["methods"] = split_list(args.methods, what="--methods", error=ConfigError)
    return config


def _object_index(names: list[str], value) -> int:
    if isinstance(value, int) or (isinstance(value, str) and value.lstrip("-").isdigit()):
        index = int(value)
        if not -len(names) <= index < len(names):
            raise ValueError(f"object index {index} out of range for {len(names)} objects")
        return index % len(names)
    if value not in names:
        raise ValueError(f"unknown object {value!r}; valid: {', '.join(names)}")
    return names.index(value)


def _load_prior(spec: str, arrays: dict, k_true: int, held: int, seed: int) -> tuple[np.ndarray, dict]:
    names = arrays["object_names"]
    K = len(names)
    if spec == "uniform":
        return np.full(K, 1.0 / K), {"source": "uniform"}
    if spec == "depth":
        cues = [c for c in IMAGE_CUES if c in arrays]
        if not cues:
            raise ValueError("--prior depth needs camera frames in the dataset; this one has none")
        feats = np.concatenate([arrays[c] for c in cues], axis=-1)          # (K, I, D)
        train = [i for i in range(feats.shape[1]) if i != held]
        X = feats[:, train].reshape(-1, feats.shape[-1])
        y = np.repeat(np.arange(K), len(train))
        model = LogisticRegression(C=10.0, seed=seed).fit(X, y)
        proba = model.predict_proba(feats[k_true, held][None, :])[0]
        return proba / proba.sum(), {"source": "depth", "cues": cues, "classifier": "multinomial logistic regression",
                                     "argmax": names[int(np.argmax(proba))]}
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"--prior {spec!r}: not 'uniform', 'depth' or an existing file")
    if path.suffix == ".npy":
        weights = np.load(path)
    elif path.suffix == ".json":
        loaded = json.loads(path.read_text())
        weights = np.array([loaded[n] for n in names]) if isinstance(loaded, dict) else np.asarray(loaded)
    else:
        weights = np.loadtxt(path)
    weights = np.asarray(weights, dtype=float).ravel()
    if weights.shape != (K,) or np.any(weights < 0) or not np.isfinite(weights).all() or weights.sum() <= 0:
        raise ValueError(f"--prior {path}: needs {K} non-negative finite weights (one per object: "
                         f"{', '.join(names)}), got shape {weights.shape}")
    return weights / weights.sum(), {"source": str(path)}


def _match_one(arrays: dict, k_true: int, held: int, config: dict, seed: int, rec=None) -> dict:
    pressure = arrays["pressure"]                                            # (K, I, S, C)
    K, I, S, _ = pressure.shape
    if I < 2:
        raise ValueError("the dictionary needs at least two individuals (one is held out as the unknown)")
    names = arrays["object_names"]
    keep = [i for i in range(I) if i != held]
    refs = pressure[:, keep].reshape(K * len(keep), S, -1)
    ids = np.repeat(np.arange(K), len(keep))
    unknown = pressure[k_true, held]
    M = int(config["M"])
    prior, prior_info = _load_prior(str(config["prior"]), arrays, k_true, held, seed)
    out: dict = {"object": names[k_true], "individual": int(held), "prior": prior_info,
                 "prior_p": prior.tolist(), "methods": {}}
    methods = config["methods"]
    beliefs_over_rounds = {}
    for name in [m for m in methods if m in ONLINE]:
        cls = OptimisticExponentialWeights if name == "OEW" else ExponentialWeights
        learner = cls(refs, ids, M=M, prior=prior)
        t0 = time.perf_counter()
        beliefs = learner.run(unknown)
        dt = time.perf_counter() - t0
        beliefs_over_rounds[name] = np.asarray(beliefs)
        out["methods"][name] = {"p": np.asarray(learner.belief).tolist(), "time_s": dt}
    offline = [m for m in methods if m in OFFLINE]
    if offline:
        X, y, groups = dictionary_samples(refs, ids)
        cfg = config["offline"]
        for name in offline:
            t0 = time.perf_counter()
            if name == "L-SVM":
                model = LinearSVM(seed=seed, max_train=max(cfg["max_train"], 1000))
            elif name == "LR":
                model = LogisticRegression(seed=seed, max_train=max(cfg["max_train"], 1000))
            else:
                kernel, param, values = (("poly", "degree", cfg["degrees"]) if name == "P-SVM"
                                         else ("rbf", "gamma", cfg["gammas"]))

                def make(v, kernel=kernel, param=param):
                    return KernelSVM(kernel, **{param: v}, max_train=cfg["max_train"], seed=seed)
                best = (select_kernel_parameter(make, values, X, y, groups, seed)[0] if len(keep) > 1
                        else values[0])
                model = make(best)
            model.fit(X, y)
            proba = model.object_probabilities(unknown)
            p = np.array([proba.get(k, 0.0) for k in range(K)])
            out["methods"][name] = {"p": p.tolist(), "time_s": time.perf_counter() - t0}
    # the most similar other object: highest final OEW belief among the others (else any method's)
    ref_method = "OEW" if "OEW" in out["methods"] else next(iter(out["methods"]))
    p_ref = np.array(out["methods"][ref_method]["p"])
    others = [k for k in np.argsort(-p_ref) if k != k_true]
    similar = int(others[0]) if others else k_true
    out["most_similar"] = names[similar]
    for r in out["methods"].values():
        p = np.array(r["p"])
        r.update(p_true=float(p[k_true]), p_similar=float(p[similar]), p_rest=float(1 - p[k_true] - p[similar]),
                 argmax=names[int(np.argmax(p))], correct=bool(np.argmax(p) == k_true))
    if beliefs_over_rounds:
        top = np.argsort(-np.asarray(out["methods"][ref_method]["p"]))[:config["top_objects"]]
        out["top_objects"] = [names[k] for k in top]
        out["belief_over_rounds"] = {m: b[:, top].tolist() for m, b in beliefs_over_rounds.items()}
    if rec is not None and rec.enabled:
        # everything on the samples timeline (sample s of the unknown grasp); a round ends every M samples
        pressure = np.asarray(unknown[:S], dtype=float)
        channel_names = list(arrays["channel_names"])
        if pressure.shape[1] != len(PADS):  # taxels (raw_taxels order, pad-major): plot the pad totals
            pressure = pressure.reshape(len(pressure), len(PADS), -1).sum(axis=2)
            channel_names = [f"{pad} total" for pad in PADS]
        rec.log_series("sensors/tactile/pads", np.arange(S), pressure, names=channel_names, timeline="samples")
        for m, b in beliefs_over_rounds.items():
            rounds = np.arange(1, len(b) + 1)
            top = list(out.get("top_objects", names))
            cols = [list(names).index(o) for o in top]
            rec.log_series(f"learners/{m.lower()}/belief", rounds * M, np.asarray(b)[:, cols],
                           names=top, timeline="samples", also={"round": rounds})
            rec.log_series(f"learners/{m.lower()}/p_true", rounds * M, np.asarray(b)[:, k_true],
                           names=[f"{m} p({names[k_true]})"], timeline="samples", also={"round": rounds})
        rec.log_static_text("learners/objects", "objects: " + ", ".join(names))
        plots = [{"name": "Fig. 4 unknown grasp: tactile pressure per pad vs samples", "paths": ["sensors/tactile"]},
                 {"name": f"belief p(true object = {names[k_true]}) vs samples",
                  "paths": [f"learners/{m.lower()}/p_true" for m in beliefs_over_rounds]}]
        plots += [{"name": f"{m} belief over the top objects vs samples", "paths": [f"learners/{m.lower()}/belief"]}
                  for m in beliefs_over_rounds]
        rec.send_blueprint(blueprint_for(plots=plots, images=(), world=None, timeline="samples"))
    return out


def run(config: dict, ctx: RunContext) -> dict:
    unknown_methods = sorted(set(config["methods"]) - set(ONLINE + OFFLINE))
    if unknown_methods:
        raise ValueError(f"unknown methods {unknown_methods}; valid: {', '.join(ONLINE + OFFLINE)}")
    quick = bool(config["dataset_quick"])
    streams = list(config["stream_overrides"])
    directory = dataset_dir(ctx.data_dir, config["dataset"], quick, streams)
    dataset = ensure(config["dataset"], directory, quick=quick, seed=ctx.data_seed, progress=ctx.progress,
                     streams=streams)
    arrays = dictionary_arrays(dataset, channels=config["channels"])
    names = arrays["object_names"]
    I = arrays["pressure"].shape[1]
    held = config["individual"] % I
    seed = int(ctx.rng.integers(2**31))
    if config["all"]:
        unknowns = stream_order(np.arange(len(names)), np.arange(len(names)), config["order"],
                                rng=np.random.default_rng(seed))
        runs = [_match_one(arrays, int(k), held, config, seed) for k in ctx.progress(unknowns, desc="objects")]
        methods = list(runs[0]["methods"])
        summary = {m: {"accuracy": float(np.mean([r["methods"][m]["correct"] for r in runs])),
                       "mean_p_true": float(np.mean([r["methods"][m]["p_true"] for r in runs])),
                       "mean_time_s": float(np.mean([r["methods"][m]["time_s"] for r in runs]))} for m in methods}
        table = {"title": f"every object as the unknown (individual {held} held out, M = {config['M']}, "
                          f"prior {config['prior']})",
                 "columns": ["method", "accuracy", "mean_p_true", "mean_time_s"],
                 "rows": [[m, s["accuracy"], s["mean_p_true"], s["mean_time_s"]] for m, s in summary.items()]}
        notes = _notes_all(summary)
        return {"runs": runs, "summary": summary, "table": table, "notes": notes}
    k_true = _object_index(names, config["object"])
    result = _match_one(arrays, k_true, held, config, seed, rec=ctx.recorder)
    rows = [[m, r["p_true"], r["p_similar"], r["p_rest"], r["argmax"], r["time_s"]]
            for m, r in result["methods"].items()]
    table = {"title": f"unknown: {names[k_true]} by individual {held} (M = {config['M']}, prior "
                      f"{result['prior']['source']}); most similar other object: {result['most_similar']}",
             "columns": ["method", "p_true", f"p_{result['most_similar']}", "p_rest", "argmax", "time_s"],
             "rows": rows}
    extra = []
    if "belief_over_rounds" in result:
        top = result["top_objects"]
        for m, b in result["belief_over_rounds"].items():
            marks = sorted({0, 4, 9, 19, len(b) - 1} & set(range(len(b))))
            extra.append({"title": f"{m} belief over rounds (top objects)",
                          "columns": ["round"] + top, "rows": [[r + 1] + b[r] for r in marks]})
    return {"result": result, "table": table, "extra_tables": extra, "notes": _notes_one(result, names[k_true])}


def _notes_one(result: dict, true_name: str) -> list[str]:
    notes = []
    m = result["methods"]
    if "OEW" in m:
        paper = PAPER_OEW_P_TRUE.get((true_name, result["prior"]["source"] == "uniform"))
        notes.append(f"OEW final probability of the true object ({true_name}, {result['prior']['source']} prior): "
                     f"{m['OEW']['p_true']:.3f}" + (f" (paper: {paper})" if paper else ""))
    if "OEW" in m and "EW" in m:
        b = result.get("belief_over_rounds", {})
        if b:
            oew, ew = np.asarray(b["OEW"])[:, 0], np.asarray(b["EW"])[:, 0]
            ahead = float(np.mean(oew >= ew))
            notes.append(f"OEW at or ahead of EW on the top object in {ahead:.0%} of the rounds (paper: OEW ahead)")
    kernel = [k for k in ("G-SVM", "P-SVM") if k in m]
    if "OEW" in m and kernel:
        ratio = m[kernel[0]]["time_s"] / max(m["OEW"]["time_s"], 1e-12)
        notes.append(f"{kernel[0]} took {ratio:.0f}x the time of OEW (paper: OEW far cheaper than the kernel SVM)")
    return notes


def _notes_all(summary: dict) -> list[str]:
    return [f"{m}: identified {s['accuracy']:.0%} of the objects, mean final p(true) {s['mean_p_true']:.3f}"
            for m, s in summary.items()]
