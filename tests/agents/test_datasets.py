"""Datasets on disk: reproducibility, resumption, verification, config checks, loading.

The physics is replaced by a fast stand-in episode generator of the same shape as
``agents.grasp.run_grasp_episode``, so these tests exercise only the dataset machinery.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from agents import datasets

PHASES = ("approach", "close", "lift", "hold", "release")
CLASSES10 = [f"thing{i}" for i in range(10)]
OBJECTS = {
    "objects10": [f"{c}_{k}" for c in CLASSES10 for k in range(3)],   # three instances per class
    "bottles5": [f"bottle{b}_{fill}" for b in "abcde" for fill in ("empty", "full")],
    "dictionary15": [f"item{i:02d}" for i in range(15)],
}
NEVER_LIFTED = "thing3_1"   # the stand-in's failed grasp, to check how failures are kept and dropped


def fake_class(name: str) -> str:
    if name.startswith("bottle"):
        return "bottle"          # the bottles' label (empty/full) must not depend on it
    if name.startswith("thing"):
        return name.rsplit("_", 1)[0]
    return name


@dataclass
class FakeEpisode:
    object_name: str
    object_class: str
    individual: int
    seed: int
    tactile_t_s: np.ndarray
    tactile_n: np.ndarray
    tactile_reading: np.ndarray
    phase: np.ndarray
    camera_t_s: np.ndarray
    depth_m: np.ndarray
    rgb: np.ndarray
    joint_t_s: np.ndarray
    joint_pos_rad: np.ndarray
    joint_names: list
    lifted: bool
    info: dict = field(default_factory=dict)


class FakeGrasp:
    """Stand-in for ``sim.scenes.grasp``: episodes are seeded noise; ``fail_after`` simulates a crash."""

    PHASES = PHASES
    DATASET_OBJECTS = OBJECTS

    def __init__(self, fail_after: int | None = None):
        self.calls: list[tuple[str, int, int]] = []
        self.fail_after = fail_after

    @staticmethod
    def object_class(name: str) -> str:
        return fake_class(name)

    @staticmethod
    def episode_streams(*, tactile_rate_hz=25.0, camera=True, overrides=()):
        from sim.streams import StreamSpec, select_streams

        specs = {"tactile": StreamSpec("tactile", "tactile", rate_hz=tactile_rate_hz)}
        if camera:
            specs["depth"] = StreamSpec("depth", "depth", rate_hz=15.0, options={"camera": "kinect"})
        return select_streams(specs, overrides)

    def run_grasp_episode(self, object_name, *, seed, individual=0, tactile_rate_hz=25.0,
                          window="contact_to_lift", hold_s=4.0, camera=True, recorder=None, stream_overrides=(),
                          settings=None):
        if self.fail_after is not None and len(self.calls) >= self.fail_after:
            raise RuntimeError("simulated crash inside the episode generator")
        self.calls.append((object_name, individual, seed))
        rate_hz = self.episode_streams(tactile_rate_hz=tactile_rate_hz, overrides=stream_overrides)["tactile"].rate_hz
        return make_episode(object_name, seed=seed, individual=individual, rate_hz=rate_hz,
                            window=window, hold_s=hold_s, camera=camera)


def make_episode(object_name, *, seed, individual, rate_hz, window, hold_s, camera) -> FakeEpisode:
    rng = np.random.default_rng(seed)
    n = int(round(hold_s * rate_hz)) if window == "hold" else int(rng.integers(4, 9))
    t = np.arange(n) / rate_hz
    # mostly untouched taxels, as on real pads (and quick to compress)
    true_n = (rng.random((n, 4, 3, 8)) < 0.1) * 0.5 * (1.0 + individual)
    reading = true_n + 0.01 * (rng.random(true_n.shape) < 0.05)
    n_cam = 2 if camera else 0
    return FakeEpisode(
        object_name=object_name, object_class=fake_class(object_name), individual=individual, seed=seed,
        tactile_t_s=t, tactile_n=true_n, tactile_reading=reading,
        phase=np.minimum(np.arange(n) * 5 // max(n, 1), 4),
        camera_t_s=np.arange(n_cam) * 0.1,
        depth_m=rng.random((n_cam, 50, 50)).astype(np.float32),
        rgb=rng.integers(0, 256, (n_cam, 6, 8, 3), dtype=np.uint8),
        joint_t_s=t.copy(), joint_pos_rad=rng.random((n, 4)), joint_names=["spread", "f1", "f2", "f3"],
        lifted=object_name != NEVER_LIFTED,
        info={"contact_time_s": np.float64(0.25), "light": {"rgb": np.array([0.5, 0.5, 0.5])},
              "model": object()},
    )


@pytest.fixture
def fake(monkeypatch):
    module = FakeGrasp()
    monkeypatch.setattr(datasets, "_grasp_module", lambda: module)
    return module


def digests(directory: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(directory.iterdir())}


def test_same_seed_identical_bytes_and_other_seed_differs(fake, tmp_path):
    m = datasets.collect("objects10", tmp_path / "a", quick=True, seed=5)
    datasets.collect("objects10", tmp_path / "b", quick=True, seed=5)
    datasets.collect("objects10", tmp_path / "c", quick=True, seed=6)
    a, b, c = digests(tmp_path / "a"), digests(tmp_path / "b"), digests(tmp_path / "c")
    assert len(a) == 10 * 2 + 1 and m.complete and m.n_episodes == 20
    assert a == b
    episode_files = [k for k in a if k.endswith(".npz")]
    assert all(a[k] != c[k] for k in episode_files)
    # the manifest's recorded hashes are the files' hashes
    assert {e["file"]: e["sha256"] for e in m.episodes} == {k: a[k] for k in episode_files}


def test_episodes_run_out_of_order_give_the_same_files(fake, tmp_path):
    # an episode map that runs the episodes last first (as a pool may finish them) but yields them in order
    def backwards(fn, jobs):
        return iter([fn(job) for job in reversed(jobs)][::-1])

    datasets.collect("bottles5", tmp_path / "serial", quick=True, seed=2)
    datasets.collect("bottles5", tmp_path / "mapped", quick=True, seed=2, episode_map=backwards)
    assert digests(tmp_path / "mapped") == digests(tmp_path / "serial")


def test_episode_seeds_follow_seedsequence_spawn():
    seeds = datasets.episode_seeds("objects10", 3, 5)
    root = np.random.SeedSequence([3, __import__("zlib").crc32(b"objects10")])
    expected = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in root.spawn(5)]
    assert seeds == expected
    assert len(set(seeds)) == 5
    assert datasets.episode_seeds("bottles5", 3, 5) != seeds
    assert datasets.episode_seeds("objects10", 3, 8)[:5] == seeds   # prefix-stable: resuming keeps seeds


def test_interrupted_collection_resumes_to_identical_dataset(monkeypatch, tmp_path):
    reference = FakeGrasp()
    monkeypatch.setattr(datasets, "_grasp_module", lambda: reference)
    datasets.collect("bottles5", tmp_path / "whole", quick=True, seed=1)

    crashing = FakeGrasp(fail_after=7)
    monkeypatch.setattr(datasets, "_grasp_module", lambda: crashing)
    with pytest.raises(RuntimeError, match="simulated crash"):
        datasets.collect("bottles5", tmp_path / "resumed", quick=True, seed=1)
    names = sorted(p.name for p in (tmp_path / "resumed").iterdir())
    manifest = datasets.read_manifest(tmp_path / "resumed")
    assert len(manifest.episodes) == 7 and not manifest.complete
    # only complete episodes and the manifest: no temporaries, no unlisted files
    assert names == sorted([e["file"] for e in manifest.episodes] + [datasets.MANIFEST_NAME])
    with pytest.raises(datasets.DatasetError, match="incomplete"):
        datasets.load("bottles5", tmp_path / "resumed")

    resume = FakeGrasp()
    monkeypatch.setattr(datasets, "_grasp_module", lambda: resume)
    final = datasets.collect("bottles5", tmp_path / "resumed", quick=True, seed=1)
    assert len(resume.calls) == 20 - 7                      # nothing collected twice
    assert [e["index"] for e in final.episodes] == list(range(20))
    assert digests(tmp_path / "resumed") == digests(tmp_path / "whole")
    again = FakeGrasp()
    monkeypatch.setattr(datasets, "_grasp_module", lambda: again)
    datasets.collect("bottles5", tmp_path / "resumed", quick=True, seed=1)
    assert again.calls == []


def test_corrupt_or_missing_episode_file_is_named(fake, tmp_path):
    manifest = datasets.collect("objects10", tmp_path, quick=True, seed=0)
    victim = tmp_path / manifest.episodes[4]["file"]
    original = victim.read_bytes()
    victim.write_bytes(original[: len(original) // 2])
    with pytest.raises(datasets.DatasetFileError, match=victim.name):
        datasets.load("objects10", tmp_path)
    with pytest.raises(datasets.DatasetFileError, match=victim.name):
        datasets.ensure("objects10", tmp_path, quick=True, seed=0)
    with pytest.raises(datasets.DatasetFileError, match=victim.name):
        datasets.collect("objects10", tmp_path, quick=True, seed=0)
    with pytest.warns(UserWarning, match=victim.name):
        datasets.collect("objects10", tmp_path, quick=True, seed=0, repair=True)
    assert victim.read_bytes() == original                 # deterministic: the repair is the original
    other = tmp_path / manifest.episodes[9]["file"]
    other.unlink()
    with pytest.raises(datasets.DatasetFileError, match=f"{other.name} is missing"):
        datasets.load("objects10", tmp_path)


def test_config_mismatch_is_reported(fake, tmp_path):
    datasets.collect("objects10", tmp_path, quick=True, seed=0)
    with pytest.raises(datasets.DatasetConfigError, match="grasps_per_class: on disk 2, requested 5"):
        datasets.ensure("objects10", tmp_path, quick=False, seed=0)
    with pytest.raises(datasets.DatasetConfigError, match="seed: on disk 0, requested 3"):
        datasets.collect("objects10", tmp_path, quick=True, seed=3)
    with pytest.raises(datasets.DatasetConfigError,
                       match="dataset: on disk 'objects10', requested 'bottles5'"):
        datasets.ensure("bottles5", tmp_path, quick=True, seed=0)


def test_ensure_collects_once_then_reuses(fake, tmp_path):
    first = datasets.ensure("objects10", tmp_path, quick=True, seed=2)
    n_calls = len(fake.calls)
    assert n_calls == 20
    second = datasets.ensure("objects10", tmp_path, quick=True, seed=2)
    assert len(fake.calls) == n_calls
    assert np.array_equal(first.tactile, second.tactile)


def test_load_gives_the_generated_arrays_and_drops_failed_grasps(fake, tmp_path):
    manifest = datasets.collect("objects10", tmp_path, quick=True, seed=0)
    # 2 grasps per class go round the instances: class k grasps instance 0 then instance 1
    assert [e["object"] for e in manifest.episodes] == [f"{c}_{k}" for c in CLASSES10 for k in (0, 1)]
    assert manifest.n_failed == 1                            # the one grasp of NEVER_LIFTED
    doc = json.loads((tmp_path / datasets.MANIFEST_NAME).read_text())
    assert doc["n_failed"] == 1 and doc["complete"] and doc["class_names"] == CLASSES10

    ds = datasets.load("objects10", tmp_path)
    assert ds.n_episodes == 19 and ds.n_failed_dropped == 1
    assert NEVER_LIFTED not in [ds.object_names[o] for o in ds.objects]
    full = datasets.load("objects10", tmp_path, include_failed=True)
    assert full.n_episodes == 20 and not full.lifted[7] and full.lifted.sum() == 19
    assert full.object_names[full.objects[7]] == NEVER_LIFTED and full.labels[7] == 3
    assert full.labels.tolist() == [k // 2 for k in range(20)]

    for e in range(full.n_episodes):
        entry = manifest.episodes[e]
        expect = make_episode(entry["object"], seed=entry["seed"], individual=entry["individual"],
                              rate_hz=25.0, window="contact_to_lift", hold_s=4.0, camera=True)
        assert np.array_equal(full.episode_tactile(e), expect.tactile_reading)
        assert np.array_equal(full.episode_tactile(e, truth=True), expect.tactile_n)
        assert np.array_equal(full.depth_m[e], expect.depth_m[0])
        assert np.array_equal(full.rgb[e], expect.rgb[0])
        assert np.array_equal(full.joint_pos_rad[e], expect.joint_pos_rad)
        assert full.class_names[full.labels[e]] == entry["object"].rsplit("_", 1)[0] == entry["object_class"]
    assert full.infos[5] == {"contact_time_s": 0.25, "light": {"rgb": [0.5, 0.5, 0.5]}, "model": "<object>"}
    lengths = np.diff(full.episode_offsets)
    assert np.array_equal(full.sequence_ids, np.repeat(np.arange(20), lengths))
    assert np.array_equal(full.frame_labels, full.labels[full.sequence_ids])
    assert full.n_frames == lengths.sum() == sum(e["n_tactile_frames"] for e in manifest.episodes)


def test_newest_camera_frame_pairs_each_tactile_frame_with_the_last_frame_taken_by_then(fake, tmp_path):
    datasets.collect("objects10", tmp_path, quick=True, seed=0)
    ds = datasets.load("objects10", tmp_path, camera_frame="newest")
    plain = datasets.load("objects10", tmp_path)
    assert np.array_equal(ds.depth_m, plain.depth_m) and np.array_equal(ds.tactile, plain.tactile)
    cams_before = 0
    for e in range(ds.n_episodes):
        entry_file = tmp_path / ds.files[e]
        with np.load(entry_file) as npz:
            cam_t, tac_t, depth, rgb = npz["camera_t_s"], npz["tactile_t_s"], npz["depth_m"], npz["rgb"]
        rows = slice(ds.episode_offsets[e], ds.episode_offsets[e + 1])
        index = ds.frame_camera_index[rows] - cams_before
        for k, t in enumerate(tac_t):  # cameras at 0 and 0.1 s, tactile every 40 ms
            assert cam_t[index[k]] <= t + 1e-12 and (index[k] + 1 == len(cam_t) or cam_t[index[k] + 1] > t + 1e-12)
            assert np.array_equal(ds.camera_depth_m[cams_before + index[k]], depth[index[k]])
            assert np.array_equal(ds.camera_rgb[cams_before + index[k]], rgb[index[k]])
        assert len(set(index.tolist())) == 2 if tac_t[-1] >= 0.1 else 1
        cams_before += len(cam_t)
    assert plain.frame_camera_index is None
    with pytest.raises(ValueError, match="'newest'"):
        datasets.load("objects10", tmp_path, camera_frame="last")


def test_bottles_labels_and_dictionary_shape(fake, tmp_path):
    datasets.collect("bottles5", tmp_path / "b", quick=True, seed=0)
    b = datasets.load("bottles5", tmp_path / "b")
    assert b.class_names == ["empty", "full"] and b.depth_m is None
    names = [b.object_names[o] for o in b.objects]
    assert b.n_episodes == 10 * 2 and len(set(names)) == 10
    assert all(b.class_names[lab] == n.split("_")[1] for lab, n in zip(b.labels, names))

    datasets.collect("dictionary15", tmp_path / "d", quick=True, seed=0)
    d = datasets.load("dictionary15", tmp_path / "d")
    assert d.n_episodes == 15 * 3                          # several individuals per object, quick size too
    assert np.all(np.diff(d.episode_offsets) == 1000)      # 4 s x 250 Hz
    assert np.array_equal(d.individuals, np.tile([0, 1, 2], 15))
    manifest = datasets.read_manifest(tmp_path / "d")
    assert all(e["n_camera_frames"] == 1 for e in manifest.episodes)
    # the loaded dataset is what the dictionary learners read
    from agents.cues import dictionary_arrays

    arrays = dictionary_arrays(d)
    assert arrays["pressure"].shape == (15, 3, 1000, 4)
    e = manifest.episodes[3 * 7 + 1]                        # object 7, individual 1
    expect = make_episode(e["object"], seed=e["seed"], individual=1, rate_hz=250.0, window="hold",
                          hold_s=4.0, camera=True)
    assert np.allclose(arrays["pressure"][7, 1], expect.tactile_reading.sum(axis=(2, 3)))
    assert np.allclose(arrays["t_s"][-1], 999 / 250.0)


def test_unknown_dataset_lists_valid_ones(tmp_path):
    with pytest.raises(ValueError, match="bottles5, dictionary15, objects10"):
        datasets.collect("objects11", tmp_path)


def test_progress_wraps_the_pending_episodes(fake, tmp_path):
    seen = {}

    def progress(iterable, total=None, desc=""):
        seen.update(total=total, desc=desc)
        return iterable

    datasets.collect("objects10", tmp_path, quick=True, seed=0, progress=progress)
    assert seen == {"total": 20, "desc": "collect objects10"}


def test_crash_between_episode_file_and_manifest_leaves_a_resumable_directory(fake, monkeypatch, tmp_path):
    datasets.collect("bottles5", tmp_path / "whole", quick=True, seed=4)
    real_write = datasets._write_manifest
    calls = []

    def crash_on_fifth(directory, manifest):
        calls.append(len(manifest.episodes))
        if len(calls) == 5:
            raise KeyboardInterrupt("killed while writing the manifest")
        real_write(directory, manifest)

    monkeypatch.setattr(datasets, "_write_manifest", crash_on_fifth)
    with pytest.raises(KeyboardInterrupt):
        datasets.collect("bottles5", tmp_path / "cut", quick=True, seed=4)
    monkeypatch.setattr(datasets, "_write_manifest", real_write)
    # episode 4's file exists but the manifest lists 4 episodes; a stale temporary is cleaned up too
    assert len(datasets.read_manifest(tmp_path / "cut").episodes) == 4
    (tmp_path / "cut" / ".0007_bottle4_full_i0_g1.npz.x1y2.tmp").write_bytes(b"half")
    datasets.collect("bottles5", tmp_path / "cut", quick=True, seed=4)
    assert digests(tmp_path / "cut") == digests(tmp_path / "whole")


@pytest.mark.slow
def test_real_grasp_episodes_are_stored_exactly(tmp_path):
    """With the physics: a quick bottles5 collection loads back as the episodes that produced it."""
    hand = pytest.importorskip("agents.grasp")
    manifest = datasets.collect("bottles5", tmp_path, quick=True, seed=0)
    ds = datasets.load("bottles5", tmp_path, include_failed=True)
    assert ds.n_episodes == manifest.n_episodes == 20
    entry = manifest.episodes[3]
    again = hand.run_grasp_episode(entry["object"], seed=entry["seed"], individual=entry["individual"],
                                   tactile_rate_hz=25.0, window=manifest.config["window"], camera=False,
                                   hold_s=datasets._episode_hold_s(manifest.config, entry["seed"]),
                                   settings=hand.GraspSettings(**manifest.config["hand"]))
    assert np.array_equal(ds.episode_tactile(3), again.tactile_reading)
    assert np.array_equal(ds.episode_tactile(3, truth=True), again.tactile_n)
    assert ds.class_names == ["empty", "full"] and ds.labels[3] == 1        # bottle1_full, second grasp
    assert bool(ds.lifted[3]) == again.lifted


# -- the manifest's own hash, the writing lock ---------------------------------------------------------------

def _edit_manifest(directory: Path, edit) -> None:
    path = directory / datasets.MANIFEST_NAME
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")


@pytest.mark.parametrize("edit", [
    lambda doc: [e.__setitem__("label", 0) for e in doc["episodes"]],        # every label 0: accuracy 1.000
    lambda doc: [e.__setitem__("lifted", False) for e in doc["episodes"]],   # every grasp failed: 0 frames
    lambda doc: doc["config"].__setitem__("tactile_rate_hz", 50.0),
    lambda doc: doc["class_names"].reverse(),
], ids=["labels", "lifted", "config", "class_names"])
def test_an_edited_manifest_is_detected_and_repair_rebuilds_it(fake, tmp_path, edit):
    datasets.collect("objects10", tmp_path, quick=True, seed=0)
    before = digests(tmp_path)
    _edit_manifest(tmp_path, edit)
    with pytest.raises(datasets.DatasetFileError, match="was changed after it was written.*--repair"):
        datasets.load("objects10", tmp_path)
    with pytest.raises(datasets.DatasetFileError, match="was changed after it was written"):
        datasets.ensure("objects10", tmp_path, quick=True, seed=0)
    with pytest.warns(UserWarning, match="collecting every episode again"):
        datasets.collect("objects10", tmp_path, quick=True, seed=0, repair=True)
    assert digests(tmp_path) == before      # deterministic: the repaired directory is the original


def test_a_corrupt_episode_names_the_repair_flag(fake, tmp_path):
    manifest = datasets.collect("bottles5", tmp_path, quick=True, seed=0)
    (tmp_path / manifest.episodes[1]["file"]).write_bytes(b"truncated")
    for call in (lambda: datasets.load("bottles5", tmp_path),
                 lambda: datasets.collect("bottles5", tmp_path, quick=True, seed=0)):
        with pytest.raises(datasets.DatasetFileError, match="testbed collect bottles5 --quick --dir .* --repair"):
            call()


@pytest.mark.parametrize("text", ["{", "[]", json.dumps({"format_version": datasets.FORMAT_VERSION}), ""],
                         ids=["truncated", "list", "fields", "empty"])
def test_a_malformed_manifest_is_a_dataset_error(fake, tmp_path, text):
    (tmp_path / datasets.MANIFEST_NAME).write_text(text)
    with pytest.raises(datasets.DatasetFileError, match="manifest"):
        datasets.load("objects10", tmp_path)


def test_manifest_hash_covers_its_content_and_dataset_errors_share_the_root():
    from common.errors import DatasetError, TestbedError

    assert issubclass(datasets.DatasetFileError, DatasetError) and issubclass(DatasetError, TestbedError)
    doc = {"format_version": 2, "episodes": [{"label": 1}], "n_failed": 0}
    same = json.loads(json.dumps(doc))
    same["episodes"][0]["label"] = 0
    assert datasets._content_sha256(doc) != datasets._content_sha256(same)
    assert datasets._content_sha256({**doc, "content_sha256": "x"}) == datasets._content_sha256(doc)


def test_a_second_writer_gets_a_clear_error_and_a_dead_writers_lock_is_taken_over(fake, tmp_path):
    import subprocess
    import sys

    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / datasets.LOCK_NAME).write_text(f"{sleeper.pid}\n")
        with pytest.raises(datasets.DatasetLockedError, match=f"being written by process {sleeper.pid}"):
            datasets.collect("bottles5", tmp_path, quick=True, seed=0)
        assert not (tmp_path / datasets.MANIFEST_NAME).exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    # the writer is gone: its lock is stale and taken over; the finished collection releases it
    manifest = datasets.collect("bottles5", tmp_path, quick=True, seed=0)
    assert manifest.complete
    assert not (tmp_path / datasets.LOCK_NAME).exists()


def test_the_lock_is_released_when_collection_fails(fake, tmp_path):
    fake.fail_after = 1
    with pytest.raises(RuntimeError):
        datasets.collect("bottles5", tmp_path, quick=True, seed=0)
    assert not (tmp_path / datasets.LOCK_NAME).exists()


# -- the episodes' sensor streams ----------------------------------------------------------------------------

def test_manifest_records_the_streams_and_other_streams_are_refused_by_name(fake, tmp_path):
    m = datasets.collect("objects10", tmp_path / "d", quick=True, seed=0, streams=["tactile.rate_hz=12.5"])
    assert m.config["stream_overrides"] == ["tactile.rate_hz=12.5"]
    assert m.config["streams"]["tactile"]["rate_hz"] == 12.5
    on_disk = datasets.read_manifest(tmp_path / "d")
    assert on_disk.config["streams"] == m.config["streams"]
    # the episodes were made with the overridden stream
    assert all(e["n_tactile_frames"] >= 4 for e in m.episodes)
    for streams in ([], ["tactile.rate_hz=25"]):
        with pytest.raises(datasets.DatasetConfigError,
                           match=r"streams\.tactile\.rate_hz: on disk 12\.5, requested 25"):
            datasets.ensure("objects10", tmp_path / "d", quick=True, seed=0, streams=streams)
    # the same streams reuse the data, nothing is simulated again
    calls = len(fake.calls)
    ds = datasets.ensure("objects10", tmp_path / "d", quick=True, seed=0, streams=["tactile.rate_hz=12.5"])
    assert len(fake.calls) == calls and ds.n_episodes > 0


def test_an_unknown_stream_is_a_config_error_naming_the_valid_ones(fake, tmp_path):
    with pytest.raises(datasets.errors.ConfigError, match="unknown stream 'depth'.*tactile"):
        datasets.collect("bottles5", tmp_path / "b", quick=True, streams=["depth.rate_hz=5"])
    assert not (tmp_path / "b" / datasets.MANIFEST_NAME).exists()


def test_data_of_an_older_format_names_the_version_and_what_to_do(fake, tmp_path):
    datasets.collect("bottles5", tmp_path / "old", quick=True, seed=0)
    path = tmp_path / "old" / datasets.MANIFEST_NAME
    doc = json.loads(path.read_text())
    doc["format_version"] = 3
    path.write_text(json.dumps(doc))
    with pytest.raises(datasets.DatasetConfigError, match="format version 3, this testbed reads 4.*collect the dataset "
                                                          "again in an empty directory"):
        datasets.load("bottles5", tmp_path / "old")
