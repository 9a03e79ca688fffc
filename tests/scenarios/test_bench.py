"""testbed bench: both benchmarks run and report ratios against baselines measured in the same run."""

import json

from scenarios.bench.recognize import OSELM_TIMED_SAMPLES, run_bench
from scenarios.cli import main


def test_bench_sim_reports_ratios_for_every_scene(tmp_path):
    out = tmp_path / "s.json"
    assert main(["bench", "sim", "--quick", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert {r["scene"] for r in rows} == {"arm", "grasp"}
    for scene, name in (("arm", "raw mj_step"), ("grasp", "mj_step replaying the episode's contacts")):
        baseline = [r for r in rows if r["scene"] == scene and r["run"].startswith(name)]
        assert len(baseline) == 1 and baseline[0]["ratio_to_baseline"] == 1.0
    grasp = {r["run"]: r for r in rows if r["scene"] == "grasp"}
    # stepping the episode's own contacts costs more per step than stepping a hand that touches nothing
    assert grasp["mj_step, random commands, no contact"]["ratio_to_baseline"] > 1.0
    for r in rows:
        # a ratio is the baseline's time over this run's time, for the same number of steps
        assert abs(r["ratio_to_baseline"] - r.get("baseline_s", r["seconds"]) / r["seconds"]) < 1e-9 or \
            r["scene"] == "grasp"
    cam = next(r for r in rows if r["run"].startswith("testbed run, depth"))
    base = next(r for r in rows if r["run"].startswith("raw rollout + bare renders"))
    assert cam["baseline_s"] == base["seconds"]
    # the same ratios by the process's CPU time, against the same baselines
    assert cam["baseline_cpu_s"] == base["cpu_s"]
    for r in rows:
        if r["scene"] == "arm":
            assert abs(r["cpu_ratio_to_baseline"] - r["baseline_cpu_s"] / r["cpu_s"]) < 1e-9


def test_bench_learners_covers_every_learner(tmp_path):
    out = tmp_path / "l.json"
    assert main(["bench", "learners", "--quick", "--json", str(out)]) == 0
    parts = json.loads(out.read_text())["parts"]
    assert set(parts["bench_recognize"]["per_learner"]) == {"OM-ELM", "OM-2", "OMCL", "OMKC(S,D)", "OS-ELM"}
    train = parts["bench_recognize"]["train_ms_per_sample"]
    # Table 2's protocol: every multi-kernel learner (not OS-ELM) trained over several epochs, clean and noisy
    assert train["epochs"] == 5 and set(train["clean"]) == set(train["noisy"]) == {"OM-ELM", "OM-2", "OMCL",
                                                                                    "OMKC(S,D)"}
    assert all(v > 0 for v in [*train["clean"].values(), *train["noisy"].values()])
    timing = parts["bench_oew"]["timing"]
    assert [t["n_objects"] for t in timing][0] == 15
    assert all(t["oew_round_s"] > 0 for t in timing)


def test_bench_recognize_times_oselm_in_blocks_beside_the_one_sample_loop():
    # more frames than OS-ELM is timed on: both runs time the same prefix and extrapolate
    out = run_bench(n_samples=OSELM_TIMED_SAMPLES + 100, quick=True, learners=["OS-ELM"], label_noise=0.0, epochs=0)
    assert set(out["per_learner"]) == {"OS-ELM"}  # the reference is reported in its own table only
    row = out["per_learner"]["OS-ELM"]
    assert row["fused_predict_learn"] and row["predict_ms"] == 0.0 and row["n_samples"] == OSELM_TIMED_SAMPLES
    (table_row,) = out["oselm_before_after"]["rows"]
    assert table_row[0] == OSELM_TIMED_SAMPLES and table_row[-1] is True  # the loop's predictions, frame by frame
    assert any("learn_predict_many" in note for note in out["notes"])
