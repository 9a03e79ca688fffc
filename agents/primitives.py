"""Joint-space controllers that produce actuator commands for whole time vectors at once.

Each controller maps a vector of times ``t_s`` (N,) to commands (N, n_joints): joint angles for
position servos, joint velocities for velocity servos. Computing whole chunks at once keeps the
physics loop in C (``mujoco.rollout``) and the controller cost to a few numpy calls.

>>> import numpy as np
>>> ranges = np.array([[-1.0, 1.0], [0.0, 2.0]])
>>> babble = VelocityPrimitiveBabbling(np.random.default_rng(0), ranges, v_min=-0.5, v_max=0.5, duration_s=1.0)
>>> v = babble.velocity(np.array([0.25, 0.75]))
>>> bool(np.allclose(v[0], -v[1]))   # +v for D/2, then -v for D/2 (paper 002, eq. 10)
True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["VelocityPrimitiveBabbling", "MinimumJerkPointToPoint", "minimum_jerk"]


def minimum_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk profile on normalised time ``s`` in [0, 1]: position, velocity, acceleration factors.

    ``x(s) = 10 s^3 - 15 s^4 + 6 s^5`` (Flash and Hogan 1985): zero velocity and acceleration at both
    ends, a bell-shaped velocity in between.
    """
    s = np.clip(s, 0.0, 1.0)
    pos = s**3 * (10 - 15 * s + 6 * s**2)
    vel = 30 * s**2 * (1 - s) ** 2
    acc = 60 * s * (1 - s) * (1 - 2 * s)
    return pos, vel, acc


@dataclass
class VelocityPrimitiveBabbling:
    """Motor babbling with velocity primitives (paper 002, eq. 10).

    Primitive i starts at ``t0_i = i D`` and commands ``+v_{j,i}`` for ``D/2`` then ``-v_{j,i}`` for
    ``D/2`` on every joint j, with ``v_{j,i} ~ U(v_min_j, v_max_j)``. For position servos the command
    is the integral of the velocity from ``q_start``, kept inside the joint ranges (a primitive that
    would leave the range is mirrored, so the commanded path stays reachable).
    """

    rng: np.random.Generator
    joint_ranges: np.ndarray
    v_min: float | np.ndarray = -0.4
    v_max: float | np.ndarray = 0.4
    duration_s: float = 1.0
    q_start: np.ndarray | None = None
    margin_rad: float = 0.05
    _velocities: list = field(default_factory=list, init=False, repr=False)
    _starts: list = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        self.joint_ranges = np.asarray(self.joint_ranges, dtype=float)
        if self.duration_s <= 0:
            raise ValueError(f"babbling duration_s must be > 0, got {self.duration_s}")
        if self.q_start is None:
            self.q_start = self.joint_ranges.mean(axis=1)
        self.q_start = np.asarray(self.q_start, dtype=float)

    @property
    def n_joints(self) -> int:
        return self.joint_ranges.shape[0]

    def _ensure(self, n_primitives: int) -> None:
        lo = self.joint_ranges[:, 0] + self.margin_rad
        hi = self.joint_ranges[:, 1] - self.margin_rad
        while len(self._velocities) < n_primitives:
            v = self.rng.uniform(self.v_min, self.v_max, size=self.n_joints)
            start = self.q_start if not self._starts else self._starts[-1]
            peak = start + v * self.duration_s / 2
            v = np.where((peak < lo) | (peak > hi), -v, v)
            self._velocities.append(v)
            # the primitive returns to where it started, so every primitive starts from q_start
            self._starts.append(start)

    def primitives(self, n: int) -> np.ndarray:
        """The velocity magnitudes v_{j,i} of the first ``n`` primitives, shape (n, n_joints)."""
        self._ensure(n)
        return np.array(self._velocities[:n])

    def _at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Primitive index, its velocities (N, n_joints) and the time since it started, for each time."""
        t_s = np.asarray(t_s, dtype=float)
        index = np.floor(t_s / self.duration_s).astype(int)
        self._ensure(int(index.max()) + 1 if index.size else 0)
        return index, np.array(self._velocities)[index], t_s - index * self.duration_s

    def velocity(self, t_s: np.ndarray) -> np.ndarray:
        _, v, phase = self._at(t_s)
        sign = np.where(phase < self.duration_s / 2, 1.0, -1.0)
        return v * sign[:, None]

    def position(self, t_s: np.ndarray) -> np.ndarray:
        index, v, phase = self._at(t_s)
        half = self.duration_s / 2
        travelled = np.where(phase < half, phase, 2 * half - phase)  # triangle: up for D/2, back for D/2
        return np.array(self._starts)[index] + v * travelled[:, None]

    def commands(self, t_s: np.ndarray, mode: str = "velocity") -> np.ndarray:
        if mode == "velocity":
            return self.velocity(t_s)
        if mode == "position":
            return self.position(t_s)
        raise ValueError(f"babbling supports actuator modes 'velocity' and 'position', got {mode!r}")


@dataclass
class MinimumJerkPointToPoint:
    """Random point-to-point moves inside the joint ranges with bell-shaped velocity (paper 003, sec. 1.4).

    Each move goes from the current target to a new one drawn uniformly inside the ranges (shrunk by
    ``margin_rad``) in ``move_duration_s`` (constant, so accelerations scale with the distance, as in
    the paper), then holds for ``pause_s``.
    """

    rng: np.random.Generator
    joint_ranges: np.ndarray
    move_duration_s: float = 2.0
    pause_s: float = 0.0
    margin_rad: float = 0.05
    q_start: np.ndarray | None = None
    max_step_rad: np.ndarray | None = None
    #: optional check of a candidate move (start, target) -> bool, e.g. collision avoidance; rejected
    #: targets are redrawn (the paper avoided self-collisions the same way)
    is_valid: object = None
    max_tries: int = 200
    _targets: list = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        self.joint_ranges = np.asarray(self.joint_ranges, dtype=float)
        if self.move_duration_s <= 0:
            raise ValueError(f"move_duration_s must be > 0, got {self.move_duration_s}")
        start = self.joint_ranges.mean(axis=1) if self.q_start is None else np.asarray(self.q_start, float)
        self._targets = [start]

    @property
    def period_s(self) -> float:
        return self.move_duration_s + self.pause_s

    def _ensure(self, n_moves: int) -> None:
        lo = self.joint_ranges[:, 0] + self.margin_rad
        hi = self.joint_ranges[:, 1] - self.margin_rad
        while len(self._targets) < n_moves + 1:
            prev = self._targets[-1]
            for _ in range(self.max_tries):
                target = self.rng.uniform(lo, hi)
                if self.max_step_rad is not None:
                    target = np.clip(target, prev - self.max_step_rad, prev + self.max_step_rad)
                if self.is_valid is None or self.is_valid(prev, target):
                    break
            else:
                raise RuntimeError(f"no valid point-to-point target found in {self.max_tries} draws from {prev}")
            self._targets.append(target)

    def trajectory(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired joint positions, velocities and accelerations at ``t_s``."""
        t_s = np.asarray(t_s, dtype=float)
        index = np.floor(t_s / self.period_s).astype(int)
        self._ensure(int(index.max()) + 1 if index.size else 0)
        targets = np.array(self._targets)
        start, end = targets[index], targets[index + 1]
        s = (t_s - index * self.period_s) / self.move_duration_s
        pos, vel, acc = minimum_jerk(s)
        delta = end - start
        return (start + delta * pos[:, None], delta * (vel / self.move_duration_s)[:, None],
                delta * (acc / self.move_duration_s**2)[:, None])

    def commands(self, t_s: np.ndarray, mode: str = "position") -> np.ndarray:
        q, qd, _ = self.trajectory(t_s)
        if mode == "position":
            return q
        if mode == "velocity":
            return qd
        raise ValueError(f"point-to-point supports actuator modes 'position' and 'velocity', got {mode!r}")
