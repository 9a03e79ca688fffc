"""The keyboard scene of paper 002 (sections 4-5): the 4-DoF arm before a sprung 25-key MIDI keyboard.

The scene (``build_keyboard_scene``, registered as ``keyboard``) is ``models/arm4/scene.xml`` with

- the keyboard of ``models/keyboard`` on a table within reach, laid out by ``layout``
  (:data:`LAYOUTS`): ``front`` (default, paper 002's Figs. 1 and 6) has the robot in front of the keys,
  pivot line at x = 0.35 m, the lowest key (C3) centred on y = 0.25 m, key tops at z = 0.47 m;
  ``side`` is the former layout beside the left shoulder (C3 on y = 0.4425 m);
- an index finger on ``forearm`` (:func:`add_finger`): a capsule of 7 mm radius reaching 30 mm past the
  closed-finger box, bent 60 deg toward the palm, with the ``fingertip`` site at its tip. arm4's
  ``hand`` site is the palm centre, and its 50 mm finger box sounds two or three keys at once;
- 60 non-overlapping touch taxels on the hand skin (the paper's iCub hand has 60, fingertip
  included), MuJoCo ``touch`` sensors ``taxel_00`` ... ``taxel_59`` on sites of the same names;
- changes to the arm: position servos (gains of the model file), the reflected rotor inertia of the
  identify scene on each arm joint (``ARM_ARMATURE_KG_M2``), and bit 2 added to the contype of the
  arm's collision geoms so they touch the keys (keys have contype 0, conaffinity 2: they never touch
  each other or the table). The integrator stays the model file's ``implicitfast``;
- the head camera re-aimed at the keyboard and the hand with the iCub left camera's field of view
  (``layout``, :data:`LAYOUTS`); the offscreen buffer set to 320 x 240 px; the hand's visual geoms
  textured (:func:`_texture_hand`) so that an optical-flow tracker finds points on it;
- the ``home`` keyframe: the fingertip 2 cm above the middle of E4 (MIDI 64), found by inverse kinematics, with the
  servo set-points offset by the gravity sag (``gravity_setpoint``).

Streams (``KEYBOARD_STREAMS``, 5 Hz as in the paper): ``proprio`` (joint encoders), ``vision`` (hand
pixel position at 320 x 240: the mean of feature points tracked by pyramidal Lucas-Kanade optical flow on
the rendered eye images, as paper 002 measured it, ``tracker`` option; ``segmentation`` gives the
centroid of a rendered segmentation instead; truth is the ``hand`` site projected), ``touch``
(binarised taxel pressures and their mean, eqs. 11-13; :class:`sim.sensors.tactile.TouchSensor`) and
``sound`` (two switches per key scanned at 1 kHz, note events; :class:`sim.sensors.sound.SoundSensor`).

API for experiments built on this scene:

- ``babble_keyboard(seed, n_primitives, ...) -> agents.sensorimotor.SensorimotorData``: motor babbling
  (eq. 10) from the home pose, the per-step data x, m, x' and the matrices S, A (eqs. 5-6, 11-14);
- ``Demonstrator(scene, notes)``: the scripted closed-loop player that presses the given keys with the
  fingertip (inverse kinematics from ``dm_control.utils.inverse_kinematics``); ``play_notes(...)``
  runs it and returns the notes heard;
- ``key_press_point(scene, note)``, ``reachable_notes(scene)``, ``key_joint_names(scene)``.

>>> import numpy as np
>>> scene = build_keyboard_scene(np.random.default_rng(0))
>>> scene.info["notes"][0], scene.info["notes"][-1], len(scene.info["taxels"])
(48, 72, 60)
"""

from __future__ import annotations

from typing import Any, Iterable

import mujoco
import numpy as np

from common.errors import ConfigError
from models import model_path
from sim.scenes.arm import ARM_ARMATURE_KG_M2, ARM_JOINTS, _restore_home_key, _take_home_key, set_actuator_mode
from sim.scenes.base import Scene, load_spec, look_at_quat
from sim.sensors.camera import project_points
from sim.streams import Corruption, StreamSpec

__all__ = ["LAYOUTS", "ICUB_FOVY_DEG", "task_figures", "format_task_figures", "NEIGHBOUR_CLEARANCE_M",
           "KEYBOARD_NOTES", "KEY_TRAVEL_RAD", "KEYBOARD_STREAMS", "N_TAXELS", "build_keyboard_scene",
           "add_finger", "key_joint_names", "key_press_point", "is_black", "fingertip_ik", "gravity_setpoint",
           "reachable_notes", "key_targets"]

#: MIDI notes of the keys, C3 (48) to C5 (72)
KEYBOARD_NOTES = tuple(range(48, 73))
#: key travel (rad): 10 mm at the white key's front, the joints' range in models/keyboard/keyboard.xml
KEY_TRAVEL_RAD = 0.0625
#: white key pitch and half width (models/keyboard/README.md: 164.5 mm octave over 7 keys; 22 mm keys)
WHITE_PITCH_M = 0.0235
WHITE_HALF_WIDTH_M = 0.011
WHITE_LENGTH_M = 0.150
BLACK_LENGTH_M = 0.095
BLACK_RAISE_M = 0.012
#: taxels on the hand skin (the paper's iCub hand: 60, fingertips included)
N_TAXELS = 60

FINGER_RADIUS_M = 0.007
FINGER_REACH_M = 0.030        # tip past the closed-finger box
FINGER_BEND_RAD = np.deg2rad(60.0)
#: how far the fingertip's centre may be from a white key's centre line, across the key row, while it
#: presses the key without touching its white neighbours: pitch - half width - finger radius (5.5 mm)
NEIGHBOUR_CLEARANCE_M = WHITE_PITCH_M - WHITE_HALF_WIDTH_M - FINGER_RADIUS_M
# forearm-frame geometry of arm4's hand boxes (models/arm4/arm4.xml): centre and half-sizes
_PALM = (np.array([-0.015, 0.010, 0.1823]), np.array([0.028, 0.012, 0.035]))
_FINGERS = (np.array([-0.015, 0.012, 0.2473]), np.array([0.025, 0.009, 0.030]))
TAXEL_HALF_THICKNESS_M = 0.003
#: the side of a square of the hand's checker texture (:func:`_texture_hand`; about a phalanx's width)
HAND_CHECKER_M = 0.01  # each skin taxel straddles the surface by 3 mm on each side

# Where a fingertip presses a key (m behind the key's front) and how far below the key top it aims:
# past the bottom of the key's travel there, so the servo holds the key on its stop.
WHITE_PRESS_BACK_M = 0.025
BLACK_PRESS_BACK_M = 0.020
PRESS_OVERSHOOT_M = 0.002
HOVER_M = 0.02
# inverse kinematics starts here: upper arm raised forward and rotated out, elbow bent, so the solution
# is the branch with the finger pointing down at the keys (the other branches lay the hand on them)
IK_SEED_RAD = np.array([-0.4, 1.1, 1.3, 1.1])
_KB_PREFIX = "kb-"

#: the iCub left camera at 320 x 240: focal length fy = 219.03 px (iCub ``icubEyes.ini``,
#: [CAMERA_CALIBRATION_LEFT]), vertical field of view 2 atan(120 / 219.03) = 57.4 deg (models/arm4/README.md)
ICUB_LEFT_FY_PX = 219.028
ICUB_FOVY_DEG = float(np.degrees(2.0 * np.arctan(120.0 / ICUB_LEFT_FY_PX)))

#: keyboard layouts (world, m; models/keyboard/README.md gives the sources). ``front``: paper 002's Figs. 1
#: and 6, the robot in front of the keyboard, its key row across the robot (along y), the played keys E4
#: and G4 in front of the left eye and the left hand; the head's gaze is on the keys between them and the
#: hand, 12 cm in front of the pivot line; the iCub camera's field of view. ``side``: the former layout,
#: the keyboard beside the left shoulder (keys at y = 0.11-0.44 m), gaze beside it, fovy 60 deg.
LAYOUTS: dict[str, dict] = {
    "front": {"pivot_x_m": 0.35, "lowest_key_y_m": 0.25, "key_top_z_m": 0.47,
              "camera_target_m": (0.23, 0.015, 0.47), "fovy_deg": ICUB_FOVY_DEG},
    "side": {"pivot_x_m": 0.35, "lowest_key_y_m": 0.4425, "key_top_z_m": 0.47,
             "camera_target_m": (0.27, 0.25, 0.47), "fovy_deg": 60.0},
}

KEYBOARD_STREAMS: dict[str, StreamSpec] = {
    "proprio": StreamSpec("proprio", "proprio", rate_hz=5.0, delay_s=0.0,
                          corruption=Corruption(quantum=2.0 * np.pi / 4096.0),
                          options={"derivatives": "numerical", "window": 35, "joints": list(ARM_JOINTS)}),
    "vision": StreamSpec("vision", "vision", rate_hz=5.0, delay_s=0.033, corruption=Corruption(noise_std=0.5),
                         options={"camera": "head_cam", "width": 320, "height": 240, "geom_prefix": "hand",
                                  "tracker": "optical_flow", "truth_site": "hand"}),
    "touch": StreamSpec("touch", "touch", rate_hz=5.0, delay_s=0.0,
                        options={"threshold_n": 0.05}),
    "sound": StreamSpec("sound", "sound", rate_hz=5.0, delay_s=0.0,
                        options={"scan_rate_hz": 1000.0}),
}


def is_black(note: int) -> bool:
    """True for the black keys (C#, D#, F#, G#, A#)."""
    return (int(note) % 12) in (1, 3, 6, 8, 10)


def _face_grid(centre, half, axis: int, sign: float, counts: tuple[int, int], margin=(0.0, 0.0),
               trim_hi=(0.0, 0.0)):
    """Box taxels tiling one face of a box (forearm frame): (positions, half-sizes) of a grid."""
    others = [a for a in range(3) if a != axis]
    pos, sizes = [], []
    lo = [centre[a] - half[a] + margin[i] for i, a in enumerate(others)]
    hi = [centre[a] + half[a] - margin[i] - trim_hi[i] for i, a in enumerate(others)]
    steps = [(hi[i] - lo[i]) / counts[i] for i in range(2)]
    for i in range(counts[0]):
        for j in range(counts[1]):
            p = np.array(centre, dtype=float)
            p[axis] = centre[axis] + sign * half[axis]
            p[others[0]] = lo[0] + (i + 0.5) * steps[0]
            p[others[1]] = lo[1] + (j + 0.5) * steps[1]
            s = np.zeros(3)
            s[axis] = TAXEL_HALF_THICKNESS_M
            # 0.5 mm gaps between neighbours: the taxels do not overlap
            s[others[0]] = steps[0] / 2 - 0.00025
            s[others[1]] = steps[1] / 2 - 0.00025
            pos.append(p)
            sizes.append(s)
    return pos, sizes


def _finger_axis() -> np.ndarray:
    # forearm frame: +z distal, palm facing +y (arm4's hand site sits on the +y side of the palm box)
    return np.array([0.0, np.sin(FINGER_BEND_RAD), np.cos(FINGER_BEND_RAD)])


def _texture_hand(spec: mujoco.MjSpec) -> None:
    """Give the hand's visual geoms a checker of two skin tones (``HAND_CHECKER_M`` squares).

    The iCub's hand shows structure to a camera (phalanges and joints, the skin's patches on palm and
    fingertips); arm4's plain-coloured boxes show none, so the only corners an optical-flow tracker
    finds on them are on the silhouette, where the window mixes the hand with the static keys behind
    it and the points stick to the keys. The checker stands in for that structure (an approximation).
    """
    tex = spec.add_texture(name="hand_checker", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=64, height=64,
                           rgb1=[0.92, 0.86, 0.78], rgb2=[0.55, 0.45, 0.38])
    mat = spec.add_material(name="hand_checker")
    mat.textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = tex.name
    mat.texuniform = True
    mat.texrepeat = [1.0 / HAND_CHECKER_M / 2.0] * 2
    for geom in spec.geoms:
        if geom.name.startswith("hand_") and geom.name.endswith("_visual"):
            geom.material = "hand_checker"
            geom.rgba = [1.0, 1.0, 1.0, 1.0]


def add_finger(spec: mujoco.MjSpec) -> list[str]:
    """Add the index finger, the ``fingertip`` site and 60 taxels with touch sensors to ``forearm``.

    The finger starts at the centre of the finger box's distal face; its tip is ``FINGER_REACH_M``
    past it along the bent axis. Taxels (forearm frame, no two overlapping): 1 on the fingertip (a
    sphere around the capsule's end cap), 20 on the palm side of the palm, 20 on its back, 12 on the
    palm side of the finger box, 3 on its back, and 2 on each side of the palm box. Returns the taxel
    names in sensor order.
    """
    forearm = spec.body("forearm")
    d = _finger_axis()
    start = _FINGERS[0] + np.array([0.0, 0.0, _FINGERS[1][2]])
    end = start + (FINGER_REACH_M - FINGER_RADIUS_M) * d
    tip = start + FINGER_REACH_M * d
    for kind, group, contype in (("visual", 2, 0), ("collision", 3, 3)):
        g = forearm.add_geom(name=f"hand_finger_{kind}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                             size=[FINGER_RADIUS_M, 0, 0], fromto=np.concatenate([start, end]), group=group,
                             contype=contype, conaffinity=1 if kind == "collision" else 0,
                             rgba=[0.92, 0.86, 0.78, 1] if kind == "visual" else [0.2, 0.6, 0.9, 0.4])
        g.mass = 0.0
    forearm.add_site(name="fingertip", pos=tip, size=[0.003, 0, 0], rgba=[0.9, 0.1, 0.1, 1], group=4)
    taxels: list[tuple[np.ndarray, np.ndarray, str]] = []
    taxels.append((end, np.array([FINGER_RADIUS_M + TAXEL_HALF_THICKNESS_M, 0, 0]), "sphere"))
    for centre, half, axis, sign, counts, trim in (
            (*_PALM, 1, +1.0, (4, 5), (0.0, 0.0)),       # palm side (y+) of the palm: x by z
            (*_PALM, 1, -1.0, (4, 5), (0.0, 0.0)),       # back of the hand
            (*_FINGERS, 1, +1.0, (4, 3), (0.0, 0.0)),    # palm side of the finger box
            (*_FINGERS, 1, -1.0, (3, 1), (0.0, 0.0)),    # back of the fingers
            (*_PALM, 0, +1.0, (1, 2), (0.0, 0.0)),       # sides of the palm: y by z
            (*_PALM, 0, -1.0, (1, 2), (0.0, 0.0))):
        # the side taxels stop short of the palm and back faces' taxels (their corners would overlap)
        margin = (TAXEL_HALF_THICKNESS_M + 0.0005, 0.0) if axis == 0 else (0.0, 0.0)
        for p, s in zip(*_face_grid(centre, half, axis, sign, counts, margin=margin, trim_hi=trim)):
            taxels.append((p, s, "box"))
    if len(taxels) != N_TAXELS:
        raise AssertionError(f"hand skin has {len(taxels)} taxels, expected {N_TAXELS}")
    names = []
    for i, (p, s, kind) in enumerate(taxels):
        name = f"taxel_{i:02d}"
        forearm.add_site(name=name, pos=p, size=s, group=5, rgba=[0.9, 0.2, 0.2, 0.3],
                         type=mujoco.mjtGeom.mjGEOM_SPHERE if kind == "sphere" else mujoco.mjtGeom.mjGEOM_BOX)
        spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=name)
        names.append(name)
    return names


def _layout(name: str) -> dict:
    if name not in LAYOUTS:
        raise ConfigError(f"unknown keyboard layout {name!r}; valid: {', '.join(LAYOUTS)}")
    return dict(LAYOUTS[name])


def build_keyboard_scene(rng: np.random.Generator, *, layout: str = "front", pivot_x_m: float | None = None,
                         lowest_key_y_m: float | None = None, key_top_z_m: float | None = None,
                         camera_target_m: Iterable[float] | None = None, light_jitter: float = 0.0,
                         home_note: int = 64, camera_eye_m: Iterable[float] | None = None,
                         fovy_deg: float | None = None) -> Scene:
    """The arm before the keyboard (see the module docstring); ``rng`` draws the light jitter only.

    ``layout``: where the keyboard and the gaze are (:data:`LAYOUTS`: ``front``, the paper's Figs. 1 and 6,
    or ``side``, the former layout beside the left shoulder); ``pivot_x_m``, ``lowest_key_y_m``,
    ``key_top_z_m``, ``camera_target_m`` and ``fovy_deg`` override the layout's. ``camera_eye_m``: move the
    eye camera there (world, m) instead of the model's iCub left eye, for experiments on the viewpoint;
    it still looks at ``camera_target_m``.
    """
    lay = _layout(layout)
    pivot_x_m = float(lay["pivot_x_m"] if pivot_x_m is None else pivot_x_m)
    lowest_key_y_m = float(lay["lowest_key_y_m"] if lowest_key_y_m is None else lowest_key_y_m)
    key_top_z_m = float(lay["key_top_z_m"] if key_top_z_m is None else key_top_z_m)
    camera_target_m = lay["camera_target_m"] if camera_target_m is None else camera_target_m
    fovy_deg = float(lay["fovy_deg"] if fovy_deg is None else fovy_deg)
    spec = load_spec(model_path("arm4", "scene.xml"))
    home_values, home_ctrl = _take_home_key(spec)
    set_actuator_mode(spec, "position")
    for joint in ARM_JOINTS:
        spec.joint(joint).armature = ARM_ARMATURE_KG_M2
    for geom in spec.geoms:
        if geom.name.endswith("_collision") and geom.contype == 1:
            geom.contype = 3   # the arm and the torso also touch the keys (conaffinity 2)
    taxels = add_finger(spec)
    _texture_hand(spec)
    spec.visual.global_.offwidth = max(int(spec.visual.global_.offwidth), 320)
    spec.visual.global_.offheight = max(int(spec.visual.global_.offheight), 240)

    kb_spec = load_spec(model_path("keyboard"))
    frame = spec.worldbody.add_frame(pos=[pivot_x_m, lowest_key_y_m, key_top_z_m])
    frame.attach_body(kb_spec.body("keyboard"), _KB_PREFIX, "")
    # attach needs a prefix to keep the keyboard's defaults apart; the key names stay those of the model
    for element in list(spec.bodies) + list(spec.joints) + list(spec.geoms):
        if element.name.startswith(_KB_PREFIX):
            element.name = element.name[len(_KB_PREFIX):]
    # the table under the keyboard's case (case bottom 4 cm below the key tops); laminate, friction 0.6
    span_y = (len([n for n in KEYBOARD_NOTES if not is_black(n)]) - 1) * WHITE_PITCH_M
    table = spec.worldbody.add_body(name="table")
    top_z = key_top_z_m - 0.04
    table.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.17, span_y / 2 + 0.07, 0.015],
                   pos=[pivot_x_m - 0.07, lowest_key_y_m - span_y / 2, top_z - 0.015],
                   rgba=[0.55, 0.45, 0.35, 1], friction=[0.6, 0.005, 0.0001])
    table.add_geom(name="table_leg", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, (top_z - 0.03) / 2],
                   pos=[pivot_x_m + 0.06, lowest_key_y_m - span_y / 2, (top_z - 0.03) / 2],
                   rgba=[0.35, 0.3, 0.25, 1])
    cam = spec.camera("head_cam")
    if camera_eye_m is not None:
        eye = np.asarray(list(camera_eye_m), dtype=float)
        if eye.shape != (3,) or not np.all(np.isfinite(eye)):
            raise ConfigError(f"camera_eye_m must be three finite numbers (m), got {list(camera_eye_m)!r}")
        cam.pos = eye
    cam.quat = look_at_quat(np.asarray(cam.pos, dtype=float), np.asarray(list(camera_target_m), dtype=float))
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
    cam.fovy = fovy_deg
    info: dict[str, Any] = {
        "joints": list(ARM_JOINTS), "encoder_joints": list(ARM_JOINTS), "actuator_mode": "position",
        "notes": list(KEYBOARD_NOTES), "key_joints": [f"key_{n}" for n in KEYBOARD_NOTES],
        "taxels": taxels, "fingertip_site": "fingertip",
        "keyboard": {"layout": layout, "pivot_x_m": pivot_x_m, "lowest_key_y_m": lowest_key_y_m,
                     "key_top_z_m": key_top_z_m, "camera_target_m": [float(v) for v in camera_target_m],
                     "fovy_deg": fovy_deg},
    }
    if light_jitter > 0:
        for light in spec.lights:
            light.diffuse = np.clip(np.asarray(light.diffuse) * (1 + light_jitter * rng.uniform(-1, 1)), 0, 1)
    model = _restore_home_key(spec, home_values, home_ctrl)
    scene = Scene("keyboard", spec, model, info, streams=dict(KEYBOARD_STREAMS))
    # home: the fingertip HOVER_M above the middle of the home key, servos offset for gravity. (Above
    # the press point, 25 mm from the front, most downward primitives carried the finger off the
    # keyboard's front edge: 14 of 80 primitives touched a key instead of 22 here.)
    home_back = (BLACK_LENGTH_M if is_black(home_note) else WHITE_LENGTH_M) / 2
    q_home = fingertip_ik(scene, key_press_point(scene, home_note, depth_m=-HOVER_M, back_m=home_back))
    ctrl = gravity_setpoint(scene, q_home)
    key = spec.key("home")
    qpos = model.qpos0.copy()
    qpos[scene.joint_qpos_indices()] = q_home
    key.qpos = qpos
    key.ctrl = ctrl
    scene.model = spec.compile()
    scene.info["home_qpos"] = q_home.tolist()
    scene.info["home_note"] = int(home_note)
    return scene


def key_joint_names(scene: Scene) -> list[str]:
    return list(scene.info["key_joints"])


def check_note(scene: Scene, note: int) -> int:
    note = int(note)
    if note not in scene.info["notes"]:
        raise ConfigError(f"note {note} is not on the keyboard; keys: MIDI {scene.info['notes'][0]}-"
                          f"{scene.info['notes'][-1]}")
    return note


def key_press_point(scene: Scene, note: int, depth_m: float | None = None, back_m: float | None = None) -> np.ndarray:
    """World point (m) the fingertip aims at to press ``note``: on the key's centre line, near its front.

    ``back_m``: behind the key's front (default ``WHITE_PRESS_BACK_M`` / ``BLACK_PRESS_BACK_M``).
    ``depth_m``: below the key's top surface (negative: above it); default past the bottom of the
    travel at that point by ``PRESS_OVERSHOOT_M``.
    """
    note = check_note(scene, note)
    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    body = data.body(f"key_{note}")
    black = is_black(note)
    if back_m is None:
        back_m = BLACK_PRESS_BACK_M if black else WHITE_PRESS_BACK_M
    lever = (BLACK_LENGTH_M if black else WHITE_LENGTH_M) - back_m
    top = BLACK_RAISE_M if black else 0.0
    if depth_m is None:
        depth_m = lever * np.tan(KEY_TRAVEL_RAD) + PRESS_OVERSHOOT_M
    return body.xpos + np.array([-lever, 0.0, top - depth_m])


_PHYSICS_CACHE: dict[int, Any] = {}


def _physics(scene: Scene):
    from dm_control.mujoco import Physics

    key = id(scene.model)
    if key not in _PHYSICS_CACHE:
        _PHYSICS_CACHE.clear()
        # dm_control's Physics wraps its own MjModel type: rebuild it from the scene's MJCF
        _PHYSICS_CACHE[key] = (scene.model, Physics.from_xml_string(scene.spec.to_xml()))
    return _PHYSICS_CACHE[key][1]


def fingertip_ik(scene: Scene, target_m: np.ndarray, q_init: np.ndarray | None = None, *,
                 tol_m: float = 1e-3) -> np.ndarray:
    """Arm joint angles (rad) that put the ``fingertip`` site at ``target_m`` (world, m).

    Damped least squares from ``dm_control.utils.inverse_kinematics.qpos_from_site_pose`` (position
    only: 3 constraints, 4 joints), started from ``q_init`` (default: a pose with the hand over the
    keyboard, the finger pointing down). Raises :class:`ConfigError` when the point is out of reach.
    """
    from absl import logging as absl_logging
    from dm_control.utils.inverse_kinematics import qpos_from_site_pose

    # an unreachable point is reported below as a ConfigError; absl's own warning would repeat it
    absl_logging.set_verbosity(absl_logging.ERROR)

    physics = _physics(scene)
    q0 = IK_SEED_RAD if q_init is None else np.asarray(q_init, dtype=float)
    with physics.reset_context():
        physics.data.qpos[scene.joint_qpos_indices()] = q0
    res = qpos_from_site_pose(physics, scene.info["fingertip_site"], target_pos=np.asarray(target_m, dtype=float),
                              joint_names=list(ARM_JOINTS), tol=1e-12, max_steps=200, inplace=False)
    q = np.asarray(res.qpos)[scene.joint_qpos_indices()]
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    d = mujoco.MjData(scene.model)
    d.qpos[scene.joint_qpos_indices()] = q
    mujoco.mj_kinematics(scene.model, d)
    err = float(np.linalg.norm(d.site(scene.info["fingertip_site"]).xpos - target_m))
    inside = np.all(q >= ranges[:, 0] - 1e-6) and np.all(q <= ranges[:, 1] + 1e-6)
    if err > tol_m or not inside:
        raise ConfigError(f"fingertip target {np.round(target_m, 4).tolist()} m is out of reach "
                          f"(inverse kinematics ends {err * 1e3:.1f} mm away"
                          f"{'' if inside else ', outside the joint ranges'})")
    return q


def gravity_setpoint(scene: Scene, q: np.ndarray) -> np.ndarray:
    """Position-servo set-points (rad) that hold the arm at ``q`` against gravity: q + g(q) / kp."""
    model = scene.model
    d = mujoco.MjData(model)
    d.qpos[scene.joint_qpos_indices()] = q
    mujoco.mj_forward(model, d)
    bias = d.qfrc_bias[scene.joint_dof_indices()]
    kp = np.array([model.actuator(j).gainprm[0] for j in ARM_JOINTS])
    return np.asarray(q, dtype=float) + bias / kp


def reachable_notes(scene: Scene) -> list[int]:
    """The keys whose hover and press points the fingertip reaches inside the joint ranges (cached)."""
    if "reachable_notes" not in scene.info:
        found = []
        for note in scene.info["notes"]:
            try:
                key_targets(scene, note)
            except ConfigError:
                continue
            found.append(int(note))
        scene.info["reachable_notes"] = found
    return list(scene.info["reachable_notes"])


def key_targets(scene: Scene, note: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (hover, press) that put the fingertip above ``note`` and on it, by inverse kinematics
    (cached on the scene)."""
    cache = scene.info.setdefault("_key_targets", {})
    if note not in cache:
        q_hover = fingertip_ik(scene, key_press_point(scene, note, depth_m=-HOVER_M))
        q_press = fingertip_ik(scene, key_press_point(scene, note), q_init=q_hover)
        cache[note] = (q_hover, q_press)
    return cache[note]





def task_figures(scene: Scene, notes: Iterable[int] = (64, 67), *, width: int = 320, height: int = 240) -> dict:
    """The figures of the scene that decide the imitation task, per played key (geometry only).

    ``line_of_sight_across_row``: of a slide of the hand along the eye camera's line of sight to the
    key's press point (which one camera cannot see), the share that lands across the key row (world y);
    ``slide_within_clearance_mm``: the slide along that line that keeps the fingertip within
    :data:`NEIGHBOUR_CLEARANCE_M` of the key's centre line; ``px_per_key_pitch``: the image distance
    between the press points of the key and its white neighbour one pitch away (``width`` x
    ``height`` image); ``press_point_px``: where the press point is in the image (in view or not);
    ``eye_distance_m``; ``reachable``: the hover and press points are reached with the four arm joints
    (:func:`key_targets`). Also the camera's field of view, the clearance and where the fingertip is
    in the image at home.
    """
    model = scene.model
    data = mujoco.MjData(model)
    qi = scene.joint_qpos_indices()
    data.qpos[qi] = scene.info["home_qpos"]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    eye = data.cam("head_cam").xpos.copy()
    home_px = project_points(model, data, "head_cam", data.site(scene.info["fingertip_site"]).xpos, width, height)
    out: dict = {"layout": scene.info["keyboard"].get("layout"), "image_px": [int(width), int(height)],
                 "fovy_deg": float(model.cam_fovy[model.camera("head_cam").id]), "eye_m": eye.tolist(),
                 "neighbour_clearance_mm": NEIGHBOUR_CLEARANCE_M * 1e3,
                 "fingertip_at_home_px": home_px.tolist(), "keys": {}}
    for note in notes:
        p = key_press_point(scene, note)
        ray = (p - eye) / np.linalg.norm(p - eye)
        share = float(abs(ray[1]))
        uv = project_points(model, data, "head_cam", np.stack([p, p + np.array([0.0, WHITE_PITCH_M, 0.0])]),
                            width, height)
        try:
            key_targets(scene, int(note))
            reachable = True
        except ConfigError:
            reachable = False
        out["keys"][str(int(note))] = {
            "line_of_sight_across_row": share,
            "slide_within_clearance_mm": float(NEIGHBOUR_CLEARANCE_M / share * 1e3) if share > 0 else float("inf"),
            "px_per_key_pitch": float(np.linalg.norm(uv[1] - uv[0])),
            "press_point_px": uv[0].tolist(),
            "in_view": bool(np.all(np.isfinite(uv[0])) and 0 <= uv[0][0] < width and 0 <= uv[0][1] < height),
            "eye_distance_m": float(np.linalg.norm(p - eye)),
            "reachable": reachable}
    return out


def format_task_figures(fig: dict) -> str:
    """:func:`task_figures` as lines of text (``testbed scene keyboard`` prints them)."""
    lines = [f"keyboard layout {fig['layout']}: eye camera {fig['image_px'][0]} x {fig['image_px'][1]} px, fovy "
             f"{fig['fovy_deg']:.1f} deg, at {np.round(fig['eye_m'], 3).tolist()} m; fingertip at home at "
             f"{np.round(fig['fingertip_at_home_px'], 1).tolist()} px; clearance to the white neighbours "
             f"{fig['neighbour_clearance_mm']:.1f} mm across the row"]
    for note, k in fig["keys"].items():
        lines.append(f"  key {note}: {k['line_of_sight_across_row']:.2f} of a line-of-sight slide lands across the "
                     f"key row ({k['slide_within_clearance_mm']:.0f} mm of slide stay within the clearance), "
                     f"{k['px_per_key_pitch']:.1f} px per key pitch, {k['eye_distance_m']:.2f} m from the eye, "
                     f"{'in view' if k['in_view'] else 'OUT OF VIEW'} at "
                     f"{np.round(k['press_point_px'], 1).tolist()} px, "
                     f"{'reachable' if k['reachable'] else 'NOT reachable'} with the four arm joints")
    return "\n".join(lines)
