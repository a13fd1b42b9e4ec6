"""The paper's baselines as LeRobot policy types: registration, the stock CLIs, save/load, reset isolation and
each baseline's defining behaviour (PEARL's product of Gaussians and held sample, the history GMM's null
context, the raw GMM's indifference to history)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.factory import get_policy_class, make_pre_post_processors

from lerobot_scout.core import AttemptWindow, kl_to_standard_normal, product_of_gaussians
from lerobot_scout.policies.common import AttemptPolicy
from lerobot_scout.synthetic import generate_episodes

from conftest import SMALL_POINTS, contract_features, episode_frames, synthetic_batch

BASELINES = ("scout_raw_gmm", "scout_history_gmm", "scout_pearl")
ALL_TYPES = ("scout", *BASELINES)
SIZES = dict(d_model=32, num_heads=2, num_groups=12, group_size=12, policy_layers=1, history_length=4)
TYPE_SIZES = {
    "scout": dict(dynamics_layers=1, encoder_layers=1, belief_dim=8, outcome_dim=8, inner_steps=2),
    "scout_raw_gmm": {},
    "scout_history_gmm": dict(encoder_layers=1, outcome_dim=8),
    "scout_pearl": dict(encoder_layers=1, latent_dim=8),
}


def small_policy_config(policy_type: str, num_points: int = SMALL_POINTS, action_dim: int = 3, **overrides):
    sizes = {**SIZES, **TYPE_SIZES[policy_type], **overrides}
    config_class = PreTrainedConfig.get_choice_class(policy_type)
    return config_class(num_points=num_points, device="cpu", **contract_features(num_points, action_dim), **sizes)


def trained_looking(policy_type: str, seed: int = 0, **overrides) -> AttemptPolicy:
    """A policy whose zero-initialised context paths are non-zero, as after training, so history matters."""
    torch.manual_seed(seed)
    policy = get_policy_class(policy_type)(small_policy_config(policy_type, **overrides))
    g = torch.Generator().manual_seed(seed + 1)
    with torch.no_grad():
        for p in policy.model.parameters():
            if torch.count_nonzero(p) == 0:
                p.copy_(0.3 * torch.randn(p.shape, generator=g))
    return policy.eval()


def run_episode(policy: AttemptPolicy, frames: list[dict], seed: int = 0) -> torch.Tensor:
    torch.manual_seed(seed)
    with torch.inference_mode():
        return torch.stack([policy.select_action(f) for f in frames])


# -- registration and the stock CLIs ------------------------------------------------------------------------------
@pytest.mark.parametrize("policy_type", BASELINES)
def test_registered_and_resolved_by_lerobot(policy_type: str) -> None:
    assert policy_type in PreTrainedConfig.get_known_choices()
    policy_class = get_policy_class(policy_type)
    assert policy_class.name == policy_type and issubclass(policy_class, AttemptPolicy)
    config = small_policy_config(policy_type)
    assert config.observation_delta_indices == small_policy_config("scout").observation_delta_indices
    pre, post = make_pre_post_processors(config)  # LeRobot's naming convention finds the factory
    assert [type(s).__name__ for s in pre.steps][:1] == ["RenameObservationsProcessorStep"]


def test_defaults_match_scouts_cpu_preset() -> None:
    """Fair comparisons: the same head, tokeniser and history window as SCOUT at the same preset."""
    scout = PreTrainedConfig.get_choice_class("scout")(device="cpu")
    for policy_type in BASELINES:
        config = PreTrainedConfig.get_choice_class(policy_type)(device="cpu")
        for name in ("d_model", "num_heads", "num_groups", "group_size", "policy_layers", "history_length",
                     "num_components", "coordinate_scale_per_m", "gmm_position_std_m", "num_points"):
            assert getattr(config, name) == getattr(scout, name), (policy_type, name)
    pearl = PreTrainedConfig.get_choice_class("scout_pearl")(device="cpu")
    assert pearl.kl_weight == 0.01 and pearl.history_dropout == 0.2 and pearl.latent_dim == scout.belief_dim


CLI_POINTS, CLI_HISTORY = 96, 3


@pytest.fixture(scope="module")
def cli_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from lerobot_scout.converters.lerobot_writer import write_dataset

    root = tmp_path_factory.mktemp("baseline_data") / "synthetic"
    write_dataset(generate_episodes(8, seed=0, num_points=CLI_POINTS, attempts=5), root, "local/synthetic",
                  CLI_POINTS, 3, fps=4, progress=False)
    return root


@pytest.mark.parametrize("policy_type", BASELINES)
def test_stock_lerobot_train_then_load_then_lerobot_eval(policy_type: str, cli_dataset: Path, tmp_path: Path) -> None:
    from test_lerobot_cli import run_cli

    out = tmp_path / "train"
    result = run_cli(
        "lerobot-train", f"--policy.type={policy_type}", f"--policy.num_points={CLI_POINTS}",
        f"--policy.history_length={CLI_HISTORY}", "--policy.num_groups=8", "--policy.group_size=12",
        "--policy.d_model=32", "--policy.num_heads=2", "--policy.device=cpu", "--policy.push_to_hub=false",
        "--dataset.repo_id=local/synthetic", f"--dataset.root={cli_dataset}", "--steps=2", "--save_freq=2",
        "--log_freq=1", "--batch_size=4", "--num_workers=0", f"--output_dir={out}", cwd=tmp_path,
    )
    assert "step:2" in result.stdout + result.stderr
    checkpoint = out / "checkpoints" / "last" / "pretrained_model"
    assert json.loads((checkpoint / "config.json").read_text())["type"] == policy_type
    policy = get_policy_class(policy_type).from_pretrained(checkpoint)
    assert policy.config.history_length == CLI_HISTORY and policy.config.d_model == 32
    frames = episode_frames(5, attempts=3)
    assert torch.isfinite(run_episode(policy, frames)).all()

    evaluation = tmp_path / "eval"
    run_cli("lerobot-eval", f"--policy.path={checkpoint}", "--env.type=scout_pick_bar",
            f"--env.num_points={CLI_POINTS}", "--eval.n_episodes=1", "--eval.batch_size=1", "--policy.device=cpu",
            f"--output_dir={evaluation}", cwd=tmp_path)
    info = json.loads((evaluation / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 1
    (task,) = info["per_task"]
    (sum_reward,) = task["metrics"]["sum_rewards"]
    assert -20.0 <= sum_reward <= 0.0  # one episode of at most 20 attempts, reward 0 or -1 each


@pytest.mark.parametrize("policy_type", BASELINES)
def test_save_and_load_reproduce_the_trained_policy(policy_type: str, tmp_path: Path) -> None:
    """A few optimiser steps in memory, then save_pretrained / from_pretrained: the same actions as in memory."""
    torch.manual_seed(0)
    policy = get_policy_class(policy_type)(small_policy_config(policy_type))
    optimizer = torch.optim.Adam(policy.parameters(), lr=1e-2)
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    for step in range(3):
        loss, _ = policy.forward(synthetic_batch(4, 4, seed=step))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    policy.eval()
    assert any(not torch.equal(before[k], v) for k, v in policy.state_dict().items())
    policy.save_pretrained(tmp_path)
    loaded = get_policy_class(policy_type).from_pretrained(tmp_path)
    frames = episode_frames(3, attempts=4, num_envs=2)
    assert torch.equal(run_episode(policy, frames, seed=9), run_episode(loaded, frames, seed=9))


# -- reset isolation ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("policy_type", ALL_TYPES)
def test_reset_isolates_an_episode_whose_first_frame_carries_an_outcome(policy_type: str) -> None:
    """reset() is the only guard here: the new episode's first frame has flag 1 (a robot adapter or a replay)."""
    policy = trained_looking(policy_type)
    run_episode(policy, episode_frames(1, attempts=4))
    assert len(policy._attempts[0]) == 3
    frames = episode_frames(2, attempts=4)
    frames[0]["observation.state"][:, -1] = 1.0
    policy.reset()
    after_reset = run_episode(policy, frames)
    assert len(policy._attempts[0]) == 3  # the first frame had no earlier scene of this episode to pair with
    assert torch.equal(after_reset, run_episode(trained_looking(policy_type), frames))


@pytest.mark.parametrize("policy_type", ALL_TYPES)
def test_envs_with_histories_of_different_lengths_act_in_one_batch(policy_type: str) -> None:
    """A vector env restarts its envs at different times, so one batch pads shorter histories (PEARL once made
    NaN from a padded slot's zero variance and the benchmark's evaluation stopped)."""
    policy = trained_looking(policy_type, action_selection="argmax")
    frames = episode_frames(4, attempts=4, num_envs=2)
    frames[2]["observation.state"][1, -1] = 0.0  # env 1 starts a new episode at frame 2 (auto-reset)
    actions = run_episode(policy, frames)
    assert [len(buffer) for buffer in policy._attempts] == [3, 1]
    assert torch.isfinite(actions).all()
    if policy_type != "scout_pearl":  # (PEARL samples z, so its actions depend on the batch's draws)
        # The padding does not leak into env 1: it acts as it does alone in its batch.
        alone = run_episode(trained_looking(policy_type, action_selection="argmax"),
                            [{key: value[1:] for key, value in frame.items()} for frame in frames[2:]])
        assert torch.allclose(actions[2:, 1], alone[:, 0], atol=1e-6)


@pytest.mark.parametrize("policy_type", ("scout_history_gmm", "scout_pearl"))
def test_history_changes_the_actions(policy_type: str) -> None:
    """The isolation test above can only fail if history matters: check that it does for the learned baselines."""
    frames = episode_frames(2, attempts=4)
    with_history = run_episode(trained_looking(policy_type), frames)
    policy = trained_looking(policy_type)
    torch.manual_seed(0)
    without = []
    with torch.inference_mode():
        for frame in frames:
            policy.reset()
            without.append(policy.select_action(frame))
    assert not torch.allclose(with_history[1:], torch.stack(without)[1:])


# -- the raw GMM -------------------------------------------------------------------------------------------------
def test_raw_gmm_ignores_history() -> None:
    policy = trained_looking("scout_raw_gmm")
    frames = episode_frames(4, attempts=4)
    with_history = run_episode(policy, frames, seed=3)
    assert len(policy._attempts[0]) == 3
    policy.reset()
    torch.manual_seed(3)
    with torch.inference_mode():
        alone = [policy.select_action(frames[0])]
        for frame in frames[1:]:
            policy.reset()
            alone.append(policy.select_action(frame))
    assert torch.equal(with_history, torch.stack(alone))
    batch = synthetic_batch(3, 4)
    other = {**batch, "observation.environment_state": batch["observation.environment_state"].clone()}
    other["observation.environment_state"][:, :-1] += 0.05  # a different history, the same query frame
    assert torch.equal(policy.forward(batch)[0], policy.forward(other)[0])


def test_raw_gmm_samples_its_mixture_every_attempt() -> None:
    policy = trained_looking("scout_raw_gmm")
    frame = episode_frames(4, attempts=1, num_envs=64)[0]
    torch.manual_seed(0)
    with torch.inference_mode():
        first, second = policy.select_action(frame), policy.select_action(frame)
    assert not torch.equal(first, second)  # same scene, fresh draws
    policy.config.action_selection = "argmax"
    with torch.inference_mode():
        assert torch.equal(policy.select_action(frame), policy.select_action(frame))


# -- the history-conditioned GMM ---------------------------------------------------------------------------------
def test_history_gmm_uses_its_learned_null_context_for_an_empty_history() -> None:
    policy = trained_looking("scout_history_gmm")
    with torch.no_grad():
        policy.model.null_context.copy_(torch.linspace(-1, 1, policy.model.null_context.numel()))
    tokens = torch.randn(3, 2, policy.config.d_model)
    mask = torch.tensor([[False, False], [True, False], [True, True]])
    context = policy.model.context(tokens, mask)
    assert torch.equal(context[0], policy.model.null_context)
    assert not torch.allclose(context[1], policy.model.null_context)
    assert torch.equal(policy.model.context(tokens[:, :0], mask[:, :0]), policy.model.null_context.expand(3, -1))
    # The first frame of an episode acts on the null context.
    frame = episode_frames(0, attempts=1)[0]
    policy.reset()
    torch.manual_seed(1)
    with torch.inference_mode():
        acted = policy.select_action(frame)
        scene = policy.model.encode_scene(frame["observation.environment_state"][:, 0])
        mixture = policy.model.policy(policy.model.null_context[None], scene)
    torch.manual_seed(1)
    assert torch.equal(acted, mixture.sample_component_mean())
    # And training reaches it through samples without history.
    batch = synthetic_batch(2, 4)
    batch["observation.environment_state_is_pad"] = torch.tensor([[True] * 4 + [False]] * 2)
    loss, logs = policy.forward(batch)
    loss.backward()
    assert logs["history_attempts"] == 0.0 and policy.model.null_context.grad.abs().sum() > 0


# -- PEARL -------------------------------------------------------------------------------------------------------
def test_product_of_gaussians_matches_a_hand_computation() -> None:
    # Row 0: factors N(1, 1) and N(3, 0.5) (a third, masked one is ignored, even with the zero variance of a
    # padded slot): 1/v = 1 + 2 = 3, mu = (1 + 6) / 3.
    mean = torch.tensor([[[1.0, 0.0], [3.0, -2.0], [100.0, 100.0]], [[5.0, 5.0], [5.0, 5.0], [5.0, 5.0]]])
    variance = torch.tensor([[[1.0, 2.0], [0.5, 2.0], [0.0, 0.0]], [[0.1, 0.1], [0.1, 0.1], [0.1, 0.1]]])
    mask = torch.tensor([[True, True, False], [False, False, False]])
    posterior_mean, posterior_variance = product_of_gaussians(mean, variance, mask)
    assert torch.allclose(posterior_mean[0], torch.tensor([7.0 / 3.0, -1.0]))
    assert torch.allclose(posterior_variance[0], torch.tensor([1.0 / 3.0, 1.0]))
    assert torch.equal(posterior_mean[1], torch.zeros(2)) and torch.equal(posterior_variance[1], torch.ones(2))
    # KL(N(1, 2) || N(0, 1)) = 0.5 (2 + 1 - 1 - ln 2) per dimension.
    kl = kl_to_standard_normal(torch.tensor([[1.0, 0.0]]), torch.tensor([[2.0, 1.0]]))
    assert torch.allclose(kl, torch.tensor([0.5 * (2.0 - math.log(2.0))]))


def test_pearl_loss_is_nll_plus_weighted_kl_and_dropout_zeroes_z() -> None:
    policy = trained_looking("scout_pearl")
    window = policy.training_window(synthetic_batch(4, 4))
    policy.config.history_dropout = 0.0
    out = policy.model.loss(window, generator=torch.Generator().manual_seed(0))
    assert out["kl"] > 0 and out["history_dropped"] == 0
    assert torch.allclose(out["loss"], out["nll"] + 0.01 * out["kl"])
    policy.config.history_dropout = 1.0
    dropped = policy.model.loss(window, generator=torch.Generator().manual_seed(0))
    zero_latent = policy.model.policy(torch.zeros(4, policy.config.latent_dim), policy.model.encode_scene(window.query_scene))
    assert dropped["kl"] == 0 and torch.allclose(dropped["nll"], zero_latent.nll(window.query_action).mean())


def test_pearl_holds_one_posterior_sample_per_attempt() -> None:
    policy = trained_looking("scout_pearl")
    frames = episode_frames(6, attempts=3, num_envs=2)
    torch.manual_seed(0)
    with torch.inference_mode():
        policy.select_action(frames[0])
        assert torch.equal(policy._latents, torch.zeros(2, policy.config.latent_dim))  # empty history: z = 0
        policy.select_action(frames[1])
        held = policy._latents.clone()
        assert not torch.equal(held, torch.zeros_like(held))
        # No new attempt (e.g. the same attempt queried again): the held sample stays.
        scene = policy.model.encode_scene(frames[1]["observation.environment_state"][:, 0])
        policy._act(scene, torch.tensor([False, False]))
        assert torch.equal(policy._latents, held)
        policy.select_action(frames[2])  # a new attempt for both envs: resampled
        assert not torch.equal(policy._latents[0], held[0]) and not torch.equal(policy._latents[1], held[1])
        restart = episode_frames(7, attempts=1, num_envs=2)[0]  # env 1 auto-resets: flag 0, its history is gone
        restart["observation.state"][0] = frames[2]["observation.state"][0]
        restart["observation.environment_state"][0] = frames[2]["observation.environment_state"][0]
        policy.select_action(restart)
        assert torch.equal(policy._latents[1], torch.zeros(policy.config.latent_dim))
        assert not torch.equal(policy._latents[0], torch.zeros(policy.config.latent_dim))


def test_pearl_encoder_sees_no_reward_or_success() -> None:
    """The posterior depends on scenes, actions and outcomes only: rewards and success flags change nothing."""
    policy = trained_looking("scout_pearl")
    batch = synthetic_batch(3, 4)
    policy.config.history_dropout = 0.0
    window = policy.training_window(batch)
    assert isinstance(window, AttemptWindow)
    torch.manual_seed(0)
    loss, _ = policy.forward(batch)
    torch.manual_seed(0)
    loss_with_rewards, _ = policy.forward({**batch, "next.reward": torch.full((3,), -1.0),
                                           "next.success": torch.ones(3, dtype=torch.bool)})
    assert torch.equal(loss, loss_with_rewards)
