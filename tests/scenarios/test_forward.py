"""``testbed forward``: every row of the table in the JSON, RMSE that the stored predictions give back, determinism."""

import json

import numpy as np
import pytest

from agents.sensorimotor import forward_sequences, setpoint_velocity
from scenarios.cli import main

# wall-clock times and the recording's path: the only values two runs of one seed may differ in
_TIMES = ("wall_time_s", "data_s", "learn_s", "learn_ms_per_sample", "recording")


def _run_quick(path, seed=0, out=None):
    record = ["--out", str(out)] if out is not None else ["--no-record"]
    rc = main(["forward", "--quick", "--seed", str(seed), *record, "--no-progress", "--json", str(path)])
    assert rc == 0
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("forward")
    return _run_quick(folder / "f.json", out=folder / "f.rrd"), folder / "f.rrd"


@pytest.fixture(scope="module")
def quick(quick_run):
    return quick_run[0]


def test_json_holds_every_row_with_finite_rmse(quick):
    families = ("esn", "oesgp", "rarx", "lwpr")
    members = [f"{f}-{i}" for f in families for i in range(2)]  # the quick pool: two per family
    expected = members + [f"ens-{f}" for f in families] + ["ens-all"]
    assert quick["rows"] == expected
    assert [r[0] for r in quick["table"]["rows"]] == expected
    printed = [f"ens-{f}-printed" for f in families] + ["ens-all-printed"]
    assert quick["rows_other_eq3"] == printed
    for key in ("rmse_train", "rmse_train_second_half", "rmse_test"):
        assert set(quick[key]) == set(expected + printed)
        assert all(np.isfinite(quick[key][r]) and quick[key][r] > 0 for r in expected + printed), key
    assert sorted(quick["rank_test"].values()) == list(range(1, len(expected) + 1))
    assert quick["heterogeneous_lowest"]["test"] == (quick["rank_test"]["ens-all"] == 1)


def test_rmse_is_recomputed_from_the_stored_predictions(quick):
    y_test = np.vstack([np.asarray(run["x_next"]) for run in quick["test"]["runs"]])
    assert len(y_test) == quick["test"]["n"] > 0
    for row in quick["rows"]:
        pred = np.vstack([np.asarray(p) for p in quick["test"]["predictions_by_row"][row]])
        per_dim = np.sqrt(np.mean((pred - y_test) ** 2, axis=0))
        assert np.mean(per_dim) == pytest.approx(quick["rmse_test"][row], rel=1e-9, abs=1e-12), row
        assert per_dim == pytest.approx(quick["rmse_test_per_dim"][row], rel=1e-9, abs=1e-12)
    # training: the heterogeneous ensemble's online predictions, made before each sample was learned
    y_train, p_train = np.asarray(quick["train"]["x_next"]), np.asarray(quick["train"]["predictions"])
    assert np.mean(np.sqrt(np.mean((p_train - y_train) ** 2, axis=0))) == pytest.approx(
        quick["rmse_train"]["ens-all"], rel=1e-9)


def test_same_seed_gives_the_same_json(quick, tmp_path):
    again = _run_quick(tmp_path / "again.json")
    first = {k: v for k, v in quick.items() if k not in _TIMES}
    assert {k: v for k, v in again.items() if k not in _TIMES} == first


def test_test_runs_play_their_notes_and_carry_velocity_commands(quick):
    (run,) = quick["tests"]["demonstrator"]["runs"]
    assert run["notes_played"] == run["notes"] == [64, 67]
    m = np.asarray(run["m_rad_s"])
    # the demonstrator moves the arm (set-points change) and holds it still at the end
    assert np.abs(m).max() > 0.05 and np.allclose(m[-1], 0.0)


def test_setpoint_velocity_is_the_rate_of_the_held_setpoint():
    t_s = np.arange(6) * 0.2                      # 5 Hz samples
    cmd_t = np.arange(60) * 0.02                  # 50 Hz set-points on a ramp of 0.3 rad/s, then held
    ramp = np.minimum(0.3 * cmd_t, 0.3 * 0.6)
    m = setpoint_velocity(t_s, cmd_t, np.column_stack([ramp, -2 * ramp]))
    # in force just before t_k: the set-point issued at t_k - 0.02 s (the first one before that)
    held = np.minimum(0.3 * np.maximum(t_s - 0.02, 0.0), 0.18)
    assert m[:, 0] == pytest.approx(np.diff(held) / 0.2, abs=1e-12)
    assert m[:, 1] == pytest.approx(-2 * m[:, 0], abs=1e-12)
    assert m[1, 0] == pytest.approx(0.3) and m[-1, 0] == 0.0


def test_forward_sequences_cut_at_missing_values_and_pair_u_with_x_next():
    x = np.arange(12.0).reshape(6, 2)
    x[2, 1] = np.nan
    m = np.ones((6, 1))
    pieces, dropped = forward_sequences(x, m, x + 10)
    assert dropped == 1 and [len(U) for U, _ in pieces] == [2, 3]
    U, Y = pieces[1]
    assert np.array_equal(U, np.hstack([x[3:], m[3:]])) and np.array_equal(Y, x[3:] + 10)


@pytest.mark.parametrize("setting, message", [
    ("test_notes=[[64, 90]]", "test_notes"),
    ("pool.rarx_na=[1]", "rarx_nb has 2 values, expected 1"),
    ("alpha=0.4", "alpha"),
])
def test_bad_settings_are_one_line_errors(setting, message, capsys):
    rc = main(["forward", "--quick", "--no-record", "--no-progress", "--set", setting])
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_recording_holds_the_curves_the_weights_and_the_test_trajectories(quick_run):
    from sim.recorder import read_recording

    res, path = quick_run
    rec = read_recording(path)
    # Fig. 7: one running-RMSE curve per row over the training samples
    assert {f"metrics/rmse/{r}" for r in res["rows"]} <= set(rec)
    index, curve = rec["metrics/rmse/ens-all"].series("samples")
    assert list(index) == list(res["curves"]["samples"])
    assert curve[:, 0] == pytest.approx(res["curves"]["ens-all"])
    # Fig. 8: the family weights of every training step, summing to 1
    weights = rec["learners/ensemble/family_weight"].series("samples")[1]
    assert weights.shape == (res["train"]["n"], 4) and np.allclose(weights.sum(axis=1), 1.0)
    assert weights == pytest.approx(np.asarray(res["weights"]["per_family"]))
    # Fig. 10: executed and predicted trajectories of the imitation trials per modality, as in the JSON
    assert res["test_sets"][0] == "imitation" == res["test"]["set"]
    names = res["x_names"]
    for mod, cols in (("proprio", [0, 1, 2, 3]), ("vision", [4, 5]), ("touch", [6])):
        assert [names[c] for c in cols] == {"proprio": names[:4], "vision": ["u", "v"], "touch": ["p"]}[mod]
        executed = rec[f"metrics/test/imitation/{mod}/executed"].series("samples")[1]
        predicted = rec[f"metrics/test/imitation/{mod}/predicted"].series("samples")[1]
        assert executed == pytest.approx(np.vstack([r["x_next"] for r in res["test"]["runs"]])[:, cols])
        assert predicted == pytest.approx(np.vstack(res["test"]["predictions_by_row"]["ens-all"])[:, cols])
    for name in ("heldout", "demonstrator"):
        executed = rec[f"metrics/test/{name}/vision/executed"].series("samples")[1]
        assert executed == pytest.approx(np.vstack([r["x_next"] for r in res["tests"][name]["runs"]])[:, [4, 5]])


def test_default_and_quick_configs_pass_their_limits():
    from scenarios import forward
    from scenarios.base import _leaves, check_config, merge_config
    from scenarios.limits import LIMITS

    defaults = forward.default_config()
    check_config(defaults, defaults, scenario="forward")
    check_config(merge_config(defaults, forward.quick_config()), defaults, scenario="forward")
    assert set(LIMITS["forward"]) <= {k for k, _ in _leaves(defaults)}


def test_the_pool_predicts_its_lwpr_members_together_as_one_by_one(pool_follows_members):
    from learners.forward_eval import synthetic_arm_sequences
    from learners.forward_pool import build_pool

    settings = {"lwpr_w_gen": [0.1, 0.2, 0.5], "lwpr_init_D": [25.0, 10.0, 50.0]}
    pool = build_pool(4, 2, settings, families=("lwpr", "rarx"), seed=0)
    twin = build_pool(4, 2, settings, families=("lwpr", "rarx"), seed=0)
    assert pool._lwpr_members == [0, 1, 2]  # the batched path is the one under test
    U, Y = synthetic_arm_sequences(8, 20, seed=4)
    pool_follows_members(pool, twin, U, Y)
    assert all(n.sum() > 7 for n in (m.n_fields for m in pool.members[:3]))  # fields were made and predict
    assert np.abs(pool.predict(U[-1])[:3]).min() > 0


def test_the_test_sets_are_the_imitation_trials_held_out_babbling_and_the_demonstrator(quick):
    """Fig. 9b's set first: the robot's own executed steps during imitation (binary touch, its own commands);
    each set's RMSE recomputed from its stored predictions."""
    assert quick["test_sets"] == ["imitation", "heldout", "demonstrator"]
    assert quick["tests"]["demonstrator"]["label"] == "demonstrator (off-distribution)"
    imit = quick["tests"]["imitation"]
    assert imit["n"] > 100  # one trial of 135 reference points, less the steps that Algorithm 1's explorations cut
    p = np.vstack([r["x_next"] for r in imit["runs"]])[:, quick["x_names"].index("p")]
    assert set(np.unique(p)) <= {0.0, 1.0}  # touch as the imitator senses it
    for name, t in quick["tests"].items():
        y = np.vstack([r["x_next"] for r in t["runs"]])
        for row in ("ens-all", "rarx-0"):
            pred = np.vstack(t["predictions_by_row"][row])
            assert np.mean(np.sqrt(np.mean((pred - y) ** 2, axis=0))) == pytest.approx(t["rmse"][row], rel=1e-9), name
    # eq. 3 both ways, both ranks
    assert quick["rows_other_eq3"][-1] == "ens-all-printed"
    assert set(quick["rank_eq3"]) == {"normalised", "printed"}
    assert quick["rank_eq3"]["normalised"]["train"]["ens-all"] == quick["rank_train"]["ens-all"]
    # LWPR's fields printed per model; the instances differ
    fields = quick["lwpr_fields"]
    assert list(fields) == ["lwpr-0", "lwpr-1"] and fields["lwpr-0"] != fields["lwpr-1"]
    assert quick["rmse_train"]["lwpr-0"] != quick["rmse_train"]["lwpr-1"]


def test_executed_transitions_pair_the_state_at_the_command_with_the_state_one_tick_later():
    from agents.executed import executed_transitions

    # x_reached of step k is measured one tick after step k's command; step 3 follows a gap (an exploration)
    steps = [{"t_s": t, "v": [t], "x": [-1.0], "x_reached": [10 * t]} for t in (0.2, 0.4, 0.6, 1.4, 1.6)]
    steps.append({"t_s": 1.8, "v": [1.8], "x": [-1.0], "x_reached": None})
    pieces = executed_transitions(steps, 5.0)
    assert [len(X) for X, _, _ in pieces] == [2, 1]
    X, M, Xn = pieces[0]
    assert X[:, 0] == pytest.approx([2.0, 4.0]) and M[:, 0] == pytest.approx([0.4, 0.6])
    assert Xn[:, 0] == pytest.approx([4.0, 6.0])
    X, M, Xn = pieces[1]
    assert (X[0, 0], M[0, 0], Xn[0, 0]) == pytest.approx((14.0, 1.6, 16.0))


@pytest.mark.slow
def test_steps_with_a_missing_stream_value_are_dropped_and_the_rest_stays_paired(tmp_path):
    path = tmp_path / "gaps.json"
    rc = main(["forward", "--quick", "--no-record", "--no-progress", "--json", str(path),
               "--stream", "vision.dropout_prob=0.2", "--set", "test_sets=[demonstrator]"])
    assert rc == 0
    res = json.loads(path.read_text())
    assert res["train"]["dropped"] > 0 and res["test"]["dropped"] > 0
    runs = res["test"]["runs"]
    assert len(runs) > 1  # the demonstrator run is cut where vision dropped out
    assert [len(r["x_next"]) for r in runs] == [len(p) for p in res["test"]["predictions_by_row"]["ens-all"]]
    assert sum(len(r["x_next"]) for r in runs) == res["test"]["n"]
    assert all(np.isfinite(res["rmse_test"][r]) for r in res["rows"])
