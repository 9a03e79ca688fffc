"""testbed match: OEW over the quick grasp dictionary from the CLI."""

import json

import numpy as np
import pytest

from scenarios.cli import main


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("data")


def test_match_quick_cli_writes_tables_and_probabilities(data_dir, tmp_path):
    out = tmp_path / "m.json"
    rc = main(["match", "--quick", "--json", str(out), "--out", str(tmp_path / "m.rrd"), "--no-progress",
               "--data-dir", str(data_dir), "--methods", "OEW,EW,LR", "--prior", "uniform"])
    assert rc == 0
    results = json.loads(out.read_text())["result"]
    assert set(results["methods"]) == {"OEW", "EW", "LR"}
    for r in results["methods"].values():
        assert np.isclose(sum(r["p"]), 1.0)
        assert np.isclose(r["p_true"] + r["p_similar"] + r["p_rest"], 1.0)
    # 1000 samples in rounds of M = 20: 50 rounds of belief for each online method
    assert len(results["belief_over_rounds"]["OEW"]) == 50


def test_a_prior_file_is_used_and_a_bad_one_is_named(data_dir, tmp_path, capsys):
    prior = np.zeros(15)
    prior[3] = 1.0  # a delta prior on the fourth object: OEW must keep it (zero weights stay zero)
    path = tmp_path / "prior.npy"
    np.save(path, prior)
    out = tmp_path / "m.json"
    assert main(["match", "--quick", "--json", str(out), "--no-record", "--no-progress", "--data-dir", str(data_dir),
                 "--methods", "OEW", "--prior", str(path)]) == 0
    p = json.loads(out.read_text())["result"]["methods"]["OEW"]["p"]
    assert p[3] == pytest.approx(1.0)
    np.save(path, np.ones(4))
    assert main(["match", "--quick", "--no-record", "--no-progress", "--data-dir", str(data_dir),
                 "--methods", "OEW", "--prior", str(path)]) == 2
    assert "needs 15 non-negative finite weights" in capsys.readouterr().err
