"""`scout-analyze`: the probe's cross-validation, the recorded beliefs and mixtures, the door's mode labelling, and
the CLI end to end on real MuJoCo rollouts of a small random-weight checkpoint (the numbers of a trained one are
in docs/sharing.md; here only what must hold for any checkpoint is checked)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from lerobot_scout import analysis, viz
from lerobot_scout.envs import NAMESPACE, TASKS
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy

from test_hub import save_local_checkpoint, weighted_policy

NUM_POINTS = 64
BAR_TASK = next(t for t in TASKS if "PickBar" in t)
DOOR_TASK = next(t for t in TASKS if "Door" in t)


def random_checkpoint(folder: Path, action_dim: int = 3, **overrides) -> Path:
    """A small checkpoint whose every weight is non-zero (so the belief changes the mixture)."""
    return save_local_checkpoint(weighted_policy(0, NUM_POINTS, action_dim, **overrides), folder)


def test_probe_recovers_a_nonlinear_target_and_nothing_from_noise() -> None:
    rng = np.random.default_rng(0)
    features = rng.normal(size=(120, 8))
    target = np.tanh(features[:, 0]) + 0.5 * features[:, 1] ** 2
    assert analysis.probe_r2(features, target, seed=0)["r2"] > 0.85
    # Shuffled targets carry no information: held-out R^2 must stay near or below 0 (a fold that trained on its
    # own test rows would score high here).
    assert analysis.probe_r2(features, rng.permutation(target), seed=0)["r2"] < 0.2


def test_probe_samples_skip_first_attempt_and_failed_episodes() -> None:
    def episode(successes: list[bool], hidden: float) -> analysis.RolloutEpisode:
        return analysis.RolloutEpisode(seed=0, hidden_param=hidden, successes=successes,
                                       belief=[np.full(2, 10 * hidden + t) for t in range(len(successes))])

    features, targets = analysis.probe_samples([episode([True], 1.0), episode([False, False], 2.0),
                                                episode([False, False, True, True], 3.0)])
    assert targets.tolist() == [3.0] and features.tolist() == [[32.0, 32.0]]  # q at the (first) success


def test_recorded_mixture_and_belief_are_the_ones_acted_on(tmp_path: Path) -> None:
    """argmax selection: the executed action must be the heaviest recorded component at every attempt; with
    adaptation off every recorded belief must be q0, with it on the beliefs move after the first attempt."""
    from lerobot_scout.hub import load_checkpoint

    checkpoint = random_checkpoint(tmp_path / "ckpt", action_selection="argmax")
    beliefs = {}
    for adapt in (True, False):
        policy, pre, post = load_checkpoint(checkpoint)
        policy.config.adapt_belief = adapt
        episodes = analysis.rollout(policy, pre, post, BAR_TASK, num_episodes=2, seed=0, batch_size=2)
        for episode in episodes:
            assert len(episode.belief) == len(episode.successes) >= 1
            for t in range(len(episode.successes)):
                heaviest = episode.mixture_means[t][np.argmax(episode.mixture_log_weights[t])]
                assert np.allclose(heaviest, episode.executed_action[t], atol=1e-6), (adapt, t)
        beliefs[adapt] = [b for e in episodes for b in e.belief]
    q0 = beliefs[False][0]
    assert all(np.array_equal(b, q0) for b in beliefs[False])
    assert np.array_equal(beliefs[True][0], q0) and any(not np.allclose(b, q0) for b in beliefs[True][2:])


def test_door_expert_directions_label_their_own_mode() -> None:
    """`mode_of_directions` must give every mode's expert action (suction point and arc tangent) its own mode."""
    env = gym.make(f"{NAMESPACE}/{DOOR_TASK}", num_points=NUM_POINTS).unwrapped
    try:
        for seed in (3, 4):
            hinges = analysis.door_mode_hinges(env, seed)
            for mode in range(len(hinges)):
                env.reset(seed=seed, options={"hidden_param": mode})
                expert = env.expert_action().astype(np.float64)
                assert analysis.mode_of_directions(hinges, expert[None, :3], expert[None, 3:]).tolist() == [mode]
    finally:
        env.close()


def test_scout_analyze_writes_pictures_json_and_viewable_rollouts(tmp_path: Path) -> None:
    checkpoint = random_checkpoint(tmp_path / "ckpt")
    out = tmp_path / "out"
    analysis.main([str(checkpoint), "--task", BAR_TASK, "--episodes", "3", "--batch-size", "3", "--out", str(out),
                   "--save-rollouts", "1"])
    report = json.loads((out / "analysis.json").read_text())
    assert report["episodes"] == 3 and 1.0 <= report["mean_attempts_to_success"] <= 20.0
    assert len(report["pca"]["explained_variance_ratio"]) == 2
    for name in ("belief_pca.png", "action_distribution.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    recorded = viz.load_recorded_rollout(out / "rollouts" / "episode_000.npz")
    assert recorded.extras["mixture_means"].shape[0] == recorded.episode.length


def test_door_transfer_reports_every_belief(tmp_path: Path) -> None:
    policy = ScoutPolicy.from_pretrained(random_checkpoint(tmp_path / "door", action_dim=6))
    result = analysis.door_transfer(policy, num_doors=6, seed=0, max_pairs=4)
    assert result["pairs"] >= 1
    for row in result["beliefs"].values():
        assert np.isfinite(row["nll"]) and 0.0 <= row["top_100_mode_accuracy"] <= 1.0
    assert result["beliefs"]["prior q0"] != result["beliefs"]["adapted on A (same mode)"]


def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    checkpoint = random_checkpoint(tmp_path / "ckpt")
    for argv in ([str(checkpoint), "--task", "NoSuchTask-v0"], [str(checkpoint), "--task", DOOR_TASK],
                 [str(tmp_path / "missing" / "x" / "y"), "--task", BAR_TASK]):
        with pytest.raises(SystemExit) as exit_info:
            analysis.main([*argv, "--out", str(tmp_path / "out")])
        stderr = capsys.readouterr().err
        assert exit_info.value.code == 2 and stderr.count("\n") == 1, stderr
