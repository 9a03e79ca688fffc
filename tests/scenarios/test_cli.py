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
    assert main(["dance"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("testbed: error: ") and "babble" in err[0]


def test_scene_command_writes_a_loadable_scene(tmp_path):
    path = tmp_path / "identify.xml"
    assert main(["scene", "identify", "--xml", str(path), "--set", "payload_kg=0.5"]) == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.body("payload").mass[0] == pytest.approx(0.5)
    assert model.sensor("ft_force").dim[0] == 3


# -- typed configuration -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["babble", "identify", "collect", "audit", "recognize", "match"])
def test_every_scenario_default_and_quick_config_pass_their_limits(name):
    from scenarios.base import _leaves, check_config, merge_config
    from scenarios.limits import LIMITS
    from scenarios.registry import get_scenario

    module = get_scenario(name)
    defaults = module.default_config()
    check_config(defaults, defaults, scenario=name)
    check_config(merge_config(defaults, module.quick_config()), defaults, scenario=name)
    # every declared limit names a key that exists (a renamed key must not leave its limit behind)
    keys = {k for k, _ in _leaves(defaults)}
    assert set(LIMITS[name]) <= keys, set(LIMITS[name]) - keys


@pytest.mark.parametrize("raw, default, expected", [
    ("3", 1.0, 3.0), ("2.5e-3", 1.0, 2.5e-3), ("7", 1, 7), ("7.0", 1, 7), ("1e3", 1, 1000),
    ("true", False, True), ("OFF", True, False), ("abc", "x", "abc"),
    ("[1, 2]", [0.5], [1.0, 2.0]), ("1,2", [0.5], [1.0, 2.0]), ("a, b", ["x"], ["a", "b"]),
    ('{"max_epochs": 3}', {"max_epochs": 1, "rate": 0.5}, {"max_epochs": 3, "rate": 0.5}),
])
def test_values_are_coerced_to_the_type_of_their_default(raw, default, expected):
    from scenarios.base import coerce_value

    value = coerce_value("k", raw, default)
    assert value == expected and type(value) is type(expected)
    if isinstance(expected, list):
        assert [type(v) for v in value] == [type(v) for v in expected]


@pytest.mark.parametrize("raw, default", [
    ("abc", 1.0), ("true", 1.0), ("nan", 1.0), ("inf", 1.0), ("2.5", 1), ("yes please", False),
    ("[1, \"a\"]", [0.5]), ('{"nope": 1}', {"max_epochs": 1}), ("5", {"max_epochs": 1}),
])
def test_values_of_the_wrong_type_name_the_key(raw, default):
    from common.errors import ConfigError
    from scenarios.base import coerce_value

    with pytest.raises(ConfigError, match="k"):
        coerce_value("k", raw, default)


def test_run_seed_and_data_seed_reach_the_scenario_apart(monkeypatch, tmp_path):
    from scenarios import collect

    seen = {}

    def fake_collect(name, directory, *, quick, seed, progress, recorder, repair, streams=(), episode_map=None):
        seen.update(name=name, seed=seed, repair=repair)
        from agents.datasets import Manifest
        return Manifest(dataset=name, config={}, class_names=[], n_episodes=0)

    monkeypatch.setattr(collect, "collect", fake_collect)
    assert main(["collect", "bottles5", "--quick", "--no-record", "--no-progress", "--seed", "5",
                 "--data-seed", "2", "--repair", "--dir", str(tmp_path / "d")]) == 0
    assert seen == {"name": "bottles5", "seed": 2, "repair": True}


def test_a_library_warning_reaches_the_user_as_one_logged_line(monkeypatch, capsys, caplog):
    import warnings

    import scenarios.babble as babble

    def run(config, ctx):
        warnings.warn("episode 3 of objects10 is corrupt;\n  collecting it again", stacklevel=2)
        return {"table": None}

    monkeypatch.setattr(babble, "run", run)
    shown = warnings.showwarning
    assert main(["babble", "--quick", "--no-record", "--no-progress"]) == 0
    assert warnings.showwarning is shown  # put back after the command
    assert [(r.name, r.levelname, r.getMessage()) for r in caplog.records] == [
        ("testbed", "WARNING", "episode 3 of objects10 is corrupt; collecting it again")]
    assert "warnings.warn" not in capsys.readouterr().err  # no source line
