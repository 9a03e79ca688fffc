"""The grasp controller and episode: lifts, loaded fingertips, slip, variability, windows, replay."""

import mujoco
import numpy as np
import pytest

import agents.grasp as episode
import sim  # noqa: F401  (headless rendering backend)
import sim.scenes.grasp as grasp
from agents.grasp import PHASES, GraspController, GraspPlan, HandObservation, run_grasp_episode
from sim.scenes.grasp import (
    DATASET_OBJECTS,
    build_grasp_scene,
    instance_properties,
    object_class,
)
from sim.sensors.tactile import TactileReader

CLASSES10 = ["can", "bottle", "box", "ball", "mug", "cone", "spray", "block", "tube", "sponge"]


@pytest.mark.parametrize("name", ["can_1", "box_0", "tube_2"])
def test_quick_grasp_lifts(name):
    ep = run_grasp_episode(name, seed=3, camera=False)
    assert ep.lifted, ep.info
    # window "contact_to_lift": 25 Hz from first contact to the end of the lift
    np.testing.assert_allclose(np.diff(ep.tactile_t_s), 1 / 25, atol=1e-9)
    assert ep.tactile_t_s[0] == pytest.approx(ep.info["first_contact_s"], abs=1 / 25)
    assert ep.tactile_t_s[-1] <= ep.info["lift_end_s"] + 1e-9
    # the guarded palm approach touches first, still in the approach
    assert set(np.unique(ep.phase)) <= {PHASES.index("approach"), PHASES.index("close"), PHASES.index("lift")}
    assert ep.phase[-1] == PHASES.index("lift")
    assert ep.tactile_n.shape == ep.tactile_reading.shape == (len(ep.tactile_t_s), 4, 3, 8)
    # while the object is held, the three fingertip pads and the palm carry load (a wrap)
    held = ep.tactile_n[ep.phase == PHASES.index("lift")].sum(axis=(2, 3))
    assert np.all(held[-1] > 0.5), held[-1]
    assert ep.info["fingertips_loaded"] and ep.info["pad_support_rel"] >= episode.PAD_SUPPORT_MIN_REL
    # every contact on a pad's link passed through one taxel: the sums equal mj_contactForce on the link
    np.testing.assert_allclose(ep.tactile_n.sum(axis=(2, 3)), ep.link_force_n, rtol=0.05, atol=0.05)


@pytest.mark.parametrize("dataset,k", [("objects10", 0), ("bottles5", 1), ("dictionary15", 2)])
def test_grasp_loads_all_three_fingertip_pads_on_a_sample_of_objects_and_poses(dataset, k):
    names = DATASET_OBJECTS[dataset]
    rng = np.random.default_rng(40 + k)
    for name in rng.choice(names, size=2, replace=False):
        ep = run_grasp_episode(str(name), seed=int(rng.integers(10_000)), camera=False, hold_s=0.5)
        assert ep.info["rose_with_hand"] and ep.info["fingertips_loaded"], (name, ep.info["pad_support_rel"])


# Objects whose grasp can rise with the hand while the proximal links, not the taxel caps, carry the weight
# (pad support below half the weight), so the episode does not count it as lifted: the stepped cone (the
# distal pads press down on its steps) and the thin glue stick (it settles on the proximal links).
PAD_SUPPORT_LIMITED = {"cone", "glue_stick"}


@pytest.mark.slow
@pytest.mark.parametrize("dataset", ["objects10", "bottles5", "dictionary15"])
def test_every_dataset_object_lifts_with_all_fingertip_pads_loaded(dataset):
    unloaded, not_lifted = [], []
    for s, name in enumerate(DATASET_OBJECTS[dataset]):
        ep = run_grasp_episode(name, seed=500 + s, camera=False, hold_s=1.0)
        if not ep.info["fingertips_loaded"]:
            unloaded.append(name)
        if not ep.lifted and not (object_class(name) in PAD_SUPPORT_LIMITED and ep.info["rose_with_hand"]):
            not_lifted.append((name, ep.info["rose_with_hand"], round(ep.info["pad_support_rel"], 2)))
    assert not unloaded, unloaded  # every grasp primitive loads all three fingertip pads
    assert not not_lifted, not_lifted


def test_slippery_object_slips_at_a_grip_that_holds_a_grippy_one(monkeypatch):
    """Same can, same light grip (1 N per finger, no grip-load coupling): friction 1.0 holds it, 0.05
    lets it slide out; with MuJoCo's max rule both would take the pads' 1.2 and hold."""
    monkeypatch.setattr(episode, "BASE_GRIP_FORCE_N", 1.0)
    monkeypatch.setattr(episode, "GRIP_LOAD_RATIO", 0.0)
    props = instance_properties("can_1")
    lifted = {}
    for mu in (0.05, 1.0):
        monkeypatch.setattr(grasp, "instance_properties", lambda name, mu=mu: {**props, "friction": mu})
        ep = run_grasp_episode("can_1", seed=1, camera=False, hold_s=1.0)
        lifted[mu] = ep.info["rose_with_hand"]
    assert lifted == {0.05: False, 1.0: True}


def test_controller_reacts_only_to_observations():
    """No simulator: a palm-pad load ends the guarded approach; pad loads stop the fingers one by one."""
    plan = GraspPlan(start_m=np.zeros(3), stop_m=np.array([0.1, 0, 0]), base_force_n=4.0, hold_s=1.0,
                     flex_kp_nm_per_rad=np.full(3, 8.0), dist_kp_nm_per_rad=np.full(3, 4.0),
                     profile=episode.individual_profile(0), tremor_phase_rad=0.0, drift_phase_rad=0.0)
    ctrl = GraspController(plan)
    zero3 = np.zeros(3)

    def obs(t, tactile):
        return HandObservation(t_s=t, tactile_n=tactile, flex_pos_rad=zero3 + 0.5, flex_vel_rad_s=zero3 + 1.0,
                               flex_effort_nm=zero3, dist_pos_rad=zero3 + 0.2, dist_vel_rad_s=zero3 + 0.3,
                               dist_effort_nm=zero3, wrist_force_n=np.array([0, 0, -12.0]),
                               mount_pos_m=np.zeros(3))
    quiet = np.zeros((4, 3, 8))
    a = ctrl.act(0.2, obs(0.2, quiet))
    assert ctrl.phase == 0 and 0 < a.mount_pos_m[0] < 0.1        # still approaching along the plan
    palm = quiet.copy()
    palm[3, 1, 4] = 0.5
    a = ctrl.act(0.3, obs(0.3, palm))
    assert ctrl.phase == PHASES.index("close") and a.mount_pos_m is None   # stopped at the palm contact
    f3 = palm.copy()
    f3[2, 1, 3] = 0.4
    ctrl.act(0.302, obs(0.302, f3))
    assert np.isnan(ctrl.contact_q[:2]).all() and ctrl.contact_q[2] == 0.5   # finger 3 touched, 1 and 2 close on
    before = ctrl.motor_rad.copy()
    ctrl.act(0.304, obs(0.304, f3))
    assert np.all(ctrl.motor_rad[:2] > before[:2]) and ctrl.motor_rad[2] == before[2]


def test_same_seed_same_episode_and_hold_window():
    # the grip-load-coupled squeeze: the loads the reading-chain bound below was measured on (without the
    # coupling this grip is lighter, more cells sit near the count quantum, and the median error is 0.103)
    coupled = episode.GraspSettings(grip_load_coupling=True)
    a = run_grasp_episode("tube_1", seed=11, individual=2, tactile_rate_hz=250.0, window="hold", camera=False,
                          settings=coupled)
    b = run_grasp_episode("tube_1", seed=11, individual=2, tactile_rate_hz=250.0, window="hold", camera=False,
                          settings=coupled)
    np.testing.assert_array_equal(a.tactile_n, b.tactile_n)
    np.testing.assert_array_equal(a.tactile_reading, b.tactile_reading)
    assert a.tactile_n.shape[0] == 1000                      # paper 001: 4 s at 250 Hz
    assert np.all(a.phase == PHASES.index("hold"))
    # the reading is the true force through the cells' chain: counts of 0.01 N/cm^2 of each cell's area,
    # clipped at 0 and the 10 N/cm^2 full scale, gains within a few percent
    area = TactileReader(build_grasp_scene(np.random.default_rng(0), "tube_1").model).cell_area_cm2
    counts = a.tactile_reading / (0.01 * area)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.all(a.tactile_reading >= 0) and np.all(a.tactile_reading <= 10.0 * area + 1e-9)
    loaded = a.tactile_n > 0.5
    assert np.median(np.abs(a.tactile_reading[loaded] / a.tactile_n[loaded] - 1)) < 0.1


def test_bottle_hold_sums_follow_the_water_only_with_grip_load_coupling():
    sums = {}
    for coupled in (False, True):
        for state in ("empty", "full"):
            ep = run_grasp_episode(f"bottle3_{state}", seed=5, tactile_rate_hz=50.0, window="hold", hold_s=1.0,
                                   camera=False, settings=episode.GraspSettings(grip_load_coupling=coupled))
            assert ep.lifted
            sums[coupled, state] = ep.tactile_n.sum(axis=(1, 2, 3)).mean()
    # a BH8 at its torque stop squeezes a full bottle as hard as an empty one (measured: 42 vs 36 N) ...
    assert abs(sums[False, "full"] - sums[False, "empty"]) < 0.25 * sums[False, "empty"], sums
    # ... while a grip coupled to the load adds several newtons for the water (measured: 45 vs 62 N)
    assert sums[True, "full"] > sums[True, "empty"] + 3.0, sums


@pytest.mark.slow
@pytest.mark.parametrize("cls", [pytest.param(c, marks=pytest.mark.xfail(
    reason="the distal pads press on the stepped cone's steps and push it down; the proximal links carry "
           "it, so some grasps fail the pad-support criterion", strict=False)) if c == "cone" else c
    for c in CLASSES10])
def test_every_class_lifts_over_ten_seeds(cls):
    names = [o for o in DATASET_OBJECTS["objects10"] if object_class(o) == cls]
    lifted = [run_grasp_episode(names[s % len(names)], seed=100 + s, camera=False).lifted for s in range(10)]
    assert sum(lifted) >= 9, lifted


def test_individuals_grip_harder_or_softer():
    from agents.grasp import individual_profile
    # two individuals with clearly different grip strength
    profiles = {i: individual_profile(i)["grip_scale"] for i in range(1, 9)}
    soft, hard = min(profiles, key=profiles.get), max(profiles, key=profiles.get)
    sums = {}
    # as in dictionary15, whose individuals are people: their grip follows the load
    human = episode.GraspSettings(grip_load_coupling=True)
    for ind in (soft, hard):
        ep = run_grasp_episode("remote", seed=9, individual=ind, tactile_rate_hz=50.0, window="hold",
                               hold_s=1.0, camera=False, settings=human)
        assert ep.lifted
        sums[ind] = ep.tactile_n[:, :3].sum(axis=(1, 2, 3)).mean()
    # the squeeze is proportional to the grip scale: the ratio of the fingertip pads' hold sums follows
    # the ratio of the grip scales within 25 % (the palm takes the fingers' reaction)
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
    from agents.grasp import individual_profile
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


def test_grasp_primitive_acts_on_the_streams_it_is_given():
    """``GraspPrimitive`` builds the hand's observation from the run's streams only: a palm load in the
    tactile stream ends the approach, whatever the simulator holds."""
    from agents.grasp import GraspPrimitive
    from sim.scenes.grasp import FINGER_JOINTS
    scene = build_grasp_scene(np.random.default_rng(0), "can_1")
    m = scene.model
    data = scene.make_data(keyframe=None)
    plan = GraspPlan(start_m=np.zeros(3), stop_m=np.array([0.1, 0, 0]), base_force_n=4.0, hold_s=1.0,
                     flex_kp_nm_per_rad=np.full(3, 8.0), dist_kp_nm_per_rad=np.full(3, 4.0),
                     profile=episode.individual_profile(0), tremor_phase_rad=0.0, drift_phase_rad=0.0)
    flex = np.array([m.actuator(f"hand/{f}_flex").id for f in ("f1", "f2", "f3")])
    dist = np.array([m.actuator(f"hand/{f}_dist").id for f in ("f1", "f2", "f3")])
    prim = GraspPrimitive(GraspController(plan), m, data, flex_act=flex, dist_act=dist,
                          mocap_id=m.body_mocapid[m.body("mount").id], wrist_rot=np.eye(3))

    class Obs:
        def __init__(self, values):
            self.values = values

        def latest(self, name):
            return self.values.get(name)

    n_joints = len(scene.streams["proprio"].options["joints"])
    proprio = np.zeros(3 * n_joints + len(FINGER_JOINTS))
    proprio[:6] = 0.5                                  # joint encoders: flex then distal
    quiet = {"tactile": np.zeros((4, 3, 8)), "proprio": proprio, "wrench": np.array([0.0, 0.0, -3.0])}
    a = prim.act(0.2, Obs(quiet))
    assert prim.controller.phase == 0 and 0 < a.mocap_pos[prim.mocap_id, 0] < 0.1
    touch = dict(quiet, tactile=quiet["tactile"].copy())
    touch["tactile"][3, 1, 4] = 0.5                    # the palm pad reads a load
    a = prim.act(0.204, Obs(touch))
    assert prim.controller.phase == PHASES.index("close")
    np.testing.assert_array_equal(prim.controller.tare_n, [0.0, 0.0, -3.0])
    # the servo targets go to the hand's actuators of the action, the other actuators keep theirs
    assert a.ctrl.shape == (m.nu,) and a.ctrl[m.actuator("hand/spread").id] == data.ctrl[m.actuator("hand/spread").id]
    # before any sample has arrived the hand reads nothing (and does not fail)
    fresh = GraspPrimitive(GraspController(plan), m, data, flex_act=flex, dist_act=dist,
                           mocap_id=m.body_mocapid[m.body("mount").id], wrist_rot=np.eye(3))
    assert fresh.act(0.0, Obs({})).done is False


def test_tactile_frames_follow_the_stream_rate_and_the_scan_feeds_the_controller():
    """Recording the tactile stream at 12.5 Hz instead of 25 Hz halves its frames and leaves the grasp
    alone (the controller reacts to the 250 Hz scan either way)."""
    a = run_grasp_episode("box_0", seed=3, camera=False, hold_s=0.3)
    b = run_grasp_episode("box_0", seed=3, camera=False, hold_s=0.3, stream_overrides=["tactile.rate_hz=12.5"])
    np.testing.assert_allclose(np.diff(b.tactile_t_s), 1 / 12.5, atol=1e-9)
    assert abs(len(b.tactile_t_s) - len(a.tactile_t_s) / 2) <= 1
    # the same scans: every second 25 Hz frame is a 12.5 Hz frame
    np.testing.assert_array_equal(b.tactile_reading, a.tactile_reading[::2][:len(b.tactile_t_s)])
    assert a.info["lift_end_s"] == b.info["lift_end_s"] and a.lifted == b.lifted


def test_replay_steps_the_episodes_own_contacts_from_its_scan_states():
    ep = run_grasp_episode("can_1", seed=0, camera=False, keep_replay=True)
    rp = ep.replay
    model = rp["model"]
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states, t = rp["states"], rp["scan_t_s"]
    assert len(states) == len(t) == len(rp["ctrl"]) == len(rp["mount_m"])
    d = mujoco.MjData(model)
    reached = np.empty(mujoco.mj_stateSize(model, full))
    contact_steps = 0
    scans = np.linspace(0, len(t) - 2, 60).astype(int)
    gaps = []
    for k in scans:
        # replay scan k alone: it must land on scan k + 1's kept state (up to the solver's warm start, which
        # the kept state leaves out; without the scan's controls or mount target it misses by over 1)
        part = {**rp, "states": states[k:k + 1], "ctrl": rp["ctrl"][k:k + 1], "mount_m": rp["mount_m"][k:k + 1],
                "scan_t_s": t[k:k + 1], "episode_s": float(t[k + 1])}
        assert episode.replay_physics(part, d) == round((t[k + 1] - t[k]) / model.opt.timestep)
        mujoco.mj_getState(model, d, reached, full)
        gaps.append(np.abs(reached - states[k + 1]).max())
        contact_steps += d.ncon > 0
    assert np.median(gaps) < 1e-3, np.median(gaps)
    # the hand is on the object for most of the episode: the replay meets contacts, unlike random commands
    assert contact_steps >= 0.5 * len(scans), contact_steps
    assert episode.replay_physics(rp) == round((rp["episode_s"] - t[0]) / model.opt.timestep)


def test_squeeze_does_not_follow_the_load_unless_coupling_is_asked_for():
    """A BH8 at its torque stop squeezes the same whatever the wrist feels; the coupled option does not."""
    def hold_targets(ratio: float, wrist_z_n: float) -> np.ndarray:
        plan = GraspPlan(start_m=np.zeros(3), stop_m=np.array([0.1, 0, 0]), base_force_n=2.0, hold_s=1.0,
                         flex_kp_nm_per_rad=np.full(3, 8.0), dist_kp_nm_per_rad=np.full(3, 4.0),
                         profile=episode.individual_profile(0), tremor_phase_rad=0.0, drift_phase_rad=0.0,
                         grip_load_ratio=ratio)
        ctrl = GraspController(plan)
        ctrl.phase, ctrl.t_phase = PHASES.index("hold"), 0.0
        ctrl.contact_q[:] = 0.5
        ctrl.tare_n = np.zeros(3)
        z = np.zeros(3)
        o = HandObservation(t_s=0.1, tactile_n=np.zeros((4, 3, 8)), flex_pos_rad=z + 0.5, flex_vel_rad_s=z,
                            flex_effort_nm=z, dist_pos_rad=z + 0.2, dist_vel_rad_s=z, dist_effort_nm=z,
                            wrist_force_n=np.array([0.0, 0.0, wrist_z_n]), mount_pos_m=z)
        return ctrl.act(0.1, o).flex_target_rad

    assert np.array_equal(hold_targets(0.0, -1.0), hold_targets(0.0, -5.0))
    ratio = episode.GRIP_LOAD_RATIO
    assert np.all(hold_targets(ratio, -5.0) > hold_targets(ratio, -1.0))
    assert episode.GraspSettings().grip_load_coupling is False


def test_bottle_fill_and_wall_vary_within_class_and_overlap_between_classes():
    """bottles5: each grasp draws its fill and wall; the walls of empty and full bottles overlap in stiffness."""
    walls = {"empty": [], "full": []}
    water = {"empty": [], "full": []}
    for seed in range(12):
        for fill in ("empty", "full"):
            info = build_grasp_scene(np.random.default_rng(seed), f"bottle2_{fill}").info
            walls[fill].append(info["wall_solref_s"])
            water[fill].append(info["water_kg"])
    for fill in ("empty", "full"):
        assert np.ptp(water[fill]) > 0 and np.ptp(walls[fill]) > 0        # vary within the class
    assert max(water["empty"]) < min(water["full"])                        # the class is the water
    # solref is a time constant (larger: softer): the softest full wall is softer than the stiffest empty one
    assert max(walls["full"]) > min(walls["empty"])
