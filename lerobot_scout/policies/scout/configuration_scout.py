"""Configuration of the SCOUT policy (registered with LeRobot as `--policy.type=scout`)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs.policies import PreTrainedConfig

from lerobot_scout.core.model import OUTCOME_TYPES
from lerobot_scout.policies.base_config import (ACTION_SELECTIONS, BINARY_TASK_NUM_COMPONENTS, PRESETS,
                                               AttemptPolicyConfig, check_float_field, dataset_task_name)

__all__ = ["ACTION_SELECTIONS", "OUTCOME_TYPES", "PRESETS", "ScoutConfig"]


@PreTrainedConfig.register_subclass("scout")
@dataclass
class ScoutConfig(AttemptPolicyConfig):
    """SCOUT: a GMM point-cloud policy and a forward dynamics model that share a belief latent q.

    The shared fields (features, head and tokeniser sizes, presets, history window, GMM, optimizer) are
    documented on `AttemptPolicyConfig`. SCOUT adds:

    Args:
        dynamics_layers, encoder_layers: blocks in f and in E.
        belief_dim: size of the belief latent q. outcome_dim: d_z, size of the outcome latent.
        inner_steps: inner-loop steps during meta-training. eval_inner_steps: steps in `select_action`
            (None: the same as `inner_steps`; more steps than trained with can overshoot).
        inner_lr: alpha, the inner-loop step size on q (finite, in (0, 1e3]).
        learn_inner_lr: learn one step size per belief dim, starting at `inner_lr` (Meta-SGD; not in the
            paper, which uses one fixed alpha).
        first_order: drop the second-order terms of the inner loop in meta-training (cheaper). E then gets no
            gradient from the outer NLL; f learns only from the auxiliary dynamics term below (when
            `dynamics_loss_weight > 0`), and E from the reconstruction loss if enabled.
        dynamics_loss_weight: weight of an auxiliary outer term, L_inner at the adapted belief with the
            outcome latents detached. Not in the paper's objective; 0 (the default) is the paper's. Measured on
            Pick Bar (issue 13): with it at 1 the adapted and q0 NLL stayed within 0.02 after 300 steps (f learns
            to explain outcomes without q, so the inner gradient carries little), without it they part by 0.6.
        adapt_belief: if False, `select_action` keeps q at q0 (the no-adaptation ablation of a checkpoint).
        reconstruction_weight: lambda of the flow reconstruction loss (door; Appendix A.4); 0 disables it.
            None: 1 (the paper's lambda) when the outcome is a flow, else 0.
        decoder_hidden_dim: width of the flow decoder.
    """

    dynamics_layers: int | None = None
    encoder_layers: int | None = None
    belief_dim: int | None = None
    outcome_dim: int | None = None

    inner_steps: int | None = None
    eval_inner_steps: int | None = None
    inner_lr: float = 1.0
    learn_inner_lr: bool = False
    first_order: bool = False
    dynamics_loss_weight: float = 0.0
    adapt_belief: bool = True

    reconstruction_weight: float | None = None
    decoder_hidden_dim: int = 128

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.eval_inner_steps is None:
            self.eval_inner_steps = self.inner_steps
        if self.inner_steps < 0 or self.eval_inner_steps < 0:
            raise ValueError("inner_steps and eval_inner_steps must be >= 0, got "
                             f"inner_steps={self.inner_steps}, eval_inner_steps={self.eval_inner_steps}")
        if self.decoder_hidden_dim < 1:
            raise ValueError(f"decoder_hidden_dim must be >= 1, got {self.decoder_hidden_dim}")

    def resolve_dataset_defaults(self, info: dict | None) -> None:
        """Also `reconstruction_weight`: the paper's lambda = 1 for flow outcomes (without it the door's encoder
        collapses, Appendix A.4), 0 for clouds; and `action_selection`: "argmax" on the binary tasks (two modes:
        after a failure the belief moves to the other one, and sampling spends attempts on light components;
        Turn Faucet on the harness's validation seeds: 1.41 +- 0.03 attempts with argmax, 1.58 +- 0.08 sampling,
        benchmarks/results/ablation_validation), "sample" elsewhere (Pick Bar: argmax repeats a wrong grasp)."""
        if self.action_selection is None and dataset_task_name(info) in BINARY_TASK_NUM_COMPONENTS:
            self.action_selection = "argmax"
        super().resolve_dataset_defaults(info)
        if self.reconstruction_weight is None:
            self.reconstruction_weight = 1.0 if self.outcome_type == "flow" else 0.0
        check_float_field("reconstruction_weight", self.reconstruction_weight)
