"""``testbed imitate``: imitation of demonstrated notes with a constrained joint (paper 002, 3.2-3.3, 5.2).

The run babbles once on the keyboard (``--primitives``, 80 by default: eq. 10, the paper's 1600
points), learns the forward-model ensemble on the babbling steps, lets the scripted demonstrator play
``--notes`` (64 then 67) and gives the imitator its hand image trajectory (135 points, tracked by
optical flow on the eye images), a synthetic touch reference and the constraint (``--constrain``: a
joint held at its start angle, the shoulder yaw by default as in Fig. 11). Then ``--repeat`` trials
(50) run closed loop through the scene's streams, each from the home pose (``start``: from a pose
where the held joints leave the keys within reach when home does not,
:func:`agents.imitation.feasible_start`) with its own copy of S, A and the ensemble and its own seed
(drawn up front). The scene is laid out as the paper's Figs. 1 and 6 (``layout``; its figures are
printed first, as ``testbed scene keyboard`` does). A trial succeeds when the note-ons heard while
imitating (repeats merged) equal the demonstrated ones. See :mod:`agents.imitation`
for the controller and every choice the paper leaves open.

``--proprio-reference`` (``proprio_reference``): ``held`` (default) is the paper's information set: the
imitator's error vector has k = 4 rows, the hand's image x and y, binary touch and the held joint's
constant reference (its start angle; section 4, sec. 5.2), and nothing it reads comes from the
simulator's kinematics, true positions or the demonstrator's joint log. ``oracle-ik`` references every
joint to the demonstrator's recorded joint trajectory re-solved by the scene's own MuJoCo kinematics
with the held joint at its start angle (:func:`agents.imitation.demonstrated_joint_reference`): exact
inverse kinematics that a robot imitating from its camera does not have. Every output of such a run
says so (the table's row, ``summary.oracle``, ``notes``, the recording's ``imitation/oracle`` text);
``demonstration.joint_reference`` in the JSON holds the target. Table 1 always uses image and touch
only (k = 3), as the paper.

``placement`` (and ``summary.placement``) says where the fingertip went, per demonstrated note, from the
encoder readings by forward kinematics (evaluation only; the imitator never sees it): its offset across
the key row at first contact against the 5.5 mm that clears the neighbouring keys, and its offset from
the demonstrator's at the hover before the press, along and across the eye camera's line of sight. One
camera image fixes the hand only up to that line; how much of a slide along it lands across the key
row is the scene's figure (``scene`` in the JSON). ``--set camera_eye_m=[x,y,z]`` (with
``camera_target_m``) moves the eye for a viewpoint experiment; that is not the iCub's head.

Results: successes beside the paper's 45/50, each failure by cause (``summary.failures``: neighbour key
sounded, key touched but not sounded, wrong order, no contact), Algorithm 1's explorations per trial,
the vision tracker's error, ``summary.empty_searches`` (an empty range search is no
error: the arm holds still and it is counted), the error per modality over the reference points
(mean and std over trials, Fig. 11), the per-step log of the first trials (demonstrated vs executed
trajectories, notes and touch; also in the recording). ``--sweeps`` adds Fig. 12 (radius, and
primitives 20/50/80, 10 trials each); ``--table1`` runs Table 1 instead (ANN, LWPR and the proposed
method on the task without constraint, MSE +- std over 10 trials).
"""

from __future__ import annotations

import warnings

import numpy as np

from agents.imitation import (
    LATERAL_CLEARANCE_M,
    MODALITIES,
    ORACLE_IK_LABEL,
    ImitationExperiment,
    error_over_time,
    placement_over_trials,
    run_imitation_experiment,
    summarise_trials,
)
from agents.imitator import constrained_joints
from common.errors import ConfigError
from sim.recorder import blueprint_for
from sim.scenes.keyboard import format_task_figures, task_figures

from .base import RunContext
from .papers import IMITATION_SUCCESSES, TABLE1_MSE
from .play import _parse_notes

#: paper 002, section 5.2 and Table 1 (scenarios/papers.py)
PAPER_SUCCESSES = IMITATION_SUCCESSES
PAPER_TABLE1 = TABLE1_MSE


def default_config() -> dict:
    """The experiment's settings (:class:`agents.imitation.ImitationExperiment`, the imitator's among them)
    and how many trials' per-step logs go into the JSON and the recording."""
    return {**ImitationExperiment().flat(), "steps_in_json": 10}


def quick_config() -> dict:
    # 2 trials: the optical-flow tracker renders every eye image; 5 trials took 68 s of CPU, 3 took 63 s
    return {"repeat": 2, "primitives": 40, "forward_families": ["rarx"], "sweep_repeat": 2, "table1_repeat": 2,
            "sweep_radii": [0.1, 0.3], "sweep_primitives": [10, 20], "steps_in_json": 2}


def add_arguments(parser) -> None:
    parser.add_argument("--repeat", type=int, default=None, metavar="N", help="number of trials (default 50)")
    parser.add_argument("--constrain", default=None, metavar="JOINT",
                        help="joint(s) held at the start angle: none, shoulder_pitch, shoulder_yaw (default), both")
    parser.add_argument("--proprio-reference", default=None, metavar="KIND",
                        help="reference of the joint rows: held (only the constrained joint, to its start angle: "
                             "the paper's k = 4 rows, default) or oracle-ik (every joint to a pose solved by the "
                             "simulator's inverse kinematics, which a camera-imitating robot does not have)")
    parser.add_argument("--radius", type=float, default=None, help="range of the search (Fig. 12a; default 0.3)")
    parser.add_argument("--primitives", type=int, default=None, help="babbling primitives (default 80; Fig. 12b)")
    parser.add_argument("--notes", default=None, help="comma-separated MIDI notes or names (default 64,67)")
    parser.add_argument("--sweeps", action="store_true", help="also run Fig. 12's sweeps over radius and primitives")
    parser.add_argument("--table1", action="store_true", help="run Table 1 (ANN, LWPR, proposed) instead")


def config_from_args(config: dict, args) -> dict:
    config = dict(config)
    for key in ("repeat", "constrain", "proprio_reference", "radius", "primitives"):
        value = getattr(args, key, None)
        if value is not None:
            config[key] = value
    if getattr(args, "notes", None) is not None:
        try:
            config["notes"] = _parse_notes(args.notes)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace("play:", "imitate:")) from None
    if getattr(args, "sweeps", False):
        config["sweeps"] = True
    if getattr(args, "table1", False):
        config["table1"] = True
    return config


def _placement_note(placement: dict) -> str:
    parts = []
    for note, p in placement.items():
        if not p["touched"]:
            parts.append(f"{note}: never touched")
            continue
        h, c = p["hover_along_ray_mm"], p["contact_lateral_mm"]
        lat, px_h, px_c = (p["hover_lateral_mm"]["mean"], p["hover_image_error_px"]["mean"],
                           p["contact_image_error_px"]["mean"])
        across = p["hover_across_ray_mm"]["mean"]
        parts.append(f"{note}: at the hover before the press the fingertip was {h['mean']:.1f} +- {h['std']:.1f} mm "
                     f"along the eye's line of sight from the demonstrator's and {across:.1f} mm across it (lateral "
                     f"{lat:+.1f} mm) with the hand "
                     f"image {px_h:.1f} px off; at first contact {c['mean']:+.1f} +- {c['std']:.1f} mm across the key "
                     f"row (image {px_c:.1f} px off), {p['within_clearance']}/{p['touched']} within the "
                     f"{LATERAL_CLEARANCE_M * 1e3:.1f} mm that clears the neighbours; deepest "
                     f"{p['press_depth_mm']['mean']:.1f} +- {p['press_depth_mm']['std']:.1f} mm below the key's top "
                     + (f"(the demonstrator reached {p['demonstrator_reached_mm']:.1f} mm, aiming at "
                        f"{p['demonstrated_depth_mm']:.1f} mm, past the key's stop)"
                        if p.get("demonstrator_reached_mm") is not None else
                        f"(the demonstrator aims {p['demonstrated_depth_mm']:.1f} mm)"))
    ray = next((p["ray_key_row_component"]["mean"] for p in placement.values() if p["ray_key_row_component"]), None)
    tail = (f"; the eye's line of sight to these keys runs {ray:.2f} along the key row: a hand that matches the "
            f"image d mm deeper along it is {ray:.2f} d mm off across the keys" if ray is not None else "")
    return "fingertip placement (forward kinematics of the encoders, evaluation only): " + "; ".join(parts) + tail


def _record(rec, demo, trials, image_size, joint_ref=None) -> None:
    if not rec.enabled:
        return
    w, h = image_size
    rec.log_static_text("imitation/oracle", ORACLE_IK_LABEL if joint_ref is not None else
                        "held: the paper's information set (hand image, binary touch, the held joint's "
                        "constant reference); no oracle")
    for i, t_s in enumerate(demo.t_s):
        rec.set_time(float(t_s))
        r = demo.reference[i]
        rec.log_points2d("imitation/demonstrated/vision", np.array([[r[0] * w, r[1] * h]]), radii=-4.0,
                         color=(40, 40, 200))
        rec.log_scalars("imitation/demonstrated/touch", [float(r[2])], names=["p*"])
        if joint_ref is not None:
            rec.log_scalars("imitation/demonstrated/q", joint_ref.normalised[i], names=["q0*", "q1*", "q2*", "q3*"])
    for root, frames in (("imitation/eye/demonstration", demo.eye_frames),
                         ("imitation/eye/trial_00", trials[0].eye_frames if trials else [])):
        for t_s, rgb, pts in frames:
            rec.set_time(float(t_s))
            rec.log_image(root, rgb)
            rec.log_points2d(f"{root}/tracked_points", pts, radii=-2.0, color=(255, 220, 0))
            if len(pts):
                rec.log_points2d(f"{root}/hand", pts.mean(axis=0), radii=-5.0, color=(255, 60, 60))
    for n, trial in enumerate(trials):
        base = f"imitation/trial_{n:02d}"
        for s in trial.steps:
            rec.set_time(float(s["t_s"]))
            x = s["x"]
            rec.log_points2d(f"{base}/vision", np.array([[x[4] * w, x[5] * h]]), radii=-4.0, color=(220, 30, 30))
            rec.log_scalars(f"{base}/touch", [float(x[6]), float(s["reference"][2])], names=["p", "p*"])
            rec.log_scalars(f"{base}/q", x[:4], names=["q0", "q1", "q2", "q3"])
            rec.log_scalars(f"{base}/command", s["v"], names=["v0", "v1", "v2", "v3"])
            if s["e_r"] is not None:
                e = s["e_r"]
                # the proprio error over the referenced joints, as error_over_time has it
                extra = [float(np.linalg.norm(e[3:]))] if len(e) > 3 else []
                rec.log_scalars(f"{base}/error", [float(np.hypot(e[0], e[1])), float(abs(e[2]))] + extra,
                                names=["vision", "touch"] + (["proprio"] if extra else []))
        for e in trial.events:
            rec.set_time(float(e["t_s"]))
            rec.log_text(f"{base}/sound", f"{'note_on' if e['on'] else 'note_off'} {e['note']}"
                         f"{' (exploring)' if e['exploring'] else ''}")
    first = "imitation/trial_00"
    has_steps = bool(trials) and bool(trials[0].steps)
    has_error = has_steps and any(st["e_r"] is not None for st in trials[0].steps)
    plots = [{"name": "touch: demonstrated p* and executed p (first trial)",
              "paths": ["imitation/demonstrated/touch"] + ([f"{first}/touch"] if has_steps else [])}]
    if has_steps:
        plots += [{"name": "joint angles, normalised (first trial)" + (", and the joint target" if joint_ref else ""),
                   "paths": [f"{first}/q"] + (["imitation/demonstrated/q"] if joint_ref is not None else [])},
                  {"name": "velocity commands (first trial)", "paths": [f"{first}/command"]}]
    if has_error:
        plots.append({"name": "Fig. 11 tracking error per modality (first trial)", "paths": [f"{first}/error"]})
    rec.send_blueprint(blueprint_for(
        plots=plots,
        images=[{"name": "vision: demonstrated and executed hand paths (px)", "origin": "imitation",
                 "paths": ["imitation/demonstrated/vision"] + ([f"{first}/vision"] if has_steps else []),
                 "history": True, "size_px": (w, h)}]
        + [{"name": f"eye image and tracked points: {name}", "origin": f"imitation/eye/{name}", "size_px": (w, h)}
           for name, frames in (("demonstration", demo.eye_frames),
                                ("trial_00", trials[0].eye_frames if trials else [])) if frames],
        text_logs=[f"{first}/sound"] if trials and trials[0].events else [], world=None))


def _table1_rows(table1: dict) -> tuple[dict, list]:
    results, rows = {}, []
    for name, trials in table1.items():
        s = summarise_trials(trials)
        results[name] = {**s, "paper": PAPER_TABLE1[name]}
        rows.append([name] + [f"{s['mse_mean'][k]:.5f} +- {s['mse_std'][k]:.5f}"
                              for k in ("vision_x", "vision_y", "touch")]
                    + [f"{s['successes']}/{s['trials']}"]
                    + [" / ".join(f"{PAPER_TABLE1[name][k][0]:g}" for k in ("vision_x", "vision_y", "touch"))])
    return results, rows


def _table1_output(out: dict, table1: dict, notes_out: list) -> dict:
    res, rows = _table1_rows(table1)
    n = len(next(iter(table1.values()))) if table1 else 0
    out["table1"] = res
    out["table"] = {"title": f"imitate --table1: MSE +- std over {n} trials, no constraint (paper 002, Table 1)",
                    "columns": ["method", "vision x", "vision y", "touch", "successes", "paper (x / y / touch)"],
                    "rows": rows}
    for k in ("vision_x", "vision_y", "touch"):
        best = min(res, key=lambda m: res[m]["mse_mean"][k])
        if best != "proposed":
            notes_out.append(f"Table 1, {k}: {best} has the lowest MSE here ({res[best]['mse_mean'][k]:.5f} vs "
                             f"proposed {res['proposed']['mse_mean'][k]:.5f}); the paper has the proposed method "
                             f"lowest in every column")
    notes_out.append("ANN: the paper's '10 hidden layers' read as one hidden layer of 10 units "
                     "(learners/lm_network.py); ANN and LWPR are direct inverse models [du, dv, dp] -> v fitted "
                     "on the babbling steps and used without online learning or exploration")
    out["summary"] = {"table1": {m: {"mse_mean": r["mse_mean"], "mse_std": r["mse_std"],
                                     "successes": r["successes"]} for m, r in res.items()}}
    out["notes"] = notes_out
    done = ", ".join(f"{m} {r['successes']}/{r['trials']}" for m, r in res.items())
    print(f"table 1 done: {done}")
    return out


def _sweep_output(sweeps: dict, n_target: int, rows: list) -> dict:
    out = {"radius": {}, "primitives": {}}
    for kind in ("radius", "primitives"):
        for key, trials in sweeps[kind].items():
            out[kind][key] = {**summarise_trials(trials), "error": error_over_time(trials, n_target)}
        for mod in MODALITIES:
            vals = [v["error"][mod]["overall_mean"] if v["error"][mod] else np.nan for v in out[kind].values()]
            top = np.nanmax(vals) if np.any(np.isfinite(vals)) else np.nan
            for v, val in zip(out[kind].values(), vals):
                v.setdefault("normalised_error", {})[mod] = (None if not np.isfinite(val) or not top
                                                             else float(val / top))
        for key, v in out[kind].items():
            rows.append([f"{kind} {key}", f"{v['successes']}/{v['trials']}", "", v["successes_all_notes"],
                         v["empty_searches"], v["explorations"], f"{v['mse_mean']['vision_x']:.5f}",
                         f"{v['mse_mean']['vision_y']:.5f}", f"{v['mse_mean']['touch']:.3f}"])
    return out


def _failure_note(s: dict, trials, notes) -> str:
    fails = [t.notes_played for t in trials if not t.success]
    causes = ", ".join(f"{c} {k}" for c, k in s["failures"].items())
    return (f"{s['successes']}/{s['trials']} successes, below the paper's 45/50; failures by cause: {causes}; "
            f"heard {fails[:10]}{' ...' if len(fails) > 10 else ''}")


def _tracker_note(vt: dict) -> str:
    def one(st):
        if not st or "mean_px" not in st:
            return "n/a"
        return (f"{st['mean_px']:.1f} px mean, {st['p95_px']:.1f} px 95th percentile (offset std "
                f"{st['offset_std_px'][0]:.1f}, {st['offset_std_px'][1]:.1f} px; {st['detections']} detections in "
                f"{st['frames']} frames)")
    kind = (vt.get("demonstration") or {}).get("tracker", "?")
    imit = vt.get("imitation_mean_px")
    return (f"vision tracker {kind}: error against the hand's true image position (the hand site projected): "
            f"babbling {one(vt.get('babbling'))}; demonstration {one(vt.get('demonstration'))}; imitation "
            + (f"{imit:.1f} px mean over trials" if imit is not None else "n/a"))


def _reach_note(reach: dict, held) -> str:
    far = {n: r for n, r in reach.items() if max(r.values()) > 1.0}
    if far:
        return (f"with {', '.join(held)} held at the start angles the fingertip cannot reach the "
                f"demonstrated keys: it stays " + ", ".join(
                    f"{r['press_mm']:.0f} mm from {n}'s press point and {r['hover_mm']:.0f} mm from its "
                    f"hover point" for n, r in far.items())
                + " at best (free joints within their ranges); no imitation can play them")
    return f"with {', '.join(held)} held at the start angles the demonstrated keys stay within the fingertip's reach"


def run(config: dict, ctx: RunContext) -> dict:
    exp = ImitationExperiment.from_flat(config)
    res = run_imitation_experiment(exp, ctx.rng, seed=ctx.seed, data_seed=ctx.data_seed, progress=ctx.progress)
    demo, notes, n_prim = res.demo, [int(n) for n in exp.notes], res.n_primitives_babbled
    out: dict = {"demonstration": {"notes": demo.notes, "duration_s": demo.duration_s, "n_target": demo.n_target,
                                   "press_intervals_s": demo.press_intervals_s,
                                   "reference": demo.reference.tolist(), "t_s": demo.t_s.tolist()},
                 "babbling": res.babbling, "timing_s": dict(res.timing_s),
                 "viewpoint": {"camera_eye_m": config["camera_eye_m"], "camera_target_m": config["camera_target_m"],
                               "icub_left_eye": not (config["camera_eye_m"] or config["camera_target_m"])}}
    figures = task_figures(res.scene, notes)
    out["scene"] = figures
    out["vision_tracker"] = {"babbling": res.babbling.get("vision_tracker"), "demonstration": demo.tracker}
    notes_out: list[str] = ["scene: " + format_task_figures(figures).replace("\n  ", "; ")]
    missing = [n for n in notes if n not in res.babbling["notes"]]
    notes_out.append(f"babbling ({n_prim} primitives): keys touched in {res.babbling['primitives_touching']} "
                     f"(paper 002: 32 of 80), notes sounded in {res.babbling['primitives_with_note']}: "
                     f"{res.babbling['notes']}")
    if missing:
        text = (f"demonstrated notes {missing} were never heard during babbling ({n_prim} primitives): the imitator "
                f"has no experience of pressing them")
        warnings.warn(text, UserWarning, stacklevel=2)
        notes_out.append(text)
    if res.table1 is not None:
        return _table1_output(out, res.table1, notes_out)

    trials, joint_ref = res.trials, res.joint_reference
    if joint_ref is not None:
        out["demonstration"]["joint_reference"] = joint_ref.to_json()
        gap = joint_ref.fingertip_gap_mm
        notes_out.append(
            ORACLE_IK_LABEL + ": the demonstrator's encoder log"
            + (f", re-solved with {', '.join(joint_ref.held)} held at the start angle (the fingertip of the target "
               f"pose is {np.mean(gap):.2g} mm on average, {np.max(gap):.2g} mm at most, from the demonstrator's)"
               if joint_ref.resolved else ""))
    s = summarise_trials(trials)
    out["vision_tracker"]["imitation_mean_px"] = s["tracker_mean_px"]
    notes_out.append(_tracker_note(out["vision_tracker"]))
    n_keep = int(config["steps_in_json"])
    out["trials"] = [t.to_json(with_steps=i < n_keep) for i, t in enumerate(trials)]
    out["error_over_time"] = error_over_time(trials, demo.n_target)
    out["summary"] = {"successes": s["successes"], "trials": s["trials"], "paper_successes": list(PAPER_SUCCESSES),
                      "successes_all_notes": s["successes_all_notes"], "empty_searches": s["empty_searches"],
                      "demonstrated_in_order": s["demonstrated_in_order"],
                      "failures": s["failures"],
                      "explorations": s["explorations"], "explorations_per_trial": s["explorations_per_trial"],
                      "low_confidence_steps": s["low_confidence_steps"], "constrain": config["constrain"],
                      "proprio_reference": config["proprio_reference"],
                      "oracle": ORACLE_IK_LABEL if joint_ref is not None else None,
                      "referenced_rows": trials[0].referenced if trials else [],
                      "mse_mean": s["mse_mean"], "mse_std": s["mse_std"]}
    out["placement"] = placement_over_trials(trials)
    out["summary"]["placement"] = {n: {"touched": p["touched"], "within_clearance": p["within_clearance"],
                                       "contact_lateral_mm": p["contact_lateral_mm"],
                                       "hover_along_ray_mm": p["hover_along_ray_mm"]}
                                   for n, p in out["placement"].items()}
    _record(ctx.recorder, demo, trials[:n_keep], res.image_size, joint_ref)
    label = f"constrain {config['constrain']}" + (", ORACLE-IK joint target (not a camera robot's)"
                                                   if joint_ref is not None else "")
    rows = [[label, f"{s['successes']}/{s['trials']}",
             f"{PAPER_SUCCESSES[0]}/{PAPER_SUCCESSES[1]}", s["successes_all_notes"], s["empty_searches"],
             s["explorations"], f"{s['mse_mean']['vision_x']:.5f}", f"{s['mse_mean']['vision_y']:.5f}",
             f"{s['mse_mean']['touch']:.3f}"]]
    if res.sweeps is not None:
        out["sweeps"] = _sweep_output(res.sweeps, demo.n_target, rows)
        if joint_ref is not None:  # every row of an oracle-ik run says so
            for row in rows[1:]:
                row[0] = f"{row[0]}, ORACLE-IK"
    out["table"] = {"title": f"imitate: notes {demo.notes}, {s['trials']} trials, {n_prim} babbling primitives, "
                             f"radius {config['radius']}",
                    "columns": ["run", "successes", "paper", "all notes", "empty searches", "explorations",
                                "MSE vision x", "MSE vision y", "MSE touch"], "rows": rows}
    if s["successes"] < PAPER_SUCCESSES[0] * s["trials"] / PAPER_SUCCESSES[1]:
        notes_out.append(_failure_note(s, trials, notes))
    notes_out.append(_placement_note(out["placement"]))
    if res.start is not None:
        out["start"] = res.start
        if res.start["moved"]:
            notes_out.append(f"start: with {config['constrain']} held the home pose leaves the keys out of reach; "
                             f"the trials start from {np.round(res.start['qpos_rad'], 3).tolist()} rad instead "
                             f"(agents.imitation.feasible_start; start=home keeps the home pose)")
    if res.reach is not None:
        out["reach_with_held_joints"] = {str(n): r for n, r in res.reach.items()}
        notes_out.append(_reach_note(res.reach, constrained_joints(config["constrain"])))
    if s["demonstrated_in_order"] != s["successes"]:
        notes_out.append(f"{s['demonstrated_in_order']}/{s['trials']} trials sounded the demonstrated notes in order "
                         f"when other notes are allowed besides them (not counted as successes: the sound then "
                         f"differs from the demonstration's)")
    if s["successes_all_notes"] != s["successes"]:
        notes_out.append(f"counting also the notes sounded by Algorithm 1's exploration primitives, "
                         f"{s['successes_all_notes']}/{s['trials']} trials succeed")
    notes_out.append(f"forward ensemble: families {', '.join(config['forward_families'])} (the paper's pool of 20 "
                     f"is esn, oesgp, rarx, lwpr; smaller by default for run time, --set forward_families=...)")
    out["notes"] = notes_out
    per = s["explorations_per_trial"]
    a1 = trials[0].algorithm1 if trials else {}
    notes_out.append(f"Algorithm 1 (sigma {a1.get('sigma')}, threshold {a1.get('threshold')}, kappa_bar "
                     f"{a1.get('kappa_bar')}): "
                     f"{s['low_confidence_steps']} low-confidence steps (C_r or C_p below the threshold), "
                     f"{s['explorations']} explorations in {s['trials']} trials, per trial {per[:50]}"
                     f"{' ...' if len(per) > 50 else ''}")
    print(f"successes: {s['successes']}/{s['trials']} (paper {PAPER_SUCCESSES[0]}/{PAPER_SUCCESSES[1]}), "
          f"empty searches {s['empty_searches']}, Algorithm 1 explorations per trial {per[:20]}"
          f"{' ...' if len(per) > 20 else ''}")
    return out
