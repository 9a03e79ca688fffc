"""A grasp dataset assembled into the learners' cues (agents.cues): frames paired with their images,
cue sets, paper 001's dictionary layout."""

from __future__ import annotations

import numpy as np
import pytest

from agents import cues
from agents.datasets import GraspDataset
from learners import features as F


# -- assembling cues ------------------------------------------------------------------------------
def synthetic_dataset(lengths, labels, objects, individuals, camera=True, name="objects10",
                      config=None) -> GraspDataset:
    rng = np.random.default_rng(5)
    n_ep = len(lengths)
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    n = int(offsets[-1])
    tactile = rng.random((n, 4, 3, 8))
    depth = rng.random((n_ep, 50, 50)).astype(np.float32) if camera else None
    rgb = rng.integers(0, 256, (n_ep, 15, 20, 3), dtype=np.uint8) if camera else None
    t = np.concatenate([np.arange(k) / 250.0 + 10.0 * e for e, k in enumerate(lengths)])
    return GraspDataset(
        name=name,
        config=config or {"hold_s": 4.0, "tactile_rate_hz": 250.0, "individuals": max(individuals) + 1},
        class_names=[f"c{i}" for i in range(max(labels) + 1)],
        object_names=[f"o{i}" for i in range(max(objects) + 1)], phase_names=["hold"],
        tactile=tactile, tactile_true_n=tactile * 2.0, tactile_t_s=t, phase=np.zeros(n, np.int64),
        sequence_ids=np.repeat(np.arange(n_ep), lengths), labels=np.array(labels),
        objects=np.array(objects), individuals=np.array(individuals), seeds=np.arange(n_ep),
        lifted=np.ones(n_ep, bool), episode_offsets=offsets, depth_m=depth, rgb=rgb,
        joint_t_s=[], joint_pos_rad=[], joint_names=[], files=[])


def test_recognition_cues_pairs_each_frame_with_its_episode_images():
    ds = synthetic_dataset([3, 5, 2], labels=[0, 1, 1], objects=[0, 1, 2], individuals=[0, 0, 0])
    X, y, dims, names, seq = cues.recognition_cues(ds, "objects10")
    # paper 000's five kernels: tactile and four of the depth image, no RGB
    assert names == ["tactile", "depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"]
    assert dims == [96, 128, 192, 12, 36] and X.shape == (10, sum(dims))
    assert y.tolist() == [0] * 3 + [1] * 5 + [1] * 2 and seq.tolist() == [0] * 3 + [1] * 5 + [2] * 2
    edges = np.cumsum([0] + dims)
    assert np.array_equal(X[:, :96], ds.tactile.reshape(10, 96))
    frame = 4                                   # second frame of episode 1
    assert np.array_equal(X[frame, edges[1]:edges[2]], F.gradient_orientation_histogram(ds.depth_m[1]))
    coded = F.colour_coded_depth(ds.depth_m[1])
    assert np.array_equal(X[frame, edges[3]:edges[4]], F.hue_histogram(coded))
    assert np.array_equal(X[frame, edges[4]:], F.hue_histogram(coded, regions=(3, 1)))
    # the RGB frame's hue only in the cue set labelled as not paper 000's
    X_rgb, _, dims_rgb, names_rgb, _ = cues.recognition_cues(ds, "objects10_rgb")
    assert names_rgb[3:] == ["rgb_hue", "rgb_hue_3x1"] and "objects10_rgb" in cues.NOT_IN_PAPER_000
    assert np.array_equal(X_rgb[frame, edges[3]:edges[4]], F.hue_histogram(ds.rgb[1]))
    assert not any(n.startswith("rgb") for n in cues.CUE_SETS["objects10"] + cues.CUE_SETS["objects10_hmp"])
    X_true, *_ = cues.recognition_cues(ds, "tactile", truth=True)
    assert np.array_equal(X_true, 2.0 * X[:, :96])

    Xb, yb, dims_b, names_b, _ = cues.recognition_cues(ds, "bottles5")
    assert names_b == ["finger1", "finger2", "finger3"] and dims_b == [24, 24, 24]
    assert np.array_equal(Xb, ds.tactile[:, :3].reshape(10, 72))
    with pytest.raises(ValueError, match="valid cue sets"):
        cues.recognition_cues(ds, "objects11")
    tactile_only = synthetic_dataset([3, 5], labels=[0, 1], objects=[0, 1], individuals=[0, 0], camera=False)
    with pytest.raises(ValueError, match="tactile only"):
        cues.recognition_cues(tactile_only, "objects10")


def test_newest_image_frames_give_each_frame_the_camera_frame_it_is_paired_with():
    from dataclasses import replace

    ds = synthetic_dataset([3, 5, 2], labels=[0, 1, 1], objects=[0, 1, 2], individuals=[0, 0, 0])
    rng = np.random.default_rng(8)
    cam_depth = rng.random((6, 50, 50)).astype(np.float32)
    cam_rgb = rng.integers(0, 256, (6, 15, 20, 3), dtype=np.uint8)
    index = np.array([0, 0, 1, 2, 2, 3, 3, 3, 4, 5])
    with pytest.raises(ValueError, match="camera_frame='newest'"):
        cues.recognition_cues(ds, "objects10", image_frames="newest")
    with pytest.raises(ValueError, match="'episode' or 'newest'"):
        cues.recognition_cues(ds, "objects10", image_frames="last")
    ds = replace(ds, camera_depth_m=cam_depth, camera_rgb=cam_rgb, frame_camera_index=index)
    X, _, dims, _, _ = cues.recognition_cues(ds, "objects10", image_frames="newest")
    edges = np.cumsum([0] + dims)
    for frame, cam in enumerate(index):
        assert np.array_equal(X[frame, edges[1]:edges[2]], F.gradient_orientation_histogram(cam_depth[cam]))
        assert np.array_equal(X[frame, edges[3]:edges[4]], F.hue_histogram(F.colour_coded_depth(cam_depth[cam])))
    assert np.array_equal(X[:, :96], ds.tactile.reshape(10, 96))
    X_episode, *_ = cues.recognition_cues(ds, "objects10")  # the default: the episode's one frame
    assert np.array_equal(X_episode[4, edges[1]:edges[2]], F.gradient_orientation_histogram(ds.depth_m[1]))


def test_recognition_cues_hmp_variant_dims_and_seed():
    ds = synthetic_dataset([6, 6], labels=[0, 1], objects=[0, 1], individuals=[0, 0], camera=False)
    opts = {"n_atoms": 5, "sparsity": 2, "n_iter": 2, "seed": 1}
    X1, _, dims, names, _ = cues.recognition_cues(ds, "bottles5_hmp", hmp=opts)
    X2, *_ = cues.recognition_cues(ds, "bottles5_hmp", hmp=opts)
    assert dims == [15, 15, 15] and names == ["finger1_hmp", "finger2_hmp", "finger3_hmp"]
    assert np.array_equal(X1, X2)
    Xt, _, dims_t, _, _ = cues.recognition_cues(ds, "tactile_hmp", hmp=opts)
    assert dims_t == [4 * 15]


def test_dictionary_arrays_layout():
    # 3 objects x 2 individuals, one 1000-sample hold each (plus one extra sample to be cut)
    objects = [0, 0, 1, 1, 2, 2]
    individuals = [0, 1, 0, 1, 0, 1]
    ds = synthetic_dataset([1001] * 6, labels=[2, 2, 0, 0, 1, 1], objects=objects, individuals=individuals)
    d = cues.dictionary_arrays(ds)
    assert d["pressure"].shape == (3, 2, 1000, 4)
    e = 3                                       # object 1, individual 1
    start = ds.episode_offsets[e]
    assert np.allclose(d["pressure"][1, 1], ds.tactile[start:start + 1000].sum(axis=(2, 3)))
    assert np.array_equal(d["references"][3], d["pressure"][1, 1])
    assert d["reference_object"].tolist() == [0, 0, 1, 1, 2, 2]
    assert d["reference_individual"].tolist() == [0, 1, 0, 1, 0, 1]
    assert d["labels"].tolist() == [2, 0, 1]
    assert np.allclose(d["t_s"], np.arange(1000) / 250.0)
    assert d["depth_grad"].shape == (3, 2, 128)
    assert np.array_equal(d["rgb_hue"][2, 0], F.hue_histogram(ds.rgb[4]))
    taxels = cues.dictionary_arrays(ds, channels="taxels")
    assert taxels["pressure"].shape == (3, 2, 1000, 96) and taxels["channel_names"][0] == "finger1_r0c0"
    with pytest.raises(ValueError, match="individual 1"):
        cues.dictionary_arrays(synthetic_dataset([1000] * 5, labels=[0] * 5, objects=[0, 0, 1, 1, 2],
                                              individuals=[0, 1, 0, 1, 0],
                                              config={"hold_s": 4.0, "tactile_rate_hz": 250.0,
                                                      "individuals": 2}))
    with pytest.raises(ValueError, match="fewer than the 1000"):
        cues.dictionary_arrays(synthetic_dataset([1000, 999], labels=[0, 1], objects=[0, 1], individuals=[0, 0]))
