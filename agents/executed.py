"""The sensorimotor steps a robot executed during imitation trials, as forward-model data ``(x, m, x')``.

Paper 002's Fig. 9b tests the forward models on "the trajectories executed during the imitation task"
(section 5.1). An imitation trial (:func:`agents.imitation.imitation_trial`) logs one entry per
imitation step in :attr:`agents.imitation.TrialResult.steps`: the command ``v`` (rad/s) issued at
``t_s``, the state it was computed from (``x``, the newest observation at ``t_s``, which the sensors'
latency makes one tick old) and ``x_reached``, the state measured one tick after the command was issued.
The transition a forward model learns from is the one the imitator's own forward model learns from:
the state measured at the tick the command was issued, the command, the state measured one tick later.
The first of those is the previous step's ``x_reached`` when the two steps are one tick apart, so

    x_k = steps[k - 1]["x_reached"],   m_k = steps[k]["v"],   x'_k = steps[k]["x_reached"]

for every step ``k`` whose predecessor was issued one tick before it. Steps further apart (an
Algorithm 1 exploration ran between them, its ticks not logged as imitation steps) or without a
reached state start a new sequence. States are the imitator's: joint angles by joint range, hand
pixel by image size, binary touch (:func:`agents.sensorimotor.normalise_state`, ``touch_contact``).

>>> steps = [{"t_s": 0.2 * k, "v": [0.1 * k], "x": [0.0], "x_reached": [float(k)]} for k in range(1, 5)]
>>> [(X.tolist(), M.tolist(), Xn.tolist()) for X, M, Xn in executed_transitions(steps, 5.0)]
[([[1.0], [2.0], [3.0]], [[0.2], [0.30000000000000004], [0.4]], [[2.0], [3.0], [4.0]])]
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["executed_transitions"]


def executed_transitions(steps: Sequence[dict], rate_hz: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The contiguous stretches of executed ``(x, m, x')`` in a trial's ``steps`` (module docstring).

    ``rate_hz``: the imitator's control rate (its steps are ``1 / rate_hz`` apart). Returns a list of
    ``(X, M, X_next)`` arrays, one per stretch of consecutive ticks, each with at least one step. The
    steps are read, never changed.
    """
    period = 1.0 / float(rate_hz)
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    cur: list[tuple[list, list, list]] = []
    for prev, step in zip(steps, steps[1:]):
        consecutive = abs((float(step["t_s"]) - float(prev["t_s"])) - period) < 0.25 * period
        ok = consecutive and prev.get("x_reached") is not None and step.get("x_reached") is not None
        if not ok:
            if cur:
                out.append(tuple(np.array(c, dtype=float) for c in zip(*cur)))
            cur = []
            continue
        cur.append((prev["x_reached"], step["v"], step["x_reached"]))
    if cur:
        out.append(tuple(np.array(c, dtype=float) for c in zip(*cur)))
    return out
