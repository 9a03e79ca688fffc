"""Sound: key switches scanned at 1 kHz give note events; a probe presses the real sprung keys."""

import mujoco
import numpy as np
import pytest

import sim  # noqa: F401  (sets MUJOCO_GL before anything renders)
from models import model_path
from sim.run import Run
from sim.scenes.base import Scene
from sim.sensors import PhysicsChunk
from sim.sensors.sound import SoundSensor, midi_velocity
from sim.streams import StreamSpec

NOTES = list(range(48, 73))
TRAVEL = 0.0625
SOUND = StreamSpec("sound", "sound", rate_hz=5.0, options={"scan_rate_hz": 1000.0})
PROBE_X = -0.125          # 25 mm behind the white key's front (keyboard frame)


def _keyboard_scene(with_probe: bool, note: int = 60) -> Scene:
    spec = mujoco.MjSpec.from_file(str(model_path("keyboard", "scene.xml")))
    if with_probe:
        white = [n for n in NOTES if n % 12 not in (1, 3, 6, 8, 10)]
        y = -white.index(note) * 0.0235
        probe = spec.worldbody.add_body(name="probe", pos=[PROBE_X, y, 0.0], gravcomp=1.0)
        probe.add_joint(name="probe_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], range=[-0.02, 0.05])
        # the sphere's bottom is the slide coordinate: 0 = resting on the key top
        probe.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], pos=[0, 0, 0.005], mass=0.5,
                       contype=2, conaffinity=0, solref=[0.005, 1.0])
        act = spec.add_actuator(name="probe_z", target="probe_z", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=20000.0, dampratio=1.0)
    model = spec.compile()
    return Scene("keys", spec, model, {"notes": NOTES}, streams={"sound": SOUND})


def _press(depth_m: float, press_s: float = 0.1, total_s: float = 1.0, split_s: float | None = None):
    scene = _keyboard_scene(True)
    data = scene.make_data()
    data.qpos[-1] = 0.005
    data.ctrl[:] = 0.005

    def commands(t):
        # down in press_s, hold, up again from 0.5 s
        down = 0.005 - (0.005 + depth_m) * np.clip((t - 0.1) / press_s, 0, 1)
        up = np.clip((t - 0.5) / press_s, 0, 1)
        return (down + (0.005 - down) * up)[:, None]

    run = Run(scene, rng=np.random.default_rng(0), data=data)
    if split_s is not None:
        run.advance(split_s, commands=commands)
    run.advance(total_s, commands=commands)
    return run.sensors["sound"], run


def test_press_7mm_sounds_one_note_on_and_one_off_neighbours_silent():
    sound, run = _press(0.007)
    assert [(e.note, e.on) for e in sound.events] == [(60, True), (60, False)]
    on, off = sound.events
    assert 0.1 < on.t_s < 0.25 and 0.5 < off.t_s < 0.7
    samples = run.samples("sound")
    held = (samples.t_s > on.t_s) & (samples.t_s < off.t_s)
    assert np.all(samples.value[held, 0] == 60) and np.all(samples.value[~held, 0] == 0)


def test_shallow_press_sounds_nothing():
    sound, _ = _press(0.0015)
    assert sound.events == []


def test_faster_press_gives_higher_velocity():
    slow, _ = _press(0.007, press_s=0.2)
    fast, _ = _press(0.007, press_s=0.02)
    assert fast.events[0].velocity > slow.events[0].velocity + 10


def test_continued_run_gives_identical_events():
    whole, _ = _press(0.007)
    split, _ = _press(0.007, split_s=0.1703)
    assert split.events == whole.events


def _chunk(model, t_s, q_key):
    nstate = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.zeros((len(t_s), nstate))
    state[:, 0] = t_s
    state[:, 1:1 + model.nq] = q_key
    return PhysicsChunk(model, t_s, float(t_s[-1] + 1e-3), state, np.zeros((len(t_s), 0)),
                        np.zeros((len(t_s), 0)), np.zeros((len(t_s), model.nv)))


def test_switch_times_give_the_hand_computed_velocity():
    scene = _keyboard_scene(False)
    sensor = SoundSensor(SOUND, scene, np.random.default_rng(0))
    t = np.arange(1000) * 1e-3
    q = np.zeros((1000, 25))
    k = NOTES.index(64)
    # a ramp of 0.25 rad/s from t = 0.1 s: 20 % of the travel at 0.15 s, 80 % at 0.30 s; released at
    # the same speed from 0.6 s: the second switch opens at 0.65 s, the first at 0.80 s
    q[:, k] = np.clip(0.25 * (t - 0.1) + 1e-9, 0, TRAVEL)
    q[t >= 0.6, k] = np.clip(TRAVEL - 0.25 * (t[t >= 0.6] - 0.6) - 1e-9, 0, TRAVEL)
    # D4 goes to half its travel only; F4 is struck twice without letting the first switch open
    q[:, NOTES.index(62)] = 0.5 * TRAVEL * (t > 0.2)
    f4 = NOTES.index(65)
    q[:, f4] = np.where((t > 0.1) & (t < 0.9), TRAVEL, 0.0)
    q[(t > 0.4) & (t < 0.5), f4] = 0.5 * TRAVEL
    sensor.sample(_chunk(scene.model, t[:437], q[:437]))
    sensor.sample(_chunk(scene.model, t[437:], q[437:]))
    assert [(e.note, e.on) for e in sensor.events] == [(65, True), (64, True), (64, False), (65, False)]
    on, off = sensor.events[1], sensor.events[2]
    assert on.t_s == pytest.approx(0.300) and on.velocity == midi_velocity(0.300 - 0.150)
    assert off.t_s == pytest.approx(0.800) and off.velocity == 0
    # both F4 switches closed in one scan: the fastest velocity one scan allows
    assert sensor.events[0].t_s == pytest.approx(0.101) and sensor.events[0].velocity == midi_velocity(0.001)
    assert sensor.events[3].t_s == pytest.approx(0.900)


def test_midi_velocity_ends_and_middle():
    assert midi_velocity(0.002) == 127 and midi_velocity(0.0005) == 127
    assert midi_velocity(0.2) == 1 and midi_velocity(1.0) == 1
    assert midi_velocity(0.02) == 64   # the geometric middle of 2 ms and 200 ms
