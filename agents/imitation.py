"""Imitation of demonstrated notes on the keyboard with the range-search inverse model (paper 002, 3.2-3.3, 5.2).

The pieces, in the order a trial uses them:

- :func:`demonstrate`: the scripted :class:`sim.scenes.keyboard.Demonstrator` plays the notes; the imitator
  receives only what paper 002 gives its robot: the demonstrator's hand image trajectory (its
  ``vision`` stream, resampled to ``n_target`` points, 135 by default, over the demonstration), a
  synthetic touch reference (``p* = 1`` while a key should be down, else 0: section 4, "designed as a
  piece-wise constant reference") and, for a constrained joint, its start angle. The notes the
  demonstrator's sound stream heard are the ground truth. The demonstrator's encoder log at the same
  points is kept too (:attr:`Demonstration.q_rad`): with ``proprio_reference="demonstrated"`` it becomes
  a synthetic joint-angle target for every joint (:func:`demonstrated_joint_reference`), as the paper
  inputs "synthetic target trajectories" where a real robot would need motion capture.
- :class:`Experience`: what babbling gave (``S`` of eq. 5 with a binary touch row, ``A`` of eq. 6) and
  the forward-model ensemble (eqs 2-4) learned on the babbling steps; built once per run
  (:func:`experience_from_babbling`) and copied by every trial.
- :class:`Imitator`: the closed-loop controller (``rate_hz``, ``act(now_s, obs)``). It reads the
  run's observations only (proprio, vision, touch, and the sound events for bookkeeping), never the
  simulator's state. At each reference point k it forms ``eps = r_k - x`` over the referenced
  dimensions (hand u, v, binary touch, and the proprioceptive row of every constrained joint, whose
  reference is its start angle; with a joint reference, every joint's row, the constrained ones still
  referenced to their start angles), asks the inverse model for ``v*`` (eqs 7-9), and moves the position
  servos' set-points by ``v* T`` (the iCub's velocity interface, as babbling does). Algorithm 1 runs
  beside it (:class:`learners.inverse_model.ImitationSupervisor`).
- :func:`imitation_trial`: one trial from the scene's home pose (babbling's start pose); success when
  the note-ons heard (repeats merged) equal the demonstrated ones.

Choices the paper leaves open, made here:

- **Touch is binary** (any taxel on: :func:`agents.sensorimotor.touch_contact`), as section 4's worked
  example has it; the mean over 60 taxels of eq. 13 is ~1/60 for a fingertip.
- **Time scale.** ``S`` holds changes over ``D/2`` of a primitive held at ``v``; the command is used
  as a velocity for one control step ``T = 1 / rate_hz`` (unscaled, see
  :mod:`learners.inverse_model`), times ``command_gain`` and with its largest joint speed capped at
  ``max_speed_rad_s`` (the direction kept). The gain is 3 by default: each step then closes
  ``3 T / (D/2)`` = 30 % of the error at 5 Hz; with 1 (10 % per step) the hand lagged the reference by
  about 2 s and its vision MSE was about ten times larger. An executed step ``(dx, m)`` enters ``S`` and
  ``A`` as ``(dx (D/2) / T, m)``, the change the same velocity would have made over ``D/2``, so its
  column is commensurate with the babbling columns; the binary touch change is entered as it is (a
  contact made within a step is not a rate).
- **Both halves of a primitive.** Every babbling column ``(s, a)`` also enters S and A as
  ``(-s, -a)`` (``mirror_primitives``): eq. 10's second half returns from the peak with ``-v``, so it
  is experience too, and it is the only babbling experience of breaking a contact (all primitives
  start in the air); without it the search is empty whenever the hand touches where the reference
  says it should not, and the arm stays on the keys.
- **Latency.** A sample is measured at the start of the physics step at its instant, so at tick
  ``t_k`` the newest samples are those of ``t_(k-1)``: the command is computed from them (one tick of
  dead time) and a step's ``(x, m) -> x'`` is paired by measurement time, never by index.
- **Algorithm 1.** ``e_r = x* - x_r`` is the reference of the step minus the state it reached;
  ``e_p = x' - x_r`` the ensemble's prediction (from the efferent copy ``[x, m]``) minus the state
  reached, both over the referenced dimensions; the ensemble predicts each executed step first and
  then learns it. After ``kappa_bar`` low-confidence steps ``n_explore`` babbling primitives of eq. 10
  (speeds ``U(-v_max, v_max)``, constrained joints 0) are executed from the current pose; each gives a
  column of ``S`` and ``A``, and its steps are learned by the ensemble. The reference waits meanwhile.
- **What one camera leaves free.** The referenced rows (hand u, v, binary touch, held joints) fix the
  hand only up to the eye camera's line of sight: with three or four joints free, a pose whose hand
  image matches the demonstration may sit deeper along that line, and nothing in ``eps`` pulls it
  back (it is the paper's method, not a defect of the search, when only the held joint has a
  proprioceptive reference). :func:`fingertip_placement` measures it per trial. From the iCub's left
  eye the played keys lie about 50 degrees to the side, so the line runs 0.3-0.4 along the key row,
  and the hand's drift along it during the approach (about 2 cm) puts the 7 mm fingertip on a
  neighbouring key (``testbed imitate``'s placement note). A joint-angle target for the free joints
  (``proprio_reference="demonstrated"``) fixes the pose, and with it the depth along that line.
- **Notes while exploring.** A babbling primitive near the keys can sound a note. Success counts the
  notes heard while imitating (``notes_played``); the notes heard while exploring are kept apart
  (``notes_exploring``) and :attr:`TrialResult.success_all_notes` counts every note.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

import numpy as np

from agents.sensorimotor import NOTE_SCALE, SensorimotorData, contact_sensory_matrix, normalise_state, touch_contact
from common.errors import ConfigError, SimulationError
from learners.ensemble import Ensemble
from learners.forward_pool import FAMILIES, build_pool
from learners.inverse_model import DEFAULT_KAPPA_BAR, ImitationSupervisor, InverseCommand, RangeSearchInverseModel
from sim.scenes.arm import ARM_JOINTS
from sim.scenes.base import Scene

__all__ = ["CONSTRAINTS", "Demonstration", "demonstrate", "forward_ensemble", "Experience",
           "experience_from_babbling", "ImitationSettings", "Imitator", "TrialResult", "imitation_trial",
           "merge_repeats", "constrained_joints", "DirectInverse", "fit_direct_inverse", "direct_training_set",
           "babbling_states", "STATE_NAMES", "STEP_COLUMNS", "fingertip_placement", "LATERAL_CLEARANCE_M",
           "reach_with_held_joints", "PROPRIO_REFERENCES", "JointReference",
           "demonstrated_joint_reference", "referenced_rows"]

#: ``--constrain`` choices and the joints they hold (paper 002, Figs 11 and 13: q0 and q2)
CONSTRAINTS: dict[str, tuple[str, ...]] = {
    "none": (),
    "shoulder_pitch": ("shoulder_pitch",),
    "shoulder_yaw": ("shoulder_yaw",),
    "both": ("shoulder_pitch", "shoulder_yaw"),
}
#: the imitator's state: joint angles by range, hand pixel by image size, binary touch
STATE_NAMES = tuple(f"q_{j}" for j in ARM_JOINTS) + ("u", "v", "p")
_TOL_S = 1e-6
#: how an executed step enters S: its change scaled to D/2, as measured over T, or not at all
STEP_COLUMNS = ("scaled", "unscaled", "none")


def constrained_joints(constrain: str | Iterable[str]) -> tuple[str, ...]:
    """The joints held by a ``--constrain`` choice or a list of joint names (ConfigError naming the valid ones)."""
    if isinstance(constrain, str):
        if constrain in CONSTRAINTS:
            return CONSTRAINTS[constrain]
        names = [constrain]
    else:
        names = list(constrain)
    for name in names:
        if name not in ARM_JOINTS:
            raise ConfigError(f"unknown joint {name!r} to constrain; valid: {', '.join(CONSTRAINTS)} "
                              f"or joint names {', '.join(ARM_JOINTS)}")
    return tuple(dict.fromkeys(names))


def merge_repeats(notes: Sequence[int]) -> list[int]:
    """The note sequence with consecutive repeats merged ([64, 64, 67] -> [64, 67])."""
    out: list[int] = []
    for n in notes:
        if not out or out[-1] != int(n):
            out.append(int(n))
    return out


# -- the demonstration ----------------------------------------------------------------------------

@dataclass
class Demonstration:
    """What the imitator receives, and the ground truth.

    ``reference`` (n_target, 3): hand u / width, v / height and the touch reference p* at each point;
    ``t_s`` (n_target,): the demonstration time of each point; ``notes``: the note-ons the
    demonstrator's sound stream heard (repeats merged; the ground truth); ``vision_t_s`` /
    ``vision_uv``: the raw demonstrated vision samples (normalised); ``press_intervals_s``: where p* = 1;
    ``hover_end_s``: when the demonstrator, settled at the hover point above each key, started to press;
    ``q_rad`` (n_target, M): the demonstrator's encoder angles (its ``proprio`` stream, rad) at each
    point, interpolated in time as the vision is: the recorded joint trajectory that a synthetic
    proprioceptive reference is made of (:func:`demonstrated_joint_reference`); empty when not logged.
    """

    reference: np.ndarray
    t_s: np.ndarray
    notes: list[int]
    notes_asked: list[int]
    duration_s: float
    vision_t_s: np.ndarray
    vision_uv: np.ndarray
    press_intervals_s: list[tuple[float, float]]
    hover_end_s: list[float] = field(default_factory=list)
    q_rad: np.ndarray = field(default_factory=lambda: np.zeros((0, len(ARM_JOINTS))))

    @property
    def n_target(self) -> int:
        return int(self.reference.shape[0])


def demonstrate(scene: Scene, notes: Sequence[int], *, n_target: int = 135, seed: int = 0,
                stream_overrides: Iterable[str] = (), move_s: float = 9.0, press_s: float = 2.5,
                hold_timeout_s: float = 1.0, rate_hz: float = 50.0) -> Demonstration:
    """Run the demonstrator on ``notes`` and resample its hand image trajectory to ``n_target`` points.

    The demonstrator moves slowly (``move_s`` from key to key, ``press_s`` down and up) so that two
    notes take about 30 s, as paper 002's demonstration (135 points, "approximately 30 seconds").
    The touch reference is 1 from the middle of each press ramp to the middle of its release ramp
    (the demonstrator's phase log), 0 elsewhere. Raises :class:`ConfigError` for a note off the
    keyboard or out of reach (naming the reachable keys), and :class:`SimulationError` when the
    demonstrator itself did not sound the notes.
    """
    from agents.demonstrator import play_notes

    if int(n_target) < 2:
        raise ConfigError(f"n_target must be >= 2 reference points, got {n_target!r}")
    result = play_notes(scene, list(notes), seed=seed, stream_overrides=stream_overrides,
                        demonstrator_options={"move_s": float(move_s), "press_s": float(press_s),
                                              "hold_timeout_s": float(hold_timeout_s), "rate_hz": float(rate_hz)})
    run = result.run
    if "vision" not in run.specs:
        raise ConfigError("the imitation reference is the demonstrator's vision stream; do not disable it")
    vis = run.samples("vision")
    prop = run.samples("proprio")
    width = float(run.specs["vision"].options.get("width", 320))
    height = float(run.specs["vision"].options.get("height", 240))
    run.close()
    uv = np.asarray(vis.value, dtype=float) / np.array([width, height])
    ok = np.asarray(vis.valid, dtype=bool) & np.all(np.isfinite(uv), axis=1)
    if ok.sum() < 2:
        raise SimulationError("the demonstrator's hand was not seen in the vision stream (fewer than 2 samples)")
    log = result.demonstrator.log
    end_s = next((t for t, phase, _ in log if phase == "done"), float(vis.t_s[ok][-1]))
    t_ref = np.linspace(0.0, end_s, int(n_target))
    ref = np.column_stack([np.interp(t_ref, vis.t_s[ok], uv[ok, 0]), np.interp(t_ref, vis.t_s[ok], uv[ok, 1]),
                           np.zeros(len(t_ref))])
    starts = {"press": [], "hold": [], "release": [], "after": []}
    for i, (t, phase, _) in enumerate(log):
        if phase in ("press", "hold", "release"):
            starts[phase].append(float(t))
            if phase == "release":
                starts["after"].append(float(log[i + 1][0]) if i + 1 < len(log) else end_s)
    intervals = [((p + h) / 2, (r + a) / 2) for p, h, r, a in
                 zip(starts["press"], starts["hold"], starts["release"], starts["after"])]
    for a, b in intervals:
        ref[(t_ref >= a) & (t_ref <= b), 2] = 1.0
    nj = len(ARM_JOINTS)
    q_log = np.asarray(prop.value, dtype=float)[:, :nj]
    q_ok = np.asarray(prop.valid, dtype=bool) & np.all(np.isfinite(q_log), axis=1)
    if q_ok.sum() < 2:
        raise SimulationError("the demonstrator's encoders gave fewer than 2 valid proprio samples")
    q_ref = np.column_stack([np.interp(t_ref, prop.t_s[q_ok], q_log[q_ok, j]) for j in range(nj)])
    heard = merge_repeats(result.notes_played)
    if heard != merge_repeats(notes):
        raise SimulationError(f"the demonstrator was asked for {list(notes)} and its sound stream heard "
                              f"{result.notes_played}: no ground truth to imitate")
    return Demonstration(reference=ref, t_s=t_ref, notes=heard, notes_asked=[int(n) for n in notes],
                         duration_s=float(end_s), vision_t_s=np.asarray(vis.t_s[ok]), vision_uv=uv[ok],
                         press_intervals_s=intervals, hover_end_s=list(starts["press"]), q_rad=q_ref)


# -- the forward model ----------------------------------------------------------------------------

def forward_ensemble(n_state: int, n_command: int, *, families: Sequence[str] = FAMILIES, seed: int = 0,
                     pool_config: dict | None = None) -> Ensemble:
    """The pool of forward models with the heterogeneous combiner of eqs 2-4, on ``u = [x, m]`` -> ``x'``.

    ``x`` is the imitator's state (:data:`STATE_NAMES`), ``m`` the joint velocities. Each step predicts
    before it learns (the stateful members need that order).
    """
    return Ensemble(build_pool(n_state, n_command, pool_config, families=tuple(families), seed=seed))


@dataclass
class Experience:
    """Babbling's experience shared by the trials (each copies it): S, A, names, scales, forward model.

    ``S`` (N x n): rows :attr:`s_names` (changes of q, u, v, binary touch over D/2, and the note);
    ``A`` (M x n); ``half_duration_s`` (D/2); ``joint_ranges`` (M x 2, rad); ``image_size`` (px);
    ``v_max_rad_s``: the babbling speed bound; ``forward``: a :class:`learners.ensemble.Ensemble`
    (:func:`forward_ensemble`) or None.
    """

    S: np.ndarray
    A: np.ndarray
    s_names: list[str]
    half_duration_s: float
    joint_ranges: np.ndarray
    image_size: tuple[int, int]
    v_max_rad_s: float
    forward: Ensemble | None = None
    babbling: SensorimotorData | None = None

    def first(self, n_primitives: int) -> "Experience":
        """The experience of only the first ``n_primitives`` primitives (Fig. 12b), forward model relearned."""
        n = int(n_primitives)
        if not 1 <= n <= self.S.shape[1]:
            raise ConfigError(f"primitives must be in [1, {self.S.shape[1]}], got {n_primitives!r}")
        data = self.babbling
        fwd = None
        if self.forward is not None and data is not None:
            fwd = _train_forward(data, n * _steps_per_primitive(data), families=self.forward.pool.families)
        return Experience(self.S[:, :n].copy(), self.A[:, :n].copy(), list(self.s_names), self.half_duration_s,
                          self.joint_ranges, self.image_size, self.v_max_rad_s, fwd, data)


def _steps_per_primitive(data: SensorimotorData) -> int:
    dt = float(np.median(np.diff(data.t_s))) if len(data.t_s) > 1 else data.primitive_duration_s
    return int(round(data.primitive_duration_s / dt))


def babbling_states(data: SensorimotorData) -> tuple[np.ndarray, np.ndarray]:
    """The babbling steps as the imitator's states: (x, x') each (T, 7) with binary touch."""
    idx = [data.x_names.index(n) for n in ("u", "v", "p")]
    nj = len(ARM_JOINTS)

    def conv(X):
        out = np.hstack([X[:, :nj], X[:, idx]])
        out[:, -1] = touch_contact(out[:, -1])
        return out

    return conv(np.asarray(data.x, dtype=float)), conv(np.asarray(data.x_next, dtype=float))


def _train_forward(data: SensorimotorData, n_steps: int | None = None, *, families: Sequence[str] = FAMILIES,
                   seed: int = 0, progress=None) -> Ensemble:
    X, Xn = babbling_states(data)
    M = np.asarray(data.m, dtype=float)
    n = len(X) if n_steps is None else min(int(n_steps), len(X))
    fwd = forward_ensemble(X.shape[1], M.shape[1], families=tuple(dict.fromkeys(families)), seed=seed)
    bar = progress(total=n, desc="forward ensemble") if progress else None
    for k in range(n):
        if np.all(np.isfinite(X[k])) and np.all(np.isfinite(Xn[k])):
            u = np.concatenate([X[k], M[k]])
            fwd.predict_one(u)
            fwd.learn_one(u, Xn[k])
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return fwd


def experience_from_babbling(data: SensorimotorData, *, forward_families: Sequence[str] | None = FAMILIES,
                             seed: int = 0, progress=None) -> Experience:
    """S (binary touch row), A and the forward ensemble learned on every babbling step (None: no ensemble)."""
    S = contact_sensory_matrix(data)
    info = data.info
    fwd = None
    if forward_families:
        fwd = _train_forward(data, families=forward_families, seed=seed, progress=progress)
    return Experience(S=S, A=np.array(data.A, dtype=float), s_names=list(data.s_names),
                      half_duration_s=data.primitive_duration_s / 2, joint_ranges=np.asarray(info["joint_ranges"]),
                      image_size=tuple(info["image_size"]), v_max_rad_s=float(info["v_max_rad_s"]),
                      forward=fwd, babbling=data)


# -- direct inverse models (Table 1's baselines) --------------------------------------------------

class DirectInverse:
    """A direct inverse model ``[du, dv, dp] (over D/2) -> v`` wrapped as the range-search model's ``command``.

    ``predict(X)`` is any fitted regressor's batch prediction (the LM network's ``predict``; LWPR's
    ``predict_batch``). The inputs are the referenced vision and touch errors; constrained joints get
    zero command. It never asks for exploration.
    """

    def __init__(self, predict, name: str):
        self._predict = predict
        self.name = name

    def command(self, eps: np.ndarray, constrained: Any = None) -> InverseCommand:
        v = np.asarray(self._predict(np.asarray(eps, dtype=float)[None, :3]), dtype=float)[0]
        if constrained is not None:
            v = v.copy()
            v[np.asarray(constrained, dtype=bool)] = 0.0
        return InverseCommand(v=v, w=np.zeros(0), neighbours=np.zeros(0, dtype=np.intp), explore=False,
                              S_tilde=np.zeros((3, 0)))


def direct_training_set(data: SensorimotorData) -> tuple[np.ndarray, np.ndarray]:
    """Babbling steps as direct-inverse pairs: ``[du, dv, dp]`` scaled to D/2 (touch as it is) -> ``m``."""
    X, Xn = babbling_states(data)
    dt = float(np.median(np.diff(data.t_s)))
    scale = (data.primitive_duration_s / 2) / dt
    d = Xn[:, 4:7] - X[:, 4:7]
    d[:, :2] *= scale
    M = np.asarray(data.m, dtype=float)
    ok = np.all(np.isfinite(d), axis=1) & np.all(np.isfinite(M), axis=1)
    return d[ok], M[ok]


def fit_direct_inverse(data: SensorimotorData, method: str, *, seed: int = 0, hidden_units: int = 10,
                       lwpr_passes: int = 1) -> DirectInverse:
    """Table 1's baselines fitted on the babbling steps: ``"ann"`` (LM network, ``hidden_units``) or ``"lwpr"``."""
    X, Y = direct_training_set(data)
    if method == "ann":
        from learners.lm_network import LMNetwork

        net = LMNetwork(hidden_sizes=(int(hidden_units),), seed=seed).fit(X, Y)
        return DirectInverse(net.predict, "ann")
    if method == "lwpr":
        from learners.lwpr import LWPR

        model = LWPR(X.shape[1], Y.shape[1], seed=seed)
        model.set_normalization(norm_in=np.maximum(np.std(X, axis=0), 1e-3),
                                norm_out=np.maximum(np.std(Y, axis=0), 1e-6))
        order = np.random.default_rng(seed).permutation(len(X))
        for _ in range(int(lwpr_passes)):
            for k in order:
                model.learn_one(X[k], Y[k])
        return DirectInverse(model.predict_batch, "lwpr")
    raise ConfigError(f"unknown direct inverse model {method!r}; valid: ann, lwpr")


# -- the imitator ---------------------------------------------------------------------------------

@dataclass
class ImitationSettings:
    """The imitator's settings (module docstring).

    ``radius``: range of the search (Fig. 12a; the paper's Fig. 12b uses 0.3; ``testbed imitate --sweeps``
    found no clear effect between 0.1 and 0.5);
    ``mirror_primitives``: each babbling column ``(s, a)`` also enters as ``(-s, -a)``, the primitive's
    second half (eq. 10 returns with ``-v`` to the start, so it is experience too); without it S holds
    no column that breaks a contact (all babbling starts in the air), and the search is empty whenever
    the hand touches where the reference says it should not.
    """

    radius: float = 0.3
    kappa_bar: int = DEFAULT_KAPPA_BAR
    n_explore: int = 1
    explore_duration_s: float = 4.0
    command_gain: float = 3.0
    max_speed_rad_s: float = 0.2
    settle_steps: int = 5
    learn_online: bool = True
    step_columns: str = "scaled"
    mirror_primitives: bool = True
    rcond: float | None = None

    def __post_init__(self) -> None:
        r = self.radius
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not np.isfinite(r) or r <= 0:
            raise ConfigError(f"radius must be a positive number (normalised units of S), got {r!r}")
        for name in ("explore_duration_s", "max_speed_rad_s", "command_gain"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ConfigError(f"{name} must be positive, got {v!r}")
        if self.step_columns not in STEP_COLUMNS:
            raise ConfigError(f"step_columns must be one of {', '.join(STEP_COLUMNS)}, got {self.step_columns!r}")
        for name in ("n_explore", "settle_steps"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name)!r}")


@dataclass
class _Step:
    """One issued command: its tick, kind, reference index, its entry in the log, the command."""

    t_s: float
    kind: str
    k: int
    m: np.ndarray
    i: int = -1
    x0: np.ndarray | None = None
    predicted: np.ndarray | None = None


class Imitator:
    """Closed-loop imitation controller (module docstring); a controller for :meth:`sim.run.Run.advance`.

    ``model``: a :class:`RangeSearchInverseModel` over the referenced rows (or a :class:`DirectInverse`);
    ``reference`` (n_target, 3): u, v, p*; ``ctrl0``: the servo set-points at the start (home, gravity
    offset included); ``rng``: draws the exploration primitives. Logs per imitation step in ``steps``.
    ``joint_reference`` (n_target, M), normalised by joint range: a target for every joint's
    proprioceptive row (``proprio_reference="demonstrated"``, :func:`demonstrated_joint_reference`); the
    model's rows must then be u, v, p and every joint. A constrained joint's target stays its first
    encoder reading either way. None: only the constrained joints' rows are referenced (to that reading).
    """

    def __init__(self, model, reference: np.ndarray, *, experience: Experience, constrained: Sequence[str],
                 settings: ImitationSettings, ctrl0: np.ndarray, ctrl_range: np.ndarray, rate_hz: float,
                 rng: np.random.Generator, forward: Ensemble | None = None,
                 joint_reference: np.ndarray | None = None):
        self.model = model
        self.reference = np.asarray(reference, dtype=float)
        self.exp = experience
        self.settings = settings
        self.rate_hz = float(rate_hz)
        self.T_s = 1.0 / self.rate_hz
        self.rng = rng
        self.forward = forward
        self.mask = np.array([j in constrained for j in ARM_JOINTS])
        self.c_idx = np.flatnonzero(self.mask)
        self.joint_reference = None
        if joint_reference is not None:
            jr = np.asarray(joint_reference, dtype=float)
            if jr.shape != (self.reference.shape[0], len(ARM_JOINTS)):
                raise ConfigError(f"joint_reference must have one row of {len(ARM_JOINTS)} normalised joint "
                                  f"angles per reference point ({self.reference.shape[0]}), got shape {jr.shape}")
            self.joint_reference = jr
        # the joints whose proprioceptive rows are referenced (in the order of the model's rows after u, v, p)
        self.r_idx = self.c_idx if self.joint_reference is None else np.arange(len(ARM_JOINTS))
        self.ctrl = np.asarray(ctrl0, dtype=float).copy()
        self.ctrl_range = np.asarray(ctrl_range, dtype=float)
        self.supervisor = ImitationSupervisor(kappa_bar=int(settings.kappa_bar))
        self.k = 0
        self.q_held: np.ndarray | None = None
        self.done = False
        self.empty_searches = 0
        self.n_columns_added = 0
        self.explorations: list[tuple[float, float]] = []
        self.steps: list[dict] = []
        self.no_observation_ticks = 0
        self._x_at: dict[int, np.ndarray] = {}
        self._issued: dict[int, _Step] = {}
        self._last_obs_key: int | None = None
        self._explore: list[dict] = []
        self._pending_columns: list[dict] = []
        self._explore_t0: float | None = None
        self._settle_left = int(settings.settle_steps)
        self._n_ref = self.reference.shape[0]

    # time stamps as integers (ticks) so that pairing by time is exact
    def _key(self, t_s: float) -> int:
        return int(round(t_s * self.rate_hz))

    def _observe(self, obs) -> tuple[np.ndarray | None, float]:
        q = obs.latest("proprio")
        uv = obs.latest("vision")
        touch = obs.latest("touch")
        if q is None or uv is None or touch is None:
            return None, float("nan")
        x = normalise_state(q, uv, touch_contact(touch[-1]), self.exp.joint_ranges, self.exp.image_size)
        if not np.all(np.isfinite(x)):
            return None, float("nan")
        return x, obs.latest_time("proprio")

    def _ref_rows(self, x: np.ndarray) -> np.ndarray:
        """x over the referenced dimensions: u, v, p, then the referenced joints."""
        return np.concatenate([x[4:7], x[self.r_idx]])

    def _target(self, k: int) -> np.ndarray:
        k = min(k, self._n_ref - 1)
        r = self.reference[k]
        if self.joint_reference is None:
            return np.concatenate([r, self.q_held[self.c_idx]])
        q = self.joint_reference[k].copy()
        q[self.c_idx] = self.q_held[self.c_idx]
        return np.concatenate([r, q])

    def _note_between(self, obs, t0: float, t1: float) -> float:
        for e in obs.events("sound"):
            if e.on and t0 - _TOL_S <= e.t_s < t1 - _TOL_S:
                return e.note / NOTE_SCALE
        return 0.0

    def _column(self, x0: np.ndarray, x1: np.ndarray, scale: float, note: float) -> np.ndarray:
        d = x1 - x0
        d[:6] *= scale  # q and vision are rates; the binary touch change is entered as it is
        return np.concatenate([d, [note]])

    def _complete(self, obs, key: int, x: np.ndarray) -> None:
        """The observation measured at tick ``key`` completes the step issued at ``key - 1``."""
        step = self._issued.pop(key - 1, None)
        x0 = self._x_at.get(key - 1)
        if step is None or x0 is None:
            return
        if self.forward is not None and step.predicted is not None:
            self.forward.learn_one(np.concatenate([x0, step.m]), x)
        if step.kind != "imitate":
            return
        e_r = self._target(step.k) - self._ref_rows(x)
        e_p = None if step.predicted is None else self._ref_rows(step.predicted) - self._ref_rows(x)
        log = self.steps[step.i]
        log["e_r"] = e_r.tolist()
        log["e_p"] = None if e_p is None else e_p.tolist()
        log["x_reached"] = x.tolist()
        if not self.settings.learn_online:
            return
        if isinstance(self.model, RangeSearchInverseModel) and self.settings.step_columns != "none":
            scale = self.exp.half_duration_s / self.T_s if self.settings.step_columns == "scaled" else 1.0
            col = self._column(x0, x, scale, self._note_between(obs, step.t_s, step.t_s + self.T_s))
            self.model.add_columns(col, step.m)
            self.n_columns_added += 1
        decision = self.supervisor.step(e_r, e_p)
        log["C_r"] = decision.C_r
        log["C_p"] = decision.C_p
        if decision.babble and self.settings.n_explore > 0:
            self._start_exploration()

    def _start_exploration(self) -> None:
        n_d = int(round(self.settings.explore_duration_s * self.rate_hz))
        for _ in range(int(self.settings.n_explore)):
            v = self.rng.uniform(-self.exp.v_max_rad_s, self.exp.v_max_rad_s, size=len(ARM_JOINTS))
            v[self.mask] = 0.0
            self._explore.append({"v": v, "n": n_d, "j": 0, "c0": None, "t0": None})

    def _predict(self, x: np.ndarray | None, m: np.ndarray) -> np.ndarray | None:
        if self.forward is None or x is None:
            return None
        return self.forward.predict_one(np.concatenate([x, m]))

    def act(self, now_s: float, obs) -> "Action":  # noqa: F821
        from sim.run import Action

        tick = self._key(now_s)
        x, t_meas = self._observe(obs)
        if x is not None:
            key = self._key(t_meas)
            if key != self._last_obs_key:
                self._last_obs_key = key
                self._x_at[key] = x
                if self.q_held is None:
                    self.q_held = x[:len(ARM_JOINTS)].copy()
                self._complete(obs, key, x)
                # the efferent copy of the command that started at this measurement
                issued = self._issued.get(key)
                if issued is not None and issued.predicted is None:
                    issued.x0 = x
                    issued.predicted = self._predict(x, issued.m)
                self._finish_explore_columns(obs)
        else:
            self.no_observation_ticks += 1
        if self.q_held is None or x is None and not self._explore:
            # nothing seen yet (or the hand out of view): hold still
            return Action(ctrl=self.ctrl)
        if self._explore:
            return Action(ctrl=self._explore_tick(now_s, tick))
        if self.k >= self._n_ref:
            if self._settle_left <= 0:
                self.done = True
                return Action(ctrl=self.ctrl, done=True)
            self._settle_left -= 1
        k = min(self.k, self._n_ref - 1)
        eps = self._target(k) - self._ref_rows(x)
        cmd = self.model.command(eps, self.mask)
        v = self.settings.command_gain * np.asarray(cmd.v, dtype=float)
        peak = float(np.max(np.abs(v))) if v.size else 0.0
        if peak > self.settings.max_speed_rad_s:
            v *= self.settings.max_speed_rad_s / peak
        if cmd.explore:
            self.empty_searches += 1
        self._set(v)
        self._issued[tick] = _Step(float(now_s), "imitate", k, v, i=len(self.steps))
        self.steps.append({"t_s": float(now_s), "k": int(self.k), "reference": self.reference[k].tolist(),
                           "x": x.tolist(), "v": v.tolist(), "neighbours": int(cmd.neighbours.size),
                           "empty": bool(cmd.explore), "e_r": None, "e_p": None, "x_reached": None,
                           "C_r": None, "C_p": None})
        self.k += 1
        return Action(ctrl=self.ctrl)

    def _set(self, v: np.ndarray) -> None:
        self.ctrl = np.clip(self.ctrl + v * self.T_s, self.ctrl_range[:, 0], self.ctrl_range[:, 1])

    def _explore_tick(self, now_s: float, tick: int) -> np.ndarray:
        p = self._explore[0]
        if p["c0"] is None:
            p["c0"], p["t0"] = self.ctrl.copy(), tick
            if self._explore_t0 is None:
                self._explore_t0 = float(now_s)
        j, n = p["j"], p["n"]
        half = n / 2.0
        travelled = (j + 1) if (j + 1) <= half else (n - (j + 1))
        target = np.clip(p["c0"] + p["v"] * travelled * self.T_s, self.ctrl_range[:, 0], self.ctrl_range[:, 1])
        m = (target - self.ctrl) / self.T_s
        self.ctrl = target
        self._issued[tick] = _Step(float(now_s), "explore", -1, m)
        p["j"] += 1
        if p["j"] >= n:
            p["done_tick"] = tick
            self._pending_columns.append(self._explore.pop(0))
            if not self._explore:
                self.explorations.append((self._explore_t0, float(now_s) + self.T_s))
                self._explore_t0 = None
        return self.ctrl

    def _finish_explore_columns(self, obs) -> None:
        """A finished primitive's column of S and A once x(t0 + D/2) has been observed (eqs 5-6, 10)."""
        keep = []
        for p in self._pending_columns:
            t0, mid = p["t0"], p["t0"] + p["n"] // 2
            if mid in self._x_at and t0 in self._x_at:
                note = self._note_between(obs, t0 / self.rate_hz, (t0 + p["n"]) / self.rate_hz)
                col = self._column(self._x_at[t0], self._x_at[mid], 1.0, note)
                if isinstance(self.model, RangeSearchInverseModel):
                    self.model.add_columns(col, p["v"])
                    self.n_columns_added += 1
            else:
                keep.append(p)
        self._pending_columns = keep


# -- where the fingertip went (evaluation only) ---------------------------------------------------

#: how far the fingertip's centre may be from a white key's centre line, across the key row, while it
#: presses the key below its neighbours' tops without touching them: the key pitch (23.5 mm) minus the
#: key's half width (11 mm, models/keyboard) minus the finger's radius (7 mm, sim.scenes.keyboard)
LATERAL_CLEARANCE_M = 0.0235 - 0.011 - 0.007


def fingertip_placement(scene: Scene, demo: Demonstration, steps: list[dict], joint_ranges: np.ndarray,
                        image_size: Sequence[float]) -> list[dict]:
    """Per demonstrated note: where the imitator's fingertip was when it first touched, and at the hover before.

    Evaluation only, never seen by the imitator: the fingertip and the hand centre are computed by
    forward kinematics of the encoder reading logged with each step (``x``), the key's centre line and
    the demonstrator's hover point from the scene. For press ``i`` (the ``i``-th interval where
    p* = 1): ``contact`` is the first step whose reference is in the interval (or the settle steps
    after it) with the hand touching; ``lateral_mm`` its fingertip's offset across the key row from
    the key's centre line (world y, + toward the lower neighbour), ``image_error_px`` the hand image
    error then. ``hover`` is the last step whose reference point precedes the demonstrator's press from
    its hover point (``hover_end_s``; the interval's start without it): the fingertip's offset from the
    demonstrator's hover point split along the eye camera's line of sight to that point and across
    it, and the image error (px) of the hand there. ``within_clearance``: |lateral| <=
    :data:`LATERAL_CLEARANCE_M`. ``press_depth_mm``: how far below the key's resting top the fingertip
    went in the interval (and the settle steps after it), beside ``demonstrated_depth_mm``, where the
    demonstrator aims (past the bottom of the key's travel there), and ``demonstrator_reached_mm``, how
    deep the demonstrator's own fingertip went over the same reference points (forward kinematics of its
    encoder log, :attr:`Demonstration.q_rad`; None without it).
    """
    import mujoco

    from sim.scenes.keyboard import HOVER_M, key_press_point

    model = scene.model
    data = mujoco.MjData(model)
    qi = scene.joint_qpos_indices()
    ranges = np.asarray(joint_ranges, dtype=float)
    site = scene.info["fingertip_site"]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)  # camera poses
    cam = data.cam("head_cam").xpos.copy()
    w, h = (float(v) for v in image_size)

    def tip(xn):
        data.qpos[qi] = ranges[:, 0] + np.asarray(xn[:len(ARM_JOINTS)]) * (ranges[:, 1] - ranges[:, 0])
        mujoco.mj_kinematics(model, data)
        return data.site(site).xpos.copy()

    def tip_rad(q):
        data.qpos[qi] = q
        mujoco.mj_kinematics(model, data)
        return data.site(site).xpos.copy()

    def image_px(s):
        return float(np.hypot((s["x"][4] - s["reference"][0]) * w, (s["x"][5] - s["reference"][1]) * h))

    out = []
    k_of = np.searchsorted(demo.t_s, [a for a, _ in demo.press_intervals_s])
    k_end = np.searchsorted(demo.t_s, [b for _, b in demo.press_intervals_s], side="right")
    for i, note in enumerate(demo.notes_asked[:len(demo.press_intervals_s)]):
        press = key_press_point(scene, note)
        hover_pt = key_press_point(scene, note, depth_m=-HOVER_M)
        ka, kb = int(k_of[i]), int(k_end[i])
        last = kb + (int(k_of[i + 1]) - kb if i + 1 < len(k_of) else len(demo.t_s)) // 2
        entry: dict = {"note": int(note), "contact": None, "hover": None}
        window = [s for s in steps if ka <= s["k"] < last]
        contact = next((s for s in window if s["x"][6] > 0.5), None)
        top_z = float(key_press_point(scene, note, depth_m=0.0)[2])
        entry["press_depth_mm"] = max(((top_z - tip(s["x"])[2]) * 1e3 for s in window), default=None)
        entry["demonstrated_depth_mm"] = float(top_z - press[2]) * 1e3
        logged = demo.q_rad[ka:last] if demo.q_rad.shape[0] == demo.n_target else demo.q_rad[:0]
        entry["demonstrator_reached_mm"] = (max((top_z - tip_rad(q)[2]) * 1e3 for q in logged)
                                            if len(logged) else None)
        if contact is not None:
            ft = tip(contact["x"])
            lat = float(ft[1] - press[1])
            entry["contact"] = {"k": int(contact["k"]), "t_s": float(contact["t_s"]), "fingertip_m": ft.tolist(),
                                "lateral_mm": lat * 1e3, "within_clearance": abs(lat) <= LATERAL_CLEARANCE_M,
                                "image_error_px": image_px(contact)}
        k_hover = ka if i >= len(demo.hover_end_s) else int(np.searchsorted(demo.t_s, demo.hover_end_s[i], "right"))
        before = [s for s in steps if s["k"] < min(k_hover, ka)]
        if before:
            s = before[-1]
            d = tip(s["x"]) - hover_pt
            ray = (hover_pt - cam) / np.linalg.norm(hover_pt - cam)
            along = float(d @ ray)
            entry["hover"] = {"k": int(s["k"]), "offset_mm": (d * 1e3).tolist(), "along_ray_mm": along * 1e3,
                              "across_ray_mm": float(np.linalg.norm(d - along * ray)) * 1e3,
                              "lateral_mm": float(d[1]) * 1e3, "image_error_px": image_px(s),
                              "ray_key_row_component": float(abs(ray[1]))}
        out.append(entry)
    return out


class _FreeJointFit:
    """Free joints (inside their ranges) that bring the ``fingertip`` site closest to a point, held joints fixed.

    Forward kinematics of the scene's model and a bounded least-squares fit on the free joints; the
    held joints keep the angles of ``q_rad`` passed to :meth:`fit`.
    """

    def __init__(self, scene: Scene, held: Sequence[str]):
        import mujoco

        self._mujoco = mujoco
        self.model = scene.model
        self.data = mujoco.MjData(scene.model)
        self.qi = scene.joint_qpos_indices()
        self.ranges = np.array([scene.model.joint(j).range for j in ARM_JOINTS])
        self.free = [i for i, j in enumerate(ARM_JOINTS) if j not in set(held)]
        self.site = scene.info["fingertip_site"]

    def tip(self, q_rad: np.ndarray) -> np.ndarray:
        self.data.qpos[self.qi] = q_rad
        self._mujoco.mj_kinematics(self.model, self.data)
        return self.data.site(self.site).xpos.copy()

    def fit(self, target_m: np.ndarray, q_rad: np.ndarray, start: np.ndarray | None = None
            ) -> tuple[np.ndarray, float]:
        """(joint angles, distance in m from the fingertip to ``target_m``); ``start``: the free joints' first guess."""
        import scipy.optimize

        q0 = np.asarray(q_rad, dtype=float).copy()
        free = self.free
        if not free:
            return q0, float(np.linalg.norm(self.tip(q0) - target_m))

        def residual(z):
            q = q0.copy()
            q[free] = z
            return self.tip(q) - target_m

        lo, hi = self.ranges[free, 0], self.ranges[free, 1]
        z0 = np.clip(q0[free] if start is None else np.asarray(start, dtype=float), lo, hi)
        fit = scipy.optimize.least_squares(residual, z0, bounds=(lo, hi))
        q0[free] = fit.x
        return q0, float(np.linalg.norm(fit.fun))


def reach_with_held_joints(scene: Scene, notes: Sequence[int], held: Sequence[str],
                           q_held: np.ndarray | None = None) -> dict[int, dict[str, float]]:
    """How close the fingertip can come to each key's hover and press points with ``held`` joints fixed.

    Geometry only (forward kinematics; no image, no learning): the free joints, inside their ranges,
    minimise the distance from the ``fingertip`` site to the demonstrator's targets
    (:func:`sim.scenes.keyboard.key_press_point`, hover ``HOVER_M`` above it). ``q_held``: the angles of every
    joint, of which the held ones are used (default: the scene's home pose, where a trial starts).
    Returns per note the smallest distances in mm, ``{"hover_mm": .., "press_mm": ..}``; 0 when reachable.
    """
    from sim.scenes.keyboard import HOVER_M, key_press_point

    q0 = np.asarray(scene.info["home_qpos"] if q_held is None else q_held, dtype=float)
    fitter = _FreeJointFit(scene, held)

    def closest(target: np.ndarray) -> float:
        return fitter.fit(target, q0)[1]

    return {int(n): {"hover_mm": closest(key_press_point(scene, n, depth_m=-HOVER_M)) * 1e3,
                     "press_mm": closest(key_press_point(scene, n)) * 1e3} for n in notes}


#: ``proprio_reference`` choices: what the proprioceptive rows of the imitation error are referenced to
PROPRIO_REFERENCES = ("held", "demonstrated")


@dataclass
class JointReference:
    """The synthetic joint-angle target of ``proprio_reference="demonstrated"``, before any trial.

    ``q_rad`` (n_target, M): the target angles; ``normalised``: the same by joint range, as the rows
    ``dq_*`` of S are (:func:`agents.sensorimotor.normalise_state`); ``held``: the joints held at their
    start angle; ``resolved``: True when the free joints were re-solved for a held joint;
    ``fingertip_gap_mm`` (n_target,): how far the target pose's fingertip is from the demonstrator's
    (0 where nothing was re-solved).
    """

    q_rad: np.ndarray
    normalised: np.ndarray
    held: tuple[str, ...]
    resolved: bool
    fingertip_gap_mm: np.ndarray

    def to_json(self) -> dict:
        gap = self.fingertip_gap_mm
        return {"normalised": self.normalised.tolist(), "held": list(self.held), "resolved": self.resolved,
                "fingertip_gap_mm": {"mean": float(np.mean(gap)), "max": float(np.max(gap))} if gap.size else None}


def demonstrated_joint_reference(scene: Scene, demo: Demonstration, held: Sequence[str], joint_ranges: np.ndarray,
                                 q_start_rad: np.ndarray | None = None) -> JointReference:
    """The demonstrator's joint trajectory as a synthetic proprioceptive target (paper 002, section 4).

    The paper leaves the acquisition of a joint-angle reference out of scope ("could be acquired for
    example from motion capture systems") and inputs "synthetic target trajectories"; its Fig. 11
    plots the proprioception error against the target trajectory's points. Here the recorded
    trajectory is the demonstrator's own encoder log (:attr:`Demonstration.q_rad`), a recording made
    before any trial; nothing of a trial's simulator state enters it.

    A held joint cannot follow it: the scripted demonstrator solves its poses with all four joints
    (:func:`sim.scenes.keyboard.fingertip_ik`), and plays E4 and G4 with the shoulder yaw about 0.06 rad
    (2.5 % of its range) away from the home angle where a trial holds it. Keeping the demonstrator's
    angles for the free joints with the held one at its start angle would put the fingertip 14 mm on
    average (18 mm at most) from where the demonstrator's was, a pose nobody demonstrated (notes 64, 67,
    seed 0; the clearance to a neighbour key is 5.5 mm). So with ``held``
    joints the target is the demonstration re-solved with them held, as a motion-capture trajectory
    is retargeted onto a robot: at each point the free joints (inside their ranges) that bring the
    fingertip closest to the demonstrator's fingertip there (forward kinematics of its logged angles),
    the held ones at ``q_start_rad`` (default: the scene's home pose, where a trial starts; the
    imitator itself references a held joint to its first encoder reading, as without this reference).
    Each point's fit starts from the previous point's solution, so the trajectory stays on one branch.
    Without held joints the target is the log itself.
    """
    held = constrained_joints(held)
    if demo.q_rad.shape != (demo.n_target, len(ARM_JOINTS)):
        raise ConfigError(f"the demonstration holds no joint log at its {demo.n_target} reference points "
                          f"(q_rad has shape {demo.q_rad.shape}); record it with demonstrate()")
    ranges = np.asarray(joint_ranges, dtype=float)
    q_demo = np.asarray(demo.q_rad, dtype=float)
    q_out = q_demo.copy()
    gap = np.zeros(len(q_demo))
    if held:
        fitter = _FreeJointFit(scene, held)
        q_start = np.asarray(scene.info["home_qpos"] if q_start_rad is None else q_start_rad, dtype=float)
        hidx = [ARM_JOINTS.index(j) for j in held]
        start = None
        for k, q in enumerate(q_demo):
            q_k = q.copy()
            q_k[hidx] = q_start[hidx]
            q_out[k], dist = fitter.fit(fitter.tip(q), q_k, start)
            start = q_out[k, fitter.free]
            gap[k] = dist * 1e3
    normalised = (q_out - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])
    return JointReference(q_rad=q_out, normalised=normalised, held=held, resolved=bool(held),
                          fingertip_gap_mm=gap)


# -- a trial --------------------------------------------------------------------------------------

@dataclass
class TrialResult:
    """One trial: notes heard (imitating / exploring), success, counts, the per-step log.

    ``success``: the note-ons heard while imitating (repeats merged) are the demonstrated ones;
    ``demonstrated_in_order``: they contain the demonstrated ones in order, other notes allowed (a
    neighbour sounded with the target fails ``success`` but not this).
    ``steps``: per imitation step the reference, the state the command was computed from (``x``), the
    state reached (``x_reached``), ``e_r``, ``e_p``, the command, the neighbours found and the
    confidences. ``placement``: per demonstrated note, the fingertip at first contact and at the hover
    before it (:func:`fingertip_placement`, evaluation only). ``errors``: per step the vision error
    (Euclidean, normalised image units), the touch
    error |p* - p| and the referenced joints' error (normalised, Euclidean): the constrained joints, or
    every joint with a joint reference (``proprio_reference="demonstrated"``); None when no joint is referenced.
    """

    seed: int
    notes_played: list[int]
    notes_exploring: list[int]
    notes_demonstrated: list[int]
    success: bool
    success_all_notes: bool
    empty_searches: int
    n_steps: int
    n_explorations: int
    n_columns_added: int
    duration_s: float
    steps: list[dict] = field(repr=False)
    errors: dict = field(repr=False)
    events: list[dict] = field(repr=False)
    placement: list[dict] = field(repr=False, default_factory=list)
    demonstrated_in_order: bool = False
    touch_t_s: list[float] = field(repr=False, default_factory=list)
    touch_p: list[float] = field(repr=False, default_factory=list)

    def mse(self) -> dict[str, float]:
        """Mean squared error per referenced column over the imitation steps: vision x, vision y, touch."""
        e = np.array([s["e_r"][:3] for s in self.steps if s["e_r"] is not None])
        if e.size == 0:
            return {"vision_x": float("nan"), "vision_y": float("nan"), "touch": float("nan")}
        m = np.mean(e ** 2, axis=0)
        return {"vision_x": float(m[0]), "vision_y": float(m[1]), "touch": float(m[2])}

    def to_json(self, with_steps: bool = True) -> dict:
        out = {k: getattr(self, k) for k in ("seed", "notes_played", "notes_exploring", "notes_demonstrated",
                                             "success", "success_all_notes", "demonstrated_in_order",
                                             "empty_searches", "n_steps",
                                             "n_explorations", "n_columns_added", "duration_s")}
        out["mse"] = self.mse()
        out["errors"] = self.errors
        out["placement"] = self.placement
        if with_steps:
            out["steps"] = self.steps
            out["events"] = self.events
        return out


def referenced_rows(s_names: Sequence[str], constrained: Sequence[str], *, every_joint: bool = False) -> list[int]:
    """Rows of S searched by the inverse model: hand u, v, touch, then the referenced joints in arm order.

    The referenced joints are the constrained ones (``proprio_reference="held"``) or, with
    ``every_joint``, all of them (``"demonstrated"``: every joint has a target).
    """
    names = list(s_names)
    joints = [j for j in ARM_JOINTS if every_joint or j in constrained]
    return [names.index(n) for n in ("du", "dv", "dp")] + [names.index(f"dq_{j}") for j in joints]


def _errors(steps: list[dict], n_referenced_joints: int) -> dict:
    vis, touch, prop = [], [], []
    for s in steps:
        e = s["e_r"]
        if e is None:
            vis.append(None), touch.append(None), prop.append(None)
            continue
        vis.append(float(np.hypot(e[0], e[1])))
        touch.append(float(abs(e[2])))
        prop.append(float(np.linalg.norm(e[3:])) if n_referenced_joints else None)
    return {"vision": vis, "touch": touch, "proprio": prop}


def _in_order(wanted: list[int], heard: list[int]) -> bool:
    """True when ``wanted`` occurs in ``heard`` in order, other notes allowed between and around."""
    it = iter(heard)
    return all(any(n == h for h in it) for n in wanted)


def imitation_trial(scene: Scene, demo: Demonstration, experience: Experience, *, seed: int,
                    constrain: str | Iterable[str] = "shoulder_yaw", settings: ImitationSettings | None = None,
                    model=None, stream_overrides: Iterable[str] = (), recorder=None,
                    record_rate_hz: float = 10.0, joint_reference: JointReference | None = None) -> TrialResult:
    """One imitation trial from the scene's home pose (module docstring).

    ``experience`` is copied (S, A and the forward ensemble), so trials are independent; ``seed``
    draws the streams' noise and the exploration primitives. ``model``: a direct inverse model
    (:class:`DirectInverse`, Table 1) instead of the range search, used without online learning or
    exploration. ``joint_reference``: a target for every joint's proprioceptive row
    (:func:`demonstrated_joint_reference`; ``proprio_reference="demonstrated"``); None references only
    the constrained joints, to their start angles.
    """
    from sim.run import Run

    settings = settings or ImitationSettings()
    joints = constrained_joints(constrain)
    specs = scene.stream_specs(list(stream_overrides))
    for needed in ("proprio", "vision", "touch", "sound"):
        if needed not in specs:
            raise ConfigError(f"the imitator reads the {needed!r} stream; do not disable it")
    rate_hz = float(specs["proprio"].rate_hz)
    for name in ("vision", "touch"):
        if abs(float(specs[name].rate_hz) - rate_hz) > 1e-9:
            raise ConfigError(f"the imitator pairs samples by time: the {name} rate ({specs[name].rate_hz} Hz) "
                              f"must equal the proprio rate ({rate_hz} Hz)")
    rng_streams, rng_explore = np.random.default_rng(seed).spawn(2)
    names = experience.s_names
    rows = referenced_rows(names, joints, every_joint=joint_reference is not None)
    fwd = None
    if model is None:
        S, A = experience.S, experience.A
        if settings.mirror_primitives:
            S, A = np.hstack([S, -S]), np.hstack([A, -A])
            S[names.index("note"), experience.S.shape[1]:] = experience.S[names.index("note")]
        model = RangeSearchInverseModel(S.copy(), A.copy(), radius=settings.radius, rows=rows, rcond=settings.rcond)
        fwd = copy.deepcopy(experience.forward) if settings.learn_online else None
    else:
        settings = copy.copy(settings)
        settings.learn_online = False
    data = scene.make_data()
    ctrl_range = np.array([scene.model.actuator(j).ctrlrange for j in ARM_JOINTS])
    imitator = Imitator(model, demo.reference, experience=experience, constrained=joints, settings=settings,
                        ctrl0=np.asarray(data.ctrl, dtype=float), ctrl_range=ctrl_range, rate_hz=rate_hz,
                        rng=rng_explore, forward=fwd,
                        joint_reference=None if joint_reference is None else joint_reference.normalised)
    run = Run(scene, specs, rng=rng_streams, data=data, recorder=recorder, record_rate_hz=record_rate_hz,
              keep_trace=False)
    # the reference, the settle steps and at most one exploration per kappa_bar steps, with margin
    n_ticks = demo.n_target + settings.settle_steps + 4
    explore_ticks = settings.explore_duration_s * rate_hz * settings.n_explore
    max_s = (n_ticks + (n_ticks / max(1, settings.kappa_bar) + 1) * explore_ticks) / rate_hz
    try:
        run.advance(max_s, imitator)
        run.advance(run.now_s + 0.3)  # the last release reaches the switches
        sound = run.sensors["sound"]
        touch = run.samples("touch")
    finally:
        run.close()
    on = [e for e in sound.events if e.on]

    def exploring(t):
        return any(a - _TOL_S <= t < b for a, b in imitator.explorations)

    placement = fingertip_placement(scene, demo, imitator.steps, experience.joint_ranges, experience.image_size)
    played = merge_repeats([e.note for e in on if not exploring(e.t_s)])
    exploring_notes = [int(e.note) for e in on if exploring(e.t_s)]
    steps = imitator.steps
    return TrialResult(
        seed=int(seed), notes_played=played, notes_exploring=exploring_notes, notes_demonstrated=list(demo.notes),
        success=played == list(demo.notes), success_all_notes=merge_repeats([e.note for e in on]) == list(demo.notes),
        demonstrated_in_order=_in_order(list(demo.notes), played),
        empty_searches=int(imitator.empty_searches), n_steps=len(steps), n_explorations=len(imitator.explorations),
        n_columns_added=int(imitator.n_columns_added), duration_s=float(run.now_s), steps=steps,
        errors=_errors(steps, len(imitator.r_idx)),
        events=[{"t_s": float(e.t_s), "note": int(e.note), "on": bool(e.on), "exploring": exploring(e.t_s)}
                for e in sound.events],
        placement=placement, touch_t_s=np.asarray(touch.t_s, dtype=float).tolist(),
        touch_p=touch_contact(np.asarray(touch.value, dtype=float)[:, -1]).tolist())
