"""The PEARL-style baseline (paper, Appendix "PEARL-Style Probabilistic Context Baseline").

PEARL's probabilistic context inference in this attempt-level imitation setting: every attempt (scene before,
action, cloud after; no reward, no success flag) gives a Gaussian factor over z; the factors combine by a product
of Gaussians; the GMM head is conditioned on a sample of z. Training adds 0.01 KL(q(z|c) || N(0, I)) and drops the
history (z = 0) on 20 % of the samples. At evaluation one posterior sample is drawn when a new attempt arrives
and held until the next one; before the first attempt z = 0 (what the history dropout trains). Sampling uses
torch's global RNG, which `lerobot-train` and `lerobot-eval` seed.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from lerobot_scout.core import AttemptWindow, PearlModel, SceneTokens, product_of_gaussians
from lerobot_scout.policies.common import AttemptPolicy
from lerobot_scout.policies.pearl.configuration_pearl import ScoutPearlConfig


class ScoutPearlPolicy(AttemptPolicy):
    config_class = ScoutPearlConfig
    name = "scout_pearl"

    def _build_model(self) -> PearlModel:
        return PearlModel(self.config, action_dim=self.config.action_dim)

    def reset(self) -> None:
        super().reset()
        self._latents: Tensor | None = None  # the held posterior sample per env

    def _loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        return self.model.loss(window)

    def _encode_attempts(self, previous: list[Any], actions: Tensor, outcomes: Tensor) -> list[tuple[Tensor, ...]]:
        mean, variance = self.model.factors(self.model.encode_attempts(torch.stack(previous), actions, outcomes))
        return list(zip(mean, variance))

    def held_latents(self, new_attempt: Tensor) -> Tensor:
        """z per env (B, L): resampled from the posterior where a new attempt arrived, 0 where the history is empty,
        otherwise the sample held since the env's last attempt."""
        num_envs = len(self._attempts)
        if self._latents is None:
            self._latents = torch.zeros(num_envs, self.config.latent_dim, device=self.model.policy.std.device)
        for b, buffer in enumerate(self._attempts):
            if not buffer:
                self._latents[b] = 0.0
        rows = [b for b in range(num_envs) if new_attempt[b]]
        if rows:
            (mean_i, variance_i), mask = self.padded_history(rows)
            mean, variance = product_of_gaussians(mean_i, variance_i, mask)
            self._latents[rows] = mean + variance.sqrt() * torch.randn_like(mean)
        return self._latents

    def _act(self, scene: SceneTokens, new_attempt: Tensor) -> Tensor:
        return self._select(self.model.policy(self.held_latents(new_attempt), scene))
