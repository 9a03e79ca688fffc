"""testbed recognize: every learner on the quick objects10 stream from the CLI."""

import json

import numpy as np
import pytest

from scenarios.cli import main


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    """One quick objects10 dataset for the module's runs (the first run collects it)."""
    return tmp_path_factory.mktemp("recognize-data")


def test_recognize_quick_json_holds_every_learner(tmp_path, data_dir):
    out = tmp_path / "rec.json"
    assert main(["recognize", "objects10", "--quick", "--json", str(out), "--out", str(tmp_path / "rec.rrd"),
                 "--no-progress", "--data-dir", str(data_dir), "--set", "epochs=2"]) == 0
    results = json.loads(out.read_text())
    assert set(results["learners"]) == {"OM-ELM", "OM-2", "OMCL", "OMKC(S,D)", "OS-ELM"}
    assert results["cues"]["dims"] == [96, 128, 192, 12, 36]
    for name, r in results["learners"].items():
        assert len(r["test_accuracy"]) == 2, name
        assert 0.0 <= r["final_aer"] <= 1.0 and 0.0 <= r["final_test_accuracy"] <= 1.0
        curve = r["aer_curve"]
        assert curve["n_samples"][-1] == results["n_train"]
        assert np.isclose(curve["aer"][-1], r["final_aer"])
    # ten classes: chance is 0.1; fused cues must beat it on held-out grasps (of unseen instances
    # whose colour, size and material differ from the training ones; 2 epochs on 2 grasps per class:
    # measured 0.22-0.34)
    assert results["learners"]["OM-ELM"]["final_test_accuracy"] > 0.15
    # OS-ELM runs in blocks, timed as such: its prediction time is inside its update time, and the notes say so
    assert results["learners"]["OS-ELM"]["fused_predict_learn"] and results["learners"]["OS-ELM"]["predict_ms"] == 0
    assert not results["learners"]["OM-ELM"]["fused_predict_learn"]
    assert any("OS-ELM learned in blocks" in n for n in results["notes"])
    weights = results["learners"]["OM-ELM"]["kernel_weights"]
    assert len(weights) == 5 and min(weights) >= 0.0
    # paper 000's five kernels (no RGB), widths from the training stream in the JSON
    assert results["cues"]["names"] == ["tactile", "depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"]
    assert not results["not_in_paper_000"]
    widths = results["kernel_widths"]
    assert [w["kernel"] for w in widths] == ["RBFKernel"] + ["ExpChi2Kernel"] * 4
    assert min(w["gamma"] for w in widths) > 0
    # the paper's frame split beside unseen instances, each with every cue alone
    assert results["primary_split"] == "instance" and set(results["splits"]) == {"frame", "instance"}
    frame, inst = results["splits"]["frame"], results["splits"]["instance"]
    assert frame["test_grasps_seen_in_training"] == frame["n_test_grasps"] > 0
    assert inst["test_instances_seen_in_training"] == 0 and inst["test_grasps_seen_in_training"] == 0
    for split in (frame, inst):
        assert set(split["single_cues"]) == set(results["cues"]["names"])
    columns = results["table"]["columns"]
    assert columns.index("paper_test_acc") == columns.index("frame_test_acc") + 1
    assert any(n.startswith("frame split (paper 000's") and "test grasps also have frames in training" in n
               for n in results["notes"])


def test_splits_hold_out_what_they_name():
    from scenarios.recognize import _split

    seq = np.repeat(np.arange(12), 10)                   # 12 grasps of 10 frames
    instance = seq // 2                                  # 6 instances, 2 grasps each
    y = instance // 3                                    # 2 classes, 3 instances each
    rng = np.random.default_rng(0)
    tr, te = _split("frame", y, seq, instance, 0.65, rng)
    assert len(np.intersect1d(seq[tr], seq[te])) > 0     # frames of one grasp on both sides
    tr, te = _split("grasp", y, seq, instance, 0.65, rng)
    assert len(np.intersect1d(seq[tr], seq[te])) == 0 and len(np.intersect1d(instance[tr], instance[te])) > 0
    tr, te = _split("instance", y, seq, instance, 0.65, rng)
    assert len(np.intersect1d(instance[tr], instance[te])) == 0 and set(y[te]) == {0, 1}
    # a bottle grasped empty and full is one object: held out whole, both labels with it
    bottle = seq // 4                                    # 3 bottles, each 2 grasps empty, 2 full
    fill = (seq // 2) % 2
    tr, te = _split("instance", fill, seq, bottle, 0.65, rng)
    assert len(np.intersect1d(bottle[tr], bottle[te])) == 0 and len(np.unique(bottle[tr])) == 2
    assert set(fill[te]) == {0, 1}


def test_rgb_cue_set_is_labelled_not_in_paper_000(tmp_path, data_dir):
    out = tmp_path / "rec.json"
    assert main(["recognize", "objects10", "--quick", "--json", str(out), "--no-record", "--no-progress",
                 "--data-dir", str(data_dir), "--set", "epochs=1", "--learners", "OM-ELM",
                 "--cues", "objects10_rgb", "--split", "grasp", "--set", "single_cues=false"]) == 0
    results = json.loads(out.read_text())
    assert results["not_in_paper_000"] and results["cues"]["names"][3:] == ["rgb_hue", "rgb_hue_3x1"]
    assert "(not in paper 000)" in results["table"]["title"] and list(results["splits"]) == ["grasp"]
    assert any("not in paper 000" in n for n in results["notes"])
