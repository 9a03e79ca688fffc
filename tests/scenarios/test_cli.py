"""The testbed CLI: babble writes a complete recording and JSON; errors say what to fix."""

import json

import mujoco
import pytest

from scenarios.cli import main
from sim.recorder import read_recording


@pytest.fixture(scope="module")
def babble_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("babble")
    rc = main(["babble", "--quick", "--seed", "0", "--out", str(out / "b.rrd"), "--json", str(out / "b.json"),
               "--no-progress"])
    assert rc == 0
    return out


def test_babble_recording_holds_every_stream_with_the_expected_counts(babble_run):
    results = json.loads((babble_run / "b.json").read_text())
    duration = results["config"]["duration_s"]
    log = read_recording(babble_run / "b.rrd")
    expected = {"sensors/proprio/q": 50 * duration, "sensors/proprio/qd": 50 * duration,
                "sensors/wrench/force": 1000 * duration, "sensors/wrench/torque": 1000 * duration,
                "sensors/depth": 10 * duration}
    for path, count in expected.items():
        assert path in log, f"{path} missing from the recording"
        assert log[path].n_rows == round(count), path
    visible = round(results["summary"]["hand_visible_fraction"] * 10 * duration)
    assert log["sensors/vision/hand"].n_rows == visible
    assert results["summary"]["samples"] == {"proprio": 50 * duration, "wrench": 1000 * duration,
                                             "depth": 10 * duration, "vision": 10 * duration}
    # the arm's bodies move in 3D at the recording rate
    forearm = [p for p in log if p.endswith("/forearm")]
    assert forearm and log[forearm[0]].n_rows == round(results["config"]["record_rate_hz"] * duration)


def test_babble_json_summary_is_physical(babble_run):
    results = json.loads((babble_run / "b.json").read_text())
    s = results["summary"]
    assert s["mujoco_warnings"] == {}
    # the sensor carries the upper arm, forearm and hand (about 1.5-2.5 kg): 15-25 N at rest
    assert 10.0 < s["force_norm_n"]["mean"] < 30.0
    assert s["hand_visible_fraction"] > 0.9
    assert len(results["primitives_rad_s"]) == s["primitives"]
    assert results["table"]["rows"]


def test_unknown_config_key_is_named(capsys):
    rc = main(["babble", "--quick", "--no-record", "--set", "durration_s=3"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "durration_s" in err and "duration_s" in err


def test_unknown_stream_override_is_named(capsys):
    rc = main(["babble", "--quick", "--no-record", "--stream", "smell.rate_hz=3"])
    assert rc == 2
    assert "valid: proprio, wrench, depth, vision" in capsys.readouterr().err


def test_unknown_scenario_lists_valid_ones(capsys):
    with pytest.raises(SystemExit):
        main(["dance"])
    assert "babble" in capsys.readouterr().err


def test_scene_command_writes_a_loadable_scene(tmp_path):
    path = tmp_path / "identify.xml"
    assert main(["scene", "identify", "--xml", str(path), "--set", "payload_kg=0.5"]) == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.body("payload").mass[0] == pytest.approx(0.5)
    assert model.sensor("ft_force").dim[0] == 3
