"""LeRobot adapter for SCOUT: batches in the interaction contract -> the pure-torch core, and back.

`forward` turns the frames t-H..t of a training sample into attempt triples and the query (see
docs/interaction_contract.md); `select_action` keeps one attempt buffer per env and adapts the belief from q0
over it on every call, so nothing adapted outlives `reset()`. Validation, buffers, the finite-action guard and
strict loading come from `lerobot_scout.policies.common.AttemptPolicy`.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from lerobot_scout.core import AttemptHistory, AttemptWindow, ScoutModel, SceneTokens
from lerobot_scout.policies.common import AttemptPolicy
from lerobot_scout.policies.scout.configuration_scout import ScoutConfig


class ScoutPolicy(AttemptPolicy):
    config_class = ScoutConfig
    name = "scout"
    needs_grad_at_inference = True  # the inner loop differentiates L_inner with respect to q

    def _build_model(self) -> ScoutModel:
        return ScoutModel(self.config, action_dim=self.config.action_dim)

    def _loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        """Meta-training loss: inner loop over the sample's history, GMM NLL of the expert action at frame t."""
        return self.model.meta_loss(
            scenes=window.scenes, actions=window.actions, outcomes=window.outcomes, mask=window.mask,
            query_scene=window.query_scene, query_action=window.query_action, inner_steps=self.config.inner_steps,
            first_order=self.config.first_order,
        )

    # -- the attempt buffers: (action-conditioned scene tokens, outcome latent) per attempt ------------------
    def _scene_row(self, scene: SceneTokens, points: Tensor, b: int) -> tuple[Tensor, Tensor, Tensor]:
        return points[b], scene.centers[b], scene.tokens[b]

    def _encode_attempts(self, previous: list[Any], actions: Tensor, outcomes: Tensor) -> list[tuple[Tensor, ...]]:
        prev_points, prev_centers, prev_tokens = (torch.stack(t) for t in zip(*previous))
        prepared = self.model.dynamics.prepare(SceneTokens(prev_centers, prev_tokens), actions)
        target = self.model.encode_outcome(prev_points, outcomes)
        return list(zip(prepared, target))

    def _act(self, scene: SceneTokens, new_attempt: Tensor) -> Tensor:
        belief = self._adapted_belief() if self.config.adapt_belief else None
        with torch.no_grad():
            if belief is None:
                belief = self.model.initial_beliefs(scene.tokens.shape[0])
            return self._select(self.model.policy(belief, scene))

    def _adapted_belief(self) -> Tensor | None:
        """q_k per env from its buffer (None when no env has an attempt yet: q0 for all)."""
        fields, mask = self.padded_history()
        if not fields or self.config.eval_inner_steps == 0:
            return None
        prepared, target = fields
        belief, _ = self.model.adapt(AttemptHistory(prepared, target, mask), self.config.eval_inner_steps,
                                     create_graph=False)
        return belief.detach()

    def _instability_hint(self) -> str:
        return (f"an unstable inner loop (inner_lr={self.config.inner_lr}, eval_inner_steps="
                f"{self.config.eval_inner_steps}) or inputs far outside the training distribution")
