"""What acts in a scene and the episodes that run it.

* :mod:`agents.primitives`: joint-space motion primitives (velocity babbling, eq. 10 of paper 002;
  minimum-jerk point-to-point moves), commands for whole time vectors at once.
* :mod:`agents.babbling`: motor babbling on the keyboard and its sensorimotor data
  (:mod:`agents.sensorimotor`: x, m, x', the matrices S and A).
* :mod:`agents.demonstrator`: the scripted keyboard player (paper 002's demonstration).
* :mod:`agents.imitation`: the imitator (range-search inverse model, Algorithm 1) and the imitation
  experiment.
* :mod:`agents.grasp`: the Barrett hand's grasp controller and the grasp episode (papers 000, 001).
* :mod:`agents.datasets`: grasp datasets on disk; :mod:`agents.cues`: a dataset as the learners' cues.
* :mod:`agents.identification`: the arm's point-to-point moves for internal-force identification
  (paper 003).

Agents see observations through the run loop (``act(now_s, observations)``), never the simulator's
state, unless an option says it is an oracle. They import ``sim``, ``learners`` and ``common``.
"""

# Headless rendering and one BLAS thread (sim/__init__.py) before any agent module loads MuJoCo or numpy.
import sim  # noqa: E402,F401
