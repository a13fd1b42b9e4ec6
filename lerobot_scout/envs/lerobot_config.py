"""LeRobot `EnvConfig` types for the SCOUT tasks: `--env.type=scout_pick_bar`, ... (one per entry of `TASKS`).

Imported by `lerobot_scout.envs` only when LeRobot is installed. The features follow
docs/interaction_contract.md: `environment_state` (ENV, (2, N, 3)), `agent_pos` (STATE, (A + 1,)) and `action`
(ACTION, (A,)), with N = `num_points`, which is also forwarded to the env so that both always agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass
from typing import ClassVar

from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

from . import NAMESPACE, TASKS

# Action dimension per env type: a 3-D point, except the door's suction point + direction.
_ACTION_DIMS = {"scout_ambiguous_door": 6}


def contract_env_features(action_dim: int, num_points: int) -> tuple[dict[str, PolicyFeature], dict[str, str]]:
    """The env features of docs/interaction_contract.md and their LeRobot keys, for any env that speaks it
    (the simulated tasks and the robot env)."""
    features = {
        ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(action_dim,)),
        "agent_pos": PolicyFeature(type=FeatureType.STATE, shape=(action_dim + 1,)),
        "environment_state": PolicyFeature(type=FeatureType.ENV, shape=(2, num_points, 3)),
    }
    return features, {ACTION: ACTION, "agent_pos": OBS_STATE, "environment_state": OBS_ENV_STATE}


class ScoutGymEnvIds:
    """What `make_env` needs to find a SCOUT env: this package and the gym id `lerobot_scout/<task>`; shared by
    the simulated tasks' configs and the robot env config."""

    task: str | None

    @property
    def package_name(self) -> str:
        return "lerobot_scout"

    @property
    def gym_id(self) -> str:
        return f"{NAMESPACE}/{self.task}"


@dataclass
class ScoutEnvConfig(ScoutGymEnvIds, EnvConfig):
    """Shared by every SCOUT task; the registered subclasses only fix `task` and `action_dim`."""

    action_dim: ClassVar[int] = 3
    task: str | None = None
    fps: int = 4  # one attempt per step; also the rate of the eval videos
    num_points: int = 1200
    point_noise_std_m: float | None = None  # None: the task's own default (Pick Bar 0.002 m, the others 0)
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Derived from num_points / action_dim, so a CLI override of num_points keeps them consistent.
        self.features, self.features_map = contract_env_features(self.action_dim, self.num_points)

    @property
    def gym_kwargs(self) -> dict:
        kwargs = {"num_points": self.num_points}
        if self.point_noise_std_m is not None:
            kwargs["point_noise_std_m"] = self.point_noise_std_m
        return kwargs


def _register(gym_task: str, env_type: str) -> type[ScoutEnvConfig]:
    """Define and register the config of one task (a module-level class, so that it pickles)."""
    class_name = "".join(part.capitalize() for part in env_type.split("_")) + "EnvConfig"
    config_class = make_dataclass(
        class_name,
        [("task", str | None, field(default=gym_task))],
        bases=(ScoutEnvConfig,),
        namespace={"action_dim": _ACTION_DIMS.get(env_type, 3), "__module__": __name__},
    )
    return EnvConfig.register_subclass(env_type)(config_class)


ENV_CONFIGS: dict[str, type[ScoutEnvConfig]] = {
    env_type: _register(gym_task, env_type) for gym_task, (_, env_type) in TASKS.items()
}
globals().update({config_class.__name__: config_class for config_class in ENV_CONFIGS.values()})
