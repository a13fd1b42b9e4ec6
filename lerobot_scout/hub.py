"""Hub sharing for every policy type of this plugin: a true model card, complete pushes, loading by repo id.

LeRobot 0.4.4 leaves two traps for a third-party policy (`../shared/notes/lerobot-0.4.4.md` 9.3):
`PreTrainedPolicy.generate_model_card` renders LeRobot's template, which for an unknown type says "Model type not
recognized" and shows ACT / so100 commands; and `policy.push_to_hub(repo)` (`HubMixin`) uploads only `config.json`
and `model.safetensors`, so `lerobot-eval --policy.path=repo` fails on the missing processors. `ScoutHubMixin`
fixes both for any policy class that lists it before `PreTrainedPolicy`; `push_checkpoint` (`scout-push`) uploads
an existing checkpoint directory. Every path goes through `upload_checkpoint`, which refuses an incomplete folder
and writes the card from `make_model_card`.

Pulling needs nothing of ours beyond the installed plugin: `lerobot-eval --policy.path=user/repo`, or
`load_checkpoint("user/repo")` in Python (the stock loaders, which also work offline from a populated cache).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from dataclasses import dataclass
from importlib import metadata, resources
from pathlib import Path
from tempfile import TemporaryDirectory
from typing import Any

from huggingface_hub import EvalResult, HfApi, ModelCard, ModelCardData

PLUGIN_DISTRIBUTION = "lerobot_policy_scout"
TEMPLATE_FILE = "scout_modelcard_template.md"
# The plugin is installed from its source tree (it is not on PyPI); LeRobot comes with it as a pinned dependency.
INSTALL_COMMAND = "# in a clone of the lerobot-scout repository\npip install ."
# Files of a loadable checkpoint; the processors' `*.safetensors` state files are named inside their JSON.
REQUIRED_FILES = ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json")
UPLOAD_PATTERNS = ["*.json", "*.safetensors", "*.md"]
CARD_TAGS = ("robotics", "lerobot", "scout", "point-cloud", "test-time-adaptation", "meta-learning")
# The paper's names of the policy types; anything else is named by its type.
POLICY_TITLES = {
    "scout": "SCOUT",
    "scout_raw_gmm": "Raw GMM baseline (SCOUT's policy head, no belief, no adaptation)",
    "scout_history_gmm": "History GMM baseline (the attempt history as direct input, no inner loop)",
    "scout_pearl": "PEARL-style baseline (a belief inferred by an encoder, no gradient adaptation)",
}
PAPER_TITLE = "Scouting the Dynamics Gap: Test-Time Policy Adaptation via Action-Outcome Feedback"
PROJECT_URL = "https://liy1shu.github.io/SCOUT/"
CITATION = f"""@misc{{li2026scout,
  title  = {{{PAPER_TITLE}}},
  author = {{Li, Yishu and Geng, Liyuan and Mao, Xinyi and Li, Amber and Held, David}},
  year   = {{2026}},
  note   = {{Preprint}},
  url    = {{{PROJECT_URL}}}
}}"""


class CheckpointError(ValueError):
    """A checkpoint folder (or push option) that cannot be used; the message names the folder or option and what
    is wrong."""


@dataclass
class EvalSummary:
    """One row of the card's results table (and one `model-index` entry)."""

    env_type: str
    metric: str
    value: float
    n_episodes: int


def package_version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "not installed"


def env_configs() -> dict[str, Any]:
    """The registered `--env.type=scout_*` config classes (imported late: LeRobot is heavy)."""
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    return ENV_CONFIGS


def _squash(text: str) -> str:
    return "".join(ch for ch in text.lower() if ch.isalnum())


def _dataset_task_strings(dataset_root: str | Path | None) -> list[str]:
    """The task strings of a local LeRobotDataset (`meta/tasks.parquet`), or none if there is no such folder."""
    if dataset_root is None:
        return []
    tasks_file = Path(dataset_root) / "meta" / "tasks.parquet"
    if not tasks_file.is_file():
        return []
    import pandas as pd

    table = pd.read_parquet(tasks_file)
    return [str(task) for task in table.index] + [str(v) for v in table.get("task", [])]


def infer_env_types(action_dim: int, dataset_repo_id: str | None = None, dataset_root: str | Path | None = None,
                    env_type: str | None = None) -> list[str]:
    """The `--env.type` values a checkpoint can be evaluated on, best guess first.

    An explicit scout env type wins; otherwise the env types with this action dimension, narrowed to the one whose
    name appears in the dataset's repo id, folder name or task strings (the generator writes the gym id as task).
    """
    configs = env_configs()
    if env_type is not None:
        if env_type not in configs:
            raise CheckpointError(f"env_type must be one of {sorted(configs)}, got {env_type!r}")
        return [env_type]
    candidates = [name for name, config in configs.items() if config.action_dim == action_dim]
    if len(candidates) <= 1:
        return candidates
    hints = [_squash(h) for h in (dataset_repo_id, str(dataset_root) if dataset_root else None) if h]
    hints += [_squash(task) for task in _dataset_task_strings(dataset_root)]
    matches = [name for name in candidates if any(_squash(name.removeprefix("scout_")) in hint for hint in hints)]
    return matches if len(matches) == 1 else candidates


def load_eval_results(path: str | Path, env_types: list[str], policy_type: str) -> list[EvalSummary]:
    """Results for the card from `lerobot-eval`'s `eval_info.json` (its `overall` block, for `env_types[0]`), from
    `scout-benchmark`'s `results.json` (the done cells of this policy type on `env_types`), or from a JSON list of
    `{"env_type", "metric", "value", "n_episodes"}` rows."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise CheckpointError(f"{path}: not a readable JSON file ({error})") from error
    if isinstance(data, dict) and "overall" in data:
        overall = data["overall"]
        missing = [k for k in ("pc_success", "n_episodes") if k not in overall]
        if missing:
            raise CheckpointError(f"{path}: key 'overall' lacks {missing}; expected lerobot-eval's eval_info.json")
        return [EvalSummary(env_types[0], "success within the episode (%)", round(float(overall["pc_success"]), 2),
                            int(overall["n_episodes"]))]
    if isinstance(data, dict) and "cells" in data:
        from lerobot_scout.benchmark.harness import METHODS
        from lerobot_scout.envs import MAX_ATTEMPTS, TASKS

        rows = []
        for task, methods in data["cells"].items():
            env_type = TASKS[task][1] if task in TASKS else None
            for method, cell in methods.items():
                if env_type in env_types and METHODS.get(method) == policy_type and cell.get("status") == "done":
                    rows += [EvalSummary(env_type, "mean attempts to success (exact count)",
                                         round(float(cell["mean_attempts"]), 2), int(cell["n"])),
                             EvalSummary(env_type, f"success within {MAX_ATTEMPTS} attempts (%)",
                                         round(100 * float(cell["success_rate"]), 1), int(cell["n"]))]
        if not rows:
            raise CheckpointError(f"{path}: no done '{policy_type}' cell for {env_types} in this benchmark report")
        return rows
    if isinstance(data, list):
        rows = []
        for i, row in enumerate(data):
            missing = [k for k in ("env_type", "metric", "value", "n_episodes") if not isinstance(row, dict) or k not in row]
            if missing:
                raise CheckpointError(f"{path}: row {i} lacks {missing}")
            rows.append(EvalSummary(str(row["env_type"]), str(row["metric"]), float(row["value"]), int(row["n_episodes"])))
        return rows
    raise CheckpointError(f"{path}: expected lerobot-eval's eval_info.json (with 'overall'), scout-benchmark's "
                          "results.json (with 'cells') or a list of result rows, "
                          f"got a JSON {type(data).__name__}")


def _description(config: Any) -> str:
    """The config class's docstring summary: each policy type documents itself there."""
    doc = (type(config).__doc__ or "").strip()
    return doc.split("\n\n")[0].replace("\n", " ").strip() or f"The `{config.type}` policy of lerobot-scout."


def make_model_card(config: Any, repo_id: str, dataset_repo_id: str | None = None,
                    dataset_root: str | Path | None = None, env_type: str | None = None,
                    eval_results: list[EvalSummary] | None = None, license: str | None = None,
                    tags: list[str] | None = None) -> ModelCard:
    """The card of a checkpoint of any lerobot-scout policy type, rendered from our own template.

    `config` is the checkpoint's policy config; the point count and action size come from it, so the evaluation
    commands match what the checkpoint accepts.
    """
    from lerobot.utils.constants import ACTION

    action_dim = config.output_features[ACTION].shape[0]
    num_points = config.num_points
    env_types = infer_env_types(action_dim, dataset_repo_id, dataset_root, env_type)
    base = f"lerobot-eval --policy.path={repo_id} --env.type={{env_type}} --env.num_points={num_points} " \
           f"--eval.n_episodes=50 --policy.device=cpu"
    eval_commands = [base.format(env_type=name) for name in env_types]
    ablation = [c + " --policy.adapt_belief=false" for c in eval_commands] if hasattr(config, "adapt_belief") else []
    hub_dataset = dataset_repo_id if dataset_repo_id and not dataset_repo_id.startswith("local/") else None
    results = list(eval_results or [])
    card_data = ModelCardData(
        license=license or getattr(config, "license", None) or "apache-2.0",
        library_name="lerobot",
        pipeline_tag="robotics",
        tags=sorted(set(CARD_TAGS) | {config.type} | set(tags or []) | set(getattr(config, "tags", None) or [])),
        datasets=hub_dataset,
        model_name=repo_id.split("/")[-1],
        eval_results=[
            EvalResult(task_type="robotics", dataset_type=r.env_type, dataset_name=r.env_type, metric_type=r.metric,
                       metric_value=r.value) for r in results
        ] or None,
    )
    template = resources.files("lerobot_scout").joinpath("templates", TEMPLATE_FILE).read_text(encoding="utf-8")
    return ModelCard.from_template(
        card_data,
        template_str=template,
        title=f"{POLICY_TITLES.get(config.type, config.type)}: `{repo_id}`",
        description=_description(config),
        policy_type=config.type,
        repo_id=repo_id,
        dataset_repo_id=dataset_repo_id,
        num_points=num_points,
        action_dim=action_dim,
        action_meaning="a contact point in metres" if action_dim == 3 else "a contact point in metres and a unit direction",
        install_command=INSTALL_COMMAND,
        env_types=env_types,
        eval_commands=eval_commands,
        ablation_commands=ablation,
        results=results,
        lerobot_version=package_version("lerobot"),
        plugin_version=package_version(PLUGIN_DISTRIBUTION),
        citation=CITATION,
    )


def check_checkpoint_folder(folder: Path) -> None:
    """Raise `CheckpointError` unless `folder` holds everything `lerobot-eval --policy.path` loads."""
    if not folder.is_dir():
        raise CheckpointError(f"checkpoint folder {folder} does not exist")
    missing = [name for name in REQUIRED_FILES if not (folder / name).is_file()]
    for name in ("policy_preprocessor.json", "policy_postprocessor.json"):
        if (folder / name).is_file():
            steps = json.loads((folder / name).read_text()).get("steps", [])
            missing += [s["state_file"] for s in steps if s.get("state_file") and not (folder / s["state_file"]).is_file()]
    if missing:
        raise CheckpointError(f"checkpoint folder {folder} lacks {missing}; expected a LeRobot pretrained_model "
                              f"folder ({', '.join(REQUIRED_FILES)} and the processors' state files)")


def resolve_checkpoint_folder(path: str | Path) -> Path:
    """Accept a `pretrained_model` folder, a step folder holding one, or a training `--output_dir`."""
    path = Path(path)
    for candidate in (path, path / "pretrained_model", path / "checkpoints" / "last" / "pretrained_model"):
        if (candidate / "config.json").is_file():
            return candidate
    return path


def _train_config_hints(folder: Path) -> dict[str, Any]:
    """Dataset repo id / root and env type recorded by `lerobot-train` in `train_config.json`, if present."""
    path = folder / "train_config.json"
    if not path.is_file():
        return {}
    data = json.loads(path.read_text())
    dataset = data.get("dataset") or {}
    env = data.get("env") or {}
    return {"dataset_repo_id": dataset.get("repo_id"), "dataset_root": dataset.get("root"),
            "env_type": env.get("type") if str(env.get("type", "")).startswith("scout_") else None}


def checkpoint_card(folder: Path, repo_id: str, env_type: str | None = None, eval_info: str | Path | None = None,
                    dataset_repo_id: str | None = None, dataset_root: str | Path | None = None,
                    card_kwargs: dict[str, Any] | None = None) -> ModelCard:
    """The card of a checkpoint folder: its config, plus what `train_config.json` recorded about the run."""
    from lerobot.configs.policies import PreTrainedConfig

    config = PreTrainedConfig.from_pretrained(folder)
    hints = _train_config_hints(folder)
    env_type = env_type or hints.get("env_type")
    dataset_repo_id = dataset_repo_id or hints.get("dataset_repo_id")
    dataset_root = dataset_root or hints.get("dataset_root")
    results = None
    if eval_info is not None:
        env_types = infer_env_types(config.output_features["action"].shape[0], dataset_repo_id, dataset_root, env_type)
        results = load_eval_results(eval_info, env_types, config.type)
    return make_model_card(config, repo_id, dataset_repo_id, dataset_root, env_type, results, **(card_kwargs or {}))


def upload_checkpoint(folder: Path, repo_id: str, *, token: str | None = None, private: bool | None = None,
                      branch: str | None = None, create_pr: bool | None = None, commit_message: str | None = None,
                      **card_options: Any) -> str:
    """Write the card into `folder` (a scratch copy of a checkpoint) and upload it in one commit; returns the
    commit URL. Refuses a folder that would not load with `lerobot-eval --policy.path`. `card_options` go to
    `checkpoint_card`."""
    check_checkpoint_folder(folder)
    api = HfApi(token=token)
    repo_id = api.create_repo(repo_id=repo_id, private=private, exist_ok=True).repo_id
    card = checkpoint_card(folder, repo_id, **card_options)
    card.save(str(folder / "README.md"))
    return api.upload_folder(repo_id=repo_id, repo_type="model", folder_path=folder, revision=branch,
                             create_pr=create_pr, allow_patterns=UPLOAD_PATTERNS,
                             commit_message=commit_message or "Upload checkpoint: model, processors and card")


def push_checkpoint(checkpoint: str | Path, repo_id: str, **kwargs: Any) -> str:
    """Upload an existing checkpoint folder (see `resolve_checkpoint_folder`) with a card; `kwargs` go to
    `upload_checkpoint`. The checkpoint itself is not modified (the card is written into a copy)."""
    folder = resolve_checkpoint_folder(checkpoint)
    check_checkpoint_folder(folder)
    with TemporaryDirectory(ignore_cleanup_errors=True) as tmp:
        staged = Path(tmp) / "checkpoint"
        staged.mkdir()
        for pattern in UPLOAD_PATTERNS[:2]:
            for file in folder.glob(pattern):
                shutil.copy2(file, staged / file.name)
        return upload_checkpoint(staged, repo_id, **kwargs)


def load_checkpoint(path_or_repo: str | Path, device: str | None = None) -> tuple[Any, Any, Any]:
    """(policy, preprocessor, postprocessor) of a checkpoint folder or Hub repo id, with the stock loaders
    (the same ones `lerobot-eval --policy.path` uses); `device` overrides the saved one."""
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    source = str(path_or_repo)
    config = PreTrainedConfig.from_pretrained(source)
    if device is not None:
        config.device = device
    policy = get_policy_class(config.type).from_pretrained(source, config=config, strict=True)
    overrides = {"device_processor": {"device": config.device}}
    preprocessor, postprocessor = make_pre_post_processors(config, pretrained_path=source,
                                                           preprocessor_overrides=overrides)
    return policy, preprocessor, postprocessor


DATASET_TAGS = ["scout", "point-cloud", "test-time-adaptation", "mujoco"]
DATASET_DESCRIPTION = """Meta-training data for lerobot-scout, a LeRobot plugin of [SCOUT]({project_url}): every episode is one
task instance with one hidden physical value and one frame per attempt. Features follow the lerobot-scout interaction
contract ({num_points} points per cloud, {action_dim}-D actions):

| key | shape | content |
|---|---|---|
| `observation.environment_state` | (2, {num_points}, 3) | `[0]` the current scene's object points (world frame, metres); `[1]` the outcome of the previous attempt (the post-action cloud, or for the door the flow of the previous scene's points); zeros before the first attempt |
| `observation.state` | ({state_dim},) | the previous *executed* action, then 1.0 if `[1]` holds an outcome (0.0 at the first frame) |
| `action` | ({action_dim},) | the **expert label**: the privileged expert action for the current scene, the training target, not the action that was executed (that one is in the next frame's `observation.state`) |
| `next.reward`, `next.success` | (1,) | reward (0 success, -1 failure) and success of the attempt executed from this frame |
| `hidden_param` | (1,) | the hidden value (centre of mass offset, friction, mechanism or door mode index), for probes and plots only; never a policy input |

Point clouds are rank-3 float features, which the Hub's dataset viewer does not show: view an episode with
`scout-viz --root DATASET_FOLDER --episode 0` (rerun). Train with `lerobot-train --policy.type=scout
--dataset.repo_id={repo_id} --policy.num_points={num_points}`."""


def check_hub_dataset_id(repo_id: str | None) -> None:
    """Refuse, before any long job starts, a push to no repo or to the `local/...` ids used for datasets on disk."""
    if not repo_id or repo_id.count("/") != 1 or repo_id.startswith("local/"):
        raise CheckpointError(f"--push-to-hub needs --repo-id USER/NAME (a Hub dataset id), got {repo_id!r}")


def push_dataset(root: str | Path, repo_id: str, *, private: bool = False, branch: str | None = None) -> None:
    """Upload a SCOUT LeRobotDataset folder with LeRobot's `LeRobotDataset.push_to_hub`, whose card documents the
    interaction contract and that `action` is the expert label."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    check_hub_dataset_id(repo_id)
    dataset = LeRobotDataset(repo_id, root=root)
    features = dataset.meta.features
    num_points = features["observation.environment_state"]["shape"][1]
    action_dim = features["action"]["shape"][0]
    description = DATASET_DESCRIPTION.format(num_points=num_points, action_dim=action_dim, state_dim=action_dim + 1,
                                             repo_id=repo_id, project_url=PROJECT_URL)
    dataset.push_to_hub(branch=branch, tags=DATASET_TAGS, private=private, push_videos=False,
                        dataset_description=description, url=PROJECT_URL, paper=PAPER_TITLE,
                        citation_bibtex=CITATION)


class ScoutHubMixin:
    """Put before `PreTrainedPolicy` in a policy's bases: its card is ours and every push is loadable.

    `push_to_hub` saves the model *and* both processors (given, or rebuilt from the config where normalisation is
    the identity, so nothing depends on dataset statistics) and the card, in one commit. `push_model_to_hub` (what
    `lerobot-train --policy.repo_id=...` calls; it pushes the processors right after) writes the same card, using
    the training run's dataset and env to pick the evaluation command.
    """

    def generate_model_card(self, dataset_repo_id: str, model_type: str, license: str | None,
                            tags: list[str] | None) -> ModelCard:
        repo_id = getattr(self.config, "repo_id", None) or f"{model_type}-checkpoint"
        return make_model_card(self.config, repo_id, dataset_repo_id=dataset_repo_id, license=license, tags=tags)

    def _default_processors(self) -> tuple[Any, Any]:
        from lerobot.configs.types import NormalizationMode
        from lerobot.policies.factory import make_pre_post_processors

        features = {**self.config.input_features, **self.config.output_features}
        modes = {self.config.normalization_mapping.get(f.type.value, NormalizationMode.IDENTITY) for f in features.values()}
        if modes - {NormalizationMode.IDENTITY}:
            raise CheckpointError(
                f"this {self.config.type} policy normalises {sorted(m.value for m in modes)} with dataset statistics, "
                "which a push cannot rebuild; pass preprocessor= and postprocessor= (from make_pre_post_processors("
                "config, dataset_stats=...)) or push the training checkpoint with `scout-push CHECKPOINT REPO_ID`")
        return make_pre_post_processors(self.config)

    def push_to_hub(self, repo_id: str, *, commit_message: str | None = None, private: bool | None = None,
                    token: str | None = None, branch: str | None = None, create_pr: bool | None = None,
                    card_kwargs: dict[str, Any] | None = None, preprocessor: Any = None, postprocessor: Any = None,
                    env_type: str | None = None, eval_info: str | Path | None = None,
                    dataset_repo_id: str | None = None, allow_patterns: Any = None, ignore_patterns: Any = None,
                    delete_patterns: Any = None) -> str:
        """Upload model, processors and card in one commit; returns the commit URL. `HubMixin.push_to_hub`'s
        file patterns are refused: a partial upload is exactly what this prevents."""
        patterns = {"allow_patterns": allow_patterns, "ignore_patterns": ignore_patterns,
                    "delete_patterns": delete_patterns}
        if any(value is not None for value in patterns.values()):
            given = sorted(k for k, v in patterns.items() if v is not None)
            raise ValueError(f"push_to_hub uploads the whole checkpoint (model, processors, card); got {given}")
        if (preprocessor is None) != (postprocessor is None):
            raise ValueError("pass both preprocessor and postprocessor, or neither")
        if preprocessor is None:
            preprocessor, postprocessor = self._default_processors()
        with TemporaryDirectory(ignore_cleanup_errors=True) as tmp:
            folder = Path(tmp) / "checkpoint"
            self.save_pretrained(folder)
            preprocessor.save_pretrained(folder)
            postprocessor.save_pretrained(folder)
            return upload_checkpoint(folder, repo_id, token=token, private=private, branch=branch,
                                     create_pr=create_pr, commit_message=commit_message, env_type=env_type,
                                     eval_info=eval_info, dataset_repo_id=dataset_repo_id, card_kwargs=card_kwargs)

    def push_model_to_hub(self, cfg: Any, peft_model: Any = None) -> None:
        """`lerobot-train`'s end-of-training push: weights, configs and our card (LeRobot pushes the processors
        into the same repo right after)."""
        if peft_model is not None:
            return super().push_model_to_hub(cfg, peft_model=peft_model)
        api = HfApi()
        repo_id = api.create_repo(repo_id=self.config.repo_id, private=self.config.private, exist_ok=True).repo_id
        with TemporaryDirectory(ignore_cleanup_errors=True) as tmp:
            folder = Path(tmp) / "checkpoint"
            self.save_pretrained(folder)
            cfg.save_pretrained(folder)  # train_config.json: the card reads the dataset and env from it
            checkpoint_card(folder, repo_id).save(str(folder / "README.md"))
            api.upload_folder(repo_id=repo_id, repo_type="model", folder_path=folder, allow_patterns=UPLOAD_PATTERNS,
                              commit_message="Upload policy weights, train config and card")


def _parse_push_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="scout-push",
        description="Upload a lerobot-scout checkpoint folder (model, processors, train config) with a model card.")
    parser.add_argument("checkpoint", type=Path,
                        help="a pretrained_model folder, a checkpoint step folder or a lerobot-train --output_dir")
    parser.add_argument("repo_id", help="Hub model repo, e.g. user/scout-pick-bar")
    parser.add_argument("--env-type", default=None, help="the --env.type it was trained for (default: inferred)")
    parser.add_argument("--eval-info", type=Path, default=None,
                        help="results for the card: lerobot-eval's eval_info.json or scout-benchmark's results.json")
    parser.add_argument("--private", action="store_true", help="create the repo as private")
    parser.add_argument("--branch", default=None, help="branch to push to (default: main)")
    parser.add_argument("--commit-message", default=None)
    parser.add_argument("--print-card", action="store_true", help="print the card and upload nothing")
    return parser.parse_args(argv)


def push_main(argv: list[str] | None = None) -> None:
    """`scout-push CHECKPOINT REPO_ID`: user errors are one line on stderr and exit status 2."""
    from huggingface_hub.errors import HfHubHTTPError, LocalTokenNotFoundError

    args = _parse_push_args(argv)
    try:
        if args.env_type is not None:
            infer_env_types(0, env_type=args.env_type)
        if args.print_card:
            folder = resolve_checkpoint_folder(args.checkpoint)
            check_checkpoint_folder(folder)
            print(checkpoint_card(folder, args.repo_id, args.env_type, args.eval_info).content)
            return
        url = push_checkpoint(args.checkpoint, args.repo_id, private=args.private or None, branch=args.branch,
                              commit_message=args.commit_message, env_type=args.env_type, eval_info=args.eval_info)
    except CheckpointError as error:
        print(f"scout-push: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    except LocalTokenNotFoundError:
        print("scout-push: error: not logged in to the Hugging Face Hub; run `hf auth login` or set HF_TOKEN",
              file=sys.stderr)
        raise SystemExit(2) from None
    except HfHubHTTPError as error:
        print(f"scout-push: error: the Hub refused the upload: {str(error).splitlines()[0]}", file=sys.stderr)
        raise SystemExit(1) from None
    print(f"pushed {resolve_checkpoint_folder(args.checkpoint)} to {url}")
