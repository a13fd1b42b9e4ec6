"""SCOUT's math and the baselines' in pure torch: no LeRobot import, so it can be tested and reused on its own."""

from lerobot_scout.core.baselines import (
    AttemptWindow,
    HistoryGMMModel,
    PearlModel,
    RawGMMModel,
    kl_to_standard_normal,
    product_of_gaussians,
)
from lerobot_scout.core.gmm import GaussianMixture
from lerobot_scout.core.model import AttemptHistory, PointCloudGMM, ScoutHyperparams, ScoutModel, SceneTokens

__all__ = ["AttemptHistory", "AttemptWindow", "GaussianMixture", "HistoryGMMModel", "PearlModel", "PointCloudGMM",
           "RawGMMModel", "ScoutHyperparams", "ScoutModel", "SceneTokens", "kl_to_standard_normal",
           "product_of_gaussians"]
