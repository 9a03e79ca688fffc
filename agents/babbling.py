"""Motor babbling on the keyboard (paper 002, eq. 10): velocity primitives from the home pose, the
sensorimotor data x, m, x' and the matrices S and A (eqs. 5-6, 11-14).

``babble_keyboard(seed, n_primitives)`` returns :class:`agents.sensorimotor.SensorimotorData`;
``run_keyboard_babbling`` also returns the run (for the recording).
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from agents.primitives import VelocityPrimitiveBabbling
from agents.sensorimotor import SensorimotorData, actuation_matrix, primitive_notes, sensory_matrix, state_from_streams
from common.errors import ConfigError
from sim.run import Run
from sim.scenes.arm import ARM_JOINTS
from sim.scenes.base import Scene
from sim.scenes.keyboard import KEY_TRAVEL_RAD, build_keyboard_scene, key_joint_names
from sim.sensors.camera import tracker_stats
from sim.sensors.sound import events_array
from sim.streams import StreamSpec


#: D of eq. 10 on the keyboard, s: 1600 points at 5 Hz over 80 primitives (paper 002, sec. 5.1)
PRIMITIVE_DURATION_S = 4.0


def run_keyboard_babbling(seed: int = 0, n_primitives: int = 80, *, primitive_duration_s: float = PRIMITIVE_DURATION_S,
                          v_max_rad_s: float = 0.1, scene: Scene | None = None, stream_overrides: Iterable[str] = (),
                          key_rate_hz: float = 100.0, recorder=None, record_rate_hz: float = 30.0, progress=None):
    """Babble (eq. 10) on the keyboard from the home pose; returns (SensorimotorData, the Run).

    Position servos track the integral of the velocity primitives from the home pose (as the iCub's
    velocity interface does), offset by the home pose's gravity sag (constant: the primitives move
    each joint by at most ``v_max D / 2``). Speeds ``v_{j,i} ~ U(-v_max, v_max)``. Besides the scene's
    streams a ``keys`` stream samples every key angle at ``key_rate_hz`` (for the recording and for
    counting the primitives that moved a key). ``data.info`` holds the per-primitive counts.
    """

    if n_primitives < 1:
        raise ConfigError(f"n_primitives must be >= 1, got {n_primitives}")
    if not v_max_rad_s > 0:
        raise ConfigError(f"v_max_rad_s must be > 0, got {v_max_rad_s}")
    rng_scene, rng_ctrl, rng_streams = np.random.default_rng(seed).spawn(3)
    scene = build_keyboard_scene(rng_scene) if scene is None else scene
    specs = scene.stream_specs(list(stream_overrides))
    for needed in ("proprio", "sound"):
        if needed not in specs:
            raise ConfigError(f"keyboard babbling needs the {needed!r} stream; do not disable it")
    specs["keys"] = StreamSpec("keys", "proprio", rate_hz=key_rate_hz,
                               options={"joints": key_joint_names(scene), "derivatives": "simulator"})
    half_period = primitive_duration_s / 2 * specs["proprio"].rate_hz
    if abs(half_period - round(half_period)) > 1e-9:
        raise ConfigError(f"primitive_duration_s / 2 = {primitive_duration_s / 2} s must be a whole number of "
                          f"proprio periods (1 / {specs['proprio'].rate_hz} Hz) so S pairs samples by time")
    model = scene.model
    ranges = np.array([model.joint(j).range for j in ARM_JOINTS])
    data = scene.make_data()
    q_home = data.qpos[scene.joint_qpos_indices()].copy()
    sag = data.ctrl.copy() - q_home
    babble = VelocityPrimitiveBabbling(rng_ctrl, ranges, v_min=-v_max_rad_s, v_max=v_max_rad_s,
                                       duration_s=primitive_duration_s, q_start=q_home)
    duration_s = n_primitives * primitive_duration_s
    run = Run(scene, specs, rng=rng_streams, data=data, recorder=recorder, record_rate_hz=record_rate_hz,
              keep_trace=False)
    run.advance(duration_s, commands=lambda t: babble.position(t) + sag, progress=progress)
    streams = {k: run.samples(k) for k in specs}
    width = int(specs["vision"].options.get("width", 320)) if "vision" in specs else 1
    height = int(specs["vision"].options.get("height", 240)) if "vision" in specs else 1
    t_s, x, names = state_from_streams(streams, ranges, (width, height))
    m = babble.velocity(t_s)
    t0 = np.arange(n_primitives) * primitive_duration_s
    events = events_array(run.sensors["sound"].events)
    notes = primitive_notes(events, t0, primitive_duration_s)
    S, s_names = sensory_matrix(t_s, x, names, t0, primitive_duration_s, notes)
    A = actuation_matrix(babble.primitives(n_primitives))
    # per primitive: a key moved (past 10 % of its travel) / the hand touched something
    keys = streams["keys"]
    moved = np.max(keys.truth[:, :len(scene.info["notes"])], axis=1) > 0.1 * KEY_TRAVEL_RAD
    prim_of_key = np.minimum((keys.t_s // primitive_duration_s).astype(int), n_primitives - 1)
    keys_moved = np.zeros(n_primitives, dtype=bool)
    keys_moved[prim_of_key[moved]] = True
    touching = np.zeros(n_primitives, dtype=bool)
    if "touch" in streams:
        touch = streams["touch"]
        prim = np.minimum((touch.t_s // primitive_duration_s).astype(int), n_primitives - 1)
        touching[prim[touch.truth[:, -1] > 0]] = True
    info = {"seed": int(seed), "n_primitives": int(n_primitives), "v_max_rad_s": float(v_max_rad_s),
            "layout": scene.info.get("keyboard", {}).get("layout"),
            "home_qpos": q_home.tolist(), "joint_ranges": ranges.tolist(), "image_size": [width, height],
            "primitives_touching": int(touching.sum()), "primitives_keys_moved": int(keys_moved.sum()),
            "primitives_with_note": int(np.count_nonzero(notes)),
            "notes": sorted({int(n) for n in events["note"][events["on"]]}) if len(events) else [],
            "mujoco_warnings": run.warnings(),
            "vision_tracker": tracker_stats(run.sensors["vision"]) if "vision" in run.sensors else None}
    smd = SensorimotorData(t_s=t_s[:-1], x=x[:-1], m=m[:-1], x_next=x[1:], x_names=names,
                           m_names=[f"v_{j}" for j in ARM_JOINTS], S=S, A=A, s_names=s_names,
                           primitive_t0_s=t0, primitive_duration_s=float(primitive_duration_s), notes=notes,
                           events=events, info=info)
    return smd, run



def babble_keyboard(seed: int = 0, n_primitives: int = 80, **options) -> SensorimotorData:
    """Motor babbling on the keyboard (eq. 10): the :class:`agents.sensorimotor.SensorimotorData` of
    :func:`run_keyboard_babbling` (same options)."""
    data, run = run_keyboard_babbling(seed, n_primitives, **options)
    run.close()
    return data
