"""Grasp scene and primitive: lifts, empty vs full bottles, depth geometry, catalogue, windows."""

import mujoco
import numpy as np
import pytest

import sim  # noqa: F401  (headless rendering backend)
from sim.grasp import (CAMERA_NAME, DATASET_OBJECTS, DEPTH_SIZE_PX, OBJECT_PREFIX, PHASES, KinectCamera,
                       build_grasp_scene, object_class, run_grasp_episode)

CLASSES10 = ["can", "bottle", "box", "ball", "mug", "cone", "spray", "block", "tube", "sponge"]


def test_catalogue_sizes_and_classes():
    assert len(DATASET_OBJECTS["objects10"]) == 30
    assert sorted({object_class(o) for o in DATASET_OBJECTS["objects10"]}) == sorted(CLASSES10)
    assert len(DATASET_OBJECTS["bottles5"]) == 10
    assert {object_class(o) for o in DATASET_OBJECTS["bottles5"]} == {"empty", "full"}
    assert len(DATASET_OBJECTS["dictionary15"]) == 15
    assert {"book", "water_bottle", "flask"} <= set(DATASET_OBJECTS["dictionary15"])
    with pytest.raises(KeyError, match="unknown object"):
        object_class("teapot")


def test_bottles_differ_only_in_mass_not_in_look():
    rng = np.random.default_rng(0)
    empty = build_grasp_scene(rng, "bottle2_empty", jitter=False)
    full = build_grasp_scene(np.random.default_rng(0), "bottle2_full", jitter=False)
    water_kg = full.info["mass_kg"] - empty.info["mass_kg"]
    # bottle 2: 0.9 x pi x (31 mm)^2 x 150 mm of water at 1000 kg/m^3
    assert water_kg == pytest.approx(1000 * 0.9 * np.pi * 0.031**2 * 0.150, rel=1e-3)
    def visible(scene):
        m = scene.model
        body = m.body(OBJECT_PREFIX + scene.info["object_name"]).id
        return [(int(m.geom_type[g]), tuple(np.round(m.geom_size[g], 6)), tuple(m.geom_rgba[g]))
                for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_group[g] < 3]
    assert visible(empty) == visible(full)


@pytest.mark.parametrize("name", ["can_1", "box_0", "tube_2"])
def test_quick_grasp_lifts(name):
    ep = run_grasp_episode(name, seed=3, camera=False)
    assert ep.lifted, ep.info
    # window "contact_to_lift": 25 Hz from first contact to the end of the lift
    np.testing.assert_allclose(np.diff(ep.tactile_t_s), 1 / 25, atol=1e-9)
    assert ep.tactile_t_s[0] == pytest.approx(ep.info["first_contact_s"], abs=1 / 25)
    assert ep.tactile_t_s[-1] <= ep.info["lift_end_s"] + 1e-9
    # a guarded palm approach (deep objects) may touch first, still in the approach
    assert set(np.unique(ep.phase)) <= {PHASES.index("approach"), PHASES.index("close"), PHASES.index("lift")}
    assert ep.phase[-1] == PHASES.index("lift")
    assert ep.tactile_n.shape == ep.tactile_reading.shape == (len(ep.tactile_t_s), 4, 3, 8)
    # while the object is held, all three finger pads carry load
    held = ep.tactile_n[ep.phase == PHASES.index("lift")].sum(axis=(2, 3))
    assert np.all(held[-1, :3] > 0.5)
    # finger 3 balances fingers 1 and 2 (the object is in equilibrium horizontally)
    assert held[-1, 2] == pytest.approx(held[-1, 0] + held[-1, 1], rel=0.35)
    # the deep box reaches the palm (guarded palm approach); the round objects stay clear of it
    if name.startswith("box"):
        assert ep.info["palm_grasp"] and held[-1, 3] > 0.5
    else:
        assert not ep.info["palm_grasp"] and held[-1, 3] == 0.0


def test_same_seed_same_episode_and_hold_window():
    a = run_grasp_episode("tube_1", seed=11, individual=2, tactile_rate_hz=250.0, window="hold", camera=False)
    b = run_grasp_episode("tube_1", seed=11, individual=2, tactile_rate_hz=250.0, window="hold", camera=False)
    np.testing.assert_array_equal(a.tactile_n, b.tactile_n)
    np.testing.assert_array_equal(a.tactile_reading, b.tactile_reading)
    assert a.tactile_n.shape[0] == 1000                      # paper 001: 4 s at 250 Hz
    assert np.all(a.phase == PHASES.index("hold"))
    # the reading is the true force through the corruption chain: counts of 5 mN, clipped at 0..10 N
    assert np.all(a.tactile_reading >= 0) and np.all(a.tactile_reading <= 10.0)
    np.testing.assert_allclose(a.tactile_reading / 0.005, np.round(a.tactile_reading / 0.005), atol=1e-6)
    assert np.abs(a.tactile_reading - a.tactile_n).mean() < 0.05


def test_empty_and_full_bottles_give_different_tactile_sums_in_the_hold():
    sums = {}
    for state in ("empty", "full"):
        ep = run_grasp_episode(f"bottle3_{state}", seed=5, tactile_rate_hz=50.0, window="hold", hold_s=1.0,
                               camera=False)
        assert ep.lifted
        sums[state] = ep.tactile_n.sum(axis=(1, 2, 3)).mean()
    # the grip rises with the load felt at the wrist: about 0.45 kg of water adds several newtons
    assert sums["full"] > sums["empty"] + 3.0, sums


def test_depth_frame_shows_the_object_where_the_geometry_says():
    scene = build_grasp_scene(np.random.default_rng(7), "box_1")
    m = scene.model
    d = scene.make_data(keyframe=None)
    # move the hand out of view
    d.mocap_pos[0] = [-0.6, 0.0, 0.5]
    d.qpos[m.jnt_qposadr[m.joint("carrier_free").id]:][:3] = [-0.6, 0.0, 0.5]
    mujoco.mj_forward(m, d)
    cam = KinectCamera(m)
    depth, rgb = cam.grab(d)
    cam.close()
    assert depth.shape == DEPTH_SIZE_PX and depth.dtype == np.float32 and rgb.dtype == np.uint8
    cid = m.camera(CAMERA_NAME).id
    rot = d.cam_xmat[cid].reshape(3, 3)
    h, w = DEPTH_SIZE_PX
    tan_half = np.tan(np.radians(m.cam_fovy[cid]) / 2)
    obj_body = m.body(OBJECT_PREFIX + "box_1").id
    n_obj, errors = 0, []
    geomid = np.zeros(1, dtype=np.int32)
    for r in range(0, h, 3):
        for c in range(0, w, 3):
            # pixel ray in the camera frame (MuJoCo cameras look along -z, +y up), scaled to unit depth
            x = (c + 0.5 - w / 2) / (h / 2) * tan_half
            y = -(r + 0.5 - h / 2) / (h / 2) * tan_half
            vec = rot @ np.array([x, y, -1.0])
            dist = mujoco.mj_ray(m, d, d.cam_xpos[cid], vec, np.array([1, 1, 1, 0, 0, 0], np.uint8), 1, -1, geomid)
            if dist < 0:
                continue
            if m.geom_bodyid[geomid[0]] == obj_body:
                n_obj += 1
                errors.append(abs(depth[r, c] - dist))
    assert n_obj >= 10
    # z-depth of the object pixels matches ray casting on the scene geometry to 5 mm
    # (pixels on the object's silhouette may see the table behind it: compare the median)
    assert np.median(errors) < 0.005
    # the camera is 0.6 m from the object's middle (the scene says so)
    target = np.array(scene.info["position_jitter_m"] + [0.08])
    assert np.linalg.norm(d.cam_xpos[cid] - target) == pytest.approx(0.6, abs=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("cls", CLASSES10)
def test_every_class_lifts_over_ten_seeds(cls):
    names = [o for o in DATASET_OBJECTS["objects10"] if object_class(o) == cls]
    lifted = [run_grasp_episode(names[s % len(names)], seed=100 + s, camera=False).lifted for s in range(10)]
    assert sum(lifted) >= 9, lifted


def test_individuals_grip_harder_or_softer():
    from sim.grasp import individual_profile
    # two individuals with clearly different grip strength
    profiles = {i: individual_profile(i)["grip_scale"] for i in range(1, 9)}
    soft, hard = min(profiles, key=profiles.get), max(profiles, key=profiles.get)
    sums = {}
    for ind in (soft, hard):
        ep = run_grasp_episode("glue_stick", seed=9, individual=ind, tactile_rate_hz=50.0, window="hold",
                               hold_s=1.0, camera=False)
        assert ep.lifted
        sums[ind] = ep.tactile_n.sum(axis=(1, 2, 3)).mean()
    # the squeeze is proportional to the grip scale (light glue stick, no palm contact): the ratio of
    # the hold sums follows the ratio of the grip scales within 25 %
    assert sums[hard] / sums[soft] == pytest.approx(profiles[hard] / profiles[soft], rel=0.25), (sums, profiles)
    assert individual_profile(3) == individual_profile(3)
    with pytest.raises(ValueError):
        individual_profile(-1)


def test_recorder_gets_hand_object_camera_pads_and_phase(tmp_path):
    from sim.recorder import Recorder, read_recording
    path = tmp_path / "grasp.rrd"
    rec = Recorder(path, "grasp-test")
    ep = run_grasp_episode("can_0", seed=4, hold_s=0.5, recorder=rec)
    rec.close()
    logs = read_recording(path)
    for entity in ("sensors/depth", "sensors/rgb", "sensors/grasp/phase",
                   "sensors/tactile/f1", "sensors/tactile/palm"):
        assert entity in logs, sorted(logs)[:20]
    assert any(p.startswith("world/") and "obj" in p for p in logs)
    assert any(p.endswith("cameras/kinect/depth") for p in logs)      # the camera's frustum and image in 3D
    # one logged frame per rendered camera frame (the episode keeps the frames up to its window end)
    n_logged = len(logs["sensors/depth"].times_s)
    assert n_logged >= len(ep.camera_t_s) and n_logged > 0
    np.testing.assert_allclose(logs["sensors/depth"].times_s[: len(ep.camera_t_s)], ep.camera_t_s, atol=1e-6)


def test_tremor_shows_in_the_hold_spectrum():
    from sim.grasp import individual_profile
    profiles = {i: individual_profile(i) for i in range(1, 9)}
    ind = max(profiles, key=lambda i: profiles[i]["tremor_rel"])
    ep = run_grasp_episode("can_1", seed=5, individual=ind, tactile_rate_hz=250.0, window="hold", camera=False)
    total = ep.tactile_n.sum(axis=(1, 2, 3))
    x = total - total.mean()
    freq = np.fft.rfftfreq(len(x), 1 / 250.0)
    power = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    band = (freq > 5.0) & (freq < 20.0)
    # the grip force oscillates at the individual's tremor frequency (0.25 Hz bins over 4 s)
    assert freq[band][np.argmax(power[band])] == pytest.approx(profiles[ind]["tremor_hz"], abs=0.5)
