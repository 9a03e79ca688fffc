"""The Barrett-style hand model: loads, is stable, and its couplings do what the BH8-280 does."""

import warnings

import mujoco
import numpy as np
import pytest

from models import model_path

HAND_XML = model_path("bhand")


@pytest.fixture(scope="module")
def hand():
    model = mujoco.MjModel.from_xml_path(str(HAND_XML))
    return model


def _qpos(model, data, joint):
    return data.qpos[model.jnt_qposadr[model.joint(joint).id]]


def test_structure_matches_bh8_280(hand):
    m = hand
    assert m.nu == 4
    assert [m.actuator(i).name for i in range(m.nu)] == ["spread", "f1_flex", "f2_flex", "f3_flex"]
    # 3 pads of 3 x 8 taxels and a 24-taxel palm (paper 000, Table 1)
    assert m.nsensor == 4 * 24
    # BH8-280 masses: palm 0.5 kg + 3 x (0.14 + 0.06 + 0.04) kg = 1.22 kg
    assert m.body_subtreemass[m.body("palm").id] == pytest.approx(1.22, abs=1e-9)
    flex_range = m.jnt_range[m.joint("f1_flex").id]
    np.testing.assert_allclose(np.degrees(flex_range), [0.0, 140.0], atol=1e-3)
    np.testing.assert_allclose(np.degrees(m.jnt_range[m.joint("f1_spread").id]), [0.0, 180.0], atol=1e-3)
    assert m.key("home").id == 0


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


@pytest.mark.parametrize("target_deg", [30.0, 90.0, 135.0])
def test_distal_follows_proximal_at_one_third(hand, target_deg):
    m = hand
    d = mujoco.MjData(m)
    d.ctrl[1:] = np.radians(target_deg)
    for _ in range(1500):
        mujoco.mj_step(m, d)
    for f in ("f1", "f2", "f3"):
        prox = _qpos(m, d, f"{f}_flex")
        dist = _qpos(m, d, f"{f}_dist")
        assert prox == pytest.approx(np.radians(target_deg), abs=np.radians(3.0))
        assert dist == pytest.approx(prox / 3.0, abs=np.radians(1.0))


def test_spread_moves_fingers_one_and_two_symmetrically(hand):
    m = hand
    d = mujoco.MjData(m)
    d.ctrl[0] = np.radians(90.0)
    d.ctrl[1:] = np.radians(40.0)
    for _ in range(1500):
        mujoco.mj_step(m, d)
    s1, s2 = _qpos(m, d, "f1_spread"), _qpos(m, d, "f2_spread")
    assert s1 == pytest.approx(np.radians(90.0), abs=np.radians(3.0))
    assert s2 == pytest.approx(s1, abs=np.radians(0.5))
    # mirror symmetry about the palm's x-z plane: fingertips at (x, y, z) and (x, -y, z)
    tip1 = d.xpos[m.body("f1_dist").id]
    tip2 = d.xpos[m.body("f2_dist").id]
    np.testing.assert_allclose(tip1 * [1, -1, 1], tip2, atol=1e-3)
    # at 90 deg spread the two fingers face each other: both flexed toward the palm's x-z plane
    assert tip1[1] < m.body("f1_knuckle").pos[1] and tip2[1] > m.body("f2_knuckle").pos[1]
