"""The history-conditioned GMM baseline (paper, Appendix "History-conditioned GMM").

SCOUT's GMM head conditioned on a feed-forward history context instead of a test-time-adapted belief: each
attempt (scene before, action, cloud after) becomes a token (before/after self-attention branches, mean pooled,
fused); a cross-attempt self-attention mixes the tokens, a mean pool and a projection give the context; an
empty history uses a learned null context. It tests whether one forward pass can extract what SCOUT's inner loop
extracts. `select_action` caches one token per attempt, so each call encodes only the newest attempt.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from lerobot_scout.core import AttemptWindow, HistoryGMMModel, SceneTokens
from lerobot_scout.policies.common import AttemptPolicy
from lerobot_scout.policies.history_gmm.configuration_history_gmm import ScoutHistoryGmmConfig


class ScoutHistoryGmmPolicy(AttemptPolicy):
    config_class = ScoutHistoryGmmConfig
    name = "scout_history_gmm"

    def _build_model(self) -> HistoryGMMModel:
        return HistoryGMMModel(self.config, action_dim=self.config.action_dim)

    def _loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        return self.model.loss(window)

    def _encode_attempts(self, previous: list[Any], actions: Tensor, outcomes: Tensor) -> list[tuple[Tensor, ...]]:
        tokens = self.model.encode_attempts(torch.stack(previous), actions, outcomes)
        return [(token,) for token in tokens]

    def history_context(self) -> Tensor:
        """The context (B, d_z) that the head gets now: from each env's buffered attempts, or the null context."""
        fields, mask = self.padded_history()
        tokens = fields[0] if fields else self.model.null_context.new_zeros(len(self._attempts), 0, self.config.d_model)
        return self.model.context(tokens, mask)

    def _act(self, scene: SceneTokens, new_attempt: Tensor) -> Tensor:
        return self._select(self.model.policy(self.history_context(), scene))
