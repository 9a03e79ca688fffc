"""The forward-model experiment of paper 002 (section 5.1, Figs 7-9) on arrays.

:func:`run_forward_experiment` learns the pool of :mod:`learners.forward_pool` online on training
sequences (each sample: predict, then learn) with five combiners of eqs 2-4 fed the members'
predictions: one homogeneous ensemble per family (its five members) and the heterogeneous ensemble
(all members). It then predicts test sequences with everything frozen (no learning, no weight
updates; stateful members still advance their state on the inputs). It returns, for the 20 models, the
homogeneous ensembles (``ens-<family>``) and the heterogeneous one (``ens-all``):

* ``rmse_train`` / ``rmse_test``: RMSE per output dimension averaged over the dimensions (Fig. 9's
  "average over different multimodal dimensions"); training RMSE is over the online predictions made
  before each sample was learned, and ``rmse_train_second_half`` over the second half of them only
  (the first samples, predicted by models that have seen almost nothing, weigh heavily in the whole);
* ``curves``: the running training RMSE after ``curve_samples`` samples (Fig. 7);
* ``weights``: the heterogeneous ensemble's weight summed per family at every training step and the
  full per-member weights (Fig. 8 shows their distributions);
* ``test_predictions``: the heterogeneous ensemble's predictions on each test sequence (Fig. 10);
  ``test_predictions_by_row`` the same for every row, ``rmse_test_per_dim`` each row's test RMSE per
  output dimension, ``train_predictions`` the heterogeneous ensemble's online training predictions;
* several test sets: ``test_sequences`` may be a dict ``{name: sequences}``, tested one after the other
  (stateful members carrying their state on); ``rmse_tests``, ``rmse_tests_per_dim`` and
  ``test_predictions_by_set`` (set -> row -> sequences) hold each set's figures, and the
  single-set keys above those of the first set;
* eq. 3 both ways: beside the ensembles of the form ``normalise_beta`` chooses (default the
  normalised ``beta``, :mod:`learners.ensemble`), the same five ensembles of the other form are run on
  the same member predictions, as rows ``<ensemble>-printed`` (or ``-normalised``) listed in
  ``rows_other_eq3``, with their RMSE in the same dicts;
* ``fields``: receptive fields per output of each LWPR member after training.

Sequences are lists of ``(U, X_next)`` pairs of arrays: ``U`` (T x (n_state + n_command)) holds
``u_t = [x_t, m_t]``, ``X_next`` (T x n_state) holds ``x_(t+1)``. By default the stateful members
(reservoirs, ARX histories) carry their state from one sequence to the next, as on a robot that keeps
running: a few samples into a sequence the reservoir has forgotten the previous one. With
``reset_between_sequences`` every sequence starts from a zero state instead (independent recordings);
the reservoir models then pay a wash-out transient at the start of each sequence (on the synthetic arm
of the tests it doubled to quadrupled the ESNs' test RMSE).

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> m = rng.uniform(-1, 1, (60, 1)); x = np.zeros((61, 1))
>>> for t in range(60):
...     x[t + 1] = 0.9 * x[t] + 0.1 * m[t]
>>> seq = (np.hstack([x[:-1], m]), x[1:])
>>> out = run_forward_experiment([seq], [seq], {"families": ["rarx"]})
>>> out["rows"][-1], out["rmse_train"]["ens-all"] < 0.1
('ens-all', True)
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from .base import as_generator, check_array
from .ensemble import DEFAULT_ALPHA, Ensemble, EnsembleWeights, check_alpha
from .forward_pool import FAMILIES, build_pool, default_pool_config, input_range

__all__ = ["default_experiment_config", "run_forward_experiment", "check_sequences"]


def default_experiment_config() -> dict:
    """Settings of the experiment: ensemble ``alpha``, families, curve points, pool settings, seed."""
    return {"alpha": DEFAULT_ALPHA, "families": list(FAMILIES), "reset_between_sequences": False,
            "n_curve_points": 30, "seed": 0, "pool": {}, "normalise_beta": True}


def check_sequences(sequences: Any, name: str, n_in: int | None = None,
                    n_out: int | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Validate a list of ``(U, X_next)`` pairs (finite, 2-D, same length, consistent widths)."""
    if not isinstance(sequences, (list, tuple)) or not sequences:
        raise ValueError(f"run_forward_experiment: {name} must be a non-empty list of (U, X_next) pairs")
    out = []
    for k, pair in enumerate(sequences):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise ValueError(f"run_forward_experiment: {name}[{k}] must be a (U, X_next) pair")
        U = check_array(pair[0], f"{name}[{k}] U", ndim=2, owner="run_forward_experiment")
        Y = check_array(pair[1], f"{name}[{k}] X_next", ndim=2, owner="run_forward_experiment")
        if len(U) != len(Y) or len(U) == 0:
            raise ValueError(f"run_forward_experiment: {name}[{k}] has {len(U)} inputs and {len(Y)} targets; "
                             "expected the same, non-zero number")
        n_in = U.shape[1] if n_in is None else n_in
        n_out = Y.shape[1] if n_out is None else n_out
        if U.shape[1] != n_in or Y.shape[1] != n_out:
            raise ValueError(f"run_forward_experiment: {name}[{k}] has widths {U.shape[1]} and {Y.shape[1]}, "
                             f"expected {n_in} and {n_out}")
        if n_in <= n_out:
            raise ValueError(f"run_forward_experiment: inputs u = [x, m] must be wider than the targets x "
                             f"({n_in} <= {n_out})")
        out.append((U, Y))
    return out


def _rmse(err_sq_sum: np.ndarray, n: int) -> np.ndarray:
    """Per-row RMSE averaged over dimensions from summed squared errors (rows x dims)."""
    return np.mean(np.sqrt(err_sq_sum / max(n, 1)), axis=-1)


def _test_frozen(test_sets: dict, ensemble: Ensemble, predict_rows: Callable[[np.ndarray], None],
                 preds: np.ndarray, reset: bool, all_rows: list[str]) -> dict[str, dict]:
    """Each test set predicted with everything frozen: ``predict_rows(u)`` fills ``preds`` (one row per
    model and ensemble), nothing learns, the stateful members advance their state on the inputs."""
    n_rows, n_out = preds.shape
    by_set: dict[str, dict] = {}
    for name, test in test_sets.items():
        test_sq = np.zeros((n_rows, n_out))
        n_set = 0
        test_by_row: list[np.ndarray] = []
        for U, Y in test:
            if reset:
                ensemble.reset_state()
            seq_preds = np.empty((len(U), n_rows, n_out))
            for k, (u, y) in enumerate(zip(U, Y)):
                predict_rows(u)
                seq_preds[k] = preds
                test_sq += (preds - y) ** 2
                ensemble.advance_one(u)
            n_set += len(U)
            test_by_row.append(seq_preds)
        per_dim = np.sqrt(test_sq / n_set)
        by_set[name] = {"n": n_set, "rmse": {r: float(v) for r, v in zip(all_rows, _rmse(test_sq, n_set))},
                        "per_dim": {r: per_dim[i].tolist() for i, r in enumerate(all_rows)},
                        "predictions": {r: [p[:, i].tolist() for p in test_by_row] for i, r in enumerate(all_rows)}}
    return by_set


def run_forward_experiment(train_sequences: Sequence, test_sequences: Sequence, config: dict | None = None,
                           progress: Callable[[int, int], None] | None = None) -> dict:
    """Learn the pool and its ensembles online on ``train_sequences``, test frozen on ``test_sequences``.

    ``config`` overrides :func:`default_experiment_config` (``pool`` overrides
    :func:`learners.forward_pool.default_pool_config`). ``progress(done, total)`` is called after each
    training sample. Returns a JSON-friendly dict (module docstring) with ``rows`` (member names, then
    ``ens-<family>`` per family present, then ``ens-all``), ``families``, ``rmse_train``,
    ``rmse_train_second_half``, ``rmse_test`` (dicts by row), ``curves`` (``samples`` and one list per
    row), ``weights`` (``families``, ``per_family`` T x n_families, ``per_member`` T x n_members),
    ``test_predictions`` (one
    T x n_state list per test sequence), ``test_predictions_by_row`` (row -> such lists),
    ``rmse_test_per_dim`` (row -> one RMSE per output), ``train_predictions`` (n_train x n_state)
    and ``n_train``, ``n_test``.
    """
    cfg = default_experiment_config()
    if config:
        bad = [k for k in config if k not in cfg]
        if bad:
            raise ValueError(f"run_forward_experiment: unknown setting(s) {bad}; valid: {', '.join(cfg)}")
        cfg.update(config)
    alpha = check_alpha(cfg["alpha"], "run_forward_experiment")
    train = check_sequences(train_sequences, "train_sequences")
    n_in, n_out = train[0][0].shape[1], train[0][1].shape[1]
    if isinstance(test_sequences, dict):
        test_sets = {str(k): check_sequences(v, f"test_sequences[{k!r}]", n_in, n_out)
                     for k, v in test_sequences.items() if v}
    else:
        test_sets = {"test": check_sequences(test_sequences, "test_sequences", n_in, n_out)} if test_sequences else {}
    pool_cfg = dict(cfg["pool"])
    unknown = [k for k in pool_cfg if k not in default_pool_config()]
    if unknown:
        raise ValueError(f"run_forward_experiment: unknown pool setting(s) {unknown}")
    pool = build_pool(n_out, n_in - n_out, pool_cfg, families=cfg["families"], seed=int(cfg["seed"]),
                      input_range=input_range(train))
    slices = pool.family_slices
    # the heterogeneous ensemble over the whole pool, the homogeneous ones as its groups (same predictions)
    normalised = bool(cfg["normalise_beta"])
    ensemble = Ensemble(pool, alpha=alpha, groups={f"ens-{f}": idx for f, idx in slices.items()},
                        normalise_beta=normalised)
    groups = list(ensemble.groups) + ["ens-all"]
    rows = list(pool.names) + groups
    n_members = len(pool)
    # the same ensembles with eq. 3's other form, on the same member predictions
    suffix = "-printed" if normalised else "-normalised"
    other = {g: EnsembleWeights(len(idx), alpha=alpha, normalise_beta=not normalised) for g, idx in
             list(ensemble.groups.items()) + [("ens-all", np.arange(n_members))]}
    other_idx = {g: (ensemble.groups[g] if g in ensemble.groups else np.arange(n_members)) for g in other}
    rows_other = [g + suffix for g in other]
    all_rows = rows + rows_other
    n_rows = len(all_rows)
    n_main = len(rows)

    n_train = sum(len(U) for U, _ in train)
    n_points = max(1, int(cfg["n_curve_points"]))
    curve_samples = np.unique(np.geomspace(1, n_train, n_points).round().astype(int))
    curves = np.zeros((n_rows, len(curve_samples)))
    sq_sum = np.zeros((n_rows, n_out))
    sq_sum_late = np.zeros((n_rows, n_out))  # second half of training: the learned models, not the start-up
    late_from = n_train // 2
    w_member = np.zeros((n_train, n_members))
    train_preds = np.empty((n_train, n_out))  # the heterogeneous ensemble's online predictions
    fam_names = list(slices)
    preds = np.empty((n_rows, n_out))

    def predict_rows(u: np.ndarray) -> None:
        preds[:n_members] = ensemble.member_predictions(u)
        preds[n_members:n_main - 1] = ensemble.group_predictions(u)
        preds[n_main - 1] = ensemble.predict_one(u)
        for r, (g, comb) in enumerate(other.items()):
            preds[n_main + r] = comb.weights @ preds[other_idx[g]]

    t = 0
    next_curve = 0
    for U, Y in train:
        if cfg["reset_between_sequences"]:
            ensemble.reset_state()
        for u, y in zip(U, Y):
            predict_rows(u)
            w_member[t] = ensemble.weights
            train_preds[t] = preds[n_main - 1]
            sq_err = (preds - y) ** 2
            sq_sum += sq_err
            if t >= late_from:
                sq_sum_late += sq_err
            for g, comb in other.items():
                comb._update_checked(preds[other_idx[g]], y)
            ensemble.learn_one(u, y)
            t += 1
            while next_curve < len(curve_samples) and curve_samples[next_curve] == t:
                curves[:, next_curve] = _rmse(sq_sum, t)
                next_curve += 1
            if progress is not None:
                progress(t, n_train)
    rmse_train = _rmse(sq_sum, n_train)
    rmse_train_late = _rmse(sq_sum_late, n_train - late_from)

    by_set = _test_frozen(test_sets, ensemble, predict_rows, preds, bool(cfg["reset_between_sequences"]), all_rows)
    first = by_set[next(iter(by_set))] if by_set else None
    n_test = first["n"] if first else 0
    nan_rows = {r: float("nan") for r in all_rows}
    final_weights = {g: ensemble.group_combiners[g].weights.tolist() for g in ensemble.groups}
    final_weights["ens-all"] = ensemble.weights.tolist()

    per_family = np.stack([w_member[:, idx].sum(axis=1) for idx in slices.values()], axis=1)
    return {
        "rows": rows,
        "rows_other_eq3": rows_other,
        "normalise_beta": normalised,
        "test_sets": list(by_set),
        "families": {name: fam for name, fam in zip(pool.names, pool.families)},
        "rmse_train": {r: float(v) for r, v in zip(all_rows, rmse_train)},
        "rmse_train_second_half": {r: float(v) for r, v in zip(all_rows, rmse_train_late)},
        "rmse_test": first["rmse"] if first else nan_rows,
        "rmse_tests": {k: v["rmse"] for k, v in by_set.items()},
        "rmse_tests_per_dim": {k: v["per_dim"] for k, v in by_set.items()},
        "test_predictions_by_set": {k: v["predictions"] for k, v in by_set.items()},
        "n_tests": {k: v["n"] for k, v in by_set.items()},
        "curves": {"samples": curve_samples.tolist(), **{r: curves[i].tolist() for i, r in enumerate(all_rows)}},
        "weights": {"families": fam_names, "per_family": per_family.tolist(), "per_member": w_member.tolist(),
                    "members": list(pool.names)},
        "final_weights": final_weights,
        "test_predictions": first["predictions"]["ens-all"] if first else [],
        "test_predictions_by_row": first["predictions"] if first else {},
        "train_predictions": train_preds.tolist(),
        "rmse_test_per_dim": first["per_dim"] if first else {r: [float("nan")] * n_out for r in all_rows},
        "n_train": n_train,
        "n_test": n_test,
        # receptive fields per output of every member that has them (LWPR), after training
        "fields": {name: np.asarray(m.n_fields).tolist() for name, m in zip(pool.names, pool.members)
                   if hasattr(m, "n_fields")},
        "config": {**cfg, "alpha": alpha},
    }


def synthetic_arm_sequences(n_primitives: int, steps_per_primitive: int = 20, *, dt_s: float = 0.05,
                            seed: int | np.random.Generator = 0) -> tuple[np.ndarray, np.ndarray]:
    """A nonlinear sensorimotor stream like paper 002's babbling, for tests and benchmarks: ``(U, X_next)``.

    A planar two-link arm (links 0.3 m and 0.25 m) driven by joint-velocity primitives (+v for half the
    primitive, then -v, as in paper 002's eq. 10, v uniform in [-1, 1] rad/s per joint, joint angles
    clipped to [-1.5, 1.5] rad); the sensory state is ``x = [q1, q2, hand_x, hand_y]`` mapped to
    about [0, 1] (angles over 3 rad, positions over 1.1 m) and the command ``m`` the velocities mapped
    from [-1, 1] rad/s to [0, 1]. Returns ``U`` (T x 6) and ``X_next`` (T x 4).
    """
    rng = as_generator(seed)
    l1, l2 = 0.3, 0.25
    q = np.zeros(2)

    def sense(q: np.ndarray) -> np.ndarray:
        hand = np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])
        return np.concatenate([(q + 1.5) / 3.0, (hand + 0.55) / 1.1])

    U, Y = [], []
    half = max(1, steps_per_primitive // 2)
    for _ in range(int(n_primitives)):
        v = rng.uniform(-1.0, 1.0, 2)
        for k in range(2 * half):
            vel = v if k < half else -v
            x = sense(q)
            q = np.clip(q + dt_s * vel, -1.5, 1.5)
            U.append(np.concatenate([x, (vel + 1.0) / 2.0]))
            Y.append(sense(q))
    return np.array(U), np.array(Y)
