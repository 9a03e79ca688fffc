"""The run engine: continuation is exact, closed loops react to what they sense, bad runs stop loudly."""

import numpy as np
import pytest

from agents.primitives import MinimumJerkPointToPoint
from common.errors import SimulationError, StreamError
from sim.run import Action, Run
from sim.scenes import ARM_JOINTS, SCENES, build_scene

# every stream option worth continuing: noise, drift, quantisation, dropout, DSP derivatives, latency
_CORRUPT = ["proprio.drift_std_per_sqrt_s=0.001", "proprio.dropout_prob=0.2", "wrench.drift_std_per_sqrt_s=0.05",
            "wrench.dropout_prob=0.3", "wrench.rate_hz=333", "depth.rate_hz=7", "vision.rate_hz=5",
            "vision.dropout_prob=0.2"]


def _arm(seed=0):
    return build_scene("identify", np.random.default_rng(seed))


def _moves(scene, seed=0):
    ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
    q0 = scene.make_data().qpos[scene.joint_qpos_indices()]
    return MinimumJerkPointToPoint(np.random.default_rng(seed), ranges, move_duration_s=0.4, q_start=q0)


def _assert_same_samples(a: Run, b: Run):
    assert set(a.specs) == set(b.specs)
    for name in a.specs:
        sa, sb = a.samples(name), b.samples(name)
        assert len(sa) > 0, name
        for field in ("t_s", "t_available_s", "value", "truth", "valid"):
            np.testing.assert_array_equal(getattr(sa, field), getattr(sb, field), err_msg=f"{name}.{field}")


def test_two_advances_equal_one_for_every_arm_stream():
    scene = _arm()
    specs = scene.stream_specs(_CORRUPT)
    moves = _moves(scene)

    def commands(t):
        return moves.commands(t, "position")

    whole = Run(scene, specs, rng=np.random.default_rng(3), chunk_s=0.25)
    whole.advance(1.0, commands=commands)
    halves = Run(scene, specs, rng=np.random.default_rng(3), chunk_s=0.25)
    halves.advance(0.4137, commands=commands)   # not on a chunk, sample or camera boundary
    halves.advance(1.0, commands=commands)
    _assert_same_samples(whole, halves)
    np.testing.assert_array_equal(whole.trace()["qpos"], halves.trace()["qpos"])


@pytest.mark.parametrize("scene_name", sorted(SCENES))
def test_every_scene_declares_streams_and_continues_exactly(scene_name):
    scene = build_scene(scene_name, np.random.default_rng(0))
    assert scene.streams, f"scene {scene_name!r} declares no streams"
    specs = scene.stream_specs([o for o in _CORRUPT if o.split(".")[0] in scene.streams])

    class Wiggle:
        """A closed-loop controller that reacts to the newest sample of every stream it gets."""
        rate_hz = 40.0

        def __init__(self):
            self.seen = []

        def act(self, now_s, obs):
            self.seen.append(tuple(obs.count(n) for n in sorted(obs.keys())))
            lo, hi = scene.model.actuator_ctrlrange.T
            return Action(ctrl=lo + (hi - lo) * (0.5 + 0.1 * np.sin(7.0 * now_s)))

    runs = []
    for cut in (None, 0.2113):
        run = Run(scene, specs, rng=np.random.default_rng(5), chunk_s=0.1)
        ctrl = Wiggle()
        if cut is not None:
            run.advance(cut, ctrl)
        run.advance(0.5, ctrl)
        runs.append((run, ctrl))
    _assert_same_samples(runs[0][0], runs[1][0])
    assert runs[0][1].seen == runs[1][1].seen
    assert runs[0][0].warnings() == {}


class _HoldElbow:
    """Proportional-integral position correction on the observed elbow angle."""

    rate_hz = 100.0

    def __init__(self, target_rad, elbow_idx, base_ctrl, gain=1.5):
        self.target_rad = target_rad
        self.elbow = elbow_idx
        self.base = base_ctrl.copy()
        self.gain = gain
        self.integral = 0.0
        self.commands = []

    def act(self, now_s, obs):
        q = obs.latest("proprio")
        ctrl = self.base.copy()
        if q is not None:
            self.integral += (self.target_rad - q[self.elbow]) / self.rate_hz
            ctrl[self.elbow] = self.target_rad + self.gain * 20.0 * self.integral
        self.commands.append(ctrl.copy())
        return Action(ctrl=ctrl)


def test_closed_loop_holds_a_target_under_a_push_that_open_loop_replay_does_not():
    scene = _arm()
    specs = scene.stream_specs(["proprio.rate_hz=100", "proprio.derivatives=simulator"],
                               disabled=("wrench", "depth", "vision"))
    elbow = ARM_JOINTS.index("elbow")
    data0 = scene.make_data()
    target = float(data0.qpos[scene.joint_qpos_indices()][elbow])
    forearm = scene.model.body("forearm").id
    push = np.zeros((scene.model.nbody, 6))
    push[forearm, 2] = -25.0   # 25 N down on the forearm, from t = 0.5 s

    closed = Run(scene, specs, rng=np.random.default_rng(0))
    ctrl = _HoldElbow(target, elbow, data0.ctrl)
    closed.advance(0.5, ctrl)
    closed.data.xfrc_applied[:] = push
    closed.advance(3.0, ctrl)
    q_closed = closed.trace()["qpos"][-200:, scene.joint_qpos_indices()[elbow]]

    # the commands that held the arm without the push, replayed open loop with the push
    free = Run(scene, specs, rng=np.random.default_rng(0))
    ctrl_free = _HoldElbow(target, elbow, data0.ctrl)
    free.advance(3.0, ctrl_free)
    cmds = np.array(ctrl_free.commands)

    def replay(t):
        tick = np.round(t / scene.model.opt.timestep).astype(int) // 10   # 100 Hz ticks on 1 kHz physics
        return cmds[np.minimum(tick, len(cmds) - 1)]

    open_loop = Run(scene, specs, rng=np.random.default_rng(0))
    open_loop.advance(0.5, commands=replay)
    open_loop.data.xfrc_applied[:] = push
    open_loop.advance(3.0, commands=replay)
    q_open = open_loop.trace()["qpos"][-200:, scene.joint_qpos_indices()[elbow]]

    err_closed = np.abs(q_closed - target).max()
    err_open = np.abs(q_open - target).max()
    assert err_closed < 0.01, err_closed
    assert err_open > 5 * err_closed, (err_open, err_closed)


def test_controller_sees_only_samples_measured_before_now_and_after_latency():
    scene = _arm()
    specs = scene.stream_specs(["proprio.rate_hz=50", "proprio.delay_s=0.03"], disabled=("wrench", "depth", "vision"))
    seen = []

    class Probe:
        rate_hz = 50.0

        def act(self, now_s, obs):
            seen.append((now_s, obs.latest_time("proprio"), obs.count("proprio")))

    Run(scene, specs, rng=np.random.default_rng(0)).advance(0.2, Probe())
    for now_s, latest_t, count in seen:
        if count:
            assert latest_t + 0.03 <= now_s + 1e-9
            assert latest_t > now_s - 0.03 - 0.02 - 1e-9   # the newest one that had arrived
    assert seen[0][2] == 0 and seen[-1][2] > 0


def test_action_of_wrong_shape_or_nan_is_refused():
    scene = _arm()
    run = Run(scene, {}, rng=np.random.default_rng(0))

    class Bad:
        rate_hz = 10.0

        def __init__(self, value):
            self.value = value

        def act(self, now_s, obs):
            return Action(ctrl=self.value)

    with pytest.raises(ValueError, match="ctrl has shape"):
        run.advance(0.2, Bad(np.zeros(3)))
    with pytest.raises(ValueError, match="not finite"):
        Run(scene, {}, rng=np.random.default_rng(0)).advance(0.2, Bad(np.full(scene.model.nu, np.nan)))


def test_diverging_physics_stops_the_run_with_the_time_and_cause():
    scene = _arm()
    data = scene.make_data()
    data.qpos[scene.joint_qpos_indices()] = 100.0   # far outside every joint range: the limits explode
    data.ctrl[:] = 100.0
    run = Run(scene, {}, rng=np.random.default_rng(0), data=data)
    with pytest.raises(SimulationError, match=r"at t = [0-9.]+ s.*likely cause"):
        run.advance(1.0)


def test_non_finite_stream_values_stop_the_run():
    scene = _arm()
    specs = scene.stream_specs(["wrench.noise_std=nan"], disabled=("depth", "vision"))
    run = Run(scene, specs, rng=np.random.default_rng(0))
    hold = scene.make_data().ctrl.copy()
    with pytest.raises(StreamError, match="wrench"):
        run.advance(0.1, commands=lambda t: np.tile(hold, (len(t), 1)))


def test_advance_backwards_is_refused():
    scene = _arm()
    run = Run(scene, {}, rng=np.random.default_rng(0))
    run.advance(0.1)
    with pytest.raises(ValueError, match="before the run's time"):
        run.advance(0.05)
    assert run.now_s == pytest.approx(0.1)


def test_controller_receives_note_events_only_after_their_latency():
    from agents.demonstrator import Demonstrator

    scene = build_scene("keyboard", np.random.default_rng(0))
    specs = scene.stream_specs(["sound.delay_s=0.05"])
    run = Run(scene, specs, rng=np.random.default_rng(0))
    player = Demonstrator(scene, [64])
    heard = []

    class Listen:
        rate_hz = player.rate_hz

        def act(self, now_s, obs):
            for e in obs.events("sound"):
                assert e.t_available_s <= now_s + 1e-9
            heard.append(len([e for e in obs.events("sound") if e.on]))
            return player.act(now_s, obs)

    run.advance(4.0, Listen())
    all_on = [e for e in run.sensors["sound"].events if e.on]
    assert [e.note for e in all_on] == [64]
    assert heard[-1] == 1 and heard[0] == 0
    with pytest.raises(KeyError, match="no events"):
        run.observations().events("proprio")


def _step_rows(trace_t_s, sample_t_s):
    """The physics step whose starting state a sample at each instant reads (the step at or before it)."""
    return np.searchsorted(trace_t_s, sample_t_s + 1e-9, side="right") - 1


@pytest.mark.parametrize("chunk_s, cuts", [(0.5, (0.9,)), (0.03, (0.0005, 0.002, 0.4137, 0.9))])
def test_proprio_samples_are_the_dsp_differences_of_the_whole_corrupted_encoder_trace(chunk_s, cuts):
    """The stream samples (zero-order hold at 50 Hz) the backward differences of paper 003, eq. 1.1,
    applied twice to the encoder corrupted at every physics step: whatever the chunks (shorter than the
    two windows the differences reach back, or longer), every sample equals that run-long computation."""
    from sim.scenes import build_arm_scene
    from sim.streams import CorruptionState, backward_difference

    scene = build_arm_scene(np.random.default_rng(0), series_elastic=True)   # encoders on the motor side
    specs = scene.stream_specs(["proprio.noise_std=0.002", "proprio.drift_std_per_sqrt_s=0.01", "proprio.window=9"],
                               disabled=("depth", "vision"))
    moves = _moves(scene)
    run = Run(scene, specs, rng=np.random.default_rng(4), chunk_s=chunk_s)
    for cut in cuts:
        run.advance(cut, commands=lambda t: moves.commands(t, "position"))
    tr = run.trace()
    got = run.samples("proprio")

    spec = specs["proprio"]
    child = dict(zip(sorted(specs), np.random.default_rng(4).spawn(len(specs))))["proprio"]
    encoders = scene.joint_qpos_indices(scene.info["encoder_joints"])
    q_enc, _ = CorruptionState(spec.corruption, child).apply(tr["qpos"][:, encoders], tr["t"])
    dt = scene.model.opt.timestep
    qd = backward_difference(q_enc, 9, dt)
    qdd = backward_difference(qd, 9, dt)
    rows = _step_rows(tr["t"], got.t_s)
    assert len(rows) == 45 and rows[0] == 0
    np.testing.assert_array_equal(got.value, np.hstack([q_enc, qd, qdd])[rows])
    links, dofs = scene.joint_qpos_indices(), scene.joint_dof_indices()
    np.testing.assert_array_equal(got.truth, np.hstack([tr["qpos"][:, links], tr["qvel"][:, dofs],
                                                        tr["qacc"][:, dofs]])[rows])


def test_run_physics_is_a_plain_mj_step_loop_of_the_same_commands():
    """The trace (state each step starts from, sensor readings, accelerations) is bit for bit what a
    hand-written mj_step loop gives under the same commands, over chunks and advances; applied wrenches
    of zero (sent to the rollout every step) give the same physics as none."""
    import mujoco

    scene = _arm()
    moves = _moves(scene)
    model = scene.model
    n = 700
    t = np.arange(n) * model.opt.timestep
    ctrl = moves.commands(t, "position")
    data = scene.make_data()
    qpos, sensordata, qvel = [], [], []
    for k in range(n):
        qpos.append(data.qpos.copy())
        qvel.append(data.qvel.copy())
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
        sensordata.append(data.sensordata.copy())
    qvel.append(data.qvel.copy())

    def cmd(tt):
        return moves.commands(tt, "position")

    for wrench in (None, lambda tt: np.zeros((len(tt), model.nbody, 6))):
        run = Run(scene, {}, rng=np.random.default_rng(0), chunk_s=0.25)
        run.advance(0.3137, commands=cmd, applied_wrench=wrench)
        run.advance(n * model.opt.timestep, commands=cmd, applied_wrench=wrench)
        tr = run.trace()
        np.testing.assert_array_equal(tr["qpos"], np.array(qpos))
        np.testing.assert_array_equal(tr["sensordata"], np.array(sensordata))
        np.testing.assert_array_equal(tr["qacc"], np.diff(np.array(qvel), axis=0) / model.opt.timestep)
        np.testing.assert_array_equal(run.data.qpos, data.qpos)


@pytest.mark.parametrize("scene_name", ["identify", "keyboard", "grasp"])
def test_short_chunks_stepped_from_python_equal_rollout_bit_for_bit(scene_name):
    """A closed loop's short chunks are stepped with mj_step from Python: the same states, sensor
    readings and samples as ``mujoco.rollout`` over one long chunk."""
    from sim.scenes import build_scene
    scene = build_scene(scene_name, np.random.default_rng(0))
    specs = scene.stream_specs(disabled=[n for n, s in scene.streams.items()
                                         if s.modality in ("depth", "rgb", "vision")])
    ctrl = scene.make_data().ctrl + 0.2

    def run(**kwargs):
        r = Run(scene, specs, rng=np.random.default_rng(1), **kwargs)
        return r.advance(0.3, commands=lambda t: np.tile(ctrl, (len(t), 1)))

    rolled = run(chunk_s=0.5, python_steps_below=0)
    stepped = run(chunk_s=0.006)
    assert stepped.chunk_steps < stepped.python_steps_below
    for key, value in rolled.trace().items():
        np.testing.assert_array_equal(stepped.trace()[key], value, err_msg=key)
    for name in specs:
        np.testing.assert_array_equal(stepped.samples(name).value, rolled.samples(name).value, err_msg=name)
