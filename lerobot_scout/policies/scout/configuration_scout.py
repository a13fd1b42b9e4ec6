"""Configuration of the SCOUT policy (registered with LeRobot as `--policy.type=scout`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import FeatureType, NormalizationMode
from lerobot.optim.optimizers import AdamWConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

# Sizes that a preset fills in when they are left unset. `paper` is Appendix A (one token per point);
# `cpu` groups the points into a few dozen local tokens so that a 2-core machine meta-trains in minutes.
PRESETS: dict[str, dict[str, int]] = {
    "cpu": dict(d_model=64, num_heads=4, num_groups=32, group_size=32, policy_layers=2, dynamics_layers=2,
                encoder_layers=1, belief_dim=32, outcome_dim=32, history_length=8, inner_steps=3),
    "paper": dict(d_model=128, num_heads=4, num_groups=0, group_size=32, policy_layers=4, dynamics_layers=4,
                  encoder_layers=2, belief_dim=64, outcome_dim=64, history_length=8, inner_steps=3),
}
ACTION_SELECTIONS = ("sample", "argmax")
OUTCOME_TYPES = ("cloud", "flow")


@PreTrainedConfig.register_subclass("scout")
@dataclass
class ScoutConfig(PreTrainedConfig):
    """SCOUT: a GMM point-cloud policy and a forward dynamics model that share a belief latent q.

    Observations follow docs/interaction_contract.md: `observation.environment_state` (2, N, 3) holds the
    current scene and the outcome of the previous attempt, `observation.state` (A+1,) the previous executed
    action and an outcome flag. `action` (A,) is the expert action, A = 3 (point) or 6 (point + direction).

    Args:
        preset: "cpu" or "paper"; fills every size below that is left as None.
        num_points: N, points per cloud; inputs with another count are rejected.
        history_length: attempts of history per training sample (frames t-H..t via
            `observation_delta_indices`).
        inference_history_length: attempts kept per env by `select_action` (oldest dropped beyond).
        d_model, num_heads, ff_mult: transformer width, heads, feed-forward expansion.
        num_groups, group_size: points are grouped into `num_groups` tokens of `group_size` neighbours;
            0 groups = one token per point (the paper's architecture).
        policy_layers, dynamics_layers, encoder_layers: blocks in the GMM head, in f and in E.
        belief_dim: size of the belief latent q. outcome_dim: d_z, size of the outcome latent.
        coordinate_scale_per_m: metres -> network units (a fixed unit change, not a per-point normalisation:
            tabletop scenes span tenths of a metre, which would leave the embeddings dominated by biases).
        num_components: K mixture components per token (4 for continuous hidden values, 2 for binary ones).
        gmm_position_std_m, gmm_direction_std: the fixed standard deviations of the mixture components.
        inner_steps: inner-loop steps during meta-training. eval_inner_steps: steps in `select_action`
            (None: the same as `inner_steps`; more steps than trained with can overshoot).
        inner_lr: alpha, the inner-loop step size on q.
        first_order: drop second-order terms in meta-training (cheaper; E and f then get no gradient from
            the outer loss, only from the reconstruction loss if enabled).
        dynamics_loss_weight: weight of an auxiliary outer term, L_inner at the adapted belief with the
            outcome latents detached. Not in the paper's objective (set 0 for it): it teaches f to explain the
            part of each outcome that the scene and action already predict, so the inner gradient carries the
            hidden part from the first few hundred steps on; without it short CPU runs did not start adapting.
        adapt_belief: if False, `select_action` keeps q at q0 (the no-adaptation ablation of a checkpoint).
        action_selection: "sample" a component by weight, or "argmax" the heaviest one; the action is the
            component's mean. Sampling uses torch's global RNG, which `lerobot-eval` seeds.
        outcome_type: "cloud" (post-action point cloud) or "flow" (per-point flow of the previous scene, door).
        reconstruction_weight: lambda of the flow reconstruction loss (door; Appendix A.4); 0 disables it.
        decoder_hidden_dim: width of the flow decoder.
        optimizer_lr, optimizer_weight_decay, optimizer_grad_clip_norm: the AdamW preset.
    """

    preset: str = "cpu"
    num_points: int = 1200
    history_length: int | None = None
    inference_history_length: int = 20

    d_model: int | None = None
    num_heads: int | None = None
    ff_mult: int = 2
    num_groups: int | None = None
    group_size: int | None = None
    policy_layers: int | None = None
    dynamics_layers: int | None = None
    encoder_layers: int | None = None
    belief_dim: int | None = None
    outcome_dim: int | None = None

    coordinate_scale_per_m: float = 10.0

    num_components: int = 4
    gmm_position_std_m: float = 0.02
    gmm_direction_std: float = 0.25

    inner_steps: int | None = None
    eval_inner_steps: int | None = None
    inner_lr: float = 1.0
    first_order: bool = False
    dynamics_loss_weight: float = 1.0
    adapt_belief: bool = True
    action_selection: str = "sample"

    outcome_type: str = "cloud"
    reconstruction_weight: float = 0.0
    decoder_hidden_dim: int = 128

    optimizer_lr: float = 1e-3
    optimizer_weight_decay: float = 1e-4
    optimizer_grad_clip_norm: float = 10.0

    # Points and actions share the world frame (a mixture mean is a point of the cloud plus an offset), so
    # nothing is normalised: per-point normalisation would break that geometry.
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "STATE": NormalizationMode.IDENTITY,
            "ENV": NormalizationMode.IDENTITY,
            "ACTION": NormalizationMode.IDENTITY,
        }
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.preset not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {self.preset!r}")
        for name, value in PRESETS[self.preset].items():
            if getattr(self, name) is None:
                setattr(self, name, value)
        if self.action_selection not in ACTION_SELECTIONS:
            raise ValueError(f"action_selection must be one of {ACTION_SELECTIONS}, got {self.action_selection!r}")
        if self.outcome_type not in OUTCOME_TYPES:
            raise ValueError(f"outcome_type must be one of {OUTCOME_TYPES}, got {self.outcome_type!r}")
        positive = ("num_points", "history_length", "inference_history_length", "d_model", "num_heads", "ff_mult",
                    "policy_layers", "dynamics_layers", "encoder_layers", "belief_dim", "outcome_dim",
                    "num_components", "group_size")
        for name in positive:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.num_groups < 0 or self.num_groups > self.num_points:
            raise ValueError(f"num_groups must be in [0, num_points={self.num_points}], got {self.num_groups}")
        if self.num_groups and self.group_size > self.num_points:
            raise ValueError(f"group_size={self.group_size} exceeds num_points={self.num_points}")
        if self.d_model % self.num_heads:
            raise ValueError(f"d_model={self.d_model} must be divisible by num_heads={self.num_heads}")
        if self.eval_inner_steps is None:
            self.eval_inner_steps = self.inner_steps
        if self.inner_steps < 0 or self.eval_inner_steps < 0:
            raise ValueError("inner_steps and eval_inner_steps must be >= 0")

    # -- LeRobot hooks ----------------------------------------------------------------------------------
    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(-self.history_length, 1))

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay,
                           grad_clip_norm=self.optimizer_grad_clip_norm)

    def get_scheduler_preset(self) -> None:
        return None

    @property
    def action_dim(self) -> int:
        return self.output_features[ACTION].shape[0]

    def validate_features(self) -> None:
        """The contract's three features with their shapes; errors name the feature and the shape expected."""
        env = self.input_features.get(OBS_ENV_STATE)
        expected_env = (2, self.num_points, 3)
        if env is None or env.type is not FeatureType.ENV:
            raise ValueError(f"SCOUT needs the input feature '{OBS_ENV_STATE}' (ENV) of shape {expected_env}; "
                             f"got input features {sorted(self.input_features)}")
        if tuple(env.shape) != expected_env:
            raise ValueError(f"'{OBS_ENV_STATE}' must have shape {expected_env} (scene, outcome) x num_points x xyz; "
                             f"got {tuple(env.shape)}")
        action = self.output_features.get(ACTION)
        if action is None or len(action.shape) != 1 or action.shape[0] not in (3, 6):
            shape = None if action is None else tuple(action.shape)
            raise ValueError(f"'{ACTION}' must have shape (3,) or (6,) (point, or point + direction); got {shape}")
        state = self.input_features.get(OBS_STATE)
        expected_state = (action.shape[0] + 1,)
        if state is None or tuple(state.shape) != expected_state:
            shape = None if state is None else tuple(state.shape)
            raise ValueError(f"'{OBS_STATE}' must have shape {expected_state} (previous action + outcome flag); "
                             f"got {shape}")

