"""The scripted demonstrator: each reachable key sounds alone, notes off the keyboard or out of reach are refused."""

import numpy as np
import pytest

import sim  # noqa: F401  (sets MUJOCO_GL before anything renders)
from agents.demonstrator import Demonstrator, play_notes
from common.errors import ConfigError
from sim.scenes.keyboard import build_keyboard_scene, reachable_notes


@pytest.fixture(scope="module")
def scene():
    return build_keyboard_scene(np.random.default_rng(0))


def test_demonstrator_plays_two_keys_alone(scene):
    result = play_notes(scene, [60, 61])
    assert result.notes_played == [60, 61]
    assert set(result.events["note"]) == {60, 61}



@pytest.mark.slow
def test_demonstrator_sounds_each_reachable_key_alone(scene):
    keys = reachable_notes(scene)
    assert len(keys) >= 8
    result = play_notes(scene, keys)
    assert result.notes_played == keys



def test_notes_out_of_keyboard_or_reach_are_refused_listing_reachable(scene):
    with pytest.raises(ConfigError, match="not on the keyboard; keys: MIDI 48-72"):
        Demonstrator(scene, [90])
    # every key is within reach in front of the keyboard; beside it (the side layout) the low keys are not
    assert reachable_notes(scene) == list(range(48, 73))
    side = build_keyboard_scene(np.random.default_rng(0), layout="side")
    with pytest.raises(ConfigError, match=r"out of the fingertip.s reach; reachable keys: 57, 58, "):
        Demonstrator(side, [48])
