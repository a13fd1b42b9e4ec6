"""The LeRobot adapter: select_action under inference mode, buffers, reset isolation, bad inputs, checkpoints."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from huggingface_hub import ModelCard
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.act.configuration_act import ACTConfig
from lerobot.policies.factory import get_policy_class, make_pre_post_processors

from lerobot_scout.policies.scout.configuration_scout import ScoutConfig
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy

from conftest import SMALL_POINTS, contract_features, episode_frames, small_config, synthetic_batch


def trained_looking_policy(seed: int = 0, **overrides) -> ScoutPolicy:
    """A policy whose q paths are non-zero, so that adaptation changes the actions."""
    torch.manual_seed(seed)
    policy = ScoutPolicy(small_config(**{"action_selection": "argmax", "inner_lr": 0.5, **overrides}))
    g = torch.Generator().manual_seed(seed + 1)
    with torch.no_grad():
        for p in policy.model.policy.parameters():
            if torch.count_nonzero(p) == 0:
                p.copy_(0.3 * torch.randn(p.shape, generator=g))
    return policy.eval()


def run_episode(policy: ScoutPolicy, frames: list[dict]) -> torch.Tensor:
    with torch.inference_mode():
        return torch.stack([policy.select_action(f) for f in frames])


def actions_without_history(policy: ScoutPolicy, frames: list[dict]) -> torch.Tensor:
    """Each frame acted on from an empty buffer (reset before every frame): the q0 action of every scene."""
    actions = []
    for frame in frames:
        policy.reset()
        actions.append(run_episode(policy, [frame])[0])
    policy.reset()
    return torch.stack(actions)


def test_registered_with_lerobot() -> None:
    assert "scout" in PreTrainedConfig.get_known_choices()
    assert get_policy_class("scout") is ScoutPolicy


def test_forward_returns_loss_and_logs() -> None:
    policy = ScoutPolicy(small_config())
    loss, logs = policy.forward(synthetic_batch(4, 4))
    assert loss.ndim == 0 and torch.isfinite(loss)
    assert {"nll", "nll_initial_belief", "inner_loss_start", "inner_loss_end", "history_attempts"} <= set(logs)
    assert logs["history_attempts"] == 4.0  # frames 0..4 of an episode: 4 attempts, all valid
    loss.backward()


def test_padding_masks_remove_attempts() -> None:
    """Padded frames (before the episode start) must not reach the loss: replacing them changes nothing."""
    torch.manual_seed(0)
    policy = ScoutPolicy(small_config(inner_lr=0.5))
    batch = synthetic_batch(2, 4)
    garbage = synthetic_batch(2, 4, seed=9)
    swapped = {k: v.clone() for k, v in batch.items()}
    for key in ("observation.environment_state", "observation.state"):
        swapped[key][:, :2] = garbage[key][:, :2]  # frames 0 and 1 come from other episodes
    unpadded_loss, _ = policy.forward(batch)
    swapped_unpadded_loss, _ = policy.forward(swapped)
    assert not torch.allclose(unpadded_loss, swapped_unpadded_loss)  # unpadded, frames 0 and 1 do matter
    pad = torch.tensor([[True, True, False, False, False]] * 2)
    for key in ("observation.environment_state_is_pad", "observation.state_is_pad"):
        batch[key] = swapped[key] = pad
    padded_loss, logs = policy.forward(batch)
    swapped_padded_loss, _ = policy.forward(swapped)
    assert logs["history_attempts"] == 2.0  # attempts 2->3 and 3->4 remain
    torch.testing.assert_close(padded_loss, swapped_padded_loss, rtol=1e-6, atol=1e-6)
    assert not torch.allclose(padded_loss, unpadded_loss)


@pytest.mark.parametrize("mode", ["inference_mode", "no_grad"])
def test_select_action_inside_inference_contexts(mode: str) -> None:
    policy = trained_looking_policy()
    context = torch.inference_mode() if mode == "inference_mode" else torch.no_grad()
    with context:
        actions = [policy.select_action(f) for f in episode_frames(0, attempts=4, num_envs=2)]
    actions = torch.stack(actions)
    assert actions.shape == (4, 2, 3) and torch.isfinite(actions).all()
    # Adaptation moved the action: the same frames acted on from q0 (no history) give other actions from the
    # second frame on, and the same ones at the first frame (nothing observed yet).
    unadapted = actions_without_history(policy, episode_frames(0, attempts=4, num_envs=2))
    assert torch.equal(actions[0], unadapted[0])
    for t in range(1, 4):
        assert not torch.allclose(actions[t], unadapted[t], atol=1e-4), f"frame {t}: adaptation changed nothing"


def test_adaptation_can_be_switched_off() -> None:
    """adapt_belief=False (the no-adaptation ablation) acts from q0 at every frame, whatever the history."""
    frames = episode_frames(0, attempts=4)
    adapting = trained_looking_policy()
    adapted = run_episode(adapting, frames)
    unadapted = actions_without_history(adapting, frames)
    assert not torch.allclose(adapted[1:], unadapted[1:], atol=1e-4)  # with the flag on, the history matters
    frozen_policy = trained_looking_policy(adapt_belief=False)
    assert frozen_policy.config.adapt_belief is False
    frozen = run_episode(frozen_policy, frames)
    assert torch.equal(frozen, unadapted)
    # The flag of a loaded checkpoint can be switched off after loading, as the ablation does.
    adapting.reset()
    adapting.config.adapt_belief = False
    assert torch.equal(run_episode(adapting, frames), unadapted)


def test_batched_envs_stay_independent() -> None:
    policy = trained_looking_policy()
    together = run_episode(policy, episode_frames(0, num_envs=2))
    solo_frames = episode_frames(0, num_envs=2)
    for b in range(2):
        policy.reset()
        solo = run_episode(policy, [{k: v[b : b + 1] for k, v in f.items()} for f in solo_frames])
        assert torch.allclose(together[:, b], solo[:, 0], atol=1e-5)


def replayed_episode_frames(seed: int, attempts: int = 5) -> list[dict]:
    """An episode whose first frame already carries outcome flag 1 (a robot adapter or a replay that starts
    mid-history can send this): only `reset()` then separates it from the previous episode."""
    frames = episode_frames(seed, attempts=attempts)
    frames[0]["observation.state"][:, -1] = 1.0
    return frames


def test_reset_isolates_episodes() -> None:
    fresh = run_episode(trained_looking_policy(), replayed_episode_frames(2))
    policy = trained_looking_policy()
    run_episode(policy, episode_frames(1, attempts=5))
    policy.reset()
    assert torch.equal(run_episode(policy, replayed_episode_frames(2)), fresh)
    # Without reset() the first episode's attempts and last scene would leak in: the test can tell.
    leaky = trained_looking_policy()
    run_episode(leaky, episode_frames(1, attempts=5))
    assert not torch.allclose(run_episode(leaky, replayed_episode_frames(2)), fresh, atol=1e-4)


def test_outcome_flag_zero_restarts_an_env_buffer() -> None:
    """Vector envs auto-reset: a frame without an outcome starts that env's history afresh."""
    policy = trained_looking_policy()
    run_episode(policy, episode_frames(1, attempts=5))
    continued = run_episode(policy, episode_frames(2, attempts=5))  # no reset(): the flag alone must restart
    fresh = run_episode(trained_looking_policy(), episode_frames(2, attempts=5))
    assert torch.equal(continued, fresh)


def test_inference_history_is_bounded() -> None:
    """With inference_history_length=3, the last frame sees exactly the last 3 attempts, older ones dropped."""
    frames = episode_frames(0, attempts=6)
    bounded = run_episode(trained_looking_policy(inference_history_length=3), frames)
    # A replay of frames 2..5 only (frame 2 has flag 1 but no cached scene): attempts 2->3, 3->4, 4->5.
    last_three = run_episode(trained_looking_policy(inference_history_length=3), frames[2:])
    assert torch.equal(bounded[-1], last_three[-1])
    unbounded = run_episode(trained_looking_policy(inference_history_length=20), frames)
    assert not torch.allclose(bounded[-1], unbounded[-1], rtol=0, atol=1e-6)  # the dropped attempts mattered


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("observation.environment_state", torch.zeros(1, 2, SMALL_POINTS + 1, 3), "must have shape"),
        ("observation.environment_state", torch.zeros(1, 3, SMALL_POINTS, 3), "must have shape"),
        ("observation.environment_state", torch.zeros(1, SMALL_POINTS, 3), "must have shape"),
        ("observation.state", torch.zeros(1, 3), "must have shape"),
        ("observation.environment_state", torch.full((1, 2, SMALL_POINTS, 3), float("nan")), "NaN or inf"),
        ("observation.environment_state", torch.full((1, 2, SMALL_POINTS, 3), float("inf")), "NaN or inf"),
    ],
)
def test_bad_inference_inputs_name_the_feature(key: str, value: torch.Tensor, message: str) -> None:
    policy = trained_looking_policy()
    frame = episode_frames(0, attempts=2)[0]
    frame[key] = value
    with pytest.raises(ValueError, match=message) as error:
        policy.select_action(frame)
    assert key in str(error.value)


def test_bad_training_inputs() -> None:
    policy = ScoutPolicy(small_config(history_length=2))
    with pytest.raises(ValueError, match="longer than the configured history_length=2"):
        policy.forward(synthetic_batch(2, 4))
    batch = synthetic_batch(2, 2)
    batch["observation.environment_state"][0, 1, 0, 5, 0] = float("nan")
    with pytest.raises(ValueError, match="'observation.environment_state' contains 1 NaN"):
        policy.forward(batch)
    batch = synthetic_batch(2, 2)
    batch["action"][0, 0] = float("inf")
    with pytest.raises(ValueError, match="'action' contains"):
        policy.forward(batch)


def test_bad_features_are_named() -> None:
    with pytest.raises(ValueError, match=r"'observation.environment_state' must have shape \(2, 50, 3\)"):
        ScoutPolicy(ScoutConfig(num_points=50, device="cpu", **contract_features(60)))
    features = contract_features(50)
    del features["input_features"]["observation.environment_state"]
    with pytest.raises(ValueError, match="needs the input feature 'observation.environment_state'"):
        ScoutPolicy(ScoutConfig(num_points=50, device="cpu", **features))
    with pytest.raises(ValueError, match=r"'action' must have shape \(3,\) or \(6,\)"):
        ScoutPolicy(ScoutConfig(num_points=50, device="cpu", **contract_features(50, action_dim=4)))
    with pytest.raises(ValueError, match="preset must be one of"):
        ScoutConfig(preset="gpu")


def test_checkpoint_of_another_policy_type_is_rejected(tmp_path: Path) -> None:
    ACTConfig(device="cpu", **contract_features(SMALL_POINTS)).save_pretrained(tmp_path)
    with pytest.raises(TypeError, match="'act' config"):
        ScoutPolicy.from_pretrained(tmp_path)


def test_save_and_load_give_the_same_actions(tmp_path: Path) -> None:
    policy = trained_looking_policy(action_selection="sample")
    policy.save_pretrained(tmp_path)
    assert {"config.json", "model.safetensors"} <= {p.name for p in tmp_path.iterdir()}
    loaded = ScoutPolicy.from_pretrained(tmp_path)
    assert isinstance(loaded.config, ScoutConfig) and loaded.config.action_selection == "sample"
    frames = episode_frames(3, attempts=4, num_envs=3)
    torch.manual_seed(123)
    original = run_episode(policy, frames)
    torch.manual_seed(123)
    reloaded = run_episode(loaded, frames)
    assert torch.equal(original, reloaded)


def test_processors_round_trip_and_accept_eval_overrides(tmp_path: Path) -> None:
    config = small_config()
    pre, post = make_pre_post_processors(config)
    pre.save_pretrained(tmp_path)
    post.save_pretrained(tmp_path)
    # What lerobot-eval sends when loading a checkpoint's processors.
    pre2, post2 = make_pre_post_processors(
        config, pretrained_path=str(tmp_path),
        preprocessor_overrides={"device_processor": {"device": "cpu"}, "rename_observations_processor": {"rename_map": {}}},
    )
    frame = episode_frames(0, attempts=2)[1]
    out = pre2({k: v[0] for k, v in frame.items()})  # an unbatched single-robot frame
    assert torch.equal(out["observation.environment_state"], frame["observation.environment_state"][0])
    action = trained_looking_policy().select_action(out)
    assert action.shape == (1, 3)
    assert torch.equal(post2(action), action)  # identity normalisation: world-frame metres


def test_model_card_describes_scout(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ModelCard, "validate", lambda self, *a, **k: None)  # validation is a Hub call
    card = trained_looking_policy().generate_model_card("local/synthetic", "scout", None, ["mine"])
    assert "SCOUT" in card.text and "scout" in card.data.tags and "mine" in card.data.tags
