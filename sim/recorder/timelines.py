"""The recordings' timelines: ``sim_time`` for what the robot did (simulated seconds), integer sequence
timelines for curves over something else (``samples``, ``epoch``, ``train_size``, ``round``)."""

from __future__ import annotations

__all__ = ["SIM_TIMELINE"]

#: the timeline of simulated time, in seconds (rerun ``duration``)
SIM_TIMELINE = "sim_time"
