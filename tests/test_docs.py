"""The README as a newcomer uses it: its cheap command blocks run as written, its checkable claims match the code.

Every `bash` / `python` block of README.md runs here, in order, in one scratch folder, unless its first line is
a marker: `# takes about <time> on 2 cores` (too slow: its commands are parsed and their flags checked instead)
or `# system set-up ...` (apt, venv). A checkpoint stands in for the README's `lerobot-train` output, built with
that command's own policy settings. Gym ids, env types and dataset ids are read from the code, never typed here.
"""

from __future__ import annotations

import dataclasses
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest
from packaging.requirements import Requirement

import lerobot_scout.envs as scout_envs
from lerobot_scout import headless

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
CONTRACT = (ROOT / "docs" / "interaction_contract.md").read_text()
SLOW_MARKER = re.compile(r"# takes about \d+(\.\d+)? (s|min|h) on 2 cores")
SETUP_MARKER = "# system set-up"
RUN_LANGUAGES = ("bash", "python")
OTHER_LANGUAGES = ("bibtex",)
# Blocks that claim to work without LeRobot run with a finder that refuses to import it.
NO_LEROBOT_CLAIM = "need no LeRobot"
LEROBOT_BLOCKER = """
import importlib.abc, sys
class _RefuseLeRobot(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "lerobot" or name.startswith("lerobot."):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)", name=name)
sys.meta_path.insert(0, _RefuseLeRobot())
"""
BLOCK_TIMEOUT_S = 120


@dataclasses.dataclass
class Block:
    language: str
    code: str
    line: int

    @property
    def marker(self) -> str | None:
        first = self.code.lstrip().splitlines()[0] if self.code.strip() else ""
        return first if SLOW_MARKER.match(first) or first.startswith(SETUP_MARKER) else None


def readme_blocks() -> list[Block]:
    blocks = []
    for match in re.finditer(r"^```(\w*)\n(.*?)^```", README, flags=re.M | re.S):
        blocks.append(Block(match.group(1), match.group(2), README[: match.start()].count("\n") + 1))
    return blocks


def section(title: str, text: str = README) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert match, f"README has no section '## {title}'"
    return match.group(1)


@dataclasses.dataclass
class Command:
    env: dict[str, str]  # the leading VAR=value assignments
    argv: list[str]


def commands(block: Block) -> list[Command]:
    """The block's shell commands: comments dropped, `\\` continuations joined, `&&` chains split."""
    if block.language != "bash":
        return []
    text = re.sub(r"\\\n", " ", block.code)
    result = []
    for line in text.splitlines():
        line = "" if line.lstrip().startswith("#") else line.split(" #")[0].strip()
        for part in filter(None, (p.strip() for p in line.split("&&"))):
            argv, env = shlex.split(part), {}
            while argv and re.fullmatch(r"[A-Z_]+=\S*", argv[0]):
                key, value = argv.pop(0).split("=", 1)
                env[key] = value
            if argv:
                result.append(Command(env, argv))
    return result


def all_commands(program: str, slow_only: bool = False) -> list[Command]:
    return [command for block in readme_blocks() if block.marker or not slow_only
            for command in commands(block) if command.argv[0] == program]


def slow_commands(program: str) -> list[list[str]]:
    return [command.argv for command in all_commands(program, slow_only=True)]


def markdown_table(text: str, first_header: str) -> list[dict[str, str]]:
    """Rows of the first table whose header starts with `first_header`, as header -> cell."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_header:
            rows = []
            for row in lines[i + 2:]:
                if not row.startswith("|"):
                    break
                rows.append(dict(zip(cells, (c.strip() for c in row.strip().strip("|").split("|")))))
            return rows
    raise AssertionError(f"no table with first column '{first_header}'")


def block_env() -> dict[str, str]:
    scripts = str(Path(sys.executable).parent)
    return {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled",
            "PATH": os.pathsep.join([scripts, os.environ.get("PATH", "")]), "OMP_NUM_THREADS": "1"}


def parse_lerobot_config(config_class: type, argv: list[str], monkeypatch: pytest.MonkeyPatch):
    """Parse a lerobot-train / lerobot-eval argv as the CLI does (plugins, `--policy.path`), without running it.

    draccus reads every field's docstring from the source for the help text (about 20 s for lerobot-train's
    config); only the help needs it, so it is skipped here."""
    from draccus.wrappers import docstring
    from lerobot.configs import parser

    monkeypatch.setattr(docstring, "get_attribute_docstring", lambda *args, **kwargs: docstring.AttributeDocString())

    def entry(cfg):
        return cfg

    entry.__annotations__ = {"cfg": config_class}
    monkeypatch.setattr(sys, "argv", argv)
    return parser.wrap()(entry)()


def readme_train_config(monkeypatch: pytest.MonkeyPatch):
    from lerobot.configs.train import TrainPipelineConfig

    (train,) = slow_commands("lerobot-train")
    return train, parse_lerobot_config(TrainPipelineConfig, train, monkeypatch)


def write_stand_in_checkpoint(train_config, env_type: str, num_points: int) -> Path:
    """An untrained checkpoint where the README's lerobot-train writes its last one, with that command's policy
    config, so the README's eval command and own-loop snippet load what training would have written."""
    from lerobot.envs.utils import env_to_policy_features
    from lerobot.configs.types import FeatureType

    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS
    from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy
    from lerobot_scout.policies.scout.processor_scout import make_scout_pre_post_processors

    policy_config = train_config.policy
    features = env_to_policy_features(ENV_CONFIGS[env_type](num_points=num_points))
    policy_config.input_features = {k: f for k, f in features.items() if f.type is not FeatureType.ACTION}
    policy_config.output_features = {k: f for k, f in features.items() if f.type is FeatureType.ACTION}
    checkpoint = Path(train_config.output_dir) / "checkpoints" / "last" / "pretrained_model"
    ScoutPolicy(policy_config).save_pretrained(checkpoint)
    for pipeline in make_scout_pre_post_processors(policy_config):
        pipeline.save_pretrained(checkpoint)
    return checkpoint


def flag_value(argv: list[str], flag: str) -> str:
    values = [a.split("=", 1)[1] for a in argv if a.startswith(f"{flag}=")]
    values += [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == flag]
    assert len(values) == 1, f"{' '.join(argv)}: expected one {flag}"
    return values[0]


# -- the blocks run ---------------------------------------------------------------------------------------


def test_every_block_is_run_or_marked() -> None:
    blocks = readme_blocks()
    assert blocks, "README has no fenced blocks"
    for block in blocks:
        assert block.language in RUN_LANGUAGES + OTHER_LANGUAGES, (
            f"README line {block.line}: block language '{block.language}' is neither run ({RUN_LANGUAGES}) nor "
            f"known to be no command ({OTHER_LANGUAGES})")
        first = block.code.lstrip().splitlines()[0]
        if first.startswith("# takes") or first.startswith("# system"):
            assert block.marker, f"README line {block.line}: malformed marker {first!r} (want '# takes about 5 min " \
                                 f"on 2 cores' or '{SETUP_MARKER} ...')"


def test_cheap_blocks_run_as_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    train_argv, train_config = readme_train_config(monkeypatch)
    (eval_argv, *_) = slow_commands("lerobot-eval")
    write_stand_in_checkpoint(train_config, flag_value(eval_argv, "--env.type"), train_config.policy.num_points)
    cheap = [b for b in readme_blocks() if b.language in RUN_LANGUAGES and not b.marker]
    assert len(cheap) >= 4, "the README lost its runnable blocks (gym.make, your own data, scout-convert, own loop)"
    for block in cheap:
        if block.language == "bash":
            argv = ["bash", "-euo", "pipefail", "-c", block.code]
        else:
            prelude = LEROBOT_BLOCKER if NO_LEROBOT_CLAIM in block.code else ""
            argv = [sys.executable, "-c", prelude + block.code]
        result = subprocess.run(argv, cwd=tmp_path, env=block_env(), capture_output=True, text=True,
                                timeout=BLOCK_TIMEOUT_S)
        assert result.returncode == 0, (f"README block at line {block.line} failed (exit {result.returncode}):\n"
                                        f"{block.code}\n--- stdout\n{result.stdout[-3000:]}\n--- stderr\n"
                                        f"{result.stderr[-3000:]}")
    assert (tmp_path / "my_dataset" / "meta" / "info.json").is_file(), "the own-data example wrote no dataset"


def test_the_no_lerobot_block_would_notice_lerobot() -> None:
    """The blocker that backs the README's 'the envs need no LeRobot' really refuses LeRobot."""
    result = subprocess.run([sys.executable, "-c", LEROBOT_BLOCKER + "import lerobot.configs"],
                            capture_output=True, text=True, timeout=BLOCK_TIMEOUT_S)
    assert result.returncode != 0 and "blocked by the test" in result.stderr
    assert any(NO_LEROBOT_CLAIM in b.code for b in readme_blocks() if not b.marker), \
        "no runnable README block carries the 'need no LeRobot' claim"


# -- the slow commands, checked without running them -------------------------------------------------------


def console_script_help(program: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> str:
    """`program --help`, run in this process through the entry point pyproject.toml declares for it."""
    import importlib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, function = scripts[program].split(":")
    monkeypatch.setattr(sys, "argv", [program, "--help"])
    with pytest.raises(SystemExit) as exited:
        getattr(importlib.import_module(module), function)()
    assert exited.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("program", ["scout-generate", "scout-convert"])
def test_our_cli_flags_exist(program: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    used = [command.argv for command in all_commands(program)]
    assert used, f"README shows no {program} command"
    help_text = console_script_help(program, monkeypatch, capsys)
    known = set(re.findall(r"(--[a-z][a-z0-9-]*)", help_text))
    for argv in used:
        unknown = [a.split("=")[0] for a in argv[1:] if a.startswith("--") and a.split("=")[0] not in known]
        assert not unknown, f"README: `{' '.join(argv)}` uses flags {unknown} that `{program} --help` lacks"
        if "--task" in argv:
            assert flag_value(argv, "--task") in scout_envs.TASKS


def test_train_and_eval_commands_parse(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from lerobot.configs.eval import EvalPipelineConfig

    monkeypatch.chdir(tmp_path)
    train_argv, train_config = readme_train_config(monkeypatch)
    train_config.validate()
    assert train_config.policy.type == "scout"
    assert "--steps" in {a.split("=")[0] for a in train_argv}, "lerobot-train without --steps runs 100 000 steps"
    assert train_config.policy.push_to_hub is False
    (generate,) = slow_commands("scout-generate")
    assert str(train_config.dataset.root) == flag_value(generate, "--root"), "train reads another folder"
    assert train_config.policy.num_points == int(flag_value(generate, "--num-points"))

    evals = all_commands("lerobot-eval", slow_only=True)
    assert evals, "README shows no lerobot-eval command"
    checkpoint = write_stand_in_checkpoint(train_config, flag_value(evals[0].argv, "--env.type"),
                                           train_config.policy.num_points)
    for command in evals:
        argv = command.argv
        policy_path = flag_value(argv, "--policy.path")
        if policy_path.startswith("checkpoints/"):  # a shipped checkpoint: it must be in the repository
            assert (ROOT / policy_path / "config.json").exists(), f"README evaluates {policy_path}, not shipped"
            argv = [f"--policy.path={ROOT / policy_path}" if a.startswith("--policy.path=") else a for a in argv]
        else:
            assert Path(policy_path) == checkpoint, "eval loads another checkpoint than trained"
        assert command.env.get("MUJOCO_GL") == "egl", f"lerobot-eval needs MUJOCO_GL=egl headless: {argv}"
        config = parse_lerobot_config(EvalPipelineConfig, argv, monkeypatch)
        assert config.env.num_points == config.policy.num_points, "--env.num_points differs from the checkpoint's"
        assert config.env.type in {env_type for _, env_type in scout_envs.TASKS.values()}


def test_every_config_flag_in_the_readme_exists() -> None:
    from lerobot.configs.default import DatasetConfig, EvalConfig

    from lerobot_scout.envs.lerobot_config import ScoutEnvConfig
    from lerobot_scout.policies.scout.configuration_scout import ScoutConfig

    cli_only = {"path", "type", "discover_packages_path"}
    fields = {"policy": ScoutConfig, "env": ScoutEnvConfig, "eval": EvalConfig, "dataset": DatasetConfig}
    for group, config_class in fields.items():
        names = {f.name for f in dataclasses.fields(config_class)} | cli_only
        for used in set(re.findall(rf"--{group}\.(\w+)", README)):
            assert used in names, f"README uses --{group}.{used}, which {config_class.__name__} does not have"


def test_scripts_named_in_the_readme_exist() -> None:
    for script in set(re.findall(r"python ((?:examples|benchmarks)/\w+\.py)", README)):
        assert (ROOT / script).is_file(), f"README runs {script}, which does not exist"


def test_ci_runs_the_readme_test_command() -> None:
    (test_line,) = [l for b in readme_blocks() for l in b.code.splitlines() if "pytest" in l and not l.startswith("#")]
    ci_lines = [l.strip() for l in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_line.strip() in ci_lines, f".ci/run does not run the README's test command {test_line!r}"


def test_quick_start_installs_what_egl_needs() -> None:
    apt = [c.argv for b in readme_blocks() for c in commands(b) if c.argv[:3] == ["sudo", "apt-get", "install"]]
    assert apt, "the Quick start installs no apt packages"
    for package in (*headless.EGL_APT_PACKAGES, "python3-venv"):
        assert package in apt[0], f"the Quick start's apt-get install lacks {package}"
    quick_start = section("Quick start (fresh Debian 12, Python 3.11, CPU)")
    assert "python3 -m venv .venv" in quick_start and ". .venv/bin/activate" in quick_start


# -- claims the code can check ---------------------------------------------------------------------------


def default_dataset_ids(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """The repo id `scout-generate` writes when `--repo-id` is left out, per task (nothing is simulated)."""
    import types

    import numpy as np

    from lerobot_scout.converters import generate

    class Captured(Exception):
        pass

    def capture(episodes, root, repo_id, *args, **kwargs):
        raise Captured(repo_id)

    monkeypatch.setattr(generate, "generate_episode",
                        lambda *args, **kwargs: types.SimpleNamespace(action=np.zeros((2, 3), np.float32)))
    monkeypatch.setattr(generate, "write_dataset", capture)
    ids = {}
    for task in scout_envs.TASKS:
        with pytest.raises(Captured) as captured:
            generate.generate_dataset(task, Path("/nonexistent/never-written"), 1, workers=1, progress=False)
        ids[task] = captured.value.args[0]
    return ids


def test_task_map_matches_the_code(monkeypatch: pytest.MonkeyPatch) -> None:
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    env_types = {config_class().task: env_type for env_type, config_class in ENV_CONFIGS.items()}
    dataset_ids = default_dataset_ids(monkeypatch)
    rows = ["| gym id | `--env.type` | default `scout-generate` dataset id |", "|---|---|---|"]
    rows += [f"| `{scout_envs.NAMESPACE}/{task}` | `{env_types[task]}` | `{dataset_ids[task]}` |"
             for task in scout_envs.TASKS]
    expected = "\n".join(rows)
    found = re.search(r"<!-- task-map:start -->\n(.*?)\n<!-- task-map:end -->", README, flags=re.S)
    assert found, "README lost its task-map markers"
    if found.group(1) != expected:  # pytest.fail prints the whole replacement, an assert would truncate it
        pytest.fail(f"README's task map is stale; replace the lines between its markers with:\n{expected}")


def test_every_task_name_in_the_docs_exists() -> None:
    from lerobot.envs.configs import EnvConfig

    # The tasks' env types and any other env type this plugin registers (the robot env `scout_franka`).
    env_types = {env_type for _, env_type in scout_envs.TASKS.values()}
    env_types |= {name for name, cls in EnvConfig.get_known_choices().items() if cls.__module__.startswith("lerobot_scout.")}
    for name, text in (("README.md", README), ("docs/interaction_contract.md", CONTRACT)):
        for gym_id in re.findall(rf"{scout_envs.NAMESPACE}/([A-Za-z]+-v\d+)", text):
            assert gym_id in scout_envs.TASKS, f"{name} names the gym id {gym_id}, not in TASKS"
        for env_type in re.findall(r"--env\.type=(\w+)", text):
            assert env_type in env_types, f"{name} names --env.type={env_type}, not a registered env type"
        for task in re.findall(r"--task[ =]([^\s`]+)", text):
            assert task in scout_envs.TASKS, f"{name} passes --task {task}, not in TASKS"


def render_default(value: object) -> str:
    return value if isinstance(value, str) else repr(value)


def test_config_table_defaults_match_the_code() -> None:
    from lerobot_scout.policies.scout.configuration_scout import ScoutConfig

    defaults = {f.name: f.default for f in dataclasses.fields(ScoutConfig)}
    rows = markdown_table(section("Use it from LeRobot"), "field")
    assert len(rows) >= 8
    for row in rows:
        field = row["field"].strip("`")
        assert field in defaults, f"README documents --policy.{field}, which ScoutConfig lacks"
        assert row["default"] == render_default(defaults[field]), \
            f"README says {field} defaults to {row['default']}, the code to {defaults[field]!r}"


def test_presets_table_matches_the_code() -> None:
    from lerobot_scout.policies.base_config import MIN_GROUP_SIZE
    from lerobot_scout.policies.scout.configuration_scout import PRESETS, ScoutConfig

    rows = markdown_table(section("Use it from LeRobot"), "preset")
    assert {re.search(r"`(\w+)`", r["preset"]).group(1) for r in rows} == set(PRESETS)
    scout_fields = {f.name for f in dataclasses.fields(ScoutConfig)}
    for row in rows:
        name = re.search(r"`(\w+)`", row["preset"]).group(1)
        sizes = {k: v for k, v in PRESETS[name].items() if k in scout_fields}  # a config fills only its fields
        assert ("(default)" in row["preset"]) == (name == ScoutConfig.preset), f"preset {name}: '(default)' is wrong"
        groups = sizes["num_groups"]
        tokens = "one per point" if groups == 0 else f"{groups} groups of {sizes['group_size']} points" \
            if "group_size" in sizes else f"{groups} groups of max({MIN_GROUP_SIZE}, 2N/{groups}) points"
        assert row["tokens"] == tokens, f"preset {name}: README says tokens '{row['tokens']}', the code '{tokens}'"
        for column, cell in row.items():
            if column in sizes:
                assert int(cell) == sizes[column], f"preset {name}: README says {column}={cell}, code {sizes[column]}"
        assert set(sizes) - set(row) <= {"num_groups", "group_size"}, f"README's preset table lacks columns"
    assert all("num_points" not in sizes for sizes in PRESETS.values()), "a preset now sets num_points"


def test_versions_match_pyproject_and_the_install() -> None:
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    requirements = {Requirement(r).name: Requirement(r) for r in pyproject["project"]["dependencies"]}
    versions = section("Versions")
    for text in re.findall(r"`([a-z][\w-]*[<>=!~][^`]*)`", versions):
        written = Requirement(text)
        assert str(requirements[written.name].specifier) == str(written.specifier), \
            f"README says {text}, pyproject.toml says {requirements[written.name]}"
    for name, requirement in requirements.items():
        if any(spec.operator == "==" for spec in requirement.specifier):
            assert f"`{requirement}`" in versions, f"README's Versions does not state the exact pin {requirement}"
    verified_sentence = versions.split("`pyproject.toml`")[0]
    verified = dict(re.findall(r"(lerobot|torch|mujoco|gymnasium|numpy) (\d+(?:\.\d+)*)", verified_sentence))
    assert set(verified) == {"lerobot", "torch", "mujoco", "gymnasium", "numpy"}
    for name, written in verified.items():
        assert written in requirements[name].specifier, f"README's verified {name} {written} is outside the pin"
    for name in ("lerobot", "mujoco"):
        assert verified[name] == version(name), f"README says {name} {verified[name]}, installed {version(name)}"
    python = re.search(r"Python (3\.\d+)\.\d+", verified_sentence).group(1)
    assert python == f"{sys.version_info.major}.{sys.version_info.minor}"


def test_diagnostics_table_matches_the_training_logs() -> None:
    from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy

    from conftest import small_config, synthetic_batch

    config = small_config(dynamics_loss_weight=1.0)  # with the optional auxiliary term, which logs `dynamics`
    _, logs = ScoutPolicy(config).forward(synthetic_batch(2, config.history_length))
    found = re.search(r"<!-- diagnostics:start -->\n(.*?)\n<!-- diagnostics:end -->", README, flags=re.S)
    assert found, "README lost its diagnostics markers"
    documented = {row["key"].strip("`") for row in markdown_table(found.group(1), "key")}
    assert documented == set(logs), f"README documents {sorted(documented)}, forward logs {sorted(logs)}"


def test_contract_lists_every_key_lerobot_keeps() -> None:
    import inspect

    from lerobot.envs import utils

    kept = set(re.findall(r'if "(\w+)" in observations', inspect.getsource(utils.preprocess_observation)))
    sentence = re.search(r"keeps only the env keys (.*?) and silently drops", CONTRACT, flags=re.S)
    assert sentence, "the contract no longer says which env keys LeRobot keeps"
    assert set(re.findall(r"`(\w+)`", sentence.group(1))) == kept, f"LeRobot keeps {sorted(kept)}"


def test_relative_links_and_images_exist() -> None:
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if not re.match(r"\w+://", target):
            assert (ROOT / target).exists(), f"README links to {target}, which does not exist"


def test_licence_is_apache_everywhere() -> None:
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert pyproject["project"]["license"]["text"] == "Apache-2.0"
    licence = (ROOT / "LICENSE").read_text()
    assert licence.split()[:4] == ["Apache", "License", "Version", "2.0,"] and "END OF TERMS AND CONDITIONS" in licence
    assert "Apache-2.0" in section("Licence")


# -- the headless checks the Quick start relies on ------------------------------------------------------------


def test_main_job_names_the_apt_packages_when_egl_cannot_start(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture) -> None:
    import runpy

    workdir = tmp_path / "job"
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.setenv("__EGL_VENDOR_LIBRARY_FILENAMES", str(tmp_path / "no-vendor.json"))  # as without Mesa EGL
    monkeypatch.setattr(sys, "argv", ["main_job.py", "--workdir", str(workdir)])
    with pytest.raises(SystemExit) as exited:
        runpy.run_path(str(ROOT / "examples" / "main_job.py"), run_name="__main__")
    assert exited.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert all(package in lines[0] for package in headless.EGL_APT_PACKAGES), lines[0]
    assert not workdir.exists(), "the job started before checking EGL"


def test_rendering_works_here() -> None:
    assert headless.rendering_problem("egl") is None


def test_scripts_next_to_the_interpreter_are_put_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    scripts = Path(sys.executable).parent
    assert shutil.which("scout-generate") is None
    headless.put_scripts_on_path()
    assert Path(shutil.which("scout-generate")).parent == scripts
    headless.put_scripts_on_path()
    assert os.environ["PATH"].split(os.pathsep).count(str(scripts)) == 1


def test_outputs_table_names_what_the_main_job_writes() -> None:
    source = (ROOT / "examples" / "main_job.py").read_text()
    rows = markdown_table(section("Outputs and resources"), "path")
    names = [name.rstrip("/") for row in rows for name in re.findall(r"`([^`<]+)`", row["path"])]
    assert len(names) >= 4
    for name in names:
        assert f'"{name}"' in source, f"README lists {name} as a main-job output; examples/main_job.py never names it"


def generated_block(marker: str) -> str:
    match = re.search(rf"<!-- {marker}:start -->\n(.*?)\n<!-- {marker}:end -->", README, flags=re.S)
    assert match, f"README has no <!-- {marker}:start/end --> block"
    return match.group(1).strip()


def test_main_job_table_is_generated_from_the_committed_results() -> None:
    """Figures are never typed: the README's main-job table is the job's own rendering of its results.json."""
    result = subprocess.run([sys.executable, str(ROOT / "examples" / "main_job.py"), "--readme-table",
                             str(ROOT / "benchmarks" / "results" / "main_job")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert generated_block("main-job") == result.stdout.strip()


# Each README block printed by the harness: "... `scout-benchmark --readme-table DIR`:" right above the block.
HARNESS_BLOCKS = re.findall(r"`scout-benchmark --readme-table (\S+?)`:\n\n<!-- ([\w-]+):start -->", README)


def test_the_readme_names_the_folder_of_each_harness_table() -> None:
    markers = [marker for _, marker in HARNESS_BLOCKS]
    assert "benchmark" in markers, "README does not say which folder its benchmark table comes from"
    assert len(set(markers)) == len(markers), f"README blocks share a marker: {markers}"


@pytest.mark.parametrize("folder,marker", HARNESS_BLOCKS, ids=[marker for _, marker in HARNESS_BLOCKS])
def test_benchmark_table_is_generated_from_the_committed_cells(folder: str, marker: str) -> None:
    result = subprocess.run([sys.executable, "-m", "lerobot_scout.benchmark.cli", "--readme-table",
                             str(ROOT / folder)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert generated_block(marker) == result.stdout.strip()
