"""The keyboard scene: key springs against hand-computed forces, the hand skin, the demonstrator, babbling."""

import mujoco
import numpy as np
import pytest

import sim  # noqa: F401  (sets MUJOCO_GL before anything renders)
from models import model_path
from sim.scenes import build_scene
from sim.scenes.keyboard import KEY_TRAVEL_RAD, N_TAXELS, build_keyboard_scene


@pytest.fixture(scope="module")
def scene():
    return build_keyboard_scene(np.random.default_rng(0))


def _equilibrium_angle(force_n: float, lever_m: float = 0.15) -> float:
    model = mujoco.MjModel.from_xml_path(str(model_path("keyboard", "scene.xml")))
    data = mujoco.MjData(model)
    body = model.body("key_60").id
    for _ in range(1500):
        data.qfrc_applied[:] = 0
        mujoco.mj_kinematics(model, data)
        front = data.body("key_60").xpos + np.array([-lever_m, 0.0, 0.0])
        mujoco.mj_applyFT(model, data, np.array([0, 0, -force_n]), np.zeros(3), front, body, data.qfrc_applied)
        mujoco.mj_step(model, data)
    return float(data.joint("key_60").qpos[0])


def test_white_key_spring_holds_a_front_force_where_hand_computed():
    # torque balance at the hinge: F L + m g l_com = k (q - q_ref), with the model's numbers
    k, q_ref, m, l_com, lever = 1.6, -0.0325, 0.03, 0.075, 0.15
    force = 0.5
    expected = (force * lever + m * 9.81 * l_com) / k + q_ref
    assert _equilibrium_angle(force) == pytest.approx(expected, abs=2e-4)
    # about 0.2 N to start a press and 0.87 N at the bottom of the travel
    assert (k * (0 - q_ref) - m * 9.81 * l_com) / lever == pytest.approx(0.2, abs=0.01)
    assert (k * (KEY_TRAVEL_RAD - q_ref) - m * 9.81 * l_com) / lever == pytest.approx(0.87, abs=0.01)


def test_travel_stop_holds_a_hard_press():
    # 5 N at the front is 6 times the bottom force; the stiff stop keeps the overshoot small
    assert _equilibrium_angle(5.0) < KEY_TRAVEL_RAD * 1.05


def test_hand_skin_has_60_non_overlapping_taxels_fingertip_among_them(scene):
    model = scene.model
    data = scene.make_data()
    assert len(scene.info["taxels"]) == N_TAXELS
    boxes = []
    forearm = model.body("forearm").id
    for name in scene.info["taxels"]:
        s = model.site(name)
        assert int(s.bodyid[0]) == forearm
        half = s.size if int(s.type[0]) == int(mujoco.mjtGeom.mjGEOM_BOX) else np.full(3, s.size[0])
        assert np.allclose(s.quat, [1, 0, 0, 0])
        boxes.append((s.pos - half, s.pos + half))
    lo = np.array([b[0] for b in boxes])
    hi = np.array([b[1] for b in boxes])
    overlap = np.all((lo[:, None] < hi[None]) & (lo[None] < hi[:, None]), axis=2)
    np.fill_diagonal(overlap, False)
    assert not overlap.any()
    tip = model.site("fingertip").pos
    inside = np.all((lo <= tip + 1e-9) & (tip - 1e-9 <= hi), axis=1)
    assert inside.sum() == 1
    # the home pose holds the fingertip 2 cm above E4's key top
    top = data.body("key_64").xpos[2]
    assert data.site("fingertip").xpos[2] - top == pytest.approx(0.02, abs=1e-3)


def test_scene_in_registry_writes_xml_that_loads(tmp_path):
    scene = build_scene("keyboard", np.random.default_rng(0))
    path = scene.write_xml(tmp_path / "kb.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 4 and model.njnt == scene.model.njnt
    assert sorted(scene.streams) == ["proprio", "sound", "touch", "vision"]
    assert all(s.rate_hz == 5.0 for s in scene.streams.values())


def test_touch_binarises_each_taxel_and_averages_them(scene):
    from sim.sensors import PhysicsChunk
    from sim.sensors.tactile import TouchSensor

    sensor = TouchSensor(scene.streams["touch"], scene, np.random.default_rng(0))
    model = scene.model
    t = np.arange(400) * 1e-3
    nstate = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    sensordata = np.zeros((len(t), model.nsensordata))
    adr = {n: int(model.sensor_adr[model.sensor(n).id]) for n in scene.info["taxels"]}
    sensordata[:, adr["taxel_00"]] = 0.3     # the fingertip presses
    sensordata[:, adr["taxel_07"]] = 0.04    # below the 0.05 N threshold
    sensordata[t >= 0.2, adr["taxel_31"]] = 0.06
    chunk = PhysicsChunk(model, t, 0.4, np.zeros((len(t), nstate)), sensordata, np.zeros((len(t), model.nu)),
                         np.zeros((len(t), model.nv)))
    part = sensor.sample(chunk)
    np.testing.assert_array_equal(part.t_s, [0.0, 0.2])
    expected = np.zeros((2, 61))
    expected[:, 0] = 1
    expected[1, 31] = 1
    expected[:, 60] = expected[:, :60].mean(axis=1)
    np.testing.assert_array_equal(part.value, expected)
    assert part.channels[0] == "taxel_00" and part.channels[-1] == "p_mean"


def test_project_points_is_the_pinhole_of_the_cameras_field_of_view(scene):
    from sim.sensors.camera import project_points

    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    cam = model.camera("head_cam").id
    pos, R = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
    half = np.deg2rad(model.cam_fovy[cam]) / 2
    # on the optical axis, at the top edge of the field of view, and behind the camera
    pts = np.stack([pos - 0.5 * R[:, 2], pos + 0.5 * (-R[:, 2] + np.tan(half) * R[:, 1]), pos + 0.5 * R[:, 2]])
    uv = project_points(model, data, cam, pts, 320, 240)
    np.testing.assert_allclose(uv[0], [160.0, 120.0], atol=1e-9)
    np.testing.assert_allclose(uv[1], [160.0, 0.0], atol=1e-9)
    assert np.all(np.isnan(uv[2]))


def test_in_front_of_the_keyboard_a_line_of_sight_slide_stays_on_the_played_keys_beside_it_it_does_not(scene):
    from sim.scenes.keyboard import ICUB_FOVY_DEG, NEIGHBOUR_CLEARANCE_M, task_figures

    front = task_figures(scene, (64, 67))
    assert front["layout"] == "front" and front["fovy_deg"] == pytest.approx(ICUB_FOVY_DEG)
    assert ICUB_FOVY_DEG == pytest.approx(57.43, abs=0.01)  # 2 atan(120 / 219.03 px), the iCub left camera
    assert front["neighbour_clearance_mm"] == pytest.approx(NEIGHBOUR_CLEARANCE_M * 1e3) == pytest.approx(5.5)
    for k in front["keys"].values():
        assert k["reachable"] and k["in_view"]
        assert k["line_of_sight_across_row"] < 0.12 and k["slide_within_clearance_mm"] > 45.0
        # 23.5 mm at 0.5 m with a 219 px focal length
        assert k["px_per_key_pitch"] == pytest.approx(219.03 * 0.0235 / k["eye_distance_m"], rel=0.1)
    side = task_figures(build_keyboard_scene(np.random.default_rng(0), layout="side"), (64, 67))
    for k in side["keys"].values():
        assert k["line_of_sight_across_row"] > 0.25 and k["slide_within_clearance_mm"] < 25.0


def test_testbed_scene_keyboard_prints_the_task_figures(capsys):
    from scenarios.cli import main

    assert main(["scene", "keyboard"]) == 0
    out = capsys.readouterr().out
    assert "keyboard layout front" in out and "key 64: 0.01 of a line-of-sight slide lands across" in out
    assert "px per key pitch" in out and "clearance to the white neighbours 5.5 mm" in out
