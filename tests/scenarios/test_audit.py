"""testbed audit: the dataset checks catch what they are meant to catch."""

import json

import numpy as np
import pytest

from agents.grasp import PHASES
from scenarios.audit import (
    fingertips_loaded,
    force_overlap,
    hold_fingertip_force,
    leave_instance_out_nn,
    taxel_sum_agreement,
)
from scenarios.cli import main


def _frames(n: int, force_n: float) -> tuple[np.ndarray, np.ndarray]:
    """n frames of 4 pads whose true taxels each sum to ``force_n`` on every pad."""
    taxels = np.zeros((n, 4, 3, 8))
    taxels[:, :, 1, 3] = 0.6 * force_n
    taxels[:, :, 2, 5] = 0.4 * force_n
    return taxels, np.full((n, 4), force_n)


def test_taxel_sums_that_match_the_contact_force_all_agree():
    taxels, link = _frames(10, 3.0)
    out = taxel_sum_agreement(taxels, link, loaded_n=0.5, rel_tol=0.05)
    assert out["loaded_frames"] == 40 and out["within_tol"] == 1.0 and out["double"] == 0.0


def test_a_contact_counted_twice_or_missed_is_reported():
    taxels, link = _frames(10, 3.0)
    taxels[0, 0] *= 2.0            # counted by two taxels
    taxels[1, 2] = 0.0             # seen by none
    taxels[2, 1] *= 1.04           # within 5 %
    out = taxel_sum_agreement(taxels, link, loaded_n=0.5, rel_tol=0.05)
    assert out["within_tol"] == pytest.approx(38 / 40)
    assert out["double"] == pytest.approx(1 / 40) and out["zero"] == pytest.approx(1 / 40)


def test_unloaded_frames_are_not_scored():
    taxels, link = _frames(4, 0.2)  # below the 0.5 N threshold
    taxels[:] = 5.0
    assert taxel_sum_agreement(taxels, link, loaded_n=0.5, rel_tol=0.05)["loaded_frames"] == 0


def test_a_lifted_grasp_with_an_empty_fingertip_is_flagged():
    taxels, _ = _frames(30, 2.0)
    offsets = np.array([0, 10, 20, 30])
    taxels[18:20, 2] = 0.0         # episode 1: finger 3 empty at the end of its window
    taxels[20:30, 0] = 0.0         # episode 2: empty, but it did not lift, so it is not scored
    out = fingertips_loaded(taxels, offsets, np.array([True, True, False]), fingertip_n=0.2, tail_fraction=0.25)
    assert out["lifted"] == 2 and out["all_fingertips_loaded"] == 1 and out["episodes_with_empty_pad"] == [1]
    # one frame without contact at the end is chatter, not an empty pad; every frame is counted apart
    taxels, _ = _frames(40, 2.0)
    taxels[39, 1] = 0.0
    out = fingertips_loaded(taxels, np.array([0, 40]), np.array([True]), fingertip_n=0.2, tail_fraction=0.25)
    assert out["all_fingertips_loaded"] == 1 and out["in_every_frame"] == 0
    # a palm-only empty pad does not count against the fingertips
    taxels, _ = _frames(10, 2.0)
    taxels[:, 3] = 0.0
    assert fingertips_loaded(taxels, np.array([0, 10]), np.array([True]), fingertip_n=0.2,
                             tail_fraction=0.25)["share"] == 1.0


def test_nearest_neighbour_never_takes_a_grasp_of_the_same_instance():
    # each instance has its own signature; instances of a class are far apart, and every instance sits
    # next to an instance of the other class: within-instance matching would score 1, across 0
    labels = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    instances = np.array([0, 0, 1, 1, 2, 2, 3, 3])
    features = np.array([[0.0], [0.0], [10.0], [10.0], [0.5], [0.5], [10.5], [10.5]])
    assert leave_instance_out_nn(features, labels, instances) == 0.0
    # a cue that carries the class across instances scores 1
    features = np.array([[0.0], [0.1], [0.2], [0.3], [5.0], [5.1], [5.2], [5.3]])
    assert leave_instance_out_nn(features, labels, instances) == 1.0


def test_chi2_metric_for_histograms():
    labels = np.array([0, 0, 1, 1])
    instances = np.array([0, 1, 2, 3])
    hist = np.array([[1.0, 0.0, 0.0], [0.9, 0.1, 0.0], [0.0, 0.0, 1.0], [0.0, 0.2, 0.8]])
    assert leave_instance_out_nn(hist, labels, instances, metric="chi2") == 1.0


@pytest.mark.slow
def test_audit_quick_objects10_from_the_cli(tmp_path):
    out = tmp_path / "a.json"
    assert main(["audit", "objects10", "--quick", "--data-dir", str(tmp_path), "--json", str(out), "--no-record",
                 "--no-progress"]) == 0
    results = json.loads(out.read_text())
    assert results["taxel_sums"]["within_tol"] >= 0.99
    assert results["fingertips"]["share"] >= 0.95
    assert results["single_cue_accuracy"]["rgb_hue"] <= 0.5
    # paper 000's five cues each scored alone across instances
    assert {"tactile (mean frame)", "depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"} <= set(
        results["single_cue_accuracy"])
    assert any("(not in paper 000)" in row[0] for row in results["table"]["rows"])


def test_hold_force_of_the_fingertips_only_over_the_hold():
    hold = PHASES.index("hold")
    tactile = np.zeros((6, 4, 3, 8))
    tactile[:, 0, 0, 0] = [1.0, 2.0, 3.0, 5.0, 7.0, 9.0]       # finger 1
    tactile[:, 3] = 100.0                                       # the palm does not count
    phase = np.array([0, hold, hold, hold, 4, 0])
    force = hold_fingertip_force(tactile, phase, np.array([0, 3, 5, 6]))
    assert force[0] == pytest.approx(2.5) and force[1] == pytest.approx(5.0) and np.isnan(force[2])


def test_force_overlap_tells_separated_from_overlapping_classes():
    labels = np.array([0, 0, 0, 1, 1, 1])
    apart = force_overlap(np.array([1.0, 2.0, 3.0, 10.0, 11.0, 12.0]), labels)
    assert apart["inside_other_range"] == 0.0 and apart["best_threshold_accuracy"] == 1.0
    mixed = force_overlap(np.array([1.0, 5.0, 9.0, 4.0, 6.0, 8.0]), labels)
    assert mixed["inside_other_range"] == pytest.approx(4 / 6) and mixed["best_threshold_accuracy"] < 0.9
    # either sign: full bottles squeezed less than empty ones also separate
    assert force_overlap(np.array([10.0, 11.0, 12.0, 1.0, 2.0, 3.0]), labels)["best_threshold_accuracy"] == 1.0


@pytest.mark.slow
def test_audit_quick_bottles5_reports_the_hold_force_overlap(tmp_path):
    out = tmp_path / "a.json"
    assert main(["audit", "bottles5", "--quick", "--data-dir", str(tmp_path), "--json", str(out), "--no-record",
                 "--no-progress"]) == 0
    overlap = json.loads(out.read_text())["hold_force_overlap"]
    # a BH8 at its torque stop: the hold force of empty and full bottles overlaps (measured: 0.9 of the
    # grasps inside the other class's range, one threshold 0.65)
    assert overlap["n"] == 20 and overlap["inside_other_range"] > 0.3 and overlap["best_threshold_accuracy"] < 0.9


def test_one_object_per_class_is_held_out_by_grip_style():
    from types import SimpleNamespace

    from scenarios.audit import held_out_groups

    dictionary = SimpleNamespace(labels=np.array([0, 0, 1, 1]), objects=np.array([0, 0, 1, 1]),
                                 individuals=np.array([0, 1, 0, 1]))
    groups, by = held_out_groups(dictionary)
    assert by == "individual" and groups.tolist() == [0, 1, 0, 1]
    instances = SimpleNamespace(labels=np.array([0, 0, 1, 1]), objects=np.array([0, 1, 2, 3]),
                                individuals=np.zeros(4, int))
    groups, by = held_out_groups(instances)
    assert by == "instance" and groups.tolist() == [0, 1, 2, 3]
