"""testbed collect: a quick dataset from the CLI, with its success table and a recording of episodes."""

import hashlib
import json

import pytest

from scenarios.cli import main
from sim.recorder import read_recording


def test_collect_quick_bottles_from_the_cli(tmp_path):
    out = tmp_path / "c.json"
    rec = tmp_path / "c.rrd"
    assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / "bottles"), "--json", str(out),
                 "--out", str(rec), "--no-progress"]) == 0
    results = json.loads(out.read_text())
    assert results["complete"] and results["n_episodes"] == 20
    assert set(results["success_by_class"]) == {"empty", "full"}
    assert (tmp_path / "bottles" / "manifest.json").exists()
    log = read_recording(rec)
    starts = log["dataset/episodes"].times_s
    assert len(starts) == 20 and all(b > a for a, b in zip(starts, starts[1:]))  # episodes follow each other
    # collecting again reuses every episode (nothing re-simulated): same manifest
    assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / "bottles"), "--no-record",
                 "--json", str(out), "--no-progress"]) == 0
    assert json.loads(out.read_text())["n_episodes"] == 20


@pytest.mark.slow
def test_collect_with_two_workers_writes_the_same_dataset_as_one(tmp_path):
    def digests(directory):
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(directory.iterdir())}

    for workers in (1, 2):
        assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / f"w{workers}"), "--no-record",
                     "--no-progress", "--workers", str(workers), "--json", str(tmp_path / f"w{workers}.json")]) == 0
    one, two = digests(tmp_path / "w1"), digests(tmp_path / "w2")
    assert len(one) == 20 + 1 and one == two  # every episode file and the manifest
    # a recording needs the episodes in this process
    assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / "rec"), "--workers", "2",
                 "--out", str(tmp_path / "c.rrd"), "--no-progress"]) != 0
