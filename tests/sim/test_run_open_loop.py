"""The streamed run on the arm: counts, latency, determinism, DSP derivatives, exact accelerations."""

import mujoco
import numpy as np
import pytest

from agents.primitives import MinimumJerkPointToPoint
from sim.run import StreamedRun
from sim.scenes import ARM_JOINTS, build_arm_scene
from sim.scenes.arm import arm_streams
from sim.streams import backward_difference_error_bound


@pytest.fixture(scope="module")
def scene():
    return build_arm_scene(np.random.default_rng(0), actuator_mode="position")


def _moves(scene, seed=0):
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    return MinimumJerkPointToPoint(np.random.default_rng(seed), ranges, move_duration_s=1.5,
                                   q_start=scene.make_data().qpos[scene.joint_qpos_indices()])


def _run(scene, specs, seed=0, duration_s=10.0):
    p2p = _moves(scene)
    runner = StreamedRun(scene, specs, np.random.default_rng(seed), chunk_s=0.37)
    result = runner.run(lambda t: p2p.commands(t, "position"), duration_s)
    runner.close()
    return result


def test_sample_counts_and_latency_over_10_s(scene):
    specs = arm_streams(["wrench.rate_hz=333", "proprio.rate_hz=47.3", "proprio.delay_s=0.004",
                         "depth.rate_hz=3", "vision.rate_hz=2.5"])
    result = _run(scene, specs)
    for name, spec in specs.items():
        stream = result.streams[name]
        assert len(stream) == round(10.0 * spec.rate_hz), name
        np.testing.assert_allclose(stream.t_available_s - stream.t_s, spec.delay_s, atol=1e-12)
    # camera frames are stamped with the physics step they rendered, at most one step after the instant
    depth = result.streams["depth"]
    assert np.all(np.abs(depth.t_s - np.arange(len(depth)) / 3.0) <= scene.model.opt.timestep + 1e-12)


def test_same_seed_same_streams_other_seed_other_noise(scene):
    specs = arm_streams(disabled=("depth", "vision"))
    a, b, c = _run(scene, specs, 1, 2.0), _run(scene, specs, 1, 2.0), _run(scene, specs, 2, 2.0)
    for name in specs:
        np.testing.assert_array_equal(a.streams[name].value, b.streams[name].value)
        np.testing.assert_array_equal(a.streams[name].truth, c.streams[name].truth)  # same physics
    assert not np.array_equal(a.streams["wrench"].value, c.streams["wrench"].value)


def test_true_accelerations_reproduce_the_ft_sensor_through_inverse_dynamics(scene):
    result = _run(scene, arm_streams(disabled=("depth", "vision")), duration_s=1.0)
    model = scene.model
    data = mujoco.MjData(model)
    force_adr = model.sensor("ft_force").adr[0]
    for k in range(0, len(result.t_s), 97):
        data.qpos[:], data.qvel[:], data.qacc[:] = result.qpos[k], result.qvel[k], result.qacc[k]
        mujoco.mj_inverse(model, data)
        np.testing.assert_allclose(data.sensordata[force_adr:force_adr + 6], result.wrench[k], atol=1e-8, rtol=1e-8)


def test_dsp_velocity_matches_the_true_velocity_within_the_window_error(scene):
    specs = arm_streams(["proprio.rate_hz=1000"], disabled=("depth", "vision", "wrench"))
    result = _run(scene, specs, duration_s=3.0)
    proprio = result.streams["proprio"]
    window = specs["proprio"].options["window"]
    dt = scene.model.opt.timestep
    nj = len(ARM_JOINTS)
    qd_true = proprio.truth[:, nj:2 * nj]
    qdd_true = proprio.truth[:, 2 * nj:]
    jerk = np.abs(np.diff(qdd_true, axis=0) / dt).max(axis=0)
    bound = np.array([backward_difference_error_bound(window, dt, np.abs(qdd_true[:, j]).max(), jerk[j],
                                                      quantum=2 * np.pi / 4096) for j in range(nj)])
    err = np.abs(proprio.value[window:, nj:2 * nj] - qd_true[window:]).max(axis=0)
    assert np.all(err <= bound), (err, bound)
    # the filter really lags: a zero-window estimate would be far closer than the bound allows
    assert np.all(err > 0.05 * bound)


def test_unknown_camera_is_named(scene):
    specs = arm_streams(["depth.option.camera=nose_cam"], disabled=("vision", "wrench", "proprio"))
    with pytest.raises(ValueError, match="camera 'nose_cam' not in the scene; cameras: head_cam"):
        _run(scene, specs, duration_s=0.2)
