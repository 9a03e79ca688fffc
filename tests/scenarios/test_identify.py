"""Internal-force identification: exactness on the rigid arm, realism options, and the CLI run."""

import json

import numpy as np
import pytest

from agents.identification import collect_identification_data
from learners.linear_id import RecursiveLeastSquares, weighted_least_squares
from scenarios.cli import main
from sim.arm_dynamics import ArmDynamics
from sim.scenes import ARM_JOINTS, build_arm_scene


@pytest.fixture(scope="module")
def rigid():
    data, scene, _ = collect_identification_data("rigid", 400, np.random.default_rng(0))
    dyn = ArmDynamics()
    return data, scene, dyn


def test_regressor_with_true_parameters_reproduces_the_simulated_ft_sensor(rigid):
    data, scene, dyn = rigid
    D = dyn.sensor_regressor_batch(data.q, data.qd, data.qdd)
    np.testing.assert_allclose(D @ dyn.true_parameters(scene.model), data.wrench, atol=1e-8)


def test_wls_recovers_the_base_parameters_from_20_samples_and_rls_converges_to_it(rigid):
    data, scene, dyn = rigid
    base = dyn.base_parameters(np.random.default_rng(1))
    D = base.regressor(dyn.sensor_regressor_batch(data.q, data.qd, data.qdd))
    truth = base.parameters(dyn.true_parameters(scene.model))
    idx = np.random.default_rng(2).choice(len(D), size=20, replace=False)
    fit = weighted_least_squares(D[idx], data.wrench[idx])
    np.testing.assert_allclose(fit.params, truth, rtol=1e-6, atol=1e-9)
    # equal axis weights: on noise-free data the estimated variances are at the floor and the weights huge
    rls = RecursiveLeastSquares(n_regressors=D.shape[2], initial_cov=1e8)
    for i in range(len(D)):
        rls.learn_one(D[i].ravel(), data.wrench[i])
    np.testing.assert_allclose(rls.params, truth, rtol=1e-5, atol=1e-7)


def test_series_elastic_encoders_read_the_motor_side_and_the_cable_loads_the_sensor():
    rng = np.random.default_rng(0)
    sea = build_arm_scene(rng, series_elastic=True)
    assert sea.info["encoder_joints"] == [f"{j}_motor" for j in ARM_JOINTS]
    data, _, _ = collect_identification_data("realistic", 300, np.random.default_rng(0))
    deflection = np.abs(data.q - data.q_true).max(axis=0)
    assert np.all(deflection > 1e-3) and np.all(deflection < 0.1)  # stiff springs: mrad to cents of rad
    plain = build_arm_scene(np.random.default_rng(0))
    cabled = build_arm_scene(np.random.default_rng(0), cable=True)
    import mujoco

    forces = []
    for scene in (plain, cabled):
        d = scene.make_data()
        d.qpos[scene.joint_qpos_indices()] = [-0.8, 0.9, 0.4, 1.2]
        mujoco.mj_forward(scene.model, d)
        forces.append(d.sensor("ft_force").data.copy())
    cable_force = np.linalg.norm(forces[1] - forces[0])
    assert 0.3 < cable_force < 10.0  # a loom pulls with a newton or so, through the sensor


def test_identify_quick_cli_json_holds_every_method_and_input(tmp_path):
    out = tmp_path / "id.json"
    assert main(["identify", "--quick", "--json", str(out), "--out", str(tmp_path / "id.rrd"), "--no-progress",
                 "--set", "detection.n_pushes=6", "--set", "detection.duration_s=20"]) == 0
    results = json.loads(out.read_text())
    for method in ("model_cad", "model_wls", "model_rls", "lssvm", "network"):
        for kind in ("P", "PV", "PVA", "PA"):
            values = results["nmse"][method][kind]
            assert set(values) == {str(n) for n in results["train_sizes"]}
            assert all(v is not None and v >= 0 for v in values.values())
    # the learners improve with data; the identified model on P is already good at 10 samples
    assert results["nmse"]["lssvm"]["P"]["1000"] < 0.2 * results["nmse"]["lssvm"]["P"]["10"]
    assert results["nmse"]["model_wls"]["P"]["10"] < 0.1
    assert set(results["detection"]["methods"]) == {"model_cad", "model_wls", "model_rls", "lssvm", "network"}
    assert results["notes"]


def test_wrench_at_500_hz_and_at_50_hz_give_the_same_q_and_wrench_truth_pairs():
    at_50, _, _ = collect_identification_data("realistic", 150, np.random.default_rng(4))
    at_500, _, _ = collect_identification_data("realistic", 150, np.random.default_rng(4),
                                               stream_overrides=["wrench.rate_hz=500"])
    np.testing.assert_array_equal(at_50.t_s, at_500.t_s)
    np.testing.assert_array_equal(at_50.q, at_500.q)
    np.testing.assert_array_equal(at_50.wrench_true, at_500.wrench_true)
    assert np.ptp(at_50.wrench_true[:, :3], axis=0).max() > 0.5  # the arm moves: pairing by index would differ


SMALL = ["--set", "n_samples=600", "--set", "train_sizes=[10,50,200]", "--set", "inputs=[\"P\",\"PVA\"]",
         "--set", "network.max_train_size=50", "--set", "network.hidden_sizes=[5]", "--set", "network.max_epochs=10",
         "--set", "lssvm.selection_size=100", "--set", "subsampling.sizes=[20]",
         "--set", "detection.duration_s=12", "--set", "detection.n_pushes=3"]


def test_identify_with_two_workers_equals_one_worker_apart_from_timings(tmp_path):
    from scenarios.sweep import without_timings

    out = {}
    for workers in (1, 2):
        out[workers] = tmp_path / f"w{workers}.json"
        assert main(["identify", "--quick", "--no-record", "--no-progress", "--workers", str(workers),
                     "--json", str(out[workers]), *SMALL]) == 0
    one, two = (json.loads(out[w].read_text()) for w in (1, 2))
    assert without_timings(one) == without_timings(two)
    assert one["timing"] != two["timing"]  # (timings are measured anew: only they may differ)


def test_capped_sizes_and_the_detection_run_reuse_the_fits_made_for_the_curves(monkeypatch, tmp_path):
    import scenarios.identify as identify

    calls = []
    fit = identify._fit

    def counting(method, kind, *args):
        calls.append((method, kind))
        return fit(method, kind, *args)

    monkeypatch.setattr(identify, "_fit", counting)
    out = tmp_path / "id.json"
    assert main(["identify", "--quick", "--no-record", "--no-progress", "--json", str(out), *SMALL]) == 0
    results = json.loads(out.read_text())
    # 5 methods x 2 inputs x 3 sizes, less the network at 200 (past its cap of 50); 2 Euclidean and 2
    # random subsets; no refit for detection
    assert len(calls) == 5 * 2 * 3 - 2 + 4
    assert results["fitted_at"] == {"network": 50}
    for kind in ("P", "PVA"):
        assert results["nmse"]["network"][kind]["200"] == results["nmse"]["network"][kind]["50"]
    assert results["table"]["rows"][-1][-1] == 50  # the table says where the capped fit was made
    assert set(results["detection"]["methods"]) == set(identify.METHODS)
