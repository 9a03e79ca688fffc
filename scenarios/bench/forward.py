"""``testbed bench forward``: per-sample cost of the forward models of paper 002 and of their pool of 20.

Paper 002 (section 5.1) reports that all its base models predict in under 0.2 ms. The benchmark
learns the pool of :mod:`learners.forward_pool` online on the synthetic two-link-arm babbling stream
of :func:`learners.forward_eval.synthetic_arm_sequences` (inputs ``[x, m]`` of 6 values, 4 targets),
then times, call by call over the next samples (predict, then learn, as in the experiment):

* every member's ``predict_one`` (validation included) and ``learn_one``;
* the pool's batched ``ForwardPool.predict`` in the learning loop (predict, learn, repeat: the figure
  that paper 002's "all base models predict in under 0.2 ms" is held to, as the median over the timed
  steps), against the same members called one by one, and ``ForwardPool.learn``, and their sum per
  step; the batched prediction again in a test run (predict, ``advance``, repeat: no learning between
  predictions, as on test data), with ``advance`` and the sum;
* each family batched on its own (a pool of that family's five members), predict and learn;
* the update of the heterogeneous ensemble's weights (eqs 2-4, ``EnsembleWeights.update``).

What the pool computes when a state is committed (in ``learn``, ``advance`` and ``reset_state``)
counts there, not in ``predict``: the reservoirs' recurrent term ``W s`` and leak term ``(1 - lr) s``,
the RARX models' shifted histories and the LWPRs' trusted fields packed for one product; ``predict``
adds the input's part (``W_in u``, the new regressor entries, the kernels). The per-step sums say what
a step costs in all.

Ratios are to baselines measured in the same run: one dense 100-unit ``tanh(W s + W_in u + b)``
step in plain numpy (the cheapest thing a reservoir model can do per sample), and, when reservoirpy is
installed, reservoirpy's ``Reservoir.step`` on each ESN's own reservoir (the peer). Per-call times
are medians (the machine may be shared: a median ignores the calls that were preempted), with the
means beside them; the pool's calls are also timed by the process's CPU time, which a preemption
does not lengthen (a learning step of some milliseconds is often preempted on a loaded machine).
The load average before and after is part of the result. BLAS runs single-threaded.
"""

from __future__ import annotations

import os
import time
import warnings
from typing import Any, Callable

import numpy as np

from learners.ensemble import EnsembleWeights
from learners.forward_eval import synthetic_arm_sequences
from learners.forward_pool import FAMILIES, build_pool, input_range

from .recognize import single_threaded_blas

__all__ = ["run_bench", "run", "default_config", "PAPER_POOL_PREDICT_US"]

#: paper 002, section 5.1: every base model predicts in under 0.2 ms
PAPER_POOL_PREDICT_US = 200.0


def default_config() -> dict:
    return {"quick": False, "n_warmup": 600, "n_timed": 300}


def _time_calls(fn: Callable[[np.ndarray], Any], inputs: np.ndarray) -> np.ndarray:
    out = np.empty(len(inputs))
    for k, u in enumerate(inputs):
        t0 = time.perf_counter()
        fn(u)
        out[k] = time.perf_counter() - t0
    return out * 1e6


def _load_average() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # not available on this platform
        return None


def _family_batched_us(fam: str, n_state: int, n_command: int, U: np.ndarray, Y: np.ndarray, n_warm: int,
                       seed: int) -> dict:
    """Median wall and CPU microseconds of ``predict`` and ``learn`` of a pool of one family alone."""
    span = input_range([(U[:n_warm], Y[:n_warm])])  # the LWPRs' norm_in, as the experiment sets it
    pool = build_pool(n_state, n_command, families=(fam,), seed=seed, input_range=span)
    for u, y in zip(U[:n_warm], Y[:n_warm]):
        pool.predict(u)
        pool.learn(u, y)
    n = len(U) - n_warm
    t = np.zeros((4, n))
    for k, (u, y) in enumerate(zip(U[n_warm:], Y[n_warm:])):
        t0, c0 = time.perf_counter(), time.process_time()
        pool.predict(u)
        t1, c1 = time.perf_counter(), time.process_time()
        pool.learn(u, y)
        t2, c2 = time.perf_counter(), time.process_time()
        t[:, k] = t1 - t0, c1 - c0, t2 - t1, c2 - c1
    med = np.median(t, axis=1) * 1e6
    return {"n_members": len(pool), "predict_us": float(med[0]), "predict_cpu_us": float(med[1]),
            "learn_us": float(med[2]), "learn_cpu_us": float(med[3])}


def _summary(us: np.ndarray) -> dict:
    return {"median_us": float(np.median(us)), "mean_us": float(np.mean(us))}


def _reservoirpy_step_us(reservoir: Any, U: np.ndarray) -> float | None:
    try:
        from reservoirpy.nodes import Reservoir as RpyReservoir
    except ImportError:
        return None
    node = RpyReservoir(units=reservoir.n_units, lr=reservoir.leak_rate, W=reservoir.W.copy(),
                        Win=reservoir.W_in.copy(), bias=reservoir.b.copy(), input_dim=reservoir.W_in.shape[1])
    node.step(U[0])
    return float(np.median(_time_calls(node.step, U)))


def _baseline_step_us(n_in: int, U: np.ndarray, seed: int) -> float:
    rng = np.random.default_rng(seed)
    W = rng.standard_normal((100, 100)) * 0.1
    W_in = rng.uniform(-1, 1, (100, n_in))
    b = rng.uniform(-0.2, 0.2, 100)
    s = np.zeros(100)
    return float(np.median(_time_calls(lambda u: np.tanh(W @ s + W_in @ u + b), U)))


def _time_pool(pool, twin, U, Y, n_warm: int, n_time: int, n_state: int, n_in: int, seed: int) -> dict:
    """Learn ``n_warm`` samples, then time the members one by one (on ``twin``), the batched pool with the
    ensemble update, the pool in a test run, each family's batch, the baseline step and reservoirpy's."""
    members = pool.members
    ens = EnsembleWeights(len(pool))
    with single_threaded_blas():
        for u, y in zip(U[:n_warm], Y[:n_warm]):
            preds = pool.predict(u)
            ens.update(preds, y)
            pool.learn(u, y)
            for m in twin.members:
                m.learn_one(u, y)
        timed_u, timed_y = U[n_warm:n_warm + n_time], Y[n_warm:n_warm + n_time]
        # members one by one (on the twin pool, which has learned the same samples)
        predict_us = np.zeros((len(members), n_time))
        learn_us = np.zeros((len(members), n_time))
        for k, (u, y) in enumerate(zip(timed_u, timed_y)):
            for i, m in enumerate(twin.members):
                t0 = time.perf_counter()
                m.predict_one(u)
                t1 = time.perf_counter()
                m.learn_one(u, y)
                t2 = time.perf_counter()
                predict_us[i, k] = (t1 - t0) * 1e6
                learn_us[i, k] = (t2 - t1) * 1e6
        # the batched pool and the ensemble update, on the same samples
        pool_predict, pool_learn, ens_update = np.zeros(n_time), np.zeros(n_time), np.zeros(n_time)
        pool_predict_cpu, pool_learn_cpu = np.zeros(n_time), np.zeros(n_time)
        for k, (u, y) in enumerate(zip(timed_u, timed_y)):
            t0, c0 = time.perf_counter(), time.process_time()
            preds = pool.predict(u)
            t1, c1 = time.perf_counter(), time.process_time()
            ens.update(preds, y)
            t2, c2 = time.perf_counter(), time.process_time()
            pool.learn(u, y)
            t3, c3 = time.perf_counter(), time.process_time()
            pool_predict[k], ens_update[k], pool_learn[k] = (t1 - t0) * 1e6, (t2 - t1) * 1e6, (t3 - t2) * 1e6
            pool_predict_cpu[k], pool_learn_cpu[k] = (c1 - c0) * 1e6, (c3 - c2) * 1e6
        peer_u = U[n_warm + n_time:n_warm + 2 * n_time]
        # prediction in a test run (the state advances, nothing learns), so no update evicts the
        # members' matrices from the cache between two predictions
        pool_only, pool_advance = np.zeros(n_time), np.zeros(n_time)
        for k, u in enumerate(peer_u):
            t0 = time.perf_counter()
            pool.predict(u)
            t1 = time.perf_counter()
            pool.advance(u)
            t2 = time.perf_counter()
            pool_only[k], pool_advance[k] = (t1 - t0) * 1e6, (t2 - t1) * 1e6
        baseline = _baseline_step_us(n_in, peer_u, seed)
        fam_u = np.concatenate([U[:n_warm], timed_u])
        fam_y = np.concatenate([Y[:n_warm], timed_y])
        batched = {f: _family_batched_us(f, n_state, n_in - n_state, fam_u, fam_y, n_warm, seed)
                   for f in dict.fromkeys(pool.families)}
        rpy: dict[str, Any] = {}
        for name, m in zip(pool.names, members):
            if name.startswith("esn-"):
                theirs = _reservoirpy_step_us(m.reservoir, peer_u)
                s = m.state.copy()
                ours = float(np.median(_time_calls(lambda u, m=m, s=s: m.reservoir.next_state(s, u), peer_u)))
                rpy[name] = {"units": m.reservoir.n_units, "ours_step_us": ours, "reservoirpy_step_us": theirs,
                             "reservoirpy_over_ours": None if theirs is None else theirs / ours}

    return {"predict_us": predict_us, "learn_us": learn_us, "pool_predict": pool_predict, "pool_learn": pool_learn,
            "ens_update": ens_update, "pool_predict_cpu": pool_predict_cpu, "pool_learn_cpu": pool_learn_cpu,
            "pool_only": pool_only, "pool_advance": pool_advance, "baseline": baseline, "batched": batched,
            "rpy": rpy}


def run_bench(seed: int = 0, quick: bool = False, n_warmup: int | None = None, n_timed: int | None = None) -> dict:
    """Time the pool's members, the batched pool and the ensemble update (module docstring).

    Returns ``per_model`` (name -> predict/learn medians and means in microseconds), ``per_family``
    (mean over the family's members of the median predict and learn, ratio to the baseline step, and
    ``batched``: the family's members as one pool), ``pool`` (batched predict, one-by-one predict,
    learn, CPU times, ensemble update; ratio to the paper's 0.2 ms), ``load_average``,
    ``baseline_step_us``, ``reservoirpy`` (per ESN: its step and ours, or None), ``table``,
    ``extra_tables`` and ``notes``.
    """
    n_warm = int(n_warmup if n_warmup is not None else (100 if quick else 600))
    n_time = int(n_timed if n_timed is not None else (60 if quick else 300))
    n_prim = int(np.ceil((n_warm + 2 * n_time) / 20)) + 1
    U, Y = synthetic_arm_sequences(n_prim, 20, seed=seed)
    n_state, n_in = Y.shape[1], U.shape[1]
    notes: list[str] = []
    load_before = _load_average()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # the LWPRs' inputs divided by the range of the samples learned before timing, as the experiment does
        span = input_range([(U[:n_warm], Y[:n_warm])])
        pool = build_pool(n_state, n_in - n_state, seed=seed, input_range=span)
        twin = build_pool(n_state, n_in - n_state, seed=seed, input_range=span)
    notes.extend(dict.fromkeys(str(w.message) for w in caught))
    t = _time_pool(pool, twin, U, Y, n_warm, n_time, n_state, n_in, seed)
    predict_us, learn_us, baseline, batched, rpy = t["predict_us"], t["learn_us"], t["baseline"], t["batched"], t["rpy"]
    pool_predict, pool_learn, ens_update = t["pool_predict"], t["pool_learn"], t["ens_update"]
    pool_predict_cpu, pool_learn_cpu = t["pool_predict_cpu"], t["pool_learn_cpu"]
    pool_only, pool_advance = t["pool_only"], t["pool_advance"]
    per_model = {name: {"family": fam, "predict": _summary(predict_us[i]), "learn": _summary(learn_us[i])}
                 for i, (name, fam) in enumerate(zip(pool.names, pool.families))}
    per_family = {}
    for fam in FAMILIES:
        idx = [i for i, f in enumerate(pool.families) if f == fam]
        if not idx:
            continue
        p = float(np.mean([np.median(predict_us[i]) for i in idx]))
        q = float(np.mean([np.median(learn_us[i]) for i in idx]))
        b = batched[fam]
        per_family[fam] = {"predict_us": p, "learn_us": q, "predict_over_baseline": p / baseline,
                           "learn_over_baseline": q / baseline, "batched": b,
                           "batched_predict_over_baseline": b["predict_us"] / baseline,
                           "batched_learn_over_baseline": b["learn_us"] / baseline}
    one_by_one = predict_us.sum(axis=0)
    # "predict" is the pool's prediction in the learning loop: the figure held to the paper's 0.2 ms
    pool_res = {"n_members": len(pool), "predict": _summary(pool_predict), "predict_one_by_one": _summary(one_by_one),
                "predict_without_learning": _summary(pool_only),
                "predict_cpu": _summary(pool_predict_cpu), "learn_cpu": _summary(pool_learn_cpu),
                "learn": _summary(pool_learn), "step_in_learning_loop": _summary(pool_predict + pool_learn),
                "advance": _summary(pool_advance), "step_in_test_run": _summary(pool_only + pool_advance),
                "ensemble_update": _summary(ens_update),
                "predict_over_paper": float(np.median(pool_predict)) / PAPER_POOL_PREDICT_US,
                "predict_under_paper": bool(np.median(pool_predict) < PAPER_POOL_PREDICT_US),
                "one_by_one_over_batched": float(np.median(one_by_one) / np.median(pool_predict))}
    rows = [[name, r["family"], round(r["predict"]["median_us"], 1), round(r["predict"]["mean_us"], 1),
             round(r["learn"]["median_us"], 1), round(r["learn"]["mean_us"], 1)] for name, r in per_model.items()]
    table = {"title": f"forward models: microseconds per call (median, mean over {n_time} samples)",
             "columns": ["model", "family", "predict med", "predict mean", "learn med", "learn mean"], "rows": rows}
    fam_table = {"title": f"per family (mean of members' medians) as ratios to a dense 100-unit numpy reservoir step "
                          f"({baseline:.1f} us)",
                 "columns": ["family", "predict us", "predict / step", "learn us", "learn / step"],
                 "rows": [[f, round(v["predict_us"], 1), round(v["predict_over_baseline"], 2), round(v["learn_us"], 1),
                           round(v["learn_over_baseline"], 2)] for f, v in per_family.items()]}
    batched_table = {"title": "per family batched: a pool of the family's members alone, microseconds per call for "
                              f"all of them (median; ratios to the {baseline:.1f} us step)",
                     "columns": ["family", "members", "predict us", "predict cpu us", "predict / step", "learn us",
                                 "learn cpu us", "learn / step"],
                     "rows": [[f, v["batched"]["n_members"], round(v["batched"]["predict_us"], 1),
                               round(v["batched"]["predict_cpu_us"], 1), round(v["batched_predict_over_baseline"], 2),
                               round(v["batched"]["learn_us"], 1), round(v["batched"]["learn_cpu_us"], 1),
                               round(v["batched_learn_over_baseline"], 2)] for f, v in per_family.items()]}
    def row(what: str, key: str, ratio: str = "") -> list:
        return [what, round(pool_res[key]["median_us"], 1), round(pool_res[key]["mean_us"], 1), ratio]

    def of_paper(key: str) -> str:
        return f"{pool_res[key]['median_us'] / PAPER_POOL_PREDICT_US:.2f} x paper's 0.2 ms"

    pool_table = {"title": f"pool of {len(pool)} (paper 002: all base models predict in under 0.2 ms); learn and "
                           "advance include the next step's W s, (1 - lr) s, RARX histories, LWPR packing",
                  "columns": ["what", "median us", "mean us", "ratio"],
                  "rows": [row("pool predict in the learning loop (predict, learn, repeat)", "predict",
                               of_paper("predict")),
                           row("pool predict in the learning loop, process CPU time", "predict_cpu",
                               of_paper("predict_cpu")),
                           row("pool predict, one by one (learning loop)", "predict_one_by_one",
                               f"{pool_res['one_by_one_over_batched']:.2f} x batched"),
                           row("pool learn (commits; computes the next step's state-only terms)", "learn"),
                           row("pool learn, process CPU time", "learn_cpu"),
                           row("pool step in the learning loop: predict + learn", "step_in_learning_loop"),
                           row("pool predict in a test run (predict, advance, repeat)", "predict_without_learning",
                               of_paper("predict_without_learning")),
                           row("pool advance in a test run (commits; the next step's state-only terms)", "advance"),
                           row("pool step in a test run: predict + advance", "step_in_test_run"),
                           row("ensemble weights update (eqs 2-4)", "ensemble_update")]}
    peer_rows = [[k, v["units"], round(v["ours_step_us"], 1),
                  "-" if v["reservoirpy_step_us"] is None else round(v["reservoirpy_step_us"], 1),
                  "-" if v["reservoirpy_over_ours"] is None else round(v["reservoirpy_over_ours"], 2)]
                 for k, v in rpy.items()]
    extra = [fam_table, batched_table, pool_table]
    if peer_rows:
        extra.append({"title": "reservoir step on the same matrices: ours vs reservoirpy (peer)",
                      "columns": ["model", "units", "ours us", "reservoirpy us", "reservoirpy / ours"],
                      "rows": peer_rows})
    if any(v["reservoirpy_step_us"] is None for v in rpy.values()):
        notes.append("reservoirpy is not installed: no peer timing (pip install reservoirpy)")
    med_loop, med_test = pool_res["predict"]["median_us"], pool_res["predict_without_learning"]["median_us"]
    notes.append(f"paper 002's 0.2 ms for all base models: the pool of {len(pool)} predicts in {med_loop:.1f} us "
                 f"in the learning loop (median over {n_time} steps; "
                 f"{'under' if pool_res['predict_under_paper'] else 'NOT under'} 0.2 ms) and in {med_test:.1f} us "
                 "in a test run")
    notes.append("the reservoirs' recurrent term W s and leak term (1 - lr) s, the RARX shifted histories and the "
                 "LWPRs' packed trusted fields are computed when a state is committed (learn, advance, reset_state) "
                 "and counted there, not in predict; the per-step sums hold both")
    notes.append(f"synthetic two-link arm babbling stream; {n_warm} samples learned before timing, {n_time} timed; "
                 "medians ignore preempted calls on a shared machine, means include them")
    load = {"before": load_before, "after": _load_average()}
    if load_before is not None:
        notes.append(f"load average (1, 5, 15 min) before {load['before']}, after {load['after']} on "
                     f"{os.cpu_count()} CPUs")
    return {"benchmark": "forward", "per_model": per_model, "per_family": per_family, "pool": pool_res,
            "baseline_step_us": baseline, "load_average": load, "reservoirpy": rpy, "table": table,
            "extra_tables": extra, "notes": notes,
            "config": {"seed": seed, "quick": quick, "n_warmup": n_warm, "n_timed": n_time}}


def run(config: dict, ctx: Any) -> dict:
    """Scenario entry point: :func:`run_bench` with the context's seed."""
    return run_bench(seed=ctx.seed, quick=bool(config.get("quick", False)))
