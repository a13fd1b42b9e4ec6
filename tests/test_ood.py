"""The OOD split (paper, "Generalization to OOD Dynamics"): tasks draw the hidden value from one segment R_i of the
prior on request, `scout-generate --hidden-segments` keeps training data to R1/R3/R5, and `scout-benchmark --ood`
evaluates every method per segment and reports R1..R5."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from lerobot_scout.benchmark import cli, harness
from lerobot_scout.envs import NAMESPACE
from lerobot_scout.envs.hidden_com_bar import com_offset_limit_m
from lerobot_scout.envs.slide_brick import SlideBrickEnv

FRICTION_LOW, FRICTION_HIGH = SlideBrickEnv.FRICTION_RANGE


def friction_segment(mu: float) -> int:
    return int((mu - FRICTION_LOW) / (FRICTION_HIGH - FRICTION_LOW) * harness.OOD_SEGMENT_COUNT) + 1


@pytest.mark.parametrize("task", ["PickBar-v1", "SlideBrick-v1"])
def test_segment_option_draws_the_hidden_value_in_that_segment_and_keeps_the_scene(task: str) -> None:
    env = gym.make(f"{NAMESPACE}/{task}", num_points=64).unwrapped
    try:
        reference = env.reset(seed=7)[0]["environment_state"][0]
        for seed in (7, 8, 9):
            for index in range(1, 6):
                observation = env.reset(seed=seed, options={"hidden_param_segment": (index, 5)})[0]
                if task == "PickBar-v1":  # the CoM offset as a fraction of this bar's limit, on [-1, 1]
                    fraction = env.hidden_param / com_offset_limit_m(env.bar_length_m)
                    low, high = -1.0 + 0.4 * (index - 1), -1.0 + 0.4 * index
                else:
                    fraction = env.hidden_param
                    width = (FRICTION_HIGH - FRICTION_LOW) / 5
                    low, high = FRICTION_LOW + width * (index - 1), FRICTION_LOW + width * index
                assert low <= fraction <= high, (seed, index, fraction)
                if seed == 7:  # the visible scene does not depend on the segment
                    assert np.array_equal(observation["environment_state"][0], reference)
    finally:
        env.close()


def test_segment_option_refuses_bad_values_and_tasks_without_segments() -> None:
    env = gym.make(f"{NAMESPACE}/SlideBrick-v1", num_points=64).unwrapped
    faucet = gym.make(f"{NAMESPACE}/TurnFaucet-v1", num_points=64).unwrapped
    try:
        for bad in ((0, 5), (6, 5), "R2"):
            with pytest.raises(ValueError, match='"hidden_param_segment": expected \\(i, n\\)'):
                env.reset(seed=0, options={"hidden_param_segment": bad})
        with pytest.raises(ValueError, match="both given"):
            env.reset(seed=0, options={"hidden_param_segment": (1, 5), "hidden_param": 0.5})
        with pytest.raises(ValueError, match="unknown reset option.*hidden_param_segment"):
            faucet.reset(seed=0, options={"hidden_param_segment": (1, 5)})
    finally:
        env.close()
        faucet.close()


def test_generator_keeps_training_data_to_the_chosen_segments(tmp_path: Path) -> None:
    from lerobot_scout.converters.generate import generate_dataset
    from lerobot_scout.converters.rollout_format import InputError

    root = generate_dataset("SlideBrick-v1", tmp_path / "ds", num_episodes=10, attempts_per_episode=2,
                            num_points=32, workers=1, progress=False, hidden_segments=(1, 3, 5))
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["scout_hidden_segments"] == {"segments": [1, 3, 5], "count": 5}
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    values = np.asarray(LeRobotDataset("local/x", root=root).hf_dataset["hidden_param"]).ravel()
    segments = {friction_segment(float(mu)) for mu in values}
    assert segments <= {1, 3, 5} and len(segments) >= 2, sorted(values)
    with pytest.raises(InputError, match="TurnFaucet-v1 draws no hidden value by segment"):
        generate_dataset("TurnFaucet-v1", tmp_path / "faucet", num_episodes=2, hidden_segments=(1,))
    with pytest.raises(InputError, match="hidden_segments must be an integer from 1 to 5"):
        generate_dataset("SlideBrick-v1", tmp_path / "bad", num_episodes=2, hidden_segments=(6,))


def test_ood_benchmark_evaluates_per_segment_and_reports_r1_to_r5(tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "ood"
    code = cli.main(["--ood", "--tasks", "SlideBrick", "--methods", "expert", "--out", str(out), "--num-points", "32",
                     "--episodes", "10", "--eval-batch-size", "5", "--dataset-episodes", "5"])
    assert code == 0
    cell = json.loads((out / "cells" / "SlideBrick-v1" / "expert.json").read_text())
    assert cell["segments"] == harness.evaluation_segments(10) == [1, 2, 3, 4, 5] * 2
    assert cell["seeds"] == harness.evaluation_seeds(harness.Sizes(num_points=32, eval_episodes=10,
                                                                   eval_batch_size=5, dataset_episodes=5))
    assert [friction_segment(mu) for mu in cell["hidden_params"]] == cell["segments"]
    assert cell["attempts"] == [1] * 10
    report = (out / "report.md").read_text()
    assert "| Slide Brick | Expert (privileged) | 1.00 +- 0.00 | 1.00 +- 0.00 |" in report
    assert "R2 (held out)" in report and "Avg R1/R3/R5 | Avg R2/R4" in report
    assert json.loads((out / "benchmark.json").read_text())["ood"] is True
    # The folder's datasets are generated from the training segments only.
    recorded: list[list[str]] = []
    monkeypatch.setattr(harness, "run_logged", lambda command, *args, **kwargs: recorded.append(command))
    harness.ensure_dataset(out, "SlideBrick-v1", harness.Sizes(num_points=32))
    assert recorded and recorded[0][-4:] == ["--hidden-segments", "1,3,5", "--segment-count", "5"]
    # Tasks without segments are refused before anything runs.
    capsys.readouterr()
    assert cli.main(["--ood", "--tasks", "TurnFaucet", "--methods", "expert", "--out", str(tmp_path / "x")]) == 2
    assert "--ood runs on PickBar-v1, PushBar-v1, SlideBrick-v1" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
