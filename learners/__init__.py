"""Online learners of the testbed: one module per algorithm family, one small protocol (``learners.base``)."""

# One BLAS thread unless the user set a count (common/blas.py says why); before anything loads numpy.
from common.blas import default_to_one_blas_thread

default_to_one_blas_thread()

from .base import OnlineClassifier, OnlineLearner, OnlineRegressor, ScoreClassifier, load_checkpoint, save_checkpoint  # noqa: E402

# Learner modules are imported on demand (``from learners.om_elm import OMELM``), so that importing the
# protocol stays cheap. What is where:
#   kernels, kelm, om_elm, om2, omcl, omkc, oselm, evaluation   paper 000 (multi-kernel recognition)
#   scale_invariant, oew, offline                               paper 001 (grasp dictionary)
#   linear_id, lssvm, lm_network, subsample, metrics            paper 003 (internal forces)
#   esn, sparse_gp, oesgp, rarx, ensemble, forward_pool, forward_eval   paper 002 (forward-model ensemble)
#   features                                                    tactile and image descriptors
__all__ = ["OnlineLearner", "OnlineClassifier", "ScoreClassifier", "OnlineRegressor", "save_checkpoint",
           "load_checkpoint"]
