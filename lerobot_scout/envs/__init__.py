"""MuJoCo tasks with hidden dynamics, one attempt per env step (see docs/interaction_contract.md).

Importing this module registers the gymnasium ids `lerobot_scout/<Task>-v0`; it needs no LeRobot. The
LeRobot `EnvConfig` types (`--env.type=scout_pick_bar`, ...) are registered by `lerobot_config` when LeRobot
is importable.
"""

from gymnasium.envs.registration import register, registry

NAMESPACE = "lerobot_scout"
MAX_ATTEMPTS = 20

# gym id suffix -> (module:class, LeRobot env type)
TASKS: dict[str, tuple[str, str]] = {
    "PickBar-v0": ("lerobot_scout.envs.pick_bar:PickBarEnv", "scout_pick_bar"),
    "PushBar-v0": ("lerobot_scout.envs.push_bar:PushBarEnv", "scout_push_bar"),
    "SlideBrick-v0": ("lerobot_scout.envs.slide_brick:SlideBrickEnv", "scout_slide_brick"),
    "OpenBox-v0": ("lerobot_scout.envs.open_box:OpenBoxEnv", "scout_open_box"),
    "TurnFaucet-v0": ("lerobot_scout.envs.turn_faucet:TurnFaucetEnv", "scout_turn_faucet"),
    "AmbiguousDoor-v0": ("lerobot_scout.envs.ambiguous_door:AmbiguousDoorEnv", "scout_ambiguous_door"),
}

for _task, (_entry_point, _) in TASKS.items():
    _id = f"{NAMESPACE}/{_task}"
    if _id not in registry:
        register(id=_id, entry_point=_entry_point, max_episode_steps=MAX_ATTEMPTS)

try:
    import lerobot  # noqa: F401  (optional: only needed for `--env.type=scout_*`)
except ImportError:
    pass
else:
    from . import lerobot_config  # noqa: F401  (registers the LeRobot EnvConfig types)
