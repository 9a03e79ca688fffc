"""The imitator (agents/imitator.py) and its trials on a linear plant with one tick of sensor latency."""

import numpy as np
import pytest

from agents.imitation import (
    CONSTRAINTS,
    Experience,
    ImitationSettings,
    Imitator,
    constrained_joints,
    merge_repeats,
    referenced_rows,
)
from agents.sensorimotor import SensorimotorData, contact_sensory_matrix, touch_contact
from common.errors import ConfigError
from learners.inverse_model import RangeSearchInverseModel
from sim.scenes.arm import ARM_JOINTS

RANGES = np.array([[-1.0, 1.0], [0.0, 2.0], [-0.5, 1.5], [0.0, 2.0]])
IMAGE = (320, 240)
HALF_S = 2.0          # D/2 of the babbling primitives
RATE_HZ = 5.0
T_S = 1.0 / RATE_HZ
# hand pixel = C + G q (px, q in rad): a linear camera, two joints of four seen
C_PX = np.array([150.0, 110.0])
G_PX = np.array([[40.0, 0.0, 25.0, -10.0], [0.0, 30.0, 20.0, 15.0]])
NAMES = [f"dq_{j}" for j in ARM_JOINTS] + ["du", "dv", "dp", "note"]


def _state(q):
    uv = C_PX + G_PX @ q
    return np.concatenate([(q - RANGES[:, 0]) / (RANGES[:, 1] - RANGES[:, 0]), uv / IMAGE])


def _experience(seed=0, n=60, v_max=0.1):
    """Babbling on the plant: primitive i moves q by v_i D/2; S (eq. 5) holds the normalised changes."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(-v_max, v_max, (4, n))
    q0 = RANGES.mean(axis=1)
    S = np.zeros((8, n))
    for i in range(n):
        S[:6, i] = _state(q0 + A[:, i] * HALF_S) - _state(q0)
    return Experience(S=S, A=A, s_names=list(NAMES), half_duration_s=HALF_S, joint_ranges=RANGES,
                      image_size=IMAGE, v_max_rad_s=v_max)


class _Obs:
    """What the controller has at a tick: the samples measured one tick earlier (as sim.run gives them)."""

    def __init__(self, t_s, q, touch):
        self.t_s, self.q, self.touch = t_s, q, touch

    def latest(self, name):
        if self.q is None:
            return None
        if name == "proprio":
            return self.q.copy()
        if name == "vision":
            return C_PX + G_PX @ self.q
        return np.array([self.touch])

    def latest_time(self, name):
        return self.t_s

    def events(self, name):
        return []


def _drive(imitator, n_ticks, touch=lambda q: 0.0):
    """An ideal servo: the angle measured at tick k is the set-point commanded at tick k - 1."""
    ctrl = imitator.ctrl.copy()
    measured = {}
    ctrls = []
    for k in range(n_ticks):
        measured[k] = ctrl.copy()
        prev = measured.get(k - 1)
        obs = _Obs((k - 1) * T_S, prev, touch(prev) if prev is not None else 0.0)
        action = imitator.act(k * T_S, obs)
        ctrl = np.asarray(action.ctrl, dtype=float)
        ctrls.append(ctrl.copy())
        if action.done:
            break
    return np.array(ctrls), measured


def _imitator(reference, constrained=(), exp=None, joint_reference=None, **settings):
    exp = exp or _experience()
    rows = referenced_rows(exp.s_names, constrained, every_joint=joint_reference is not None)
    s = ImitationSettings(**{"radius": 10.0, "n_explore": 0, "settle_steps": 0, **settings})
    model = RangeSearchInverseModel(exp.S.copy(), exp.A.copy(), radius=s.radius, rows=rows)
    q0 = RANGES.mean(axis=1)
    return Imitator(model, reference, experience=exp, constrained=constrained, settings=s, ctrl0=q0,
                    ctrl_range=RANGES, rate_hz=RATE_HZ, rng=np.random.default_rng(0),
                    joint_reference=joint_reference), q0


def test_the_imitator_tracks_a_reachable_image_target_through_one_tick_of_latency():
    q0 = RANGES.mean(axis=1)
    goal = _state(q0 + np.array([0.05, -0.04, 0.03, 0.02]))
    ref = np.tile(np.r_[goal[4:6], 0.0], (60, 1))
    imitator, _ = _imitator(ref, command_gain=3.0)
    ctrls, measured = _drive(imitator, 62)
    x_end = _state(measured[max(measured)])
    assert np.linalg.norm(x_end[4:6] - goal[4:6]) < 1e-4 < np.linalg.norm(_state(q0)[4:6] - goal[4:6])
    # the first command closes gain * T / (D/2) of the error (the command is a velocity, eqs 8-9)
    first = imitator.steps[0]
    dx = _state(q0 + np.asarray(first["v"]) * T_S)[4:6] - _state(q0)[4:6]
    np.testing.assert_allclose(dx, 3.0 * T_S / HALF_S * (goal[4:6] - _state(q0)[4:6]), atol=1e-12)


def test_a_constrained_joint_gets_zero_command_and_its_row_stays_in_the_search():
    q0 = RANGES.mean(axis=1)
    goal = _state(q0 + np.array([0.05, -0.04, 0.03, 0.02]))
    ref = np.tile(np.r_[goal[4:6], 0.0], (40, 1))
    yaw = ARM_JOINTS.index("shoulder_yaw")
    imitator, _ = _imitator(ref, constrained=("shoulder_yaw",), command_gain=3.0)
    assert NAMES.index("dq_shoulder_yaw") in imitator.model.rows.tolist()
    ctrls, measured = _drive(imitator, 42)
    assert np.all(ctrls[:, yaw] == q0[yaw])
    assert all(s["v"][yaw] == 0.0 for s in imitator.steps)
    # the other joints still reach the image target (the plant sees two coordinates, three joints move)
    assert np.linalg.norm(_state(measured[max(measured)])[4:6] - goal[4:6]) < 1e-3


def test_held_references_only_the_constrained_joint_and_to_its_first_encoder_reading():
    q0 = RANGES.mean(axis=1)
    goal = _state(q0 + np.array([0.05, -0.04, 0.03, 0.02]))
    ref = np.tile(np.r_[goal[4:6], 0.0], (20, 1))
    imitator, _ = _imitator(ref, constrained=("shoulder_yaw",))
    assert imitator.model.rows.tolist() == [NAMES.index(n) for n in ("du", "dv", "dp", "dq_shoulder_yaw")]
    _drive(imitator, 22)
    yaw = ARM_JOINTS.index("shoulder_yaw")
    for k in range(len(ref)):
        np.testing.assert_array_equal(imitator._target(k), np.r_[ref[k], _state(q0)[yaw]])
    assert referenced_rows(NAMES, ()) == [NAMES.index(n) for n in ("du", "dv", "dp")]


def test_a_demonstrated_joint_reference_pulls_every_free_joint_to_it_and_the_held_one_stays_at_its_start():
    q0 = RANGES.mean(axis=1)
    yaw = ARM_JOINTS.index("shoulder_yaw")
    # the camera sees two coordinates of three free joints: the image alone leaves a line of poses
    q_goal = q0 + np.array([0.05, -0.04, 0.0, 0.06])
    goal = _state(q_goal)
    ref = np.tile(np.r_[goal[4:6], 0.0], (60, 1))
    joint_ref = np.tile(goal[:4], (60, 1))
    joint_ref[:, yaw] += 0.2  # a demonstrated yaw the held joint cannot follow
    imitator, _ = _imitator(ref, constrained=("shoulder_yaw",), joint_reference=joint_ref, command_gain=3.0)
    assert imitator.model.rows.tolist() == [NAMES.index(n) for n in ("du", "dv", "dp")] + \
        [NAMES.index(f"dq_{j}") for j in ARM_JOINTS]
    ctrls, measured = _drive(imitator, 62)
    assert np.all(ctrls[:, yaw] == q0[yaw])
    for k in range(len(ref)):
        target = imitator._target(k)
        assert target[3 + yaw] == _state(q0)[yaw]
        np.testing.assert_array_equal(np.delete(target[3:], yaw), np.delete(goal[:4], yaw))
    q_end = measured[max(measured)]
    assert np.max(np.abs(q_end - q_goal)) < 1e-3
    # with the image alone the same trial ends on another pose of the line, the image matched as well
    held, _ = _imitator(ref, constrained=("shoulder_yaw",), command_gain=3.0)
    _, measured_held = _drive(held, 62)
    q_held_end = measured_held[max(measured_held)]
    assert np.linalg.norm(_state(q_held_end)[4:6] - goal[4:6]) < 1e-3
    assert np.max(np.abs(q_held_end - q_goal)) > 0.01
    with pytest.raises(ConfigError, match="joint_reference"):
        _imitator(ref, constrained=("shoulder_yaw",), joint_reference=joint_ref[:, :3])


def test_executed_steps_enter_S_scaled_to_half_a_primitive_and_paired_by_measurement_time():
    q0 = RANGES.mean(axis=1)
    goal = _state(q0 + np.array([0.05, -0.04, 0.03, 0.02]))
    ref = np.tile(np.r_[goal[4:6], 0.0], (10, 1))
    imitator, _ = _imitator(ref, command_gain=3.0)
    n0 = imitator.model.n_columns
    _drive(imitator, 6)
    # no sample at tick 0; commands issued at ticks 1..5; the step of tick j is complete once x(t_j + T)
    # arrives at tick j + 2
    assert imitator.n_columns_added == 3 == imitator.model.n_columns - n0
    for j in range(3):
        v = np.asarray(imitator.steps[j]["v"])
        q_start = q0 + sum(np.asarray(imitator.steps[i]["v"]) * T_S for i in range(j))
        expected = (_state(q_start + v * T_S) - _state(q_start)) * HALF_S / T_S
        np.testing.assert_allclose(imitator.model.S[:6, n0 + j], expected, atol=1e-12)
        np.testing.assert_allclose(imitator.model.A[:, n0 + j], v, atol=0)


def test_algorithm_1_explores_after_kappa_bar_low_confidence_steps_and_the_reference_waits():
    q0 = RANGES.mean(axis=1)
    ref = np.tile(np.r_[_state(q0)[4:6], 1.0], (30, 1))  # touch asked, never felt: every step low confidence
    imitator, _ = _imitator(ref, n_explore=1, kappa_bar=3, explore_duration_s=2.0, radius=0.5)
    ctrls, _ = _drive(imitator, 20)
    # steps issued at ticks 1, 2, 3 are seen complete at ticks 3, 4, 5: the third low-confidence one
    # starts a 10-tick primitive at tick 5; the step of tick 4 counts once more, so with the counters
    # reset the third step after the primitive (ticks 15, 16) fires again at tick 18
    ticks = [round(s["t_s"] / T_S) for s in imitator.steps]
    assert ticks == [1, 2, 3, 4, 15, 16, 17]
    assert [s["k"] for s in imitator.steps] == list(range(7))  # the reference waited
    assert imitator.supervisor.n_babbles == 2
    assert [h.babble for h in imitator.supervisor.history] == [False, False, True, False, False, True, False]
    prim = ctrls[5:15] - q0
    assert np.all(np.abs(prim[-1]) < 1e-12)  # the primitive returns to where it started (eq. 10)
    np.testing.assert_allclose(prim[4], 5 * T_S * (prim[0] / T_S), atol=1e-12)  # +v for D/2
    assert len(imitator.explorations) == 1  # the second is still running at tick 19
    assert imitator.explorations[0] == pytest.approx((5 * T_S, 15 * T_S))


def test_constrain_choices_and_unknown_joints():
    assert constrained_joints("both") == ("shoulder_pitch", "shoulder_yaw") == CONSTRAINTS["both"]
    assert constrained_joints("none") == ()
    with pytest.raises(ConfigError, match="valid: none, shoulder_pitch, shoulder_yaw, both"):
        constrained_joints("wrist")
    with pytest.raises(ConfigError, match="radius must be a positive"):
        ImitationSettings(radius=0.0)


def test_merge_repeats_and_binary_touch():
    assert merge_repeats([64, 64, 67, 67, 64]) == [64, 67, 64]
    assert merge_repeats([]) == []
    np.testing.assert_array_equal(touch_contact([0.0, 1 / 60, 0.5]), [0.0, 1.0, 1.0])
    assert np.isnan(touch_contact([np.nan])[0])


def test_contact_sensory_matrix_rebuilds_the_touch_row_from_binary_contact():
    t = np.arange(8) * 0.5
    p = np.array([0, 0, 1 / 60, 0, 0, 0, 0, 0.1])  # primitive 0 touches at its half, primitive 1 only after
    x = np.zeros((9, 8))
    x[:8, 6] = p
    data = SensorimotorData(t_s=t, x=x[:8], m=np.zeros((8, 4)), x_next=x[1:], x_names=["q0", "q1", "q2", "q3", "u",
                            "v", "p", "note"], m_names=[], S=np.zeros((8, 2)), A=np.zeros((4, 2)),
                            s_names=list(NAMES), primitive_t0_s=np.array([0.0, 2.0]), primitive_duration_s=2.0,
                            notes=np.zeros(2), events=np.zeros(0), info={})
    S = contact_sensory_matrix(data)
    np.testing.assert_array_equal(S[NAMES.index("dp")], [1.0, 0.0])
    assert np.all(S[:6] == 0)


def test_settle_steps_after_the_last_reference_point_keep_their_own_tracking_errors():
    q0 = RANGES.mean(axis=1)
    goal = _state(q0 + np.array([0.05, -0.04, 0.03, 0.02]))
    ref = np.tile(np.r_[goal[4:6], 0.0], (5, 1))
    imitator, _ = _imitator(ref, settle_steps=3)
    _drive(imitator, 30)
    # 5 reference points and 3 settle steps, issued at ticks 1..8; done at tick 9, which sees x(t_8)
    assert [s["k"] for s in imitator.steps] == list(range(8))
    assert [s["e_r"] is not None for s in imitator.steps] == [True] * 7 + [False]
    for s in imitator.steps[4:7]:
        np.testing.assert_allclose(s["e_r"][:2], np.asarray(goal[4:6]) - np.asarray(s["x_reached"])[4:6], atol=1e-15)


@pytest.fixture(scope="module")
def keyboard_scene():
    from sim.scenes.keyboard import build_keyboard_scene

    return build_keyboard_scene(np.random.default_rng(0))


def _step(k, q, ranges, touch, reference):
    xn = (np.asarray(q) - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])
    return {"k": k, "t_s": 0.2 * k, "x": [*xn, reference[0], reference[1] + 0.01, touch], "reference": list(reference)}


def test_fingertip_placement_measures_the_offset_across_the_key_row_and_along_the_line_of_sight(keyboard_scene):
    from agents.imitation import LATERAL_CLEARANCE_M, Demonstration, fingertip_placement
    from sim.scenes.keyboard import key_targets

    scene = keyboard_scene
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    t = np.arange(10) * 0.2
    demo = Demonstration(reference=np.zeros((10, 3)), t_s=t, notes=[64], notes_asked=[64], duration_s=1.8,
                         vision_t_s=t, vision_uv=np.zeros((10, 2)), press_intervals_s=[(1.0, 1.4)])
    hover_64, press_64 = key_targets(scene, 64)
    hover_65, press_65 = key_targets(scene, 65)
    ref = (0.5, 0.5, 0.0)
    # at the hover before the press the fingertip is the demonstrator's; it touches first at k = 6
    on_key = [_step(k, hover_64, ranges, 0.0, ref) for k in range(5)] + \
             [_step(5, press_64, ranges, 0.0, ref), _step(6, press_64, ranges, 1.0, ref)]
    p = fingertip_placement(scene, demo, on_key, ranges, (320, 240))[0]
    assert p["note"] == 64 and p["contact"]["k"] == 6 and p["hover"]["k"] == 4
    assert abs(p["contact"]["lateral_mm"]) < 1.0 and p["contact"]["within_clearance"]
    assert abs(p["hover"]["along_ray_mm"]) < 1.0 and p["hover"]["across_ray_mm"] < 1.0
    assert p["contact"]["image_error_px"] == pytest.approx(0.01 * 240)
    # the fingertip went to the demonstrator's press point: as deep below the key's top as it aims
    assert p["press_depth_mm"] == pytest.approx(p["demonstrated_depth_mm"], abs=0.5)
    assert 5.0 < p["demonstrated_depth_mm"] < 15.0
    assert p["demonstrator_reached_mm"] is None  # no encoder log in this demonstration
    # with the demonstrator's log (hovering, then at its press pose from the interval on), how deep its
    # own fingertip went over the press's reference points
    from dataclasses import replace

    logged = replace(demo, q_rad=np.array([hover_64] * 5 + [press_64] * 5, dtype=float))
    p_logged = fingertip_placement(scene, logged, on_key, ranges, (320, 240))[0]
    assert p_logged["demonstrator_reached_mm"] == pytest.approx(p["demonstrated_depth_mm"], abs=0.5)
    hovering = replace(demo, q_rad=np.array([hover_64] * 10, dtype=float))
    assert fingertip_placement(scene, hovering, on_key, ranges, (320, 240))[0]["demonstrator_reached_mm"] < 0
    # the same press one key higher (F4, 23.5 mm toward -y): outside the clearance, sign toward -y
    off_key = on_key[:5] + [_step(6, press_65, ranges, 1.0, ref)]
    p = fingertip_placement(scene, demo, off_key, ranges, (320, 240))[0]
    assert p["contact"]["lateral_mm"] == pytest.approx(-23.5, abs=1.0)
    assert not p["contact"]["within_clearance"] and LATERAL_CLEARANCE_M == pytest.approx(0.0055)
    # a hover 20 mm further along the eye's line of sight shows up as such, not across it
    hover_pt = np.array(key_targets(scene, 64)[0])
    import mujoco

    d = mujoco.MjData(scene.model)
    mujoco.mj_kinematics(scene.model, d)
    mujoco.mj_camlight(scene.model, d)
    cam = d.cam("head_cam").xpos.copy()
    from sim.scenes.keyboard import HOVER_M, fingertip_ik, key_press_point

    aim = key_press_point(scene, 64, depth_m=-HOVER_M)
    ray = (aim - cam) / np.linalg.norm(aim - cam)
    deeper = fingertip_ik(scene, aim + 0.02 * ray, q_init=hover_pt)
    moved = [_step(k, deeper, ranges, 0.0, ref) for k in range(5)]
    p = fingertip_placement(scene, demo, moved, ranges, (320, 240))[0]
    assert p["contact"] is None
    assert p["hover"]["along_ray_mm"] == pytest.approx(20.0, abs=1.0) and p["hover"]["across_ray_mm"] < 1.0
    assert p["hover"]["lateral_mm"] == pytest.approx(20.0 * ray[1], abs=1.0)


def test_the_eye_camera_can_be_moved_for_viewpoint_experiments():
    import mujoco

    from sim.scenes.keyboard import build_keyboard_scene

    eye, target = (0.07, 0.21, 0.932), (0.27, 0.21, 0.47)
    scene = build_keyboard_scene(np.random.default_rng(0), camera_eye_m=eye, camera_target_m=target)
    d = mujoco.MjData(scene.model)
    mujoco.mj_kinematics(scene.model, d)
    mujoco.mj_camlight(scene.model, d)
    cam = d.cam("head_cam")
    np.testing.assert_allclose(cam.xpos, eye, atol=1e-12)
    forward = -cam.xmat.reshape(3, 3)[:, 2]
    np.testing.assert_allclose(forward, (np.subtract(target, eye)) / np.linalg.norm(np.subtract(target, eye)),
                               atol=1e-9)
    with pytest.raises(ConfigError, match="camera_eye_m"):
        build_keyboard_scene(np.random.default_rng(0), camera_eye_m=(0.1, 0.2))


def test_reach_with_held_joints_is_zero_when_the_free_joints_suffice_and_measures_the_gap_otherwise(keyboard_scene):
    from agents.imitation import reach_with_held_joints
    from sim.scenes.keyboard import HOVER_M, key_press_point

    scene = keyboard_scene
    one = reach_with_held_joints(scene, [64, 67], ["shoulder_yaw"])
    assert all(r["hover_mm"] < 0.1 and r["press_mm"] < 0.1 for r in one.values())
    # everything held: the distance from the home fingertip, computed by hand
    import mujoco

    d = scene.make_data()
    mujoco.mj_kinematics(scene.model, d)
    home_tip = d.site("fingertip").xpos.copy()
    frozen = reach_with_held_joints(scene, [67], list(ARM_JOINTS))[67]
    assert frozen["press_mm"] == pytest.approx(np.linalg.norm(home_tip - key_press_point(scene, 67)) * 1e3, rel=1e-9)
    assert frozen["hover_mm"] == pytest.approx(
        np.linalg.norm(home_tip - key_press_point(scene, 67, depth_m=-HOVER_M)) * 1e3, rel=1e-9)
    # shoulder pitch and yaw held at home: roll and elbow alone leave the fingertip centimetres short
    both = reach_with_held_joints(scene, [64, 67], ["shoulder_pitch", "shoulder_yaw"])
    assert all(r["press_mm"] > 20.0 for r in both.values())
    assert all(r["press_mm"] <= frozen["press_mm"] + 1e-9 for r in [both[67]])


def test_the_demonstrated_joint_reference_is_the_demonstrators_encoder_log_normalised_as_S(keyboard_scene):
    from agents.demonstrator import play_notes
    from agents.imitation import demonstrate, demonstrated_joint_reference

    scene = keyboard_scene
    options = {"move_s": 1.0, "press_s": 0.25, "hold_timeout_s": 1.0, "rate_hz": 50.0}
    demo = demonstrate(scene, [64], n_target=20, seed=3, move_s=1.0, press_s=0.25)
    # the same demonstration again, its encoder log read here
    run = play_notes(scene, [64], seed=3, demonstrator_options=options).run
    log = run.samples("proprio")
    run.close()
    q_log = np.asarray(log.value)[:, :len(ARM_JOINTS)]
    q_at = np.column_stack([np.interp(demo.t_s, log.t_s, q_log[:, j]) for j in range(len(ARM_JOINTS))])
    np.testing.assert_array_equal(demo.q_rad, q_at)
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    ref = demonstrated_joint_reference(scene, demo, (), ranges)
    np.testing.assert_allclose(ref.normalised, (q_at - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0]), rtol=0,
                               atol=1e-15)
    assert not ref.resolved and np.all(ref.fingertip_gap_mm == 0.0)


def test_with_a_held_joint_the_demonstration_is_re_solved_to_the_demonstrators_fingertip(keyboard_scene):
    import mujoco

    from agents.imitation import Demonstration, demonstrated_joint_reference
    from sim.scenes.keyboard import key_targets

    scene = keyboard_scene
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    home = np.asarray(scene.info["home_qpos"])
    hover, press = key_targets(scene, 67)
    q_demo = np.array([home + (hover - home) * s for s in np.linspace(0.0, 1.0, 8)] + [press])
    n = len(q_demo)
    demo = Demonstration(reference=np.zeros((n, 3)), t_s=np.arange(n) * 0.2, notes=[67], notes_asked=[67],
                         duration_s=0.2 * (n - 1), vision_t_s=np.zeros(0), vision_uv=np.zeros((0, 2)),
                         press_intervals_s=[], q_rad=q_demo)
    yaw = ARM_JOINTS.index("shoulder_yaw")
    ref = demonstrated_joint_reference(scene, demo, ("shoulder_yaw",), ranges)
    assert ref.resolved and ref.held == ("shoulder_yaw",)
    np.testing.assert_array_equal(ref.q_rad[:, yaw], np.full(n, home[yaw]))
    np.testing.assert_allclose(ref.normalised[:, yaw], (home[yaw] - ranges[yaw, 0]) / (ranges[yaw, 1] - ranges[yaw, 0]),
                               rtol=0, atol=1e-15)
    d = mujoco.MjData(scene.model)
    qi = scene.joint_qpos_indices()

    def tip(q):
        d.qpos[qi] = q
        mujoco.mj_kinematics(scene.model, d)
        return d.site("fingertip").xpos.copy()

    gaps = np.array([np.linalg.norm(tip(a) - tip(b)) for a, b in zip(ref.q_rad, q_demo)]) * 1e3
    assert np.all(gaps < 0.01) and np.allclose(gaps, ref.fingertip_gap_mm, atol=1e-6)
    assert np.all(ref.q_rad >= ranges[:, 0]) and np.all(ref.q_rad <= ranges[:, 1])
    # the demonstrator's free-joint angles with the yaw put back to its start miss by more than a key's clearance
    naive = q_demo.copy()
    naive[:, yaw] = home[yaw]
    assert np.linalg.norm(tip(naive[-1]) - tip(q_demo[-1])) * 1e3 > 10.0
    with pytest.raises(ConfigError, match="no joint log"):
        demonstrated_joint_reference(scene, Demonstration(reference=np.zeros((n, 3)), t_s=demo.t_s, notes=[67],
                                                          notes_asked=[67], duration_s=1.0, vision_t_s=np.zeros(0),
                                                          vision_uv=np.zeros((0, 2)), press_intervals_s=[]),
                                     ("shoulder_yaw",), ranges)


def test_the_default_imitator_reads_only_the_papers_k4_rows_and_never_a_kinematic_solver(monkeypatch):
    """The default run (proprio_reference held): the error vector is hand u, v, binary touch and the held
    joint's row, no joint target is made, and no inverse kinematics or free-joint fit runs while imitating."""
    import agents.imitation as im
    import sim.scenes.keyboard as kb
    from learners.inverse_model import RangeSearchInverseModel

    exp = im.ImitationExperiment(repeat=1, primitives=3, n_target=10, forward_families=["rarx"],
                                 demo_move_s=3.0, demo_press_s=1.5)
    assert exp.proprio_reference == "held" and exp.constrain == "shoulder_yaw"

    def solver_called(*args, **kwargs):
        raise AssertionError("the default imitator asked the simulator's kinematics for a joint target")

    monkeypatch.setattr(im, "demonstrated_joint_reference", solver_called)
    seen = {"eps": []}
    real_command = RangeSearchInverseModel.command

    def command(self, eps, constrained=None):
        seen["eps"].append(np.asarray(eps).size)
        return real_command(self, eps, constrained)

    real_trial = im.imitation_trial

    def trial(*args, **kwargs):
        with monkeypatch.context() as m:
            m.setattr(kb, "fingertip_ik", solver_called)
            m.setattr(kb, "key_targets", solver_called)
            m.setattr(im._FreeJointFit, "fit", solver_called)
            m.setattr(RangeSearchInverseModel, "command", command)
            return real_trial(*args, **kwargs)

    monkeypatch.setattr(im, "imitation_trial", trial)
    res = im.run_imitation_experiment(exp, np.random.default_rng(0), seed=0, data_seed=0)
    assert res.joint_reference is None
    (t,) = res.trials
    assert t.referenced == ["du", "dv", "dp", "dq_shoulder_yaw"]
    assert seen["eps"] and set(seen["eps"]) == {4}
    assert t.algorithm1["threshold"] == 0.6 and t.algorithm1["sigma"] == 0.4
    assert t.algorithm1["explorations"] == t.n_explorations and t.algorithm1["steps"] > 0


def test_each_failed_trial_has_one_cause():
    from agents.imitation import FAILURE_CAUSES, TrialResult

    def trial(played, contact=(None, None)):
        return TrialResult(seed=0, notes_played=played, notes_exploring=[], notes_demonstrated=[64, 67],
                           success=played == [64, 67], success_all_notes=False, empty_searches=0, n_steps=0,
                           n_explorations=0, n_columns_added=0, duration_s=0.0, steps=[], errors={}, events=[],
                           placement=[{"contact": c} for c in contact])

    assert trial([64, 67]).failure_cause is None
    assert trial([64, 65, 67]).failure_cause == FAILURE_CAUSES[0] == "neighbour key sounded"
    assert trial([64], contact=({"k": 1}, {"k": 9})).failure_cause == "key touched, not sounded"
    assert trial([64], contact=({"k": 1}, None)).failure_cause == "no contact"
    assert trial([67, 64]).failure_cause == "wrong order"


def test_a_feasible_start_keeps_home_when_the_held_joint_allows_the_keys_and_moves_the_held_joints_otherwise():
    from agents.imitation import feasible_start, reach_with_held_joints
    from sim.scenes.keyboard import build_keyboard_scene

    scene = build_keyboard_scene(np.random.default_rng(0))
    home = np.asarray(scene.info["home_qpos"])
    q, info = feasible_start(scene, [64, 67], ["shoulder_yaw"])
    assert not info["moved"] and np.array_equal(q, home)
    # pitch and yaw held at home: roll and elbow leave the keys centimetres away; the start moves them
    at_home = reach_with_held_joints(scene, [64, 67], ["shoulder_pitch", "shoulder_yaw"])
    assert min(r["press_mm"] for r in at_home.values()) > 20.0
    q, info = feasible_start(scene, [64, 67], ["shoulder_pitch", "shoulder_yaw"])
    assert info["moved"] and not np.allclose(q[[0, 2]], home[[0, 2]])
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    assert np.all(q >= ranges[:, 0] - 1e-9) and np.all(q <= ranges[:, 1] + 1e-9)
    assert max(r["press_mm"] for r in info["reach"].values()) < 0.3 * min(r["press_mm"] for r in at_home.values())
