"""Timing of OEW and Exponential Weights rounds at the paper's dictionary size and at a large one.

The paper (``shared/seeds/001``, Table I) reports 0.128 s for 50 OEW rounds (M = 20, K = 15 objects,
1000 samples of a 7-channel glove, a 2.9 GHz machine). :func:`run_bench` times rounds of
:class:`learners.oew.OptimisticExponentialWeights` and :class:`learners.oew.ExponentialWeights` on
a synthetic grasp dictionary (:func:`synthetic_grasps`) with K = 15 and K = 1000 objects and states
each time against that figure. It also reports how many rounds each needs to put 0.9 of its belief
on the true object, over several seeds, as Fig. 5 of the paper compares them.

The synthetic dictionary stands in for the glove recordings: each object has a pressure level per
channel and an object-specific slow modulation (regrips, tremor), each individual a grip gain and a
smooth change of that gain over the grasp (assumption (ii) of section II), plus sensor noise.
Numbers are in units of a channel's full scale (the glove's ADC range is not given in the paper).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from learners.base import as_generator
from learners.oew import ExponentialWeights, OptimisticExponentialWeights, rounds_to_concentrate
from learners.offline import (
    PAPER_GAMMA_RANGE,
    KernelSVM,
    LinearSVM,
    LogisticRegression,
    dictionary_samples,
    select_kernel_parameter,
)

__all__ = ["synthetic_grasps", "scaled_copy", "run_bench", "run_tables", "default_config", "quick_config", "run"]

#: glove sampling rate, section III-A of the paper
GLOVE_RATE_HZ = 250.0
#: seconds in the paper's OEW column of Tables I and II, 50 rounds of M = 20
PAPER_OEW_50_ROUNDS_S = 0.128


def synthetic_grasps(n_objects: int, n_individuals: int, rng: np.random.Generator | int, n_samples: int = 1000,
                     n_channels: int = 7, rate_hz: float = GLOVE_RATE_HZ, noise_std: float = 0.02,
                     similar_pairs: int = 0, similarity: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A synthetic stable-grasp dictionary: ``(refs (N, T, C), object_ids (N,), templates (K, T, C))``.

    ``N = n_objects * n_individuals``; entry ``n`` is object ``n // n_individuals``. Defaults follow
    section III-A: 1000 samples of 7 channels at 250 Hz (4 s). ``noise_std`` is additive Gaussian
    sensor noise in full-scale units. The first ``similar_pairs`` objects after object 0 are made
    near copies of objects ``0, 1, ...`` (relative difference ``similarity``), the bottle/flask case
    of section III-C: object ``2j + 1`` resembles object ``2j``.
    """
    rng = as_generator(rng)
    t_s = np.arange(n_samples) / rate_hz
    templates = np.empty((n_objects, n_samples, n_channels))
    for k in range(n_objects):
        # which taxels the object presses and how hard: a grasp touches most but not all pads
        level = rng.uniform(0.2, 1.0, n_channels) * (rng.random(n_channels) < 0.8)
        onset_s = rng.uniform(0.05, 0.4, n_channels)
        ramp = 1.0 - np.exp(-np.clip(t_s[:, None] - onset_s[None, :], 0.0, None) / 0.08)
        # object-specific slow modulation (regrip, tremor): 0.3-2 Hz, up to 25 % of the level
        freq_hz = rng.uniform(0.3, 2.0, (3, n_channels))
        phase = rng.uniform(0.0, 2 * np.pi, (3, n_channels))
        amp = rng.uniform(0.05, 0.25, (3, n_channels)) / 3.0
        modulation = 1.0 + np.sum(amp[:, None, :] * np.sin(2 * np.pi * freq_hz[:, None, :] * t_s[None, :, None]
                                                            + phase[:, None, :]), axis=0)
        templates[k] = level * ramp * modulation
    for j in range(min(similar_pairs, n_objects // 2)):
        a, b = 2 * j, 2 * j + 1
        templates[b] = templates[a] * (1.0 + similarity * rng.standard_normal((1, n_channels))) \
            + similarity * 0.1 * rng.standard_normal((n_samples, n_channels))
    refs = np.empty((n_objects * n_individuals, n_samples, n_channels))
    ids = np.repeat(np.arange(n_objects), n_individuals)
    for n in range(refs.shape[0]):
        refs[n] = scaled_copy(templates[ids[n]], rng, rate_hz=rate_hz, noise_std=noise_std)
    return refs, ids, templates


def scaled_copy(signal: np.ndarray, rng: np.random.Generator | int, rate_hz: float = GLOVE_RATE_HZ,
                gain_range: tuple[float, float] = (0.6, 1.6), gain_wobble: float = 0.15,
                channel_spread: float = 0.05, noise_std: float = 0.02) -> np.ndarray:
    """``signal (T, C)`` as gripped by another individual: a random grip gain (``gain_range``) that
    varies smoothly over the grasp (relative amplitude ``gain_wobble`` at 0.1-0.5 Hz), a small
    per-channel difference of hands (relative std ``channel_spread``) and additive noise
    (``noise_std``, full-scale units)."""
    rng = as_generator(rng)
    n_samples, n_channels = signal.shape
    t_s = np.arange(n_samples) / rate_hz
    gain = rng.uniform(*gain_range) * (1.0 + gain_wobble * np.sin(2 * np.pi * rng.uniform(0.1, 0.5) * t_s
                                                                  + rng.uniform(0, 2 * np.pi)))
    hand = 1.0 + channel_spread * rng.standard_normal(n_channels)
    return gain[:, None] * signal * hand[None, :] + noise_std * rng.standard_normal((n_samples, n_channels))


def _time_rounds(learner_cls, refs: np.ndarray, ids: np.ndarray, unknown: np.ndarray, M: int,
                 repeats: int) -> float:
    """Best-of-``repeats`` wall time in seconds for all rounds of one learner (construction excluded)."""
    best = np.inf
    n_rounds = unknown.shape[0] // M
    for _ in range(repeats):
        learner = learner_cls(refs, ids, M=M)
        start = time.perf_counter()
        for r in range(n_rounds):
            learner.update(unknown[r * M:(r + 1) * M])
        best = min(best, time.perf_counter() - start)
    return best / n_rounds


def _concentration(seed: int, n_objects: int, n_individuals: int, M: int, threshold: float) -> dict:
    rng = np.random.default_rng(seed)
    refs, ids, templates = synthetic_grasps(n_objects, n_individuals, rng)
    target = int(rng.integers(n_objects))
    unknown = scaled_copy(templates[target], rng)
    out: dict = {"seed": seed, "target": target}
    for name, learner in (("oew", OptimisticExponentialWeights(refs, ids, M=M)),
                          ("ew", ExponentialWeights(refs, ids, M=M)),
                          ("ew_anytime", ExponentialWeights(refs, ids, M=M, eta="anytime"))):
        beliefs = learner.run(unknown)
        out[name] = {"rounds": rounds_to_concentrate(beliefs, target, threshold),
                     "final_p_true": float(beliefs[-1, target])}
    return out


def run_bench(seed: int = 0, quick: bool = False) -> dict:
    """Seconds per OEW and EW round at K = 15 and K = 1000, against the paper's 0.128 s / 50 rounds.

    Returns a dict with ``timing`` (one row per K: ``oew_round_s``, ``ew_round_s``,
    ``oew_50_rounds_s``, ``ratio_to_paper`` = our 50 rounds / 0.128 s), ``concentration`` (rounds
    to belief 0.9 on the true object for OEW, EW with the adaptive step and EW with the anytime step,
    per seed) and the configuration. ``quick`` shortens the K = 1000 dictionary and the seed sweep.
    """
    M = 20
    n_individuals = 3
    sizes = (15, 200) if quick else (15, 1000)
    repeats = 2 if quick else 5
    timing = []
    for k in sizes:
        rng = np.random.default_rng(seed + k)
        refs, ids, templates = synthetic_grasps(k, n_individuals, rng)
        unknown = scaled_copy(templates[0], rng)
        oew_s = _time_rounds(OptimisticExponentialWeights, refs, ids, unknown, M, repeats)
        ew_s = _time_rounds(ExponentialWeights, refs, ids, unknown, M, repeats)
        timing.append({"n_objects": k, "n_entries": int(refs.shape[0]), "M": M, "oew_round_s": oew_s,
                       "ew_round_s": ew_s, "oew_50_rounds_s": 50 * oew_s,
                       "ratio_to_paper": 50 * oew_s / PAPER_OEW_50_ROUNDS_S})
    n_seeds = 3 if quick else 10
    concentration = [_concentration(seed + s, 15, n_individuals, M, 0.9) for s in range(n_seeds)]
    return {"timing": timing, "concentration": concentration,
            "config": {"seed": seed, "quick": quick, "M": M, "n_individuals": n_individuals,
                       "paper_oew_50_rounds_s": PAPER_OEW_50_ROUNDS_S}}


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _oew_probabilities(refs, ids, unknown, M, prior=None) -> tuple[np.ndarray, float]:
    def go():
        learner = OptimisticExponentialWeights(refs, ids, M=M, prior=prior)
        learner.run(unknown)
        return learner.belief
    return _timed(go)


def _offline(model, X, y, unknown, n_objects) -> tuple[np.ndarray, float]:
    def go():
        p = model.fit(X, y).object_probabilities(unknown)
        return np.array([p.get(k, 0.0) for k in range(n_objects)])
    return _timed(go)


def run_tables(seed: int = 0, quick: bool = False) -> dict:
    """Synthetic counterparts of Tables I and II: probability of the true object and seconds per method.

    Table I: 15 dissimilar objects, the unknown is a new individual's grasp of object 0 (the book);
    OEW with a uniform prior, Exponential Weights, and the offline L-SVM, K-SVM (RBF, parameter
    searched over [0.001, 1000] on a held-out individual) and LR, trained on the dictionary samples
    and applied to the 1000 unknown samples with the section III-B vote. Table II: object 1 is a near
    copy of object 0 (the flask and the bottle); U-OEW (uniform prior), NU-OEW (prior three times
    heavier on the bottle), L-SVM, P-SVM (degree searched over 2..4), G-SVM. Offline times include
    fitting and prediction for the selected parameter; ``search_s`` is the parameter search.
    """
    M, n_objects, n_individuals = 20, 15, 3
    low, high = np.log10(PAPER_GAMMA_RANGE)
    gammas = np.logspace(low, high, 4 if quick else 7).tolist()  # the paper's [0.001, 1000], log-spaced
    degrees = [2, 3] if quick else [2, 3, 4]
    max_train = 300 if quick else 1000
    out: dict = {}
    for table, similar in (("I", 0), ("II", 1)):
        rng = np.random.default_rng(seed + (0 if table == "I" else 1))
        refs, ids, templates = synthetic_grasps(n_objects, n_individuals, rng, similar_pairs=similar)
        unknown = scaled_copy(templates[0], rng)
        X, y, groups = dictionary_samples(refs, ids)
        rows: dict = {}
        rows["OEW" if table == "I" else "U-OEW"] = _oew_probabilities(refs, ids, unknown, M)
        if table == "I":
            ew = ExponentialWeights(refs, ids, M=M)
            rows["EW"] = _timed(lambda: (ew.run(unknown), ew.belief)[1])  # noqa: B023 (called at once)
        else:
            prior = np.ones(n_objects)
            prior[0] = 3.0
            rows["NU-OEW"] = _oew_probabilities(refs, ids, unknown, M, prior=prior)
        rows["L-SVM"] = _offline(LinearSVM(seed=seed), X, y, unknown, n_objects)
        searches = [("K-SVM" if table == "I" else "G-SVM", "rbf", "gamma", gammas)]
        if table == "II":
            searches.insert(0, ("P-SVM", "poly", "degree", degrees))
        search_s: dict = {}
        for name, kernel, param, values in searches:
            def make(v, kernel=kernel, param=param):
                return KernelSVM(kernel, **{param: v}, max_train=max_train, seed=seed)
            (best, scores), search_s[name] = _timed(
                lambda: select_kernel_parameter(make, values, X, y, groups, seed))  # noqa: B023 (called at once)
            rows[name] = _offline(make(best), X, y, unknown, n_objects)
            search_s[name + " " + param] = best
        if table == "I":
            rows["LR"] = _offline(LogisticRegression(seed=seed), X, y, unknown, n_objects)
        out[table] = {name: {"p_true": float(p[0]), "p_similar": float(p[1]), "p_others": float(1.0 - p[0] - p[1]),
                             "time_s": float(dt)} for name, (p, dt) in rows.items()}
        out[table]["search"] = search_s
    return out


# -- scenario interface (scenarios/base.py) ---------------------------------------------------
def default_config() -> dict:
    return {"quick": False, "tables": True}


def quick_config() -> dict:
    return {"quick": True, "tables": False}


def _fmt_rounds(value: Any) -> str:
    return "never" if value is None else str(value)


def run(config: dict, ctx: Any) -> dict:
    """Scenario entry point: :func:`run_bench` with the context's seed, as a table and notes."""
    results = run_bench(seed=ctx.seed, quick=bool(config.get("quick", False)))
    rows = [[r["n_objects"], r["n_entries"], r["M"], round(r["oew_round_s"] * 1e3, 4), round(r["ew_round_s"] * 1e3, 4),
             round(r["oew_50_rounds_s"], 5), round(r["ratio_to_paper"], 4)] for r in results["timing"]]
    results["table"] = {"title": "OEW / EW time per round (paper: 0.128 s for 50 OEW rounds, K = 15, M = 20)",
                        "columns": ["K", "entries", "M", "OEW ms/round", "EW ms/round", "OEW 50 rounds s",
                                    "ratio to paper"],
                        "rows": rows}
    conc = results["concentration"]
    oew_faster = sum(1 for c in conc if c["oew"]["rounds"] is not None
                     and (c["ew"]["rounds"] is None or c["oew"]["rounds"] < c["ew"]["rounds"]))
    results["notes"] = [
        "timings are on this machine, not the paper's 2.9 GHz one; the dictionary is synthetic",
        "timing: the paper's 0.128 s for 50 rounds at K = 15 includes its own implementation and machine; here"
        f" 50 rounds take {results['timing'][0]['oew_50_rounds_s']:.4f} s at K = 15 and"
        f" {results['timing'][-1]['oew_50_rounds_s']:.4f} s at K = {results['timing'][-1]['n_objects']}",
        f"OEW reached belief 0.9 on the true object in fewer rounds than EW (same adaptive step) in "
        f"{oew_faster} of {len(conc)} seeds; rounds OEW/EW/EW-anytime per seed: "
        + ", ".join(f"{_fmt_rounds(c['oew']['rounds'])}/{_fmt_rounds(c['ew']['rounds'])}/"
                    f"{_fmt_rounds(c['ew_anytime']['rounds'])}" for c in conc),
        "OEW's lead over EW comes from its optimistic step alone (with the same step sizes its belief is EW's one"
        " round later); EW with the textbook anytime step sqrt(8 ln K / t), which is larger than Algorithm 1's"
        " adaptive step, concentrates in "
        + ("fewer" if all(c["ew_anytime"]["rounds"] is not None and c["oew"]["rounds"] is not None
                          and c["ew_anytime"]["rounds"] < c["oew"]["rounds"] for c in conc) else "not always fewer")
        + " rounds than OEW on this data",
    ]
    if config.get("tables", False):
        tables = run_tables(seed=ctx.seed, quick=bool(config.get("quick", False)))
        results["tables"] = tables
        for name, table in tables.items():
            results["notes"].append(f"Table {name} (synthetic): " + "; ".join(
                f"{method} p_true {row['p_true']:.3f} p_similar {row['p_similar']:.3f} {row['time_s']:.3f} s"
                for method, row in table.items() if method != "search"))
        results["notes"].append(
            "Table II (synthetic): the flask differs from the bottle by a 5 % change of the per-channel pressure"
            " pattern; sample-wise offline classifiers can exploit such a level difference, while the"
            " scale-invariant loss over M samples mostly removes it, so OEW needs the prior to separate them"
            " (as in the paper), but the kernel SVMs here separate them better than the paper's did")
    return results
