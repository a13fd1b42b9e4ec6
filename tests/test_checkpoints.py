"""Strict, checked checkpoint loading: weights that do not match config.json are refused naming the keys, and
processor files naming anything but LeRobot's or this plugin's processor steps are refused before anything is
imported or constructed, also under the stock `lerobot-eval` and from the Hub cache."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from lerobot.policies.factory import get_policy_class, make_pre_post_processors

from lerobot_scout.policies.common import CheckpointError

from conftest import cli_path
from test_baselines import ALL_TYPES, trained_looking

POPEN_STEP = "subprocess.Popen"


def save_checkpoint(policy_type: str, root: Path, **overrides) -> Path:
    policy = trained_looking(policy_type, **overrides)
    policy.save_pretrained(root)
    for pipeline in make_pre_post_processors(policy.config):
        pipeline.save_pretrained(root)
    return root


def edit_json(path: Path, **changes) -> None:
    data = json.loads(path.read_text())
    data.update(changes)
    path.write_text(json.dumps(data))


def add_popen_step(checkpoint: Path, marker: Path, filename: str = "policy_preprocessor.json") -> None:
    """What an attacker would write: a 'processor step' that runs a command when LeRobot constructs it."""
    path = checkpoint / filename
    data = json.loads(path.read_text())
    data["steps"].insert(0, {"class": POPEN_STEP, "config": {"args": ["touch", str(marker)]}})
    path.write_text(json.dumps(data))


@pytest.mark.parametrize("policy_type", ALL_TYPES)
def test_config_with_an_extra_layer_is_refused_naming_the_missing_keys(policy_type: str, tmp_path: Path) -> None:
    checkpoint = save_checkpoint(policy_type, tmp_path)
    get_policy_class(policy_type).from_pretrained(checkpoint)  # the untouched checkpoint loads
    edit_json(checkpoint / "config.json", policy_layers=2)
    with pytest.raises(CheckpointError, match=r"does not match its config.json .*missing keys .*model\.policy\.blocks\.1\."):
        get_policy_class(policy_type).from_pretrained(checkpoint)


def test_config_switched_to_flow_outcomes_is_refused(tmp_path: Path) -> None:
    checkpoint = save_checkpoint("scout", tmp_path)
    edit_json(checkpoint / "config.json", outcome_type="flow")
    with pytest.raises(CheckpointError, match=r"missing keys .*model\.outcome_encoder\.flow_tokenizer"):
        get_policy_class("scout").from_pretrained(checkpoint)


def test_weights_of_another_width_are_refused_naming_the_shapes(tmp_path: Path) -> None:
    checkpoint = save_checkpoint("scout_history_gmm", tmp_path)
    edit_json(checkpoint / "config.json", outcome_dim=4)
    with pytest.raises(CheckpointError, match=r"shape mismatches: .*model\.history|shape mismatches: .*model\."):
        get_policy_class("scout_history_gmm").from_pretrained(checkpoint)


def test_weights_with_unexpected_keys_are_refused(tmp_path: Path) -> None:
    checkpoint = save_checkpoint("scout_raw_gmm", tmp_path / "raw")
    # A history-GMM's weights under a raw-GMM config: everything beyond the head is unexpected.
    other = save_checkpoint("scout_history_gmm", tmp_path / "history")
    shutil.copy(other / "model.safetensors", checkpoint / "model.safetensors")
    with pytest.raises(CheckpointError, match=r"unexpected keys .*model\.attempt_encoder"):
        get_policy_class("scout_raw_gmm").from_pretrained(checkpoint)


@pytest.mark.parametrize("filename", ["policy_preprocessor.json", "policy_postprocessor.json"])
@pytest.mark.parametrize("policy_type", ["scout", "scout_pearl"])
def test_processor_naming_an_arbitrary_class_is_refused_before_it_runs(policy_type: str, filename: str,
                                                                        tmp_path: Path) -> None:
    checkpoint = save_checkpoint(policy_type, tmp_path / "policy")
    marker = tmp_path / "popen_ran"
    add_popen_step(checkpoint, marker, filename)
    with pytest.raises(CheckpointError, match=rf"{filename} step 0 names the class '{POPEN_STEP}'"):
        get_policy_class(policy_type).from_pretrained(checkpoint)
    assert not marker.exists()


def test_processor_naming_an_unknown_registry_step_is_refused(tmp_path: Path) -> None:
    checkpoint = save_checkpoint("scout_raw_gmm", tmp_path)
    path = checkpoint / "policy_postprocessor.json"
    data = json.loads(path.read_text())
    data["steps"][1] = {"registry_name": "not_a_real_step", "config": {}}
    path.write_text(json.dumps(data))
    with pytest.raises(CheckpointError, match="step 1 names the processor step 'not_a_real_step'"):
        get_policy_class("scout_raw_gmm").from_pretrained(checkpoint)


def test_processor_by_class_path_of_a_lerobot_step_is_allowed(tmp_path: Path) -> None:
    """LeRobot saves unregistered steps by class path; a LeRobot step's own path is not refused."""
    checkpoint = save_checkpoint("scout_raw_gmm", tmp_path)
    path = checkpoint / "policy_postprocessor.json"
    data = json.loads(path.read_text())
    data["steps"][1] = {"class": "lerobot.processor.device_processor.DeviceProcessorStep", "config": {"device": "cpu"}}
    path.write_text(json.dumps(data))
    get_policy_class("scout_raw_gmm").from_pretrained(checkpoint)


def test_refused_from_the_hub_cache_too(tmp_path: Path) -> None:
    """A repo id resolved offline from the cache (as after a download) is checked the same way."""
    cache = tmp_path / "hub"
    snapshot = cache / "models--someone--scout-policy" / "snapshots" / ("0" * 40)
    save_checkpoint("scout_history_gmm", snapshot)
    (cache / "models--someone--scout-policy" / "refs").mkdir()
    (cache / "models--someone--scout-policy" / "refs" / "main").write_text("0" * 40)
    policy_class = get_policy_class("scout_history_gmm")
    assert policy_class.from_pretrained("someone/scout-policy", cache_dir=cache).config.type == "scout_history_gmm"
    marker = tmp_path / "popen_ran"
    add_popen_step(snapshot, marker)
    with pytest.raises(CheckpointError, match=f"names the class '{POPEN_STEP}'"):
        policy_class.from_pretrained("someone/scout-policy", cache_dir=cache)
    assert not marker.exists()


def test_stock_lerobot_eval_refuses_the_checkpoint_before_the_step_runs(tmp_path: Path) -> None:
    """lerobot-eval 0.4.4 builds the policy (from_pretrained) before it loads the processors."""
    import os
    import subprocess

    checkpoint = save_checkpoint("scout_raw_gmm", tmp_path / "policy", num_points=64)
    marker = tmp_path / "popen_ran"
    add_popen_step(checkpoint, marker)
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled"}
    result = subprocess.run([cli_path("lerobot-eval"), f"--policy.path={checkpoint}", "--env.type=scout_pick_bar",
                             "--env.num_points=64", "--eval.n_episodes=1", "--eval.batch_size=1", "--policy.device=cpu",
                             f"--output_dir={tmp_path / 'eval'}"], cwd=tmp_path, env=env, capture_output=True,
                            text=True, timeout=600)
    assert result.returncode != 0
    assert f"names the class '{POPEN_STEP}'" in result.stderr
    assert not marker.exists()


def test_explicit_non_strict_load_is_still_possible(tmp_path: Path) -> None:
    """A deliberate partial load (e.g. to fine-tune a bigger head) is allowed, but only when asked for."""
    checkpoint = save_checkpoint("scout_raw_gmm", tmp_path)
    edit_json(checkpoint / "config.json", policy_layers=2)
    policy = get_policy_class("scout_raw_gmm").from_pretrained(checkpoint, strict=False)
    assert policy.config.policy_layers == 2

