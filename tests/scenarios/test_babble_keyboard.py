"""``testbed babble --scene keyboard``: JSON figures, the recording (sound, touch, keys) and the saved S/A."""

import json

import numpy as np
import pytest

from agents.sensorimotor import SensorimotorData
from scenarios.cli import main
from sim.recorder import read_recording


@pytest.fixture(scope="module")
def keyboard_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("babble_kb")
    rc = main(["babble", "--scene", "keyboard", "--quick", "--seed", "1", "--out", str(out / "k.rrd"),
               "--json", str(out / "k.json"), "--no-progress", "--set", "keyboard.n_primitives=3",
               "--set", "keyboard.primitive_duration_s=0.4", "--set", f"keyboard.save_npz={out / 'k.npz'}"])
    assert rc == 0
    return out


def test_json_holds_counts_shapes_and_no_warnings(keyboard_run):
    res = json.loads((keyboard_run / "k.json").read_text())
    # 3 primitives of 0.4 s at 5 Hz: 6 samples per stream
    assert res["summary"]["samples"] == {"proprio": 6, "vision": 6, "touch": 6, "sound": 6, "keys": 120}
    assert res["S_shape"] == [8, 3] and res["A_shape"] == [4, 3]
    assert res["mujoco_warnings"] == {}
    assert set(res["keyboard"]) >= {"primitives_touching", "primitives_with_note", "notes", "primitives_keys_moved"}
    assert res["config"]["scene"] == "keyboard"


def test_recording_holds_sound_touch_keys_and_hand_path(keyboard_run):
    log = read_recording(keyboard_run / "k.rrd")
    assert log["sensors/sound/note"].n_rows == 6
    assert log["sensors/touch/p"].n_rows == 6
    assert log["sensors/keys/angle"].scalars().shape == (120, 25)
    assert log["commands/velocity"].scalars().shape == (5, 4)
    assert "sensors/vision/hand_path" in log


def test_saved_sensorimotor_data_matches_the_json(keyboard_run):
    res = json.loads((keyboard_run / "k.json").read_text())
    data = SensorimotorData.load(keyboard_run / "k.npz")
    assert list(data.S.shape) == res["S_shape"]
    np.testing.assert_allclose(data.A.T, res["primitives_rad_s"])


def test_unknown_scene_lists_the_scenes(capsys):
    rc = main(["babble", "--scene", "piano", "--quick", "--no-record"])
    assert rc == 2
    assert "one of arm, keyboard" in capsys.readouterr().err
