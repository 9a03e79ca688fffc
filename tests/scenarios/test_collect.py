"""testbed collect: a quick dataset from the CLI, with its success table and a recording of episodes."""

import hashlib
import json
from pathlib import Path

import pytest

from agents.datasets import read_manifest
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
def test_tactile_rate_from_the_stream_spec_halves_the_frames(tmp_path):
    """``--stream tactile.rate_hz=12.5`` records half the tactile frames of the default 25 Hz (+-1 per
    episode), into a directory of its own whose manifest records the stream."""
    data = tmp_path / "data"
    base = ["collect", "objects10", "--quick", "--data-dir", str(data), "--no-record", "--no-progress"]
    assert main(base + ["--json", str(tmp_path / "a.json")]) == 0
    assert main(base + ["--stream", "tactile.rate_hz=12.5", "--json", str(tmp_path / "b.json")]) == 0
    a, b = (json.loads((tmp_path / f).read_text()) for f in ("a.json", "b.json"))
    assert a["tactile_rate_hz"] == 25.0 and b["tactile_rate_hz"] == 12.5
    assert Path(a["directory"]) != Path(b["directory"])
    full = read_manifest(a["directory"]).episodes
    half = read_manifest(b["directory"]).episodes
    assert len(full) == len(half) == 20
    for e25, e12 in zip(full, half):
        assert abs(e12["n_tactile_frames"] - e25["n_tactile_frames"] / 2) <= 1, (e25, e12)
    assert read_manifest(b["directory"]).config["streams"]["tactile"]["rate_hz"] == 12.5


@pytest.mark.slow
def test_collect_with_two_workers_writes_the_same_dataset_as_one(tmp_path):
    def digests(directory):
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(directory.iterdir())}

    for workers in (1, 2):
        assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / f"w{workers}"), "--no-record",
                     "--no-progress", "--workers", str(workers), "--json", str(tmp_path / f"w{workers}.json")]) == 0
    one, two = digests(tmp_path / "w1"), digests(tmp_path / "w2")
    assert len(one) == 20 + 1 and one == two  # every episode file and the manifest
    # episodes in other processes are not recorded: the recording holds the per-episode summary
    assert main(["collect", "bottles5", "--quick", "--dir", str(tmp_path / "w2"), "--workers", "2",
                 "--out", str(tmp_path / "c.rrd"), "--no-progress"]) == 0
    log = read_recording(tmp_path / "c.rrd")
    assert len(log["dataset/lifted"].series("samples")[0]) == 20
