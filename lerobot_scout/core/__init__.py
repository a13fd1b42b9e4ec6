"""SCOUT's math in pure torch: no LeRobot import, so it can be tested and reused on its own."""

from lerobot_scout.core.gmm import GaussianMixture
from lerobot_scout.core.model import AttemptHistory, ScoutHyperparams, ScoutModel, SceneTokens

__all__ = ["AttemptHistory", "GaussianMixture", "ScoutHyperparams", "ScoutModel", "SceneTokens"]
