"""Online echo-state Gaussian process (OESGP): a reservoir feeding a sparse online GP.

H. Soh and Y. Demiris, "Iterative temporal learning and prediction with the sparse online echo state
Gaussian process", IJCNN 2012 (ref. [73] of paper 002): the input stream drives a fixed leaky reservoir
(``learners.esn.Reservoir``) and the reservoir state is the input of a Csato-Opper sparse online GP
(``learners.sparse_gp.SparseOnlineGP``) with an RBF kernel, which gives a predictive mean and variance.
Defaults follow Soh's OTL library: 100 units, connectivity 0.1, spectral radius 0.9, noise 0.01,
novelty threshold 1e-3, capacity 200, RBF length scale 1, and OTL's ``leak_rate = 0.9``, which there
weighs the old state, i.e. ``leak_rate = 0.1`` in this module's convention
``s <- (1 - lr) s + lr tanh(...)``. The GP's update is OTL's (``update_rule="otl"``: the
eta-scaled sparse update and OTL's basis-vector removal, :mod:`learners.sparse_gp`); ``"csato_opper"``
keeps the former rule.

Stateful like :class:`learners.esn.ESN`: ``predict_one`` computes the next reservoir state and keeps it,
``learn_one`` commits it and updates the GP, ``advance_one`` commits without learning.

>>> import numpy as np
>>> m = OESGP(2, 1, n_units=20, seed=0)
>>> m.learn_one(np.array([0.1, 0.2]), np.array([0.3]))
>>> len(m.gp.basis)
1
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .esn import Reservoir, ReservoirModel
from .sparse_gp import SparseOnlineGP

__all__ = ["OESGP"]


class OESGP(ReservoirModel):
    """Reservoir state -> sparse online GP (module docstring). ``predict_var_one`` adds the variance."""

    def __init__(self, n_in: int, n_out: int, n_units: int = 100, *, spectral_radius: float = 0.9,
                 connectivity: float = 0.1, input_scaling: float = 1.0, bias_scaling: float = 0.0,
                 leak_rate: float = 0.1, length_scale: float = 1.0, signal_var: float = 1.0,
                 noise_var: float = 0.01, eps: float = 1e-3, capacity: int = 200, update_rule: str = "otl",
                 seed: int | np.random.Generator = 0):
        reservoir = Reservoir(n_in, n_units, spectral_radius=spectral_radius, connectivity=connectivity,
                              input_scaling=input_scaling, bias_scaling=bias_scaling, leak_rate=leak_rate,
                              seed=seed, owner="OESGP")
        self.gp = SparseOnlineGP(int(n_units), n_out, length_scale=length_scale, signal_var=signal_var,
                                 noise_var=noise_var, eps=eps, capacity=capacity, update_rule=update_rule)
        self._init_reservoir(reservoir, n_in, n_out)

    def _readout(self, s: np.ndarray) -> np.ndarray:
        return self.gp._mean(s)

    def _fit(self, s: np.ndarray, y: np.ndarray) -> None:
        self.gp._update(s, y)
        self.gp.n_seen += 1

    def predict_var_one(self, x: Any) -> tuple[np.ndarray, float]:
        """Predictive mean and latent variance of the GP at the next reservoir state."""
        return self.gp._mean_var(self._cached_next(self._check_u(x)))
