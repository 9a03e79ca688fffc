"""``testbed forward``: forward models by an online heterogeneous ensemble (paper 002, sections 3.1 and 5.1).

Training data: motor babbling on the keyboard scene (``agents.babbling.run_keyboard_babbling``, eq. 10:
80 primitives of 4 s at 5 Hz, 1600 points). Each point is ``u = [x, m]`` and its target ``x'``: ``x``
the normalised multimodal state (joint angles by joint range, hand pixel by image size, mean touch,
note / 127; :func:`agents.sensorimotor.state_from_streams`), ``m`` the joint velocity command (rad/s).

Test data, three sets (``test_sets``), the first the headline ``test`` of the table:

* ``imitation`` (Fig. 9b): the trajectories the robot itself executed during the imitation task of
  section 5.2, with the paper's information set (the hand's image trajectory, the touch reference and
  the held shoulder joint: ``agents.imitation.ImitationExperiment`` with ``proprio_reference="held"``,
  its other settings the imitate scenario's defaults, on this run's babbling): ``imitation_trials``
  trials, each trial's executed ``(x, m, x')`` (``agents.executed.executed_transitions``: the robot's
  own commands and sensed states);
* ``heldout``: ``heldout_primitives`` more babbling primitives of another data seed, babbling the
  models never learned from;
* ``demonstrator``, labelled off-distribution: runs of the scripted keyboard demonstrator
  (``agents.demonstrator.Demonstrator``, closed loop from the home pose) on the note sequences of
  ``test_notes``, with commands up to four times babbling's and closed-loop presses to the key stop
  that babbling never made.

The demonstrator's states come from their streams through the same normalisation. The demonstrator commands
position set-points; its ``m`` is the set-point's rate of change over each sample interval,
``(c(t_(k+1)) - c(t_k)) / 0.2 s`` (:func:`agents.sensorimotor.setpoint_velocity`), which is exactly
babbling's ``m``: babbling's servos track ``q_home + integral of v + a constant gravity sag``. (The
demonstrator's gravity offset follows the pose, so its ``m`` also carries the offset's change: between
the keys C4-G4 the offset moves by at most 0.008 rad in a 2 s move, 0.004 rad/s, against commands of
up to about 0.4 rad/s.) ``demonstrator.move_s`` and ``press_s`` default to 2 s and 1 s rather than the
player's 1 s and 0.25 s: at 5 Hz a 0.25 s press falls between two samples.

Touch enters as the imitator senses it (``touch="binary"``: ``agents.sensorimotor.touch_contact`` of
the mean of the binarised taxels, the state the imitation trials log and the "binary nature" of Fig.
10's touch); ``touch="mean"`` keeps the mean (the imitation set is then left out: its trials log binary
touch only). The models see ``x`` of the ``modalities`` asked for, by default proprioception, vision and touch:
the dimensions paper 002 averages its RMSE over (section 5.1: "the visual coordinates, the encoders
and the touch data") and plots in Fig. 10. The note (eq. 14) is left out by default: it jumps from 0
to note / 127 within one sample, and as one of eight dimensions it made up most of every row's RMSE
and of the errors that weight the ensemble. Commands enter as ``m * command_scale``, by default
unscaled (rad/s); the LWPRs divide every input by its range over the training babbling (their
``norm_in``), whatever the scale.

The pool of :mod:`learners.forward_pool` (five ESNs, OESGPs, RARX and LWPR models; ``pool.*``, each
per-member list one value per member; the LWPRs' inputs divided by the training inputs' range) learns
online (predict, then learn, per sample), with the ensembles of eqs 2-4 (``alpha``): one per family
(homogeneous) and one over all (heterogeneous), by :func:`learners.forward_eval.run_forward_experiment`,
eq. 3 both ways (``normalise_beta``: the normalised beta by default, beta as printed beside it); then
everything is frozen and predicts the test sets. Sensorimotor data come from ``--data-seed``, the pool's
random draws from ``--seed``.

Results: the table of RMSE (per output dimension, averaged over dimensions, as Fig. 9) for the 20
models, the 4 homogeneous ensembles and the heterogeneous one on training (online predictions) and
each test set, their ranks, and what Fig. 9 says of each row; the ensembles with eq. 3 as printed and
their ranks; the receptive fields of each LWPR; the median weight of each family; a table of the
paper's claims (Figs 7-10) against the run; notes computed from the numbers. The JSON holds every row,
the curves, the weights, the test targets and every row's test predictions. The recording holds the
running training RMSE over samples (Fig. 7), the ensemble weights per family (Fig. 8) and, per
modality, the predicted vs executed trajectories of the imitation trials (Fig. 10) and of the other
test sets.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from agents.babbling import run_keyboard_babbling
from agents.demonstrator import Demonstrator
from agents.executed import executed_transitions
from agents.imitation import ImitationExperiment, run_imitation_experiment
from agents.sensorimotor import forward_sequences, setpoint_velocity, state_from_streams, touch_contact
from common.errors import ConfigError
from learners.ensemble import DEFAULT_ALPHA
from learners.forward_eval import run_forward_experiment
from learners.forward_pool import FAMILIES, build_pool, default_pool_config
from sim.recorder import blueprint_for
from sim.run import Run
from sim.scenes.arm import ARM_JOINTS
from sim.scenes.keyboard import build_keyboard_scene

from .base import RunContext
from .papers import FIG9

#: what paper 002's Fig. 9 and its text say of each kind of row
PAPER_FIG9 = FIG9
#: the test sets, in the order they are run and printed; the first present is the table's ``test``
TEST_SETS = ("imitation", "heldout", "demonstrator")
#: how each test set is labelled in the tables
TEST_LABELS = {"imitation": "imitation (Fig. 9b)", "heldout": "held-out babbling",
               "demonstrator": "demonstrator (off-distribution)"}
#: ``touch`` choices
TOUCH_CHOICES = ("binary", "mean")


def default_config() -> dict:
    return {
        "n_primitives": 80,              # paper 002 sec. 5.1: 80 babbling primitives
        "primitive_duration_s": 4.0,     # D of eq. 10
        "v_max_rad_s": 0.1,              # babbling speeds U(-v_max, v_max) (sim.scenes.keyboard's default)
        "test_sets": list(TEST_SETS),    # Fig. 9b's imitation trials first; held-out babbling; the demonstrator
        "imitation_trials": 5,           # imitation trials whose executed steps are the Fig. 9b test set
        "heldout_primitives": 20,        # babbling primitives of another data seed, never learned
        "test_notes": [[64, 67], [60, 64, 67], [65, 62], [67, 65, 64]],
        "demonstrator": {"rate_hz": 50.0, "move_s": 2.0, "press_s": 1.0, "hold_timeout_s": 1.0},
        "modalities": ["proprio", "vision", "touch"],  # of x: the paper's RMSE is over these (sec. 5.1)
        "touch": "binary",               # touch as the imitator senses it (the trials log binary touch)
        "command_scale": 1.0,            # m enters the models as m * command_scale (m in rad/s)
        "alpha": DEFAULT_ALPHA,          # eq. 3's score: > 0.5 weighs the cumulative error more
        "normalise_beta": True,          # eq. 3 with beta / sum(beta) (the printed beta is run beside it)
        "families": list(FAMILIES),
        "reset_between_sequences": False,
        "n_curve_points": 30,
        "pool": default_pool_config(),
        "stream_overrides": [],
    }


def quick_config() -> dict:
    """8 primitives, one imitation trial, 4 held-out primitives, one demonstrator run, two small members per family."""
    return {
        "n_primitives": 8,
        "imitation_trials": 1,
        "heldout_primitives": 4,
        "test_notes": [[64, 67]],
        "n_curve_points": 10,
        "pool": {"esn_units": [20, 40], "oesgp_units": [20, 20], "oesgp_length_scale": [1.0, 2.0],
                 "oesgp_capacity": 20, "rarx_na": [1, 2], "rarx_nb": [1, 2], "lwpr_w_gen": [0.1, 0.3]},
    }


#: the modality of each state dimension of :func:`agents.sensorimotor.state_from_streams`
MODALITIES = ("proprio", "vision", "touch", "sound")


def modality_of(name: str) -> str:
    """``q_*`` proprio, ``u``/``v`` vision, ``p`` touch, ``note`` sound."""
    if name.startswith("q_"):
        return "proprio"
    return {"u": "vision", "v": "vision", "p": "touch", "note": "sound"}[name]


class _LoggedController:
    """A controller that keeps every set-point its inner controller commands (for ``m``)."""

    def __init__(self, inner: Any):
        self.inner = inner
        self.rate_hz = inner.rate_hz
        self.t_s: list[float] = []
        self.ctrl: list[np.ndarray] = []

    def act(self, now_s: float, observations: Any):
        action = self.inner.act(now_s, observations)
        self.t_s.append(float(now_s))
        self.ctrl.append(np.array(action.ctrl, dtype=float))
        return action


def demonstration(scene, notes: list[int], seed: int, options: dict, stream_overrides=()) -> dict:
    """One closed-loop demonstrator run on ``notes``: its per-step ``t_s``, ``x``, ``m`` (rad/s), ``x_next``.

    ``x`` as babbling's (:func:`agents.sensorimotor.state_from_streams`), ``m`` from the set-points
    (:func:`agents.sensorimotor.setpoint_velocity`). Also ``notes_played`` and ``x_names``.
    """
    demo = Demonstrator(scene, list(notes), **options)
    logged = _LoggedController(demo)
    specs = scene.stream_specs(list(stream_overrides))
    for needed in ("proprio", "sound"):
        if needed not in specs:
            raise ConfigError(f"forward: the demonstrator reads the {needed!r} stream; do not disable it")
    run = Run(scene, specs, rng=np.random.default_rng(seed), keep_trace=False)
    per_note = demo.move_s + demo.settle_timeout_s + 2 * demo.press_s + demo.hold_timeout_s + 0.5
    run.advance(0.5 + per_note * len(demo.notes), logged)
    run.advance(run.now_s + 0.4)  # the release reaches the switches and the arm settles (set-points held)
    streams = {k: run.samples(k) for k in specs}
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    width = int(specs["vision"].options.get("width", 320)) if "vision" in specs else 1
    height = int(specs["vision"].options.get("height", 240)) if "vision" in specs else 1
    t_s, x, names = state_from_streams(streams, ranges, (width, height))
    m = setpoint_velocity(t_s, np.array(logged.t_s), np.array(logged.ctrl)[:, :len(ARM_JOINTS)])
    played = [int(e.note) for e in run.sensors["sound"].events if e.on]
    run.close()
    return {"t_s": t_s[:-1], "x": x[:-1], "m": m, "x_next": x[1:], "x_names": names, "notes": list(notes),
            "notes_played": played}


def _check_test_notes(value: Any) -> None:
    if not isinstance(value, list) or not value or not all(isinstance(v, list) and v for v in value):
        raise ConfigError(f"forward: test_notes must be a non-empty list of non-empty note lists, got {value!r}")


def _record(rec, out: dict, test_runs: dict[str, list[dict]], x_names: list[str]) -> None:
    """Figs 7, 8 and 10 in the recording, all on the ``samples`` timeline (everything logged is here).

    Fig. 7: the running training RMSE of every row over samples; Fig. 8: the heterogeneous ensemble's
    weight per family at every step; Fig. 10: per modality, the executed and the predicted
    (heterogeneous ensemble) trajectories of each test set (``metrics/test/<set>/<modality>/executed``
    and ``.../predicted``), the sequences one after another after the training samples, the imitation
    trials (Fig. 10's "trajectories during the imitation task") first.
    """
    if not rec.enabled:
        return

    rows, families = out["rows"], out["weights"]["families"]
    samples = np.asarray(out["curves"]["samples"], dtype=np.int64)
    for r in rows:
        rec.log_series(f"metrics/rmse/{r}", samples, np.asarray(out["curves"][r], dtype=float), names=[r],
                       timeline="samples")
    per_family = np.asarray(out["weights"]["per_family"], dtype=float)
    rec.log_series("learners/ensemble/family_weight", np.arange(1, len(per_family) + 1), per_family,
                   names=families, timeline="samples")
    mods = [g for g in MODALITIES if any(modality_of(n) == g for n in x_names)]
    start = int(samples[-1]) + 1 if len(samples) else 0
    plots = [{"name": "Fig. 7 RMSE vs samples (every model and ensemble)", "paths": ["metrics/rmse"]},
             {"name": "Fig. 8 ensemble weight per family", "paths": ["learners/ensemble/family_weight"]}]
    for name in out["test_sets"]:
        for run, pred in zip(test_runs[name], out["test_predictions_by_set"][name]["ens-all"]):
            pred = np.asarray(pred, dtype=float)
            idx = start + np.arange(len(pred))
            executed = np.asarray(run["x_next"], dtype=float)[:len(pred)]
            for g in mods:
                cols = [i for i, n in enumerate(x_names) if modality_of(n) == g]
                rec.log_series(f"metrics/test/{name}/{g}/executed", idx, executed[:, cols],
                               names=[f"{x_names[i]} executed" for i in cols], timeline="samples")
                rec.log_series(f"metrics/test/{name}/{g}/predicted", idx, pred[:, cols],
                               names=[f"{x_names[i]} predicted" for i in cols], timeline="samples")
            start += len(pred) + 5
        label = TEST_LABELS.get(name, name)
        if name == "imitation":  # Fig. 10: one view per modality
            plots += [{"name": f"Fig. 10 {g}: executed and predicted during imitation",
                       "paths": [f"metrics/test/{name}/{g}"]} for g in mods]
        else:
            plots.append({"name": f"executed and predicted, {label}", "paths": [f"metrics/test/{name}"]})
    rec.send_blueprint(blueprint_for(plots=plots, images=[], world=None, timeline="samples"))


def _rank(values: dict[str, float]) -> dict[str, int]:
    order = sorted(values, key=lambda r: (not np.isfinite(values[r]), values[r]))
    return {r: i + 1 for i, r in enumerate(order)}


def _claims(out: dict, x_names: list[str], y_test: np.ndarray) -> tuple[list[list], list[str]]:
    """Paper 002's statements on Figs 7-10 against the run: table rows and notes, from the numbers.

    ``y_test``: the test targets (n_test x n_state), whose spread per dimension scales the per-modality
    test errors (touch varies far less than the other dimensions in absolute terms).
    """
    rows, fam_of = out["rows"], out["families"]
    n = len(rows)
    table, notes = [], []
    # Fig. 7 has the ensemble's curve lowest throughout, so its second half is a statement of the paper too
    splits = [("training", out["rmse_train"]), ("training, second half", out["rmse_train_second_half"])]
    splits += [(f"test: {TEST_LABELS.get(k, k)}", v) for k, v in out["rmse_tests"].items()]
    for split, rmse_all in splits:
        rmse = {r: rmse_all[r] for r in rows}
        ranks = _rank(rmse)
        best = min(rows, key=lambda r: rmse[r] if np.isfinite(rmse[r]) else np.inf)
        ok = ranks["ens-all"] == 1
        table.append([f"heterogeneous ensemble lowest of all rows ({split})", "yes",
                      f"rank {ranks['ens-all']} of {n} ({rmse['ens-all']:.4g}; lowest {best} {rmse[best]:.4g})",
                      "agrees" if ok else "differs"])
        if ok:
            notes.append(f"{split}: the heterogeneous ensemble has the lowest RMSE of all {n} rows "
                         f"({rmse['ens-all']:.4g}), as in paper 002 Fig. 9")
        else:
            w = dict(zip(out["weights"]["members"], out["final_weights"]["ens-all"]))
            why = (f"{best} has final weight {w[best]:.3f} in it" if best in w else
                   f"the family ensemble {best} combines only its own family")
            frozen = " (weights frozen at their training values on test data)" if split.startswith("test") else ""
            notes.append(f"{split}: unlike paper 002 Fig. 9, the heterogeneous ensemble is rank {ranks['ens-all']} "
                         f"of {n} ({rmse['ens-all']:.4g}); {best} is lowest ({rmse[best]:.4g}, "
                         f"{rmse['ens-all'] / rmse[best]:.2f} x lower){frozen}; {why}")
        fam_rmse = {}
        for f in dict.fromkeys(fam_of.values()):
            members = [r for r in rows if fam_of.get(r) == f]
            fam_rmse[f] = float(np.mean([rmse[r] for r in members]))
        order = sorted(fam_rmse, key=fam_rmse.get)
        text = " < ".join(f"{f} {fam_rmse[f]:.3g}" for f in order)
        if "lwpr" in fam_rmse:
            ok = order[0] == "lwpr"
            table.append([f"LWPR the best single family ({split}, members' mean RMSE)", "yes", text,
                          "agrees" if ok else "differs"])
            notes.append(f"{split}: single families by their members' mean RMSE: {text}; "
                         + ("LWPR is best, as in the paper" if ok else
                            f"{order[0]} is best, not LWPR as in the paper"))
        else:
            table.append([f"LWPR the best single family ({split})", "yes", "LWPR not in the pool", "not tested"])
    fam_ratio = {}
    for f in dict.fromkeys(fam_of.values()):
        members = [r for r in rows if fam_of.get(r) == f]
        late = np.mean([out["rmse_train_second_half"][r] for r in members])
        fam_ratio[f] = float(np.mean([out["rmse_test"][r] for r in members]) / late) if late > 0 else np.nan
    first = TEST_LABELS.get(out["test_sets"][0], out["test_sets"][0]) if out["test_sets"] else "test"
    if all(np.isfinite(v) for v in fam_ratio.values()):
        notes.append(f"{first} test over late-training RMSE (members' means; how far each family carries to the "
                     "unseen runs): " + ", ".join(f"{f} {v:.2g}" for f, v in fam_ratio.items()))
    per_family = np.asarray(out["weights"]["per_family"])
    fams = out["weights"]["families"]
    if len(per_family):
        med = np.median(per_family, axis=0)
        text = ", ".join(f"{f} {m:.2f}" for f, m in zip(fams, med))
        top = fams[int(np.argmax(med))]
        table.append(["Fig. 8: LWPR weighted highest; no family's weights near 0", "yes (LWPR about 0.35)",
                      f"median family weight: {text}",
                      "agrees" if top == "lwpr" and np.all(med > 0.01) else "differs"])
        notes.append(f"Fig. 8: median weight per family over training (summed over its members) {text}; "
                     f"{top} is weighted highest" + ("" if np.all(med > 0.01) else
                                                     "; some family's weight is near 0, unlike the paper"))
    curve = np.asarray(out["curves"]["ens-all"], dtype=float)
    if len(curve) > 1:
        falls = float(np.mean(np.diff(curve) <= 0))
        table.append(["Fig. 7: the ensemble's RMSE falls as data arrive", "monotonically",
                      f"{curve[0]:.3g} -> {curve[-1]:.3g}; {falls:.0%} of curve steps fall",
                      "agrees" if curve[-1] < curve[0] and falls == 1.0 else
                      ("partly" if curve[-1] < curve[0] else "differs")])
    per_dim = np.asarray(out["rmse_test_per_dim"]["ens-all"], dtype=float)
    spread = np.std(y_test, axis=0) if len(y_test) else np.full(len(x_names), np.nan)
    if np.all(np.isfinite(per_dim)) and "p" in x_names and np.all(spread > 0):
        groups = {g: [i for i, nm in enumerate(x_names) if modality_of(nm) == g] for g in MODALITIES}
        by_mod = {g: float(np.mean(per_dim[idx])) for g, idx in groups.items() if idx}
        rel = {g: float(np.mean(per_dim[idx] / spread[idx])) for g, idx in groups.items() if idx}
        worst = max(rel, key=rel.get)
        text = ", ".join(f"{g} {rel[g]:.2f}" for g in rel)
        table.append([f"Fig. 10: test predictions least accurate in touch ({first})", "yes",
                      f"ensemble test RMSE / target std: {text}", "agrees" if worst == "touch" else "differs"])
        p = y_test[:, x_names.index("p")]
        notes.append("Fig. 10: heterogeneous ensemble's test RMSE per modality "
                     + ", ".join(f"{g} {v:.3g}" for g, v in by_mod.items())
                     + f"; relative to each dimension's spread on the test runs {text}: worst {worst}"
                     + (", as in the paper" if worst == "touch" else " (the paper: touch)")
                     + f". Touch p is at most {p.max():.3g} on the {first} test set "
                     f"and above 0 in {np.mean(p > 0):.0%} of its samples")
    # members of one family that the pool's varied settings did not tell apart
    for f in dict.fromkeys(fam_of.values()):
        members = [r for r in rows if fam_of.get(r) == f]
        same = [r for r in members[1:] if out["rmse_train"][r] == out["rmse_train"][members[0]]
                and all(v[r] == v[members[0]] for v in out["rmse_tests"].values())]
        if same:
            notes.append(f"{', '.join([members[0]] + same)} have the same RMSE to the last digit: their varied "
                         f"settings made no difference on these data (no diversity within {f})")
    return table, notes


def _touch(x: np.ndarray, names: list[str], touch: str) -> np.ndarray:
    """``x`` with its touch column ``p`` binarised (``touch="binary"``) or as it is (``"mean"``)."""
    if touch == "binary" and "p" in names:
        x = np.array(x, dtype=float)
        j = names.index("p")
        x[:, j] = touch_contact(x[:, j])
    return x


def _imitation_set(config: dict, ctx: RunContext, smd, x_names: list[str], scale: float) -> tuple[list, list, dict]:
    """Fig. 9b's test set: the steps executed in ``imitation_trials`` imitation trials on this babbling.

    The imitation experiment is the imitate scenario's (``ImitationExperiment()``) with the paper's
    information set (``proprio_reference="held"``), fed this run's babbling; returns the sequences, one
    record per stretch (``t_s``, ``x``, ``m``, ``x_next``) and a summary of the trials.
    """
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "babbling.npz"
        smd.save(path)
        exp = dataclasses.replace(ImitationExperiment(), proprio_reference="held",
                                  repeat=int(config["imitation_trials"]), primitives=int(config["n_primitives"]),
                                  babbling_path=str(path), stream_overrides=list(config["stream_overrides"]))
        res = run_imitation_experiment(exp, np.random.default_rng([ctx.data_seed, 9]), seed=ctx.seed,
                                       data_seed=ctx.data_seed, progress=ctx.progress)
    names = list(smd.x_names[:7])  # the imitator's state: q (4), u, v, binary p
    cols = [names.index(n) for n in x_names]
    rate_hz = 1.0 / float(np.median(np.diff(smd.t_s)))
    sequences, runs = [], []
    for trial in res.trials:
        for X, M, Xn in executed_transitions(trial.steps, rate_hz):
            X, Xn = X[:, cols], Xn[:, cols]
            sequences.append((np.hstack([X, M * scale]), Xn))
            t0 = trial.steps[0]["t_s"]
            runs.append({"seed": trial.seed, "x": X, "m": M, "x_next": Xn, "notes": list(trial.notes_demonstrated),
                         "notes_played": list(trial.notes_played), "t_s": t0 + np.arange(len(X)) / rate_hz})
    summary = {"trials": len(res.trials), "successes": int(sum(t.success for t in res.trials)),
               "proprio_reference": exp.proprio_reference, "constrain": exp.constrain,
               "steps": int(sum(len(X) for X, _ in sequences))}
    return sequences, runs, summary


def _heldout_set(config: dict, ctx: RunContext, scene, seed: int, cols: list[int], names: list[str],
                 scale: float) -> tuple[list, list]:
    """Babbling of ``heldout_primitives`` primitives of another data seed, as test sequences."""
    smd, brun = run_keyboard_babbling(seed, int(config["heldout_primitives"]),
                                      primitive_duration_s=float(config["primitive_duration_s"]),
                                      v_max_rad_s=float(config["v_max_rad_s"]), scene=scene,
                                      stream_overrides=config["stream_overrides"], progress=ctx.progress)
    brun.close()
    x = _touch(smd.x, smd.x_names, config["touch"])[:, cols]
    xn = _touch(smd.x_next, smd.x_names, config["touch"])[:, cols]
    pieces, _ = forward_sequences(x, smd.m * scale, xn)
    runs = [{"x_next": Y, "m": U[:, len(cols):] / scale, "notes": [], "notes_played": []} for U, Y in pieces]
    return pieces, runs


def _demonstrator_set(config: dict, scene, seeds, cols: list[int], names: list[str], demo_opts: dict,
                      scale: float) -> tuple[list, list, int]:
    test_runs, test, dropped_test = [], [], 0
    for notes_k, seed_k in zip(config["test_notes"], seeds):
        run_k = demonstration(scene, [int(n) for n in notes_k], int(seed_k), demo_opts, config["stream_overrides"])
        x = _touch(run_k["x"], run_k["x_names"], config["touch"])[:, cols]
        xn = _touch(run_k["x_next"], run_k["x_names"], config["touch"])[:, cols]
        run_k = {**run_k, "x": x, "x_next": xn}
        pieces, dropped = forward_sequences(run_k["x"], run_k["m"] * scale, run_k["x_next"])
        dropped_test += dropped
        # one test sequence per complete stretch of the run (all of it unless a stream had a gap)
        ok = np.flatnonzero(np.all(np.isfinite(np.hstack([run_k["x"], run_k["m"], run_k["x_next"]])), axis=1))
        for idx in np.split(ok, np.flatnonzero(np.diff(ok) > 1) + 1) if len(ok) else []:
            test_runs.append({**run_k, **{k: run_k[k][idx] for k in ("t_s", "x", "m", "x_next")}})
        test.extend(pieces)
    return test, test_runs, dropped_test


def _eq3_table(out: dict, splits: list[tuple[str, str]]) -> tuple[dict, list[list]]:
    """Eq. 3 both ways: each ensemble's RMSE and rank among the 20 models and the ensembles of its own form."""
    members = [r for r in out["rows"] if r in out["families"]]
    main = [r for r in out["rows"] if r not in out["families"]]
    other = out["rows_other_eq3"]
    main_form, other_form = ("normalised", "printed") if out["normalise_beta"] else ("printed", "normalised")
    ranks: dict = {main_form: {}, other_form: {}}
    rows = []
    for label, key in splits:
        values = out["rmse_train"] if key == "train" else out["rmse_tests"][key]
        r_main = _rank({r: values[r] for r in members + main})
        r_other = _rank({r: values[r] for r in members + other})
        ranks[main_form][key] = {r: r_main[r] for r in main}
        ranks[other_form][key] = {r: r_other[r] for r in other}
        for g, h in zip(main, other):
            rows.append([label, g, values[g], r_main[g], values[h], r_other[h]])
    return ranks, rows


def _collect_data(config: dict, ctx: RunContext, sets: list[str], notes: list[str]) -> dict:
    """Babble, then make the test sets: the training sequences, each test set's sequences and runs, and
    what the notes and the table need of them."""
    started = time.perf_counter()
    data_rng = np.random.default_rng(ctx.data_seed)
    scene = build_keyboard_scene(np.random.default_rng(ctx.data_seed))
    demo_opts = {k: float(v) for k, v in config["demonstrator"].items()}
    if "demonstrator" in sets:
        for notes_k in config["test_notes"]:  # a note off the keyboard or out of reach is named before babbling
            Demonstrator(scene, [int(n) for n in notes_k], **demo_opts)
    smd, brun = run_keyboard_babbling(ctx.data_seed, int(config["n_primitives"]),
                                      primitive_duration_s=float(config["primitive_duration_s"]),
                                      v_max_rad_s=float(config["v_max_rad_s"]), scene=scene,
                                      stream_overrides=config["stream_overrides"], progress=ctx.progress)
    brun.close()
    scale = float(config["command_scale"])
    cols = [i for i, nm in enumerate(smd.x_names) if modality_of(nm) in config["modalities"]]
    if not cols:
        raise ConfigError(f"forward: the scene's streams give no dimension of the modalities {config['modalities']}")
    x_names = [smd.x_names[i] for i in cols]
    x_tr = _touch(smd.x, smd.x_names, config["touch"])[:, cols]
    xn_tr = _touch(smd.x_next, smd.x_names, config["touch"])[:, cols]
    train, dropped_train = forward_sequences(x_tr, smd.m * scale, xn_tr)
    if not train:
        raise ConfigError("forward: babbling gave no complete sample (every step has a missing stream value)")
    seeds = data_rng.integers(0, 2**31, len(config["test_notes"]) + 1)
    tests: dict[str, list] = {}
    test_runs: dict[str, list] = {}
    info: dict[str, Any] = {}
    dropped_test = 0
    for name in sets:
        if name == "imitation":
            if config["touch"] != "binary" or "note" in x_names:
                notes.append("imitation test set left out: its trials log binary touch and no note (use touch=binary "
                             "and the modalities proprio, vision, touch)")
                continue
            tests[name], test_runs[name], info[name] = _imitation_set(config, ctx, smd, x_names, scale)
        elif name == "heldout":
            tests[name], test_runs[name] = _heldout_set(config, ctx, scene, int(seeds[-1]), cols, smd.x_names, scale)
        else:
            tests[name], test_runs[name], dropped_test = _demonstrator_set(config, scene, seeds[:-1], cols,
                                                                           smd.x_names, demo_opts, scale)
        if not tests[name]:
            notes.append(f"test set {name} has no complete step; left out")
            del tests[name], test_runs[name]
    if not tests:
        raise ConfigError("forward: no test set has a complete step")
    data_s = time.perf_counter() - started
    return {"train": train, "tests": tests, "test_runs": test_runs, "info": info, "x_names": x_names, "smd": smd,
            "scale": scale, "dropped_train": dropped_train, "dropped_test": dropped_test, "data_s": data_s}


def _results(config: dict, out: dict, d: dict, notes: list[str], learn_s: float) -> dict:
    """The scenario's results from the experiment's output ``out`` and the data ``d`` it learned and was
    tested on: ranks, the table beside Fig. 9, eq. 3 both ways, LWPR fields, family weights, notes."""
    train, test_runs, info, x_names, smd = d["train"], d["test_runs"], d["info"], d["x_names"], d["smd"]
    scale, dropped_train, dropped_test, data_s = d["scale"], d["dropped_train"], d["dropped_test"], d["data_s"]
    rows = out["rows"]
    set_names = out["test_sets"]
    rank_train = _rank({r: out["rmse_train"][r] for r in rows})
    rank_tests = {k: _rank({r: out["rmse_tests"][k][r] for r in rows}) for k in set_names}
    rank_test = rank_tests[set_names[0]]
    kind = {r: ("heterogeneous" if r == "ens-all" else "homogeneous" if r.startswith("ens-") else "single")
            for r in rows}
    table_rows = []
    for r in rows:
        fam = out["families"].get(r)
        paper = PAPER_FIG9.get(r) or (PAPER_FIG9["lwpr"] if fam == "lwpr" else "")
        table_rows.append([r, kind[r], out["rmse_train"][r], out["rmse_train_second_half"][r]]
                          + [out["rmse_tests"][k][r] for k in set_names] + [rank_train[r]]
                          + [rank_tests[k][r] for k in set_names] + [paper])
    first_runs = test_runs[set_names[0]]
    y_test = np.vstack([r["x_next"] for r in first_runs]) if first_runs else np.empty((0, len(x_names)))
    claims, claim_notes = _claims(out, x_names, y_test)
    notes.extend(claim_notes)
    if dropped_train or dropped_test:
        notes.append(f"{dropped_train} training and {dropped_test} demonstrator test steps dropped: a stream had no "
                     "valid sample (the hand out of the camera's view)")
    m_train = np.abs(smd.m).max()
    for name in set_names:
        m_k = max(float(np.abs(r["m"]).max()) for r in test_runs[name])
        notes.append(f"commands: babbling |m| <= {m_train:.3g} rad/s, {TEST_LABELS[name]} up to {m_k:.3g} rad/s "
                     f"({m_k / m_train:.1f} x)")
    if "demonstrator" in test_runs:
        missed = [(r["notes"], r["notes_played"]) for r in test_runs["demonstrator"]
                  if r["notes_played"] != r["notes"]]
        if missed:
            notes.append(f"demonstrator runs that did not play their notes (asked, heard): {missed}")
    if "imitation" in info:
        i = info["imitation"]
        notes.append(f"imitation test set: {i['trials']} trials ({i['successes']} played the demonstrated notes), "
                     f"proprio_reference={i['proprio_reference']}, constrain={i['constrain']}, {i['steps']} executed "
                     "steps")
    splits = [("train", "train")] + [(TEST_LABELS[k], k) for k in set_names]
    eq3_ranks, eq3_rows = _eq3_table(out, splits)
    per_family = np.asarray(out["weights"]["per_family"])
    median_weight = dict(zip(out["weights"]["families"], np.median(per_family, axis=0).tolist()))
    fam_w = {m: w for m, w in zip(out["weights"]["members"], out["final_weights"]["ens-all"])}
    lwpr_cfg = default_pool_config() | dict(config["pool"])
    field_rows = [[m, lwpr_cfg["lwpr_w_gen"][k] if isinstance(lwpr_cfg["lwpr_w_gen"], list) else lwpr_cfg["lwpr_w_gen"],
                   " ".join(str(v) for v in f), int(sum(f)), fam_w.get(m, float("nan"))]
                  for k, (m, f) in enumerate(out["fields"].items())]
    n_train = out["n_train"]

    def _runs_json(name: str) -> list[dict]:
        keep = ("notes", "notes_played", "seed")
        return [{**{k: r[k] for k in keep if k in r}, "t_s": np.asarray(r.get("t_s", [])).tolist(),
                 "m_rad_s": np.asarray(r["m"]).tolist(), "x_next": np.asarray(r["x_next"]).tolist()}
                for r in test_runs[name]]

    tests_json = {k: {"label": TEST_LABELS[k], "n": out["n_tests"][k], "runs": _runs_json(k),
                      "rmse": out["rmse_tests"][k], "rmse_per_dim": out["rmse_tests_per_dim"][k],
                      "rank": rank_tests[k], "predictions_by_row": out["test_predictions_by_set"][k]}
                  for k in set_names}
    first = set_names[0]
    results = {
        "rows": rows,
        "rows_other_eq3": out["rows_other_eq3"],
        "kinds": kind,
        "rmse_train": out["rmse_train"],
        "rmse_train_second_half": out["rmse_train_second_half"],
        "rmse_test": out["rmse_test"],
        "rmse_test_per_dim": out["rmse_test_per_dim"],
        "rank_train": rank_train,
        "rank_test": rank_test,
        "test_sets": set_names,
        "rank_eq3": eq3_ranks,
        "heterogeneous_lowest": {"train": rank_train["ens-all"] == 1, "test": rank_test["ens-all"] == 1,
                                 **{k: rank_tests[k]["ens-all"] == 1 for k in set_names}},
        "families": out["families"],
        "median_family_weight": median_weight,
        "lwpr_fields": out["fields"],
        "curves": out["curves"],
        "weights": {"families": out["weights"]["families"], "per_family": out["weights"]["per_family"],
                    "members": out["weights"]["members"]},
        "final_weights": out["final_weights"],
        "x_names": x_names,
        "m_names": list(smd.m_names),
        "command_scale": scale,
        "touch": config["touch"],
        "train": {"n": n_train, "n_sequences": len(train), "dropped": dropped_train,
                  "x_next": np.vstack([Y for _, Y in train]).tolist(), "predictions": out["train_predictions"]},
        "test": {"set": first, "n": out["n_tests"][first], "dropped": dropped_test if first == "demonstrator" else 0,
                 "runs": tests_json[first]["runs"], "predictions_by_row": out["test_predictions_by_set"][first]},
        "tests": tests_json,
        "data_s": data_s,
        "learn_s": learn_s,
        "learn_ms_per_sample": 1e3 * learn_s / max(n_train + sum(out["n_tests"].values()), 1),
        "table": {"title": f"forward models: RMSE (mean over {len(x_names)} dims of {', '.join(config['modalities'])}"
                           f", touch {config['touch']}) on {n_train} babbling points ({config['n_primitives']} "
                           "primitives) and the test sets "
                           + ", ".join(f"{TEST_LABELS[k]} {out['n_tests'][k]}" for k in set_names)
                           + f"; eq. 3 with {'normalised' if out['normalise_beta'] else 'printed'} beta",
                  "columns": ["row", "kind", "train", "train 2nd half"] + [f"test {TEST_LABELS[k]}" for k in set_names]
                             + ["rank train"] + [f"rank {k}" for k in set_names] + ["paper 002 Fig. 9"],
                  "rows": table_rows},
        "extra_tables": [
            {"title": "eq. 3 both ways: each ensemble's RMSE and rank among the 20 models and the 5 ensembles of its "
                      "form", "columns": ["split", "ensemble", "RMSE (" + ("normalised" if out["normalise_beta"]
                                                                              else "printed") + " beta)", "rank",
                                           "RMSE (" + ("printed" if out["normalise_beta"] else "normalised")
                                           + " beta)", "rank"],
             "rows": eq3_rows},
            {"title": "LWPR receptive fields per output after training (Fig. 9's 'different weight activation "
                      "thresholds')", "columns": ["model", "w_gen", "fields per output", "fields", "final weight"],
             "rows": field_rows},
            {"title": "median weight per family in the heterogeneous ensemble over training (Fig. 8: LWPR about 0.35)",
             "columns": ["family", "median weight"], "rows": [[f, w] for f, w in median_weight.items()]},
            {"title": "paper 002's statements (Figs 7-10) against this run",
             "columns": ["statement", "paper", "simulation", ""], "rows": claims}],
        "notes": notes,
    }
    return results


def run(config: dict, ctx: RunContext) -> dict:
    _check_test_notes(config["test_notes"])
    sets = list(dict.fromkeys(config["test_sets"]))
    bad = [t for t in sets if t not in TEST_SETS]
    if bad or not sets:
        raise ConfigError(f"forward: test_sets must list some of {', '.join(TEST_SETS)}, got {config['test_sets']!r}")
    if config["touch"] not in TOUCH_CHOICES:
        raise ConfigError(f"forward: touch must be one of {', '.join(TOUCH_CHOICES)}, got {config['touch']!r}")
    exp_cfg = {"alpha": config["alpha"], "families": list(config["families"]),
               "reset_between_sequences": bool(config["reset_between_sequences"]),
               "n_curve_points": int(config["n_curve_points"]), "seed": int(ctx.seed), "pool": dict(config["pool"]),
               "normalise_beta": bool(config["normalise_beta"])}
    notes: list[str] = []
    # the pool's settings are checked before any data are collected (a wrong list length is named here)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            build_pool(8, 4, exp_cfg["pool"], families=exp_cfg["families"], seed=exp_cfg["seed"])
        except ValueError as exc:
            raise ConfigError(f"forward: {exc}") from None
    for w in dict.fromkeys(str(w.message) for w in caught):
        warnings.warn(w, UserWarning, stacklevel=2)
        notes.append(f"{w} (the table has no LWPR rows)")

    d = _collect_data(config, ctx, sets, notes)
    train, tests, test_runs, x_names = d["train"], d["tests"], d["test_runs"], d["x_names"]
    bar = ctx.progress(total=sum(len(U) for U, _ in train), desc="learning online")
    started = time.perf_counter()
    out = run_forward_experiment(train, tests, exp_cfg, progress=lambda done, total: bar.update(1))
    bar.close()
    learn_s = time.perf_counter() - started
    _record(ctx.recorder, out, test_runs, x_names)

    return _results(config, out, d, notes, learn_s)
