"""Configuration of the history-conditioned GMM baseline (`--policy.type=scout_history_gmm`)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs.policies import PreTrainedConfig

from lerobot_scout.policies.base_config import AttemptPolicyConfig


@PreTrainedConfig.register_subclass("scout_history_gmm")
@dataclass
class ScoutHistoryGmmConfig(AttemptPolicyConfig):
    """Paper, Appendix "History-conditioned GMM": SCOUT's GMM head conditioned on a feed-forward history context
    instead of the test-time-adapted belief. Shared fields: `AttemptPolicyConfig`.

    Args:
        encoder_layers: self-attention blocks in each per-attempt branch (before, after) and across attempts
            (SCOUT's outcome-encoder depth at the same preset).
        outcome_dim: d_z, the size of the history context vector (SCOUT's outcome latent size at the same preset).
    """

    encoder_layers: int | None = None
    outcome_dim: int | None = None
