"""testbed grasp: one watched grasp through the dataset's controller and episode; its table, JSON and
recording; bad values refused before any work; the finger torque limit reaches the physics; the arm
scene's new name and its alias; the README's dm_env agent lifts the can."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from scenarios.cli import main
from sim.recorder import grasp_blueprint, read_recording, views_without_data
from sim.scenes import SCENES, build_scene
from sim.sensors.tactile import PADS

REPO = Path(__file__).resolve().parents[2]


def run_grasp(tmp_path: Path, *extra: str, record: bool = True) -> tuple[dict, Path]:
    out, rrd = tmp_path / "g.json", tmp_path / "g.rrd"
    argv = ["grasp", "--quick", "--json", str(out), "--no-progress", *extra]
    argv += ["--out", str(rrd)] if record else ["--no-record"]
    assert main(argv) == 0
    return json.loads(out.read_text()), rrd


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    return run_grasp(tmp_path_factory.mktemp("grasp"))


def test_the_quick_grasp_lifts_and_holds_the_can(quick):
    res, _ = quick
    assert res["object"] == "can_1" and res["lifted"] and res["held"] and res["rose_with_hand"]
    assert res["pad_support_rel"] >= 0.5
    phases = res["phases"]
    assert [p["phase"] for p in phases] == ["approach", "close", "lift", "hold", "release"]
    starts = [p["start_s"] for p in phases]
    assert starts[0] == 0.0 and all(b > a for a, b in zip(starts, starts[1:]))
    for p, q in zip(phases, phases[1:]):   # each phase lasts until the next begins
        assert p["start_s"] + p["duration_s"] == pytest.approx(q["start_s"])
    assert phases[2]["duration_s"] == pytest.approx(3.0, abs=0.01)          # the lift (LIFT_S)
    assert phases[3]["duration_s"] == pytest.approx(res["hold_s"], abs=0.01)  # the hold asked for
    assert res["slip"]["max_displacement_mm"] < 5.0


def test_every_pad_reads_the_force_on_its_own_link(quick):
    """The taxels of each fingertip pad sum to the true normal contact force on the link that carries it
    (``mj_contactForce``, apart from the taxel path) through the hold, and each carries load."""
    res, _ = quick
    for pad in ("f1", "f2", "f3"):
        p = res["pads"][pad]
        assert p["contact_hold_mean_n"] > 1.0, (pad, p)
        assert p["taxel_truth_hold_mean_n"] == pytest.approx(p["contact_hold_mean_n"], rel=0.03), (pad, p)
        # the reading chain (gain spread, hysteresis, counts) stays near the truth
        assert p["taxel_hold_mean_n"] == pytest.approx(p["contact_hold_mean_n"], rel=0.15), (pad, p)
        assert p["taxel_peak_n"] >= p["taxel_hold_mean_n"] and p["contact_peak_n"] >= p["contact_hold_mean_n"]


def test_cameras_cover_the_whole_episode_and_every_stream_is_kept(quick):
    res, _ = quick
    for name in ("depth", "rgb"):
        assert res["cameras"][name]["frames"] == res["cameras"][name]["expected"]
    n = res["stream_samples"]
    assert set(n) == {"proprio", "tactile", "depth", "rgb", "wrench"}
    assert n["tactile"] == pytest.approx(250 * res["episode_s"], abs=2)
    assert n["wrench"] == pytest.approx(500 * res["episode_s"], abs=2)


def test_the_recording_draws_every_view_of_its_layout(quick):
    res, rrd = quick
    log = read_recording(rrd)
    for pad in PADS:
        assert log[f"sensors/tactile/{pad}"].rows_with("Image:buffer", "sim_time")
    for path in ("sensors/depth", "sensors/rgb", "sensors/proprio/q", "sensors/proprio/effort_nm",
                 "sensors/grasp/phase", "metrics/grasp/contact_force_n", "sensors/tactile/pad_sum_n"):
        assert path in log, path
    assert any(k.startswith("world/") for k in log)
    assert views_without_data(grasp_blueprint(list(PADS)), log) == []
    phases = log["sensors/grasp/phase"].times_s
    assert np.allclose(phases, [p["start_s"] for p in res["phases"]], atol=1e-6)


def test_a_weak_finger_motor_squeezes_less(tmp_path, quick):
    """``--set hand.flex_torque_limit_nm`` reaches the servos: finger 3's proximal motor capped at 0.4 N m
    (it asks for about 1 N m in the hold) presses its pad less."""
    base, _ = quick
    weak, _ = run_grasp(tmp_path, "--set", "hand.flex_torque_limit_nm=[1.5,1.5,0.4]", record=False)
    assert weak["hand"]["flex_torque_limit_nm"] == [1.5, 1.5, 0.4]
    assert weak["pads"]["f3"]["contact_hold_mean_n"] < 0.8 * base["pads"]["f3"]["contact_hold_mean_n"]


def _one_line_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith("testbed: error: "), err
    return err[0]


@pytest.mark.parametrize("argv, needles", [
    (["--object", "teapot"], ["teapot", "can_1", "mug_0", "box_2", "bottle3_full", "tea_box"]),
    (["--individual", "-1"], ["--individual -1", ">= 0"]),
    (["--individual", "two"], ["--individual two", "whole number"]),
    (["--set", "individual=-2"], ["individual", ">= 0"]),
    (["--set", "object=teapot"], ["object", "teapot"]),
    (["--set", "hold_s=0"], ["hold_s", "> 0"]),
    (["--set", "hand.flex_torque_limit_nm=[1,1,2]"], ["hand.flex_torque_limit_nm", "<= 1.5"]),
    (["--set", "hand.dist_torque_limit_nm=[1,1]"], ["hand.dist_torque_limit_nm", "3 values"]),
    (["--stream", "tactile.rate_hz=0"], ["tactile.rate_hz"]),
])
def test_bad_values_are_refused_in_one_line_before_any_work(argv, needles, tmp_path, capsys):
    out = tmp_path / "g.rrd"
    line = _one_line_error(capsys, ["grasp", "--quick", "--out", str(out), *argv])
    for needle in needles:
        assert needle in line, (needle, line)
    assert not out.exists() and not list(tmp_path.iterdir())


def test_the_arm_scene_is_listed_as_arm_and_identify_still_builds_it(capsys):
    assert "arm" in SCENES and "identify" not in SCENES
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    scenes = text.split("scenes")[1]
    assert re.search(r"^\s+arm\s", scenes, re.M) and re.search(r"^\s+identify\s.*arm", scenes, re.M)
    assert re.search(r"^\s+grasp\s", text.split("scenes")[0], re.M)
    a = build_scene("arm", np.random.default_rng(0))
    b = build_scene("identify", np.random.default_rng(0))
    assert a.model.nq == b.model.nq and np.array_equal(a.model.body_mass, b.model.body_mass)
    with pytest.raises(KeyError, match="arm"):
        build_scene("armm", np.random.default_rng(0))


def test_the_readme_dm_env_agent_lifts_the_can():
    text = (REPO / "README.md").read_text()
    blocks = [b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "mocap_action=True" in b]
    assert len(blocks) == 1
    scope: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)
    env = scope["env"]
    data, model = env._run.data, env.scene.model
    assert data.xpos[model.body("obj/can_1").id][2] > 0.08          # the can's base rose 8 cm or more
    assert np.all(scope["ts"].observation["tactile"].reshape(4, -1).sum(axis=1)[:3] > 1.0)
