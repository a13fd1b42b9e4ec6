"""Hub push and pull, offline, through the real `huggingface_hub` download path.

`CacheHubApi` replaces only the network side of `HfApi`: what a push uploads lands in a snapshot of a local HF
cache (`$HF_HUB_CACHE/models--user--repo/snapshots/<sha>/`, `refs/main`), exactly where a download would have put
it. Everything that reads it back is stock: `hf_hub_download` in offline mode, LeRobot's loaders and the
`lerobot-eval` CLI.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
from pathlib import Path

import huggingface_hub
import pytest
import torch
from huggingface_hub import CommitInfo, HfApi, ModelCard, RepoUrl
from huggingface_hub.repocard import RepoCard
from huggingface_hub.utils import filter_repo_objects
from lerobot.policies.factory import make_pre_post_processors

import lerobot_scout.hub as hub
from lerobot_scout.envs import TASKS
from lerobot_scout.envs.lerobot_config import ENV_CONFIGS
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy
from lerobot_scout.synthetic import generate_episodes

from conftest import small_config
from test_lerobot_cli import run_cli

NUM_POINTS = 96
REPO_ID = "user/scout-test"
# The first task with 3-D actions, whatever its id is today.
ENV_TYPE = next(env_type for _, env_type in TASKS.values() if ENV_CONFIGS[env_type].action_dim == 3)


class CacheHubApi(HfApi):
    """`HfApi` whose commits land in a local HF cache: each commit is the previous snapshot plus the new files."""

    cache_dir: Path = Path()
    commits: list[tuple[str, list[str]]] = []

    def create_repo(self, repo_id: str, **kwargs) -> RepoUrl:
        return RepoUrl(f"https://huggingface.co/{repo_id}")

    def _commit(self, repo_id: str, repo_type: str | None, files: dict[str, Path], message: str | None) -> CommitInfo:
        repo_folder = self.cache_dir / f"{(repo_type or 'model')}s--{repo_id.replace('/', '--')}"
        ref = repo_folder / "refs" / "main"
        previous = repo_folder / "snapshots" / ref.read_text() if ref.is_file() else None
        digest = hashlib.sha1(f"{len(self.commits)}{sorted(files)}".encode()).hexdigest()
        snapshot = repo_folder / "snapshots" / digest
        if previous is not None:
            shutil.copytree(previous, snapshot)
        for path_in_repo, source in files.items():
            (snapshot / path_in_repo).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, snapshot / path_in_repo)
        ref.parent.mkdir(parents=True, exist_ok=True)
        ref.write_text(digest)
        type(self).commits.append((repo_id, sorted(files)))
        return CommitInfo(commit_url=f"https://huggingface.co/{repo_id}/commit/{digest}", commit_message=message or "",
                          commit_description="", oid=digest)

    def upload_folder(self, *, repo_id: str, folder_path, repo_type: str | None = None, allow_patterns=None,
                      ignore_patterns=None, commit_message: str | None = None, **kwargs) -> CommitInfo:
        folder = Path(folder_path)
        names = [p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()]
        kept = filter_repo_objects(names, allow_patterns=allow_patterns, ignore_patterns=ignore_patterns)
        return self._commit(repo_id, repo_type, {name: folder / name for name in kept}, commit_message)

    def upload_file(self, *, path_or_fileobj, path_in_repo: str, repo_id: str, repo_type: str | None = None,
                    commit_message: str | None = None, **kwargs) -> CommitInfo:
        return self._commit(repo_id, repo_type, {path_in_repo: Path(path_or_fileobj)}, commit_message)

    def create_branch(self, *args, **kwargs) -> None:
        pass

    def create_tag(self, *args, **kwargs) -> None:
        pass

    def delete_tag(self, *args, **kwargs) -> None:
        pass


@pytest.fixture
def hub_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh HF cache that uploads land in and offline downloads read from, in this process and in CLIs."""
    import lerobot.datasets.lerobot_dataset
    import lerobot.policies.pretrained
    import lerobot.utils.hub

    cache = tmp_path / "hf_cache"
    cache.mkdir()
    monkeypatch.setattr(CacheHubApi, "cache_dir", cache)
    monkeypatch.setattr(CacheHubApi, "commits", [])
    for module in (hub, lerobot.utils.hub, lerobot.policies.pretrained, lerobot.datasets.lerobot_dataset):
        monkeypatch.setattr(module, "HfApi", CacheHubApi)
    monkeypatch.setattr(huggingface_hub.repocard, "upload_file", lambda **kw: CacheHubApi().upload_file(**kw))
    monkeypatch.setattr(RepoCard, "validate", lambda self, *a, **k: None)  # validation is a Hub call
    monkeypatch.setattr(huggingface_hub.constants, "HF_HUB_CACHE", str(cache))
    monkeypatch.setenv("HF_HUB_CACHE", str(cache))
    assert huggingface_hub.constants.HF_HUB_OFFLINE, "these tests must never reach the network"
    return cache


def snapshot_files(cache: Path, repo_id: str, repo_type: str = "model") -> set[str]:
    repo_folder = cache / f"{repo_type}s--{repo_id.replace('/', '--')}"
    snapshot = repo_folder / "snapshots" / (repo_folder / "refs" / "main").read_text()
    return {p.relative_to(snapshot).as_posix() for p in snapshot.rglob("*") if p.is_file()}


def weighted_policy(seed: int, num_points: int = NUM_POINTS, action_dim: int = 3, **overrides) -> ScoutPolicy:
    """A policy whose every weight matters (the zero-initialised belief heads too), so equal actions mean equal
    weights and processors."""
    torch.manual_seed(seed)
    outcome_type = "flow" if action_dim == 6 else "cloud"
    policy = ScoutPolicy(small_config(num_points=num_points, action_dim=action_dim, outcome_type=outcome_type,
                                      **overrides))
    with torch.no_grad():
        for parameter in policy.parameters():
            parameter.add_(0.05 * torch.randn_like(parameter))
    return policy


def actions_of(path_or_repo: str | Path) -> torch.Tensor:
    """Actions over three attempts of a synthetic episode, through preprocessor, policy and postprocessor."""
    policy, preprocessor, postprocessor = hub.load_checkpoint(path_or_repo, device="cpu")
    episode = generate_episodes(1, seed=5, num_points=NUM_POINTS, attempts=3)[0]
    torch.manual_seed(0)
    actions = []
    with torch.inference_mode():
        for t in range(3):
            batch = preprocessor({"observation.environment_state": torch.from_numpy(episode.environment_state[t])[None],
                                  "observation.state": torch.from_numpy(episode.state[t])[None]})
            actions.append(postprocessor(policy.select_action(batch)))
    return torch.stack(actions)


def save_local_checkpoint(policy: ScoutPolicy, folder: Path) -> Path:
    policy.save_pretrained(folder)
    for pipeline in make_pre_post_processors(policy.config):
        pipeline.save_pretrained(folder)
    return folder


def test_policy_push_to_hub_round_trips_offline(hub_cache: Path, tmp_path: Path) -> None:
    policy = weighted_policy(seed=1)
    local = save_local_checkpoint(policy, tmp_path / "local")
    with pytest.raises(ValueError, match="allow_patterns"):  # a partial upload would not load
        policy.push_to_hub(REPO_ID, allow_patterns=["*.json"])
    policy.push_to_hub(REPO_ID)
    assert len(CacheHubApi.commits) == 1, "model, processors and card must go up in one commit"
    assert set(hub.REQUIRED_FILES) | {"README.md"} <= snapshot_files(hub_cache, REPO_ID)
    from_repo, from_folder = actions_of(REPO_ID), actions_of(local)
    assert torch.equal(from_repo, from_folder)
    other = actions_of(save_local_checkpoint(weighted_policy(seed=2), tmp_path / "other"))
    assert not torch.equal(other, from_folder), "the comparison must be able to tell two checkpoints apart"
    # The stock CLI on the repo id, offline: nothing but the cache snapshot to load from.
    out = tmp_path / "eval"
    run_cli("lerobot-eval", f"--policy.path={REPO_ID}", f"--env.type={ENV_TYPE}", f"--env.num_points={NUM_POINTS}",
            "--eval.n_episodes=1", "--eval.batch_size=1", "--policy.device=cpu", f"--output_dir={out}", cwd=tmp_path)
    assert json.loads((out / "eval_info.json").read_text())["overall"]["n_episodes"] == 1


def test_card_has_the_eval_command_and_nothing_foreign(hub_cache: Path) -> None:
    weighted_policy(seed=1).push_to_hub(REPO_ID, env_type=ENV_TYPE)
    repo_folder = hub_cache / f"models--{REPO_ID.replace('/', '--')}"
    card = ModelCard.load(repo_folder / "snapshots" / (repo_folder / "refs" / "main").read_text() / "README.md")
    text = card.content
    assert (f"lerobot-eval --policy.path={REPO_ID} --env.type={ENV_TYPE} --env.num_points={NUM_POINTS} "
            in text)
    assert "--policy.adapt_belief=false" in text
    assert card.data.library_name == "lerobot" and card.data.pipeline_tag == "robotics"
    assert {"scout", "lerobot", "robotics"} <= set(card.data.tags)
    assert "LeRobot 0.4.4" in text and f"lerobot_policy_scout {hub.package_version(hub.PLUGIN_DISTRIBUTION)}" in text
    assert hub.PAPER_TITLE in text and "Held, David" in text
    # LeRobot's own entry point (what its push paths call) renders the same card.
    entry = weighted_policy(seed=1).generate_model_card("local/scout_pick_bar", "scout", None, None).content
    for text in (text, entry):
        assert f"--env.num_points={NUM_POINTS} " in text and "--policy.adapt_belief=false" in text
        for foreign in ("Model type not recognized", "please update this template", "--policy.type=act", "so100",
                        "lerobot-record", "{{", "}}"):
            assert foreign not in text, f"card contains {foreign!r}"


def test_train_time_push_uploads_a_loadable_repo(hub_cache: Path, tmp_path: Path) -> None:
    """What `lerobot-train --policy.repo_id=...` does at the end: `push_model_to_hub(cfg)`, then both processors'
    own `push_to_hub` (stock `HubMixin`)."""
    from lerobot.configs.default import DatasetConfig
    from lerobot.configs.train import TrainPipelineConfig

    policy = weighted_policy(seed=3)
    policy.config.repo_id = REPO_ID
    cfg = TrainPipelineConfig(dataset=DatasetConfig(repo_id="local/scout_push_bar", root=str(tmp_path / "data")),
                              policy=policy.config)
    policy.push_model_to_hub(cfg)
    for pipeline in make_pre_post_processors(policy.config):
        pipeline.push_to_hub(REPO_ID)
    assert {"train_config.json", "README.md", *hub.REQUIRED_FILES} <= snapshot_files(hub_cache, REPO_ID)
    assert torch.equal(actions_of(REPO_ID), actions_of(save_local_checkpoint(policy, tmp_path / "local")))
    card = (hub_cache / f"models--{REPO_ID.replace('/', '--')}").rglob("README.md").__next__().read_text()
    push_bar = next(t for t in ENV_CONFIGS if "push_bar" in t)
    assert f"--env.type={push_bar} " in card, "the card must name the task the run's dataset came from"
    assert card.count("lerobot-eval --policy.path=") == 2, "one task: its eval command and its ablation"


def test_scout_push_uploads_an_existing_checkpoint(hub_cache: Path, tmp_path: Path) -> None:
    local = save_local_checkpoint(weighted_policy(seed=4), tmp_path / "run" / "checkpoints" / "last" / "pretrained_model")
    (tmp_path / "eval_info.json").write_text(json.dumps({"overall": {"pc_success": 62.5, "n_episodes": 8}}))
    hub.push_main([str(tmp_path / "run"), REPO_ID, "--env-type", ENV_TYPE, "--eval-info", str(tmp_path / "eval_info.json")])
    assert set(hub.REQUIRED_FILES) | {"README.md"} <= snapshot_files(hub_cache, REPO_ID)
    assert not (local / "README.md").exists(), "scout-push must not write into the checkpoint"
    assert torch.equal(actions_of(REPO_ID), actions_of(local))
    card = ModelCard.load(next((hub_cache / f"models--{REPO_ID.replace('/', '--')}").rglob("README.md")))
    assert card.data.eval_results[0].metric_value == 62.5 and "| 62.5 | 8 |" in card.content


def test_scout_push_refuses_an_incomplete_checkpoint(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """The folder `HubMixin.push_to_hub` would upload (no processors) is a user error: one line, exit 2."""
    folder = tmp_path / "incomplete"
    weighted_policy(seed=1).save_pretrained(folder)
    with pytest.raises(SystemExit) as exit_info:
        hub.push_main([str(folder), REPO_ID])
    stderr = capsys.readouterr().err
    assert exit_info.value.code == 2, stderr
    assert stderr.count("\n") == 1 and "policy_preprocessor.json" in stderr, stderr


def test_push_dataset_card_documents_the_contract(hub_cache: Path, tmp_path: Path) -> None:
    from lerobot_scout.converters.lerobot_writer import write_dataset

    root = write_dataset(generate_episodes(2, seed=0, num_points=32, attempts=3), tmp_path / "data", "local/x", 32, 3,
                         progress=False)
    hub.push_dataset(root, "user/scout-data")
    files = snapshot_files(hub_cache, "user/scout-data", repo_type="dataset")
    assert {"meta/info.json", "README.md"} <= files and any(f.startswith("data/") for f in files)
    card = next((hub_cache / "datasets--user--scout-data").rglob("README.md")).read_text()
    assert "**expert label**" in card and "observation.environment_state` | (2, 32, 3)" in card
    assert "scout-viz --root" in card and "[More Information Needed]" not in card


def test_scout_convert_push_to_hub_flag(hub_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture) -> None:
    from lerobot_scout.converters import convert

    recordings = tmp_path / "recordings"
    recordings.mkdir()
    for i, episode in enumerate(generate_episodes(2, seed=1, num_points=32, attempts=3)):
        episode.save_npz(recordings / f"episode_{i}.npz")
    monkeypatch.setattr(sys, "argv", ["scout-convert", "--input", str(recordings), "--root", str(tmp_path / "local"),
                                      "--push-to-hub"])
    with pytest.raises(SystemExit) as exit_info:  # no Hub repo id: refused before anything is written
        convert.main()
    stderr = capsys.readouterr().err
    assert exit_info.value.code == 2 and stderr.count("\n") == 1 and "--repo-id USER/NAME" in stderr, stderr
    assert not (tmp_path / "local").exists()
    monkeypatch.setattr(sys, "argv", [*sys.argv[:-1], "--repo-id", "user/recorded", "--push-to-hub"])
    convert.main()
    assert "meta/info.json" in snapshot_files(hub_cache, "user/recorded", repo_type="dataset")


def test_card_results_from_a_benchmark_report(tmp_path: Path) -> None:
    """Only this policy type's done cells on the card's task enter the card."""
    from lerobot_scout.benchmark.harness import METHODS

    task = next(t for t, (_, env_type) in TASKS.items() if env_type == ENV_TYPE)
    other_task = next(t for t, (_, env_type) in TASKS.items() if env_type != ENV_TYPE)
    baseline = next(m for m, policy_type in METHODS.items() if policy_type not in (None, "scout"))
    done = {"status": "done", "n": 40, "mean_attempts": 3.25, "success_rate": 0.95}
    cells = {task: {"scout": done, baseline: {**done, "mean_attempts": 7.5}},
             other_task: {"scout": {**done, "mean_attempts": 9.0}}}
    (tmp_path / "results.json").write_text(json.dumps({"cells": cells}))
    rows = hub.load_eval_results(tmp_path / "results.json", [ENV_TYPE], "scout")
    assert [(r.env_type, r.value, r.n_episodes) for r in rows] == [(ENV_TYPE, 3.25, 40), (ENV_TYPE, 95.0, 40)]


def test_scout_generate_refuses_a_push_without_a_hub_repo_before_simulating(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    from lerobot_scout.converters import generate

    task = next(iter(TASKS))
    monkeypatch.setattr(generate, "generate_dataset", lambda *a, **k: pytest.fail("generated before refusing"))
    monkeypatch.setattr(sys, "argv", ["scout-generate", "--task", task, "--root", str(tmp_path / "d"), "--push-to-hub",
                                      "--repo-id", "local/scout"])
    with pytest.raises(SystemExit) as exit_info:
        generate.main()
    stderr = capsys.readouterr().err
    assert exit_info.value.code == 2 and stderr.count("\n") == 1 and "USER/NAME" in stderr, stderr
