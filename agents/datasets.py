"""Grasp datasets on disk: collection (resumable, bit-for-bit reproducible), verification and loading.

Three datasets mirror the data of the papers the testbed reproduces:

``objects10``
    Like BDH-KDC-10 (paper 000, section 4.1): ten object classes, tactile (three finger pads and the
    palm, 3 x 8 taxels each) at 25 Hz from the first contact until the lift ends, plus 50 x 50 depth
    and RGB camera frames. Paper size: 5 grasps per class, 50 sequences; the grasps of a class go
    round its instances (instance ``g mod n`` for the class's grasp ``g``).
``bottles5``
    Like BDH-5 (paper 000, section 4.1): five bottles, each empty and full, 10 grasps each (100
    sequences), tactile only, 25 Hz, from the start of the closing to the end of an 8.2-18 s hold (the
    sparse sequences of its Fig. 6). The label is empty/full. Each grasp draws the fill level (varying
    within each class), the wall's stiffness (ranges overlapping between empty and full) and the grasp
    height (``sim.scenes.grasp``: ``FULL_FILL_RANGE`` and the rest).
``dictionary15``
    Like the glove dictionary of paper 001 (section III-A): 15 objects grasped by several "individuals"
    (grip styles: harder or softer), a stable hold of 4 s sampled at 250 Hz = 1000 samples per grasp,
    tactile plus one depth/RGB frame per grasp (the other modality that gives OEW its prior).

Every dataset has a ``quick`` size (a few grasps per object, fewer individuals) for tests and CI.

Layout of a dataset directory: one compressed numpy file per episode (``np.savez_compressed``; the
zip entries carry a fixed timestamp, so the same arrays give the same bytes) and ``manifest.json``
(dataset name, config, class names, and per episode: file name, label, object, individual, seed,
sha256 of the file, frame counts, lifted flag), whose own content (labels, flags, config and the
episode hashes) is covered by ``content_sha256``, so an edited manifest is detected like an edited
episode file. Both are written atomically (temporary file in the
same directory, then ``os.replace``), the manifest after each episode, so an interrupted collection
leaves only complete episodes and a rerun resumes after the last one recorded. Episode seeds are
spawned from the dataset seed with ``numpy.random.SeedSequence`` (child ``i`` for episode ``i``), so
the same seed gives an identical directory, bit for bit, however often collection was interrupted.
While a collection writes, the directory holds a lock file (``.lock``, the writer's process id): a
second writer gets a :class:`DatasetLockedError`; a lock left by a process that no longer runs is
taken over.

Failed grasps (``lifted`` false) are kept on disk with their flag and counted in the manifest
(``n_failed``). :func:`load` drops them for ``objects10`` and ``bottles5`` (the paper records only
valid grasps) and keeps them for ``dictionary15`` (a hold that did not lift still yields pressure
series; the dictionary needs every object x individual); ``include_failed`` overrides either way.

Episode arrays (keys of each ``.npz`` file):

==========================  ==================================================================
``tactile_t_s``             (T,) sample times, s
``tactile_<pad>``           (T, 3, 8) corrupted taxel reading for pad ``finger1``, ``finger2``,
                            ``finger3``, ``palm`` (what a learner sees), N
``tactile_true_<pad>``      (T, 3, 8) true taxel normal force, N (ground truth for evaluation)
``phase``                   (T,) int index into ``phase_names``
``camera_t_s``              (F,) s; ``depth_m`` (F, 50, 50) float32 m; ``rgb`` (F, H, W, 3) uint8
``joint_t_s``               (P,) s; ``joint_pos_rad`` (P, n_joints) rad; ``joint_names`` (n_joints,)
``label`` ``class_name``    class index into the manifest's ``class_names`` and its name
``object_class``            the class ``sim.scenes.grasp`` gives the instance (for bottles: the bottle)
``object_id`` ``object_name``  index into the dataset's object list and the instance name
``individual`` ``grasp``    grip-style index and repetition index
``seed`` ``lifted``         episode seed, whether the object was lifted
``info_json``               the episode's ``info`` dict as JSON
==========================  ==================================================================
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import io
import json
import logging
import os
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from agents import grasp as grasp_agent
from common import errors
from common.atomic import atomic_write
from common.jsonable import to_jsonable
from sim.scenes import grasp as grasp_scene
from sim.sensors.tactile import PADS as HAND_PADS

__all__ = [
    "DATASETS",
    "PADS",
    "MANIFEST_NAME",
    "FORMAT_VERSION",
    "DatasetError",
    "DatasetFileError",
    "DatasetConfigError",
    "DatasetLockedError",
    "Manifest",
    "GraspDataset",
    "dataset_config",
    "episode_seeds",
    "collect",
    "load",
    "ensure",
    "read_manifest",
    "verify",
]

log = logging.getLogger(__name__)

#: the pads as dataset files and cue sets name them, in the order of the tactile arrays' axis 1, which is
#: the hand's own order (``sim.sensors.tactile.PADS``: f1, f2, f3, palm): three fingers, then the palm
PADS = tuple(f"finger{pad[1:]}" if pad.startswith("f") else pad for pad in HAND_PADS)
MANIFEST_NAME = "manifest.json"
LOCK_NAME = ".lock"
#: bumped when the on-disk layout changes, so old directories are reported instead of misread
#: (2: the manifest carries ``content_sha256``; 3: per-frame ``link_force_n``, the normal contact force on
#: each pad's link from mj_contactForce, and the true depth frames ``depth_true_m`` beside the Kinect
#: reading; bottles5 records first contact to the end of an 8.2-18 s hold; 4: the config records the
#: episode's sensor streams (``streams``: rate, latency, corruption and options of each, after the
#: ``stream_overrides`` it was asked for), the tactile frames are the pads' 250 Hz scans through the cell
#: chain recorded at the tactile stream's rate, the camera frames the depth/RGB streams')
FORMAT_VERSION = 4

# The dataset definitions. Sizes are the papers' (paper 000 section 4.1: BDH-KDC-10 has 50 sequences
# of 10 classes, BDH-5 has 10 grasps of each of 5 bottles x empty/full at 25 Hz; paper 001 section III:
# 15 objects, several individuals, 4 s holds sampled at 250 Hz). ``quick`` overrides are applied on top.
DATASETS: dict[str, dict[str, Any]] = {
    "objects10": {
        "description": "ten object classes, tactile + depth + RGB, first contact to end of lift (BDH-KDC-10)",
        "objects_key": "objects10",
        "label": "class",
        "grasps_per_class": 5,         # paper 000: 50 sequences over 10 classes (round the instances)
        "individuals": 1,
        "tactile_rate_hz": 25.0,       # paper 000: BDH tactile sampled at 25 Hz
        "window": "contact_to_lift",   # paper 000: "from the initial object contact until the lifting ceases"
        "hold_s": 4.0,
        "camera": True,
        "camera_frames": None,         # keep every frame the episode renders
        "drop_failed": True,           # paper 000 records valid grasps only
        "hand": {"grip_load_coupling": False, "grasp_height_rel": [0.45, 0.45]},   # agents.grasp.GraspSettings
        "quick": {"grasps_per_class": 2},
    },
    "bottles5": {
        "description": "five bottles x empty/full, tactile only, first contact to end of an 8-18 s hold (BDH-5)",
        "objects_key": "bottles5",
        "label": "fill",               # paper 000 Table 1: BDH-5 has 2 classes, empty and full
        "grasps_per_object": 10,       # paper 000: "each bottle is grasped for 10 times"
        "individuals": 1,
        "tactile_rate_hz": 25.0,       # paper 000: "The sampling frequency is 25Hz"
        "window": "close_to_release",  # paper 000 Fig. 6: sparse sequences, frames before contact kept
        "hold_s": [8.2, 18.0],         # paper 000: BDH-5 sequences last 8.2-18 s; drawn per grasp
        "camera": False,               # BDH-5 is tactile only
        "camera_frames": None,
        "drop_failed": True,
        # a BH8 at its torque stop (no grip-load coupling); the grasp height drawn per grasp between a
        # quarter and a half of the bottle's height (paper 000 Fig. 4(c): one standing grasp pose, placed by hand)
        "hand": {"grip_load_coupling": False, "grasp_height_rel": [0.25, 0.47]},
        "quick": {"grasps_per_object": 2, "hold_s": [1.0, 2.0]},   # short holds keep CI quick
    },
    "dictionary15": {
        "description": "15 objects x individuals, 4 s hold at 250 Hz (1000 samples), tactile + one frame",
        "objects_key": "dictionary15",
        "label": "class",
        "grasps_per_object": 1,        # paper 001: one recording per object and individual
        "individuals": 4,              # paper 001: "several individuals"; the testbed uses 4 grip styles
        "tactile_rate_hz": 250.0,      # paper 001: "sampled at 250 Hz"
        "window": "hold",
        "hold_s": 4.0,                 # paper 001: "for 4 seconds"; 4 s x 250 Hz = 1000 samples
        "camera": True,
        "camera_frames": 1,            # one frame per grasp feeds the prior of the other modality
        "drop_failed": False,
        # paper 001's individuals are people wearing a tactile glove: a human grip follows the load
        # (grip-load coupling, Johansson and Westling 1984), which a BH8 at its torque stop does not
        "hand": {"grip_load_coupling": True, "grasp_height_rel": [0.45, 0.45]},
        # quick: three, so that the dictionary keeps several individuals per object when one is the unknown
        "quick": {"individuals": 3},
    },
}


DatasetError = errors.DatasetError


class DatasetLockedError(DatasetError):
    """Another running process is writing the dataset directory."""


class DatasetFileError(DatasetError):
    """An episode file (or the manifest) is missing or does not match its recorded hash."""


class DatasetConfigError(DatasetError):
    """A directory holds a dataset collected with another config than the one requested."""


@dataclass(frozen=True)
class GraspEpisodes:
    """What a dataset needs of the grasp episodes: the objects of each dataset, the phase names, the
    episode's streams, each object's class and the episode itself. :data:`GRASP_EPISODES` holds the
    testbed's (``sim.scenes.grasp`` and ``agents.grasp``); tests put a stand-in without the physics in
    its place through :func:`_grasp_module`."""

    DATASET_OBJECTS: dict
    PHASES: tuple
    episode_streams: Callable
    object_class: Callable
    run_grasp_episode: Callable


GRASP_EPISODES = GraspEpisodes(grasp_scene.DATASET_OBJECTS, grasp_agent.PHASES, grasp_scene.episode_streams,
                               grasp_scene.object_class, grasp_agent.run_grasp_episode)


def _grasp_module() -> GraspEpisodes:
    return GRASP_EPISODES


def _spec(name: str) -> dict[str, Any]:
    if name not in DATASETS:
        raise DatasetConfigError(f"unknown dataset {name!r}; valid datasets: {', '.join(sorted(DATASETS))}")
    return DATASETS[name]


def dataset_config(name: str, quick: bool = False, seed: int = 0, streams: Iterable[str] = ()) -> dict[str, Any]:
    """The full, JSON-serialisable config of dataset ``name`` at the given size and seed.

    It includes the resolved list of object instances (from ``sim.scenes.grasp.DATASET_OBJECTS``), so a
    change of the object set is detected as a config mismatch, like any other change, and the sensor
    streams of its episodes (``streams``: every stream's spec after the ``STREAM.FIELD=VALUE``
    overrides ``streams``, recorded as ``stream_overrides``), so data made with other streams is
    never taken for this data.
    """
    spec = _spec(name)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise DatasetConfigError(f"dataset seed must be a non-negative int, got {seed!r}")
    grasp = _grasp_module()
    key = spec["objects_key"]
    if key not in grasp.DATASET_OBJECTS:
        raise DatasetConfigError(f"sim.scenes.grasp.DATASET_OBJECTS has no entry {key!r} needed by dataset {name!r}")
    config = {k: copy.deepcopy(v) for k, v in spec.items() if k not in ("quick", "description")}
    if quick:
        config.update(copy.deepcopy(spec["quick"]))
    config.update({
        "dataset": name,
        "format_version": FORMAT_VERSION,
        "quick": bool(quick),
        "seed": int(seed),
        "objects": [str(o) for o in grasp.DATASET_OBJECTS[key]],
        "phase_names": [str(p) for p in grasp.PHASES],
        "stream_overrides": [str(o).strip() for o in streams],
    })
    try:
        specs = grasp.episode_streams(tactile_rate_hz=float(config["tactile_rate_hz"]), camera=bool(config["camera"]),
                                      overrides=config["stream_overrides"])
    except ValueError as exc:
        if isinstance(exc, errors.TestbedError):
            raise
        raise errors.ConfigError(f"dataset {name!r}: {exc}") from None
    config["streams"] = {n: _spec_json(spec) for n, spec in sorted(specs.items())}
    # JSON round trip so the comparison with a manifest read from disk is like with like
    return json.loads(json.dumps(config, sort_keys=True))


def _spec_json(spec: Any) -> dict[str, Any]:
    """A stream spec as the manifest records it: rate (Hz), latency (s), corruption fields, options."""
    from dataclasses import fields as dc_fields

    corruption = {f.name: to_jsonable(getattr(spec.corruption, f.name), reproducible=True)
                  for f in dc_fields(spec.corruption)}
    return {"modality": spec.modality, "rate_hz": float(spec.rate_hz), "delay_s": float(spec.delay_s),
            "enabled": bool(spec.enabled), "corruption": corruption, "options": to_jsonable(dict(spec.options),
                                                                                   reproducible=True)}


def _object_labels(config: dict[str, Any]) -> list[str]:
    """The label name of every object instance: its class (``sim.scenes.grasp.object_class``), or for the
    ``fill`` rule (bottles) the ``empty`` / ``full`` suffix of its name."""
    if config["label"] == "fill":
        labels = []
        for obj in config["objects"]:
            fill = obj.rsplit("_", 1)[-1]
            if fill not in ("empty", "full"):
                raise DatasetConfigError(f"object {obj!r} of dataset {config['dataset']!r} does not end in "
                                         f"'_empty' or '_full'")
            labels.append(fill)
        return labels
    grasp = _grasp_module()
    return [str(grasp.object_class(obj)) for obj in config["objects"]]


def _class_names(config: dict[str, Any]) -> list[str]:
    """Label names in order of first appearance in the object list."""
    names: list[str] = []
    for label in _object_labels(config):
        if label not in names:
            names.append(label)
    return names


def _episode_plan(config: dict[str, Any]) -> list[dict[str, Any]]:
    """The ordered list of episodes.

    With ``grasps_per_object``: object-major, then individual, then repetition. With
    ``grasps_per_class``: class-major (first-appearance order), repetition ``g`` grasping the class's
    instance ``g mod n_instances``, then individual.
    """
    labels = _object_labels(config)
    class_names = _class_names(config)
    plan: list[dict[str, Any]] = []

    def add(object_id: int, individual: int, grasp_index: int) -> None:
        plan.append({"index": len(plan), "object": config["objects"][object_id], "object_id": object_id,
                     "label": class_names.index(labels[object_id]), "individual": individual,
                     "grasp": grasp_index})

    if "grasps_per_class" in config:
        for cls in class_names:
            instances = [i for i, lab in enumerate(labels) if lab == cls]
            for g in range(int(config["grasps_per_class"])):
                for individual in range(int(config["individuals"])):
                    add(instances[g % len(instances)], individual, g)
    else:
        for object_id in range(len(config["objects"])):
            for individual in range(int(config["individuals"])):
                for g in range(int(config["grasps_per_object"])):
                    add(object_id, individual, g)
    return plan


def episode_seeds(name: str, seed: int, n: int) -> list[int]:
    """Per-episode integer seeds: child ``i`` of ``SeedSequence([seed, crc32(name)])`` for episode ``i``.

    The dataset name is part of the entropy so two datasets collected with the same seed do not
    share episode noise.
    """
    root = np.random.SeedSequence([int(seed), zlib.crc32(name.encode("utf-8"))])
    return [int(child.generate_state(1, dtype=np.uint32)[0]) for child in root.spawn(n)]


@dataclass
class Manifest:
    """The content of ``manifest.json``: what a dataset directory holds and how it was made.

    ``episodes`` is a list of dicts sorted by ``index`` with keys ``index``, ``file``, ``object``,
    ``object_id``, ``object_class``, ``class`` (the label's name), ``label``, ``individual``,
    ``grasp``, ``seed``, ``lifted``,
    ``n_tactile_frames``, ``n_camera_frames`` and ``sha256``.
    """

    dataset: str
    config: dict[str, Any]
    class_names: list[str]
    n_episodes: int
    episodes: list[dict[str, Any]] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return len(self.episodes) == self.n_episodes

    @property
    def n_failed(self) -> int:
        return sum(1 for e in self.episodes if not e["lifted"])

    def to_json(self) -> dict[str, Any]:
        doc = self._content()
        doc["content_sha256"] = _content_sha256(doc)
        return doc

    def _content(self) -> dict[str, Any]:
        return {
            "format_version": FORMAT_VERSION,
            "dataset": self.dataset,
            "config": self.config,
            "class_names": self.class_names,
            "n_episodes": self.n_episodes,
            "n_collected": len(self.episodes),
            "n_failed": self.n_failed,
            "complete": self.complete,
            "episodes": sorted(self.episodes, key=lambda e: e["index"]),
        }

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> "Manifest":
        return cls(dataset=doc["dataset"], config=doc["config"], class_names=list(doc["class_names"]),
                   n_episodes=int(doc["n_episodes"]),
                   episodes=sorted(doc["episodes"], key=lambda e: e["index"]))


def _content_sha256(doc: dict[str, Any]) -> str:
    """sha256 of a manifest's content (everything but the hash itself), in one canonical JSON form."""
    content = {k: v for k, v in doc.items() if k != "content_sha256"}
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _repair_hint(directory: Path, name: str | None, config: Any = None) -> str:
    what = name or "DATASET"
    options = ""
    if isinstance(config, dict):
        if config.get("quick"):
            options += " --quick"
        if config.get("seed"):
            options += f" --data-seed {config['seed']}"
    return f"collect it again with: testbed collect {what}{options} --dir {directory} --repair"


# -- files ----------------------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _write_manifest(directory: Path, manifest: Manifest) -> None:
    text = json.dumps(manifest.to_json(), indent=1, sort_keys=True) + "\n"
    atomic_write(directory / MANIFEST_NAME, lambda fh: fh.write(text.encode("utf-8")))


def read_manifest(directory: str | os.PathLike) -> Manifest | None:
    """The manifest of ``directory``, or ``None`` when there is none; a malformed one raises."""
    path = Path(directory) / MANIFEST_NAME
    if not path.exists():
        return None
    if not path.is_file():
        raise DatasetFileError(f"{path} is not a file")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("format_version") != FORMAT_VERSION:
            raise DatasetConfigError(
                f"{path}: format version {doc.get('format_version')!r}, this testbed reads {FORMAT_VERSION} "
                f"(version 4 records the episodes' sensor streams and samples them from the run's streams); "
                f"collect the dataset again in an empty directory")
        recorded = doc.get("content_sha256")
        if recorded != _content_sha256(doc):
            raise DatasetFileError(
                f"manifest {path} was changed after it was written (its content does not match its "
                f"content_sha256: labels, flags or config edited); "
                f"{_repair_hint(path.parent, doc.get('dataset'), doc.get('config'))}")
        manifest = Manifest.from_json(doc)
        _check_manifest_fields(path, manifest)
        return manifest
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError, ValueError, UnicodeDecodeError) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetFileError(f"manifest {path} is unreadable or malformed ({type(exc).__name__}: {exc}); "
                               f"remove {path.parent} and collect it again") from exc


_EPISODE_KEYS = ("index", "file", "object", "label", "lifted", "sha256")


def _check_manifest_fields(path: Path, manifest: Manifest) -> None:
    for entry in manifest.episodes:
        missing = [k for k in _EPISODE_KEYS if k not in entry]
        if missing:
            raise DatasetFileError(f"manifest {path}: episode entry {entry.get('index', '?')} lacks "
                                   f"{', '.join(missing)}")
        if not (isinstance(entry["label"], int) and 0 <= entry["label"] < len(manifest.class_names)):
            raise DatasetFileError(f"manifest {path}: episode {entry['index']} has label {entry['label']!r}, "
                                   f"not an index into its {len(manifest.class_names)} class names")


def _episode_arrays(episode: Any, plan_entry: dict, label: int, class_name: str, seed: int,
                    config: dict[str, Any]) -> dict[str, np.ndarray]:
    """The arrays of one episode file, checked for the shapes the loader relies on."""
    t = np.asarray(episode.tactile_t_s, dtype=np.float64)
    reading = np.asarray(episode.tactile_reading)
    true_n = np.asarray(episode.tactile_n)
    phase = np.asarray(episode.phase)
    n = t.shape[0]
    for what, arr in (("tactile_reading", reading), ("tactile_n", true_n)):
        if arr.shape != (n, len(PADS), 3, 8):
            raise DatasetError(f"episode {plan_entry['index']} ({plan_entry['object']}): {what} has shape "
                               f"{arr.shape}, expected ({n}, {len(PADS)}, 3, 8)")
    if phase.shape != (n,):
        raise DatasetError(f"episode {plan_entry['index']}: phase has shape {phase.shape}, expected ({n},)")
    arrays: dict[str, np.ndarray] = {"tactile_t_s": t, "phase": phase.astype(np.int64)}
    link = getattr(episode, "link_force_n", None)
    if link is not None:
        link = np.asarray(link, dtype=np.float64)
        if link.shape != (n, len(PADS)):
            raise DatasetError(f"episode {plan_entry['index']}: link_force_n has shape {link.shape}, "
                               f"expected ({n}, {len(PADS)})")
        arrays["link_force_n"] = link
    for p, pad in enumerate(PADS):
        arrays[f"tactile_{pad}"] = reading[:, p]
        arrays[f"tactile_true_{pad}"] = true_n[:, p]
    if config["camera"]:
        cam_t = np.asarray(episode.camera_t_s, dtype=np.float64)
        depth = np.asarray(episode.depth_m, dtype=np.float32)
        rgb = np.asarray(episode.rgb, dtype=np.uint8)
        keep = config.get("camera_frames")
        if keep is not None:
            cam_t, depth, rgb = cam_t[:keep], depth[:keep], rgb[:keep]
        if depth.ndim != 3 or rgb.ndim != 4 or not (len(cam_t) == len(depth) == len(rgb)):
            raise DatasetError(f"episode {plan_entry['index']}: camera arrays disagree: camera_t_s "
                               f"{cam_t.shape}, depth_m {depth.shape}, rgb {rgb.shape}")
        arrays.update(camera_t_s=cam_t, depth_m=depth, rgb=rgb)
        depth_true = getattr(episode, "depth_true_m", None)
        if depth_true is not None:
            arrays["depth_true_m"] = np.asarray(depth_true, dtype=np.float32)[:len(cam_t)]
    else:
        arrays.update(camera_t_s=np.zeros(0), depth_m=np.zeros((0, 0, 0), np.float32),
                      rgb=np.zeros((0, 0, 0, 3), np.uint8))
    arrays.update(
        joint_t_s=np.asarray(episode.joint_t_s, dtype=np.float64),
        joint_pos_rad=np.asarray(episode.joint_pos_rad, dtype=np.float64),
        joint_names=np.array([str(j) for j in episode.joint_names], dtype=np.str_),
        label=np.array(label, dtype=np.int64),
        class_name=np.array(class_name),
        object_class=np.array(str(episode.object_class)),
        object_id=np.array(plan_entry["object_id"], dtype=np.int64),
        object_name=np.array(plan_entry["object"]),
        individual=np.array(plan_entry["individual"], dtype=np.int64),
        grasp=np.array(plan_entry["grasp"], dtype=np.int64),
        seed=np.array(seed, dtype=np.int64),
        lifted=np.array(bool(episode.lifted)),
        phase_names=np.array(config["phase_names"], dtype=np.str_),
        info_json=np.array(json.dumps(to_jsonable(getattr(episode, "info", {}) or {}, reproducible=True),
                                      sort_keys=True)),
    )
    return arrays


def _episode_hold_s(config: dict[str, Any], ep_seed: int) -> float:
    """The hold of one episode, s: the config's number, or drawn from its [low, high] with the episode seed."""
    hold = config["hold_s"]
    if isinstance(hold, (list, tuple)):
        if len(hold) != 2 or not 0 < hold[0] <= hold[1]:
            raise DatasetConfigError(f"hold_s must be a number or [low, high] with 0 < low <= high, got {hold!r}")
        rng = np.random.default_rng(np.random.SeedSequence([int(ep_seed), 0x401D]))
        return float(rng.uniform(hold[0], hold[1]))
    return float(hold)


def _file_name(entry: dict) -> str:
    return f"{entry['index']:04d}_{entry['object']}_i{entry['individual']}_g{entry['grasp']}.npz"


def _check_config(directory: Path, manifest: Manifest, config: dict[str, Any]) -> None:
    if manifest.config == config:
        return
    diffs = _differences(manifest.config, config)
    raise DatasetConfigError(
        f"{directory} holds dataset {manifest.dataset!r} collected with another config ("
        + "; ".join(diffs) + "); use another directory or remove this one to collect it again")


def _differences(on_disk: Any, requested: Any, prefix: str = "") -> list[str]:
    """``key: on disk X, requested Y`` for every leaf that differs (nested keys joined by dots)."""
    if isinstance(on_disk, dict) and isinstance(requested, dict):
        out: list[str] = []
        for k in sorted(set(on_disk) | set(requested)):
            a, b = on_disk.get(k, "<absent>"), requested.get(k, "<absent>")
            if a != b:
                out += _differences(a, b, f"{prefix}{k}.")
        return out
    return [f"{prefix.rstrip('.')}: on disk {on_disk!r}, requested {requested!r}"]


def _verify_entry(directory: Path, entry: dict) -> str | None:
    """None when the entry's file exists and matches its hash, else what is wrong with it."""
    path = directory / entry["file"]
    if not path.exists():
        return f"episode file {path} is missing"
    digest = _sha256(path)
    if digest != entry["sha256"]:
        return f"episode file {path} is corrupt: sha256 {digest[:12]}... does not match the manifest's " \
               f"{entry['sha256'][:12]}..."
    return None


def verify(directory: str | os.PathLike) -> Manifest:
    """Check every episode file of ``directory`` against the manifest; raise naming the first bad one."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    if manifest is None:
        raise DatasetFileError(f"no {MANIFEST_NAME} in {directory}: not a dataset directory (run collect)")
    for entry in manifest.episodes:
        problem = _verify_entry(directory, entry)
        if problem is not None:
            raise DatasetFileError(f"{problem}; {_repair_hint(directory, manifest.dataset, manifest.config)}")
    return manifest


def _remove_stale_temporaries(directory: Path) -> None:
    # temporaries are only left by a process killed between mkstemp and rename
    for tmp in directory.glob(".*.tmp"):
        if tmp.name.startswith(f".{MANIFEST_NAME}.") or ".npz." in tmp.name:
            tmp.unlink(missing_ok=True)


def _pid_running(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    return True


@contextlib.contextmanager
def writing_lock(directory: str | os.PathLike):
    """Hold ``directory/.lock`` (holding this process id) while a block writes the directory.

    A lock held by a running process raises :class:`DatasetLockedError`; a lock whose process is
    gone (killed while writing) is taken over. The lock is removed when the block ends, however it ends.
    """
    directory = Path(directory)
    path = directory / LOCK_NAME
    for _ in range(3):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                text = path.read_text(encoding="utf-8").strip()
            except FileNotFoundError:
                continue  # released meanwhile: try again
            pid = int(text) if text.isdigit() else -1
            if pid == os.getpid():
                raise DatasetLockedError(f"{directory} is already being written by this process") from None
            if _pid_running(pid):
                raise DatasetLockedError(
                    f"{directory} is being written by process {pid} (lock file {path}); wait until it is "
                    f"done, or remove {path} if that process is not collecting this dataset") from None
            log.warning("taking over the lock %s of process %s, which is no longer running", path, text or "?")
            path.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"{os.getpid()}\n")
        break
    else:
        raise DatasetLockedError(f"{directory}: could not take the lock {path}")
    try:
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            if path.read_text(encoding="utf-8").strip() == str(os.getpid()):
                path.unlink()


def collect(name: str, directory: str | os.PathLike, *, quick: bool = False, seed: int = 0,
            progress: Callable[..., Iterable] | None = None, recorder: Any = None,
            repair: bool = False, streams: Iterable[str] = (),
            episode_map: Callable[[Callable, list], Iterable] | None = None) -> Manifest:
    """Collect dataset ``name`` into ``directory``, resuming where an earlier run stopped.

    Episodes already in the manifest whose file matches its sha256 are skipped. A manifest written
    with another config raises :class:`DatasetConfigError`. An episode listed in the manifest whose
    file is missing or corrupt raises :class:`DatasetFileError` naming the file, unless ``repair`` is
    true: then it is collected again (it is deterministic, so the repaired file is the original).
    ``progress`` is ``RunContext.progress``-like: ``progress(iterable, total=..., desc=...)``.
    ``recorder`` is handed to every episode (``sim.recorder.Recorder``; ``None`` records nothing).
    A manifest edited after it was written raises :class:`DatasetFileError` unless ``repair``: then
    it is dropped and every episode is collected again. The directory is locked while it is written
    (:func:`writing_lock`). ``streams``: ``STREAM.FIELD=VALUE`` overrides of the episodes' sensor
    streams (see :func:`dataset_config`). ``episode_map(fn, jobs)`` runs the episodes: it must yield
    ``fn(job)`` for every job in order, as each becomes available (``scenarios.parallel.parallel_imap``
    runs them in a process pool); the default runs them here one after the other. Every episode's seed
    is fixed by the plan, so the files do not depend on how the episodes were run. A recorder needs them
    run here. Returns the final manifest.
    """
    config = dataset_config(name, quick=quick, seed=seed, streams=streams)
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise DatasetError(f"dataset directory {directory} is a file")
    directory.mkdir(parents=True, exist_ok=True)
    with writing_lock(directory):
        return _collect(name, directory, config, quick=quick, seed=seed, progress=progress, recorder=recorder,
                        repair=repair, episode_map=episode_map)


def _episode_file(job: tuple) -> tuple[bytes, dict]:
    """Run one planned episode and compress its file: ``(npz bytes, manifest fields of the episode)``.

    ``job`` is ``(entry, episode seed, config, class name, recorder)``; module level, so that a
    process pool can run it.
    """
    entry, ep_seed, config, cls, recorder = job
    grasp = _grasp_module()
    recording = recorder is not None and getattr(recorder, "enabled", False)
    if recording:
        # episodes each start at t = 0: lay them one after the other on the recording's timeline
        recorder.set_time(0.0)
        recorder.log_text("dataset/episodes", f"episode {entry['index']}: {entry['object']}, "
                                              f"individual {entry['individual']}")
    episode = grasp.run_grasp_episode(
        entry["object"], seed=ep_seed, individual=entry["individual"],
        tactile_rate_hz=float(config["tactile_rate_hz"]), window=config["window"],
        hold_s=_episode_hold_s(config, ep_seed), camera=bool(config["camera"]), recorder=recorder,
        stream_overrides=list(config["stream_overrides"]), settings=grasp_agent.GraspSettings(**config["hand"]))
    if str(episode.object_name) != entry["object"]:
        raise DatasetError(f"episode {entry['index']}: asked to grasp {entry['object']!r}, "
                           f"the episode reports {episode.object_name!r}")
    if recording:
        recorder.time_offset_s = recorder.time_s + 1.0  # the next episode starts 1 s after this one ended
    arrays = _episode_arrays(episode, entry, entry["label"], cls, ep_seed, config)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    fields = {"object_class": str(episode.object_class), "lifted": bool(episode.lifted),
              "n_tactile_frames": int(arrays["tactile_t_s"].shape[0]),
              "n_camera_frames": int(arrays["camera_t_s"].shape[0])}
    return buffer.getvalue(), fields


def _collect(name: str, directory: Path, config: dict[str, Any], *, quick: bool, seed: int,
             progress: Callable[..., Iterable] | None, recorder: Any, repair: bool,
             episode_map: Callable[[Callable, list], Iterable] | None = None) -> Manifest:
    _remove_stale_temporaries(directory)
    plan = _episode_plan(config)
    seeds = episode_seeds(name, seed, len(plan))
    class_names = _class_names(config)

    try:
        manifest = read_manifest(directory)
    except DatasetFileError as exc:
        if not repair:
            raise
        warnings.warn(f"{exc}; collecting every episode again", stacklevel=3)
        manifest = None
    if manifest is None:
        manifest = Manifest(dataset=name, config=config, class_names=class_names, n_episodes=len(plan))
    else:
        _check_config(directory, manifest, config)
        kept = []
        for entry in manifest.episodes:
            problem = _verify_entry(directory, entry)
            if problem is None:
                kept.append(entry)
            elif repair:
                warnings.warn(f"{problem}; collecting it again", stacklevel=2)
            else:
                raise DatasetFileError(f"{problem}; {_repair_hint(directory, name, config)}")
        manifest.episodes = kept

    done = {e["index"] for e in manifest.episodes}
    pending = [entry for entry in plan if entry["index"] not in done]
    if pending:
        log.info("dataset %s: %d of %d episodes to collect in %s", name, len(pending), len(plan), directory)
    recording = recorder is not None and getattr(recorder, "enabled", False)
    if episode_map is None:
        def episode_map(fn, items):
            return (fn(item) for item in items)
    elif recording:
        raise errors.ConfigError("collecting episodes in other processes can not record them: run with one "
                                 "worker to record the episodes, or without a recording")
    jobs = [(entry, seeds[entry["index"]], config, class_names[entry["label"]], recorder if recording else None)
            for entry in pending]
    results: Iterable = episode_map(_episode_file, jobs)
    if progress is not None:
        results = progress(results, total=len(pending), desc=f"collect {name}")
    for entry, (data, fields) in zip(pending, results):
        file_name = _file_name(entry)
        path = directory / file_name
        atomic_write(path, lambda fh: fh.write(data))  # noqa: B023 (called at once)
        manifest.episodes.append({
            "index": entry["index"], "file": file_name, "object": entry["object"],
            "object_id": entry["object_id"], "object_class": fields["object_class"],
            "class": class_names[entry["label"]], "label": entry["label"],
            "individual": entry["individual"], "grasp": entry["grasp"], "seed": seeds[entry["index"]],
            "lifted": fields["lifted"], "n_tactile_frames": fields["n_tactile_frames"],
            "n_camera_frames": fields["n_camera_frames"], "sha256": _sha256(path),
        })
        manifest.episodes.sort(key=lambda e: e["index"])
        _write_manifest(directory, manifest)
    if not pending:
        # a fresh directory of an empty plan, or a verified complete one: the manifest still says so
        _write_manifest(directory, manifest)
    if manifest.n_failed:
        log.info("dataset %s: %d of %d grasps did not lift the object", name, manifest.n_failed,
                 len(manifest.episodes))
    return manifest


# -- loading --------------------------------------------------------------------------------------
@dataclass
class GraspDataset:
    """A loaded dataset as arrays for learners. Frames are the rows of the tactile arrays; episodes
    (grasps, "sequences") are numbered ``0 .. n_episodes - 1`` in manifest order.

    Per frame: ``tactile`` (N, 4, 3, 8) corrupted reading, N, pads in :data:`PADS` order;
    ``tactile_true_n`` (N, 4, 3, 8) true normal force, N (ground truth, not for learners);
    ``tactile_t_s`` (N,) s; ``phase`` (N,) index into ``phase_names``; ``sequence_ids`` (N,) episode.
    Per episode: ``labels`` (E,) index into ``class_names``; ``objects`` (E,) index into
    ``object_names``; ``individuals``, ``seeds``, ``lifted`` (E,); ``episode_offsets`` (E + 1,) so
    episode ``e`` owns frames ``episode_offsets[e]:episode_offsets[e + 1]``; ``depth_m`` (E, h, w)
    float32 and ``rgb`` (E, H, W, 3) uint8, the chosen camera frame of each episode, or ``None`` for
    a tactile-only dataset; ``joint_t_s`` / ``joint_pos_rad`` lists of per-episode arrays; ``files``;
    ``infos`` the episodes' ``info`` dicts (scene randomisation: mass, friction, light, ...).
    Loaded with ``camera_frame="newest"``, ``camera_depth_m``, ``camera_rgb`` and
    ``frame_camera_index`` pair every tactile frame with the newest camera frame taken by then.
    """

    name: str
    config: dict[str, Any]
    class_names: list[str]
    object_names: list[str]
    phase_names: list[str]
    tactile: np.ndarray
    tactile_true_n: np.ndarray
    tactile_t_s: np.ndarray
    phase: np.ndarray
    sequence_ids: np.ndarray
    labels: np.ndarray
    objects: np.ndarray
    individuals: np.ndarray
    seeds: np.ndarray
    lifted: np.ndarray
    episode_offsets: np.ndarray
    depth_m: np.ndarray | None
    rgb: np.ndarray | None
    joint_t_s: list[np.ndarray]
    joint_pos_rad: list[np.ndarray]
    joint_names: list[str]
    files: list[str]
    n_failed_dropped: int = 0
    infos: list[dict[str, Any]] = field(default_factory=list)
    link_force_n: np.ndarray | None = None   # (N, 4) N: mj_contactForce normal force on each pad's link
    #: with ``load(..., camera_frame="newest")``: every kept camera frame of every episode, (C, h, w)
    #: float32 m and (C, H, W, 3) uint8, and per tactile frame the index (N,) of the newest of them
    #: taken no later than that frame in its own episode (what the robot had seen by then)
    camera_depth_m: np.ndarray | None = None
    camera_rgb: np.ndarray | None = None
    frame_camera_index: np.ndarray | None = None

    @property
    def n_episodes(self) -> int:
        return int(self.labels.shape[0])

    @property
    def n_frames(self) -> int:
        return int(self.tactile.shape[0])

    @property
    def frame_labels(self) -> np.ndarray:
        """(N,) the class label of every frame (its episode's)."""
        return self.labels[self.sequence_ids]

    def episode_tactile(self, e: int, truth: bool = False) -> np.ndarray:
        """(T_e, 4, 3, 8) tactile frames of episode ``e`` (the true forces when ``truth``)."""
        source = self.tactile_true_n if truth else self.tactile
        return source[self.episode_offsets[e]:self.episode_offsets[e + 1]]


def _open_episode(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise DatasetFileError(f"episode file {path} cannot be read ({exc}); "
                               f"{_repair_hint(path.parent, None)}") from exc


def load(name: str, directory: str | os.PathLike, *, include_failed: bool | None = None,
         camera_frame: int | str = 0, allow_incomplete: bool = False) -> GraspDataset:
    """Load dataset ``name`` from ``directory`` as arrays (every file verified against its sha256).

    ``include_failed`` keeps grasps that did not lift the object; by default they are dropped for
    ``objects10`` / ``bottles5`` and kept for ``dictionary15`` (see the module docstring).
    ``camera_frame`` picks which rendered frame of each episode stands for it (0: the first, taken
    at the start of the approach, the open hand above the object). ``"newest"`` keeps the first as
    ``depth_m``/``rgb`` and also loads every camera frame, paired with each tactile frame as the newest
    one taken by then (``GraspDataset.frame_camera_index``). An incomplete collection raises unless
    ``allow_incomplete``.
    A missing or corrupt episode file raises :class:`DatasetFileError` naming it.
    """
    spec = _spec(name)
    directory = Path(directory)
    manifest = verify(directory)
    if manifest.dataset != name:
        raise DatasetConfigError(f"{directory} holds dataset {manifest.dataset!r}, not {name!r}")
    if not manifest.complete and not allow_incomplete:
        raise DatasetError(f"{directory}: dataset {name!r} is incomplete ({len(manifest.episodes)} of "
                           f"{manifest.n_episodes} episodes); run collect() or ensure() to finish it")
    drop = spec["drop_failed"] if include_failed is None else not include_failed
    entries = [e for e in manifest.episodes if e["lifted"] or not drop]
    if manifest.episodes and not entries:
        raise DatasetError(f"{directory}: none of the {len(manifest.episodes)} grasps of dataset {name!r} lifted "
                           f"its object, so there is nothing to learn from; collect it with another --data-seed")
    camera = bool(manifest.config["camera"])
    keys = ("tactile", "true", "t", "phase", "depth", "rgb", "jt", "jq", "info", "link", "cam_depth", "cam_rgb",
            "cam_index")
    every_frame = camera_frame == "newest"
    if isinstance(camera_frame, str) and not every_frame:
        raise ValueError(f"camera_frame must be a frame index or 'newest', got {camera_frame!r}")
    if every_frame:
        camera_frame = 0
    n_cam_before = 0
    per: dict[str, list] = {k: [] for k in keys}
    joint_names: list[str] = []
    for entry in entries:
        path = directory / entry["file"]
        arrays = _open_episode(path)
        per["tactile"].append(np.stack([arrays[f"tactile_{p}"] for p in PADS], axis=1))
        per["true"].append(np.stack([arrays[f"tactile_true_{p}"] for p in PADS], axis=1))
        per["t"].append(arrays["tactile_t_s"])
        if "link_force_n" in arrays:
            per["link"].append(arrays["link_force_n"])
        per["phase"].append(arrays["phase"])
        per["jt"].append(arrays["joint_t_s"])
        per["jq"].append(arrays["joint_pos_rad"])
        per["info"].append(json.loads(str(arrays["info_json"])))
        joint_names = [str(j) for j in arrays["joint_names"]]
        if camera:
            n_cam = arrays["depth_m"].shape[0]
            if not -n_cam <= camera_frame < n_cam:
                raise DatasetError(f"episode file {path} has {n_cam} camera frame(s); frame {camera_frame} "
                                   f"requested")
            per["depth"].append(arrays["depth_m"][camera_frame])
            per["rgb"].append(arrays["rgb"][camera_frame])
            if every_frame:
                # the newest frame taken no later than each tactile frame (the first one before it exists)
                newest = np.searchsorted(arrays["camera_t_s"], arrays["tactile_t_s"] + 1e-9, side="right") - 1
                per["cam_index"].append(n_cam_before + np.maximum(newest, 0))
                per["cam_depth"].append(arrays["depth_m"])
                per["cam_rgb"].append(arrays["rgb"])
                n_cam_before += n_cam
    lengths = np.array([len(t) for t in per["t"]], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    n_ep = len(entries)

    def cat(parts: list, tail: tuple, dtype) -> np.ndarray:
        return np.concatenate(parts, axis=0) if parts else np.zeros((0, *tail), dtype=dtype)

    return GraspDataset(
        name=name, config=manifest.config, class_names=list(manifest.class_names),
        object_names=list(manifest.config["objects"]), phase_names=list(manifest.config["phase_names"]),
        tactile=cat(per["tactile"], (len(PADS), 3, 8), np.float64),
        tactile_true_n=cat(per["true"], (len(PADS), 3, 8), np.float64),
        tactile_t_s=cat(per["t"], (), np.float64),
        phase=cat(per["phase"], (), np.int64),
        sequence_ids=np.repeat(np.arange(n_ep, dtype=np.int64), lengths),
        labels=np.array([e["label"] for e in entries], dtype=np.int64),
        objects=np.array([e["object_id"] for e in entries], dtype=np.int64),
        individuals=np.array([e["individual"] for e in entries], dtype=np.int64),
        seeds=np.array([e["seed"] for e in entries], dtype=np.int64),
        lifted=np.array([e["lifted"] for e in entries], dtype=bool),
        episode_offsets=offsets,
        depth_m=np.stack(per["depth"]) if camera and per["depth"] else None,
        rgb=np.stack(per["rgb"]) if camera and per["rgb"] else None,
        joint_t_s=per["jt"], joint_pos_rad=per["jq"], joint_names=joint_names,
        files=[e["file"] for e in entries],
        n_failed_dropped=len(manifest.episodes) - n_ep,
        infos=per["info"],
        link_force_n=np.concatenate(per["link"]) if len(per["link"]) == n_ep and n_ep else None,
        camera_depth_m=np.concatenate(per["cam_depth"]) if per["cam_depth"] else None,
        camera_rgb=np.concatenate(per["cam_rgb"]) if per["cam_rgb"] else None,
        frame_camera_index=np.concatenate(per["cam_index"]).astype(np.int64) if per["cam_index"] else None,
    )


def ensure(name: str, directory: str | os.PathLike, quick: bool = False, seed: int = 0,
           progress: Callable[..., Iterable] | None = None, recorder: Any = None,
           streams: Iterable[str] = (), include_failed: bool | None = None,
           camera_frame: int | str = 0) -> GraspDataset:
    """Load dataset ``name`` from ``directory``, collecting (or finishing) it first when needed
    (``include_failed`` and ``camera_frame`` as in :func:`load`).

    A directory whose manifest was written with another config (size, seed, objects, ...) raises
    :class:`DatasetConfigError` listing the differences (other sensor streams included: data made
    with ``tactile.rate_hz=25`` is never handed out for ``tactile.rate_hz=12.5``); a corrupt or
    missing episode file raises :class:`DatasetFileError` naming it.
    """
    directory = Path(directory)
    streams = list(streams)
    config = dataset_config(name, quick=quick, seed=seed, streams=streams)
    manifest = read_manifest(directory)
    if manifest is not None:
        _check_config(directory, manifest, config)
    if manifest is None or not manifest.complete:
        collect(name, directory, quick=quick, seed=seed, progress=progress, recorder=recorder, streams=streams)
    return load(name, directory, include_failed=include_failed, camera_frame=camera_frame)
