"""The recorder writes what it is given, at the sim times it is given, and nothing half-done."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader

import sim  # noqa: F401  (sets MUJOCO_GL before anything renders)
from sim.recorder import Recorder, _relative_poses, blueprint_for, body_entity_paths, read_recording

# A two-link pendulum with a jointless tool body, a free ball and a floor; the geoms cover every
# primitive type the recorder translates, a material colour and a hidden collision geom (group 3).
XML = """
<mujoco model="chain">
  <option timestep="0.002"/>
  <asset>
    <material name="red" rgba="1 0 0 1"/>
    <mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1" scale=".05 .05 .05"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.2 0.3 0.4 1"/>
    <body name="upper" pos="0 0 1" euler="10 0 0">
      <joint name="j1" type="hinge" axis="0 1 0"/>
      <geom name="upper_vis" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" material="red"/>
      <geom name="upper_col" type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" group="3"/>
      <body name="lower" pos="0.3 0 0" euler="0 0 30">
        <joint name="j2" type="hinge" axis="0 1 0"/>
        <geom name="lower_box" type="box" size="0.05 0.04 0.03" pos="0.1 0 0" rgba="0 1 0 1"/>
        <geom name="lower_cyl" type="cylinder" size="0.02 0.05"/>
        <geom name="lower_ell" type="ellipsoid" size="0.1 0.02 0.03"/>
        <body name="tool" pos="0.2 0.01 0" euler="0 20 0">
          <geom name="tool_mesh" type="mesh" mesh="tet"/>
        </body>
      </body>
    </body>
    <body name="ball" pos="1 0 0.5">
      <freejoint/>
      <geom name="ball_geom" type="sphere" size="0.05" rgba="0 0 1 0.5"/>
    </body>
  </worldbody>
</mujoco>
"""

BODY_PATHS = {
    "upper": "world/upper",
    "lower": "world/upper/lower",
    "tool": "world/upper/lower/tool",
    "ball": "world/ball",
}


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(XML)


def _quat_to_mat(q_xyzw: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.array([q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]], dtype=np.float64))
    return m.reshape(3, 3)


def _run(model, path, n_steps, batch_rows, rng):
    """Step the chain with random torques, recording bodies and a scalar every step."""
    data = mujoco.MjData(model)
    data.qvel[:2] = [3.0, -2.0]  # rad/s, enough to swing the chain visibly within 25 steps
    times, xpos, xquat = [], [], []
    with Recorder(path, app_id="test", batch_rows=batch_rows) as rec:
        rec.log_model(model)
        for _ in range(n_steps):
            data.ctrl[:] = 0.0
            data.qfrc_applied[:2] = rng.normal(0.0, 1.0, 2)  # N m
            mujoco.mj_step(model, data)
            rec.set_time(data.time)
            rec.log_bodies(model, data)
            times.append(data.time)
            xpos.append(data.xpos.copy())
            xquat.append(data.xquat.copy())
    return np.array(times), np.array(xpos), np.array(xquat)


def test_body_paths_follow_the_kinematic_tree(model):
    paths = body_entity_paths(model)
    assert paths[0] == "world"
    assert {model.body(i).name: paths[i] for i in range(1, model.nbody)} == BODY_PATHS
    assert body_entity_paths(model, root="/scene/")[3] == "scene/upper/lower/tool"


def test_body_path_names_are_sanitised_and_unique():
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body name="a/b c"><geom size=".1"/></body>'
        '<body name="a_b_c"><geom size=".1"/></body><body><geom size=".1"/></body></worldbody></mujoco>'
    )
    assert body_entity_paths(m) == ["world", "world/a_b_c", "world/a_b_c_2", "world/body_3"]


def test_relative_poses_equal_model_offsets_at_rest(model):
    # At qpos0 every hinge is at zero, so each body sits at its MJCF offset from its parent.
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    from sim.recorder import _make_layout

    layout = _make_layout(model, "world")
    t_rel, q_rel = _relative_poses(data.xpos, data.xquat, data.xmat, layout)
    # A batch of steps gives the same poses row by row.
    t_batch, q_batch = _relative_poses(
        np.stack([data.xpos] * 3), np.stack([data.xquat] * 3), np.stack([data.xmat] * 3), layout)
    np.testing.assert_array_equal(t_batch[2], t_rel)
    np.testing.assert_array_equal(q_batch[1], q_rel)
    for k, b in enumerate(layout.body_ids):
        if model.body(b).name == "ball":  # free joint: its qpos0 is the body pose itself
            continue
        np.testing.assert_allclose(t_rel[k], model.body_pos[b], atol=1e-12)
        q = model.body_quat[b]
        np.testing.assert_allclose(q_rel[k], [q[1], q[2], q[3], q[0]], atol=1e-12)


def test_bodies_read_back_at_every_step_with_world_poses(model, tmp_path):
    n_steps = 25
    out = tmp_path / "chain.rrd"
    # 8-row batches: three full batches and a partial one sent by close().
    times, xpos, xquat = _run(model, out, n_steps, batch_rows=8, rng=np.random.default_rng(7))
    logs = read_recording(out)

    expected_geoms = {
        "world/geoms/floor",
        "world/upper/geoms/upper_vis",
        "world/upper/lower/geoms/lower_box",
        "world/upper/lower/geoms/lower_cyl",
        "world/upper/lower/geoms/lower_ell",
        "world/upper/lower/tool/geoms/tool_mesh",
        "world/ball/geoms/ball_geom",
    }
    geoms = {p for p in logs if "/geoms/" in p}
    assert geoms == expected_geoms  # the group-3 collision capsule is not drawn

    world_pose = {}
    for _name, path in BODY_PATHS.items():
        log = logs[path]
        assert log.n_rows == n_steps
        np.testing.assert_allclose(log.times_s, times, rtol=0, atol=1e-9)
        world_pose[path] = (log.translations(), log.quaternions())

    # Compose parent-relative poses down the path; the result must be MuJoCo's world pose.
    for name, path in BODY_PATHS.items():
        b = model.body(name).id
        for step in (0, 11, n_steps - 1):
            pos, rot = np.zeros(3), np.eye(3)
            parts = path.split("/")
            for depth in range(2, len(parts) + 1):
                t, q = world_pose["/".join(parts[:depth])]
                pos = pos + rot @ t[step]
                rot = rot @ _quat_to_mat(q[step])
            np.testing.assert_allclose(pos, xpos[step, b], atol=2e-6)
            mat = np.zeros(9)
            mujoco.mju_quat2Mat(mat, xquat[step, b])
            np.testing.assert_allclose(rot, mat.reshape(3, 3), atol=2e-6)

    # A body whose parent is the world carries data.xpos itself.
    ball = model.body("ball").id
    np.testing.assert_allclose(logs["world/ball"].translations(), xpos[:, ball], atol=1e-6)
    # The chain actually moved, so the check above is not comparing constants.
    assert np.ptp(xpos[:, model.body("tool").id, 2]) > 1e-3


def test_static_geometry_sizes_colours_and_poses(model, tmp_path):
    out = tmp_path / "geom.rrd"
    with Recorder(out, app_id="test") as rec:
        rec.log_model(model)
    logs = read_recording(out)

    box = logs["world/upper/lower/geoms/lower_box"].static
    np.testing.assert_allclose(box["Boxes3D:half_sizes"], [[0.05, 0.04, 0.03]], rtol=1e-6)
    np.testing.assert_array_equal(box["Boxes3D:colors"], [0x00FF00FF])  # rgba 0 1 0 1 packed
    np.testing.assert_allclose(box["Transform3D:translation"], [[0.1, 0.0, 0.0]], atol=1e-7)

    cap = logs["world/upper/geoms/upper_vis"].static
    # fromto 0..0.3 m along x: a 0.3 m capsule, shifted by half its length to start at the origin.
    np.testing.assert_allclose(cap["Capsules3D:lengths"], [0.3], rtol=1e-6)
    np.testing.assert_allclose(cap["Capsules3D:radii"], [0.03], rtol=1e-6)
    np.testing.assert_allclose(cap["Capsules3D:translations"], [[0.0, 0.0, -0.15]], atol=1e-7)
    np.testing.assert_array_equal(cap["Capsules3D:colors"], [0xFF0000FF])  # from material "red"
    np.testing.assert_allclose(cap["Transform3D:translation"], [[0.15, 0.0, 0.0]], atol=1e-7)
    # The drawn capsule's end points, mapped into the body frame, are the MJCF fromto points.
    rot = _quat_to_mat(cap["Transform3D:quaternion"][0])
    start = cap["Transform3D:translation"][0] + rot @ cap["Capsules3D:translations"][0]
    end = start + rot @ np.array([0.0, 0.0, cap["Capsules3D:lengths"][0]])
    ends = sorted([start.tolist(), end.tolist()])
    np.testing.assert_allclose(ends, [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]], atol=1e-6)

    floor = logs["world/geoms/floor"].static
    np.testing.assert_allclose(floor["Boxes3D:half_sizes"], [[5.0, 5.0, 0.001]], rtol=1e-6)
    np.testing.assert_allclose(floor["Boxes3D:centers"], [[0.0, 0.0, -0.001]], rtol=1e-6)

    ball = logs["world/ball/geoms/ball_geom"].static
    np.testing.assert_allclose(ball["Ellipsoids3D:half_sizes"], [[0.05] * 3], rtol=1e-6)
    np.testing.assert_array_equal(ball["Ellipsoids3D:colors"], [0x0000FF80])  # alpha 0.5 -> 128

    mesh = logs["world/upper/lower/tool/geoms/tool_mesh"].static
    m_id = model.geom("tool_mesh").dataid[0]
    va, vn = model.mesh_vertadr[m_id], model.mesh_vertnum[m_id]
    np.testing.assert_allclose(mesh["Mesh3D:vertex_positions"], model.mesh_vert[va : va + vn], atol=1e-7)
    assert mesh["Mesh3D:triangle_indices"].shape == (model.mesh_facenum[m_id], 3)
    np.testing.assert_allclose(np.linalg.norm(mesh["Mesh3D:vertex_normals"], axis=1), 1.0, atol=1e-6)


def test_skipped_bodies_leave_their_subtree_out(model, tmp_path):
    out = tmp_path / "skip.rrd"
    data = mujoco.MjData(model)
    with Recorder(out, app_id="test") as rec:
        rec.log_model(model, skip_bodies="lower")  # one name, as a plain string
        for _step in range(3):
            mujoco.mj_step(model, data)
            rec.set_time(data.time)
            rec.log_bodies(model, data)
    logs = read_recording(out)
    assert not [p for p in logs if p.startswith("world/upper/lower")]
    assert logs["world/upper"].n_rows == 3 and logs["world/ball"].n_rows == 3

    with pytest.raises(ValueError, match="'wrist'"):
        Recorder(tmp_path / "bad.rrd", app_id="test").log_model(model, skip_bodies=["wrist"])


@pytest.mark.parametrize("batch_rows", [1, 2, 128])
def test_scalars_read_back_with_their_times_and_names(tmp_path, batch_rows):
    out = tmp_path / "scalars.rrd"
    times_s = [0.0, 0.1, 0.25, 1.5, 1.5]  # two rows at one time keep their order
    values = [[1.0, -2.0], [3.5, 1e-9], [np.pi, 2.0], [0.0, -0.0], [7.0, 8.0]]
    with Recorder(out, app_id="test", batch_rows=batch_rows) as rec:
        for t, v in zip(times_s, values):
            rec.set_time(t)
            rec.log_scalars("metrics/pair", v, names=["left", "right"])
            rec.log_scalars("metrics/dict", {"err": v[0]})
    logs = read_recording(out)
    pair = logs["metrics/pair"]
    np.testing.assert_allclose(pair.times_s, times_s, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(pair.scalars(), values)  # float64 end to end: exact
    assert pair.static["SeriesLines:names"] == ["left", "right"]
    assert logs["metrics/dict"].static["SeriesLines:names"] == ["err"]
    np.testing.assert_array_equal(logs["metrics/dict"].scalars()[:, 0], [v[0] for v in values])


def test_scalars_reject_a_wrong_number_of_names(tmp_path):
    with Recorder(tmp_path / "names.rrd", app_id="test") as rec:
        with pytest.raises(ValueError, match="2 names for 3 values"):
            rec.log_scalars("metrics/x", [1.0, 2.0, 3.0], names=["a", "b"])


def test_images_depth_segmentation_and_tensors_read_back_exactly(tmp_path):
    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 256, size=(7, 9, 3), dtype=np.uint8)
    rgba = rng.integers(0, 256, size=(4, 5, 4), dtype=np.uint8)
    depth_m = rng.uniform(0.1, 3.0, size=(6, 8))  # float64 in, float32 stored
    seg = rng.integers(-1, 40, size=(5, 6))
    seg[0, :2] = [-1, 0]  # MuJoCo's background id next to object 0
    taxels = rng.normal(size=(3, 8, 3))
    weights = np.array([0.1, 0.6, 0.3])
    out = tmp_path / "images.rrd"
    with Recorder(out, app_id="test") as rec:
        rec.set_time(0.04)
        rec.log_image("sensors/rgb", rgb)
        rec.log_image("sensors/rgba", rgba)
        rec.log_depth("sensors/depth", depth_m)
        rec.log_segmentation("sensors/seg", seg)
        rec.log_tensor("sensors/tactile/f1", taxels)
        rec.log_bar_chart("learners/ens/weights", weights)
        rec.log_points2d("sensors/vision/hand", [[10.5, 20.0], [1.0, 2.0]], radii=3.0)
        rec.log_text("learners/ens/log", "switched to model 2", level="WARN")
        rec.log_static_text("config", "seed: 1")
    logs = read_recording(out)

    (got_rgb,) = logs["sensors/rgb"].images()
    np.testing.assert_array_equal(got_rgb, rgb)
    (got_rgba,) = logs["sensors/rgba"].images()
    np.testing.assert_array_equal(got_rgba, rgba)
    (got_depth,) = logs["sensors/depth"].images()
    assert got_depth.dtype == np.float32 and got_depth.shape == (6, 8)
    np.testing.assert_array_equal(got_depth, depth_m.astype(np.float32))
    assert logs["sensors/depth"].columns["DepthImage:meter"][0].tolist() == [1.0]
    (got_seg,) = logs["sensors/seg"].images()
    np.testing.assert_array_equal(got_seg, np.maximum(seg, 0))
    (got_taxels,) = logs["sensors/tactile/f1"].tensors()
    np.testing.assert_array_equal(got_taxels, taxels)
    (got_w,) = logs["learners/ens/weights"].tensors()
    np.testing.assert_array_equal(got_w, weights)
    np.testing.assert_array_equal(logs["sensors/vision/hand"].columns["Points2D:positions"][0],
                                  [[10.5, 20.0], [1.0, 2.0]])
    text = logs["learners/ens/log"].columns
    assert text["TextLog:text"][0] == ["switched to model 2"] and text["TextLog:level"][0] == ["WARN"]
    assert logs["config"].static["TextDocument:text"] == ["seed: 1"]
    for path in ("sensors/rgb", "sensors/depth", "learners/ens/weights"):
        np.testing.assert_allclose(logs[path].times_s, [0.04], atol=1e-9)


def test_bad_images_are_refused_with_the_path_named(tmp_path):
    with Recorder(tmp_path / "bad.rrd", app_id="test") as rec:
        with pytest.raises(ValueError, match="sensors/rgb"):
            rec.log_image("sensors/rgb", np.zeros((4, 4, 3)))  # float, not uint8
        with pytest.raises(ValueError, match="sensors/depth"):
            rec.log_depth("sensors/depth", np.zeros((4, 4, 1)))


def test_null_recorder_writes_nothing(model, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = mujoco.MjData(model)
    rec = Recorder(None, app_id="null")
    assert not rec.enabled
    with rec:
        rec.set_time(1.0)
        rec.log_model(model)
        rec.log_bodies(model, data)
        rec.log_scalars("metrics/x", [1.0])
        rec.log_image("sensors/rgb", np.zeros((2, 2, 3), np.uint8))
        rec.log_depth("sensors/depth", np.zeros((2, 2)))
        rec.log_segmentation("sensors/seg", np.zeros((2, 2), int))
        rec.log_tensor("t", np.zeros(3))
        rec.log_points2d("p", np.zeros((1, 2)))
        rec.log_text("l", "x")
        rec.log_bar_chart("b", [1.0])
        rec.log_static_text("s", "x")
        rec.send_blueprint(blueprint_for())
        rec.flush()
    assert list(tmp_path.iterdir()) == []
    assert rec.time_s == 0.0  # a null recorder does not even keep time


def test_exception_in_context_leaves_no_recording(tmp_path):
    out = tmp_path / "runs" / "crash.rrd"
    with pytest.raises(RuntimeError, match="boom"):
        with Recorder(out, app_id="test") as rec:
            for step in range(5):
                rec.set_time(0.1 * step)
                rec.log_scalars("metrics/x", [float(step)])
            rec.flush()  # data has reached the temporary file
            assert len(list(out.parent.iterdir())) == 1
            raise RuntimeError("boom")
    assert list(out.parent.iterdir()) == []  # neither the target nor the temporary file


def test_aborted_run_keeps_the_previous_recording(tmp_path):
    out = tmp_path / "run.rrd"
    with Recorder(out, app_id="test") as rec:
        rec.log_scalars("metrics/x", [1.0])
    before = out.read_bytes()
    with pytest.raises(KeyError):
        with Recorder(out, app_id="test") as rec:
            rec.log_scalars("metrics/x", [2.0])
            raise KeyError("interrupted")
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]


def test_close_leaves_a_complete_file_and_refuses_later_logging(tmp_path):
    out = tmp_path / "done.rrd"
    rec = Recorder(out, app_id="test")
    rec.log_scalars("metrics/x", [1.0])
    assert not out.exists()  # only the temporary file exists while recording
    rec.close()
    rec.close()  # idempotent
    assert [p.name for p in tmp_path.iterdir()] == ["done.rrd"]
    assert read_recording(out)["metrics/x"].scalars().tolist() == [[1.0]]
    with pytest.raises(RuntimeError, match="closed"):
        rec.log_scalars("metrics/x", [2.0])


@pytest.mark.filterwarnings("ignore::sim.recorder.RecordingLayoutWarning")  # only storage is checked
def test_blueprint_is_stored_in_the_file(tmp_path):
    out = tmp_path / "bp.rrd"
    bp = blueprint_for(
        plots=["metrics/aer", {"name": "wrench", "paths": ["sensors/wrench/force", "sensors/wrench/torque"]}],
        text_logs=["learners/log"],
        bar_charts=["learners/ens/weights"],
    )
    with Recorder(out, app_id="bp-test") as rec:
        rec.send_blueprint(bp)
        rec.log_scalars("metrics/aer", [0.5])
    reader = RrdReader(str(out))
    assert [b.application_id for b in reader.blueprints()] == ["bp-test"]
    assert len(reader.recordings()) == 1


def test_blueprint_needs_something_to_show():
    with pytest.raises(ValueError):
        blueprint_for(images=(), world=None)


def test_recording_id_is_the_one_given(tmp_path):
    out = tmp_path / "id.rrd"
    with Recorder(out, app_id="app", recording_id="run-42") as rec:
        rec.log_scalars("metrics/x", [1.0])
    (store,) = RrdReader(str(out)).recordings()
    assert (store.application_id, store.recording_id) == ("app", "run-42")


def test_time_starts_at_zero_and_rows_stay_on_the_timeline(tmp_path):
    out = tmp_path / "t0.rrd"
    with Recorder(out, app_id="test") as rec:
        rec.log_scalars("metrics/first", [4.0])  # before any set_time
        rec.set_time(2.0)
        rec.set_time(3.0)  # only the last time before a log counts
        rec.log_scalars("metrics/first", [5.0])
    log = read_recording(out)["metrics/first"]
    assert log.static == {}
    np.testing.assert_array_equal(log.times_s, [0.0, 3.0])
    np.testing.assert_array_equal(log.scalars()[:, 0], [4.0, 5.0])


def test_log_bodies_without_log_model_records_every_body(model, tmp_path):
    out = tmp_path / "bodies.rrd"
    data = mujoco.MjData(model)
    with Recorder(out, app_id="test", batch_rows=1) as rec:
        for _step in range(4):
            mujoco.mj_step(model, data)
            rec.set_time(data.time)
            rec.log_bodies(model, data)
        other = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        with pytest.raises(ValueError, match="bodies"):
            rec.log_bodies(model, mujoco.MjData(other))
    logs = read_recording(out)
    assert {p for p in logs if p.startswith("world")} == set(BODY_PATHS.values())
    assert all(logs[p].n_rows == 4 for p in BODY_PATHS.values())


def test_scalar_rows_of_changing_width_keep_their_order(tmp_path):
    out = tmp_path / "width.rrd"
    reused = np.zeros(2)
    with Recorder(out, app_id="test", batch_rows=3) as rec:
        for step, width in enumerate([2, 2, 3, 2]):
            rec.set_time(0.01 * step)
            reused[:] = step  # the recorder must copy, not keep a view of the caller's array
            rec.log_scalars("metrics/v", np.full(width, float(step)) if width == 3 else reused)
    log = read_recording(out)["metrics/v"]
    np.testing.assert_allclose(log.times_s, [0.0, 0.01, 0.02, 0.03], atol=1e-9)
    assert [row.tolist() for row in log.columns["Scalars:scalars"]] == [
        [0.0, 0.0], [1.0, 1.0], [2.0, 2.0, 2.0], [3.0, 3.0]]


def test_camera_pinhole_from_fovy(tmp_path):
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body name="head" pos="0 0 1">'
        '<camera name="eye" fovy="60" pos="0.05 0 0.1" resolution="64 48"/><geom size=".1"/>'
        '</body></worldbody></mujoco>'
    )
    out = tmp_path / "cam.rrd"
    with Recorder(out, app_id="test") as rec:
        path = rec.log_camera(m, "eye")
        with pytest.raises(ValueError, match="'nose'"):
            rec.log_camera(m, "nose")
    assert path == "world/head/cameras/eye"
    cam = read_recording(out)[path].static
    f_px = 24.0 / np.tan(np.deg2rad(30.0))  # half of 48 px over tan(fovy / 2)
    k = np.asarray(cam["Pinhole:image_from_camera"]).reshape(3, 3).T  # stored column-major
    np.testing.assert_allclose(k, [[f_px, 0, 32.0], [0, f_px, 24.0], [0, 0, 1]], rtol=1e-6)
    np.testing.assert_allclose(cam["Pinhole:resolution"], [[64, 48]])
    np.testing.assert_allclose(cam["Transform3D:translation"], [[0.05, 0.0, 0.1]], atol=1e-7)
    assert Recorder(None, app_id="null").log_camera(m, "eye") is None


@pytest.mark.slow
def test_file_survives_a_viewer_that_never_comes_up(tmp_path, monkeypatch, caplog):
    # No viewer can start here: the viewer sink fails (after rerun's own ~10 s of retries), and
    # the file recording must still be complete.
    import rerun as rr

    spawned = []
    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, **kw: spawned.append(kw))
    out = tmp_path / "live.rrd"
    with Recorder(out, app_id="test", spawn=True) as rec:
        rec.set_time(0.2)
        rec.log_scalars("metrics/x", [3.0])
    assert spawned == [{"connect": False}]
    assert "viewer did not take the recording" in caplog.text
    log = read_recording(out)["metrics/x"]
    assert log.times_s.tolist() == [0.2] and log.scalars().tolist() == [[3.0]]


# ----------------------------------------------------------------------------------------------
# Layouts: every view has data on the timeline the layout opens on
# ----------------------------------------------------------------------------------------------

def test_views_without_data_names_a_plot_whose_data_are_on_another_timeline(tmp_path):
    from sim.recorder import views_without_data

    out = tmp_path / "tl.rrd"
    with Recorder(out, app_id="tl") as rec:
        rec.log_series("metrics/aer/a", np.arange(1, 6), np.linspace(1, 0, 5), names=["AER"], timeline="samples")
        rec.log_series("sensors/x", np.arange(5) * 0.1, np.ones(5), names=["x"])
    logs = read_recording(out)
    good = blueprint_for(plots=[{"name": "AER", "paths": ["metrics/aer"]}], images=(), world=None,
                         timeline="samples")
    wrong_timeline = blueprint_for(plots=[{"name": "AER", "paths": ["metrics/aer"]}], images=(), world=None)
    wrong_path = blueprint_for(plots=[{"name": "x", "paths": ["sensors/y"]}], images=(), world=None)
    assert views_without_data(good, logs) == []
    assert len(views_without_data(wrong_timeline, logs)) == 1
    assert len(views_without_data(wrong_path, logs)) == 1
    index, values = logs["metrics/aer/a"].series("samples")
    assert index.tolist() == [1, 2, 3, 4, 5]
    assert values[:, 0].tolist() == pytest.approx(np.linspace(1, 0, 5).tolist())


def test_babble_layout_views_all_have_data(tmp_path):
    """Every view of the babble layout matches entities with rows on its timeline, the vision
    view holds the camera image and the hand point, and the 3D view is framed on the arm."""
    from scenarios.babble import default_config, quick_config, run
    from scenarios.base import RunContext
    from sim.recorder import views_without_data

    out = tmp_path / "b.rrd"
    config = {**default_config(), **quick_config(), "duration_s": 1.0}
    with Recorder(out, app_id="b") as rec:
        ctx = RunContext(seed=0, recorder=rec, data_dir=tmp_path, show_progress=False)
        run(config, ctx)
        blueprint = rec.blueprint
        lo, hi = rec.world_bounds_m
    logs = read_recording(out)
    assert views_without_data(blueprint, logs) == []
    assert logs["sensors/depth/hand"].n_rows == logs["sensors/vision/hand"].n_rows > 0
    # the arm is about a metre across: the 3D view is framed on it, not on the 10 m floor
    assert 0.2 < float(np.max(hi - lo)) < 3.0


def test_log_stream_data_sends_each_stream_column_wise_with_its_values(tmp_path):
    """A 1 kHz wrench stream arrives as one chunk per entity (not one row per call) and reads
    back equal; the vision pixel is also drawn over the depth image, scaled to its pixels."""
    from rerun.chunk import RrdReader

    from sim.recorder import log_stream_data
    from sim.streams import StreamData

    rng = np.random.default_rng(0)
    t = np.arange(1000) * 1e-3
    wrench = rng.normal(size=(1000, 6))
    hand = np.column_stack([np.linspace(0, 159, 10), np.linspace(0, 119, 10)])
    streams = {
        "wrench": StreamData("wrench", t, t, wrench, wrench, np.ones(1000, bool), ["fx", "fy", "fz", "tx", "ty", "tz"]),
        "depth": StreamData("depth", t[:10], t[:10], np.ones((10, 48, 64)), np.ones((10, 48, 64)), np.ones(10, bool)),
        "vision": StreamData("vision", t[:10], t[:10], hand, hand, np.ones(10, bool), ["u_px", "v_px"]),
    }
    out = tmp_path / "s.rrd"
    with Recorder(out, app_id="s") as rec:
        counts = log_stream_data(rec, streams, ("a", "b", "c", "d"), camera_sizes_px={"vision": (160, 120)})
    assert counts == {"wrench": 1000, "depth": 10, "vision": 10}
    logs = read_recording(out)
    np.testing.assert_allclose(logs["sensors/wrench/force"].scalars(), wrench[:, :3])
    np.testing.assert_allclose(logs["sensors/wrench/torque"].times_s, t, atol=1e-9)
    over_depth = np.concatenate(logs["sensors/depth/hand"].columns["Points2D:positions"])
    np.testing.assert_allclose(over_depth, hand * [64 / 160, 48 / 120], rtol=1e-6)
    temporal = [c for c in RrdReader(str(out)).store().stream().to_chunks()
                if str(c.entity_path).strip("/") == "sensors/wrench/force" and not c.is_static]
    assert len(temporal) == 1


def test_closing_a_recording_whose_layout_has_an_empty_view_warns_naming_the_view(tmp_path):
    from sim.recorder import RecordingLayoutWarning

    with Recorder(tmp_path / "w.rrd", app_id="w") as rec:
        rec.log_series("metrics/aer/a", np.arange(3), np.ones(3), timeline="samples")
        rec.send_blueprint(blueprint_for(plots=[{"name": "AER", "paths": ["metrics/aer"]}], images=(), world=None,
                                         timeline="samples"))
        assert rec.layout_problems() == []
        rec.send_blueprint(blueprint_for(plots=[{"name": "Fig. 5 AER", "paths": ["metrics/aer"]}], images=(),
                                         world=None))  # opens on sim_time, where the AER has no rows
        with pytest.warns(RecordingLayoutWarning, match="Fig. 5 AER"):
            rec.close()


def test_a_bar_chart_stamped_on_a_sequence_timeline_draws_in_a_layout_opening_there(tmp_path):
    out = tmp_path / "b.rrd"
    with Recorder(out, app_id="b") as rec:
        rec.log_series("audit/sums", np.arange(3), np.ones(3), timeline="samples")
        rec.log_bar_chart("audit/acc", [0.1, 0.5], sequence=("samples", 0))
        rec.log_text("audit/notes", "bar 0", sequence=("samples", 0))
        rec.log_bar_chart("audit/later", [1.0])  # after it: on sim_time alone
        rec.send_blueprint(blueprint_for(plots=[{"name": "sums", "paths": ["audit/sums"]}], images=(), world=None,
                                         text_logs=["audit/notes"], bar_charts=["audit/acc"], timeline="samples"))
        assert rec.layout_problems() == []
    timelines = {}
    for chunk in RrdReader(str(out)).store().stream().to_chunks():
        if not chunk.is_static:
            timelines.setdefault(str(chunk.entity_path).strip("/"), set()).update(chunk.timeline_names)
    assert timelines["audit/acc"] == {"sim_time", "samples"}
    assert timelines["audit/notes"] == {"sim_time", "samples"}
    assert timelines["audit/later"] == {"sim_time"}


def test_model_bounds_leave_out_planes_and_with_moving_only_the_static_furniture():
    from sim.recorder import model_bounds

    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="plane" size="0 0 1"/>'
        '<geom name="table" type="box" size=".5 .5 .05" pos="0 0 .4"/>'
        '<body name="ball" pos="1 2 .6"><freejoint/><geom type="sphere" size=".1"/></body>'
        '</worldbody></mujoco>')
    lo, hi = model_bounds(m)
    np.testing.assert_allclose(lo, [-0.5 * np.sqrt(2.01), -0.5 * np.sqrt(2.01), 0.4 - 0.5 * np.sqrt(2.01)], rtol=1e-6)
    assert hi[1] == pytest.approx(2.1)
    lo, hi = model_bounds(m, moving_only=True)  # the ball alone: its bounding sphere
    np.testing.assert_allclose(lo, [0.9, 1.9, 0.5])
    np.testing.assert_allclose(hi, [1.1, 2.1, 0.7])
