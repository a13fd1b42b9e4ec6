"""MuJoCo tasks with hidden dynamics, one attempt per env step (see docs/interaction_contract.md).

Importing this module registers the gymnasium ids `lerobot_scout/<Task>-v<N>` of `TASKS`; it needs no LeRobot.
The LeRobot `EnvConfig` types (`--env.type=scout_pick_bar`, ...) are registered by `lerobot_config` when LeRobot
is importable; a type always makes the current version of its task.

Versions: a task whose dynamics or success rule change gets a new version and the old id is dropped (the old
physics is gone, so the old id would lie). v1 of the five ISE tasks (issue 8): success judged only with the
part at rest, hidden value only in `info["privileged"]`; Open Box / Turn Faucet with a force-guarded finger
(no blind solution); Slide Brick with every action coordinate used and bounds covering every friction; Pick
Bar with HAVE's 0.4-1.0 m bars, a camera that sees all of them and 2 mm point noise by default. See docs/tasks.md.
"""

from gymnasium.envs.registration import register, registry

NAMESPACE = "lerobot_scout"
MAX_ATTEMPTS = 20

# gym id suffix -> (module:class, LeRobot env type)
TASKS: dict[str, tuple[str, str]] = {
    "PickBar-v1": ("lerobot_scout.envs.pick_bar:PickBarEnv", "scout_pick_bar"),
    "PushBar-v1": ("lerobot_scout.envs.push_bar:PushBarEnv", "scout_push_bar"),
    "SlideBrick-v1": ("lerobot_scout.envs.slide_brick:SlideBrickEnv", "scout_slide_brick"),
    "OpenBox-v1": ("lerobot_scout.envs.open_box:OpenBoxEnv", "scout_open_box"),
    "TurnFaucet-v1": ("lerobot_scout.envs.turn_faucet:TurnFaucetEnv", "scout_turn_faucet"),
    "AmbiguousDoor-v1": ("lerobot_scout.envs.ambiguous_door:AmbiguousDoorEnv", "scout_ambiguous_door"),
}


def task_outcome_type(task: str) -> str:
    """"cloud" or "flow": what a `TASKS` task's outcome slot (`environment_state[1]`) holds (its class's
    `outcome_type`)."""
    from gymnasium.envs.registration import load_env_creator

    return load_env_creator(TASKS[task][0]).outcome_type


def segment_tasks() -> list[str]:
    """The `TASKS` whose env draws its hidden value by OOD segment (`supports_hidden_segments`: Pick Bar, Push Bar,
    Slide Brick)."""
    from gymnasium.envs.registration import load_env_creator

    return [task for task, (entry_point, _) in TASKS.items() if load_env_creator(entry_point).supports_hidden_segments]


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
