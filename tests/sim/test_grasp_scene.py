"""The grasp scene: the object catalogue, instances, friction mixing, extents, the Kinect's depth
geometry, the streams it declares and the pads' cell chain across chunks."""

import mujoco
import numpy as np
import pytest

import sim  # noqa: F401  (headless rendering backend)
from sim.scenes.grasp import (
    CAMERA_NAME,
    CLASS_PALETTES,
    DATASET_OBJECTS,
    DEPTH_SIZE_PX,
    OBJECT_PREFIX,
    KinectCamera,
    build_grasp_scene,
    instance_properties,
    object_class,
    object_extent,
)

CLASSES10 = ["can", "bottle", "box", "ball", "mug", "cone", "spray", "block", "tube", "sponge"]


def test_catalogue_sizes_and_classes():
    assert len(DATASET_OBJECTS["objects10"]) == 30
    assert sorted({object_class(o) for o in DATASET_OBJECTS["objects10"]}) == sorted(CLASSES10)
    assert len(DATASET_OBJECTS["bottles5"]) == 10
    assert {object_class(o) for o in DATASET_OBJECTS["bottles5"]} == {"empty", "full"}
    assert len(DATASET_OBJECTS["dictionary15"]) == 15
    assert {"book", "water_bottle", "flask"} <= set(DATASET_OBJECTS["dictionary15"])
    with pytest.raises(KeyError, match="unknown object"):
        object_class("teapot")



def test_bottles_differ_only_in_mass_not_in_look():
    rng = np.random.default_rng(0)
    empty = build_grasp_scene(rng, "bottle1_empty", jitter=False)
    full = build_grasp_scene(np.random.default_rng(0), "bottle1_full", jitter=False)
    water_kg = full.info["mass_kg"] - empty.info["mass_kg"]
    # bottle 1: 90 % of pi x (30 mm inner radius)^2 x 145 mm of water at 1000 kg/m^3, scaled with the
    # drawn shell
    props = instance_properties("bottle1_full")
    assert props == instance_properties("bottle1_empty")          # one shell, one draw
    scale = full.info["geometry_scale"] ** 3 * props["mass_scale"]
    assert water_kg == pytest.approx(1000 * 0.9 * np.pi * 0.030**2 * 0.145 * scale, rel=1e-3)
    def visible(scene):
        m = scene.model
        body = m.body(OBJECT_PREFIX + scene.info["object_name"]).id
        return [(int(m.geom_type[g]), tuple(np.round(m.geom_size[g], 6)), tuple(m.geom_rgba[g]))
                for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_group[g] < 3]
    assert visible(empty) == visible(full)



def test_mixed_friction_of_hand_object_pairs_is_the_geometric_mean():
    scene = build_grasp_scene(np.random.default_rng(2), "ball_1")
    m = scene.model
    mu_obj = scene.info["friction"]
    pad = m.geom("hand/f1_tax_1_3").id
    pairs = [i for i in range(m.npair) if pad in (m.pair_geom1[i], m.pair_geom2[i])]
    assert len(pairs) == 1
    assert m.pair_friction[pairs[0], 0] == pytest.approx(np.sqrt(1.2 * mu_obj))
    # the hand meets the object only through the pairs
    obj = [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body("obj/ball_1").id and m.geom_contype[g]]
    assert not (m.geom_contype[obj[0]] & m.geom_conaffinity[pad])
    assert not (m.geom_contype[pad] & m.geom_conaffinity[obj[0]])



@pytest.mark.parametrize("yaw_deg", [0.0, 7.0, 30.0])
def test_object_extent_of_a_yawed_cylinder_is_its_diameter(yaw_deg):
    """Rotated bounding-box corners made a can at 7 deg yaw look 40 mm deep; the exact extent does not."""
    xml = f"""<mujoco><worldbody><body euler="0 0 {yaw_deg}" pos="0.1 0 0" name="can">
              <geom type="cylinder" size="0.033 0.061" pos="0 0 0.061"/>
              <geom type="box" size="0.02 0.01 0.03" pos="0 0 0.2" euler="0 0 30"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml.replace('euler="0 0 30"/>', 'euler="0 0 30" contype="0"/>'))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    lo, hi = object_extent(m, d, m.body("can").id)
    np.testing.assert_allclose(hi - lo, [0.066, 0.066, 0.122], atol=1e-9)   # the contype-0 box is ignored
    m2 = mujoco.MjModel.from_xml_string(xml)
    d2 = mujoco.MjData(m2)
    mujoco.mj_forward(m2, d2)
    lo2, hi2 = object_extent(m2, d2, m2.body("can").id)
    # a box yawed by (30 + yaw) deg: half extent |cos| a + |sin| b along x
    a = np.radians(30.0 + yaw_deg)
    assert hi2[0] - 0.1 == pytest.approx(max(0.033, abs(np.cos(a)) * 0.02 + abs(np.sin(a)) * 0.01), abs=1e-9)



def test_instances_vary_within_a_class_and_colours_overlap_across_classes():
    owners: dict = {}
    for cls, palette in CLASS_PALETTES.items():
        for colour in palette:
            owners.setdefault(colour, set()).add(cls)
    assert min(len(v) for v in owners.values()) >= 3            # no colour names a class
    props = [instance_properties(o) for o in DATASET_OBJECTS["objects10"]]
    sizes = np.array([p["size_scale"] for p in props])
    assert sizes.min() >= 0.85 and sizes.max() <= 1.15 and sizes.std() > 0.05
    assert len({p["colour"] for p in props}) >= 7
    assert instance_properties("can_1") == instance_properties("can_1")
    for cls in ("can", "ball"):
        names = [o for o in DATASET_OBJECTS["objects10"] if object_class(o) == cls]
        frictions = [instance_properties(o)["friction"] for o in names]
        assert len(set(np.round(frictions, 6))) == 3 and min(frictions) >= 0.5 and max(frictions) <= 1.0



def test_depth_frame_shows_the_object_where_the_geometry_says():
    scene = build_grasp_scene(np.random.default_rng(7), "box_1")
    m = scene.model
    d = scene.make_data(keyframe=None)
    # move the hand out of view
    d.mocap_pos[0] = [-0.6, 0.0, 0.5]
    d.qpos[m.jnt_qposadr[m.joint("carrier_free").id]:][:3] = [-0.6, 0.0, 0.5]
    mujoco.mj_forward(m, d)
    cam = KinectCamera(m)
    depth, rgb = cam.grab(d)
    cam.close()
    assert depth.shape == DEPTH_SIZE_PX and depth.dtype == np.float32 and rgb.dtype == np.uint8
    cid = m.camera(CAMERA_NAME).id
    rot = d.cam_xmat[cid].reshape(3, 3)
    h, w = DEPTH_SIZE_PX
    tan_half = np.tan(np.radians(m.cam_fovy[cid]) / 2)
    obj_body = m.body(OBJECT_PREFIX + "box_1").id
    n_obj, errors = 0, []
    geomid = np.zeros(1, dtype=np.int32)
    for r in range(0, h, 3):
        for c in range(0, w, 3):
            # pixel ray in the camera frame (MuJoCo cameras look along -z, +y up), scaled to unit depth
            x = (c + 0.5 - w / 2) / (h / 2) * tan_half
            y = -(r + 0.5 - h / 2) / (h / 2) * tan_half
            vec = rot @ np.array([x, y, -1.0])
            dist = mujoco.mj_ray(m, d, d.cam_xpos[cid], vec, np.array([1, 1, 1, 0, 0, 0], np.uint8), 1, -1, geomid)
            if dist < 0:
                continue
            if m.geom_bodyid[geomid[0]] == obj_body:
                n_obj += 1
                errors.append(abs(depth[r, c] - dist))
    assert n_obj >= 10
    # z-depth of the object pixels matches ray casting on the scene geometry to 5 mm
    # (pixels on the object's silhouette may see the table behind it: compare the median)
    assert np.median(errors) < 0.005
    # the camera is 0.6 m from the object's middle (the scene says so)
    target = np.array(scene.info["position_jitter_m"] + [0.08])
    assert np.linalg.norm(d.cam_xpos[cid] - target) == pytest.approx(0.6, abs=1e-9)



def test_grasp_scene_declares_its_streams_for_the_run_engine():
    """The scene's proprio, tactile and wrench streams run in ``sim.run.Run`` (the tactile stream reads
    the caps' contact sensors from the physics trace)."""
    from sim.run import Run
    scene = build_grasp_scene(np.random.default_rng(0), "can_1")
    assert set(scene.streams) == {"proprio", "tactile", "depth", "rgb", "wrench"}
    run = Run(scene, scene.stream_specs(disabled=("depth", "rgb")), rng=np.random.default_rng(1))
    hold = scene.make_data(keyframe=None).ctrl.copy()
    run.advance(0.1, commands=lambda t: np.tile(hold, (len(t), 1)))
    tactile = run.samples("tactile")
    assert len(tactile) == 25 and tactile.value.shape[1:] == (4, 3, 8)
    # the object stands on the table and the hand hangs in the air: the pads read nothing true
    assert np.all(tactile.truth == 0.0)
    assert len(run.samples("proprio")) == 25 and len(run.samples("wrench")) == 50



def _chunks(model, sensordata, t0_s, splits):
    """PhysicsChunks of the sensordata rows, cut at ``splits`` (row indices)."""
    from sim.sensors import PhysicsChunk
    dt = model.opt.timestep
    n_state = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    edges = [0, *splits, len(sensordata)]
    for a, b in zip(edges, edges[1:]):
        t = t0_s + np.arange(a, b) * dt
        yield PhysicsChunk(model, t, t0_s + b * dt, np.zeros((b - a, n_state)), sensordata[a:b],
                           np.zeros((b - a, model.nu)), np.zeros((b - a, model.nv)))



def test_tactile_cell_chain_continues_across_chunks_bit_for_bit():
    """The pads' reading chain (gains, dead cells, noise, hysteresis) is the tactile stream's sensor: cut
    anywhere, the readings are those of one long chunk, and they are the chain read sample by sample."""
    from dataclasses import replace

    from sim.sensors.tactile import TactileCellModel, TactileReader, TactileSensor
    scene = build_grasp_scene(np.random.default_rng(0), "can_1")
    m = scene.model
    spec = scene.streams["tactile"]
    spec = replace(spec, options={**spec.options, "dead_cell_prob": 0.1, "hysteresis_rel": 0.05})
    reader = TactileReader(m)
    rng = np.random.default_rng(7)
    sensordata = np.zeros((300, m.nsensordata))
    # a load that rises and falls (hysteresis) on the normal-force slots of every taxel
    load = 2.0 * np.sin(np.linspace(0, 3 * np.pi, 300))[:, None] ** 2 * rng.random(reader.normal_idx[..., 0].size)
    sensordata[:, reader.normal_idx[..., 0].ravel()] = load
    runs = []
    for splits in ([], [1, 2, 77, 150, 151], list(range(3, 300, 7))):
        sensor = TactileSensor(spec, scene, np.random.default_rng(11))
        parts = [sensor.sample(c) for c in _chunks(m, sensordata, 0.0, splits)]
        runs.append(np.concatenate([p.value for p in parts]))
        truth = np.concatenate([p.truth for p in parts])
    assert runs[0].shape == (150, 4, 3, 8)        # 250 Hz over 0.6 s
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_array_equal(runs[0], runs[2])
    # the same numbers as the cell model read one sample at a time, from the sensor's own generator
    chain = TactileCellModel(cell_area_cm2=reader.cell_area_cm2, dead_cell_prob=0.1, hysteresis_rel=0.05)
    gen = np.random.default_rng(11)
    gen.spawn(3)   # the sensor's Corruption takes the first three children
    cells = chain.stream((4, 3, 8), gen.spawn(1)[0])
    np.testing.assert_array_equal(runs[0], np.array([cells.read(x) for x in truth]))
    assert np.any(runs[0] != truth) and np.any(cells.dead)



def test_episode_streams_take_overrides_and_refuse_bad_ones():
    from common.errors import ConfigError
    from sim.scenes.grasp import episode_streams
    specs = episode_streams(tactile_rate_hz=25.0, overrides=["tactile.rate_hz=12.5", "tactile.hysteresis_rel=0"])
    assert specs["tactile"].rate_hz == 12.5 and specs["tactile"].options["scan_rate_hz"] == 250.0
    assert specs["tactile"].options["hysteresis_rel"] == 0
    assert set(episode_streams(camera=False)) == {"proprio", "tactile", "wrench"}
    with pytest.raises(ConfigError, match="unknown stream 'depth'"):
        episode_streams(camera=False, overrides=["depth.rate_hz=5"])
    with pytest.raises(ConfigError, match="dead_cell_prob"):
        episode_streams(overrides=["tactile.dead_cell_prob=1.5"])
    with pytest.raises(ConfigError, match="cannot be disabled"):
        episode_streams(overrides=["proprio.enabled=false"])
