"""``testbed identify``: internal-force estimation from the shoulder F/T sensor (paper 003).

The arm makes random point-to-point moves (bell-shaped velocity, constant duration, collision-free);
40 000 samples of (q, qdot, qddot, F/T) at 50 Hz are shuffled and split in halves. Training subsets
of increasing size come from the first half, the second half is the common test set. Estimators:

- ``model_cad``: the rigid-body regressor of ``arm4.xml`` (Pinocchio) with the nominal CAD parameters;
- ``model_wls``: the same regressor, base parameters identified by weighted least squares
  (eqs. 1.9-1.11); ``model_rls``: its recursive, per-sample version;
- ``lssvm``: LS-SVM with RBF kernel, one machine per axis, exact leave-one-out model selection
  (eqs. 1.13-1.15);
- ``network``: one hidden layer of tanh units trained by Levenberg-Marquardt (eqs. 1.16-1.19).

Inputs P = q, PV = (q, qdot), PVA = (q, qdot, qddot), PA = (q, qddot); the regressor gets the same
information (missing derivatives set to zero). NMSE = MSE / variance per axis, averaged over the six
axes, on the test half. Then Euclidean against random subsampling (section 1.4.3) for LS-SVM on P
and PVA, and external-contact detection ``x_E = x - x_I`` on a run where the arm is pushed.

Cost. The fits are independent: with ``--workers N`` they run in a process pool (one BLAS thread
per worker, longest first), every seed drawn beforehand in the serial order, so the numbers do not
depend on N. A learner with a training cap (``lssvm.max_train_size``, ``network.max_train_size``)
is fitted once at the smallest size at or past its cap, and the larger sizes reuse that fit (the
table's ``fit_at`` column says where). The detection run uses the estimators fitted for the curves
at the largest size, not new ones.
"""

from __future__ import annotations

import time

import numpy as np

from agents.identification import ARM_PRESETS, collect_identification_data, push_schedule
from learners.linear_id import RecursiveLeastSquares, weighted_least_squares
from learners.lm_network import LMNetwork
from learners.lssvm import LSSVMRegressor
from learners.metrics import nmse, nmse_per_axis
from learners.subsample import euclidean_subset_of_size
from sim.arm_dynamics import ArmDynamics
from sim.recorder import blueprint_for

from .base import RunContext
from .parallel import check_workers, parallel_map

INPUTS = ("P", "PV", "PVA", "PA")
METHODS = ("model_cad", "model_wls", "model_rls", "lssvm", "network")
AXES = ("fx", "fy", "fz", "tx", "ty", "tz")


def default_config() -> dict:
    return {
        "arm": "realistic",  # "rigid": the rigid-body model is exact; "realistic": see agents.identification
        "n_samples": 40000,
        "rate_hz": 50.0,
        "move_duration_s": 4.0,
        "window": 35,
        "train_sizes": [5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000],
        "inputs": list(INPUTS),
        "methods": list(METHODS),
        # LS-SVM: LOO selection on at most selection_size samples, final machines on at most
        # max_train_size samples (O(n^3) solve; see learners.lssvm)
        "lssvm": {"selection_size": 1500, "max_train_size": 5000},
        # network: hidden sizes searched on a validation split; trained on at most max_train_size
        "network": {"hidden_sizes": [5, 20, 50, 100, 150], "max_epochs": 100, "max_train_size": 2000},
        "subsampling": {"inputs": ["P", "PVA"], "sizes": [20, 50, 100, 200, 500, 1000, 2000]},
        "detection": {"duration_s": 240.0, "n_pushes": 60, "magnitudes_n": [0.5, 1.0, 2.0, 4.0, 8.0],
                      "push_duration_s": 0.6, "false_alarm_quantile": 0.999, "input": "PVA",
                      "reliable_rate": 0.9},
        "stream_overrides": [],
    }


def quick_config() -> dict:
    return {
        "n_samples": 2000,
        "train_sizes": [10, 50, 200, 1000],
        "lssvm": {"selection_size": 200, "max_train_size": 1000},
        "network": {"hidden_sizes": [5, 20], "max_epochs": 30, "max_train_size": 300},
        "subsampling": {"inputs": ["P", "PVA"], "sizes": [20, 100]},
        "detection": {"duration_s": 40.0, "n_pushes": 12},
    }


def add_arguments(parser) -> None:
    parser.add_argument("--arm", choices=list(ARM_PRESETS), default=None,
                        help="arm preset: realistic (default) or rigid (the rigid-body model is exact)")


def config_from_args(config: dict, args) -> dict:
    if getattr(args, "arm", None):
        config["arm"] = args.arm
    return config


class _Regressors:
    """Base-parameter regressor matrices of a data set, per input space (computed once each)."""

    def __init__(self, dyn: ArmDynamics, base, data):
        self.dyn, self.base, self.data = dyn, base, data
        self._full: dict[str, np.ndarray] = {}

    def full(self, kind: str) -> np.ndarray:
        if kind not in self._full:
            self._full[kind] = self.dyn.sensor_regressor_batch(*self.data.state(kind))
        return self._full[kind]

    def base_regressor(self, kind: str) -> np.ndarray:
        return self.base.regressor(self.full(kind))


class _Estimator:
    """A fitted estimator of the internal wrench ``x_I``; picklable, so a worker can hand it back.

    ``predict(data, regressors)`` gives the estimate for any data set (the test half, a fresh
    trajectory) with its :class:`_Regressors`.
    """

    def __init__(self, method: str, kind: str, model):
        self.method, self.kind, self.model = method, kind, model

    def predict(self, data, reg) -> np.ndarray:
        if self.method == "model_cad":
            return reg.full(self.kind) @ self.model
        if self.method in ("model_wls", "model_rls"):
            return self.model.predict(reg.base_regressor(self.kind))
        return self.model.predict(data.inputs(self.kind))


def _fit(method, kind, cfg, train, reg_train, idx, seed, theta_cad) -> tuple[_Estimator, float]:
    """Train ``method`` on the training samples ``idx``; returns ``(estimator, fit_s)``."""
    y = train.wrench[idx]
    t0 = time.perf_counter()
    if method == "model_cad":
        model = theta_cad
    elif method == "model_wls":
        model = weighted_least_squares(reg_train.base_regressor(kind)[idx], y)
    elif method == "model_rls":
        D = reg_train.base_regressor(kind)[idx]
        # the per-axis weights of the batch fit (eq. 1.9), scaled to at most 1 so the prior
        # covariance means the same whatever the force and torque units
        weights = weighted_least_squares(D, y).weights
        model = RecursiveLeastSquares(n_regressors=D.shape[2], weights=weights / weights.max(), initial_cov=1e6)
        # only the estimate after the last sample is used: blocks of samples (the same recursion in
        # exact arithmetic, see rls_block_update), the first ones one at a time
        model.learn_block(D, y, block=16, single_first=50)
    elif method in ("lssvm", "network"):
        X = train.inputs(kind)[idx]
        if method == "lssvm":
            model = LSSVMRegressor(selection_size=cfg["lssvm"]["selection_size"],
                                   max_train_size=cfg["lssvm"]["max_train_size"], seed=seed)
        else:
            cap = cfg["network"]["max_train_size"]
            if len(X) > cap:
                keep = np.random.default_rng(seed).choice(len(X), size=cap, replace=False)
                X, y = X[keep], y[keep]
            model = LMNetwork(hidden_sizes=tuple(cfg["network"]["hidden_sizes"]),
                              max_epochs=cfg["network"]["max_epochs"],
                              validation_fraction=0.2 if len(X) >= 10 else 0.0, seed=seed)
        model.fit(X, y)
    else:
        raise ValueError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    return _Estimator(method, kind, model), time.perf_counter() - t0


def train_cap(method: str, cfg: dict) -> int | None:
    """The most samples ``method`` is trained on (None: all), from the configuration."""
    return int(cfg[method]["max_train_size"]) if method in ("lssvm", "network") else None


def serving_size(method: str, n: int, sizes: list[int], cfg: dict) -> int:
    """The training size whose fit stands for size ``n``.

    Past its cap a learner trains on ``cap`` samples whatever the size, so every size above the
    smallest one at or past the cap reuses that fit instead of drawing another subset of the same size.
    """
    cap = train_cap(method, cfg)
    if cap is None or n <= cap:
        return n
    return min(s for s in sizes if s >= cap)


class _FitContext:
    """What every fit needs (the data halves, the base parameters, the configuration): sent once per worker.

    The regressor matrices are computed where they are used (in each worker, once per input space),
    not shipped: they are large at full size and cheap to recompute.
    """

    def __init__(self, config, train, test, base, theta_cad, variance):
        self.config, self.train, self.test = config, train, test
        self.base, self.theta_cad, self.variance = base, theta_cad, variance
        self._regs = None

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_regs"] = None
        return state

    def regressors(self) -> tuple[_Regressors, _Regressors]:
        if self._regs is None:
            dyn = ArmDynamics()  # the nominal (CAD) model of arm4.xml: what the analytic approach knows
            self._regs = (_Regressors(dyn, self.base, self.train), _Regressors(dyn, self.base, self.test))
        return self._regs


def _fit_task(fc: _FitContext, task: tuple) -> dict:
    """One independent fit (run in a worker): a learning-curve point or a subsampling comparison.

    ``("curve", method, kind, n, seed, keep)``: train on the first ``n`` training samples; with
    ``keep`` the estimator and its test predictions come back too.
    ``("euclidean", kind, n, subset_seed, seed)`` / ``("random", kind, n, seed)``: LS-SVM on an
    Euclidean subset of size ``n`` or on the first ``n`` samples.
    """
    reg_train, reg_test = fc.regressors()
    out: dict = {}
    if task[0] == "curve":
        _, method, kind, n, seed, keep = task
        idx = np.arange(n)  # the first half is shuffled, so its first n samples are a random subset
    elif task[0] == "euclidean":
        _, kind, n, subset_seed, seed = task
        method, keep = "lssvm", False
        idx, thr = euclidean_subset_of_size(fc.train.inputs(kind), n, seed=subset_seed)
        out["threshold"] = float(thr)
    elif task[0] == "random":
        _, kind, n, seed = task
        method, keep, idx = "lssvm", False, np.arange(n)
    else:
        raise ValueError(f"identify: unknown fit task {task[0]!r}")
    estimator, fit_s = _fit(method, kind, fc.config, fc.train, reg_train, idx, seed, fc.theta_cad)
    t1 = time.perf_counter()
    pred = estimator.predict(fc.test, reg_test)
    predict_s = time.perf_counter() - t1
    out.update(nmse=nmse(fc.test.wrench, pred, fc.variance),
               times={"fit_s": fit_s, "predict_s_per_sample": predict_s / len(fc.test.t_s)})
    if keep:
        out.update(estimator=estimator, pred=pred)
    return out


def _task_weight(task: tuple, cfg: dict) -> float:
    """Rough relative cost of a fit task, to start the longest first (LS-SVM and LM grow fast with n)."""
    method, n = (task[1], task[3]) if task[0] == "curve" else ("lssvm", task[2])
    cap = train_cap(method, cfg)
    n = min(n, cap) if cap else n
    if method == "network":
        return 4.0 * n
    if method == "lssvm":
        return n * min(n, cfg["lssvm"]["selection_size"]) / 1000.0 + 1.0
    return n / 100.0


def run(config: dict, ctx: RunContext) -> dict:
    rng_data, rng_split, rng_base, rng_push, rng_learn = ctx.rng.spawn(5)
    rec = ctx.recorder
    workers = check_workers(getattr(ctx, "workers", 1), "identify --workers")
    methods = [m for m in config["methods"] if m in METHODS]
    unknown = sorted(set(config["methods"]) - set(METHODS)) + sorted(set(config["inputs"]) - set(INPUTS))
    if unknown:
        raise ValueError(f"identify: unknown methods/inputs {unknown}; methods: {', '.join(METHODS)}; "
                         f"inputs: {', '.join(INPUTS)}")
    ctx.log.info("collecting %d samples on the %s arm", config["n_samples"], config["arm"])
    data, scene, specs = collect_identification_data(config["arm"], config["n_samples"], rng_data,
                                                 rate_hz=config["rate_hz"], move_duration_s=config["move_duration_s"],
                                                 window=config["window"], progress=ctx.progress,
                                                 stream_overrides=config["stream_overrides"])
    order = rng_split.permutation(len(data.t_s))
    half = len(order) // 2
    train, test = data.subset(order[:half]), data.subset(order[half:])
    sizes = [s for s in config["train_sizes"] if s <= half]
    dyn = ArmDynamics()  # the nominal (CAD) model of arm4.xml: what the analytic approach knows
    base = dyn.base_parameters(rng_base)
    theta_cad = dyn.true_parameters()
    variance = test.wrench.var(axis=0)
    fc = _FitContext(config, train, test, base, theta_cad, variance)
    det_cfg = config["detection"]
    det_kind = det_cfg["input"]
    detecting = det_cfg["duration_s"] > 0 and det_cfg["n_pushes"] > 0

    # every seed is drawn here, in the order a serial run draws them, so any number of workers gives
    # the same numbers; a fit that a capped size reuses keeps its seed unused
    jobs = [(m, k, n, int(rng_learn.integers(2**31))) for m in methods for k in config["inputs"] for n in sizes]
    tasks: list[tuple] = []
    curve_task: dict = {}
    for m, k, n, seed in jobs:
        if serving_size(m, n, sizes, config) == n:
            keep = n == serving_size(m, sizes[-1], sizes, config) and k in (config["inputs"][-1], det_kind)
            curve_task[(m, k, n)] = len(tasks)
            tasks.append(("curve", m, k, n, seed, keep))
    sub_plan: list[tuple] = []
    if "lssvm" in methods:
        sel = min(config["lssvm"]["selection_size"], config["lssvm"]["max_train_size"])
        for kind in config["subsampling"]["inputs"]:
            for n in [s for s in config["subsampling"]["sizes"] if s <= half]:
                subset_seed, seed_e, seed_r = (int(rng_learn.integers(2**31)) for _ in range(3))
                e = len(tasks)
                tasks.append(("euclidean", kind, n, subset_seed, seed_e))
                if (("lssvm", kind, n) in curve_task and n <= sel):
                    r = curve_task[("lssvm", kind, n)]  # the same samples, and no subset drawn: the same fit
                else:
                    r = len(tasks)
                    tasks.append(("random", kind, n, seed_r))
                sub_plan.append((kind, n, e, r))
    det_task: dict = {}
    if detecting:
        n_det = sizes[-1]
        for m in methods:
            seed = int(rng_learn.integers(2**31))
            key = (m, det_kind, serving_size(m, n_det, sizes, config))
            if key in curve_task:
                det_task[m] = curve_task[key]  # detection uses the estimator the curve fitted
            else:
                det_task[m] = len(tasks)
                tasks.append(("curve", m, det_kind, key[2], seed, True))
    outcomes = parallel_map(_fit_task, tasks, workers, shared=fc, progress=ctx.progress, desc="training",
                            weights=[_task_weight(t, config) for t in tasks])

    nmse_table: dict = {m: {k: {} for k in config["inputs"]} for m in methods}
    timing: dict = {m: {} for m in methods}
    best_models: dict = {}
    for m, k, n, _ in jobs:
        out = outcomes[curve_task[(m, k, serving_size(m, n, sizes, config))]]
        nmse_table[m][k][n] = out["nmse"]
        if n == sizes[-1]:
            timing[m][k] = out["times"]
            if "pred" in out:
                best_models[(m, k)] = out["pred"]

    # Euclidean vs random subsampling for LS-SVM (section 1.4.3)
    subsampling: dict = {}
    for kind, n, e, r in sub_plan:
        v = subsampling.setdefault(kind, {"random": {}, "euclidean": {}, "threshold": {}})
        v["euclidean"][n] = outcomes[e]["nmse"]
        v["threshold"][n] = outcomes[e]["threshold"]
        v["random"][n] = outcomes[r]["nmse"]

    estimators = {m: (outcomes[i]["estimator"], outcomes[i]["pred"]) for m, i in det_task.items()}
    detection = _detection(config, ctx, scene, specs, methods, test, dyn, base, rng_push, variance,
                           estimators) if detecting else None
    _record_curves(rec, nmse_table, sizes, subsampling)
    if rec.enabled:
        # NMSE curves live on the train_size timeline, where the layout opens (paper 003 Figs. 1.3-1.7);
        # the detection run is on sim_time: switch the time panel to sim_time to see it
        plots = [{"name": f"{k}: log10 NMSE vs train_size (Figs. 1.3-1.6)", "paths": [f"metrics/nmse/{k}"]}
                 for k in config["inputs"]]
        plots += [{"name": f"{k} LS-SVM subsets: log10 NMSE vs train_size (Fig. 1.7)",
                   "paths": [f"metrics/subsampling/{k}"]} for k in subsampling]
        rec.send_blueprint(blueprint_for(plots=plots, images=(), world=None, timeline="train_size"))

    caps = {m: serving_size(m, sizes[-1], sizes, config) for m in methods
            if serving_size(m, sizes[-1], sizes, config) != sizes[-1]}
    rows = [[m, k] + [nmse_table[m][k].get(n) for n in sizes] + [caps.get(m, "-")]
            for m in methods for k in config["inputs"]]
    table = {"title": f"NMSE on the test half ({config['arm']} arm, {len(test.t_s)} test samples) vs training size"
                      + ("; past 'fit_at' a learner trains on its capped subset, so the larger sizes repeat the "
                         "fit at that size" if caps else ""),
             "columns": ["method", "input"] + [str(n) for n in sizes] + ["fit_at"], "rows": rows}
    timing_rows = [[m, k, timing[m][k]["fit_s"], 1e6 * timing[m][k]["predict_s_per_sample"]]
                   for m in methods for k in config["inputs"] if k in timing[m]]
    extra = [{"title": f"run time at {sizes[-1]} training samples"
                       + (f" (fitted at {', '.join(f'{m}: {n}' for m, n in caps.items())})" if caps else ""),
              "columns": ["method", "input", "train_s", "predict_us_per_sample"], "rows": timing_rows}]
    if subsampling:
        extra.append({"title": "LS-SVM: Euclidean vs random subsampling (NMSE)",
                      "columns": ["input", "size", "random", "euclidean", "threshold_t"],
                      "rows": [[k, n, v["random"][n], v["euclidean"][n], v["threshold"][n]]
                               for k, v in subsampling.items() for n in v["random"]]})
    if detection:
        extra.append(detection["table"])
    notes = _compare_with_paper(nmse_table, sizes, subsampling, config, detection)
    if caps:
        notes.append("training sizes past a learner's cap reuse its capped fit (" +
                     ", ".join(f"{m} trains on at most {train_cap(m, config)} samples, fitted once at size {n}"
                               for m, n in caps.items()) + ")")
    per_axis = {m: nmse_per_axis(test.wrench, best_models[(m, config["inputs"][-1])], variance).tolist()
                for m in methods if (m, config["inputs"][-1]) in best_models}
    return {"nmse": nmse_table, "nmse_per_axis_largest": per_axis, "train_sizes": sizes, "timing": timing,
            "fitted_at": caps, "subsampling": subsampling,
            "detection": {k: v for k, v in (detection or {}).items() if k != "table"},
            "data": {"n_samples": len(data.t_s), "info": data.info, "n_base_parameters": int(base.rank)},
            "table": table, "extra_tables": extra, "notes": notes}


def _scores(residual: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    return np.max(np.abs(residual) / sigma, axis=1)


def _detection(config, ctx, scene, specs, methods, test, dyn, base, rng_push, variance, estimators) -> dict:
    """Contact detection ``x_E = x - x_I`` on a fresh run with pushes, with the estimators already fitted.

    ``estimators`` maps each method to ``(estimator, its predictions on the test half)``.
    """
    cfg = config["detection"]
    kind = cfg["input"]
    pushes, wrench_fn = push_schedule(scene, rng_push, cfg["duration_s"], n_pushes=cfg["n_pushes"],
                                      magnitudes_n=cfg["magnitudes_n"], push_duration_s=cfg["push_duration_s"])
    n_samples = int(cfg["duration_s"] * config["rate_hz"])
    run_data, _, _ = collect_identification_data(config["arm"], n_samples, rng_push, rate_hz=config["rate_hz"],
                                                 move_duration_s=config["move_duration_s"], window=config["window"],
                                                 scene=scene, specs=specs, applied_wrench=wrench_fn, settle_s=0.0)
    reg_run = _Regressors(dyn, base, run_data)
    t = run_data.t_s
    in_push = np.zeros(len(t), dtype=bool)
    near_push = np.zeros(len(t), dtype=bool)
    for p in pushes:
        in_push |= (t >= p.t_start_s) & (t < p.t_start_s + p.duration_s)
        # the arm rings for a while after a push ends: not counted as false alarms
        near_push |= (t >= p.t_start_s) & (t < p.t_start_s + p.duration_s + 0.5)
    results: dict = {"input": kind, "pushes": [{"body": p.body, "t_start_s": p.t_start_s,
                                                "force_n": p.force_n.tolist()} for p in pushes], "methods": {}}
    rows = []
    rec = ctx.recorder
    for method in methods:
        estimator, pred_test = estimators[method]
        pred_run = estimator.predict(run_data, reg_run)
        sigma = np.maximum((test.wrench - pred_test).std(axis=0), 1e-9)
        threshold = float(np.quantile(_scores(test.wrench - pred_test, sigma), cfg["false_alarm_quantile"]))
        residual = run_data.wrench - pred_run  # x_E = x - x_I
        score = _scores(residual, sigma)
        alarm = score > threshold
        detected = [bool(alarm[(t >= p.t_start_s) & (t < p.t_start_s + p.duration_s)].any()) for p in pushes]
        free_minutes = (~near_push).sum() / config["rate_hz"] / 60.0
        false_alarms = int((alarm & ~near_push).sum())
        by_mag = {}
        for mag in cfg["magnitudes_n"]:
            hits = [d for d, p in zip(detected, pushes) if np.isclose(np.linalg.norm(p.force_n), mag)]
            by_mag[mag] = float(np.mean(hits)) if hits else None
        reliable = [m for m in sorted(by_mag) if by_mag[m] is not None and
                    all(by_mag[k] is None or by_mag[k] >= cfg["reliable_rate"] for k in by_mag if k >= m)]
        smallest = reliable[0] if reliable else None
        fresh_nmse = nmse(run_data.wrench[~near_push], pred_run[~near_push], variance)
        results["methods"][method] = {"threshold_sigma": threshold, "detection_rate": float(np.mean(detected)),
                                      "nmse_fresh_trajectory": fresh_nmse,
                                      "false_alarms_per_min": false_alarms / free_minutes if free_minutes else None,
                                      "detection_rate_by_force_n": by_mag, "smallest_reliable_force_n": smallest,
                                      "residual_sigma": sigma.tolist()}
        rows.append([method, fresh_nmse, threshold, float(np.mean(detected)),
                     results["methods"][method]["false_alarms_per_min"], smallest])
        if rec.enabled:
            rec.log_series(f"metrics/detection/{method}/score", t, np.column_stack([score, np.full(len(t), threshold)]),
                           names=["score", "threshold"])
            rec.log_series(f"metrics/detection/{method}/x_E_force", t, residual[:, :3], names=list(AXES[:3]))
            for i in np.nonzero(np.diff(alarm.astype(int)) == 1)[0]:
                rec.set_time(float(t[i + 1]))
                rec.log_text(f"metrics/detection/{method}/events", f"contact detected at {t[i + 1]:.2f} s")
    if rec.enabled:
        push_n = np.linalg.norm(wrench_fn(t)[:, :, :3], axis=2).max(axis=1)
        rec.log_series("sensors/wrench/force", t, run_data.wrench[:, :3], names=list(AXES[:3]))
        rec.log_series("sensors/push/force_n", t, push_n, names=["push"])
    results["table"] = {"title": f"external-contact detection on {kind} ({len(pushes)} pushes, threshold at the "
                                 f"{cfg['false_alarm_quantile']} quantile of test residuals)",
                        "columns": ["method", "nmse_fresh_run", "threshold_sigma", "detection_rate",
                                    "false_alarms_per_min", "smallest_reliable_force_n"], "rows": rows}
    return results


def _record_curves(rec, nmse_table, sizes, subsampling) -> None:
    if not rec.enabled:
        return
    for method, by_input in nmse_table.items():
        for kind, values in by_input.items():
            y = np.log10(np.maximum([values.get(n, np.nan) for n in sizes], 1e-12))
            rec.log_series(f"metrics/nmse/{kind}/{method}", np.asarray(sizes), y, names=[f"{method} {kind}"],
                           timeline="train_size")
    for kind, v in subsampling.items():
        for how in ("random", "euclidean"):
            ns = sorted(v[how])
            rec.log_series(f"metrics/subsampling/{kind}/{how}", np.asarray(ns), np.log10([v[how][n] for n in ns]),
                           names=[f"{how} {kind}"], timeline="train_size")
    rec.log_static_text("metrics/nmse/README", "log10 NMSE against the training-set size (timeline train_size), "
                        "per input space and method")


def _compare_with_paper(nmse_table, sizes, subsampling, config, detection) -> list[str]:
    notes = []
    largest = sizes[-1]

    def val(method, kind, n):
        return nmse_table.get(method, {}).get(kind, {}).get(n)

    small = next((n for n in sizes if n >= 10), sizes[0])
    if val("model_wls", "P", small) is not None:
        flat = val("model_wls", "P", largest)
        notes.append(f"model (WLS) on P: NMSE {val('model_wls', 'P', small):.3g} at {small} samples and "
                     f"{flat:.3g} at {largest} (paper: acceptable from about 10 samples and flat in size)")
    def best(method):
        values = {k: v.get(largest) for k, v in nmse_table.get(method, {}).items() if v.get(largest) is not None}
        return min(values.items(), key=lambda kv: kv[1]) if values else (None, None)

    model_kind, model_best = best("model_wls")
    for learner in ("lssvm", "network"):
        kind, value = best(learner)
        if value is not None and model_best is not None:
            ratio = model_best / value if value > 0 else np.inf
            verdict = "beats" if ratio > 1 else "does not beat"
            notes.append(f"{learner} on {kind} {verdict} the identified model (best input {model_kind}) at {largest} "
                         f"samples by a factor {ratio:.2g} in NMSE (paper, real arm: about an order of magnitude)")
    for learner in ("lssvm", "network"):
        p, pv = val(learner, "P", largest), val(learner, "PV", largest)
        ps, pvs = val(learner, "P", small), val(learner, "PV", small)
        if None not in (p, pv, ps, pvs):
            notes.append(f"{learner}: velocity (PV vs P) changes NMSE by x{pv / p:.2g} at {largest} samples and "
                         f"x{pvs / ps:.2g} at {small} (paper: velocity helps only with enough data)")
        pva = val(learner, "PVA", largest)
        if pva is not None and pv is not None:
            notes.append(f"{learner}: adding numerically differentiated acceleration (PVA vs PV) changes NMSE by "
                         f"x{pva / pv:.2g} at {largest} samples (paper: no help)")
    if "P" in subsampling:
        v = subsampling["P"]
        ns = sorted(v["random"])
        better = [n for n in ns if v["euclidean"][n] < v["random"][n]]
        notes.append(f"Euclidean subsampling on P beats random at sizes {better or 'none'} of {ns} "
                     f"(paper: better for small sets only)")
    if config["arm"] == "rigid":
        notes.append("rigid arm: the regressor is exact here, so the analytic model wins at every size; "
                     "use --arm realistic for the paper's setting")
    if detection:
        fresh = {m: r["nmse_fresh_trajectory"] for m, r in detection["methods"].items()}
        test_nmse = {m: val(m, detection["input"], largest) for m in fresh}
        worse = [f"{m} x{fresh[m] / test_nmse[m]:.2g}" for m in fresh if test_nmse[m]]
        notes.append("the test half interleaves in time with the training half (the paper's shuffled split), so its "
                     "NMSE measures interpolation along the same moves; on a fresh trajectory (the detection run, "
                     "pushes excluded) NMSE grows by " + ", ".join(worse))
        for method, r in detection["methods"].items():
            if r["smallest_reliable_force_n"] is None:
                notes.append(f"{method}: no push magnitude was detected reliably "
                             f"(>= {config['detection']['reliable_rate']:.0%})")
    return notes
