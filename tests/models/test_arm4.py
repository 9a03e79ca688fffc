"""The arm4 MJCF against hand-computed statics, Pinocchio's RNEA and the iCub URDF it was built from."""

from __future__ import annotations

import importlib.metadata
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from models import model_path

ARM4 = model_path("arm4")
SCENE = model_path("arm4", "scene.xml")


def _icub_urdf() -> Path:
    """icub.urdf from the installed example-robot-data distribution (data only, no Python module)."""
    dist = importlib.metadata.distribution("example-robot-data")
    found = [f for f in dist.files or () if str(f).endswith("icub_description/robots/icub.urdf")]
    if not found:
        raise FileNotFoundError("icub.urdf not found in the example-robot-data distribution")
    return Path(dist.locate_file(found[0]))


URDF = _icub_urdf()
JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")
URDF_JOINTS = ("l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow")
GRAVITY_MPS2 = 9.81  # MuJoCo's default |opt.gravity|, which arm4.xml keeps


def _random_q(model: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    return rng.uniform(lo, hi)


def _subtree(model: mujoco.MjModel, root: int) -> list[int]:
    out = []
    for b in range(model.nbody):
        a = b
        while a > root:
            a = model.body_parentid[a]
        if a == root:
            out.append(b)
    return out


def _sensor(data: mujoco.MjData) -> np.ndarray:
    return np.concatenate([data.sensor("ft_force").data, data.sensor("ft_torque").data])


@pytest.fixture(scope="module")
def arm():
    model = mujoco.MjModel.from_xml_path(str(ARM4))
    return model


@pytest.mark.parametrize("path", [ARM4, SCENE], ids=["arm4", "scene"])
def test_compiles_without_warnings(path):
    # compiler warnings reach Python as warnings (XML loader) or through mju_user_warning (C side)
    c_warnings: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(c_warnings.append)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mujoco.MjModel.from_xml_path(str(path))
            mujoco.MjSpec.from_file(str(path)).compile()
    finally:
        mujoco.set_mju_user_warning(previous)
    assert not caught and not c_warnings, [str(w.message) for w in caught] + c_warnings


def test_compiles_with_expected_structure(arm):
    assert arm.nq == 4 and arm.nu == 4
    assert tuple(arm.joint(i).name for i in range(arm.njnt)) == JOINTS
    assert tuple(arm.actuator(i).name for i in range(arm.nu)) == JOINTS
    upper_arm = arm.body("upper_arm")
    assert upper_arm.jntnum[0] == 0, "upper_arm must be welded below the sensor"
    assert arm.site("ft_sensor").bodyid[0] == upper_arm.id
    # ctrlrange = joint range, forcerange = URDF effort limits (N m)
    np.testing.assert_array_equal(arm.actuator_ctrlrange, arm.jnt_range)
    np.testing.assert_array_equal(arm.actuator_forcerange[:, 1], [84.0, 84.0, 34.0, 20.0])
    assert arm.opt.timestep == 0.001
    hand_geoms = [arm.geom(i).name for i in range(arm.ngeom) if arm.geom(i).name.startswith("hand")]
    assert hand_geoms and all(arm.geom(g).bodyid[0] == arm.body("forearm").id for g in hand_geoms)


def test_home_keyframe_inside_limits_and_clear_of_torso():
    model = mujoco.MjModel.from_xml_path(str(SCENE))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    q = data.qpos.copy()
    assert np.all(q > model.jnt_range[:, 0]) and np.all(q < model.jnt_range[:, 1])
    np.testing.assert_array_equal(data.ctrl, q)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    # the arm hangs: hand below the shoulder, at the left side (+y) of the torso
    hand, shoulder = data.site("hand").xpos, data.body("shoulder_1").xpos
    assert hand[2] < shoulder[2] - 0.25 and hand[1] > 0.08


def test_head_cam_sees_the_hand_in_front():
    model = mujoco.MjModel.from_xml_path(str(SCENE))
    data = mujoco.MjData(model)
    data.qpos[:] = [-0.5, 0.2, 0.0, 0.8]  # hand reaching forward into the workspace
    mujoco.mj_forward(model, data)
    cam = model.camera("head_cam")
    pos, rot = data.cam_xpos[cam.id], data.cam_xmat[cam.id].reshape(3, 3)
    p_cam = rot.T @ (data.site("hand").xpos - pos)
    assert p_cam[2] < 0, "hand must be in front of the camera (cameras look along -z)"
    half_fovy = np.deg2rad(model.cam_fovy[cam.id]) / 2
    assert abs(p_cam[1] / -p_cam[2]) < np.tan(half_fovy)
    assert 0.75 < data.cam_xpos[cam.id][2] < 1.0  # iCub eye height (m)


@pytest.mark.parametrize("path", [ARM4, SCENE], ids=["arm4", "scene"])
def test_two_seconds_of_random_controls_without_warnings(path):
    arm = mujoco.MjModel.from_xml_path(str(path))
    rng = np.random.default_rng(1234)
    data = mujoco.MjData(arm)
    mujoco.mj_resetDataKeyframe(arm, data, arm.key("home").id)
    lo, hi = arm.actuator_ctrlrange[:, 0], arm.actuator_ctrlrange[:, 1]
    n_steps = round(2.0 / arm.opt.timestep)
    hold_steps = 200  # a new random target every 0.2 s
    for step in range(n_steps):
        if step % hold_steps == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(arm, data)
    assert all(data.warning[i].number == 0 for i in range(len(data.warning))), \
        [mujoco.mjtWarning(i).name for i in range(len(data.warning)) if data.warning[i].number]
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.all(np.isfinite(data.sensordata))
    # the servos follow: after 0.2 s at the last target every joint is within 0.1 rad of it
    np.testing.assert_allclose(data.qpos, data.ctrl, atol=0.1)


def test_static_wrench_is_the_weight_after_the_sensor(arm):
    rng = np.random.default_rng(7)
    data = mujoco.MjData(arm)
    upper_arm = arm.body("upper_arm").id
    bodies = _subtree(arm, upper_arm)
    assert {arm.body(b).name for b in bodies} == {"upper_arm", "forearm"}
    site = arm.site("ft_sensor").id
    for _ in range(20):
        data.qpos[:] = _random_q(arm, rng)
        data.qvel[:] = 0.0
        data.qacc[:] = 0.0
        mujoco.mj_inverse(arm, data)
        mass = sum(arm.body_mass[b] for b in bodies)
        com = sum(arm.body_mass[b] * data.xipos[b] for b in bodies) / mass
        # the parent holds the subtree up: force +m g up, torque balancing the weight's moment
        weight = np.array([0.0, 0.0, -mass * GRAVITY_MPS2])
        f_world = -weight
        tau_world = -np.cross(com - data.site_xpos[site], weight)
        r_site = data.site_xmat[site].reshape(3, 3)
        expected = np.concatenate([r_site.T @ f_world, r_site.T @ tau_world])
        np.testing.assert_allclose(_sensor(data), expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
    assert mass == pytest.approx(0.727843 + 0.912)  # URDF l_upper_arm + lumped forearm and hand (kg)


def _pinocchio_sensor_wrench(model: pin.Model, data: pin.Data, q, v, a) -> np.ndarray:
    """Sensor wrench by plain RNEA: joint shoulder_yaw's subtree force with shoulder_3's own inertia
    removed (Pinocchio merged the welded upper_arm into that joint), moved to the sensor frame."""
    sensor = model.getFrameId("ft_sensor")
    j_yaw = model.getJointId("shoulder_yaw")
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    pin.rnea(model, data, q, v, a)
    j_m_s = model.frames[sensor].placement
    return np.concatenate([(f := j_m_s.actInv(data.f[j_yaw])).linear, f.angular])


def _pinocchio_model_for_sensor() -> pin.Model:
    model = pin.buildModelFromMJCF(str(ARM4))
    mj = mujoco.MjModel.from_xml_path(str(ARM4))
    mj_data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, mj_data)
    # Pinocchio's MJCF root is the chest frame itself: gravity in chest coordinates
    r_chest = mj_data.xmat[mj.body("chest").id].reshape(3, 3)
    model.gravity = pin.Motion(r_chest.T @ mj.opt.gravity, np.zeros(3))
    fixed = model.frames[model.getFrameId("upper_arm_fixed")]
    j_yaw = model.getJointId("shoulder_yaw")
    assert fixed.parentJoint == j_yaw
    # keep only the upper arm on the yaw joint: then rnea's f[yaw] is exactly the sensor's subtree
    model.inertias[j_yaw] = fixed.placement.act(fixed.inertia)
    return model


def test_pinocchio_from_same_file_gives_mujoco_sensor_wrench(arm):
    model = _pinocchio_model_for_sensor()
    data = model.createData()
    mj = mujoco.MjModel.from_xml_path(str(ARM4))
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    mj_data = mujoco.MjData(mj)
    rng = np.random.default_rng(99)
    worst = 0.0
    for _ in range(100):
        q = _random_q(mj, rng)
        v = rng.normal(0.0, 2.0, 4)
        a = rng.normal(0.0, 10.0, 4)
        mj_data.qpos[:], mj_data.qvel[:], mj_data.qacc[:] = q, v, a
        mujoco.mj_inverse(mj, mj_data)
        worst = max(worst, np.abs(_pinocchio_sensor_wrench(model, data, q, v, a) - _sensor(mj_data)).max())
    assert worst < 1e-8


def _urdf_reduced_arm() -> pin.Model:
    full = pin.buildModelFromUrdf(str(URDF))
    keep = {full.getJointId(n) for n in URDF_JOINTS}
    lock = [j for j in range(1, full.njoints) if j not in keep]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


def _relative(model: pin.Model, data: pin.Data, frame: str, base: str) -> pin.SE3:
    return data.oMf[model.getFrameId(base)].actInv(data.oMf[model.getFrameId(frame)])


def test_kinematics_match_the_urdf():
    urdf = _urdf_reduced_arm()
    assert tuple(urdf.names[1:]) == URDF_JOINTS
    mjcf = pin.buildModelFromMJCF(str(ARM4))
    du, dm = urdf.createData(), mjcf.createData()
    np.testing.assert_allclose(mjcf.lowerPositionLimit, urdf.lowerPositionLimit, atol=1e-12)
    np.testing.assert_allclose(mjcf.upperPositionLimit, urdf.upperPositionLimit, atol=1e-12)
    mj = mujoco.MjModel.from_xml_path(str(ARM4))
    mj_data = mujoco.MjData(mj)
    rng = np.random.default_rng(3)
    pairs = (("ft_sensor", "l_upper_arm"), ("forearm", "l_elbow_1"), ("hand", "l_gripper"))
    for _ in range(20):
        q = rng.uniform(urdf.lowerPositionLimit, urdf.upperPositionLimit)
        pin.framesForwardKinematics(urdf, du, q)
        pin.framesForwardKinematics(mjcf, dm, q)
        mj_data.qpos[:] = q
        mujoco.mj_kinematics(mj, mj_data)
        chest_p, chest_r = mj_data.xpos[mj.body("chest").id], mj_data.xmat[mj.body("chest").id].reshape(3, 3)
        for ours, theirs in pairs:
            ref = _relative(urdf, du, theirs, "chest")
            got = _relative(mjcf, dm, ours, "chest")
            np.testing.assert_allclose(got.translation, ref.translation, atol=1e-6)
            np.testing.assert_allclose(got.rotation, ref.rotation, atol=1e-6)
            # and MuJoCo's own frames agree with the URDF too
            if ours == "forearm":
                p, r = mj_data.xpos[mj.body(ours).id], mj_data.xmat[mj.body(ours).id].reshape(3, 3)
            else:
                p, r = mj_data.site_xpos[mj.site(ours).id], mj_data.site_xmat[mj.site(ours).id].reshape(3, 3)
            np.testing.assert_allclose(chest_r.T @ (p - chest_p), ref.translation, atol=1e-6)
            np.testing.assert_allclose(chest_r.T @ r, ref.rotation, atol=1e-6)


def test_inertias_match_the_urdf_links():
    """Each joint's rigid inertia (Pinocchio merges welded links) equals the URDF's with the wrist
    locked at zero: shoulder_yaw = l_shoulder_3 + l_upper_arm, elbow = l_elbow_1 + l_forearm + l_wrist_1
    + l_hand."""
    urdf = _urdf_reduced_arm()
    mjcf = pin.buildModelFromMJCF(str(ARM4))
    for j in range(1, 5):
        iu, im = urdf.inertias[j], mjcf.inertias[j]
        assert im.mass == pytest.approx(iu.mass, rel=1e-12)
        np.testing.assert_allclose(im.lever, iu.lever, atol=1e-12)
        np.testing.assert_allclose(im.inertia, iu.inertia, atol=1e-12)
    urdf_link_masses_kg = (0.189, 0.179, 0.156157, 0.727843, 0.074, 0.525, 0.1, 0.213)
    assert sum(urdf.inertias[j].mass for j in range(1, 5)) == pytest.approx(sum(urdf_link_masses_kg))
