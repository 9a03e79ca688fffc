"""testbed reproduce: verdicts computed from their criteria, options beside the paper's protocol, the
cache that lets a killed run resume, and a quick subset run end to end."""

from __future__ import annotations

import json

import pytest

from scenarios import reproduce
from scenarios.cli import main
from scenarios.papers import PAPERS, REFERENCES
from scenarios.reproduce import CLAIMS, RUNS, _row, run_scorecard, write_report


def _claim(key: str):
    return next(c for c in CLAIMS if c.key == key)


def test_every_claim_cites_a_reference_and_reads_known_runs():
    for claim in CLAIMS:
        assert claim.reference in REFERENCES, claim.key
        assert set(claim.runs) <= set(RUNS), claim.key
        if claim.alternative is not None:
            assert set(claim.alternative[1]) <= set(RUNS), claim.key
    assert {c.paper for c in CLAIMS} == set(PAPERS)


def test_the_verdict_follows_the_simulated_figure():
    claim = _claim("002.fig9_train")
    first = {("forward", 0): {"rank_train": {"ens-all": 1}}, ("forward", 1): {"rank_train": {"ens-all": 1}}}
    assert _row(claim, first, [0, 1])["verdict"] == "reproduced"
    # one seed's ensemble ranks second: the same row, now computed as not reproduced
    second = {**first, ("forward", 1): {"rank_train": {"ens-all": 2}}}
    row = _row(claim, second, [0, 1])
    assert row["verdict"] == "not reproduced"
    assert row["mean"] == pytest.approx(1.5) and row["values"] == [1.0, 2.0]


def test_a_claim_that_holds_only_with_an_option_says_so():
    claim = _claim("002.imitation_successes")
    runs = {("imitate", 0): {"summary": {"successes": 11, "trials": 50}},
            ("imitate_oracle", 0): {"summary": {"successes": 50, "trials": 50}}}
    row = _row(claim, runs, [0])
    assert row["verdict"].startswith("reproduced only under option proprio_reference=oracle-ik")
    assert row["mean"] == pytest.approx(0.22) and row["option"]["mean"] == pytest.approx(1.0)
    runs[("imitate_oracle", 0)] = {"summary": {"successes": 20, "trials": 50}}
    assert _row(claim, runs, [0])["verdict"] == "not reproduced"


def test_the_papers_figures_are_typed_in_one_place():
    # the scorecard's paper column is the cited reference, not a figure of its own
    claim = _claim("001.book")
    row = _row(claim, {("match_book", 0): {"result": {"methods": {"OEW": {"p_true": 0.99}}}}}, [0])
    assert row["paper_figure"] == REFERENCES["001.book"].cite() == "0.9834, paper 001 Table I"


def test_quick_subset_runs_reports_and_resumes_from_its_cache(tmp_path):
    card = run_scorecard(tmp_path, papers=["003"], seeds=[0], quick=True, workers=1)
    assert card["tasks_run"] == 1 and card["tasks_cached"] == 0
    assert len(card["rows"]) == len([c for c in CLAIMS if c.paper == "003"])
    assert all(r["verdict"] in ("reproduced", "not reproduced") for r in card["rows"])
    report = write_report(card, tmp_path)
    text = report.read_text()
    assert "| 003 |" in text and (tmp_path / "paper003.png").exists()
    assert json.loads((tmp_path / "scorecard.json").read_text())["rows"][0]["key"] == card["rows"][0]["key"]
    assert (tmp_path / "recordings" / "identify-seed0.rrd").exists()
    # run again: nothing is run, the same scorecard comes back
    again = run_scorecard(tmp_path, papers=["003"], seeds=[0], quick=True, workers=1)
    assert again["tasks_run"] == 0 and again["tasks_cached"] == 1
    assert [r["values"] for r in again["rows"]] == [r["values"] for r in card["rows"]]


def test_a_changed_testbed_does_not_reuse_the_cache(tmp_path, monkeypatch):
    run_scorecard(tmp_path, papers=["003"], seeds=[0], quick=True, workers=1)
    monkeypatch.setattr(reproduce, "source_digest", lambda: "another-testbed")
    assert run_scorecard(tmp_path, papers=["003"], seeds=[0], quick=True, workers=1)["tasks_run"] == 1


@pytest.mark.parametrize("args,message", [
    (["--papers", "004"], "valid papers are 000, 001, 002, 003"),
    (["--papers", ""], "valid papers"),
    (["--workers", "0"], "--workers 0"),
    (["--workers", "2", "--address", "ray://x:1"], "not both"),
    (["--seeds", "x"], "seeds"),
])
def test_bad_arguments_are_one_line_before_any_work(args, message, tmp_path, capsys):
    rc = main(["reproduce", "--quick", "--out", str(tmp_path / "out")] + args)
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("testbed: error:") and message in err
    assert not (tmp_path / "out" / "cache").exists()
