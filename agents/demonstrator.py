"""The scripted demonstrator of paper 002: a closed-loop player that presses keys with the fingertip.

``Demonstrator(scene, notes)`` is a controller for :meth:`sim.run.Run.advance`: it moves the fingertip
above each key and presses it (joint targets by inverse kinematics, :func:`sim.scenes.keyboard.key_targets`,
set-points offset for gravity); ``play_notes(...)`` runs it and returns the notes heard.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Iterable

import numpy as np

from agents.primitives import minimum_jerk
from common.errors import ConfigError
from sim.run import Action, Run
from sim.scenes.arm import ARM_JOINTS
from sim.scenes.base import Scene
from sim.scenes.keyboard import check_note, gravity_setpoint, key_targets, reachable_notes
from sim.sensors.sound import events_array


@dataclass
class Demonstrator:
    """Closed-loop player: presses ``notes`` in order with the fingertip (the imitation target).

    For each note: a minimum-jerk move of the servo set-points to the hover pose (fingertip
    ``HOVER_M`` above the key's press point), a wait until proprioception shows the arm there, a
    press to past the key's bottom, a hold until the ``sound`` stream reports the note sounding (or
    ``hold_timeout_s``), and a release back to the hover pose. Joint targets come from inverse
    kinematics (:func:`fingertip_ik`), set-points are offset for gravity (:func:`gravity_setpoint`).
    Acts at ``rate_hz``; reads ``proprio`` and ``sound`` from the run's observations; returns
    ``Action(done=True)`` after the last release. ``log`` records (t_s, phase, note) transitions.
    """

    scene: Scene
    notes: list[int]
    rate_hz: float = 50.0
    move_s: float = 1.0
    press_s: float = 0.25
    settle_tol_rad: float = 0.01
    settle_timeout_s: float = 1.0
    hold_timeout_s: float = 1.0
    log: list = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        self.notes = [int(n) for n in self.notes]
        if not self.notes:
            raise ConfigError("Demonstrator: give at least one note")
        for note in self.notes:
            check_note(self.scene, note)
            try:
                key_targets(self.scene, note)
            except ConfigError:
                reach = reachable_notes(self.scene)
                raise ConfigError(f"note {note} is out of the fingertip's reach; reachable keys: "
                                  f"{', '.join(map(str, reach))}") from None
        self._targets = [tuple(gravity_setpoint(self.scene, q) for q in key_targets(self.scene, n))
                         for n in self.notes]
        self._i = 0
        self._phase = "start"
        self._phase_t0 = 0.0
        self._from = None
        self._to = None
        self._ctrl = None

    def _start(self, phase: str, now_s: float, target: np.ndarray | None = None) -> None:
        self._phase, self._phase_t0 = phase, now_s
        if target is not None:
            self._from, self._to = self._ctrl.copy(), np.asarray(target, dtype=float)
        self.log.append((float(now_s), phase, self.notes[self._i] if self._i < len(self.notes) else None))

    def _ramp(self, now_s: float, duration_s: float) -> tuple[np.ndarray, bool]:
        s = (now_s - self._phase_t0) / duration_s
        pos = minimum_jerk(np.array([s]))[0][0]
        return self._from + (self._to - self._from) * pos, s >= 1.0

    def act(self, now_s: float, obs) -> Action:
        if self._ctrl is None:
            q = obs.latest("proprio")
            self._ctrl = gravity_setpoint(self.scene, q[:len(ARM_JOINTS)]) if q is not None else \
                np.asarray(self.scene.make_data().ctrl, dtype=float)
            self._start("approach", now_s, self._targets[0][0])
        hover, press = self._targets[min(self._i, len(self.notes) - 1)]
        if self._phase == "approach":
            self._ctrl, finished = self._ramp(now_s, self.move_s)
            if finished:
                self._start("settle", now_s)
        elif self._phase == "settle":
            q = obs.latest("proprio")
            q_hover = key_targets(self.scene, self.notes[self._i])[0]
            close = q is not None and np.max(np.abs(q[:len(ARM_JOINTS)] - q_hover)) < self.settle_tol_rad
            if close or now_s - self._phase_t0 >= self.settle_timeout_s:
                self._start("press", now_s, press)
        elif self._phase == "press":
            self._ctrl, finished = self._ramp(now_s, self.press_s)
            if finished:
                self._start("hold", now_s)
        elif self._phase == "hold":
            note = obs.latest("sound")
            if (note is not None and int(note[0]) == self.notes[self._i]) or \
                    now_s - self._phase_t0 >= self.hold_timeout_s:
                self._start("release", now_s, hover)
        elif self._phase == "release":
            self._ctrl, finished = self._ramp(now_s, self.press_s)
            if finished:
                self._i += 1
                if self._i >= len(self.notes):
                    self._start("done", now_s)
                    return Action(ctrl=self._ctrl, done=True)
                self._start("approach", now_s, self._targets[self._i][0])
        elif self._phase == "done":
            return Action(ctrl=self._ctrl, done=True)
        return Action(ctrl=self._ctrl)



@dataclass
class PlayResult:
    """What a demonstration produced: the notes heard (note-ons, in order), the events, the run."""

    notes_played: list[int]
    events: np.ndarray
    run: Any
    demonstrator: Demonstrator
    duration_s: float



def play_notes(scene: Scene, notes: Iterable[int], *, seed: int = 0, max_duration_s: float | None = None,
               stream_overrides: Iterable[str] = (), recorder=None, record_rate_hz: float = 30.0,
               demonstrator_options: dict | None = None, disabled: Iterable[str] = ()) -> PlayResult:
    """Run the :class:`Demonstrator` on ``notes`` from the scene's home pose; notes heard from the sound stream."""

    demo = Demonstrator(scene, list(notes), **(demonstrator_options or {}))
    specs = scene.stream_specs(list(stream_overrides), disabled=disabled)
    for needed in ("proprio", "sound"):
        if needed not in specs:
            raise ConfigError(f"the demonstrator reads the {needed!r} stream; do not disable it")
    run = Run(scene, specs, rng=np.random.default_rng(seed), recorder=recorder, record_rate_hz=record_rate_hz,
              keep_trace=False)
    per_note = demo.move_s + demo.settle_timeout_s + 2 * demo.press_s + demo.hold_timeout_s + 0.5
    limit = max_duration_s if max_duration_s is not None else 0.5 + per_note * len(demo.notes)
    run.advance(limit, demo)
    # let the last release reach the switches before reading the events
    run.advance(run.now_s + 0.2)
    sound = run.sensors["sound"]
    events = events_array(sound.events)
    played = [int(e.note) for e in sound.events if e.on]
    return PlayResult(played, events, run, demo, run.now_s)


#: the demonstrator's settings that a run may change (its pace and control rate), each field's default
#: the source of ``testbed play``'s configuration
DEMONSTRATOR_KEYS = ("rate_hz", "move_s", "press_s", "hold_timeout_s")


def demonstrator_defaults() -> dict:
    """The defaults of :data:`DEMONSTRATOR_KEYS` as the :class:`Demonstrator` dataclass declares them."""
    return {f.name: f.default for f in fields(Demonstrator) if f.name in DEMONSTRATOR_KEYS}
