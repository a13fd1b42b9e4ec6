"""Configuration of the raw GMM baseline (registered with LeRobot as `--policy.type=scout_raw_gmm`)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs.policies import PreTrainedConfig

from lerobot_scout.policies.base_config import AttemptPolicyConfig


@PreTrainedConfig.register_subclass("scout_raw_gmm")
@dataclass
class ScoutRawGmmConfig(AttemptPolicyConfig):
    """Paper, Appendix "Raw GMM": SCOUT's point-cloud GMM head alone (no belief q, no dynamics model, no outcome
    encoder), trained by imitation on the same data. Every field is shared with SCOUT (`AttemptPolicyConfig`),
    so the same preset gives the same head, tokeniser and history window (the history frames are loaded, as
    for SCOUT, and ignored)."""
