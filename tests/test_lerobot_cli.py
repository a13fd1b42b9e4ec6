"""The real LeRobot CLIs and loader on a small synthetic dataset that the test writes itself (offline, CPU)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from safetensors.torch import load_file

from lerobot_scout.converters.lerobot_writer import write_dataset
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy
from lerobot_scout.synthetic import generate_episodes

from conftest import cli_path

NUM_POINTS = 96
HISTORY = 3
FPS = 4


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run a console script of this interpreter's environment (`args[0]`, e.g. "lerobot-train"); must succeed."""
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_LEROBOT_HOME": str(cwd / "hf_home"), "WANDB_MODE": "disabled"}
    result = subprocess.run([cli_path(args[0]), *args[1:]], cwd=cwd, env=env, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, f"{args[0]} failed:\n{result.stdout[-3000:]}\n{result.stderr[-6000:]}"
    return result


@pytest.fixture(scope="module")
def dataset_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("data") / "synthetic"
    write_dataset(generate_episodes(10, seed=0, num_points=NUM_POINTS, attempts=6), root, "local/synthetic",
                  NUM_POINTS, 3, fps=FPS, progress=False)
    return root


def test_stock_loader_yields_history_with_padding(dataset_root: Path) -> None:
    deltas = [i / FPS for i in range(-HISTORY, 1)]
    dataset = LeRobotDataset("local/synthetic", root=dataset_root,
                             delta_timestamps={"observation.environment_state": deltas, "observation.state": deltas})
    assert dataset.num_episodes == 10 and dataset.num_frames == 60
    first = dataset[0]  # first frame of episode 0: every earlier frame is padding
    assert first["observation.environment_state"].shape == (HISTORY + 1, 2, NUM_POINTS, 3)
    assert first["observation.environment_state_is_pad"].tolist() == [True, True, True, False]
    later = dataset[5]  # last frame of episode 0: a full history from the same episode
    assert later["observation.environment_state_is_pad"].tolist() == [False] * (HISTORY + 1)
    assert later["observation.state"][:, -1].tolist() == [1.0] * (HISTORY + 1)
    assert "hidden_param" in later and later["task"].startswith("pick up the bar")


def test_lerobot_train_then_from_pretrained(dataset_root: Path, tmp_path: Path) -> None:
    """No discovery flag: the `lerobot_policy_scout` distribution is found by LeRobot's plugin scan."""
    out = tmp_path / "train"
    run_cli(
        "lerobot-train", "--policy.type=scout", f"--policy.num_points={NUM_POINTS}", f"--policy.history_length={HISTORY}",
        "--policy.num_groups=16", "--policy.group_size=16", "--policy.device=cpu", "--policy.push_to_hub=false",
        "--dataset.repo_id=local/synthetic", f"--dataset.root={dataset_root}", "--steps=3", "--save_freq=3",
        "--log_freq=1", "--batch_size=4", "--num_workers=0", f"--output_dir={out}", cwd=tmp_path,
    )
    checkpoint = out / "checkpoints" / "last" / "pretrained_model"
    names = {p.name for p in checkpoint.iterdir()}
    assert {"config.json", "model.safetensors", "train_config.json", "policy_preprocessor.json",
            "policy_postprocessor.json"} <= names
    policy = ScoutPolicy.from_pretrained(checkpoint)
    assert policy.config.history_length == HISTORY and policy.config.num_points == NUM_POINTS
    # The loaded weights are the trained ones: every tensor lerobot-train saved, and nothing else, is in the model.
    trained = load_file(checkpoint / "model.safetensors")
    loaded = policy.state_dict()
    assert set(loaded) == set(trained)
    for name, value in trained.items():
        assert torch.equal(loaded[name], value), name
    # ... and training changed them: the policy head's residual projections q -> (dw, dmu) start at exactly zero.
    fresh = ScoutPolicy(policy.config).state_dict()
    zeroed = [name for name, value in fresh.items() if ".delta_" in name and not value.any()]
    assert zeroed and any(trained[name].any() for name in zeroed), "lerobot-train did not update the saved weights"
    episode = generate_episodes(1, seed=5, num_points=NUM_POINTS, attempts=3)[0]
    with torch.inference_mode():
        actions = torch.stack([
            policy.select_action({"observation.environment_state": torch.from_numpy(episode.environment_state[t])[None],
                                  "observation.state": torch.from_numpy(episode.state[t])[None]})
            for t in range(3)
        ])
    assert actions.shape == (3, 1, 3) and torch.isfinite(actions).all()


def test_lerobot_train_on_a_generated_mujoco_dataset(tmp_path: Path) -> None:
    """End to end on the real task data path: scout-generate's writer -> stock loader -> lerobot-train."""
    from lerobot_scout.converters.generate import generate_dataset

    root = generate_dataset("PickBar-v1", tmp_path / "pick_bar", num_episodes=3, attempts_per_episode=3, seed=0,
                            num_points=64, workers=1, progress=False)
    run_cli(
        "lerobot-train", "--policy.type=scout", "--policy.num_points=64", "--policy.history_length=2",
        "--policy.num_groups=8", "--policy.group_size=8", "--policy.device=cpu", "--policy.push_to_hub=false",
        "--dataset.repo_id=local/pick_bar", f"--dataset.root={root}", "--steps=2", "--save_freq=2", "--log_freq=1",
        "--batch_size=4", "--num_workers=0", f"--output_dir={tmp_path / 'train'}", cwd=tmp_path,
    )
    assert ScoutPolicy.from_pretrained(tmp_path / "train" / "checkpoints" / "last" / "pretrained_model").config.num_points == 64


def test_plugin_is_importable_without_its_dependencies_in_sys_argv() -> None:
    """What LeRobot's plugin scan does: import the distribution's name as a module."""
    code = "import importlib; importlib.import_module('lerobot_policy_scout'); " \
           "from lerobot.configs.policies import PreTrainedConfig; assert 'scout' in PreTrainedConfig.get_known_choices()"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)
