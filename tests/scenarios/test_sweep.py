"""Seed sweeps on Ray: parsing, the summary table, and one small sweep against runs made alone."""

import json

import pytest

from scenarios.cli import main
from scenarios.sweep import parse_grid, parse_seeds, summarise, without_timings


def test_seeds_and_grid_parse_into_every_combination():
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("0-1,7") == [0, 1, 7]
    for bad in ("3-1", "a", "", "1,1", "-2"):
        with pytest.raises(ValueError, match="--seeds"):
            parse_seeds(bad)
    assert parse_grid(["a=1,2", "b.c=x,0.5"]) == [{"a": 1, "b.c": "x"}, {"a": 1, "b.c": 0.5},
                                                  {"a": 2, "b.c": "x"}, {"a": 2, "b.c": 0.5}]
    assert parse_grid([]) == [{}]
    with pytest.raises(ValueError, match="KEY=V1,V2"):
        parse_grid(["novalue"])


def test_timings_and_printed_tables_are_left_out_of_the_comparison_and_nothing_else():
    a = {"nmse": {"P": 0.1}, "timing": {"fit_s": 1.0}, "summary": {"realtime_factor": 5.0, "n": 3},
         "table": {"title": "5.0x real time"}, "notes": ["took 2 s"], "wall_time_s": 9.0}
    b = {"nmse": {"P": 0.1}, "timing": {"fit_s": 2.0}, "summary": {"realtime_factor": 6.0, "n": 3},
         "table": {"title": "6.0x real time"}, "notes": ["took 3 s"], "wall_time_s": 1.0}
    assert without_timings(a) == without_timings(b) == {"nmse": {"P": 0.1}, "summary": {"n": 3}}
    b["summary"]["n"] = 4
    assert without_timings(a) != without_timings(b)


def test_summary_gives_mean_and_sample_std_per_metric_and_grid_point():
    runs = [{"grid_index": 0, "seed": s, "results": {"x": float(s), "d": {"y": [1.0, 2.0 * s]}, "seed": s}}
            for s in range(3)] + [{"grid_index": 0, "seed": 3, "error": "ValueError: bad"}]
    rows = {r[1]: r[2:] for r in summarise(runs, [{}])["rows"]}
    assert rows["x"] == [1.0, 1.0, 3]  # mean of 0, 1, 2 and its ddof=1 std
    assert rows["d.y.1"] == [2.0, 2.0, 3]
    assert "seed" not in rows


def test_sweep_on_local_ray_equals_each_run_made_alone_and_reports_a_failed_task(tmp_path, capsys):
    out = tmp_path / "sweep.json"
    # the second grid point passes the configuration check but cannot run (shorter than a physics
    # step): its tasks fail, the others must still finish
    code = main(["sweep", "babble", "--seeds", "0-1", "--quick", "--num-cpus", "2", "--no-progress",
                 "--set", "primitive_duration_s=0.5", "--grid", "duration_s=1.0,1e-9", "--json", str(out)])
    assert code == 1
    err = capsys.readouterr().err
    assert "failed: seed 0" in err and "failed: seed 1" in err
    sweep = json.loads(out.read_text())
    assert [f["seed"] for f in sweep["failures"]] == [0, 1]
    ok = [r for r in sweep["runs"] if "results" in r]
    assert [r["seed"] for r in ok] == [0, 1]
    for run in ok:
        alone = tmp_path / f"alone{run['seed']}.json"
        assert main(["babble", "--quick", "--seed", str(run["seed"]), "--no-record", "--no-progress",
                     "--set", "duration_s=1.0", "--set", "primitive_duration_s=0.5", "--json", str(alone)]) == 0
        assert without_timings(run["results"]) == without_timings(json.loads(alone.read_text()))
    assert without_timings(ok[0]["results"]) != without_timings(ok[1]["results"])  # the seeds differ
    metrics = {row[1] for row in sweep["table"]["rows"]}
    assert "summary.force_norm_n.mean" in metrics


def test_the_summary_holds_metrics_only():
    from scenarios.sweep import summarise

    runs = [{"seed": s, "grid": {}, "grid_index": 0,
             "results": {"rmse": 0.1 * (s + 1), "wall_time_s": 3.0 + s, "realtime_factor": 10.0 + s,
                         "notes_asked": [60, 64], "nested": {"accuracy": 0.5, "fit_s": 1.0}}} for s in range(2)]
    metrics = {row[1] for row in summarise(runs, [{}])["rows"]}
    assert metrics == {"rmse", "nested.accuracy"}


def test_a_bad_grid_point_is_refused_before_any_task(monkeypatch, capsys):
    import sys
    import types

    from scenarios.cli import main

    fake = types.ModuleType("ray")
    fake.init = lambda **kw: (_ for _ in ()).throw(AssertionError("ray started before the checks"))
    monkeypatch.setitem(sys.modules, "ray", fake)
    assert main(["sweep", "babble", "--quick", "--seeds", "0-1", "--grid", "duration_s=1,0", "--no-progress"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("testbed: error: ") and "duration_s" in err[0] and "grid point" in err[0]
