"""The imitator of paper 002 (3.2-3.3): a closed-loop controller over the range-search inverse model,
with Algorithm 1 and the forward-model ensemble beside it.

- :class:`Experience`: what babbling gave (``S`` of eq. 5 with a binary touch row, ``A`` of eq. 6) and
  the forward-model ensemble (eqs 2-4, :func:`forward_ensemble`) learned on the babbling steps; built
  once per run (:func:`experience_from_babbling`) and copied by every trial.
- :class:`Imitator`: the controller (``rate_hz``, ``act(now_s, obs)``), settings in
  :class:`ImitationSettings`; :class:`DirectInverse` (:func:`fit_direct_inverse`): Table 1's ANN and
  LWPR baselines fitted as direct inverse models on the babbling.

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
  proprioceptive reference). :func:`fingertip_placement` measures it per trial. In the keyboard
  scene's ``front`` layout (paper 002, Figs. 1 and 6) the line of sight to the played keys runs 0.01
  (E4) and 0.09 (G4) along the key row, so such a slide barely moves the fingertip across the keys; in
  the former ``side`` layout it ran 0.3-0.4 along the row and a 2 cm slide put the 7 mm fingertip on
  a neighbouring key. A joint-angle target for the free joints (``proprio_reference="oracle-ik"``,
  an oracle) fixes the pose, and with it the depth along that line.
- **Notes while exploring.** A babbling primitive near the keys can sound a note. Success counts the
  notes heard while imitating (``notes_played``); the notes heard while exploring are kept apart
  (``notes_exploring``) and :attr:`TrialResult.success_all_notes` counts every note.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from agents.sensorimotor import NOTE_SCALE, SensorimotorData, contact_sensory_matrix, normalise_state, touch_contact
from common.errors import ConfigError
from learners.ensemble import Ensemble
from learners.forward_pool import FAMILIES, build_pool
from learners.inverse_model import DEFAULT_KAPPA_BAR, ImitationSupervisor, InverseCommand, RangeSearchInverseModel
from learners.lm_network import LMNetwork
from learners.lwpr import LWPR
from sim.run import Action
from sim.scenes.arm import ARM_JOINTS

#: ``--constrain`` choices and the joints they hold (paper 002, Figs 11 and 13: q0 and q2)
CONSTRAINTS: dict[str, tuple[str, ...]] = {
    "none": (),
    "shoulder_pitch": ("shoulder_pitch",),
    "shoulder_yaw": ("shoulder_yaw",),
    "both": ("shoulder_pitch", "shoulder_yaw"),
}



#: the imitator's state: joint angles by range, hand pixel by image size, binary touch
STATE_NAMES = tuple(f"q_{j}" for j in ARM_JOINTS) + ("u", "v", "p")



#: two instants closer than this are the same tick (s)
EVENT_TOLERANCE_S = 1e-6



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
        net = LMNetwork(hidden_sizes=(int(hidden_units),), seed=seed).fit(X, Y)
        return DirectInverse(net.predict, "ann")
    if method == "lwpr":
        model = LWPR(X.shape[1], Y.shape[1], seed=seed)
        model.set_normalization(norm_in=np.maximum(np.std(X, axis=0), 1e-3),
                                norm_out=np.maximum(np.std(Y, axis=0), 1e-6))
        order = np.random.default_rng(seed).permutation(len(X))
        for _ in range(int(lwpr_passes)):
            for k in order:
                model.learn_one(X[k], Y[k])
        return DirectInverse(model.predict_batch, "lwpr")
    raise ConfigError(f"unknown direct inverse model {method!r}; valid: ann, lwpr")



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
    proprioceptive row (``proprio_reference="oracle-ik"``, :func:`demonstrated_joint_reference`); the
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
            if e.on and t0 - EVENT_TOLERANCE_S <= e.t_s < t1 - EVENT_TOLERANCE_S:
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
