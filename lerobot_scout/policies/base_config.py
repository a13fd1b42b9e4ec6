"""What every policy type of this plugin shares in its config: the contract's features, the sizes of the
point-cloud GMM head and tokeniser, the presets, the history window and validated float fields.

SCOUT (`configuration_scout.py`) and the baselines (`raw_gmm/`, `history_gmm/`, `pearl/`) subclass
`AttemptPolicyConfig`, so the same preset gives every method the same head, tokeniser and history window, and a
comparison between them is fair by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import FeatureType, NormalizationMode
from lerobot.optim.optimizers import AdamWConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

from lerobot_scout.core.model import OUTCOME_TYPES

# Sizes that a preset fills in when they are left unset (each config fills only the fields it has).
# `paper` is Appendix A (one token per point); `cpu` groups the points into a few dozen local tokens so that a
# 2-core machine trains in minutes.
PRESETS: dict[str, dict[str, int]] = {
    "cpu": dict(d_model=64, num_heads=4, num_groups=32, policy_layers=2, dynamics_layers=2,
                encoder_layers=1, belief_dim=32, outcome_dim=32, latent_dim=32, history_length=8, inner_steps=3),
    "paper": dict(d_model=128, num_heads=4, num_groups=0, group_size=32, policy_layers=4, dynamics_layers=4,
                  encoder_layers=2, belief_dim=64, outcome_dim=64, latent_dim=64, history_length=8, inner_steps=3),
}
ACTION_SELECTIONS = ("sample", "argmax")
# `group_size` left unset: twice the points per group, at least this. Groups of k nearest neighbours around
# farthest-point centres overlap, so G x k = N leaves points out: at N = 1200, 32 groups of 32 missed 22-27 % of
# the points of every task, 32 of 75 (2N/G) miss 0.1-1.5 % (issue 13, point 4; measured on 4 scenes per task).
MIN_GROUP_SIZE = 32
# K per task when `num_components` is left unset (the paper, Appendix A.2): 2 for the binary ISE tasks, else 4.
# Looked up by the task name of the dataset's `meta/info.json["scout_env_id"]`, version left out.
BINARY_TASK_NUM_COMPONENTS = {"OpenBox": 2, "TurnFaucet": 2}
DEFAULT_NUM_COMPONENTS = 4

# Range of every float field: (lowest, lowest allowed?, highest). A field missing here only has to be finite.
# The upper bounds are "sane", not tight: they catch a typo (1e30) without limiting a real experiment.
FLOAT_RANGES: dict[str, tuple[float, bool, float]] = {
    "coordinate_scale_per_m": (0.0, False, 1e4),
    "gmm_position_std_m": (0.0, False, 10.0),
    "gmm_direction_std": (0.0, False, 10.0),
    "inner_lr": (0.0, False, 1e3),
    "dynamics_loss_weight": (0.0, True, 1e6),
    "reconstruction_weight": (0.0, True, 1e6),
    "kl_weight": (0.0, True, 1e6),
    "history_dropout": (0.0, True, 1.0),
    "optimizer_lr": (0.0, False, 10.0),
    "optimizer_weight_decay": (0.0, True, 10.0),
    "optimizer_grad_clip_norm": (0.0, False, 1e9),
}
POSITIVE_INTS = ("num_points", "history_length", "inference_history_length", "d_model", "num_heads", "ff_mult",
                 "policy_layers", "dynamics_layers", "encoder_layers", "belief_dim", "outcome_dim", "latent_dim",
                 "num_components", "group_size")


def dataset_task_name(info: dict | None) -> str:
    """The task of a dataset's `meta/info.json` ("scout_env_id", e.g. "lerobot_scout/OpenBox-v1" -> "OpenBox");
    "" when it records none."""
    return str((info or {}).get("scout_env_id", "")).rsplit("/", 1)[-1].rsplit("-v", 1)[0]


def check_float_field(name: str, value: object) -> None:
    """Refuse a non-finite or out-of-range float field, naming it, its range and the value given."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if name in FLOAT_RANGES:
        low, inclusive, high = FLOAT_RANGES[name]
        too_low = value < low if inclusive else value <= low
        if too_low or value > high:
            bracket = "[" if inclusive else "("
            raise ValueError(f"{name} must be in {bracket}{low:g}, {high:g}], got {value!r}")


@dataclass
class AttemptPolicyConfig(PreTrainedConfig):
    """Shared fields (not registered: each policy type registers its own subclass).

    Observations follow docs/interaction_contract.md: `observation.environment_state` (2, N, 3) holds the
    current scene and the outcome of the previous attempt, `observation.state` (A+1,) the previous executed
    action and an outcome flag. `action` (A,) is the expert action, A = 3 (point) or 6 (point + direction).

    Args:
        preset: "cpu" or "paper"; fills every size left as None.
        num_points: N, points per cloud; inputs with another count are rejected.
        history_length: attempts of history per training sample (frames t-H..t via `observation_delta_indices`).
        inference_history_length: attempts kept per env by `select_action` (oldest dropped beyond); None: the
            trained `history_length`, so the inner loop never sees more attempts than it was meta-trained on
            (beyond that window a belief drifted by 1e-3 to 1e-2 from the trained computation; issue 13).
        d_model, num_heads, ff_mult: transformer width, heads, feed-forward expansion.
        num_groups, group_size: points are grouped into `num_groups` tokens of `group_size` neighbours;
            0 groups = one token per point (the paper's architecture). group_size None: max(32, 2N/G), so
            (almost) every point is in some token.
        policy_layers: blocks in the GMM head.
        coordinate_scale_per_m: metres -> network units (a fixed unit change, not a per-point normalisation:
            tabletop scenes span tenths of a metre, which would leave the embeddings dominated by biases).
        num_components: K mixture components per token; None: from the dataset's task, 2 for the binary tasks
            (Open Box, Turn Faucet), 4 otherwise (Appendix A.2), see `resolve_dataset_defaults`.
        gmm_position_std_m, gmm_direction_std: the fixed standard deviations of the mixture components.
        action_selection: "sample" a component by weight, or "argmax" the heaviest one; the action is the
            component's mean. Sampling uses torch's global RNG, which `lerobot-eval` seeds. None: "sample"
            (SCOUT: "argmax" on the binary tasks, see `ScoutConfig.resolve_dataset_defaults`).
        outcome_type: "cloud" (post-action point cloud) or "flow" (per-point flow of the previous scene, door);
            None: what the dataset records (`meta/info.json["scout_outcome_type"]`), "cloud" without a dataset.
            A value that contradicts the dataset is refused.
        optimizer_lr, optimizer_weight_decay, optimizer_grad_clip_norm: the AdamW preset.
    """

    preset: str = "cpu"
    num_points: int = 1200
    history_length: int | None = None
    inference_history_length: int | None = None

    d_model: int | None = None
    num_heads: int | None = None
    ff_mult: int = 2
    num_groups: int | None = None
    group_size: int | None = None
    policy_layers: int | None = None

    coordinate_scale_per_m: float = 10.0

    num_components: int | None = None
    gmm_position_std_m: float = 0.02
    gmm_direction_std: float = 0.25
    action_selection: str | None = None
    outcome_type: str | None = None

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
            if hasattr(self, name) and getattr(self, name) is None:
                setattr(self, name, value)
        if self.group_size is None and self.num_groups:
            self.group_size = min(self.num_points, max(MIN_GROUP_SIZE, math.ceil(2 * self.num_points / self.num_groups)))
        elif self.group_size is None:
            self.group_size = MIN_GROUP_SIZE  # unused with one token per point
        if self.action_selection is not None and self.action_selection not in ACTION_SELECTIONS:
            raise ValueError(f"action_selection must be one of {ACTION_SELECTIONS}, got {self.action_selection!r}")
        if self.inference_history_length is None:
            self.inference_history_length = self.history_length
        if self.outcome_type is not None and self.outcome_type not in OUTCOME_TYPES:
            raise ValueError(f"outcome_type must be one of {OUTCOME_TYPES}, got {self.outcome_type!r}")
        for name in POSITIVE_INTS:
            if getattr(self, name, None) is not None and getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.num_groups < 0 or self.num_groups > self.num_points:
            raise ValueError(f"num_groups must be in [0, num_points={self.num_points}], got {self.num_groups}")
        if self.num_groups and self.group_size > self.num_points:
            raise ValueError(f"group_size={self.group_size} exceeds num_points={self.num_points}")
        if self.d_model % self.num_heads:
            raise ValueError(f"d_model={self.d_model} must be divisible by num_heads={self.num_heads}")
        for f in fields(self):
            if f.type in ("float", float) or (f.type == "float | None" and getattr(self, f.name) is not None):
                check_float_field(f.name, getattr(self, f.name))

    def resolve_dataset_defaults(self, info: dict | None) -> None:
        """Fill the fields left as None that the training data decides, from its `meta/info.json` (`info`; None
        when there is no dataset, e.g. a config built in code): `outcome_type` from "scout_outcome_type",
        `num_components` from the task of "scout_env_id". An `outcome_type` that contradicts the dataset is
        refused, naming both: the door's flows read as clouds would train silently on the wrong input."""
        info = info or {}
        recorded = info.get("scout_outcome_type")
        if recorded is not None and recorded not in OUTCOME_TYPES:
            raise ValueError(f"the dataset's meta/info.json 'scout_outcome_type' must be one of {OUTCOME_TYPES}, "
                             f"got {recorded!r}")
        if self.outcome_type is None:
            self.outcome_type = recorded or "cloud"
        elif recorded is not None and recorded != self.outcome_type:
            raise ValueError(f"outcome_type={self.outcome_type!r} contradicts the dataset, whose meta/info.json "
                             f"records scout_outcome_type={recorded!r}; leave --policy.outcome_type unset to "
                             f"take the dataset's")
        if self.num_components is None:
            self.num_components = BINARY_TASK_NUM_COMPONENTS.get(dataset_task_name(info), DEFAULT_NUM_COMPONENTS)
        if self.action_selection is None:
            self.action_selection = "sample"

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
            raise ValueError(f"{self.type} needs the input feature '{OBS_ENV_STATE}' (ENV) of shape {expected_env}; "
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
