"""Configuration of the PEARL-style baseline (registered with LeRobot as `--policy.type=scout_pearl`)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs.policies import PreTrainedConfig

from lerobot_scout.policies.base_config import AttemptPolicyConfig


@PreTrainedConfig.register_subclass("scout_pearl")
@dataclass
class ScoutPearlConfig(AttemptPolicyConfig):
    """Paper, Appendix "PEARL-Style Probabilistic Context Baseline": per-attempt Gaussian factors over a latent z,
    combined by a product of Gaussians, condition SCOUT's GMM head. Shared fields: `AttemptPolicyConfig`.

    Args:
        encoder_layers: self-attention blocks in each per-attempt branch (before, after).
        latent_dim: size of z (64 in the paper preset; 32, SCOUT's belief size, in the cpu preset).
        kl_weight: weight of KL(q(z | c_1:H) || N(0, I)) in the training loss (0.01 in the paper).
        history_dropout: fraction of training samples whose history is dropped (z = 0), to train the
            first-attempt predictor (0.2 in the paper). At inference an empty history gives z = 0 for the same
            reason; after each new attempt one z is sampled from the posterior and held until the next one.
    """

    encoder_layers: int | None = None
    latent_dim: int | None = None
    kl_weight: float = 0.01
    history_dropout: float = 0.2
