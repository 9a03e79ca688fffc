"""``testbed play``: the scripted demonstrator plays notes on the keyboard scene (paper 002, sec. 5.2).

``--notes 64,67`` (MIDI numbers or names such as E4,G4) are pressed in order with the fingertip:
inverse kinematics (``dm_control.utils.inverse_kinematics``) gives the hover and press poses, and
the :class:`agents.demonstrator.Demonstrator` runs closed loop through the scene's streams (proprio to wait
for the arm, sound to know the note sounded). ``notes_played`` are the note-ons of the sound stream;
``--midi PATH`` writes the performance as a MIDI file. A note outside the keyboard or out of reach
is refused with the reachable keys listed. This demonstrator is the imitation target.
"""

from __future__ import annotations

import time

import numpy as np

from agents.demonstrator import DEMONSTRATOR_KEYS, demonstrator_defaults, play_notes
from common.errors import ConfigError
from common.keyvalue import split_list
from sim.midi import note_name, note_number, write_midi
from sim.recorder import blueprint_for
from sim.scenes.keyboard import build_keyboard_scene

from .base import RunContext


def default_config() -> dict:
    return {
        "notes": [60, 64, 67],
        "layout": "front",           # sim.scenes.keyboard.LAYOUTS: the paper's Figs. 1 and 6, or the former side
        "midi_path": "",             # write the performance here ("" = not written)
        # the demonstrator's control rate (Hz), its minimum-jerk move from key to key, press and release,
        # and how long it waits for the note (s): agents.demonstrator.Demonstrator's own defaults
        **demonstrator_defaults(),
        "record_rate_hz": 30.0,
        "stream_overrides": [],
    }


def quick_config() -> dict:
    return {"notes": [64]}


def add_arguments(parser) -> None:
    parser.add_argument("--notes", default=None, help="comma-separated MIDI notes or names, e.g. 60,64,67 or C4,E4")
    parser.add_argument("--midi", default=None, metavar="PATH", help="write the performance as a MIDI file")


def _parse_notes(text, what: str = "--notes") -> list[int]:
    if isinstance(text, (list, tuple)):
        items = list(text)
    else:
        items = split_list(str(text), what=f"play: {what}", error=ConfigError)
    out = []
    for item in items:
        item = str(item).strip() if not isinstance(item, int) else item
        try:
            out.append(int(item))
        except ValueError:
            try:
                out.append(note_number(item))
            except ValueError as exc:
                raise ConfigError(f"play: {exc}") from None
    if not out:
        raise ConfigError("play: give at least one note (--notes 60,64,67)")
    return out


def config_from_args(config: dict, args) -> dict:
    config = dict(config)
    if getattr(args, "notes", None) is not None:  # "" is refused by _parse_notes, not read as the default
        config["notes"] = _parse_notes(args.notes)
    if getattr(args, "midi", None) is not None:
        if not str(args.midi).strip():
            raise ConfigError("play: --midi '': give a file name")
        config["midi_path"] = args.midi
    return config


def run(config: dict, ctx: RunContext) -> dict:
    notes = _parse_notes(config["notes"])
    rng_scene, _ = ctx.rng.spawn(2)
    scene = build_keyboard_scene(rng_scene, layout=config["layout"])
    rec = ctx.recorder
    if rec.enabled:
        rec.log_model(scene.model)
    started = time.perf_counter()
    result = play_notes(scene, notes, seed=ctx.seed, stream_overrides=config["stream_overrides"],
                        recorder=rec if rec.enabled else None, record_rate_hz=config["record_rate_hz"],
                        demonstrator_options={k: float(config[k]) for k in DEMONSTRATOR_KEYS})
    wall_s = time.perf_counter() - started
    run_ = result.run
    if rec.enabled:
        for name in run_.specs:
            s = run_.samples(name)
            for i in range(len(s)):
                rec.set_time(float(s.t_s[i]))
                if name == "vision":
                    if np.all(np.isfinite(s.value[i])):
                        rec.log_points2d("sensors/vision/hand", s.value[i][None, :], radii=-5.0, color=(220, 30, 30))
                elif name == "touch":
                    rec.log_scalars("sensors/touch/p", s.value[i, -1:], names=["p"])
                elif name == "proprio":
                    rec.log_scalars("sensors/proprio/q", s.value[i, :4])
                else:
                    rec.log_scalars(f"sensors/{name}/note", s.value[i], names=["note"])
        for e in result.events:
            rec.set_time(float(e["t_s"]))
            rec.log_text("sensors/sound/events", f"{'note_on' if e['on'] else 'note_off'} {int(e['note'])}")

        rec.send_blueprint(blueprint_for(
            plots=[{"name": "joint angles (rad)", "paths": ["sensors/proprio/q"]},
                   {"name": "touch and notes", "paths": ["sensors/touch/p"] + [
                       f"sensors/{n}/note" for n in run_.specs if n not in ("vision", "touch", "proprio")]}],
            images=[{"name": "vision: hand in the head camera (px)", "origin": "sensors/vision",
                     "history": True, "size_px": (run_.specs["vision"].options.get("width", 320),
                                 run_.specs["vision"].options.get("height", 240))}] if "vision" in run_.specs else [],
            world_bounds=rec.world_bounds_m, world_name="arm and keyboard (3D)"))
    run_.close()
    midi = None
    if config["midi_path"]:
        midi = str(write_midi(result.events, config["midi_path"]))
    rows = [[i + 1, n, note_name(n), result.notes_played[i] if i < len(result.notes_played) else None]
            for i, n in enumerate(notes)]
    ok = result.notes_played == notes
    out = {
        "notes_asked": notes,
        "notes_played": result.notes_played,
        "success": ok,
        "events": [{"t_s": float(e["t_s"]), "note": int(e["note"]), "velocity": int(e["velocity"]), "on": bool(e["on"])}
                   for e in result.events],
        "duration_s": result.duration_s,
        "midi": midi,
        "realtime_factor": result.duration_s / wall_s if wall_s > 0 else None,
        "table": {"title": f"play: notes played {result.notes_played}", "columns": ["#", "note", "name", "played"],
                  "rows": rows},
        "notes": [] if ok else [f"asked for {notes}, heard {result.notes_played}"],
    }
    print(f"notes_played: {result.notes_played}")
    return out
