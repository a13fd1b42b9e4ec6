"""`scout-record`: attempts on the `scout_franka` robot -> a recording in the rollout format (and a LeRobotDataset).

Loop: action source (a grid of points along the observed bar, or a policy checkpoint; optionally confirmed on the
keyboard before each attempt) -> `ScoutFranka.send_action` (one whole attempt) -> one frame per attempt in the rollout
format, with the *executed* action as the frame's `action` (in simulation the dataset's action is the expert label;
a real recording can only store what was executed, see docs/interaction_contract.md). Each finished episode is
written at once, so an interrupted session keeps the episodes before it. `--dataset_root` also writes the
recording as a LeRobotDataset through the same writer as `scout-convert`.

    scout-record --robot.backend=sim --robot.num_points=512 --hidden_params_m="[-0.12,0.0,0.1]" \
        --actions=grid --output_dir=rec
    scout-record --robot.backend=hardware --robot.extrinsics_path=extrinsics.json --hidden_params_m="[0.08]" \
        --actions=policy --policy_path=CKPT --confirm=true --output_dir=rec_real
"""

from __future__ import annotations

import logging
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import draccus
import numpy as np

from lerobot_scout.converters.rollout_format import Episode, RolloutFormatError
from lerobot_scout.envs.base import attempt_reward
from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.primitives import ActionRefused, forward_normal, principal_axis
from lerobot_scout.robots.scout_franka.replay import save_recorded_episode, write_metadata
from lerobot_scout.robots.scout_franka.scout_franka import ScoutFranka

logger = logging.getLogger(__name__)

ACTION_SOURCES = ("grid", "policy")
TASK_DESCRIPTIONS = {"pick_bar": "pick up the bar level", "push_bar": "push the bar without turning it",
                     "door": "open the door"}
MIN_ATTEMPTS = 2  # the rollout format needs two frames per episode


@dataclass
class RecordConfig:
    robot: ScoutFrankaConfig = field(default_factory=ScoutFrankaConfig)
    output_dir: Path | None = None  # the recording folder (must not exist)
    hidden_params_m: list[float] = field(default_factory=list)  # one per episode: the CoM offset (sim: set; real: measured)
    actions: str = "grid"
    confirm: bool = False  # ask on the keyboard before every attempt
    max_attempts: int = 10  # policy actions: attempts per episode (stops at the first success after MIN_ATTEMPTS)
    grid_spacing_m: float = 0.02
    grid_margin_m: float = 0.02  # grid points stay this far inside the bar's visible ends
    policy_path: Path | None = None
    seed: int = 0
    fps: int = 4
    dataset_root: Path | None = None  # also write a LeRobotDataset here
    repo_id: str | None = None

    def __post_init__(self) -> None:
        if self.actions not in ACTION_SOURCES:
            raise ValueError(f"'actions': expected one of {list(ACTION_SOURCES)}, got {self.actions!r}")
        if self.output_dir is None:
            raise ValueError("'output_dir': the recording folder is required")
        if not self.hidden_params_m:
            raise ValueError("'hidden_params_m': give one hidden value per episode (the measured CoM offset in m)")
        if self.actions == "policy" and self.policy_path is None:
            raise ValueError("'policy_path': --actions=policy needs a checkpoint")
        if self.actions == "grid" and self.robot.task == "door":
            raise ValueError("'actions': the grid of points along a bar is for 'pick_bar' and 'push_bar'")
        if self.grid_spacing_m <= 0:
            raise ValueError(f"'grid_spacing_m': expected > 0 m, got {self.grid_spacing_m}")
        if self.max_attempts < MIN_ATTEMPTS:
            raise ValueError(f"'max_attempts': expected >= {MIN_ATTEMPTS}, got {self.max_attempts}")


def bar_grid_actions(scene_points: np.ndarray, task: str, spacing_m: float, margin_m: float,
                     table_height_m: float = 0.0) -> np.ndarray:
    """Points every `spacing_m` along the observed bar's axis, at half its visible height; for Push Bar on its
    back face (against the forward normal), for Pick Bar on the axis."""
    points = np.asarray(scene_points, dtype=np.float64)
    axis = np.append(principal_axis(points[:, :2]), 0.0)
    along = (points - points.mean(axis=0)) @ axis
    middle = points.mean(axis=0) + 0.5 * (along.max() + along.min()) * axis
    half_length = 0.5 * (along.max() - along.min())
    offsets = np.arange(-half_length + margin_m, half_length - margin_m + 1e-9, spacing_m)
    if len(offsets) == 0:
        raise ValueError(f"the observed bar ({2 * half_length:.3f} m) is shorter than twice grid_margin_m")
    top = np.percentile(points[:, 2], 95)
    middle[2] = table_height_m + 0.5 * (top - table_height_m)
    if task == "push_bar":
        normal = forward_normal(points)
        across = (points - middle) @ normal
        middle = middle + np.percentile(across, 5) * normal  # the back face
    return (middle + offsets[:, None] * axis).astype(np.float32)


class PolicyActions:
    """A LeRobot checkpoint choosing the attempts (its processors and `select_action`, as `lerobot-eval` does)."""

    def __init__(self, checkpoint: Path, num_points: int) -> None:
        from lerobot_scout.benchmark.agents import checkpoint_summary, load_policy_agent

        self.agent = load_policy_agent(checkpoint, checkpoint_summary(checkpoint)["type"], num_points)

    def reset(self) -> None:
        self.agent.policy.reset()

    def __call__(self, environment_state: np.ndarray, state: np.ndarray) -> np.ndarray:
        import torch
        from lerobot.envs.utils import preprocess_observation

        batch = preprocess_observation({"environment_state": environment_state[None], "agent_pos": state[None]})
        batch["task"] = [""]
        with torch.inference_mode():
            action = self.agent.policy.select_action(self.agent.preprocessor(batch))
        return self.agent.postprocessor(action).to("cpu").numpy()[0]


def confirm_action(action: np.ndarray, names: list[str]) -> np.ndarray | None:
    """Ask before an attempt: Enter runs it, numbers replace it, 's' skips it (None), 'q' stops the session."""
    while True:
        answer = input(f"attempt {dict(zip(names, np.round(action, 4).tolist()))}? "
                       "[Enter: run, s: skip, q: quit, or type new values] ").strip()
        if answer == "":
            return action
        if answer == "s":
            return None
        if answer == "q":
            raise KeyboardInterrupt
        try:
            values = np.array([float(v) for v in answer.replace(",", " ").split()], dtype=np.float32)
        except ValueError:
            values = np.zeros(0)
        if values.shape == action.shape:
            return values
        print(f"expected {len(names)} numbers ({', '.join(names)})")


def record_episode(robot: ScoutFranka, config: RecordConfig, index: int, hidden_param: float | None, seed: int,
                   policy: PolicyActions | None) -> tuple[Episode, np.ndarray, np.ndarray]:
    """Episode `index` (a replay robot serves recorded episode `index`; sim and hardware set up `hidden_param`)."""
    robot.start_episode(episode_index=index, hidden_param=hidden_param, seed=seed)
    if policy is not None:
        policy.reset()
    frames: list[tuple[np.ndarray, np.ndarray, np.ndarray, bool, float]] = []
    observation = robot.get_observation()
    planned = None
    if config.actions == "grid":
        planned = list(bar_grid_actions(observation["environment_state"][0], robot.config.task,
                                        config.grid_spacing_m, config.grid_margin_m))
    while True:
        environment_state = observation["environment_state"]
        state = np.array([observation[name] for name in robot.state_names], dtype=np.float32)
        if planned is not None:
            if not planned:
                break
            action = planned.pop(0)
        else:
            if len(frames) >= config.max_attempts or (len(frames) >= MIN_ATTEMPTS and frames[-1][3]):
                break
            action = policy(environment_state, state)
        if config.confirm:
            action = confirm_action(np.asarray(action, dtype=np.float32), robot.action_names)
            if action is None:
                continue
        executed = robot.send_action(dict(zip(robot.action_names, np.asarray(action, dtype=float).tolist())))
        result = robot.last_result
        frames.append((environment_state, state, np.array(list(executed.values()), np.float32),
                       bool(result.is_success), float(result.hidden_param)))
        logger.info("attempt %d: %s -> %s", len(frames), executed, "success" if result.is_success else "failure")
        observation = robot.get_observation()
    if len(frames) < MIN_ATTEMPTS:
        raise ValueError(f"an episode needs at least {MIN_ATTEMPTS} attempts, recorded {len(frames)}")
    environment_states, states, actions, successes, hidden = (np.array(column) for column in zip(*frames))
    episode = Episode(environment_state=environment_states.astype(np.float32), state=states.astype(np.float32),
                      action=actions.astype(np.float32),
                      reward=np.array([attempt_reward(s) for s in successes], np.float32),
                      success=successes.astype(bool), hidden_param=hidden.astype(np.float32),
                      task=TASK_DESCRIPTIONS[robot.config.task])
    final_state = np.array([observation[name] for name in robot.state_names], dtype=np.float32)
    return episode, observation["environment_state"], final_state


def record(config: RecordConfig) -> Path:
    """Record one episode per hidden value into `config.output_dir`; returns it."""
    root = Path(config.output_dir)
    if root.exists():
        raise FileExistsError(f"'output_dir': {root} already exists; choose a new folder")
    if config.dataset_root is not None and Path(config.dataset_root).exists():
        raise FileExistsError(f"'dataset_root': {config.dataset_root} already exists; choose a new folder")
    policy = PolicyActions(config.policy_path, config.robot.num_points) if config.actions == "policy" else None
    robot = ScoutFranka(config.robot)
    root.mkdir(parents=True)
    recorded = 0
    robot.connect()
    try:
        for index, hidden_param in enumerate(config.hidden_params_m):
            episode, final_environment_state, final_state = record_episode(
                robot, config, index, hidden_param, config.seed + index, policy)
            save_recorded_episode(root, index, episode, final_environment_state, final_state)
            recorded += 1
            print(f"episode {index}: hidden value {hidden_param} m, {episode.length} attempts, "
                  f"{int(episode.success.sum())} successful", flush=True)
    finally:
        robot.disconnect()
        write_metadata(root, config.robot.task, config.robot.action_dim, config.robot.num_points,
                       config.robot.backend, config.fps, recorded)
    if config.dataset_root is not None:
        from lerobot_scout.converters.convert import convert

        convert(root / "episodes", Path(config.dataset_root), config.repo_id, fps=config.fps, progress=False)
    return root


def main() -> None:
    logging.basicConfig(level=logging.WARNING)
    try:
        try:
            config = draccus.parse(RecordConfig)
        except draccus.utils.ParsingError as error:  # a config's own check (e.g. __post_init__) failed
            raise error.__cause__ if isinstance(error.__cause__, ValueError) else error
        root = record(config)
    except (ValueError, FileExistsError, FileNotFoundError, ImportError, ActionRefused, RolloutFormatError) as error:
        print(f"scout-record: error: {error}", file=sys.stderr)
        sys.exit(2)
    print(f"wrote the recording to {root}")


if __name__ == "__main__":
    main()
