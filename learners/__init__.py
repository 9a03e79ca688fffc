"""Online learners of the testbed: one module per algorithm family, one small protocol (``learners.base``)."""

from .base import OnlineClassifier, OnlineLearner, OnlineRegressor, load_checkpoint, save_checkpoint

__all__ = ["OnlineLearner", "OnlineClassifier", "OnlineRegressor", "save_checkpoint", "load_checkpoint"]
