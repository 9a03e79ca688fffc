"""``testbed play``: the demonstrator's notes, the MIDI file, and notes it must refuse."""

import json

import pytest

from scenarios.cli import main
from sim.midi import read_midi


def test_play_prints_and_writes_notes_played_and_midi(tmp_path, capsys):
    rc = main(["play", "--notes", "E4,62", "--no-record", "--no-progress", "--json", str(tmp_path / "p.json"),
               "--midi", str(tmp_path / "p.mid")])
    assert rc == 0
    res = json.loads((tmp_path / "p.json").read_text())
    assert res["notes_played"] == [64, 62]
    assert "notes_played: [64, 62]" in capsys.readouterr().out
    back = read_midi(tmp_path / "p.mid")
    assert [n for _, n, _, on in back if on] == [64, 62]
    ons = [e for e in res["events"] if e["on"]]
    assert [round(t, 3) for t, *_ in back if _[-1]] == [round(e["t_s"], 3) for e in ons]


@pytest.mark.parametrize("notes, message", [("90", "not on the keyboard; keys: MIDI 48-72"),
                                            ("48", "out of the fingertip's reach; reachable keys: 57, 58")])
def test_bad_notes_are_refused_listing_the_keys(notes, message, capsys):
    # the side layout (keyboard beside the shoulder) leaves the low keys out of reach
    rc = main(["play", "--notes", notes, "--no-record", "--no-progress", "--set", "layout=side"])
    assert rc == 2
    assert message in capsys.readouterr().err
