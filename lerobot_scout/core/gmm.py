"""Gaussian mixture over actions with fixed isotropic covariance (Appendix A.2 of the paper)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass
class GaussianMixture:
    """M components per batch row: log mixture weights (B, M) and means (B, M, A).

    `std` is (A,): one fixed standard deviation per action dimension (position metres, direction units).
    """

    log_weights: Tensor
    means: Tensor
    std: Tensor

    def log_prob(self, action: Tensor) -> Tensor:
        """log p(action) for action (B, A) -> (B,)."""
        z = (action[:, None, :] - self.means) / self.std
        log_normal = -0.5 * z.square().sum(-1) - torch.log(self.std).sum() - 0.5 * self.std.numel() * math.log(2 * math.pi)
        return torch.logsumexp(self.log_weights + log_normal, dim=-1)

    def nll(self, action: Tensor) -> Tensor:
        return -self.log_prob(action)

    def mode(self) -> Tensor:
        """Mean of the heaviest component (B, A)."""
        best = self.log_weights.argmax(-1)
        return self.means[torch.arange(self.means.shape[0], device=best.device), best]

    def sample_component_mean(self, generator: torch.Generator | None = None) -> Tensor:
        """Mean of a component drawn by weight (B, A): exploration among the modes without extra noise."""
        index = torch.multinomial(self.log_weights.exp(), 1, generator=generator).squeeze(-1)
        return self.means[torch.arange(self.means.shape[0], device=index.device), index]
