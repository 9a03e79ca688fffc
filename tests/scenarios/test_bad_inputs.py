"""Bad inputs on the command line, as a user types them: each gives exit status 2, one line
``testbed: error: ...`` naming what is wrong, and leaves no output file behind.

Most cases call ``scenarios.cli.main`` in-process (the checks happen before any physics runs); the
interrupt and the ``python -m scenarios`` entry point run in a subprocess, as a user would.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli import main

REPO = Path(__file__).resolve().parents[2]


def files_under(path: Path) -> list[Path]:
    return sorted(p for p in path.rglob("*") if p.is_file())


def run_cli(argv: list[str], capsys) -> tuple[int, list[str]]:
    rc = main(argv)
    captured = capsys.readouterr()
    return rc, [line for line in captured.err.splitlines() if line.strip()]


def assert_one_line_error(rc: int, err: list[str], *needles: str) -> None:
    assert rc == 2, err
    assert len(err) == 1, f"expected one line on stderr, got {err}"
    assert err[0].startswith("testbed: error: "), err[0]
    for needle in needles:
        assert needle in err[0], f"{needle!r} not in {err[0]!r}"


# (arguments after the scenario's outputs, words the message must hold)
CONFIG_CASES = {
    "duration not a number": (["babble", "--set", "duration_s=abc"], ["duration_s", "abc", "a number"]),
    "duration a boolean": (["babble", "--set", "duration_s=true"], ["duration_s", "true", "a number"]),
    "duration zero": (["babble", "--set", "duration_s=0"], ["duration_s", "> 0"]),
    "duration negative": (["babble", "--set", "duration_s=-1"], ["duration_s", "-1", "> 0"]),
    "duration nan": (["babble", "--set", "duration_s=nan"], ["duration_s", "nan"]),
    "negative payload": (["babble", "--set", "payload_kg=-1"], ["payload_kg", ">= 0"]),
    "unknown actuator mode": (["babble", "--set", "actuator_mode=torque"], ["actuator_mode", "torque", "position"]),
    "rate above physics": (["babble", "--set", "record_rate_hz=1e6"], ["record_rate_hz", "<= 1000"]),
    "start pose far out of range": (["babble", "--set", "start_pose_rad=[100,100,100,100]"],
                                    ["start_pose_rad", "100", "shoulder_pitch"]),
    "start pose outside a joint range": (["babble", "--set", "start_pose_rad=[-0.6,3,0.3,0.9]"],
                                         ["start_pose_rad", "shoulder_roll", "[0, 2.80649] rad"]),
    "start pose of 3 joints": (["babble", "--set", "start_pose_rad=[0,0,0]"], ["start_pose_rad", "4 values"]),
    "velocity range reversed": (["babble", "--set", "v_min_rad_s=1"], ["v_min_rad_s", "v_max_rad_s"]),
    "unknown key": (["babble", "--set", "durration_s=3"], ["durration_s", "duration_s"]),
    "no equals sign": (["babble", "--set", "duration_s"], ["KEY=VALUE"]),
    "section given a number": (["identify", "--set", "lssvm=3"], ["lssvm", "section"]),
    "negative epochs": (["recognize", "--set", "epochs=-1"], ["epochs", ">= 1"]),
    "fractional epochs": (["recognize", "--set", "epochs=2.5"], ["epochs", "whole number"]),
    "unknown learner": (["recognize", "--set", "learners=OM-ELM,SVM"], ["learners", "SVM", "OM-ELM"]),
    "p outside (1, 2]": (["recognize", "--set", "p=3"], ["p", "<= 2"]),
    "unknown method": (["identify", "--set", "methods=[\"magic\"]"], ["methods", "magic"]),
    "quantile of 1": (["identify", "--set", "detection.false_alarm_quantile=1"], ["false_alarm_quantile", "< 1"]),
    "unknown prior": (["match", "--set", "prior=nonsense"], ["prior", "uniform"]),
    "stream noise nan": (["babble", "--stream", "wrench.noise_std=nan"], ["wrench.noise_std", "finite"]),
    "stream noise negative": (["babble", "--stream", "wrench.noise_std=-1"], ["wrench.noise_std", ">= 0"]),
    "stream rate above physics": (["babble", "--stream", "wrench.rate_hz=1e9"], ["wrench.rate_hz", "1000"]),
    "stream dropout of 1": (["identify", "--stream", "proprio.dropout_prob=1"], ["dropout_prob", "[0, 1)"]),
    "stream window zero": (["identify", "--stream", "proprio.window=0"], ["proprio.window", ">= 1"]),
    "stream enabled not a bool": (["babble", "--stream", "depth.enabled=maybe"], ["depth.enabled", "true or false"]),
    "stream without a field": (["babble", "--stream", "wrench=3"], ["STREAM.FIELD=VALUE"]),
    "stream unknown to the grasp episodes": (["recognize", "--stream", "bogus.rate_hz=10"],
                                             ["bogus", "unknown stream", "tactile"]),
    "grasp stream field unknown": (["collect", "bottles5", "--quick", "--stream", "tactile.colour=red"],
                                   ["tactile.colour", "unknown field"]),
    "grasp cell chain negative": (["match", "--stream", "tactile.gain_spread_rel=-1"], ["gain_spread_rel", ">= 0"]),
    "negative seed": (["babble", "--seed", "-1"], ["--seed", ">= 0"]),
    "negative data seed": (["recognize", "--data-seed", "-2"], ["--data-seed", ">= 0"]),
    "play move of zero": (["play", "--set", "move_s=0"], ["move_s", "> 0"]),
    "play negative press": (["play", "--set", "press_s=-1"], ["press_s", "> 0"]),
    "play control rate above physics": (["play", "--set", "rate_hz=1e9"], ["rate_hz", "<= 1000"]),
    "play recording rate of zero": (["play", "--set", "record_rate_hz=0"], ["record_rate_hz", "> 0"]),
    "play move shorter than a control period": (["play", "--set", "move_s=0.001"], ["move_s", "1/rate_hz"]),
    "play empty notes": (["play", "--notes", ""], ["at least one note"]),
    "play empty note in the list": (["play", "--notes", "60,,64"], ["60,,64", "item 2 of 3 is empty"]),
    "play trailing comma": (["play", "--notes", "60,"], ["item 2 of 2 is empty"]),
    "imitate empty notes": (["imitate", "--notes", ""], ["at least one note"]),
    "set list with an empty item": (["identify", "--set", "train_sizes=10,,20"], ["train_sizes", "empty"]),
    "recognize empty learner list": (["recognize", "--learners", ""], ["learners", "at least 1"]),
    "match no such individual": (["match", "--individual", "99"], ["individual=99", "3 individual(s)"]),
    "match individual below the first": (["match", "--individual", "-4"], ["individual=-4"]),
    "babble unknown scene": (["babble", "--set", "scene=moon"], ["scene", "moon", "identify"]),
    "forward unknown stream order": (["recognize", "--set", "order=random"], ["order", "interleaved"]),
    "workers zero": (["babble", "--workers", "0"], ["--workers", "1 to 64"]),
    "workers negative": (["babble", "--workers", "-1"], ["--workers", "1 to 64"]),
    "workers too many": (["babble", "--workers", "1000"], ["--workers", "1 to 64", "1000"]),
    "workers not a number": (["babble", "--workers", "abc"], ["--workers", "abc"]),
    "seed not a number": (["babble", "--seed", "x"], ["--seed", "invalid int value"]),
    "unknown flag": (["babble", "--bogus"], ["--bogus"]),
}


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_bad_configuration_is_one_line_and_writes_nothing(case, tmp_path, capsys):
    argv, needles = CONFIG_CASES[case]
    out, js = tmp_path / "run.rrd", tmp_path / "run.json"
    rc, err = run_cli(argv[:1] + ["--quick", "--no-progress", "--out", str(out), "--json", str(js),
                                  "--data-dir", str(tmp_path / "data")] + argv[1:], capsys)
    assert_one_line_error(rc, err, *needles)
    assert files_under(tmp_path) == []


def test_show_config_lists_types_and_ranges(capsys):
    assert main(["babble", "--quick", "--show-config"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert 'duration_s = 4.0  (a number; allowed: > 0)' in lines
    assert any(line.startswith('actuator_mode = "position"  (a string; allowed: one of position, velocity)')
               for line in lines)


SHOW_CONFIG_COMMANDS = [[name] for name in ("babble", "identify", "imitate", "audit", "recognize", "forward",
                                            "match", "play", "grasp")] + [["collect", name] for name in
                                                                 ("objects10", "bottles5", "dictionary15")]


@pytest.mark.parametrize("quick", [False, True])
@pytest.mark.parametrize("command", SHOW_CONFIG_COMMANDS, ids=" ".join)
def test_every_configuration_key_has_a_declared_range(command, quick, capsys):
    assert main(command + ["--show-config"] + (["--quick"] if quick else [])) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines
    unbounded = [line for line in lines if "allowed: any" in line or "any values" in line]
    assert unbounded == [], f"keys without a range in scenarios/limits.py: {unbounded}"


def test_every_scenario_is_walked_by_the_range_test():
    from scenarios.registry import SCENARIOS

    assert {c[0] for c in SHOW_CONFIG_COMMANDS} == set(SCENARIOS)


def test_show_config_shows_a_rejected_value_as_an_error(capsys):
    rc, err = run_cli(["babble", "--quick", "--show-config", "--set", "duration_s=0"], capsys)
    assert_one_line_error(rc, err, "duration_s")


# -- outputs, checked before any work ------------------------------------------------------------------------------

def test_out_is_an_existing_directory(tmp_path, capsys):
    rc, err = run_cli(["babble", "--quick", "--out", str(tmp_path)], capsys)
    assert_one_line_error(rc, err, "--out", "is a directory")
    assert files_under(tmp_path) == []


def test_out_under_a_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc, err = run_cli(["babble", "--quick", "--out", str(blocker / "b.rrd")], capsys)
    assert_one_line_error(rc, err, "--out", "is a file")
    assert files_under(tmp_path) == [blocker]


def test_json_under_a_file_fails_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    started = time.perf_counter()
    rc, err = run_cli(["babble", "--quick", "--no-record", "--json", str(blocker / "r.json")], capsys)
    assert_one_line_error(rc, err, "--json", "is a file")
    assert files_under(tmp_path) == [blocker]
    # the message comes before any physics: a babble run takes seconds, the check milliseconds
    assert time.perf_counter() - started < 2.0


def test_out_and_json_the_same_file(tmp_path, capsys):
    same = tmp_path / "x"
    rc, err = run_cli(["babble", "--quick", "--out", str(same), "--json", str(same)], capsys)
    assert_one_line_error(rc, err, "same file")
    assert files_under(tmp_path) == []


def test_data_dir_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "data"
    blocker.write_text("x")
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", str(blocker)], capsys)
    assert_one_line_error(rc, err, "--data-dir", "is a file")


def test_scene_xml_is_a_directory(tmp_path, capsys):
    rc, err = run_cli(["scene", "identify", "--xml", str(tmp_path)], capsys)
    assert_one_line_error(rc, err, "--xml", "is a directory")


def test_stale_temporaries_of_the_target_are_removed(tmp_path):
    from common.atomic import remove_stale_temporaries

    target = tmp_path / "b.rrd"
    stale = [tmp_path / ".b.rrd.1a2b3c4d.part", tmp_path / ".b.rrd.p999999999.abc.tmp", tmp_path / ".b.rrd.xyz.tmp"]
    other = tmp_path / ".c.rrd.1a2b3c4d.part"
    live = tmp_path / f".b.rrd.p{os.getppid()}.abc.tmp"        # a running writer's temporary is kept
    for p in stale + [other, live]:
        p.write_bytes(b"half")
    assert sorted(remove_stale_temporaries(target)) == sorted(stale)
    assert sorted(files_under(tmp_path)) == sorted([other, live])


# -- datasets --------------------------------------------------------------------------------------------------------

def _quick_dir(tmp_path: Path, name: str = "objects10") -> Path:
    directory = tmp_path / "data" / f"{name}-quick"
    directory.mkdir(parents=True)
    return directory


@pytest.mark.parametrize("text", ["{not json", "[]", "{}"], ids=["truncated", "list", "empty-object"])
def test_malformed_manifest(text, tmp_path, capsys):
    directory = _quick_dir(tmp_path)
    (directory / "manifest.json").write_text(text)
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", str(tmp_path / "data")], capsys)
    assert_one_line_error(rc, err, "manifest", "malformed")


def _write_manifest(directory: Path, name: str, edit=None, file_bytes: bytes | None = b"truncated") -> None:
    from agents import datasets

    config = datasets.dataset_config(name, quick=True, seed=0)
    plan = datasets._episode_plan(config)
    entry = plan[0]
    manifest = datasets.Manifest(dataset=name, config=config, class_names=datasets._class_names(config),
                                 n_episodes=len(plan))
    manifest.episodes.append({**entry, "file": "0000.npz", "class": manifest.class_names[entry["label"]],
                              "object_class": "x", "seed": 1, "lifted": True, "n_tactile_frames": 1,
                              "n_camera_frames": 0, "sha256": "0" * 64})
    if file_bytes is not None:
        (directory / "0000.npz").write_bytes(file_bytes)
    datasets._write_manifest(directory, manifest)
    if edit is not None:
        path = directory / "manifest.json"
        doc = json.loads(path.read_text())
        edit(doc)
        path.write_text(json.dumps(doc))


def test_truncated_episode_names_the_repair_flag(tmp_path, capsys):
    directory = _quick_dir(tmp_path)
    _write_manifest(directory, "objects10")
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", str(tmp_path / "data")], capsys)
    assert_one_line_error(rc, err, "corrupt", "--repair")


def test_edited_labels_in_the_manifest_are_detected(tmp_path, capsys):
    directory = _quick_dir(tmp_path)
    _write_manifest(directory, "objects10", edit=lambda doc: doc["episodes"][0].__setitem__("label", 1))
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", str(tmp_path / "data")], capsys)
    assert_one_line_error(rc, err, "was changed after it was written", "--repair")


def test_episodes_marked_failed_in_the_manifest_are_detected(tmp_path, capsys):
    directory = _quick_dir(tmp_path, "bottles5")
    _write_manifest(directory, "bottles5", edit=lambda doc: doc["episodes"][0].__setitem__("lifted", False))
    rc, err = run_cli(["collect", "bottles5", "--quick", "--no-record", "--data-dir", str(tmp_path / "data")], capsys)
    assert_one_line_error(rc, err, "was changed after it was written")


def test_a_second_collector_gets_a_clear_error(tmp_path, capsys):
    directory = _quick_dir(tmp_path, "bottles5")
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (directory / ".lock").write_text(f"{sleeper.pid}\n")
        rc, err = run_cli(["collect", "bottles5", "--quick", "--no-record", "--data-dir", str(tmp_path / "data")],
                          capsys)
    finally:
        sleeper.kill()
        sleeper.wait()
    assert_one_line_error(rc, err, f"being written by process {sleeper.pid}")
    assert files_under(directory) == [directory / ".lock"]


def test_another_data_seed_is_a_config_mismatch_but_another_run_seed_is_not(tmp_path, capsys):
    directory = _quick_dir(tmp_path, "objects10")
    _write_manifest(directory, "objects10")
    data = str(tmp_path / "data")
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", data, "--data-seed", "3"], capsys)
    assert_one_line_error(rc, err, "seed: on disk 0, requested 3")
    # a new run seed reads the same data (here it reaches the corrupt episode, not a seed mismatch)
    rc, err = run_cli(["recognize", "--quick", "--no-record", "--data-dir", data, "--seed", "1"], capsys)
    assert_one_line_error(rc, err, "corrupt")


# -- the viewer, the entry point and Ctrl-C ---------------------------------------------------------------------------

def test_spawn_finds_the_viewer_next_to_the_interpreter(monkeypatch):
    from scenarios import cli

    monkeypatch.setenv("PATH", "/nonexistent")
    cli._viewer_on_path()
    assert os.environ["PATH"].split(os.pathsep)[0] == str(Path(sys.executable).parent)


def test_spawn_without_any_viewer_is_one_line(monkeypatch, tmp_path, capsys):
    from scenarios import cli

    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    rc, err = run_cli(["babble", "--quick", "--no-record", "--spawn"], capsys)
    assert_one_line_error(rc, err, "--spawn", "no rerun viewer")
    assert cli  # the module under test


def test_python_dash_m_scenarios_gives_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "scenarios", "babble", "--quick", "--out", str(tmp_path),
                           "--no-progress"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"testbed: error: --out {tmp_path} is a directory; give a file name, "
                                                f"e.g. {tmp_path / 'result'}"]


@pytest.mark.slow
def test_ctrl_c_exits_130_without_traceback_or_part_file(tmp_path):
    out = tmp_path / "b.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "scenarios", "babble", "--quick", "--set", "duration_s=30",
                             "--out", str(out), "--no-progress"], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".b.rrd.*.part")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.5)  # well inside the run
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "testbed: interrupted"
    assert files_under(tmp_path) == []


# -- divergence: the run loop's checks ---------------------------------------------------------------------------------

@pytest.mark.slow
def test_a_diverging_push_is_an_error_not_a_result(tmp_path):
    js = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "scenarios", "identify", "--quick", "--no-record", "--no-progress",
                           "--json", str(js), "--set", "detection.magnitudes_n=[1e9]"], cwd=REPO,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("testbed: error: ")
    assert not js.exists()
