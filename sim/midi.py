"""MIDI and pitch helpers: note names, equal-tempered frequencies, and note events written as a MIDI file.

Pitch: MIDI note 60 is C4 (middle C) and 69 is A4 = 440 Hz; ``f = 440 * 2 ** ((n - 69) / 12)`` Hz.
``write_midi(events, path)`` writes note events (``sim.sensors.sound.NoteEvent`` or any objects or
records with ``t_s``, ``note``, ``velocity``, ``on``) to a type-0 standard MIDI file with ``mido``, through a
temporary file and a rename; ``read_midi(path)`` reads the notes back with absolute times.

>>> note_name(60), note_name(61), note_frequency_hz(69), round(note_frequency_hz(60), 2)
('C4', 'C#4', 440.0, 261.63)
>>> note_number("A4"), note_number("C#3")
(69, 49)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from common.atomic import atomic_write

__all__ = ["note_name", "note_number", "note_frequency_hz", "write_midi", "read_midi", "TICKS_PER_BEAT",
           "TEMPO_US_PER_BEAT"]

_NAMES = ("C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B")
#: 1000 ticks per beat at 120 beats per minute: one tick = 0.5 ms, fine enough for 1 ms key scans
TICKS_PER_BEAT = 1000
TEMPO_US_PER_BEAT = 500_000


def note_name(note: int) -> str:
    """Scientific pitch name of MIDI note ``note`` (60 -> 'C4')."""
    note = int(note)
    if not 0 <= note <= 127:
        raise ValueError(f"MIDI note must be in 0-127, got {note}")
    return f"{_NAMES[note % 12]}{note // 12 - 1}"


def note_number(name: str) -> int:
    """MIDI note of a scientific pitch name ('C4' -> 60, 'F#3' -> 54, 'Bb3' -> 58)."""
    text = name.strip()
    letter = text[:1].upper()
    if letter not in "CDEFGAB" or not text:
        raise ValueError(f"not a note name: {name!r} (expected e.g. C4, F#3, Bb2)")
    rest = text[1:]
    shift = 0
    while rest[:1] in ("#", "b"):
        shift += 1 if rest[0] == "#" else -1
        rest = rest[1:]
    try:
        octave = int(rest)
    except ValueError:
        raise ValueError(f"not a note name: {name!r} (expected e.g. C4, F#3, Bb2)") from None
    note = _NAMES.index(letter) + shift + 12 * (octave + 1)
    if not 0 <= note <= 127:
        raise ValueError(f"note {name!r} is outside MIDI 0-127")
    return note


def note_frequency_hz(note: float) -> float:
    """Equal-tempered frequency (Hz) of MIDI note ``note``, A4 (69) = 440 Hz."""
    return float(440.0 * 2.0 ** ((float(note) - 69.0) / 12.0))


def _fields(event) -> tuple[float, int, int, bool]:
    if isinstance(event, np.void):
        return float(event["t_s"]), int(event["note"]), int(event["velocity"]), bool(event["on"])
    return float(event.t_s), int(event.note), int(event.velocity), bool(event.on)


def write_midi(events, path: str | os.PathLike, *, program: int = 0) -> Path:
    """Write note events to a standard MIDI file at ``path`` (atomically); times in seconds from 0.

    ``program``: General MIDI instrument (0 = acoustic grand piano). Events are sorted by time;
    note-offs are written as ``note_off`` messages with velocity 0.
    """
    import mido

    rows = sorted((_fields(e) for e in events), key=lambda r: (r[0], not r[3]))
    track = mido.MidiTrack()
    track.append(mido.MetaMessage("set_tempo", tempo=TEMPO_US_PER_BEAT, time=0))
    track.append(mido.Message("program_change", program=int(program), time=0))
    last_tick = 0
    for t_s, note, velocity, on in rows:
        if t_s < 0:
            raise ValueError(f"write_midi: event time {t_s} s is negative")
        tick = int(round(mido.second2tick(t_s, TICKS_PER_BEAT, TEMPO_US_PER_BEAT)))
        kind = "note_on" if on else "note_off"
        track.append(mido.Message(kind, note=note, velocity=int(np.clip(velocity, 1 if on else 0, 127)),
                                  time=tick - last_tick))
        last_tick = tick
    track.append(mido.MetaMessage("end_of_track", time=0))
    midi = mido.MidiFile(type=0, ticks_per_beat=TICKS_PER_BEAT)
    midi.tracks.append(track)
    return atomic_write(path, lambda fh: midi.save(file=fh))


def read_midi(path: str | os.PathLike) -> list[tuple[float, int, int, bool]]:
    """The notes of a MIDI file as (t_s, note, velocity, on), absolute times in seconds."""
    import mido

    out = []
    t = 0.0
    for msg in mido.MidiFile(str(path)):   # iterating a MidiFile yields delta times in seconds
        t += msg.time
        if msg.type == "note_on" and msg.velocity > 0:
            out.append((t, int(msg.note), int(msg.velocity), True))
        elif msg.type == "note_off" or (msg.type == "note_on" and msg.velocity == 0):
            out.append((t, int(msg.note), 0, False))
    return out
