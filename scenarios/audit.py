"""``testbed audit DATASET``: is a grasp dataset as hard and as honest as real data?

Three checks, each computed from the files on disk (the dataset is collected first when missing):

- **Taxel sums.** In every loaded pad frame, the sum of the pad's uncorrupted taxel forces against the
  normal contact force on the pad's link computed independently with ``mj_contactForce`` (stored per
  frame as ``link_force_n``). Agreement within ``rel_tol`` (5 %) is asked of at least 99 % of frames.
- **Loaded fingertips.** Of the grasps that lifted their object, the share in which every fingertip pad
  carried force in at least 90 % of the frames of the last ``tail_fraction`` of the recorded window (a
  grasp held by untaxelled links would teach a tactile learner nothing).
- **Single cues.** A nearest-neighbour classifier on one cue alone, scored across instances: every grasp
  is classified from the grasps of the *other* instances of all classes (leave one instance out), so a
  cue that only recognises a particular object, not its class, scores low. Where every class is one
  object (``dictionary15``), the grasps of the other grip styles ("individuals") are used instead.
  Across instances, colour alone (``rgb_hue``, not a cue of paper 000) should stay near chance; no cue
  alone should come near 1.0 (asked: below ``single_cue_max``, 0.9): if one cue gives the class, a
  learner's score means little. The cues are paper 000's five (the mean taxel frame, the depth
  gradient and jet-coded depth hue histograms, whole and 3 x 1), the RGB hue, the peak grip force, the
  hand's aperture and the mean fingertip force of the hold.
- **Hold force overlap** (``bottles5``). The mean total fingertip force of each lifted grasp over its hold
  phase, empty against full: the share of grasps that lie inside the other class's range, and the best
  accuracy of one threshold on it. A threshold near 1.0 means the hand's squeeze, not the touch of the
  contents, tells the classes apart.

The last table row reports chance (1 / classes).
"""

from __future__ import annotations

import numpy as np

from agents.datasets import ensure
from agents.grasp import PHASES
from learners.features import image_cues, raw_taxels
from learners.kernels import chi2_distance
from sim.recorder import blueprint_for
from sim.sensors.tactile import PADS

from .collect import dataset_dir

FINGERTIP_PADS = (0, 1, 2)  # pads in sim.sensors.tactile.PADS order: finger1..3 distal, then the palm


def default_config() -> dict:
    return {
        "dataset": "objects10",
        "quick": False,
        "stream_overrides": [],  # STREAM.FIELD=VALUE of the episodes' streams (--stream): audits that data
        "loaded_n": 0.5,       # a pad frame counts as loaded above this link force, N
        "rel_tol": 0.05,       # taxel sum within 5 % of the link force
        "fingertip_n": 0.2,    # a fingertip pad counts as carrying force above this sum, N
        "tail_fraction": 0.25,  # the part of each grasp's window (its end) where fingertips must carry force
        "loaded_share": 0.9,   # ... in at least this share of its frames
        "single_cue_max": 0.9,  # no single cue should name the class of unseen instances this often
    }


def quick_config() -> dict:
    return {"quick": True}


def add_arguments(parser) -> None:
    parser.add_argument("dataset", nargs="?", choices=["objects10", "bottles5", "dictionary15"], default=None,
                        help="dataset to audit (default objects10); collected first when not on disk")


def config_from_args(config: dict, args) -> dict:
    if getattr(args, "dataset", None):
        config["dataset"] = args.dataset
    return config


def taxel_sum_agreement(tactile_true_n: np.ndarray, link_force_n: np.ndarray, *, loaded_n: float,
                        rel_tol: float) -> dict:
    """Share of loaded pad frames whose summed true taxel force is within ``rel_tol`` of the link force.

    ``tactile_true_n`` (N, pads, rows, cols) N; ``link_force_n`` (N, pads) N. Also the share that read
    about double (a contact counted twice) and about zero (a contact no taxel saw)."""
    sums = tactile_true_n.reshape(*tactile_true_n.shape[:2], -1).sum(axis=2)
    loaded = link_force_n > loaded_n
    n = int(loaded.sum())
    if n == 0:
        return {"loaded_frames": 0, "within_tol": None, "double": None, "zero": None, "median_rel_error": None}
    ratio = sums[loaded] / link_force_n[loaded]
    return {"loaded_frames": n,
            "within_tol": float(np.mean(np.abs(ratio - 1.0) <= rel_tol)),
            "double": float(np.mean(ratio > 1.5)),
            "zero": float(np.mean(ratio < 0.05)),
            "median_rel_error": float(np.median(np.abs(ratio - 1.0)))}


def fingertips_loaded(tactile_true_n: np.ndarray, offsets: np.ndarray, lifted: np.ndarray, *,
                      fingertip_n: float, tail_fraction: float, min_share: float = 0.9) -> dict:
    """Of the lifted grasps, the share whose every fingertip pad carries more than ``fingertip_n`` in at
    least ``min_share`` of the frames of the last ``tail_fraction`` of the grasp's window (a contact
    that chatters for a frame is not an empty pad); ``in_every_frame`` counts those loaded throughout."""
    pad_sum = tactile_true_n.reshape(*tactile_true_n.shape[:2], -1).sum(axis=2)[:, list(FINGERTIP_PADS)]
    good, throughout, empty = 0, 0, []
    lifted_ids = np.flatnonzero(lifted)
    for e in lifted_ids:
        start, stop = int(offsets[e]), int(offsets[e + 1])
        tail = pad_sum[stop - max(1, int(round((stop - start) * tail_fraction))):stop]
        loaded = tail > fingertip_n
        if tail.size and np.all(loaded.mean(axis=0) >= min_share):
            good += 1
        else:
            empty.append(int(e))
        throughout += int(bool(tail.size) and bool(np.all(loaded)))
    return {"lifted": int(lifted_ids.size), "all_fingertips_loaded": good, "in_every_frame": throughout,
            "share": good / lifted_ids.size if lifted_ids.size else None, "episodes_with_empty_pad": empty}


def leave_instance_out_nn(features: np.ndarray, labels: np.ndarray, instances: np.ndarray,
                          metric: str = "euclidean") -> float:
    """Accuracy of 1-nearest-neighbour on ``features`` (E, d) where each sample may only take its
    neighbour among samples of another ``instances`` value (another physical object)."""
    X = np.asarray(features, dtype=np.float64)
    if metric == "chi2":
        dist = chi2_distance(X, X)
    else:
        sq = np.sum(X * X, axis=1)
        dist = np.maximum(sq[:, None] + sq[None, :] - 2.0 * X @ X.T, 0.0)
    dist = np.where(instances[:, None] == instances[None, :], np.inf, dist)
    usable = np.isfinite(dist).any(axis=1)
    if not usable.any():
        return float("nan")
    nearest = np.argmin(dist[usable], axis=1)
    return float(np.mean(labels[usable][nearest] == labels[usable]))


def held_out_groups(ds) -> tuple[np.ndarray, str]:
    """What a grasp is held out by: its object instance, or (one object per class) its grip style."""
    labels, objects = np.asarray(ds.labels), np.asarray(ds.objects)
    if all(len(set(objects[labels == c])) < 2 for c in np.unique(labels)):
        return np.asarray(ds.individuals), "individual"
    return objects, "instance"


def hold_fingertip_force(tactile: np.ndarray, phase: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(E,) mean total fingertip force (N) of each episode over its hold-phase frames (NaN without any)."""
    tips = tactile[:, list(FINGERTIP_PADS)].reshape(len(tactile), -1).sum(axis=1)
    hold = np.asarray(phase) == PHASES.index("hold")
    out = np.full(len(offsets) - 1, np.nan)
    for e in range(len(out)):
        sl = slice(int(offsets[e]), int(offsets[e + 1]))
        if hold[sl].any():
            out[e] = float(tips[sl][hold[sl]].mean())
    return out


def force_overlap(force: np.ndarray, labels: np.ndarray) -> dict:
    """How much the hold forces of two classes overlap: ``inside_other_range`` (share of grasps lying
    within the other class's min-max range) and ``best_threshold_accuracy`` (one threshold, either sign)."""
    f, y = np.asarray(force, dtype=float), np.asarray(labels)
    ok = np.isfinite(f)
    f, y = f[ok], y[ok]
    classes = np.unique(y)
    if len(classes) != 2:
        return {"inside_other_range": None, "best_threshold_accuracy": None, "n": int(len(f))}
    a, b = f[y == classes[0]], f[y == classes[1]]
    inside = np.sum((a >= b.min()) & (a <= b.max())) + np.sum((b >= a.min()) & (b <= a.max()))
    cuts = np.concatenate([[-np.inf], np.sort(f)])
    acc = [np.mean((f > c) == (y == classes[1])) for c in cuts]
    best = max(max(acc), max(1 - x for x in acc))
    return {"inside_other_range": float(inside / len(f)), "best_threshold_accuracy": float(best), "n": int(len(f)),
            "mean_n": {str(classes[0]): float(a.mean()), str(classes[1]): float(b.mean())},
            "range_n": {str(classes[0]): [float(a.min()), float(a.max())],
                        str(classes[1]): [float(b.min()), float(b.max())]}}


def single_cue_baselines(ds) -> dict[str, float]:
    """Leave-instance-out nearest-neighbour accuracy of each single cue, per grasp.

    Cues: the image cues of paper 000 (when the dataset has a camera), the grasp's mean raw taxel frame,
    its peak total grip force and the finger joint angles at the end of the window (the hand's aperture,
    a size cue)."""
    labels = np.asarray(ds.labels)
    instances, _ = held_out_groups(ds)
    offsets = ds.episode_offsets
    per_episode_taxels = np.stack([raw_taxels(ds.episode_tactile(e)).mean(axis=0) for e in range(ds.n_episodes)])
    total = ds.tactile.reshape(ds.n_frames, -1).sum(axis=1)
    peak_force = np.array([[total[offsets[e]:offsets[e + 1]].max()] for e in range(ds.n_episodes)])
    aperture = np.stack([q[-1] for q in ds.joint_pos_rad])
    cues: dict[str, tuple[np.ndarray, str]] = {
        "tactile (mean frame)": (per_episode_taxels, "euclidean"),
        "peak grip force": (peak_force, "euclidean"),
        "hand aperture (joint angles)": (aperture, "euclidean"),
    }
    hold = hold_fingertip_force(ds.tactile, ds.phase, offsets)
    if np.all(np.isfinite(hold)):
        cues["hold fingertip force"] = (hold[:, None], "euclidean")
    if ds.depth_m is not None:
        images = image_cues(ds.depth_m, ds.rgb)
        for name in ("depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1", "rgb_hue", "rgb_hue_3x1"):
            if name in images:
                cues[name] = (images[name], "chi2")
    return {name: leave_instance_out_nn(X, labels, instances, metric) for name, (X, metric) in cues.items()}


def run(config: dict, ctx) -> dict:
    name = config["dataset"]
    streams = list(config["stream_overrides"])
    directory = dataset_dir(ctx.data_dir, name, config["quick"], streams)
    # grasps that did not lift are kept: the audit scores which lifted
    ds = ensure(name, directory, quick=config["quick"], seed=ctx.data_seed, progress=ctx.progress,
                streams=streams, include_failed=True)
    notes: list[str] = []
    if ds.link_force_n is None:
        taxels = {"loaded_frames": 0, "within_tol": None}
        notes.append(f"{directory} stores no link contact force (an older dataset): collect it again")
    else:
        taxels = taxel_sum_agreement(ds.tactile_true_n, ds.link_force_n, loaded_n=config["loaded_n"],
                                     rel_tol=config["rel_tol"])
    tips = fingertips_loaded(ds.tactile_true_n, ds.episode_offsets, ds.lifted, fingertip_n=config["fingertip_n"],
                             tail_fraction=config["tail_fraction"], min_share=config["loaded_share"])
    lifted = ds.lifted.astype(bool)
    kept = np.flatnonzero(lifted)
    subset = _subset(ds, kept)
    baselines = single_cue_baselines(subset) if kept.size else {}
    grouping = held_out_groups(subset)[1] if kept.size else "instance"
    chance = 1.0 / len(ds.class_names)
    rows = [["taxel sum within {:.0%} of link force".format(config["rel_tol"]), taxels.get("within_tol"),
             ">= 0.99", f"{taxels['loaded_frames']} loaded pad frames"],
            ["lifted grasps with every fingertip loaded", tips["share"], ">= 0.95",
             f"{tips['all_fingertips_loaded']} of {tips['lifted']} ({tips['in_every_frame']} in every frame)"]]
    for cue, acc in baselines.items():
        # colour must not name the class of an unseen object; across grip styles it is the same object;
        # no cue alone should name the class of unseen instances nearly always
        asked = "<= 0.5" if cue.startswith("rgb_hue") and grouping == "instance" else (
            f"< {config['single_cue_max']:g}" if grouping == "instance" else "")
        label = " (not in paper 000)" if cue.startswith("rgb_hue") else ""
        rows.append([f"1-NN across {grouping}s: {cue}{label}", acc, asked, f"{kept.size} lifted grasps"])
    rows.append(["chance", chance, "", f"{len(ds.class_names)} classes"])
    overlap = None
    if name == "bottles5" and kept.size:
        hold = hold_fingertip_force(ds.tactile, ds.phase, ds.episode_offsets)[kept]
        overlap = force_overlap(hold, ds.labels[kept])
        rows.append(["hold fingertip force: grasps inside the other class's range", overlap["inside_other_range"],
                     "> 0", f"{overlap['n']} lifted grasps, empty vs full"])
        rows.append(["hold fingertip force: best one-threshold accuracy", overlap["best_threshold_accuracy"],
                     f"< {config['single_cue_max']:g}", f"{overlap['n']} lifted grasps"])
        if overlap["best_threshold_accuracy"] is not None and \
                overlap["best_threshold_accuracy"] >= config["single_cue_max"]:
            notes.append(f"bottles5: one threshold on the hold's fingertip force separates empty from full in "
                         f"{overlap['best_threshold_accuracy']:.0%} of grasps: the squeeze gives the class")
    if taxels.get("within_tol") is not None and taxels["within_tol"] < 0.99:
        notes.append(f"taxel sums agree with the contact force in only {taxels['within_tol']:.1%} of loaded frames")
    if tips["share"] is not None and tips["share"] < 0.95:
        notes.append(f"{len(tips['episodes_with_empty_pad'])} lifted grasps have a fingertip pad without force "
                     f"at the end of their window: episodes {tips['episodes_with_empty_pad']}")
    near_one = {cue: acc for cue, acc in baselines.items() if acc >= config["single_cue_max"]}
    if near_one and grouping == "instance":
        notes.append("single cues near 1.0 across instances (the data may be easier than real data): "
                     + ", ".join(f"{cue} {acc:.2f}" for cue, acc in near_one.items()))
    strong = {cue: acc for cue, acc in baselines.items() if acc > 0.5}
    if strong:
        notes.append(f"single cues that name the class in more than half the grasps of unseen {grouping}s: "
                     + ", ".join(f"{cue} {acc:.2f}" for cue, acc in strong.items())
                     + "; a learner's score is worth what it adds to these")
    _record(ctx.recorder, ds, baselines)
    return {"dataset": name, "directory": str(directory), "n_episodes": ds.n_episodes,
            "n_lifted": int(lifted.sum()), "taxel_sums": taxels, "fingertips": tips,
            "single_cue_accuracy": baselines, "held_out_by": grouping, "chance": chance,
            "hold_force_overlap": overlap,
            "table": {"title": f"audit of {name} ({ds.n_episodes} grasps, {int(lifted.sum())} lifted)",
                      "columns": ["check", "value", "asked", "over"], "rows": rows},
            "notes": notes}


def _record(rec, ds, baselines: dict[str, float]) -> None:
    """Per pad, the summed true taxel force and the link's contact force over the dataset's frames
    (``samples`` timeline), and the single-cue accuracies as a bar chart."""
    if not rec.enabled:
        return

    frames = np.arange(ds.n_frames)
    sums = ds.tactile_true_n.reshape(ds.n_frames, len(PADS), -1).sum(axis=2)
    plots = []
    for p, pad in enumerate(PADS):
        columns = [sums[:, p]] + ([ds.link_force_n[:, p]] if ds.link_force_n is not None else [])
        rec.log_series(f"audit/pads/{pad}", frames, np.stack(columns, axis=1),
                       names=["taxel sum (N)", "link contact force (N)"][:len(columns)], timeline="samples")
        plots.append({"name": f"{pad}: taxel sum vs contact force (N)", "paths": [f"audit/pads/{pad}"]})
    if baselines:
        rec.set_time(0.0)
        for i, (cue, acc) in enumerate(baselines.items()):
            rec.log_text("audit/single_cues", f"bar {i}: {cue}: {acc:.3f}", sequence=("samples", 0))
        rec.log_bar_chart("audit/single_cue_accuracy", list(baselines.values()), sequence=("samples", 0))
    rec.send_blueprint(blueprint_for(
        plots=plots, images=(), world=None, text_logs=["audit/single_cues"] if baselines else [],
        bar_charts=[{"name": "1-NN accuracy across instances, one cue each", "path": "audit/single_cue_accuracy"}]
        if baselines else [], timeline="samples"))


def _subset(ds, episodes: np.ndarray):
    """A view of ``ds`` restricted to ``episodes`` with what ``single_cue_baselines`` reads."""
    from types import SimpleNamespace

    offsets = ds.episode_offsets
    frames = np.concatenate([np.arange(offsets[e], offsets[e + 1]) for e in episodes])
    lengths = np.array([offsets[e + 1] - offsets[e] for e in episodes])
    sub_offsets = np.concatenate([[0], np.cumsum(lengths)])
    tactile = ds.tactile[frames]
    return SimpleNamespace(
        labels=ds.labels[episodes], objects=ds.objects[episodes], individuals=ds.individuals[episodes],
        episode_offsets=sub_offsets, phase=np.asarray(ds.phase)[frames],
        n_episodes=len(episodes), n_frames=len(frames), tactile=tactile,
        episode_tactile=lambda e: tactile[sub_offsets[e]:sub_offsets[e + 1]],
        joint_pos_rad=[ds.joint_pos_rad[e] for e in episodes],
        depth_m=None if ds.depth_m is None else ds.depth_m[episodes],
        rgb=None if ds.rgb is None else ds.rgb[episodes])
