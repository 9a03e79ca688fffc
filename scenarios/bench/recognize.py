"""``bench_recognize``: per-sample update and prediction time of the online multi-kernel classifiers at the
scale of the OM-ELM paper's BDH-KDC-10 data set, against the paper's Table 2.

The stream is synthetic, with the dimensions of BDH-KDC-10 (Section 4.1, Table 1): 10 object classes,
4856 training frames, five cues and five kernels:

* raw tactile readings, 96 taxels (three fingers with 3 x 8 pads and a 24-taxel palm), RBF kernel;
* four depth-image descriptors: a gradient-orientation histogram of the whole frame (36 bins of 10
  degrees) and of its 3 x 1 horizontal decomposition (3 x 36), a hue histogram of the whole frame
  (36 bins) and of the 3 x 1 decomposition (3 x 36), exponential chi-square kernels.

Frames come in grasp sequences (about 150 frames per grasp: 7470 frames in 50 grasps in the paper),
in chronological order: taxel readings ramp up from first contact to a plateau (the firm grasp and
lift), the depth descriptors of one grasp stay close to a per-grasp perturbation of the class's
prototype (placement and illumination change between grasps, not within one). Kernel widths are
1 / median distance over 500 frames drawn at random from the stream.

Each learner runs progressive validation (predict, then learn, each frame once) and the benchmark
reports the mean ``learn_one`` and ``predict_one`` times per frame (for OS-ELM, which runs in blocks of
frames through ``learn_predict_many``, the block time per frame, predictions included; its one-sample
loop is timed in the same run beside it), the share of that spent computing
kernel rows (the paper's timings exclude kernel computation: "we have not considered the time for
activities such as kernel pre-computation"), and the final AER. The paper's per-sample figures are its
Table 2 totals for 20 epochs divided by 20 x 4856 frames (OM-ELM: 6362.6 s -> 65.51 ms; the
6.36-65.51 ms range over its four data sets). BLAS runs single-threaded while timing, since one
sample's matrices are too small to gain from threads and oversubscribed threads dominate the time on a
shared machine.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import time
from typing import Any, Callable

import numpy as np

from learners.evaluation import progressive_validation
from learners.kernels import ExpChi2Kernel, RBFKernel, StackedSupportStore, SupportStore, median_gamma
from learners.om2 import OM2
from learners.om_elm import OMELM
from learners.omcl import OMCL
from learners.omkc import OMKC
from learners.oselm import OSELMEnsemble
from learners.random_features import StackedFeatureMaps

__all__ = ["synthetic_objects10", "make_learners", "run_bench", "default_config", "quick_config", "run",
           "PAPER_MS_PER_SAMPLE", "CUE_NAMES", "CUE_DIMS"]

log = logging.getLogger(__name__)

#: the five cues of BDH-KDC-10 (Section 4.1) and their lengths in this benchmark
CUE_NAMES = ("tactile", "orientation", "orientation_3x1", "hue", "hue_3x1")
CUE_DIMS = (96, 36, 108, 36, 108)
N_TAXELS_PAD = 24  # 3 x 8 taxels per finger pad and 24 on the palm (Table 1 of the OM-ELM paper)
N_BINS = 36  # histogram bins of 10 degrees (a choice of this benchmark; the paper does not give them)
# difficulty of the synthetic stream (chosen so that the learners' AER lands in the 5-30 % of the
# paper's Fig 5a rather than near 0): taxel noise in full-scale units, share of the contact pattern
# that depends on the object, share of a histogram that is a random view, share of that view which
# changes from frame to frame (the rest is fixed per grasp), and the shape of the per-frame
# multiplicative histogram noise
TAXEL_NOISE = 0.3
OBJECT_SHARE = 0.3
VIEW_MIX = 0.7
FRAME_SHARE = 0.8
FRAME_SHAPE = 5.0

#: Table 2 of the OM-ELM paper, BDH-KDC-10 column: seconds for 20 epochs over 4856 training frames,
#: as milliseconds per frame and epoch
PAPER_TOTAL_S = {"OM-ELM": 6362.6, "OM-2": 12028.2, "OMCL": 7791.7, "OMKC(S,D)": 38013.0, "OS-ELM": 10293.4}
PAPER_MS_PER_SAMPLE = {k: 1e3 * v / (20 * 4856) for k, v in PAPER_TOTAL_S.items()}
PAPER_RANGE_MS = (6.36, 65.51)  # OM-ELM's average update time over the paper's four data sets
#: OS-ELM's cost per sample is fixed after its initial block: it is timed on this many samples and its
#: per-sample figures extrapolated exactly to the whole stream (see _time_prefix)
OSELM_TIMED_SAMPLES = 50 + 2 * 256  # its initial block, then two whole blocks of learn_predict_many
#: OM-ELM with every cue ELM computing its own kernel rows: the computation before the stacked rows,
#: timed in the same run as the reference of the before/after comparison
OM_ELM_REFERENCE = "OM-ELM (per-cue rows)"
#: OS-ELM through the one-sample loop (``predict_one``, then ``learn_one``), as the paper runs it: the
#: reference of the blocks (``learn_predict_many``, the same predictions and state), timed in the same run
OSELM_REFERENCE = "OS-ELM (per-sample)"


def synthetic_objects10(n_samples: int = 4856, seed: int = 0, frames_per_grasp: int = 150,
                        n_classes: int = 10) -> dict:
    """A chronological stream with BDH-KDC-10's dimensions; returns X, y, groups (grasp ids), cue_dims."""
    rng = np.random.default_rng(seed)
    n_pads = CUE_DIMS[0] // N_TAXELS_PAD
    # class prototypes: a contact pattern per pad (taxel readings normalised to full scale 1) and
    # a peak grip level; histograms drawn around a Dirichlet prototype
    # most of every contact pattern is common to all objects (the hand's own shape), the rest the object's
    contact = ((1 - OBJECT_SHARE) * rng.random((1, n_pads, N_TAXELS_PAD)) ** 3
               + OBJECT_SHARE * rng.random((n_classes, n_pads, N_TAXELS_PAD)) ** 3)
    grip = rng.uniform(0.5, 1.0, n_classes)
    # pairs of classes share most of their appearance (2c and 2c + 1): the depth cues alone confuse them
    base_hist = rng.dirichlet(np.full(N_BINS, 0.7), size=(n_classes // 2 + 1, 2, 4))
    own_hist = rng.dirichlet(np.full(N_BINS, 0.7), size=(n_classes, 2, 4))
    hist_proto = 0.8 * base_hist[np.arange(n_classes) // 2] + 0.2 * own_hist  # (class, kind, part 0..3)
    n_grasps = int(np.ceil(n_samples / frames_per_grasp))
    labels = np.resize(rng.permutation(n_classes), n_grasps)
    rng.shuffle(labels)
    X_parts, y, groups = [], [], []
    for g, c in enumerate(labels):
        n = min(frames_per_grasp, n_samples - g * frames_per_grasp)
        if n <= 0:
            break
        t = np.arange(n) / max(1, n - 1)
        rise = rng.uniform(0.2, 0.4)  # share of the grasp spent closing the hand
        force = grip[c] * np.minimum(1.0, t / rise) * rng.uniform(0.8, 1.2)
        # the object sits differently in every grasp: pads press harder or softer, taxels shift in weight
        pattern = contact[c] * rng.uniform(0.8, 1.2, (n_pads, 1)) * rng.uniform(0.8, 1.2, (n_pads, N_TAXELS_PAD))
        tactile = force[:, None] * pattern.reshape(-1)[None, :] + TAXEL_NOISE * rng.normal(size=(n, CUE_DIMS[0]))
        tactile = np.clip(tactile, 0.0, 1.0)  # a taxel saturates at full scale and reads no negative force
        cues = [tactile]
        for kind in range(2):  # gradient orientation, hue
            # this grasp's view: the prototype mixed with a random histogram (placement, illumination)
            # this grasp's view, and each frame's own (the hand and arm move through the image)
            grasp_view = rng.dirichlet(np.full(N_BINS, 0.7), size=4)
            frame_view = rng.dirichlet(np.full(N_BINS, 0.7), size=(n, 4))
            view = ((1 - VIEW_MIX) * hist_proto[c, kind][None]
                    + VIEW_MIX * (FRAME_SHARE * frame_view + (1 - FRAME_SHARE) * grasp_view[None]))
            # per-frame depth noise: multiplicative, Gamma with mean 1 and shape FRAME_SHAPE
            frames = view * rng.gamma(FRAME_SHAPE, 1.0 / FRAME_SHAPE, size=(n, 4, N_BINS))
            whole = frames[:, 0] / frames[:, 0].sum(axis=1, keepdims=True)
            parts = frames[:, 1:] / frames[:, 1:].sum(axis=(1, 2), keepdims=True)
            cues += [whole, parts.reshape(n, 3 * N_BINS)]
        X_parts.append(np.hstack([cues[0], cues[1], cues[2], cues[3], cues[4]]))
        y.extend([int(c)] * n)
        groups.extend([g] * n)
    X = np.vstack(X_parts)
    return {"X": X, "y": np.array(y), "groups": np.array(groups), "cue_dims": list(CUE_DIMS),
            "cue_names": list(CUE_NAMES)}


def kernels_for(X: np.ndarray, seed: int = 0, n_calibration: int = 500) -> list:
    """RBF for the tactile cue, exponential chi-square for the histograms; widths by median distance.

    The widths are hyperparameters, set once from ``n_calibration`` frames drawn at random from the
    whole set (the paper pre-selects its parameters on a validation set, Section 4.2); frames taken
    from the start of the stream alone would come from a few grasps and give far too narrow kernels.
    """
    bounds = np.cumsum([0, *CUE_DIMS])
    rng = np.random.default_rng(seed)
    head = X[np.sort(rng.choice(X.shape[0], size=min(n_calibration, X.shape[0]), replace=False))]
    out = []
    for j in range(len(CUE_DIMS)):
        cue = head[:, bounds[j]:bounds[j + 1]]
        if j == 0:
            out.append(RBFKernel(median_gamma(cue, "sqeuclidean", rng=seed)))
        else:
            out.append(ExpChi2Kernel(median_gamma(cue, "chi2", rng=seed)))
    return out


def make_learners(cue_dims: list, kernels: list, quick: bool = False, seed: int = 0,
                  om_elm_hidden: int | None = None, oselm_hidden: int | None = None) -> dict[str, Callable]:
    """Factories of the five learners with the benchmark's settings."""
    L = om_elm_hidden or (100 if quick else 300)
    L_os = oselm_hidden or (200 if quick else 2000)  # 2000 in the paper (Section 4.2)
    return {
        "OM-ELM": lambda: OMELM(cue_dims, kernels, C=10.0, n_hidden=L, seed=seed),
        "OM-2": lambda: OM2(cue_dims, kernels, seed=seed),
        "OMCL": lambda: OMCL(cue_dims, kernels, eta=0.1, C=1.0, seed=seed),
        "OMKC(S,D)": lambda: OMKC(cue_dims, kernels, beta=0.8, delta=0.01, seed=seed),
        "OS-ELM": lambda: OSELMEnsemble(cue_dims, n_hidden=L_os, C=100.0, n_initial=50, seed=seed),
    }


def _stores(obj: Any, seen: set | None = None) -> list[SupportStore]:
    """Every SupportStore reachable from a learner's attributes (to read their kernel time)."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, SupportStore):
        return [obj]
    if isinstance(obj, (list, tuple)):
        return [s for v in obj for s in _stores(v, seen)]
    if hasattr(obj, "__dict__") and not isinstance(obj, (np.ndarray, np.random.Generator, type)):
        return [s for v in vars(obj).values() for s in _stores(v, seen)]
    return []


def _openblas_thread_setters() -> list[tuple[Callable, Callable]]:
    """(get, set) thread-count functions of every OpenBLAS loaded in this process (Linux)."""
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({line.split()[-1] for line in fh if "openblas" in line.lower() and "/" in line})
    except OSError:
        return []
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    out.append((get, put))
                    break
            else:
                continue
            break
    return out


@contextlib.contextmanager
def single_threaded_blas():
    """Run the block with OpenBLAS limited to one thread, restoring the previous counts afterwards."""
    setters = _openblas_thread_setters()
    if not setters:
        log.warning("bench_recognize: no OpenBLAS found to limit; timings use the default BLAS threads")
    before = [get() for get, _ in setters]
    for _, put in setters:
        put(1)
    try:
        yield len(setters)
    finally:
        for (_, put), n in zip(setters, before):
            put(n)


def _stacked(obj: Any) -> list:
    """OM-ELM's stacked kernel rows, or after its switch its stacked random hidden layer (which carries on
    the rows' time: the hidden layer is what replaces the kernel rows)."""
    rows = getattr(obj, "_rows", None)
    return [rows] if isinstance(rows, (StackedSupportStore, StackedFeatureMaps)) else []


def _time_prefix(learner: Any, X: np.ndarray, y: np.ndarray, m: int, progress: Callable | None,
                 name: str, blocks: bool = True) -> tuple[int, dict]:
    """Per-sample times of a learner of fixed cost per sample, measured on the first ``m`` samples.

    After its initial block (``n_initial`` samples, then one batch solve) an OS-ELM ensemble spends the
    same on every sample, one L x L recursive update per cue (per block of samples in blocks) whatever the
    stream length. The block and
    the samples after it are timed apart, and the mean over the whole stream of ``len(X)`` samples is
    ``(block time + (len(X) - n_initial) x time per later sample) / len(X)``: the figure a run over the
    whole stream gives, without running it. AER and predictions are those of the ``m`` samples. Run in
    blocks (``blocks``, through ``learn_predict_many``), the later samples' cost is that of whole blocks,
    so ``m - n_initial`` should span several.
    """
    nets = getattr(learner, "nets", None) or [learner]
    head = max(int(getattr(net, "n_initial", 0)) for net in nets)
    if not 0 < head < m:
        raise ValueError(f"_time_prefix: {name} needs 0 < n_initial ({head}) < samples timed ({m})")
    c0 = time.process_time()
    first = progressive_validation(learner, X[:head], y[:head], desc=name, blocks=blocks)
    c1 = time.process_time()
    rest = progressive_validation(learner, X[head:m], y[head:m], progress=progress, desc=name, blocks=blocks)
    c2 = time.process_time()
    n = X.shape[0]
    out = {"predictions": first["predictions"] + rest["predictions"],
           "aer": (np.cumsum(first["mistakes"] + rest["mistakes"]) / np.arange(1, m + 1)).tolist(),
           "mean_update_time_s": (first["train_time_s"] + (n - head) * rest["mean_update_time_s"]) / n,
           "mean_predict_time_s": (first["predict_time_s"] + (n - head) * rest["mean_predict_time_s"]) / n}
    out["final_aer"] = float(out["aer"][-1])
    out["fused_predict_learn"] = rest["fused_predict_learn"]
    out["cpu_s_per_sample"] = ((c1 - c0) + (n - head) * (c2 - c1) / (m - head)) / n
    return m, out


def _time_learners(X: np.ndarray, y: np.ndarray, names: list[str], factories: dict,
                   progress: Callable | None, limits: dict | None = None) -> dict:
    per: dict = {}
    for name in names:
        learner = factories[name]()
        t0, c0 = time.perf_counter(), time.process_time()
        m = (limits or {}).get(name)
        blocks = name != OSELM_REFERENCE
        if m is not None and m < X.shape[0]:
            n, out = _time_prefix(learner, X, y, m, progress, name, blocks=blocks)
            cpu_ms = 1e3 * out["cpu_s_per_sample"]
        else:
            n = X.shape[0]
            out = progressive_validation(learner, X, y, progress=progress, desc=name, blocks=blocks)
            cpu_ms = 1e3 * (time.process_time() - c0) / n
        wall = time.perf_counter() - t0
        stores = _stores(learner)
        # kernel rows come from the cue stores, or from OM-ELM's stacked store when it computes them
        kern = 1e3 * sum(s.kernel_time_s for s in stores + _stacked(learner)) / n
        upd = 1e3 * out["mean_update_time_s"]
        pred = 1e3 * out["mean_predict_time_s"]
        paper = PAPER_MS_PER_SAMPLE[name.split(" (")[0]]
        per[name] = {"update_ms": upd, "predict_ms": pred, "total_ms": upd + pred, "cpu_ms": cpu_ms, "kernel_ms": kern,
                     "total_excl_kernel_ms": upd + pred - kern, "final_aer": out["final_aer"], "wall_s": wall,
                     "stored_samples": int(sum(st.n for st in stores)),
                     "updates": int(getattr(learner, "n_updates", -1)), "paper_ms": paper,
                     "paper_over_ours": paper / (upd + pred) if upd + pred > 0 else float("inf"),
                     "n_samples": n, "predictions": out["predictions"],
                     "fused_predict_learn": bool(out.get("fused_predict_learn", False)),
                     "aer_curve": out["aer"][max(0, n // 50 - 1)::max(1, n // 50)]}
    return per


def _time_epochs(X: np.ndarray, y: np.ndarray, names: list[str], factories: dict, epochs: int) -> dict:
    """Table 2's protocol: CPU ms per training sample over ``epochs`` passes of ``learn_one`` (a fresh
    learner each), so learners whose stores keep growing pay for it in the later passes."""
    out = {}
    for name in names:
        learner = factories[name]()
        c0 = time.process_time()
        for _ in range(epochs):
            for i in range(X.shape[0]):
                learner.learn_one(X[i], y[i])
        out[name] = 1e3 * (time.process_time() - c0) / (epochs * X.shape[0])
    return out


def _epochs_table(clean: dict, noisy: dict, epochs: int, n: int) -> dict:
    rows = [[k, round(v, 4), round(noisy[k], 4) if k in noisy else None,
             round(PAPER_MS_PER_SAMPLE[k] * 20 * 4856 / 1e3, 1)] for k, v in clean.items()]
    return {"title": f"Training cost as in Table 2: CPU ms per sample over {epochs} epochs of learn_one "
                     f"({n} frames)",
            "columns": ["learner", "clean ms", "20% label noise ms", "paper s for 20 epochs (BDH-KDC-10)"],
            "rows": rows}


def _before_after(per: dict, per_noisy: dict) -> dict:
    """OM-ELM with per-cue kernel rows (before) against stacked rows (after), and whether predictions agree."""
    rows = []
    for label, table in (("clean", per), ("label noise", per_noisy)):
        if "OM-ELM" in table and OM_ELM_REFERENCE in table:
            old, new = table[OM_ELM_REFERENCE], table["OM-ELM"]
            rows.append([label, round(old["total_ms"], 4), round(new["total_ms"], 4),
                         round(old["total_ms"] / new["total_ms"], 2) if new["total_ms"] > 0 else None,
                         round(old["cpu_ms"], 4), round(new["cpu_ms"], 4),
                         old["predictions"] == new["predictions"]])
    return {"title": "OM-ELM before (each cue ELM computes its own kernel rows) and after (stacked rows), "
                     "ms per sample in this run",
            "columns": ["stream", "before ms", "after ms", "speed-up", "before cpu ms", "after cpu ms",
                        "identical predictions"], "rows": rows}


def _oselm_before_after(per: dict) -> dict:
    """OS-ELM through the one-sample loop (before) and in blocks (after), and whether predictions agree."""
    rows = []
    if "OS-ELM" in per and OSELM_REFERENCE in per:
        old, new = per[OSELM_REFERENCE], per["OS-ELM"]
        rows.append([old["n_samples"], round(old["total_ms"], 3), round(new["total_ms"], 3),
                     round(old["total_ms"] / new["total_ms"], 1) if new["total_ms"] > 0 else None,
                     round(old["cpu_ms"], 3), round(new["cpu_ms"], 3),
                     round(old["cpu_ms"] / new["cpu_ms"], 1) if new["cpu_ms"] > 0 else None,
                     old["predictions"] == new["predictions"]])
    return {"title": "OS-ELM before (predict_one, then learn_one, per sample) and after (learn_predict_many, "
                     "blocks of samples), ms per sample (predict + learn) in this run",
            "columns": ["samples timed", "before ms", "after ms", "speed-up", "before cpu ms", "after cpu ms",
                        "cpu speed-up", "identical predictions"], "rows": rows}


def _table(per: dict, title: str) -> dict:
    rows = [[k, round(v["update_ms"], 3), round(v["predict_ms"], 3), round(v["total_ms"], 3), round(v["cpu_ms"], 3),
             round(v["kernel_ms"], 3), round(v["total_excl_kernel_ms"], 3), round(v["final_aer"], 4),
             v["stored_samples"], v["n_samples"], round(v["paper_ms"], 2), round(v["paper_over_ours"], 1)]
            for k, v in per.items()]
    return {"title": title,
            "columns": ["learner", "update ms", "predict ms", "total ms", "cpu ms", "kernel ms",
                        "total excl. kernel ms",
                        "AER", "stored", "samples", "paper ms", "paper/ours"],
            "rows": rows}


def run_bench(n_samples: int | None = None, seed: int = 0, quick: bool = False,
              learners: list[str] | None = None, progress: Callable | None = None,
              label_noise: float | None = None, epochs: int | None = None) -> dict:
    """Time every learner's per-sample update and prediction on the synthetic objects10-scale stream.

    ``n_samples`` defaults to 4856 (BDH-KDC-10's training set), 400 with ``quick``. A second run on the
    same stream with a share ``label_noise`` of frames relabelled at random (default 0.2; 0 skips it)
    shows the costs when every learner keeps storing samples. Returns a JSON-serialisable dict with
    ``per_learner`` and ``per_learner_noisy`` (ms per sample: ``update_ms`` (``learn_one``),
    ``predict_ms`` (``predict_one``), ``total_ms``, ``cpu_ms`` (CPU time of the whole step), ``kernel_ms``
    (kernel rows, inside both),
    ``total_excl_kernel_ms``, ``final_aer``, ``stored_samples``, ``paper_ms``, ``paper_over_ours`` =
    paper ms / our total ms), ``table``, ``extra_tables``, ``notes`` and the configuration.
    ``epochs`` (default 20, Table 2's protocol, and 5 with ``quick``; 0 skips it) times ``learn_one``
    over that many passes of the stream for every learner but OS-ELM, clean and noisy
    (``train_ms_per_sample``).
    """
    n = int(n_samples if n_samples is not None else (400 if quick else 4856))
    epochs = int(epochs if epochs is not None else (5 if quick else 20))
    noise = 0.2 if label_noise is None else float(label_noise)
    if not 0.0 <= noise < 1.0:
        raise ValueError(f"run_bench: label_noise must lie in [0, 1), got {label_noise!r}")
    data = synthetic_objects10(n, seed=seed, frames_per_grasp=60 if quick else 150)
    X, y, cue_dims = data["X"], data["y"], data["cue_dims"]
    kernels = kernels_for(X, seed=seed)
    factories = make_learners(cue_dims, kernels, quick=quick, seed=seed)
    names = list(factories) if learners is None else list(learners)
    unknown = [k for k in names if k not in factories]
    if unknown:
        raise ValueError(f"run_bench: unknown learner(s) {unknown}; valid: {', '.join(factories)}")
    noisy_names = [k for k in names if k != "OS-ELM"]  # OS-ELM's cost does not depend on the labels
    if "OM-ELM" in names:
        L = factories["OM-ELM"]().n_hidden
        factories[OM_ELM_REFERENCE] = lambda: OMELM(cue_dims, kernels, C=10.0, n_hidden=L, seed=seed,
                                                    stacked_rows=False)
        names.append(OM_ELM_REFERENCE)
        noisy_names.append(OM_ELM_REFERENCE)
    if "OS-ELM" in names:
        factories[OSELM_REFERENCE] = factories["OS-ELM"]
        names.append(OSELM_REFERENCE)
    limits = {"OS-ELM": OSELM_TIMED_SAMPLES, OSELM_REFERENCE: OSELM_TIMED_SAMPLES}
    with single_threaded_blas() as n_blas:
        per = _time_learners(X, y, names, factories, progress, limits)
        per_noisy: dict = {}
        if noise > 0 and noisy_names:
            rng = np.random.default_rng(seed + 1)
            flip = rng.random(n) < noise
            y_noisy = y.copy()
            y_noisy[flip] = rng.integers(0, 10, int(flip.sum()))
            per_noisy = _time_learners(X, y_noisy, noisy_names, factories, progress, limits)
        epoch_names = [k for k in names if k not in ("OS-ELM", OM_ELM_REFERENCE, OSELM_REFERENCE)]
        train_clean = _time_epochs(X, y, epoch_names, factories, epochs) if epochs > 0 else {}
        train_noisy = (_time_epochs(X, y_noisy, epoch_names, factories, epochs)
                       if epochs > 0 and per_noisy else {})
    before_after = _before_after(per, per_noisy)
    oselm_before_after = _oselm_before_after(per)
    for table in (per, per_noisy):
        table.pop(OM_ELM_REFERENCE, None)
        table.pop(OSELM_REFERENCE, None)
        for v in table.values():
            v.pop("predictions", None)
    notes = [
        f"Synthetic stream with BDH-KDC-10's dimensions: {n} frames, 10 classes, cues "
        f"{dict(zip(CUE_NAMES, CUE_DIMS))}.",
        "paper ms = Table 2 (BDH-KDC-10) seconds for 20 epochs / (20 x 4856 frames), Matlab 2014a on a 2.3 GHz "
        f"Core i7; the paper's OM-ELM range over four data sets is {PAPER_RANGE_MS[0]}-{PAPER_RANGE_MS[1]} ms; "
        "paper/ours divides it by our update + predict time.",
        "The per-sample tables time one progressive-validation pass (predict, then learn); the paper's Table 2 "
        f"times 20 training passes, where OM-2, OMCL and OMKC keep adding supports, so their later passes cost "
        f"more than the first: the 'Training cost as in Table 2' table trains each learner over {epochs} passes.",
        "Kernel rows are inside our times (mostly in predict: learning reuses the row); the paper excluded "
        "kernel pre-computation.",
        "stored = samples kept over all cues (supports), which sets the cost per sample of the dual solutions; "
        "after its switch OM-ELM keeps the L centres of its Nystroem neurons per cue (none with random "
        "features), so its cost per sample stops growing (its kernel ms then times the hidden layer).",
    ]
    if n_blas == 0:
        notes.append("BLAS threads could not be limited: timings include thread oversubscription.")
    for label, table in (("", per), (f" with {noise:.0%} label noise", per_noisy)):
        if "OM-ELM" not in table:
            continue
        others = [k for k in ("OM-2", "OMCL") if k in table]
        total = table["OM-ELM"]["total_ms"]
        faster = [k for k in others if total < table[k]["total_ms"]]
        notes.append(f"OM-ELM{label}: {table['OM-ELM']['update_ms']:.3g} ms per update, {total:.3g} ms per "
                     f"sample with its prediction ({'at or below' if total <= 1.0 else 'above'} the 1 ms aim); "
                     f"faster per sample than {', '.join(faster) if faster else 'none'} of {', '.join(others)}.")
        best = min(table, key=lambda k: table[k]["final_aer"])
        if best != "OM-ELM":
            notes.append(f"Lowest AER{label}: {best} ({table[best]['final_aer']:.3f}) against OM-ELM's "
                         f"{table['OM-ELM']['final_aer']:.3f}; the paper finds OM-ELM and OM-2 close on "
                         "BDH-KDC-10 (Fig 5a).")
    extra = []
    if train_clean:
        extra.append(_epochs_table(train_clean, train_noisy, epochs, n))
        for label, table in (("clean", train_clean), ("label noise", train_noisy)):
            if "OM-ELM" in table:
                cheaper = [k for k in table if table[k] < table["OM-ELM"]]
                notes.append(f"Training over {epochs} epochs ({label}): OM-ELM {table['OM-ELM']:.3g} ms per sample, "
                             + ("the cheapest (paper: OM-ELM cheapest in Table 2)" if not cheaper else
                                "above " + ", ".join(f"{k} ({table[k]:.3g} ms)" for k in cheaper)
                                + " (paper: OM-ELM cheapest in Table 2)"))
    if per_noisy:
        extra.append(_table(per_noisy, f"Same stream, {noise:.0%} of labels random ({n} frames, ms per sample)"))
    if before_after["rows"]:
        extra.append(before_after)
    if oselm_before_after["rows"]:
        extra.append(oselm_before_after)
        row = oselm_before_after["rows"][0]
        notes.append(f"OS-ELM runs in blocks of frames (learn_predict_many: the predictions and state of the "
                     f"predict_one / learn_one loop, computed with matrix-matrix products): its update ms is the "
                     f"block time per frame, predictions included, and its predict ms 0. The one-sample loop, as "
                     f"the paper runs it, timed in the same run: {row[4]} CPU ms per frame against {row[5]} "
                     f"(x{row[6]}); identical predictions: {row[7]}.")
    if "OS-ELM" in per and per["OS-ELM"]["n_samples"] < n:
        notes.append(f"OS-ELM is timed on its first {per['OS-ELM']['n_samples']} frames (its cost per frame is "
                     f"fixed after the initial block: one L x L update per frame, or per block of frames); its ms "
                     f"per frame are extrapolated exactly to the {n} frames, its AER is over the frames timed.")
    for label, table in (("clean", per), (f"{noise:.0%} label noise", per_noisy)):
        if "OM-ELM" in table:
            rivals = [k for k in table if k != "OM-ELM"]
            # CPU time per sample (the whole predict-then-learn step) is compared: on a shared machine
            # the wall-clock figures also count the time other processes hold the cores
            dearer = [k for k in rivals if table[k]["cpu_ms"] < table["OM-ELM"]["cpu_ms"]]
            notes.append(f"OM-ELM CPU per sample ({label}): {table['OM-ELM']['cpu_ms']:.3g} ms, "
                         + ("at or below every baseline's" if not dearer else
                            "above " + ", ".join(f"{k} ({table[k]['cpu_ms']:.3g} ms)" for k in dearer)))
    return {
        "benchmark": "recognize",
        "per_learner": per,
        "per_learner_noisy": per_noisy,
        "om_elm_before_after": before_after,
        "oselm_before_after": oselm_before_after,
        "train_ms_per_sample": {"epochs": epochs, "clean": train_clean, "noisy": train_noisy},
        "table": _table(per, f"Online multi-kernel classifiers, objects10 scale ({n} frames, ms per sample)"),
        "extra_tables": extra,
        "notes": notes,
        "config": {"n_samples": n, "seed": seed, "quick": quick, "label_noise": noise, "cue_dims": list(cue_dims),
                   "kernels": [repr(k) for k in kernels], "blas_libraries_limited": n_blas},
    }


def default_config() -> dict:
    return {"n_samples": 4856, "label_noise": 0.2, "epochs": 20,
            "learners": ["OM-ELM", "OM-2", "OMCL", "OMKC(S,D)", "OS-ELM"]}


def quick_config() -> dict:
    return {"n_samples": 400, "epochs": 5}


def run(config: dict, ctx: Any) -> dict:
    quick = int(config.get("n_samples", 4856)) < 1000
    return run_bench(n_samples=config["n_samples"], seed=ctx.seed, quick=quick, learners=config.get("learners"),
                     progress=ctx.progress, label_noise=config.get("label_noise"), epochs=config.get("epochs"))
