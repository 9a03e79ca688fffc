"""The grasp scene of papers 000 and 001: the Barrett-style hand above a table, one object, a Kinect.

The scene (``build_grasp_scene``) is composed in code with MjSpec: a table, the hand of
``models/bhand/bhand.xml`` on a position-controlled mount (a free body welded to a mocap body: the arm
that carries the hand in paper 000 is a stiff position-controlled 7-DoF manipulator), one object from
``models/objects/`` with its instance's drawn properties (``instance_properties``: colour from its
class palette, size, mass, friction, compliance) placed with seeded pose jitter, a Kinect-like camera
and a seeded light. What the scene changes in the models: the object's geoms are scaled, recoloured and
re-massed per instance; hand-object contacts are explicit contact pairs whose friction mixes both
materials (``mixed_friction``: the geometric mean, the rule of Box2D and of PhysX's "average" mode, so
an object's friction changes slip; MuJoCo's own rule, the larger of the two, would always take the
pads' 1.2); the hand and the object keep their solref/solimp, averaged as MuJoCo's solmix does.

The scene declares its streams (``grasp_streams``) and its own sensors (``grasp_sensor``: the Kinect
of :mod:`sim.sensors.kinect`, the pads of :mod:`sim.sensors.tactile`); the hand's controller and the
grasp episode that runs it are in :mod:`agents.grasp`.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
import zlib
from typing import Any

import mujoco
import numpy as np

from common.errors import ConfigError
from models import MODELS_DIR, model_path
from sim.render import camera_renderer
from sim.scenes.base import Scene, look_at_quat
from sim.sensors.kinect import (
    DEPTH_MAX_M,
    DEPTH_MIN_M,
    KINECT_OPTIONS,
    KinectDepthModel,
    KinectDepthSensor,
    KinectRgbSensor,
    _kinect_model,
)
from sim.sensors.tactile import CELL_OPTIONS, HandTactileSensor, TactileCellModel, cell_chain
from sim.streams import Corruption, StreamSpec, select_streams

__all__ = [
    "build_grasp_scene", "grasp_streams", "episode_streams", "grasp_sensor", "DATASET_OBJECTS", "object_class",
    "object_file", "instance_properties", "mixed_friction", "object_extent", "CLASS_PALETTES", "CAMERA_NAME",
    "CAMERA_RATE_HZ", "DEPTH_SIZE_PX", "RGB_SIZE_PX", "FINGERS", "FINGER_JOINTS", "HAND_PREFIX", "OBJECT_PREFIX",
    "SCAN_RATE_HZ", "PHYSICS_DT_S",
]


HAND_PREFIX = "hand/"
OBJECT_PREFIX = "obj/"
CAMERA_NAME = "kinect"
#: Kinect v1 colour and depth stream run at 30 Hz; the testbed keeps every second frame (15 Hz)
CAMERA_RATE_HZ = 15.0
#: the paper's depth images are 50 x 50 pixels (paper 000, Table 1)
DEPTH_SIZE_PX = (50, 50)
#: RGB frame (height, width): 640 x 480 Kinect colour binned by 8, enough for hue histograms
RGB_SIZE_PX = (60, 80)
# Vertical field of view, deg. Paper 000 does not say how its 50 x 50 depth frames were cut from the
# Kinect's 43 deg view; the testbed renders an object-centred crop: 22 deg at 0.6 m frames a 0.23 m
# square around the object.
CAMERA_FOVY_DEG = 22.0

POSE_JITTER_M = 0.008
YAW_JITTER_RAD = np.radians(10.0)
CAMERA_DISTANCE_M = 0.6
#: the pads are scanned at 250 Hz (the rate paper 001 samples its tactile glove at)
SCAN_RATE_HZ = 250.0
#: the physics step the grasp scene runs at (models/bhand/bhand.xml), s
PHYSICS_DT_S = 0.002

_OBJECT_FILES = {"objects10": "objects10.xml", "bottles5": "bottles5.xml", "dictionary15": "dictionary15.xml"}


def _object_names(file_name: str) -> list[str]:
    root = ET.parse(MODELS_DIR / "objects" / file_name).getroot()
    return [b.get("name") for b in root.find("worldbody").findall("body")]


#: dataset key -> object instance names (the bodies of models/objects/<key>.xml)
DATASET_OBJECTS: dict[str, list[str]] = {key: _object_names(f) for key, f in _OBJECT_FILES.items()}
_FILE_OF = {name: f for key, f in _OBJECT_FILES.items() for name in DATASET_OBJECTS[key]}
_DATASET_OF = {name: key for key in _OBJECT_FILES for name in DATASET_OBJECTS[key]}


def object_file(name: str):
    """Path of the MJCF file that holds object instance ``name``."""
    if name not in _FILE_OF:
        raise KeyError(f"unknown object {name!r}; known objects: {', '.join(sorted(_FILE_OF))}")
    return model_path("objects", _FILE_OF[name])


def object_class(name: str) -> str:
    """Recognition label of an object instance.

    objects10: the class before the instance index (``"can_2"`` -> ``"can"``); bottles5: ``"empty"`` or
    ``"full"`` (BDH-5 asks whether the bottle holds water); dictionary15: the object itself.
    """
    if name not in _FILE_OF:
        raise KeyError(f"unknown object {name!r}; known objects: {', '.join(sorted(_FILE_OF))}")
    if name in DATASET_OBJECTS["objects10"]:
        return name.rsplit("_", 1)[0]
    if name in DATASET_OBJECTS["bottles5"]:
        return name.rsplit("_", 1)[1]
    return name


# -- instance variability -----------------------------------------------------------------------------

#: named colours (linear RGB 0-1) of household objects
COLOURS = {
    "red": (0.80, 0.15, 0.10), "orange": (0.95, 0.50, 0.10), "yellow": (0.90, 0.80, 0.15),
    "green": (0.20, 0.60, 0.25), "blue": (0.15, 0.30, 0.80), "pink": (0.90, 0.45, 0.60),
    "white": (0.90, 0.90, 0.88), "grey": (0.55, 0.55, 0.57), "black": (0.12, 0.12, 0.13),
    "brown": (0.50, 0.32, 0.18),
}
#: colours each objects10 class comes in: real cans, balls, mugs ... are sold in many colours, and every
#: colour here is shared by at least three classes, so colour alone does not give the class
CLASS_PALETTES = {
    "can": ("red", "blue", "green", "white", "yellow", "black", "grey"),
    "bottle": ("green", "blue", "white", "brown", "grey"),
    "box": ("yellow", "white", "red", "brown", "blue", "green"),
    "ball": ("yellow", "green", "orange", "red", "pink", "white"),
    "mug": ("white", "blue", "red", "black", "yellow", "pink"),
    "cone": ("orange", "red", "white", "yellow", "green"),
    "spray": ("white", "blue", "green", "orange", "black", "pink", "grey"),
    "block": ("red", "blue", "yellow", "green", "brown", "orange"),
    "tube": ("white", "red", "blue", "grey", "orange"),
    "sponge": ("yellow", "green", "pink", "blue", "orange"),
}
# instance scales written into objects10.xml (``<class>_k``: size, mass); instance_properties replaces them
_XML_SIZE_SCALE = (0.9, 1.0, 1.1)
_XML_MASS_SCALE = (0.85, 1.0, 1.2)
# spreads of a real object set, per instance (estimates): size +-15 %, mass +-15 % on top of the size's
# cube, friction coefficient of the surface material 0.5-1.0 (paper, cardboard, plastics, painted metal
# against rubber-like skins), contact time constant x0.8-1.25 (how hard the surface is)
SIZE_RANGE = (0.85, 1.15)
MASS_RANGE = (0.85, 1.15)
FRICTION_RANGE = (0.5, 1.0)
COMPLIANCE_RANGE = (0.8, 1.25)
# Opposing knuckles are 100 mm apart (82 mm between the links): a drawn size may not make an object
# wider than this across the grasp (74 mm leaves 4 mm a side)
MAX_GRASP_WIDTH_M = 0.074


def _instance_key(name: str) -> str:
    """The physical object an instance name stands for (an empty and a full bottle share one shell)."""
    if _DATASET_OF.get(name) == "bottles5":
        return name.rsplit("_", 1)[0]
    return name


@functools.lru_cache(maxsize=None)
def instance_properties(name: str) -> dict[str, Any]:
    """The drawn properties of object instance ``name``, deterministic in the name.

    ``size_scale`` and ``mass_scale`` (relative to the catalogue's nominal object of the class),
    ``friction`` (sliding coefficient of its surface), ``compliance_scale`` (multiplies its contact time
    constant) and, for objects10, ``colour`` (a name from its class palette) with ``rgb`` slightly
    jittered. An empty and a full bottle of bottles5 are one shell: same draw.
    """
    if name not in _FILE_OF:
        raise KeyError(f"unknown object {name!r}; known objects: {', '.join(sorted(_FILE_OF))}")
    key = _instance_key(name)
    rng = np.random.default_rng(np.random.SeedSequence([zlib.crc32(key.encode()), 0x1D5]))
    props: dict[str, Any] = {
        "size_scale": float(rng.uniform(*SIZE_RANGE)),
        "mass_scale": float(rng.uniform(*MASS_RANGE)),
        "friction": float(rng.uniform(*FRICTION_RANGE)),
        "compliance_scale": float(rng.uniform(*COMPLIANCE_RANGE)),
    }
    if _DATASET_OF[name] == "objects10":
        cls = name.rsplit("_", 1)[0]
        colour = CLASS_PALETTES[cls][int(rng.integers(len(CLASS_PALETTES[cls])))]
        props["colour"] = colour
        props["rgb"] = np.clip(np.array(COLOURS[colour]) + rng.uniform(-0.05, 0.05, 3), 0, 1).tolist()
    else:
        # bottles5 look alike (paper 000) and dictionary15 objects are one instance each: the catalogue's
        # sizes and colours stay; the spreads of size are halved so the bottles stay similar
        props["size_scale"] = float(1.0 + 0.5 * (props["size_scale"] - 1.0))
    return props


def mixed_friction(mu_hand: np.ndarray, mu_object: np.ndarray) -> np.ndarray:
    """Friction coefficients (sliding, torsional, rolling) of a hand-object contact: geometric mean."""
    return np.sqrt(np.asarray(mu_hand, dtype=float) * np.asarray(mu_object, dtype=float))


# -- scene ------------------------------------------------------------------------------------------

def _grasp_width_m(geoms: list) -> float:
    """Width (m) across the grasp (world y, before the yaw jitter) of an object's colliding geoms."""
    width = 0.0
    for g in geoms:
        if g.type in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE):
            half = g.size[0]
        elif g.type == mujoco.mjtGeom.mjGEOM_BOX:
            half = g.size[1]
        elif g.type == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            half = g.size[1]
        else:
            continue
        width = max(width, 2.0 * (abs(g.pos[1]) + half))
    return width


def _apply_instance(body, name: str) -> dict[str, Any]:
    """Scale, re-mass, recolour and re-surface the attached object body per ``instance_properties``."""
    props = instance_properties(name)
    geoms = list(body.geoms)
    solid = [g for g in geoms if g.contype != 0]
    if _DATASET_OF[name] == "objects10":
        k = int(name.rsplit("_", 1)[1])
        geo = props["size_scale"] / _XML_SIZE_SCALE[k]
        mass_factor = geo**3 * props["mass_scale"] * _XML_SIZE_SCALE[k] ** 3 / _XML_MASS_SCALE[k]
    else:
        geo = props["size_scale"]
        mass_factor = geo**3 * props["mass_scale"]
    width = _grasp_width_m(solid) * geo
    if width > MAX_GRASP_WIDTH_M:
        geo *= MAX_GRASP_WIDTH_M / width
    main_rgba = np.array(solid[0].rgba) if solid else None
    for g in geoms:
        g.size = np.asarray(g.size) * geo
        g.pos = np.asarray(g.pos) * geo
        if g.mass > 0:
            g.mass = g.mass * mass_factor
        if g.contype != 0:
            g.friction = [props["friction"], g.friction[1], g.friction[2]]
            g.solref = [g.solref[0] * props["compliance_scale"], g.solref[1]]
            if "rgb" in props and np.allclose(g.rgba, main_rgba):
                g.rgba = [*props["rgb"], g.rgba[3]]
    return {"instance": dict(props), "geometry_scale": float(geo)}


#: bottles5, per grasp: the water in a full bottle as a share of the catalogue's 90 % fill (it was poured
#: by hand, some drunk), and the residue left in an empty one as a share of the same (rinsing water, the
#: last sip) (estimates)
FULL_FILL_RANGE = (0.55, 1.0)
EMPTY_FILL_RANGE = (0.0, 0.12)
#: bottles5, per grasp: how far the wall under the fingers is stiffened toward the water-backed 4 ms contact,
#: 0 = the bottle's own empty wall, 1 = fully backed by water. A full bottle with headspace under a loose cap
#: gives way like an empty one where the fingers press above the water line; an empty bottle with its cap
#: screwed tight is held stiff by the trapped air. The ranges overlap (estimates), so wall compliance alone
#: does not give the class.
FULL_STIFFENING_RANGE = (0.3, 1.0)
EMPTY_STIFFENING_RANGE = (0.0, 0.6)
_STIFF_SOLREF_S = 0.004                 # models/objects/bottles5.xml: water-backed wall, 4 ms
_STIFF_SOLIMP = np.array([0.95, 0.99, 0.001])


@functools.lru_cache(maxsize=None)
def _bottle_reference(shell: str) -> dict[str, Any]:
    """The water ballast of ``<shell>_full`` and the wall of ``<shell>_empty`` as bottles5.xml gives them."""
    spec = mujoco.MjSpec.from_file(str(object_file(f"{shell}_full")))
    water = [g for g in spec.body(f"{shell}_full").geoms if g.contype == 0 and g.mass > 0][0]
    wall = [g for g in spec.body(f"{shell}_empty").geoms if g.contype != 0][0]
    return {"type": water.type, "size": np.array(water.size), "pos": np.array(water.pos), "mass": float(water.mass),
            "rgba": np.array(water.rgba), "solref": float(wall.solref[0]), "solimp": np.array(wall.solimp[:3])}


def _fill_bottle(body, name: str, rng: np.random.Generator) -> dict[str, Any]:
    """Draw a bottles5 grasp's fill level and wall stiffening (see the ranges above) and apply them to the
    attached bottle ``body``: the water ballast's mass and height, and each wall geom's solref/solimp
    interpolated (solref log-linearly) between the bottle's own empty wall and the water-backed wall."""
    full = name.endswith("_full")
    shell, _ = name.rsplit("_", 1)
    ref = _bottle_reference(shell)
    fill = float(rng.uniform(*(FULL_FILL_RANGE if full else EMPTY_FILL_RANGE)))
    stiffening = float(rng.uniform(*(FULL_STIFFENING_RANGE if full else EMPTY_STIFFENING_RANGE)))
    ballast = [g for g in body.geoms if g.contype == 0 and g.mass > 0]
    geo = instance_properties(name)["size_scale"]
    if not ballast:
        ballast = [body.add_geom(type=ref["type"], size=ref["size"] * geo, pos=ref["pos"] * geo, mass=ref["mass"],
                                 contype=0, conaffinity=0, group=3, rgba=ref["rgba"])]
    g = ballast[0]
    radius, half_h = ref["size"][:2] * geo
    g.mass = max(fill, 1e-4) * ref["mass"] * geo ** 3
    g.size = [radius, max(fill, 0.01) * half_h, 0.0]
    g.pos = [0.0, 0.0, (float(ref["pos"][2]) * geo - half_h) + max(fill, 0.01) * half_h]
    scale = instance_properties(name)["compliance_scale"]
    soft_ref = ref["solref"] * scale
    soft_imp = ref["solimp"]
    solref = float(np.exp((1 - stiffening) * np.log(soft_ref) + stiffening * np.log(_STIFF_SOLREF_S)))
    solimp = (1 - stiffening) * soft_imp + stiffening * _STIFF_SOLIMP
    for wall in body.geoms:
        if wall.contype != 0:
            wall.solref = [solref, wall.solref[1]]
            wall.solimp = [*solimp, *np.asarray(wall.solimp)[3:]]
    return {"fill_share": fill, "water_kg": float(g.mass), "wall_stiffening": stiffening,
            "wall_solref_s": solref, "wall_solimp": solimp.tolist()}


def _add_hand_object_pairs(spec: mujoco.MjSpec, object_geoms: list) -> int:
    """Explicit contact pairs between every colliding hand geom and every colliding object geom.

    The hand and the object no longer collide through contype/conaffinity (the caller clears the bits),
    so each hand-object contact comes from one pair whose friction mixes both materials
    (``mixed_friction``) and whose solref/solimp are the average of the two geoms' (MuJoCo's solmix rule
    with equal weights). Returns the number of pairs.
    """
    hand_geoms = [g for g in spec.geoms if g.name.startswith(HAND_PREFIX) and g.contype != 0]
    n = 0
    for hg in hand_geoms:
        for og in object_geoms:
            pair = spec.add_pair()
            pair.geomname1 = hg.name
            pair.geomname2 = og.name
            mu = mixed_friction(hg.friction, og.friction)
            pair.friction = [mu[0], mu[0], mu[1], mu[2], mu[2]]
            pair.condim = max(int(hg.condim), int(og.condim))
            pair.solref = 0.5 * (np.asarray(hg.solref) + np.asarray(og.solref))
            pair.solimp = 0.5 * (np.asarray(hg.solimp) + np.asarray(og.solimp))
            n += 1
    for hg in hand_geoms:
        hg.conaffinity = 0   # the hand still touches the table (hand contype 2 & table conaffinity 3)
    for og in object_geoms:
        og.conaffinity = 1   # the object still touches the table (table contype 1), not the hand (contype 2)
    return n


def build_grasp_scene(rng: np.random.Generator, object_name: str = "can_1", *, jitter: bool = True) -> Scene:
    """The grasp scene with ``object_name`` on the table; pose, per-grasp mass and friction spread and
    light drawn from ``rng``; the instance's own properties from ``instance_properties``.

    The object's origin is at its base; the table top is z = 0. ``scene.info`` holds what was drawn.
    """
    hand_spec = mujoco.MjSpec.from_file(str(model_path("bhand")))
    spec = mujoco.MjSpec()
    spec.modelname = "grasp"
    # same physics options as the hand model (attach keeps the parent's)
    spec.option.timestep = hand_spec.option.timestep
    spec.option.integrator = hand_spec.option.integrator
    spec.option.cone = hand_spec.option.cone
    spec.option.impratio = hand_spec.option.impratio
    spec.visual.global_.offwidth = 320
    spec.visual.global_.offheight = 240

    info: dict[str, Any] = {"object_name": object_name}
    # table: 0.8 x 0.8 m top at z = 0, 4 cm thick; friction 0.6 (laminate, estimate)
    table = spec.worldbody.add_body(name="table")
    table.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.4, 0.4, 0.02], pos=[0, 0, -0.02],
                   rgba=[0.55, 0.45, 0.35, 1], friction=[0.6, 0.005, 0.0001], contype=1, conaffinity=3)
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1], pos=[0, 0, -0.75],
                            rgba=[0.3, 0.3, 0.32, 1], contype=0, conaffinity=0)

    # hand on a mocap mount: hand z (palm normal) -> world +x, hand x -> world +y, hand y -> world +z
    mount = spec.worldbody.add_body(name="mount", mocap=True, pos=[-0.3, 0, 0.1])
    hand_rot = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, hand_rot.flatten())
    mount.quat = q
    # The hand is a free body welded to the mocap mount: a mocap body moves by teleporting, which
    # friction does not see, while a weld gives the hand real velocities that drag the object along.
    carrier = spec.worldbody.add_body(name="carrier", pos=[-0.3, 0, 0.1], quat=q)
    carrier.add_freejoint(name="carrier_free")
    carrier.add_frame().attach_body(hand_spec.body("palm"), HAND_PREFIX, "")
    weld = spec.add_equality(name="mount_weld", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                             name1="carrier", name2="mount")
    weld.solref = [0.01, 1.0]   # 10 ms: a stiff arm, still well above 2 timesteps
    # wrist force sensor: force between the palm and the mount, in the palm frame
    palm = spec.body(HAND_PREFIX + "palm")
    palm.add_site(name="wrist", pos=[0, 0, -0.08], size=[0.005, 0, 0])
    spec.add_sensor(name="wrist_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="wrist")
    # the finger servos' efforts, as their motor controllers report them (sensors do not change the physics)
    for joint in FINGER_JOINTS:
        spec.add_sensor(name=_effort_sensor(joint), type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
                        objtype=mujoco.mjtObj.mjOBJ_ACTUATOR, objname=joint)

    # object
    obj_spec = mujoco.MjSpec.from_file(str(object_file(object_name)))
    # placement jitter (paper 000: "different ... object placement"): +/-8 mm, +/-10 deg; the
    # hand is sent to the perceived position, so the jitter shows in the images, not as failed grasps
    pos_jit = rng.uniform(-POSE_JITTER_M, POSE_JITTER_M, size=2) if jitter else np.zeros(2)
    yaw = float(rng.uniform(-YAW_JITTER_RAD, YAW_JITTER_RAD)) if jitter else 0.0
    frame = spec.worldbody.add_frame(pos=[pos_jit[0], pos_jit[1], 0.0],
                                     quat=[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    body = frame.attach_body(obj_spec.body(object_name), OBJECT_PREFIX, "")
    body.pos = [0.0, 0.0, 0.0]
    body.add_freejoint(name=OBJECT_PREFIX + "free")
    info.update(_apply_instance(body, object_name))
    # grasp-to-grasp spread of the same instance: mass +/-5 % (contents, dirt), surface friction
    # +/-10 % (humidity, dust) (estimates)
    mass_scale = float(rng.uniform(0.95, 1.05)) if jitter else 1.0
    fric_scale = float(rng.uniform(0.9, 1.1)) if jitter else 1.0
    solid = []
    for k, geom in enumerate(body.geoms):
        if geom.mass > 0:
            geom.mass = geom.mass * mass_scale
        if geom.contype != 0:
            geom.friction = [geom.friction[0] * fric_scale, geom.friction[1], geom.friction[2]]
            if not geom.name:
                geom.name = f"{OBJECT_PREFIX}geom{k}"
            solid.append(geom)
    info.update(position_jitter_m=pos_jit.tolist(), yaw_rad=yaw, mass_scale=mass_scale, friction_scale=fric_scale)
    if _DATASET_OF.get(object_name) == "bottles5" and jitter:
        info.update(_fill_bottle(body, object_name, rng))
    info["n_contact_pairs"] = _add_hand_object_pairs(spec, solid)

    # Kinect-like camera 0.6 m from the object, in front and above it, looking at its middle
    target = np.array([pos_jit[0], pos_jit[1], 0.08])
    # 0.6 m (above the Kinect's 0.4 m near limit), 40 deg down, from the front right of the hand; the
    # viewpoint moves by a few centimetres from grasp to grasp (the camera is re-placed between sessions)
    view_dir = np.array([0.55, -0.55, 0.63]) + (rng.uniform(-0.08, 0.08, 3) if jitter else 0.0)
    cam_pos = target + CAMERA_DISTANCE_M * view_dir / np.linalg.norm(view_dir)
    spec.worldbody.add_camera(name=CAMERA_NAME, pos=cam_pos, quat=look_at_quat(cam_pos, target),
                              fovy=CAMERA_FOVY_DEG)
    info["camera_pos_m"] = cam_pos.tolist()

    # light: seeded direction, intensity and colour temperature (paper 000: "different illumination
    # conditions"): daylight to warm incandescent
    azim = float(rng.uniform(0, 2 * np.pi)) if jitter else 0.8
    # elevation 35-80 deg, diffuse intensity 0.3-1.1 (of MuJoCo's unit light): dim to bright room
    elev = float(rng.uniform(np.radians(35), np.radians(80))) if jitter else np.radians(60)
    intensity = float(rng.uniform(0.3, 1.1)) if jitter else 0.7
    warmth = float(rng.uniform(0.0, 1.0)) if jitter else 0.0
    tint = np.array([1.0, 1.0 - 0.12 * warmth, 1.0 - 0.3 * warmth])
    light_dir = -np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    spec.worldbody.add_light(name="lamp", pos=(-2.0 * light_dir).tolist(), dir=light_dir.tolist(),
                             diffuse=(intensity * tint).tolist(), specular=[0.2, 0.2, 0.2], castshadow=False)
    ambient = float(rng.uniform(0.15, 0.35)) if jitter else 0.25
    spec.visual.headlight.ambient = [ambient] * 3
    spec.visual.headlight.diffuse = [0.2, 0.2, 0.2]
    info["light"] = {"azimuth_rad": azim, "elevation_rad": elev, "diffuse": intensity, "warmth": warmth,
                     "ambient": ambient}

    model = spec.compile()
    obj_id = model.body(OBJECT_PREFIX + object_name).id
    info["mass_kg"] = float(model.body_subtreemass[obj_id])
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == obj_id and model.geom_contype[g]]
    info["friction"] = float(np.mean(model.geom_friction[geoms, 0]))
    info["joints"] = [model.joint(j).name for j in range(model.njnt) if model.joint(j).name.startswith(HAND_PREFIX)]
    return Scene("grasp", spec, model, info, streams=grasp_streams(info["joints"]), sensor_factory=grasp_sensor)


FINGERS = ("f1", "f2", "f3")
#: the finger joints the hand's controller reads, in the proprio stream's order (efforts follow it)
FINGER_JOINTS = tuple(HAND_PREFIX + f"{f}_{k}" for k in ("flex", "dist") for f in FINGERS)


def _effort_sensor(joint: str) -> str:
    return f"effort_{joint[len(HAND_PREFIX):]}"


def grasp_streams(hand_joints: list[str]) -> dict[str, StreamSpec]:
    """The grasp scene's sensor streams for ``sim.run.Run`` (what the hand and the Kinect deliver).

    ``proprio``: hand joint encoders at 250 Hz (quantum 0.5 mrad, estimate for the BH8-280's motor
    encoders seen through the gear train), the finger joints first (proximal, then distal), the
    velocities the servo loops estimate (``derivatives = "simulator"``: the hand's motor controllers
    differentiate at their own kHz loop, finer than the 2 ms physics step) and the six finger servos'
    efforts (N m);
    ``tactile``: the pads scanned at 250 Hz through the capacitive cells' reading chain
    (``reading_chain = "cells"``: ``sim.sensors.tactile.TactileCellModel`` at BH8-280 figures, see
    ``sim.sensors.tactile``); ``depth`` and ``rgb``: the Kinect at 15 Hz, 33 ms latency, 50 x 50 depth
    through ``sim.sensors.kinect.KinectDepthModel`` (axial noise, disparity steps, edge dropout, the
    0.4-4 m range) and 80 x 60 RGB with 3 counts of noise; ``wrench``: the wrist force at 500 Hz (noise
    0.05 N, estimate for a 6-axis F/T sensor of the arm's size).
    """
    cells = TactileCellModel()
    kinect = KinectDepthModel()
    proprio_joints = list(FINGER_JOINTS) + [j for j in hand_joints if j not in FINGER_JOINTS]
    return {
        "proprio": StreamSpec("proprio", "proprio", rate_hz=250.0, delay_s=0.0,
                              corruption=Corruption(quantum=5e-4),
                              options={"joints": proprio_joints, "derivatives": "simulator",
                                       "effort_sensors": [_effort_sensor(j) for j in FINGER_JOINTS]}),
        "tactile": StreamSpec("tactile", "tactile", rate_hz=SCAN_RATE_HZ, delay_s=0.0,
                              options={"reading_chain": "cells", "scan_rate_hz": SCAN_RATE_HZ,
                                       **{k: float(getattr(cells, k)) for k in CELL_OPTIONS}}),
        "depth": StreamSpec("depth", "depth", rate_hz=CAMERA_RATE_HZ, delay_s=0.033,
                            options={"camera": CAMERA_NAME, "width": DEPTH_SIZE_PX[1], "height": DEPTH_SIZE_PX[0],
                                     "depth_range_m": [DEPTH_MIN_M, DEPTH_MAX_M], "reading_chain": "kinect",
                                     **{k: getattr(kinect, k) for k in KINECT_OPTIONS}}),
        "rgb": StreamSpec("rgb", "rgb", rate_hz=CAMERA_RATE_HZ, delay_s=0.033,
                          corruption=Corruption(noise_std=kinect.rgb_noise_std),
                          options={"camera": CAMERA_NAME, "width": RGB_SIZE_PX[1], "height": RGB_SIZE_PX[0]}),
        "wrench": StreamSpec("wrench", "wrench", rate_hz=500.0, delay_s=0.0, corruption=Corruption(noise_std=0.05),
                             options={"force_sensor": "wrist_force", "torque_sensor": None}),
    }


@functools.lru_cache(maxsize=None)
def _hand_joints() -> tuple[str, ...]:
    """The hand's joint names as the grasp scene has them (prefixed, model order)."""
    model = mujoco.MjModel.from_xml_path(str(model_path("bhand")))
    return tuple(HAND_PREFIX + model.joint(j).name for j in range(model.njnt) if model.joint(j).name)


def episode_streams(*, tactile_rate_hz: float = 25.0, camera: bool = True, overrides=(),
                    base: dict[str, StreamSpec] | None = None) -> dict[str, StreamSpec]:
    """The streams of a grasp episode: the scene's (``grasp_streams``), the tactile stream recording at
    ``tactile_rate_hz`` (its pads still scanned at ``options["scan_rate_hz"]``), the cameras only with
    ``camera``, then the ``STREAM.FIELD=VALUE`` overrides. A bad override raises
    :class:`common.errors.ConfigError` naming it."""
    from dataclasses import replace


    specs = dict(grasp_streams(list(_hand_joints())) if base is None else base)
    specs["tactile"] = replace(specs["tactile"], rate_hz=float(tactile_rate_hz))
    disabled = () if camera else ("depth", "rgb")
    try:
        specs = select_streams({k: v for k, v in specs.items() if k not in disabled}, overrides)
        tactile = specs.get("tactile")
        if tactile is None:
            raise ValueError("a grasp episode needs its tactile stream; it cannot be disabled")
        for name in ("proprio", "wrench"):
            if name not in specs:
                raise ValueError(f"the grasp controller reads the {name} stream; it cannot be disabled")
        scan = float(tactile.options.get("scan_rate_hz", tactile.rate_hz))
        if not (scan > 0 and np.isfinite(scan)):
            raise ValueError(f"tactile.scan_rate_hz must be a positive number, got {scan!r}")
        if tactile.options.get("reading_chain") == "cells":
            cell_chain(tactile, 0.5)
        if "depth" in specs:
            _kinect_model(specs["depth"])
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"grasp streams: {exc}") from None
    return specs


# -- the scene's own sensors -------------------------------------------------------------------------


def grasp_sensor(spec: StreamSpec, scene: Scene, rng: np.random.Generator):
    """The grasp scene's sensors (``Scene.sensor_factory``): the Kinect's depth and colour, the pads."""
    if spec.modality == "depth" and spec.options.get("reading_chain") == "kinect":
        return KinectDepthSensor(spec, scene, rng)
    if spec.modality == "rgb":
        return KinectRgbSensor(spec, scene, rng)
    if spec.modality == "tactile" and spec.options.get("keep_states"):
        return HandTactileSensor(spec, scene, rng)
    return None


def object_extent(model: mujoco.MjModel, data: mujoco.MjData, body_id: int) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned bounds (lo, hi) of a body's colliding geoms, m, from each geom's exact shape.

    A box's half extent along world axis i is ``sum_j |R_ij| h_j``; a cylinder (capsule) with axis ``a``
    reaches ``r sqrt(1 - a_i^2) + h |a_i|`` (``r + h |a_i|``); a sphere ``r``; an ellipsoid
    ``sqrt(sum_j (R_ij s_j)^2)``. (Rotating the corners of a geom's bounding box instead makes a
    yawed cylinder look up to sqrt(2) times as deep as it is.)
    """
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body_id or model.geom_contype[g] == 0:
            continue
        rot = data.geom_xmat[g].reshape(3, 3)
        size = model.geom_size[g]
        gtype = model.geom_type[g]
        axis = rot[:, 2]
        if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
            half = np.full(3, size[0])
        elif gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
            half = size[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0)) + size[1] * np.abs(axis)
        elif gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = size[0] + size[1] * np.abs(axis)
        elif gtype == mujoco.mjtGeom.mjGEOM_BOX:
            half = np.abs(rot) @ size
        elif gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            half = np.sqrt((rot * size[None, :]) ** 2 @ np.ones(3))
        else:   # meshes and others: the rotated corners of the bounding box (conservative)
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
            centre, aabb = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            pts = (centre + signs * aabb) @ rot.T + data.geom_xpos[g]
            lo, hi = np.minimum(lo, pts.min(0)), np.maximum(hi, pts.max(0))
            continue
        lo = np.minimum(lo, data.geom_xpos[g] - half)
        hi = np.maximum(hi, data.geom_xpos[g] + half)
    return lo, hi


# -- controller -------------------------------------------------------------------------------------


# -- episode ----------------------------------------------------------------------------------------


class KinectCamera:
    """Kinect-like camera of the grasp scene: 50 x 50 metric depth (z-depth along the optical axis, m)
    and an RGB frame of camera ``kinect``, from the process's shared renderers (``sim.render``: the
    truth; the reading chain is ``sim.sensors.kinect.KinectDepthModel``). Collision-only geoms
    (group 3) and sites are not seen."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.depth = camera_renderer(model, DEPTH_SIZE_PX[1], DEPTH_SIZE_PX[0])
        self.rgb = camera_renderer(model, RGB_SIZE_PX[1], RGB_SIZE_PX[0])

    def grab(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(true depth (50, 50) float32 m, true rgb (H, W, 3) uint8) of the current state."""
        depth = self.depth.depth(data, CAMERA_NAME).astype(np.float32)
        # beyond the Kinect's range there is nothing to measure (the reading chain marks it missing)
        depth[(depth < DEPTH_MIN_M) | (depth > DEPTH_MAX_M)] = 0.0
        return depth, self.rgb.rgb(data, CAMERA_NAME)

    def close(self) -> None:
        """Nothing to release: the renderers are shared per model and size (``sim.render``)."""
