"""The sensor-wrench regressor against MuJoCo's F/T sensor and against Pinocchio's RNEA."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim.arm_dynamics import ARM4_XML, ArmDynamics, link_parameters


@pytest.fixture(scope="module")
def dyn() -> ArmDynamics:
    return ArmDynamics()


def _mujoco_wrench(model: mujoco.MjModel, data: mujoco.MjData, q, v, a) -> np.ndarray:
    data.qpos[:], data.qvel[:], data.qacc[:] = q, v, a
    mujoco.mj_inverse(model, data)
    return np.concatenate([data.sensor("ft_force").data, data.sensor("ft_torque").data])


def _no_contact(model: mujoco.MjModel) -> mujoco.MjModel:
    # inverse dynamics of the free arm: self-penetrating random poses must not add contact forces
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model


def _payload_model() -> mujoco.MjModel:
    """arm4 with perturbed link inertias and two welded payloads (one per link after the sensor)."""
    spec = mujoco.MjSpec.from_file(str(ARM4_XML))
    upper = spec.body("upper_arm")
    upper.mass = 0.9
    upper.ipos = [0.004, -0.003, 0.035]
    upper.fullinertia = [5e-4, 4.5e-4, 3e-4, 2e-5, -1e-5, 3e-5]
    forearm = spec.body("forearm")
    forearm.mass = 1.05
    forearm.ipos = [-0.01, 0.004, 0.11]
    # a 0.3 kg box gripped in the hand, rotated so its inertia is not diagonal in the forearm frame
    payload = forearm.add_body(name="payload", pos=[-0.015, 0.03, 0.21],
                               quat=[0.9238795, 0.3826834, 0.0, 0.0])
    payload.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.02, 0.05], mass=0.3)
    # a 0.1 kg cuff on the upper arm, nested two bodies deep
    cuff = upper.add_body(name="cuff_mount", pos=[0.0, 0.03, 0.05])
    cuff.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01], mass=0.02)
    cuff_inner = cuff.add_body(name="cuff", pos=[0.01, 0.0, 0.0], quat=[0.8, 0.0, 0.6, 0.0])
    cuff_inner.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.02, 0.03], mass=0.08)
    return spec.compile()


def test_regressor_times_true_parameters_is_the_mujoco_reading(dyn):
    model = _no_contact(mujoco.MjModel.from_xml_path(str(ARM4_XML)))
    data = mujoco.MjData(model)
    eta = dyn.true_parameters()
    Q, V, A = dyn.sample_states(np.random.default_rng(11), 100, velocity_std_rad_s=2.0,
                                acceleration_std_rad_s2=10.0)
    worst = 0.0
    for q, v, a in zip(Q, V, A):
        x = _mujoco_wrench(model, data, q, v, a)
        worst = max(worst, np.abs(dyn.sensor_regressor(q, v, a) @ eta - x).max())
        np.testing.assert_allclose(dyn.sensor_wrench(q, v, a), x, atol=1e-8)
    assert worst < 1e-8


def test_true_parameters_of_the_nominal_arm(dyn):
    eta = dyn.true_parameters()
    # URDF masses (kg): l_upper_arm, and l_elbow_1 + l_forearm + l_wrist_1 + l_hand
    assert eta[0] == pytest.approx(0.727843) and eta[10] == pytest.approx(0.074 + 0.525 + 0.1 + 0.213)
    # upper_arm's frame is the sensor frame: first moments are m * URDF COM
    np.testing.assert_allclose(eta[1:4], 0.727843 * np.array([-0.000156, -9.87e-05, 0.0298]), atol=1e-15)
    # Izz about the origin = URDF izz + m (cx^2 + cy^2) (Steiner)
    assert eta[9] == pytest.approx(0.00026 + 0.727843 * (0.000156**2 + 9.87e-05**2), rel=1e-9)


def test_payload_and_perturbed_inertias(dyn):
    model = _no_contact(_payload_model())
    data = mujoco.MjData(model)
    eta = dyn.true_parameters(model)
    assert eta[0] == pytest.approx(0.9 + 0.02 + 0.08) and eta[10] == pytest.approx(1.05 + 0.3)
    assert not np.allclose(eta, dyn.true_parameters())
    rng = np.random.default_rng(5)
    Q, V, A = dyn.sample_states(rng, 50, velocity_std_rad_s=2.0, acceleration_std_rad_s2=10.0)
    for q, v, a in zip(Q, V, A):
        x = _mujoco_wrench(model, data, q, v, a)
        np.testing.assert_allclose(dyn.sensor_regressor(q, v, a) @ eta, x, atol=1e-8)
    # the nominal parameters are measurably wrong for this arm (the test can tell them apart)
    assert np.abs(dyn.sensor_regressor(q, v, a) @ dyn.true_parameters() - x).max() > 0.1


def _random_link_parameters(rng: np.random.Generator) -> np.ndarray:
    mass = rng.uniform(0.2, 2.0)
    com = rng.normal(0.0, 0.05, 3)
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    principal = rng.uniform(1e-4, 5e-3, 3)
    principal[2] = min(principal[2], principal[0] + principal[1])  # triangle inequality
    return link_parameters(mass, com, rot @ np.diag(principal) @ rot.T)


def test_regressor_times_random_parameters_is_the_rnea_subtree_wrench(dyn):
    """Set Pinocchio's inertias from a random vector: the yaw joint carries only the upper arm (so
    rnea's f[shoulder_yaw] is the whole sensor subtree), the elbow joint the forearm."""
    rng = np.random.default_rng(21)
    model = pin.buildModelFromMJCF(str(ARM4_XML))
    model.gravity = pin.Motion(dyn.gravity_chest_mps2, np.zeros(3))
    data = model.createData()
    j_yaw, j_elbow = model.getJointId("shoulder_yaw"), model.getJointId("elbow")
    upper_frame = model.frames[model.getFrameId("upper_arm", pin.FrameType.BODY)]
    forearm_frame = model.frames[model.getFrameId("forearm", pin.FrameType.BODY)]
    s_frame = model.frames[model.getFrameId("ft_sensor")]
    for _ in range(20):
        eta = np.concatenate([_random_link_parameters(rng), _random_link_parameters(rng)])
        model.inertias[j_yaw] = upper_frame.placement.act(pin.Inertia.FromDynamicParameters(eta[:10]))
        model.inertias[j_elbow] = forearm_frame.placement.act(pin.Inertia.FromDynamicParameters(eta[10:]))
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        v, a = rng.normal(0.0, 2.0, 4), rng.normal(0.0, 10.0, 4)
        pin.rnea(model, data, q, v, a)
        f_s = s_frame.placement.actInv(data.f[j_yaw])
        expected = np.concatenate([f_s.linear, f_s.angular])
        np.testing.assert_allclose(dyn.sensor_regressor(q, v, a) @ eta, expected,
                                   atol=1e-9 * max(1.0, np.abs(expected).max()))


def test_sensor_wrench_follows_pinocchio_inertias():
    dyn = ArmDynamics()
    q, v, a = np.array([-0.7, 0.4, 0.3, 1.0]), np.array([0.5, -0.2, 0.1, 0.3]), np.zeros(4)
    before = dyn.sensor_wrench(q, v, a)
    j_elbow = dyn.model.getJointId("elbow")
    inertia = dyn.model.inertias[j_elbow]
    dyn.model.inertias[j_elbow] = pin.Inertia(2 * inertia.mass, inertia.lever, 2 * inertia.inertia)
    after = dyn.sensor_wrench(q, v, a)
    eta = dyn.true_parameters()
    eta[10:] *= 2.0  # doubling mass and inertia scales every forearm parameter by 2
    np.testing.assert_allclose(after, dyn.sensor_regressor(q, v, a) @ eta, atol=1e-10)
    assert np.abs(after - before).max() > 1.0


def test_batch_equals_single_calls(dyn):
    Q, V, A = dyn.sample_states(np.random.default_rng(2), 7)
    batch = dyn.sensor_regressor_batch(Q, V, A)
    assert batch.shape == (7, 6, 20)
    for i in range(7):
        np.testing.assert_array_equal(batch[i], dyn.sensor_regressor(Q[i], V[i], A[i]))


def test_base_parameters_reproduce_the_full_regressor(dyn):
    base = dyn.base_parameters(np.random.default_rng(8))
    # elbow-only motion after the sensor leaves 3 parameter combinations unobservable: 17 of 20
    assert base.rank == 17
    assert base.mapping.shape == (17, 20)
    np.testing.assert_array_equal(base.mapping[:, base.columns], np.eye(17))
    rng = np.random.default_rng(9)
    Q, V, A = dyn.sample_states(rng, 30)
    full = dyn.sensor_regressor_batch(Q, V, A)
    reduced = base.regressor(full)
    for _ in range(5):
        eta = rng.normal(size=20)
        np.testing.assert_allclose(reduced @ base.parameters(eta), full @ eta,
                                   atol=1e-9 * np.abs(full @ eta).max())
    # the base columns are independent (well conditioned), the full set is not
    w_base, w_full = reduced.reshape(-1, 17), full.reshape(-1, 20)
    assert np.linalg.cond(w_base) < 1e4
    assert np.linalg.matrix_rank(w_full) == 17
    # the same generator seed gives the same selection
    again = dyn.base_parameters(np.random.default_rng(8))
    np.testing.assert_array_equal(again.columns, base.columns)
    np.testing.assert_array_equal(again.mapping, base.mapping)


def test_mount_orientation_comes_from_the_given_model():
    """A scene that tilts the chest changes gravity in the chest frame, and the wrench with it."""
    spec = mujoco.MjSpec.from_file(str(ARM4_XML))
    spec.body("chest").quat = [1.0, 0.0, 0.0, 0.0]  # chest y axis horizontal instead of up
    tilted = _no_contact(spec.compile())
    dyn_tilted = ArmDynamics(mj_model=tilted)
    np.testing.assert_allclose(dyn_tilted.gravity_chest_mps2, [0.0, 0.0, -9.81], atol=1e-12)
    data = mujoco.MjData(tilted)
    q, v = np.array([-0.3, 0.6, 0.2, 0.9]), np.array([0.1, 0.2, -0.3, 0.4])
    a = np.array([1.0, -2.0, 0.5, 3.0])
    x = _mujoco_wrench(tilted, data, q, v, a)
    np.testing.assert_allclose(dyn_tilted.sensor_regressor(q, v, a) @ dyn_tilted.true_parameters(), x,
                               atol=1e-8)


def test_arm_attached_into_another_model_with_a_prefix():
    """A composed scene: the arm attached with a name prefix at a tilted frame next to a free box."""
    world = mujoco.MjSpec()
    # attach keeps the parent's options: give the scene the arm's 1 kHz implicitfast settings
    world.option.timestep = 0.001
    world.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    box = world.worldbody.add_body(name="box", pos=[1.0, 0.0, 0.1])
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], mass=0.2)
    mount = world.worldbody.add_frame(pos=[0.0, 0.0, 0.8], quat=[0.9659258, 0.0, 0.258819, 0.0])
    world.attach(mujoco.MjSpec.from_file(str(ARM4_XML)), prefix="arm/", frame=mount)
    model = _no_contact(world.compile())
    dyn_attached = ArmDynamics(mj_model=model, prefix="arm/")
    assert dyn_attached.link_names == ("upper_arm", "forearm")
    data = mujoco.MjData(model)
    rng = np.random.default_rng(4)
    adr = [model.jnt_qposadr[model.joint("arm/" + n).id] for n in dyn_attached.joint_names]
    dof = [model.jnt_dofadr[model.joint("arm/" + n).id] for n in dyn_attached.joint_names]
    for q, v, a in zip(*dyn_attached.sample_states(rng, 10)):
        mujoco.mj_resetData(model, data)
        data.qpos[adr], data.qvel[dof], data.qacc[dof] = q, v, a
        mujoco.mj_inverse(model, data)
        x = np.concatenate([data.sensor("arm/ft_force").data, data.sensor("arm/ft_torque").data])
        np.testing.assert_allclose(dyn_attached.sensor_regressor(q, v, a) @ dyn_attached.true_parameters(), x,
                                   atol=1e-8)
    with pytest.raises(ValueError, match=r"joints \['shoulder_pitch'"):
        ArmDynamics(mj_model=model)  # without the prefix the arm's joints are not found


def test_bad_input_is_named(dyn):
    with pytest.raises(ValueError, match="q must have shape"):
        dyn.sensor_regressor(np.zeros(3), np.zeros(4), np.zeros(4))
    with pytest.raises(ValueError, match="v contains NaN"):
        dyn.sensor_wrench(np.zeros(4), np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(4))
    with pytest.raises(ValueError, match="A must have shape"):
        dyn.sensor_regressor_batch(np.zeros((2, 4)), np.zeros((2, 4)), np.zeros((3, 4)))
    with pytest.raises(TypeError, match="Generator"):
        dyn.base_parameters(3)
    with pytest.raises(FileNotFoundError, match="not found"):
        ArmDynamics("no/such/arm.xml")
