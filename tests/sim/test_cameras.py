"""Depth reads metric distance; the vision stream's pixel follows the hand."""

import mujoco
import numpy as np
import pytest

from sim.render import CameraRenderer
from sim.scenes import build_arm_scene

WALL_XML = """
<mujoco>
  <visual><map znear="0.01" zfar="20"/></visual>
  <worldbody>
    <light pos="0 0 3"/>
    <camera name="cam" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="60"/>
    <body name="wall" pos="{d} 0 0" euler="0 0 {yaw}">
      <geom type="box" size="0.01 5 5"/>
    </body>
  </worldbody>
</mujoco>
"""


def _pixel_rays(width, height, fovy_deg):
    # camera looks along +x (world), image u to -y, v to -z; pinhole with square pixels
    f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2)
    u = np.arange(width) + 0.5 - width / 2
    v = np.arange(height) + 0.5 - height / 2
    uu, vv = np.meshgrid(u, v)
    return np.stack([np.full_like(uu, f), -uu, -vv], axis=-1) / f  # unit depth along the optical axis


@pytest.mark.parametrize("distance_m,yaw_deg", [(0.8, 0.0), (2.5, 0.0), (1.2, 30.0)])
def test_depth_of_a_wall_at_a_known_distance(distance_m, yaw_deg):
    model = mujoco.MjModel.from_xml_string(WALL_XML.format(d=distance_m + 0.01, yaw=yaw_deg))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = CameraRenderer(model, width=64, height=48)
    depth = cam.depth(data, "cam")
    cam.close()
    # ray (1, a, b) * z hits the plane n . p = distance, n = (cos yaw, sin yaw, 0): z = distance / (n . ray)
    rays = _pixel_rays(64, 48, 60.0)
    normal = np.array([np.cos(np.deg2rad(yaw_deg)), np.sin(np.deg2rad(yaw_deg)), 0.0])
    # the wall's front face: its centre is 0.01 m (half thickness) in front of the body origin
    plane_offset_m = (distance_m + 0.01) * normal[0] - 0.01
    expected = plane_offset_m / (rays @ normal)
    np.testing.assert_allclose(depth, expected, atol=1e-3)


def test_hand_pixel_follows_the_hand():
    scene = build_arm_scene(np.random.default_rng(0))
    model = scene.model
    data = scene.make_data()
    cam = CameraRenderer(model, width=160, height=120)
    hand_geoms = np.array([i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("hand")])
    qidx = scene.joint_qpos_indices()
    cam_id = model.camera("head_cam").id
    fovy = model.cam_fovy[cam_id]
    f = 0.5 * 120 / np.tan(np.deg2rad(fovy) / 2)
    seen = []
    for elbow in np.linspace(0.4, 1.3, 5):
        data.qpos[qidx] = [-0.6, 0.6, 0.3, elbow]
        mujoco.mj_forward(model, data)
        uv, count = cam.centroid(data, "head_cam", hand_geoms)
        assert count > 0
        # where a pinhole camera images the centre of the hand geoms (expected value only)
        centre = np.mean([data.geom_xpos[g] for g in hand_geoms], axis=0)
        rel = data.cam_xmat[cam_id].reshape(3, 3).T @ (centre - data.cam_xpos[cam_id])
        projected = np.array([80 + f * rel[0] / -rel[2], 60 - f * rel[1] / -rel[2]])
        seen.append((uv, projected))
    cam.close()
    uvs = np.array([s[0] for s in seen])
    proj = np.array([s[1] for s in seen])
    motion, expected_motion = np.diff(uvs, axis=0), np.diff(proj, axis=0)
    norms = np.linalg.norm(motion, axis=1) * np.linalg.norm(expected_motion, axis=1)
    cos = np.sum(motion * expected_motion, axis=1) / norms
    assert np.all(cos > 0.9), cos
    assert np.all(np.linalg.norm(uvs - proj, axis=1) < 8.0)


def test_shared_renderer_without_shadows_draws_the_same_geometry_faster_to_build():
    from sim.render import camera_renderer

    scene = build_arm_scene(np.random.default_rng(0))
    data = scene.make_data()
    plain = camera_renderer(scene.model, 64, 48)
    assert camera_renderer(scene.model, 64, 48) is plain          # one per model and size
    shadowed = camera_renderer(scene.model, 64, 48, shadows=True)
    assert shadowed is not plain
    np.testing.assert_array_equal(plain.depth(data, "head_cam"), shadowed.depth(data, "head_cam"))
    a, b = plain.rgb(data, "head_cam").astype(int), shadowed.rgb(data, "head_cam").astype(int)
    assert np.abs(a - b).max() > 0                              # the shadows are what differs
    assert scene.model.vis.quality.shadowsize > 0               # the model is left as it was


def test_centroid_is_that_of_the_geoms_pixels_in_the_segmentation():
    """The centroid reads the segmentation pass's colour codes without mapping each pixel to its object:
    it must find exactly the pixels the object map (``segmentation``) gives to the geoms, partly in view
    or not at all, and for geoms that are not the hand's."""
    scene = build_arm_scene(np.random.default_rng(0))
    model = scene.model
    data = scene.make_data()
    cam = CameraRenderer(model, width=96, height=72)
    qidx = scene.joint_qpos_indices()
    names = [model.geom(i).name or "" for i in range(model.ngeom)]
    groups = [np.array([i for i, n in enumerate(names) if n.startswith("hand")]),
              np.array([i for i, n in enumerate(names) if n.startswith(("forearm", "upper"))]),
              np.array([0, model.ngeom - 1]), np.array([], dtype=int)]   # the floor and a hidden collision geom
    counts = []
    for pose in ([-0.6, 0.6, 0.3, 0.8], [-0.2, 0.1, -0.4, 1.2], [1.5, -0.5, 1.0, 0.2], [-1.0, 1.2, 0.6, 0.4]):
        data.qpos[qidx] = pose
        mujoco.mj_forward(model, data)
        seg = cam.segmentation(data, "head_cam")
        for ids in groups:
            mask = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(seg[..., 0], ids)
            uv, count = cam.centroid(data, "head_cam", ids)
            assert count == int(mask.sum())
            counts.append(count)
            if count:
                rows, cols = np.nonzero(mask)
                np.testing.assert_array_equal(uv, [cols.mean(), rows.mean()])
            else:
                assert np.all(np.isnan(uv))
    cam.close()
    assert min(counts) == 0 and max(counts) > 50


def _tracked_sweep(tracker: str):
    """The keyboard scene's hand swept 0.25 rad by the shoulder yaw in 4 s (open loop), vision without noise."""
    from sim.run import Run
    from sim.scenes.keyboard import build_keyboard_scene

    scene = build_keyboard_scene(np.random.default_rng(0))
    specs = scene.stream_specs(["vision.noise_std=0", f"vision.tracker={tracker}"])
    specs = {k: specs[k] for k in ("vision", "proprio")}
    data = scene.make_data()
    ctrl0 = data.ctrl.copy()
    run = Run(scene, specs, rng=np.random.default_rng(0), data=data, keep_trace=False)
    yaw = 2  # shoulder_yaw

    def commands(t):
        c = np.tile(ctrl0, (len(t), 1))
        c[:, yaw] += 0.25 * np.clip(np.asarray(t) / 4.0, 0.0, 1.0)
        return c

    run.advance(4.5, commands=commands)
    vis, sensor = run.samples("vision"), run.sensors["vision"]
    run.close()
    return vis, sensor


def test_the_optical_flow_tracker_follows_the_hands_projected_position_on_a_known_motion():
    from sim.sensors.camera import LK_DETECT_INTERVAL, tracker_stats

    vis, sensor = _tracked_sweep("optical_flow")
    value, truth = np.asarray(vis.value, dtype=float), np.asarray(vis.truth, dtype=float)
    assert np.all(vis.valid)
    moved = np.linalg.norm(truth[-1] - truth[0])
    assert moved > 15.0  # px: the sweep moves the hand's projection over a key pitch and a half
    # between two detections (every LK_DETECT_INTERVAL frames) the tracked points' mean moves with the
    # projected hand: its displacement since the detection within 1 px of the truth's
    n = LK_DETECT_INTERVAL
    for d in range(0, len(value), n):
        drift = np.linalg.norm((value[d:d + n] - value[d]) - (truth[d:d + n] - truth[d]), axis=1)
        assert np.max(drift) < 1.0, (d, drift)
    # and it stays on the hand: the set of points differs from the hand site by a few px
    assert np.mean(np.linalg.norm(value - truth, axis=1)) < 6.0
    stats = tracker_stats(sensor)
    assert stats["tracker"] == "optical_flow" and stats["frames"] == len(value)
    assert stats["detections"] == -(-len(value) // n)
    assert stats["mean_px"] == pytest.approx(np.mean(np.linalg.norm(value - truth, axis=1)))


def test_the_segmentation_tracker_gives_the_centroid_and_the_flow_tracker_does_not():
    seg, _ = _tracked_sweep("segmentation")
    flow, _ = _tracked_sweep("optical_flow")
    np.testing.assert_allclose(seg.value, seg.truth)
    assert np.max(np.linalg.norm(np.asarray(flow.value) - np.asarray(seg.value), axis=1)) > 0.5
