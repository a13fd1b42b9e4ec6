"""The raw GMM baseline (paper, Appendix "Raw GMM"): SCOUT's point-cloud GMM head without the belief q, the
dynamics model or the outcome encoder, trained by imitation on the same data. At every attempt it samples its
predicted mixture afresh (`action_selection="sample"`); its history is ignored, so it measures what the
adaptation machinery adds on top of the policy architecture, with inputs in distribution (unlike SCOUT with q
frozen at q0).
"""

from __future__ import annotations

from typing import Any

from torch import Tensor

from lerobot_scout.core import AttemptWindow, RawGMMModel, SceneTokens
from lerobot_scout.policies.common import AttemptPolicy
from lerobot_scout.policies.raw_gmm.configuration_raw_gmm import ScoutRawGmmConfig


class ScoutRawGmmPolicy(AttemptPolicy):
    config_class = ScoutRawGmmConfig
    name = "scout_raw_gmm"

    def _build_model(self) -> RawGMMModel:
        return RawGMMModel(self.config, action_dim=self.config.action_dim)

    def _loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        """GMM NLL of the expert action at the query frame (the window is validated like SCOUT's; its history
        is unused)."""
        return self.model.loss(window)

    def _scene_row(self, scene: SceneTokens, points: Tensor, b: int) -> tuple:
        return ()  # nothing of the past is ever used (not None: attempts are still counted)

    def _encode_attempts(self, previous: list[Any], actions: Tensor, outcomes: Tensor) -> list[tuple[Tensor, ...]]:
        return [() for _ in previous]  # attempts are counted, not encoded

    def _act(self, scene: SceneTokens, new_attempt: Tensor) -> Tensor:
        return self._select(self.model.policy(None, scene))
