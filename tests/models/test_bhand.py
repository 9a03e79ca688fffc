"""The Barrett-style hand model: loads, is stable, and its kinematics and TorqueSwitch do what the BH8-280 does."""

import warnings

import mujoco
import numpy as np
import pytest

from models import model_path

HAND_XML = model_path("bhand")
FINGERS = ("f1", "f2", "f3")


@pytest.fixture(scope="module")
def hand():
    model = mujoco.MjModel.from_xml_path(str(HAND_XML))
    return model


def _qpos(model, data, joint):
    return data.qpos[model.jnt_qposadr[model.joint(joint).id]]


def _set_fingers(model, data, flex, dist):
    for f in FINGERS:
        data.qpos[model.jnt_qposadr[model.joint(f"{f}_flex").id]] = flex
        data.qpos[model.jnt_qposadr[model.joint(f"{f}_dist").id]] = dist
    mujoco.mj_forward(model, data)


def test_structure_matches_bh8_280(hand):
    m = hand
    assert [m.actuator(i).name for i in range(m.nu)] == [
        "spread", "f1_flex", "f2_flex", "f3_flex", "f1_dist", "f2_dist", "f3_dist"]
    # 3 pads of 3 x 8 taxel caps and a 24-taxel palm (paper 000, Table 1)
    assert sum(1 for g in range(m.ngeom) if "_tax_" in (m.geom(g).name or "")) == 4 * 24
    # BH8-280 masses: palm 0.5 kg + 3 x (0.14 + 0.06 + 0.04) kg = 1.22 kg
    assert m.body_subtreemass[m.body("palm").id] == pytest.approx(1.22, abs=1e-9)
    np.testing.assert_allclose(np.degrees(m.jnt_range[m.joint("f1_flex").id]), [0.0, 140.0], atol=1e-3)
    np.testing.assert_allclose(np.degrees(m.jnt_range[m.joint("f1_dist").id]), [0.0, 48.0], atol=1e-3)
    np.testing.assert_allclose(np.degrees(m.jnt_range[m.joint("f1_spread").id]), [0.0, 180.0], atol=1e-3)
    assert m.key("home").id == 0


def test_spread_axes_25_mm_from_the_palm_centre_with_a_50_mm_link(hand):
    m = hand
    d = mujoco.MjData(m)
    for spread_deg in (0.0, 90.0):
        d.qpos[:] = 0.0
        for f in ("f1", "f2"):
            d.qpos[m.jnt_qposadr[m.joint(f"{f}_spread").id]] = np.radians(spread_deg)
        mujoco.mj_forward(m, d)
        for f, side in (("f1", 1.0), ("f2", -1.0)):
            axis_point = d.xpos[m.body(f"{f}_base").id]
            np.testing.assert_allclose(axis_point, [0.0, side * 0.025, 0.0], atol=1e-9)
            knuckle = d.xpos[m.body(f"{f}_knuckle").id]
            assert np.linalg.norm(knuckle - axis_point) == pytest.approx(0.050, abs=1e-9)
    # at 90 deg the knuckles have swung a quarter circle about their axes, away from each other
    k1 = d.xpos[m.body("f1_knuckle").id]
    np.testing.assert_allclose(k1, [0.0, 0.075, 0.0], atol=1e-9)
    np.testing.assert_allclose(d.xpos[m.body("f3_knuckle").id], [-0.05, 0.0, 0.0], atol=1e-9)


def test_open_finger_lies_flat_and_the_distal_link_is_pre_bent_42_deg(hand):
    m = hand
    d = mujoco.MjData(m)
    _set_fingers(m, d, 0.0, 0.0)
    for f in FINGERS:
        prox_axis = d.xmat[m.body(f"{f}_prox").id].reshape(3, 3)[:, 2]
        dist_axis = d.xmat[m.body(f"{f}_dist").id].reshape(3, 3)[:, 2]
        # the proximal link 2.46 deg above the palm plane (Phi2), the distal 42 deg further (Phi3)
        assert np.degrees(np.arcsin(prox_axis[2])) == pytest.approx(2.46, abs=1e-3)
        assert np.degrees(np.arccos(np.clip(prox_axis @ dist_axis, -1, 1))) == pytest.approx(42.0, abs=1e-3)
    # at 90 deg flexion the proximal link stands on the palm
    _set_fingers(m, d, np.radians(90.0 - 2.46), 0.0)
    assert d.xmat[m.body("f3_prox").id].reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-6)


def test_random_controls_two_seconds_stable(hand):
    m = hand
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1234)
    lo, hi = m.actuator_ctrlrange.T
    n_steps = int(round(2.0 / m.opt.timestep))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k in range(n_steps):
            if k % 100 == 0:  # a new random target every 0.2 s
                d.ctrl[:] = rng.uniform(lo, hi)
            mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert all(d.warning[i].number == 0 for i in range(len(d.warning)))
    # joints stay inside their limits (up to the soft-limit penetration, 0.02 rad)
    assert np.all(d.qpos >= m.jnt_range[:, 0] - 0.02) and np.all(d.qpos <= m.jnt_range[:, 1] + 0.02)


def test_torque_switch_blocked_proximal_stops_distal_keeps_closing(hand):
    """A post blocks finger 3's proximal link at about 60 deg; the motor keeps turning: the proximal
    link stays at the post while the distal link closes on to 1/3 of the motor angle."""
    from agents.grasp import bh8_transmission

    spec = mujoco.MjSpec.from_file(str(HAND_XML))
    spec.option.gravity = [0.0, 0.0, 0.0]
    # a fixed post (r 4 mm, across the finger) touching finger 3's proximal link 40 mm out when the
    # link stands 60 deg above the palm plane (f3 opens toward -x): 42 mm from the flexion axis at 78 deg
    ang, r = np.radians(60.0 + np.degrees(np.arctan2(0.013, 0.040))), np.hypot(0.040, 0.013)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.004, 0.03, 0], contype=1, conaffinity=3,
                            pos=[-0.05 - r * np.cos(ang), 0.0, 0.004 + r * np.sin(ang)],
                            quat=[np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    flex, dist = m.actuator("f3_flex").id, m.actuator("f3_dist").id
    free_hand = mujoco.MjData(hand)
    for motor in np.linspace(0.0, 2.1, 800):
        target_flex, target_dist = (float(v) for v in bh8_transmission(motor))
        d.ctrl[flex], d.ctrl[dist] = target_flex, target_dist
        free_hand.ctrl[hand.actuator("f3_flex").id] = target_flex
        free_hand.ctrl[hand.actuator("f3_dist").id] = target_dist
        for _ in range(2):
            mujoco.mj_step(m, d)
            mujoco.mj_step(hand, free_hand)
    for _ in range(300):
        mujoco.mj_step(m, d)
        mujoco.mj_step(hand, free_hand)
    prox_blocked = _qpos(m, d, "f3_flex")
    # the proximal link stopped at the post, far short of the free finger's 2.1 rad ...
    assert prox_blocked < 1.3 and _qpos(hand, free_hand, "f3_flex") == pytest.approx(2.1, abs=0.05)
    # ... and the distal link still reached 1/3 of the motor angle (it closed after the breakaway)
    assert _qpos(m, d, "f3_dist") == pytest.approx(2.1 / 3.0, abs=0.05)
    assert _qpos(m, d, "f3_dist") > prox_blocked / 3.0 + 0.2
