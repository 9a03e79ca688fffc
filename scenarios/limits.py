"""What every scenario's configuration values may be: ranges and choice lists, by dotted key.

``LIMITS[scenario][key]`` is a :class:`Limit` for the value at the dotted ``key`` of that scenario's
configuration (``"detection.duration_s"``); for a list value the limit applies to every element.
``RELATIONS[scenario]`` holds checks that involve several keys. Types are not declared here: each
value must have the type of its default (``scenarios.base.apply_config_overrides`` coerces ``--set``
text to it); :attr:`Limit.types` only widens that where a default does not tell the whole story
(``p`` is ``None`` or a float). Stream overrides (``--stream STREAM.FIELD=VALUE``) are checked by
:func:`check_stream_override` against :data:`STREAM_FIELDS`.

Choice lists that live in a scenario module are named as ``"module:NAME"`` and imported when a
check needs them, so this table never goes out of step with the modules.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from agents.babbling import PRIMITIVE_DURATION_S
from agents.datasets import dataset_config
from common.atomic import check_output_path
from common.errors import ConfigError, OutputError
from models import model_path
from sim.scenes import ARM_JOINTS
from sim.scenes.keyboard import KEYBOARD_NOTES, KEYBOARD_STREAMS
from sim.streams import parse_override

__all__ = ["Limit", "LIMITS", "RELATIONS", "SHORTEST_RUN_S", "STREAM_FIELDS", "PHYSICS_RATE_HZ", "limits_for",
           "check_stream_override", "output_files"]

#: the arm scenes' physics rate: models/arm4/arm4.xml ``<option timestep="0.001">``; a sampling
#: rate above it would only repeat samples (and allocates arrays of rate x duration)
PHYSICS_RATE_HZ = 1000.0

_NONE = type(None)


@dataclass(frozen=True)
class Limit:
    """Allowed values of one configuration key (for a list: of each element).

    ``gt``/``ge``/``lt``/``le`` bound a number; ``choices`` is a tuple of allowed values or a
    ``"module:NAME"`` reference to one (a dict's keys count as its choices); ``length`` /
    ``min_length`` constrain a list; ``types`` widens the type of the default; ``check`` is an extra
    test returning an error text or ``None``; ``note`` says where a bound comes from.
    """

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple | str | None = None
    length: int | None = None
    min_length: int | None = None
    types: tuple[type, ...] | None = None
    check: Callable[[Any], str | None] | None = None
    note: str = ""

    def resolved_choices(self) -> tuple | None:
        if self.choices is None or isinstance(self.choices, tuple):
            return self.choices
        module_name, attr = self.choices.split(":")
        value = getattr(importlib.import_module(module_name), attr)
        return tuple(value)

    def describe(self) -> str:
        """The allowed values in words, e.g. ``> 0``, ``one of position, velocity``."""
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        choices = self.resolved_choices()
        if choices is not None:
            parts.append("one of " + ", ".join(str(c) for c in choices))
        if self.length is not None:
            parts.append(f"{self.length} values")
        if self.min_length is not None:
            parts.append(f"at least {self.min_length} value(s)")
        if not parts:
            return self.note or "any"
        text = ", ".join(parts)
        return f"{text} ({self.note})" if self.note else text

    def problem(self, value: Any) -> str | None:
        """What is wrong with ``value`` (the whole value: a list is checked element by element)."""
        if isinstance(value, list):
            if self.length is not None and len(value) != self.length:
                return f"has {len(value)} value(s), expected {self.length}"
            if self.min_length is not None and len(value) < self.min_length:
                return f"has {len(value)} value(s), expected at least {self.min_length}"
            for i, item in enumerate(value):
                bad = self._problem_scalar(item)
                if bad is not None:
                    return f"element {i} ({item!r}) {bad}"
        else:
            bad = self._problem_scalar(value)
            if bad is not None:
                return bad
        if self.check is not None:
            return self.check(value)
        return None

    def _problem_scalar(self, value: Any) -> str | None:
        if value is None:
            return None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value):
                return "is not a finite number"
            for bound, ok in ((self.gt, lambda b: value > b), (self.ge, lambda b: value >= b),
                              (self.lt, lambda b: value < b), (self.le, lambda b: value <= b)):
                if bound is not None and not ok(bound):
                    return "is outside the allowed range"
        choices = self.resolved_choices()
        if choices is not None and value not in choices:
            return "is not one of the allowed values"
        return None


def arm_joint_ranges_rad() -> list[tuple[str, float, float]]:
    """(joint, low, high) of the arm's joints, in ``sim.scenes.ARM_JOINTS`` order, from models/arm4/arm4.xml."""
    import xml.etree.ElementTree as ET


    ranges = {j.get("name"): j.get("range") for j in ET.parse(model_path("arm4")).getroot().iter("joint")}
    return [(name, *(float(v) for v in ranges[name].split())) for name in ARM_JOINTS]


def _start_pose_problem(value: Any) -> str | None:
    if not isinstance(value, list):
        return None
    for i, ((name, low, high), q) in enumerate(zip(arm_joint_ranges_rad(), value)):
        if not low - 1e-9 <= q <= high + 1e-9:
            return f"element {i} ({q!r}) is outside the range of joint {name}, [{low:g}, {high:g}] rad"
    return None


def _prior_problem(value: Any) -> str | None:
    if value in ("uniform", "depth") or Path(str(value)).is_file():
        return None
    return "is neither 'uniform', 'depth' nor an existing file"


def _note_lists_problem(value: Any) -> str | None:
    for i, notes in enumerate(value if isinstance(value, list) else []):
        if not isinstance(notes, list) or not notes:
            return f"element {i} ({notes!r}) is not a non-empty list of notes"
        bad = [n for n in notes if isinstance(n, bool) or not isinstance(n, int) or n not in KEYBOARD_NOTES]
        if bad:
            return (f"element {i} ({notes!r}) has {bad[0]!r}, not a key of the keyboard "
                    f"(MIDI {KEYBOARD_NOTES[0]}-{KEYBOARD_NOTES[-1]})")
    return None


def _existing_file_problem(value: Any) -> str | None:
    if not value or Path(str(value)).is_file():
        return None
    return "is not an existing file"


def _output_file_problem(value: Any) -> str | None:
    if not value:
        return None

    try:
        check_output_path(value, "path")
    except OutputError as exc:
        return f"cannot be written ({str(exc).removeprefix('path ')})"
    return None


def _note_list_problem(value: Any) -> str | None:
    for i, n in enumerate(value if isinstance(value, list) else []):
        if n not in KEYBOARD_NOTES:
            return f"element {i} ({n!r}) is not on the keyboard; keys: MIDI {KEYBOARD_NOTES[0]}-{KEYBOARD_NOTES[-1]}"
    return None


_POSITIVE = Limit(gt=0)
_COUNT = Limit(ge=1)
_RATE = Limit(gt=0, le=PHYSICS_RATE_HZ, note="the arm's physics rate")
_PROBABILITY_OPEN = Limit(gt=0, lt=1)
_FLAG = Limit(types=(bool,), note="true or false")
_STREAMS = Limit(types=(str,), note="STREAM.FIELD=VALUE texts, each checked as --stream checks it")
_OUTPUT_FILE = Limit(types=(str,), check=_output_file_problem, note="a writable file path, or empty for none")
_INPUT_FILE = Limit(types=(str,), check=_existing_file_problem, note="an existing file, or empty for none")
_STREAM_ORDER = Limit(choices="learners.evaluation:STREAM_ORDERS")
#: joint speed of a velocity primitive, rad/s: at 10 rad/s one 1 ms physics step (models/arm4/arm4.xml)
#: already turns a joint by 0.01 rad, and a 0.5 s half primitive by 5 rad, more than any joint's range
_JOINT_SPEED = Limit(ge=-10, le=10, note="rad/s; 10 rad/s crosses any arm joint's range in half a second")
#: a wall-clock sanity bound on simulated durations (s): an hour of simulated time per run
_DURATION = Limit(gt=0, le=3600, note="s, at most an hour of simulated time")


def _empty_or_xyz(value) -> str | None:
    """A point in metres or nothing: 0 or 3 values."""
    return None if len(value) in (0, 3) else f"has {len(value)} value(s), expected 0 or 3"


#: scenario -> dotted key -> limit
LIMITS: dict[str, dict[str, Limit]] = {
    "babble": {
        "duration_s": _POSITIVE,
        "primitive_duration_s": _POSITIVE,
        "scene": Limit(choices="scenarios.babble:SCENE_CHOICES"),
        "v_min_rad_s": _JOINT_SPEED,
        "v_max_rad_s": _JOINT_SPEED,
        "stream_overrides": _STREAMS,
        "actuator_mode": Limit(choices=("position", "velocity")),
        "start_pose_rad": Limit(length=4, check=_start_pose_problem,
                                note="one angle per arm joint, inside its range in models/arm4/arm4.xml"),
        "payload_kg": Limit(ge=0),
        "record_rate_hz": _RATE,
        "keyboard.n_primitives": _COUNT,
        "keyboard.primitive_duration_s": _POSITIVE,
        "keyboard.v_max_rad_s": Limit(gt=0, le=10, note="rad/s, as v_max_rad_s"),
        "keyboard.key_rate_hz": _RATE,
        "keyboard.save_npz": _OUTPUT_FILE,
    },
    "identify": {
        "arm": Limit(choices="agents.identification:ARM_PRESETS"),
        "n_samples": _COUNT,
        "rate_hz": _RATE,
        "move_duration_s": _POSITIVE,
        "window": _COUNT,
        "train_sizes": Limit(ge=1, min_length=1),
        "inputs": Limit(choices="scenarios.identify:INPUTS", min_length=1),
        "methods": Limit(choices="scenarios.identify:METHODS", min_length=1),
        "lssvm.selection_size": Limit(ge=2),
        "lssvm.max_train_size": Limit(ge=2),
        "network.hidden_sizes": Limit(ge=1, min_length=1),
        "network.max_epochs": _COUNT,
        "network.max_train_size": Limit(ge=2),
        "subsampling.inputs": Limit(choices="scenarios.identify:INPUTS"),
        "subsampling.sizes": Limit(ge=1),
        "detection.duration_s": _POSITIVE,
        "detection.n_pushes": _COUNT,
        "detection.magnitudes_n": Limit(gt=0, min_length=1),
        "detection.push_duration_s": _POSITIVE,
        "detection.false_alarm_quantile": _PROBABILITY_OPEN,
        "detection.input": Limit(choices="scenarios.identify:INPUTS"),
        "detection.reliable_rate": Limit(gt=0, le=1),
        "stream_overrides": _STREAMS,
    },
    "imitate": {
        "notes": Limit(ge=48, le=72, min_length=1,
                       note="MIDI keys of the keyboard, C3-C5; reach is checked at the start"),
        "repeat": _COUNT,
        "constrain": Limit(choices="agents.imitator:CONSTRAINTS"),
        "proprio_reference": Limit(choices="agents.imitation:PROPRIO_REFERENCES"),
        "layout": Limit(choices="sim.scenes.keyboard:LAYOUTS"),
        "start": Limit(choices="agents.imitation:STARTS"),
        "radius": Limit(gt=0, note="range of the search in normalised units (paper 002, Fig. 12a)"),
        "primitives": _COUNT,
        "n_target": Limit(ge=2),
        "kappa_bar": _COUNT,
        "n_explore": Limit(ge=0),
        "explore_duration_s": _POSITIVE,
        "command_gain": _POSITIVE,
        "max_speed_rad_s": _POSITIVE,
        "step_columns": Limit(choices="agents.imitator:STEP_COLUMNS"),
        "settle_steps": Limit(ge=0),
        "forward_families": Limit(choices="learners.forward_pool:FAMILIES"),
        "demo_move_s": _POSITIVE,
        "demo_press_s": _POSITIVE,
        "sweep_radii": Limit(gt=0, min_length=1),
        "sweep_primitives": Limit(ge=1, min_length=1),
        "sweep_repeat": _COUNT,
        "table1_repeat": _COUNT,
        "ann_hidden_units": _COUNT,
        "steps_in_json": Limit(ge=0),
        "sweeps": _FLAG,
        "table1": _FLAG,
        "babbling_path": _INPUT_FILE,
        "stream_overrides": _STREAMS,
        "camera_eye_m": Limit(types=(float,), check=_empty_or_xyz,
                              note="[] for the model's eye, or x,y,z in metres (world)"),
        "camera_target_m": Limit(types=(float,), check=_empty_or_xyz,
                                 note="[] for the model's aim, or x,y,z in metres (world)"),
    },
    "collect": {
        "dataset": Limit(choices="agents.datasets:DATASETS"),
        "dir": Limit(types=(str, _NONE), note="a writable folder, or null for data/DATASET(-quick)"),
        "quick": _FLAG,
        "repair": _FLAG,
        "stream_overrides": _STREAMS,
    },
    "grasp": {
        "object": Limit(choices="scenarios.grasp:OBJECT_NAMES", note="an object of models/objects/"),
        "individual": Limit(ge=0, note="0 = the nominal controller"),
        "hold_s": Limit(gt=0, le=60),
        "record_rate_hz": Limit(gt=0, le=250, note="the pads' scan rate"),
        "hand.flex_torque_limit_nm": Limit(gt=0, le=1.5, length=3,
                                           note="per finger f1, f2, f3; the proximal servos' range in bhand.xml"),
        "hand.dist_torque_limit_nm": Limit(gt=0, le=1.0, length=3,
                                           note="per finger f1, f2, f3; the distal servos' range in bhand.xml"),
        "hand.grip_load_coupling": Limit(note="squeeze rising with the load (human-like); a BH8 has none"),
        "hand.grasp_height_rel": Limit(gt=0, lt=1, length=2, note="low, high: shares of the object's height"),
        "stream_overrides": _STREAMS,
    },
    "audit": {
        "dataset": Limit(choices="agents.datasets:DATASETS"),
        "loaded_n": _POSITIVE,
        "rel_tol": _PROBABILITY_OPEN,
        "fingertip_n": _POSITIVE,
        "tail_fraction": Limit(gt=0, le=1),
        "loaded_share": Limit(gt=0, le=1),
        "single_cue_max": Limit(gt=0, le=1),
        "quick": _FLAG,
        "stream_overrides": _STREAMS,
    },
    "recognize": {
        "dataset": Limit(choices=("objects10", "bottles5")),
        "learners": Limit(choices="scenarios.recognize:LEARNERS", min_length=1),
        "epochs": _COUNT,
        "train_fraction": _PROBABILITY_OPEN,
        "frame_stride": _COUNT,
        "image_frames": Limit(choices=("newest", "episode")),
        "p": Limit(gt=1, le=2, types=(float, _NONE), note="OM-ELM's norm, paper 000 eq. 12"),
        "p_sweep": Limit(gt=1, le=2, types=(float,), note="OM-ELM's norm, paper 000 eq. 12"),
        "om_elm_hidden": _COUNT,
        "om_elm_hidden_layer": Limit(choices=("nystroem", "random")),
        "oselm_hidden": _COUNT,
        "curve_points": Limit(ge=2),
        "dataset_quick": _FLAG,
        "stream_overrides": _STREAMS,
        "order": _STREAM_ORDER,
        "single_cues": _FLAG,
        "splits": Limit(choices=("frame", "grasp", "instance"), min_length=1),
        "cue_set": Limit(choices="scenarios.recognize:CUE_SET_CHOICES"),
    },
    "forward": {
        "n_primitives": _COUNT,
        "primitive_duration_s": _POSITIVE,
        "v_max_rad_s": _POSITIVE,
        "test_notes": Limit(min_length=1, check=_note_lists_problem,
                            note="lists of MIDI notes on the keyboard, one list per demonstrator run"),
        "demonstrator.rate_hz": _RATE,
        "demonstrator.move_s": _POSITIVE,
        "demonstrator.press_s": _POSITIVE,
        "demonstrator.hold_timeout_s": _POSITIVE,
        "modalities": Limit(choices="scenarios.forward:MODALITIES", min_length=1),
        "test_sets": Limit(choices="scenarios.forward:TEST_SETS", min_length=1),
        "imitation_trials": _COUNT,
        "heldout_primitives": _COUNT,
        "touch": Limit(choices="scenarios.forward:TOUCH_CHOICES"),
        "normalise_beta": _FLAG,
        "command_scale": _POSITIVE,
        "alpha": Limit(gt=0.5, lt=1, note="paper 002 eq. 3: more weight on the cumulative error"),
        "families": Limit(choices="learners.forward_pool:FAMILIES", min_length=1),
        "n_curve_points": Limit(ge=2),
        "pool.esn_units": Limit(ge=1, min_length=1),
        "pool.esn_leak_rate": Limit(gt=0, le=1),
        "pool.esn_spectral_radius": _POSITIVE,
        "pool.esn_connectivity": Limit(gt=0, le=1),
        "pool.oesgp_units": Limit(ge=1, min_length=1),
        "pool.oesgp_length_scale": Limit(gt=0, min_length=1),
        "pool.oesgp_leak_rate": Limit(gt=0, le=1),
        "pool.oesgp_capacity": _COUNT,
        "pool.oesgp_noise_var": _POSITIVE,
        "pool.rarx_na": Limit(ge=1, min_length=1),
        "pool.rarx_nb": Limit(ge=1, min_length=1),
        "pool.rarx_forgetting": Limit(gt=0, le=1),
        "pool.lwpr_w_gen": Limit(gt=0, lt=1, min_length=1),
        "pool.lwpr_init_D": _POSITIVE,
        "pool.lwpr_init_alpha": _POSITIVE,
        "pool.lwpr_meta": _FLAG,
        "pool.lwpr_meta_rate": _POSITIVE,
        "reset_between_sequences": _FLAG,
        "pool.esn_input_scaling": Limit(gt=0, min_length=1),
        "pool.esn_initial_cov": _POSITIVE,
        "pool.esn_bias_scaling": Limit(ge=0),
        "pool.esn_readout": Limit(choices="learners.esn:READOUTS"),
        "pool.oesgp_eps": _PROBABILITY_OPEN,
        "pool.oesgp_input_scaling": _POSITIVE,
        "pool.oesgp_update_rule": Limit(choices="learners.sparse_gp:UPDATE_RULES"),
        "stream_overrides": _STREAMS,
    },
    "match": {
        "dataset": Limit(choices=("dictionary15",)),
        "object": Limit(types=(int, str), note="an object name of the dataset or its index"),
        "M": _COUNT,
        "prior": Limit(check=_prior_problem, note="uniform, depth, or a file with one weight per object"),
        "channels": Limit(choices=("taxels", "pads")),
        "methods": Limit(choices=("OEW", "EW", "L-SVM", "P-SVM", "G-SVM", "LR"), min_length=1),
        "offline.max_train": Limit(ge=2),
        "offline.gammas": Limit(gt=0, types=(float,)),
        "offline.degrees": Limit(ge=1),
        "top_objects": _COUNT,
        "dataset_quick": _FLAG,
        "stream_overrides": _STREAMS,
        "individual": Limit(note="index of the held-out individual (-1: the last), checked against the dataset's "
                                 "number of individuals"),
        "all": _FLAG,
        "order": _STREAM_ORDER,
    },
    "play": {
        "notes": Limit(min_length=1, check=lambda v: _note_list_problem(v),
                       note="MIDI keys of the keyboard; reach is checked at the start"),
        "layout": Limit(choices="sim.scenes.keyboard:LAYOUTS"),
        "midi_path": _OUTPUT_FILE,
        "rate_hz": _RATE,
        "move_s": Limit(gt=0, le=60, note="s, at least one control period 1/rate_hz"),
        "press_s": Limit(gt=0, le=60, note="s, at least one control period 1/rate_hz"),
        "hold_timeout_s": Limit(gt=0, le=60, note="s"),
        "record_rate_hz": _RATE,
        "stream_overrides": _STREAMS,
    },
}


def _babble_velocity_range(config: dict) -> str | None:
    if config["v_min_rad_s"] > config["v_max_rad_s"]:
        return (f"v_min_rad_s={config['v_min_rad_s']!r} is above v_max_rad_s={config['v_max_rad_s']!r}; "
                f"allowed: v_min_rad_s <= v_max_rad_s")
    return None


def _play_ramps_cover_a_control_period(config: dict) -> str | None:
    period = 1.0 / config["rate_hz"]
    for key in ("move_s", "press_s"):
        if config[key] < period:
            return (f"{key}={config[key]!r} is shorter than one control period 1/rate_hz = {period:g} s; "
                    f"allowed: {key} >= 1/rate_hz")
    return None


def _match_individual_exists(config: dict) -> str | None:
    count = int(dataset_config(config["dataset"], quick=bool(config["dataset_quick"]))["individuals"])
    value = config["individual"]
    if not -count <= value < count:
        size = "quick " if config["dataset_quick"] else ""
        return (f"individual={value!r}: the {size}{config['dataset']} dataset has {count} individual(s); "
                f"allowed: 0 to {count - 1}, or -1 to -{count} counted from the last")
    return None


# -- streams that must deliver samples during the run ---------------------------------------------
# A stream whose latency reaches past the end of a run gives the robot nothing: its samples arrive after
# the run. Each entry is a lower bound (s) on the shortest run of the scenario that reads its streams
# (the babbling, a demonstration, a trial, an episode), from the configuration alone.

def _demonstration_s(notes, move_s: float, press_s: float) -> float:
    """At least one move and one press-and-release per note (agents.demonstrator.Demonstrator)."""
    return len(notes) * (float(move_s) + 2 * float(press_s))


#: the keyboard streams' rate: an imitation trial lasts at least one control step per reference point
_KEYBOARD_RATE_HZ = KEYBOARD_STREAMS["proprio"].rate_hz

SHORTEST_RUN_S: dict[str, Callable[[dict], float]] = {
    "babble": lambda c: (c["keyboard"]["n_primitives"] * c["keyboard"]["primitive_duration_s"]
                         if c["scene"] == "keyboard" else c["duration_s"]),
    "forward": lambda c: min([c["n_primitives"] * c["primitive_duration_s"]]
                             + [_demonstration_s(n, c["demonstrator"]["move_s"], c["demonstrator"]["press_s"])
                                for n in c["test_notes"]]),
    "imitate": lambda c: min(c["primitives"] * PRIMITIVE_DURATION_S,
                             _demonstration_s(c["notes"], c["demo_move_s"], c["demo_press_s"]),
                             c["n_target"] / _KEYBOARD_RATE_HZ),
    "play": lambda c: _demonstration_s(c["notes"], c["move_s"], c["press_s"]),
    "identify": lambda c: min(c["n_samples"] / c["rate_hz"], c["detection"]["duration_s"]),
    "grasp": lambda c: c["hold_s"],
}


def _streams_arrive(scenario: str) -> Callable[[dict], str | None]:
    def check(config: dict) -> str | None:
        delays = {}
        for text in config.get("stream_overrides", []) or []:
            stream, name, value = parse_override(str(text))
            if name == "delay_s" and isinstance(value, (int, float)) and not isinstance(value, bool):
                delays[stream] = float(value)
        if not delays:
            return None
        shortest = float(SHORTEST_RUN_S[scenario](config))
        for stream, delay in delays.items():
            if delay >= shortest:
                return (f"stream override {stream}.delay_s={delay:g}: the {stream} stream's samples would arrive "
                        f"after the end of the run (the shortest run of {scenario} here lasts {shortest:g} s), so "
                        f"the robot would get no {stream} sample; allowed: {stream}.delay_s < {shortest:g} s")
        return None
    return check


#: scenario -> checks over several keys (each returns an error text or None)
RELATIONS: dict[str, list[Callable[[dict], str | None]]] = {
    "babble": [_babble_velocity_range],
    "play": [_play_ramps_cover_a_control_period],
    "match": [_match_individual_exists],
}
for _scenario in SHORTEST_RUN_S:
    RELATIONS.setdefault(_scenario, []).append(_streams_arrive(_scenario))


#: configuration keys that a flag of their own sets (named so in messages about them)
FLAG_OF_KEY = {"midi_path": "--midi", "dir": "--dir"}


def output_files(scenario: str | None, config: dict) -> list[tuple[str, Path]]:
    """``(name, path)`` of every file the configuration asks a run to write (keys of limit ``_OUTPUT_FILE``)."""
    out = []
    for key, limit in limits_for(scenario).items():
        if limit is not _OUTPUT_FILE:
            continue
        node: Any = config
        for part in key.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if node:
            out.append((FLAG_OF_KEY.get(key, f"--set {key}"), Path(str(node))))
    return out


def limits_for(scenario: str | None) -> dict[str, Limit]:
    """The limits of ``scenario`` (empty for a scenario without declared limits)."""
    return LIMITS.get(scenario or "", {})


# -- stream overrides ------------------------------------------------------------------------------

def _finite_numbers(value: Any) -> list[float] | None:
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        return None
    return [float(v) for v in items]


#: stream field -> (allowed values in words, test of a parsed value); fields not listed here are
#: left to ``sim.streams.apply_overrides``, which names the valid ones
STREAM_FIELDS: dict[str, tuple[str, Callable[[Any], bool]]] = {
    "rate_hz": (f"a number > 0 and <= {PHYSICS_RATE_HZ:g} (the physics rate)",
                lambda v: (n := _finite_numbers(v)) is not None and len(n) == 1 and 0 < n[0] <= PHYSICS_RATE_HZ
                and not isinstance(v, list)),
    "delay_s": ("a finite number >= 0",
                lambda v: not isinstance(v, list) and (n := _finite_numbers(v)) is not None
                and all(math.isfinite(x) and x >= 0 for x in n)),
    "noise_std": ("finite numbers >= 0 (one, or one per channel separated by commas)",
                  lambda v: (n := _finite_numbers(v)) is not None and all(math.isfinite(x) and x >= 0 for x in n)),
    "drift_std_per_sqrt_s": ("finite numbers >= 0 (one, or one per channel)",
                             lambda v: (n := _finite_numbers(v)) is not None
                             and all(math.isfinite(x) and x >= 0 for x in n)),
    "quantum": ("finite numbers >= 0 (one, or one per channel)",
                lambda v: (n := _finite_numbers(v)) is not None and all(math.isfinite(x) and x >= 0 for x in n)),
    "bias": ("finite numbers (one, or one per channel)",
             lambda v: (n := _finite_numbers(v)) is not None and all(math.isfinite(x) for x in n)),
    "dropout_prob": ("a number in [0, 1)",
                     lambda v: not isinstance(v, list) and (n := _finite_numbers(v)) is not None
                     and 0 <= n[0] < 1),
    "saturation": ("none, or LOW,HIGH with finite LOW <= HIGH",
                   lambda v: v is None or ((n := _finite_numbers(v)) is not None and len(n) == 2
                                           and all(math.isfinite(x) for x in n) and n[0] <= n[1])),
    "enabled": ("true or false", lambda v: isinstance(v, bool)),
    "window": ("a whole number >= 1 (physics steps)",
               lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               and float(v).is_integer() and v >= 1),
    "derivatives": ("numerical or simulator", lambda v: v in ("numerical", "simulator")),
    "width": ("a whole number of pixels in [1, 4096]",
              lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
              and float(v).is_integer() and 1 <= v <= 4096),
    "height": ("a whole number of pixels in [1, 4096]",
               lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               and float(v).is_integer() and 1 <= v <= 4096),
}


def check_stream_override(text: str) -> None:
    """Raise :class:`ConfigError` when a ``STREAM.FIELD=VALUE`` override has a value its field cannot take.

    The text is parsed as ``sim.streams`` parses it, so what is checked is what the run would get.
    """
    try:
        stream, name, value = parse_override(text)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    field = name.removeprefix("option.")
    if field in STREAM_FIELDS:
        allowed, ok = STREAM_FIELDS[field]
        if not ok(value):
            raw = text.split("=", 1)[1].strip()
            raise ConfigError(f"--stream {stream}.{name}={raw}: {stream}.{name} must be {allowed}")
