"""A grasp dataset assembled into what the learners read: per-frame cue samples and paper 001's dictionary.

:func:`recognition_cues` assembles per-frame samples for the multi-kernel learners (paper 000): each
tactile frame with the image descriptors of its own episode, for the cue sets of :data:`CUE_SETS`.
:func:`dictionary_arrays` gives paper 001's dictionary of stable-grasp pressure time series. The
descriptors themselves are :mod:`learners.features` (arrays in, arrays out).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from agents.datasets import PADS
from learners.features import PAD_SHAPE, HMPTactileEncoder, image_cues, pad_cues, pad_pressure, raw_taxels

__all__ = ["CUE_SETS", "NOT_IN_PAPER_000", "uses_images", "recognition_cues", "dictionary_arrays"]


#: cue sets of :func:`recognition_cues`: name -> ordered cue names
CUE_SETS: dict[str, tuple[str, ...]] = {
    # paper 000, BDH-KDC-10: tactile + SIFT and hue histograms of the (colour-coded) depth image, whole
    # frame and 3 x 1 (5 kernels)
    "objects10": ("tactile", "depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"),
    "objects10_hmp": ("tactile_hmp", "depth_grad", "depth_grad_3x1", "depth_hue", "depth_hue_3x1"),
    # not in paper 000: the depth SIFT-like cues with hue histograms of the RGB frame instead
    "objects10_rgb": ("tactile", "depth_grad", "depth_grad_3x1", "rgb_hue", "rgb_hue_3x1"),
    # paper 000, BDH-5: fingers coded separately (3 kernels)
    "bottles5": ("finger1", "finger2", "finger3"),
    "bottles5_hmp": ("finger1_hmp", "finger2_hmp", "finger3_hmp"),
    "tactile": ("tactile",),
    "tactile_hmp": ("tactile_hmp",),
}

#: cue sets with a cue paper 000 does not have (labelled so in every output)
NOT_IN_PAPER_000 = frozenset({"objects10_rgb"})



# -- assembling cues from a dataset ---------------------------------------------------------------
def uses_images(cue_names: Sequence[str]) -> bool:
    """Whether any of the cues is an image cue of :func:`image_cues` (depth or RGB)."""
    return any(c.startswith(("depth_", "rgb_")) for c in cue_names)



def _tactile_cue(name: str, tactile: np.ndarray, hmp: dict[str, Any]) -> np.ndarray:
    if name == "tactile":
        return raw_taxels(tactile)
    if name in ("finger1", "finger2", "finger3"):
        return pad_cues(tactile, (PADS.index(name),))[0]
    if name == "tactile_hmp":
        # one dictionary for all pads, each pad encoded and the four encodings concatenated
        pads = tactile.reshape(-1, *PAD_SHAPE)
        encoder = HMPTactileEncoder(**hmp).fit(pads)
        return encoder.transform(pads).reshape(tactile.shape[0], -1)
    if name.endswith("_hmp"):
        pad = tactile[:, PADS.index(name[:-4])]
        return HMPTactileEncoder(**hmp).fit(pad).transform(pad)
    raise ValueError(f"unknown tactile cue {name!r}")



def recognition_cues(dataset: Any, name: str | None = None, *, truth: bool = False,
                     hmp: dict[str, Any] | None = None, image_frames: str = "episode"
                     ) -> tuple[np.ndarray, np.ndarray, list[int], list[str], np.ndarray]:
    """Per-frame samples for the multi-kernel learners from a loaded ``agents.datasets.GraspDataset``.

    ``name`` is a key of :data:`CUE_SETS` (default: the dataset's name). Every tactile frame is one
    sample. Its image cues are, with ``image_frames="episode"``, those of its episode's one camera
    frame (the same for every frame of a grasp), or with ``"newest"`` those of the newest camera frame
    taken by then (the dataset loaded with ``camera_frame="newest"``): a robot sensing online sees the
    hand close around the object, where one frozen picture per grasp is a cue that never changes
    within a grasp and is learned perfectly on the training stream whatever it says about new grasps. HMP
    dictionaries are learned, unsupervised and seeded (``hmp`` options of :class:`HMPTactileEncoder`),
    on all frames of the dataset, as paper 000 pre-computes its features. ``truth`` uses the true
    taxel forces instead of the corrupted readings (for evaluating the corruption only).

    Returns ``X`` (n_frames, sum(cue_dims)) with the cues side by side in ``cue_names`` order,
    ``y`` (n_frames,) labels, ``cue_dims``, ``cue_names`` and ``sequence_ids`` (n_frames,) episodes.
    """
    name = dataset.name if name is None else name
    if name not in CUE_SETS:
        raise ValueError(f"unknown cue set {name!r}; valid cue sets: {', '.join(sorted(CUE_SETS))}")
    cue_names = list(CUE_SETS[name])
    tactile = np.asarray(dataset.tactile_true_n if truth else dataset.tactile, dtype=np.float64)
    sequence_ids = np.asarray(dataset.sequence_ids, dtype=np.int64)
    if image_frames not in ("episode", "newest"):
        raise ValueError(f"image_frames must be 'episode' or 'newest', got {image_frames!r}")
    images = None
    image_row = sequence_ids
    if uses_images(cue_names):
        if image_frames == "newest":
            if getattr(dataset, "frame_camera_index", None) is None:
                raise ValueError("image_frames='newest' needs every camera frame: load the dataset with "
                                 "camera_frame='newest'")
            images = image_cues(dataset.camera_depth_m, dataset.camera_rgb)
            image_row = np.asarray(dataset.frame_camera_index, dtype=np.int64)
        else:
            images = image_cues(dataset.depth_m, dataset.rgb)
    blocks = []
    for cue in cue_names:
        if images is not None and cue in images:
            blocks.append(images[cue][image_row])
        else:
            blocks.append(_tactile_cue(cue, tactile, hmp or {}))
    X = np.concatenate(blocks, axis=1) if blocks else np.zeros((len(tactile), 0))
    y = np.asarray(dataset.labels, dtype=np.int64)[sequence_ids]
    return X, y, [int(b.shape[1]) for b in blocks], cue_names, sequence_ids



def dictionary_arrays(dataset: Any, *, channels: str = "pads", n_samples: int | None = None,
                      truth: bool = False) -> dict[str, Any]:
    """Paper 001's dictionary from a loaded dataset with one grasp per object and individual.

    ``pressure`` (K, I, S, C): for object k (``object_names`` order) and individual i, the first
    ``S`` samples of the hold (default ``hold_s * tactile_rate_hz`` of the dataset config: 4 s x
    250 Hz = 1000). ``channels="pads"`` gives C = 4, the total force on each pad (N; the
    glove-like channels), ``"taxels"`` C = 96 (:func:`raw_taxels` order). Also: ``references``
    (K*I, S, C) and ``reference_object`` / ``reference_individual`` (K*I,) (the same rows, flattened
    object-major, as ``learners.scale_invariant`` reads them), ``t_s`` (S,) time since the start of
    the window, ``labels`` (K,) class of each object, ``object_names``, ``class_names``,
    ``channel_names``, and the image cues of :func:`image_cues` as (K, I, D) when the dataset has
    camera frames. An object x individual without a grasp, or with several, raises ``ValueError``.
    """
    if channels not in ("pads", "taxels"):
        raise ValueError(f"channels must be 'pads' or 'taxels', got {channels!r}")
    config = dataset.config
    if n_samples is None:
        n_samples = int(round(float(config["hold_s"]) * float(config["tactile_rate_hz"])))
    K = len(dataset.object_names)
    individuals = np.asarray(dataset.individuals, dtype=np.int64)
    I = int(config.get("individuals", individuals.max() + 1 if individuals.size else 0))
    slot = np.full((K, I), -1, dtype=np.int64)
    for e, (k, i) in enumerate(zip(np.asarray(dataset.objects), individuals)):
        if slot[k, i] >= 0:
            raise ValueError(f"object {dataset.object_names[k]!r}, individual {i} has several grasps "
                             f"(episodes {slot[k, i]} and {e}); the dictionary takes one per pair")
        slot[k, i] = e
    missing = [f"object {dataset.object_names[k]!r}, individual {int(i)}"
               for k, i in zip(*np.nonzero(slot < 0))]
    if missing:
        raise ValueError("no grasp for " + "; ".join(missing[:5])
                         + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
                         + " (were failed grasps dropped? load with include_failed=True)")
    offsets = np.asarray(dataset.episode_offsets, dtype=np.int64)
    lengths = np.diff(offsets)[slot]
    if np.any(lengths < n_samples):
        k, i = np.argwhere(lengths < n_samples)[0]
        raise ValueError(f"episode {slot[k, i]} ({dataset.object_names[k]!r}, individual {i}) has "
                         f"{lengths[k, i]} samples, fewer than the {n_samples} the dictionary needs")
    frames = offsets[slot][..., None] + np.arange(n_samples)                # (K, I, S)
    tactile = np.asarray(dataset.tactile_true_n if truth else dataset.tactile, dtype=np.float64)[frames]
    if channels == "pads":
        pressure = pad_pressure(tactile)
        channel_names = list(PADS)
    else:
        pressure = raw_taxels(tactile)
        channel_names = [f"{p}_r{r}c{c}" for p in PADS
                         for r in range(PAD_SHAPE[0]) for c in range(PAD_SHAPE[1])]
    t0 = np.asarray(dataset.tactile_t_s)[offsets[slot[0, 0]]] if K and I else 0.0
    t_s = np.asarray(dataset.tactile_t_s)[frames[0, 0]] - t0 if K and I else np.zeros(0)
    labels = np.asarray(dataset.labels, dtype=np.int64)[slot[:, 0]] if I else np.zeros(K, np.int64)
    out: dict[str, Any] = {
        "pressure": pressure,
        "references": pressure.reshape(K * I, n_samples, -1),
        "reference_object": np.repeat(np.arange(K), I),
        "reference_individual": np.tile(np.arange(I), K),
        "t_s": t_s,
        "labels": labels,
        "object_names": list(dataset.object_names),
        "class_names": list(dataset.class_names),
        "channel_names": channel_names,
    }
    if dataset.depth_m is not None and dataset.rgb is not None:
        for cue, values in image_cues(dataset.depth_m, dataset.rgb).items():
            out[cue] = values[slot]
    return out
