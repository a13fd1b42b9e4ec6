"""The benchmark harness on real tasks with cheap agents: expert = 1.0, the oracle's physical limit, resuming,
refusing a mismatched folder, bad input, a crashed training, the submitit local launcher and the README table."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from lerobot_scout.benchmark import cli, harness, launchers
from lerobot_scout.benchmark.agents import CheckpointMismatch, check_checkpoint
from lerobot_scout.benchmark.harness import Sizes, evaluate, evaluation_seeds, training_env_seeds
from lerobot_scout.envs import TASKS

TINY = ["--num-points", "64", "--episodes", "3", "--eval-batch-size", "3", "--dataset-episodes", "5"]
TINY_SIZES = Sizes(num_points=64, eval_episodes=3, eval_batch_size=3, dataset_episodes=5, oracle_grid_size=9)


def task_named(prefix: str) -> str:
    return next(task for task in TASKS if task.startswith(prefix))


def test_expert_needs_exactly_one_attempt_on_a_real_task() -> None:
    result = evaluate(task_named("PickBar"), "expert", TINY_SIZES, evaluation_seeds(TINY_SIZES), progress=False)
    assert result["attempts"] == [1, 1, 1]
    assert all(result["successes"])
    # The tasks report the hidden value on steps only; each record must carry its own episode's value.
    assert all(isinstance(v, float) for v in result["hidden_params"]), result["hidden_params"]
    assert len(set(result["hidden_params"])) == 3


@pytest.mark.parametrize("prefix", ["PickBar", "TurnFaucet"])
def test_candidate_resets_keep_the_visible_instance(prefix: str) -> None:
    # The oracle re-simulates candidates with reset(seed, options={"hidden_param": v}): only v may change.
    import gymnasium as gym

    from lerobot_scout.benchmark.priors import hidden_candidates
    from lerobot_scout.envs import NAMESPACE

    env = gym.make(f"{NAMESPACE}/{task_named(prefix)}", num_points=64).unwrapped
    env.reset(seed=3)
    low, high = hidden_candidates(env, 5)[[0, -1]]
    first = env.reset(seed=3, options={"hidden_param": float(low)})[0]["environment_state"][0]
    second = env.reset(seed=3, options={"hidden_param": float(high)})[0]["environment_state"][0]
    env.close()
    assert np.array_equal(first, second)


def test_oracle_finds_a_two_mode_task_within_two_attempts() -> None:
    # Two modes: after one failure the posterior must move to the other mode (a mode re-tried means no update).
    sizes = TINY_SIZES
    result = evaluate(task_named("TurnFaucet"), "oracle", sizes, list(range(4)), progress=False)
    assert max(result["attempts"]) <= 2
    assert result["agent_seconds_per_attempt"] > 0


def test_oracle_reads_the_outcome_cloud_on_a_continuous_task() -> None:
    # Pick Bar: a failure flag alone rules out only a few centimetres of the CoM range; the outcome cloud (how the
    # bar tilted) locates the CoM, so the physical limit is about two attempts.
    result = evaluate(task_named("PickBar"), "oracle", TINY_SIZES, [11, 12], progress=False)
    assert np.mean(result["attempts"]) <= 3


def test_evaluation_seeds_are_disjoint_from_training_seeds(monkeypatch) -> None:
    from lerobot_scout.converters import generate

    seen = []

    class Recorder:
        def reset(self, seed=None, options=None):
            seen.append(seed)
            raise StopIteration

    monkeypatch.setattr(generate, "_get_env", lambda *args: Recorder())
    for index in range(3):
        with pytest.raises(StopIteration):
            generate.generate_episode(index, task_named("PickBar"), 7, 2, 0.3, 64, 0.0)
    assert set(seen) == training_env_seeds(7, 3)  # the harness knows which seeds the generator trains on
    sizes = Sizes(seed=0, dataset_episodes=2000, eval_episodes=400)
    seeds = evaluation_seeds(sizes)
    assert len(seeds) == len(set(seeds)) == 400
    assert not set(seeds) & training_env_seeds(0, 2000)
    # Random 32-bit seeds rarely collide, so force collisions: every other candidate is a "training" seed.
    monkeypatch.setattr(harness, "training_env_seeds", lambda seed, n: set(seeds[::2]))
    redrawn = evaluation_seeds(sizes)
    assert len(redrawn) == len(set(redrawn)) == 400 and not set(redrawn) & set(seeds[::2])


def test_validation_seeds_are_disjoint_from_evaluation_and_training_seeds(monkeypatch) -> None:
    sizes = Sizes(seed=0, dataset_episodes=50, eval_episodes=100)
    validation = harness.validation_seeds(sizes)
    assert len(validation) == len(set(validation)) == 100
    assert not set(validation) & set(evaluation_seeds(sizes)) and not set(validation) & training_env_seeds(0, 50)
    # Forced collisions: half of the validation candidates are evaluation seeds, and they are redrawn.
    monkeypatch.setattr(harness, "evaluation_seeds", lambda sizes: validation[::2])
    redrawn = harness.validation_seeds(sizes)
    assert len(redrawn) == 100 and not set(redrawn) & set(validation[::2])


def test_interrupted_run_resumes_without_redoing_finished_cells(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "bench"
    real_run_cell = launchers.run_cell
    ran = []

    def interrupt_on_random(out_dir, task, method, sizes, progress=True, checkpoint=None):
        ran.append(method)
        if method == "random":
            raise KeyboardInterrupt
        return real_run_cell(out_dir, task, method, sizes, progress=False)

    monkeypatch.setattr(launchers, "run_cell", interrupt_on_random)
    argv = ["--tasks", "PickBar", "--methods", "expert,random", "--out", str(out), *TINY]
    assert cli.main(argv) == 130
    task = task_named("PickBar")
    assert (out / "cells" / task / "expert.json").exists()
    assert not (out / "cells" / task / "random.json").exists()
    finished = (out / "cells" / task / "expert.json").read_text()

    ran.clear()
    def record(out_dir, task, method, sizes, progress=True, checkpoint=None):
        ran.append(method)
        return real_run_cell(out_dir, task, method, sizes, progress=False)

    monkeypatch.setattr(launchers, "run_cell", record)
    assert cli.main(argv) == 0
    assert ran == ["random"]  # the finished cell is not redone
    assert (out / "cells" / task / "expert.json").read_text() == finished
    results = json.loads((out / "results.json").read_text())
    assert results["cells"][task]["expert"]["mean_attempts"] == 1.0
    assert (out / "report.md").exists() and (out / "bars.png").exists() and (out / "cdf.png").exists()


def test_mismatched_folder_is_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "bench"
    harness.open_benchmark_dir(out, harness.Protocol(sizes=TINY_SIZES))
    code = cli.main(["--tasks", "PickBar", "--methods", "expert", "--out", str(out), *TINY[:-2],
                     "--dataset-episodes", "6"])
    assert code == 2
    error = capsys.readouterr().err.strip()
    assert "dataset_episodes: folder has 5, this run wants 6" in error and len(error.splitlines()) == 1


def test_unknown_names_list_the_valid_ones(capsys) -> None:
    assert cli.main(["--tasks", "PickBr", "--out", "unused"]) == 2
    assert "valid tasks: " + ", ".join(TASKS) in capsys.readouterr().err
    assert cli.main(["--methods", "scout,bogus", "--out", "unused"]) == 2
    assert "valid methods: scout, raw_gmm, history_gmm, pearl, expert, random, oracle" in capsys.readouterr().err
    assert harness.canonical_task(task_named("PickBar").split("-v")[0]) == task_named("PickBar")


def test_wrong_checkpoint_is_refused_with_expected_type_and_shape(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text(json.dumps({"type": "act"}))
    with pytest.raises(CheckpointMismatch, match="is a 'act' policy; this cell needs --policy.type=scout"):
        check_checkpoint(tmp_path, "scout", 64)
    (tmp_path / "config.json").write_text(json.dumps({"type": "scout", "num_points": 256}))
    with pytest.raises(CheckpointMismatch, match=r"shape \(2, 256, 3\); this cell's env gives \(2, 64, 3\)"):
        check_checkpoint(tmp_path, "scout", 64)
    check_checkpoint(tmp_path, "scout", 256)
    # Through the CLI: the cell is refused (marked failed with the reason), nothing is trained or evaluated.
    wrong = tmp_path / "wrong"
    wrong.mkdir()
    (wrong / "config.json").write_text(json.dumps({"type": "scout_pearl", "num_points": 64}))
    out = tmp_path / "bench"
    code = cli.main(["--tasks", "PickBar", "--methods", "scout", "--checkpoint", f"PickBar/scout={wrong}",
                     "--out", str(out), *TINY])
    cell = json.loads((out / "cells" / task_named("PickBar") / "scout.json").read_text())
    assert code == 1 and cell["status"] == "failed"
    assert "is a 'scout_pearl' policy; this cell needs --policy.type=scout" in cell["error"]
    assert not (out / "train").exists() and not (out / "datasets").exists()


def test_crashed_training_fails_its_cell_and_the_run_continues(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "bench"
    monkeypatch.setattr(harness, "ensure_dataset", lambda out_dir, task, sizes: out_dir)
    crash = [sys.executable, "-c", "import sys; print('step:1 loss:nan'); print('CUDA exploded'); sys.exit(3)"]
    monkeypatch.setattr(harness, "training_command", lambda *args: crash)
    monkeypatch.setattr(cli, "ensure_dataset", lambda *args: None)
    code = cli.main(["--tasks", "PickBar", "--methods", "scout,expert", "--out", str(out), *TINY])
    assert code == 1  # a failed cell
    task = task_named("PickBar")
    failed = json.loads((out / "cells" / task / "scout.json").read_text())
    assert failed["status"] == "failed" and "exit 3" in failed["error"] and "CUDA exploded" in failed["error"]
    assert json.loads((out / "cells" / task / "expert.json").read_text())["status"] == "done"  # continued
    report = (out / "report.md").read_text()
    assert "**PickBar-v1 / scout**: failed" in report and "CUDA exploded" in report


def test_the_door_oracle_runs_few_envs_side_by_side(monkeypatch) -> None:
    # Its simulators per candidate mode grow with the parallel envs (50 envs were OOM-killed at 21 GB): it runs at
    # most STATEFUL_ORACLE_MAX_ENVS envs whatever the evaluation batch size.
    from lerobot_scout.benchmark import agents

    monkeypatch.setattr(agents, "STATEFUL_ORACLE_MAX_ENVS", 2)
    made = []
    make_agent = harness.make_agent
    monkeypatch.setattr(harness, "make_agent", lambda *args, **kwargs: made.append(make_agent(*args, **kwargs)) or made[-1])
    result = evaluate(task_named("AmbiguousDoor"), "oracle", TINY_SIZES, [5, 6, 7], progress=False)
    assert len(result["attempts"]) == 3
    assert len(made[0]._pools) == 2  # env slots that got simulators: 2, not the batch size 3


def test_an_evaluation_error_fails_its_cell_and_the_run_continues(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "bench"
    evaluate_ok = harness.evaluate

    def evaluate_or_raise(task, method, *args, **kwargs):
        if method == "random":
            raise FloatingPointError("ScoutPearlPolicy computed 896 non-finite mixture weights")
        return evaluate_ok(task, method, *args, **kwargs)

    monkeypatch.setattr(harness, "evaluate", evaluate_or_raise)
    code = cli.main(["--tasks", "PickBar", "--methods", "random,expert", "--out", str(out), *TINY])
    assert code == 1
    cells = out / "cells" / task_named("PickBar")
    failed = json.loads((cells / "random.json").read_text())
    assert failed["status"] == "failed" and "FloatingPointError: ScoutPearlPolicy computed 896" in failed["error"]
    assert "evaluate_or_raise" in failed["error"]  # the frames that raised, not only the message
    assert json.loads((cells / "expert.json").read_text())["status"] == "done"  # the next cell still ran


def test_a_run_of_a_few_cells_reports_the_whole_folder(tmp_path: Path) -> None:
    # Cells are often run a few at a time into one folder: the report a run writes must keep the others' cells.
    out = tmp_path / "bench"
    assert cli.main(["--tasks", "PickBar", "--methods", "expert", "--out", str(out), *TINY]) == 0
    assert cli.main(["--tasks", "TurnFaucet", "--methods", "random", "--out", str(out), *TINY]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["tasks"] == [task_named("PickBar"), task_named("TurnFaucet")]
    assert results["methods"] == ["expert", "random"]
    assert results["cells"][task_named("PickBar")]["expert"]["status"] == "done"
    assert results["cells"][task_named("PickBar")]["random"]["status"] == "missing"


def test_submitit_local_launcher_writes_the_same_cells(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    harness.open_benchmark_dir(out, harness.Protocol(sizes=TINY_SIZES))
    task = task_named("PickBar")
    cells = list(launchers.run_cells([(task, "expert")], out, TINY_SIZES, launcher="submitit-local"))
    assert [c["status"] for c in cells] == ["done"]
    on_disk = json.loads((out / "cells" / task / "expert.json").read_text())
    assert on_disk["attempts"] == [1, 1, 1] and on_disk["seeds"] == evaluation_seeds(TINY_SIZES)
    assert any((out / "submitit").iterdir())  # it really went through submitit's job folder ...
    assert on_disk["pid"] != os.getpid()  # ... and ran in submitit's job process, not in this one


def test_readme_table_is_rendered_from_results(tmp_path: Path, capsys) -> None:
    from lerobot_scout.benchmark.report import readme_table

    results = {"tasks": [task_named("PickBar")], "methods": ["scout", "raw_gmm"], "max_attempts": 20,
               "normalised_score": {"scout": 1.0, "raw_gmm": 1.5},
               "cells": {task_named("PickBar"): {
                   "scout": {"status": "done", "mean_attempts": 2.0, "standard_error": 0.1, "success_rate": 0.9,
                             "eval_seconds": 1800.0},
                   "raw_gmm": {"status": "done", "mean_attempts": 3.0, "standard_error": 0.2, "success_rate": 0.8,
                               "eval_seconds": 1800.0, "train_seconds": 3600.0}}},
               "comparisons": [{"task": task_named("PickBar"), "other": "raw_gmm", "u_statistic": 10.0,
                                "p_value": 0.001, "p_holm": 0.002, "p_superiority": 0.71}]}
    (tmp_path / "results.json").write_text(json.dumps(results))
    assert cli.main(["--readme-table", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert printed.strip() == readme_table(results)
    assert "| SCOUT | **2.00** +- 0.10 | **1.00** |" in printed
    assert "| Raw GMM | 3.00 +- 0.20 | 1.50 |" in printed
    # The tests, one row per task: Holm-adjusted p and P_sup of SCOUT against each method.
    assert "| Task | vs Raw GMM |\n|---|---|\n| Pick Bar | p 0.002, P_sup 0.71 |" in printed
    # The compute, summed per method and in all (the README quotes the run's total time from it).
    assert "Compute: 2.0 h in all" in printed
    assert "SCOUT 0.50 h (1 cells, 0 trained here), Raw GMM 1.50 h (1 cells, 1 trained here)" in printed


def test_training_time_is_read_from_the_lerobot_train_log(tmp_path: Path) -> None:
    from lerobot_scout.benchmark.report import collect

    task = task_named("PickBar")
    out = tmp_path / "bench"
    (out / "train" / task).mkdir(parents=True)
    (out / "cells" / task).mkdir(parents=True)
    (out / "benchmark.json").write_text("{}")
    # A real log's shape: the command, LeRobot's INFO lines, progress bars joined by carriage returns.
    (out / "train" / task / "raw_gmm.log").write_text(
        "$ lerobot-train --policy.type=scout_raw_gmm\nINFO 2026-12-14 08:47:00 ot_train.py:164 Creating dataset\n"
        "Training:  10%|#  | 100/1000\rINFO 2026-12-14 08:50:00 ot_train.py:435 step:100 loss:-6.1\n"
        "Training: 100%|###| 1000/1000\rINFO 2026-12-14 09:03:34 ot_train.py:529 End of training\n")
    cell = {"status": "done", "attempts": [2, 3], "successes": [True, True], "wall_seconds": 60.0,
            "eval_seconds": 50.0, "checkpoint": "train/x/checkpoints/last/pretrained_model"}
    (out / "cells" / task / "raw_gmm.json").write_text(json.dumps(cell))
    (out / "cells" / task / "scout.json").write_text(json.dumps({**cell, "checkpoint": "/elsewhere/ckpt"}))
    entries = collect(out, [task], ["scout", "raw_gmm"])["cells"][task]
    assert entries["raw_gmm"]["train_seconds"] == 16 * 60 + 34  # 08:47:00 -> 09:03:34
    assert "train_seconds" not in entries["scout"]  # a --checkpoint trained elsewhere
    assert harness.training_log_seconds(out / "missing.log") is None


def test_a_policy_samples_the_same_actions_on_the_same_seeds(tmp_path: Path) -> None:
    """Evaluations are reproducible: the agent seeds torch's RNG (a policy samples its mixture with it) from the
    batch's env seeds, whatever ran before; other seeds give other samples."""
    import torch

    from test_lerobot_eval import NUM_POINTS, trivial_checkpoint

    task = task_named("TurnFaucet")
    sizes = Sizes(num_points=NUM_POINTS, eval_episodes=2, eval_batch_size=2)
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    checkpoint = trivial_checkpoint(tmp_path / "policy", ENV_CONFIGS[TASKS[task][1]].action_dim)
    agent = harness.make_agent(task, "scout", sizes, checkpoint)
    env = harness.make_vector_env(task, sizes, num_envs=2)
    try:
        observation, info = env.reset(seed=[11, 12])
        actions = []
        for seeds in ([11, 12], [11, 12], [13, 14]):
            torch.rand(7)  # whatever else used the global RNG in between
            agent.reset(env, seeds, observation, info)
            actions.append(agent.act(observation))
    finally:
        env.close()
    np.testing.assert_array_equal(actions[0], actions[1])
    assert not np.array_equal(actions[0], actions[2])
