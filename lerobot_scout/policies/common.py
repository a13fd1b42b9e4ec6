"""What every policy type of this plugin shares at run time: the contract's input validation, per-env attempt
buffers, the finite-action guard and strict, checked checkpoint loading.

Inputs (docs/interaction_contract.md). `select_action` takes `observation.environment_state` (B, 2, N, 3) and
`observation.state` (B, A+1), or one unbatched robot's (2, N, 3) and (A+1,); `forward` takes the training windows
(B, T, 2, N, 3), (B, T, A+1) with 2 <= T <= history_length + 1, `action` (B, A) (or (B, 1, A)) and optional
`*_is_pad` masks (B, T). Rules, each refused with one `PolicyInputError` naming the key, what was expected and
what came:
- a missing key; a value that is not a torch tensor;
- dtype: any floating dtype (float64 from numpy, float16, bfloat16) is cast to float32, the model's dtype;
  integer and bool tensors are refused (a robot adapter that sends ints has a unit bug);
- shapes and ranks; a batch of 0; env and state batch sizes (and time lengths) that differ;
- the outcome flag `observation.state[..., A]` must be exactly 0.0 or 1.0;
- every coordinate (points, outcomes, previous actions, labels) finite and within +-1e3 m.

Checkpoints. `from_pretrained` checks the sibling `policy_preprocessor.json` / `policy_postprocessor.json` (local
folder or Hub cache) before LeRobot can instantiate them: `lerobot-eval` 0.4.4 builds the policy (and so calls
`from_pretrained`) before `make_pre_post_processors`, which imports and constructs any class a processor file
names. Only processor steps registered by LeRobot or by this plugin are allowed. Weights are then loaded strictly:
a checkpoint whose `model.safetensors` does not match the model its `config.json` describes is refused, naming
the missing, unexpected and mis-shaped keys.
"""

from __future__ import annotations

import builtins
import json
import logging
import os
from collections import deque
from pathlib import Path
from typing import Any, TypeVar

import torch
from huggingface_hub import hf_hub_download
from huggingface_hub.errors import (
    EntryNotFoundError,
    HFValidationError,
    LocalEntryNotFoundError,
    RepositoryNotFoundError,
)
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.processor import ProcessorStepRegistry
from lerobot.utils.constants import (
    ACTION,
    OBS_ENV_STATE,
    OBS_STATE,
    POLICY_POSTPROCESSOR_DEFAULT_NAME,
    POLICY_PREPROCESSOR_DEFAULT_NAME,
)
from safetensors import safe_open
from torch import Tensor

from lerobot_scout.core import AttemptWindow
from lerobot_scout.hub import ScoutHubMixin
from lerobot_scout.policies.base_config import AttemptPolicyConfig

MAX_ABS_COORDINATE_M = 1e3
TRUSTED_PROCESSOR_MODULES = ("lerobot.", "lerobot_scout.")
PROCESSOR_FILES = (f"{POLICY_PREPROCESSOR_DEFAULT_NAME}.json", f"{POLICY_POSTPROCESSOR_DEFAULT_NAME}.json")
T = TypeVar("T", bound="AttemptPolicy")


class PolicyInputError(ValueError):
    """A batch that breaks the interaction contract."""


class CheckpointError(ValueError):
    """A checkpoint that is refused: weights that do not match the config, or an untrusted processor step."""


class NonFiniteActionError(FloatingPointError):
    """The policy computed a NaN or infinite action (never returned)."""


# -- input validation ---------------------------------------------------------------------------------------
def _shape_text(dims: tuple) -> str:
    return "(" + ", ".join(str(d) for d in dims) + ")"


def _as_float(key: str, value: Any, expected: str) -> Tensor:
    if not isinstance(value, Tensor):
        raise PolicyInputError(f"'{key}' must be a torch.Tensor of shape {expected}, got {type(value).__name__}")
    if not value.is_floating_point():
        raise PolicyInputError(f"'{key}' must be a floating-point tensor of shape {expected} (float32; float64 is "
                               f"cast), got dtype {value.dtype} (shape {tuple(value.shape)})")
    return value.to(torch.float32)


def _check_coordinates(key: str, value: Tensor) -> None:
    finite = torch.isfinite(value)
    if not finite.all():
        raise PolicyInputError(f"'{key}' contains {(~finite).sum().item()} NaN or inf values; expected finite "
                               "world-frame coordinates in metres")
    if value.numel() and value.abs().max() > MAX_ABS_COORDINATE_M:
        raise PolicyInputError(f"'{key}' has a coordinate of {value.abs().max().item():.3g} m; expected |x| <= "
                               f"{MAX_ABS_COORDINATE_M:g} m (world frame, metres: is the unit or the frame wrong?)")


def _check_flag(key: str, flag: Tensor, action_dim: int) -> None:
    bad = (flag != 0) & (flag != 1)
    if bad.any():
        raise PolicyInputError(f"'{key}'[..., {action_dim}] is the outcome flag and must be exactly 0.0 or 1.0; got "
                               f"{flag[bad].flatten()[:5].tolist()}")


def _require(batch: dict[str, Any], key: str, expected: str) -> Any:
    if key not in batch:
        raise PolicyInputError(f"the batch has no '{key}' (expected {expected}); it has keys {sorted(batch)}")
    return batch[key]


# -- checkpoint checks ----------------------------------------------------------------------------------------
def _trusted_step_classes() -> dict[str, type]:
    """Registry name -> class for the processor steps registered by LeRobot or by this plugin."""
    return {name: cls for name, cls in ProcessorStepRegistry._registry.items()
            if cls.__module__.startswith(TRUSTED_PROCESSOR_MODULES)}


def check_processor_config(config: Any, source: str) -> None:
    """Refuse a processor file whose steps name anything but a trusted registered step (before any import)."""
    if not isinstance(config, dict) or not isinstance(config.get("steps"), list):
        raise CheckpointError(f"{source} is not a LeRobot processor file (expected an object with a 'steps' list)")
    trusted = _trusted_step_classes()
    trusted_paths = {f"{cls.__module__}.{cls.__qualname__}" for cls in trusted.values()}
    for index, step in enumerate(config["steps"]):
        if not isinstance(step, dict):
            raise CheckpointError(f"{source} step {index} is not an object: {step!r}")
        if "registry_name" in step:
            if step["registry_name"] not in trusted:
                raise CheckpointError(
                    f"{source} step {index} names the processor step '{step['registry_name']}', which is not a "
                    "LeRobot or lerobot_scout processor step; refusing to load this checkpoint "
                    "(processor files can name any class; see docs/baselines.md, 'Untrusted checkpoints')")
        elif step.get("class") not in trusted_paths:
            raise CheckpointError(
                f"{source} step {index} names the class {step.get('class')!r}, which is not a LeRobot or lerobot_scout "
                "processor step; refusing to load this checkpoint (LeRobot would import and construct it; see "
                "docs/baselines.md, 'Untrusted checkpoints')")


def _checkpoint_file(path_or_repo: str | Path, filename: str, hub_kwargs: dict[str, Any]) -> Path | None:
    """A checkpoint's file from a local folder or the Hub (cache); None if the checkpoint has no such file."""
    if os.path.isdir(path_or_repo):
        candidate = Path(path_or_repo) / filename
        return candidate if candidate.is_file() else None
    try:
        return Path(hf_hub_download(repo_id=str(path_or_repo), filename=filename, **hub_kwargs))
    except (EntryNotFoundError, LocalEntryNotFoundError):
        return None
    except (HFValidationError, RepositoryNotFoundError):  # not a checkpoint at all: LeRobot's loader says so
        return None


def check_processor_files(path_or_repo: str | Path, **hub_kwargs: Any) -> None:
    """Check both processor files of a checkpoint, if it has them (a bare `save_pretrained` has none)."""
    for filename in PROCESSOR_FILES:
        path = _checkpoint_file(path_or_repo, filename, hub_kwargs)
        if path is None:
            continue
        try:
            config = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise CheckpointError(f"{path}: cannot read the processor file ({error})") from None
        check_processor_config(config, str(path))


def check_weights_match(model: torch.nn.Module, model_file: str | Path) -> None:
    """Refuse weights whose keys or shapes differ from the model built from the config, naming them."""
    expected = {k: tuple(v.shape) for k, v in model.state_dict().items()}
    with safe_open(str(model_file), framework="pt") as f:
        stored = {k: tuple(f.get_slice(k).get_shape()) for k in f.keys()}
    missing = sorted(set(expected) - set(stored))
    unexpected = sorted(set(stored) - set(expected))
    mis_shaped = sorted(f"{k}: config {expected[k]}, weights {stored[k]}" for k in set(expected) & set(stored)
                        if expected[k] != stored[k])
    if missing or unexpected or mis_shaped:
        show = lambda keys: ", ".join(keys[:8]) + (f" and {len(keys) - 8} more" if len(keys) > 8 else "")  # noqa: E731
        parts = [f"missing keys (built from config.json, absent from the weights): {show(missing)}" if missing else "",
                 f"unexpected keys (in the weights, not in the model): {show(unexpected)}" if unexpected else "",
                 f"shape mismatches: {show(mis_shaped)}" if mis_shaped else ""]
        raise CheckpointError(f"{model_file} does not match its config.json ({type(model).__name__}): "
                              + "; ".join(p for p in parts if p)
                              + ". Was config.json edited, or do the files come from different runs?")


# -- the shared policy ----------------------------------------------------------------------------------------
class AttemptPolicy(ScoutHubMixin, PreTrainedPolicy):  # mixin: our model card, complete Hub pushes
    """Base of SCOUT and the baselines: one env step = one attempt; per-env buffers of encoded attempts.

    A subclass builds `self.model` in `_build_model` and implements `_loss` (the training loss of an
    `AttemptWindow`), `_encode_attempts` (cached befores + executed actions + outcomes -> one record per
    attempt, a tuple of tensors) and `_act` (scene tokens -> actions (B, A)); optionally `_scene_row` (what of
    env b's scene to cache as the next attempt's "before") and `_encode_scene`.
    """

    config_class = AttemptPolicyConfig
    name = "scout_attempt_policy"  # abstract: never registered
    needs_grad_at_inference = False  # SCOUT's inner loop takes gradients inside lerobot-eval's inference_mode

    def __init__(self, config: AttemptPolicyConfig, dataset_meta: Any = None, **kwargs: Any):
        """`dataset_meta` (LeRobot's `make_policy` passes the training dataset's metadata) fills the config
        fields that the data decides (`resolve_dataset_defaults`)."""
        if not isinstance(config, self.config_class):
            kind = getattr(config, "type", type(config).__name__)
            raise TypeError(f"{type(self).__name__} needs a '{self.name}' config, got a '{kind}' config "
                            f"({type(config).__name__}); is this a checkpoint of another policy type?")
        super().__init__(config)
        config.resolve_dataset_defaults(getattr(dataset_meta, "info", None))
        config.validate_features()
        self.config = config
        self.model = self._build_model()
        self.reset()

    def _build_model(self) -> torch.nn.Module:
        raise NotImplementedError

    # -- LeRobot hooks ----------------------------------------------------------------------------------
    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
        """Empty every attempt buffer: the next episode starts from an empty history whatever its first frame."""
        self._num_envs: int | None = None
        self._attempts: list[deque[tuple[Tensor, ...]]] = []
        self._previous_scene: list[Any] = []

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Training loss on LeRobot's windows (frames t-H..t): `_loss` of the validated attempt window."""
        window = self.training_window(batch)
        out = self._loss(window)
        loss = out.pop("loss")
        logs = {k: v.item() for k, v in out.items()}
        logs["history_attempts"] = window.mask.float().sum(-1).mean().item()
        return loss, logs

    def _loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        """"loss" plus detached diagnostics for the log."""
        raise NotImplementedError

    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs: Any) -> Tensor:
        """(B, 1, A): these policies act one attempt at a time; this records the attempt like `select_action`."""
        return self.select_action(batch)[:, None]

    def select_action(self, batch: dict[str, Tensor], **kwargs: Any) -> Tensor:
        """One action per env (B, A), from that env's attempts since its episode started.

        Works inside `torch.inference_mode()` / `torch.no_grad()` (as `lerobot-eval` calls it): the work runs with
        inference mode off on copies of the inputs, with gradients only where `needs_grad_at_inference`.
        """
        env, state = self.validate_inference_batch(batch)
        with torch.inference_mode(False):
            env, state = env.clone(), state.clone()
            with torch.no_grad():
                scene = self._encode_scene(env[:, 0])
                new_attempt = self._record_attempts(env, state, scene)
            with torch.set_grad_enabled(self.needs_grad_at_inference):
                action = self._act(scene, new_attempt)
        return self.check_action(action)

    # -- validation -------------------------------------------------------------------------------------
    def validate_inference_batch(self, batch: dict[str, Any]) -> tuple[Tensor, Tensor]:
        """(env (B, 2, N, 3), state (B, A+1)) as float32, or one `PolicyInputError` naming what is wrong."""
        n, a = self.config.num_points, self.config.action_dim
        env_shape, state_shape = _shape_text(("B", 2, n, 3)), _shape_text(("B", a + 1))
        env = _as_float(OBS_ENV_STATE, _require(batch, OBS_ENV_STATE, env_shape), env_shape)
        state = _as_float(OBS_STATE, _require(batch, OBS_STATE, state_shape), state_shape)
        if env.ndim == 3:  # one robot, unbatched (LeRobot's batch step batches only the 1-D state)
            env = env[None]
            state = state[None] if state.ndim == 1 else state
        if env.ndim != 4 or tuple(env.shape[1:]) != (2, n, 3):
            raise PolicyInputError(f"'{OBS_ENV_STATE}' must have shape {env_shape} (scene and outcome, num_points={n}, "
                                   f"xyz) or (2, {n}, 3) for one robot; got {tuple(env.shape)}")
        if state.ndim != 2 or state.shape[1] != a + 1:
            raise PolicyInputError(f"'{OBS_STATE}' must have shape {state_shape} (previous action + outcome flag), "
                                   f"batched like '{OBS_ENV_STATE}'; got {tuple(state.shape)}")
        if env.shape[0] == 0:
            raise PolicyInputError(f"'{OBS_ENV_STATE}' has a batch of 0 envs; expected at least 1")
        if state.shape[0] != env.shape[0]:
            raise PolicyInputError(f"'{OBS_STATE}' has a batch of {state.shape[0]} but '{OBS_ENV_STATE}' of "
                                   f"{env.shape[0]}; both must hold the same envs")
        _check_coordinates(OBS_ENV_STATE, env)
        _check_coordinates(OBS_STATE, state[:, :a])
        _check_flag(OBS_STATE, state[:, a], a)
        return env, state

    def training_window(self, batch: dict[str, Any]) -> AttemptWindow:
        """A training batch -> attempts (frame s-1's scene, frame s's action and outcome) and the query (frame T-1).

        An attempt is valid when frame s carries an outcome (flag 1) and neither frame is padding.
        """
        n, a, h = self.config.num_points, self.config.action_dim, self.config.history_length
        frames = h + 1
        env_shape, state_shape = _shape_text(("B", "T", 2, n, 3)), _shape_text(("B", "T", a + 1))
        env = _as_float(OBS_ENV_STATE, _require(batch, OBS_ENV_STATE, env_shape), env_shape)
        state = _as_float(OBS_STATE, _require(batch, OBS_STATE, state_shape), state_shape)
        action = _as_float(ACTION, _require(batch, ACTION, f"(B, {a})"), f"(B, {a})")
        if env.ndim != 5 or tuple(env.shape[2:]) != (2, n, 3):
            raise PolicyInputError(f"'{OBS_ENV_STATE}' in a training batch must have shape (B, T<={frames}, 2, {n}, 3) "
                                   f"(frames t-H..t from observation_delta_indices); got {tuple(env.shape)}")
        batch_size, steps = env.shape[:2]
        if batch_size == 0:
            raise PolicyInputError(f"'{OBS_ENV_STATE}' has a batch of 0 samples; expected at least 1")
        if steps > frames:
            raise PolicyInputError(f"'{OBS_ENV_STATE}' holds a history of {steps - 1} attempts, longer than the "
                                   f"configured history_length={h}")
        if steps < 2:
            raise PolicyInputError(f"'{OBS_ENV_STATE}' has T={steps} frame; training needs T >= 2 (history frames "
                                   f"before the query; observation_delta_indices gives T={frames})")
        if tuple(state.shape) != (batch_size, steps, a + 1):
            raise PolicyInputError(f"'{OBS_STATE}' must have shape ({batch_size}, {steps}, {a + 1}) like "
                                   f"'{OBS_ENV_STATE}' (previous action + outcome flag); got {tuple(state.shape)}")
        if action.ndim == 3 and action.shape[1] == 1:  # a one-step action window
            action = action[:, 0]
        if tuple(action.shape) != (batch_size, a):
            raise PolicyInputError(f"'{ACTION}' must have shape ({batch_size}, {a}) (the expert action of the query "
                                   f"frame, A={a} for this policy); got {tuple(action.shape)}")
        _check_coordinates(OBS_ENV_STATE, env)
        _check_coordinates(OBS_STATE, state[..., :a])
        _check_coordinates(ACTION, action)
        _check_flag(OBS_STATE, state[..., a], a)
        pad = torch.zeros((batch_size, steps), dtype=torch.bool, device=env.device)
        for key in (f"{OBS_ENV_STATE}_is_pad", f"{OBS_STATE}_is_pad"):
            if key in batch:
                value = batch[key]
                if not isinstance(value, Tensor) or tuple(value.shape) != (batch_size, steps):
                    got = tuple(value.shape) if isinstance(value, Tensor) else type(value).__name__
                    raise PolicyInputError(f"'{key}' must be a bool tensor of shape ({batch_size}, {steps}), one flag "
                                           f"per frame; got {got}")
                pad = pad | value.bool()
        mask = (state[:, 1:, a] == 1) & ~pad[:, 1:] & ~pad[:, :-1]
        scenes = env[:, :, 0]
        return AttemptWindow(scenes=scenes[:, :-1], actions=state[:, 1:, :a], outcomes=env[:, 1:, 1], mask=mask,
                             query_scene=scenes[:, -1], query_action=action)

    def check_action(self, action: Tensor) -> Tensor:
        """Never return a non-finite action: raise naming the likely cause instead."""
        if not torch.isfinite(action).all():
            self._raise_non_finite(f"{(~torch.isfinite(action)).sum().item()} non-finite action values")
        return action

    def _raise_non_finite(self, what: str) -> None:
        bad_weights = [name for name, p in self.named_parameters() if not torch.isfinite(p).all()]
        if bad_weights:
            cause = f"the weights hold NaN or inf in {len(bad_weights)} tensors ({', '.join(bad_weights[:4])}): " \
                    "a diverged training run or a corrupt checkpoint"
        else:
            cause = self._instability_hint()
        raise NonFiniteActionError(f"{type(self).__name__} computed {what}; likely cause: {cause}")

    def _instability_hint(self) -> str:
        return ("inputs far outside the training distribution (check the frame and units of the point clouds) or an "
                f"extreme coordinate_scale_per_m={self.config.coordinate_scale_per_m}")

    # -- the attempt buffers ----------------------------------------------------------------------------
    def _start_buffers(self, num_envs: int) -> None:
        if self._num_envs is None:
            self._num_envs = num_envs
            self._attempts = [deque(maxlen=self.config.inference_history_length) for _ in range(num_envs)]
            self._previous_scene = [None] * num_envs
        elif num_envs != self._num_envs:
            raise PolicyInputError(f"batch of {num_envs} envs, but this episode started with {self._num_envs}; "
                                   "call reset() between episodes")

    def _record_attempts(self, env: Tensor, state: Tensor, scene: Any) -> Tensor:
        """Pair each env's cached previous scene with the action and outcome just observed; cache this scene.

        An outcome flag of 0 means the env (re)started an episode (vector envs auto-reset), so its buffer is
        emptied; a flag of 1 with no cached scene (the first frame after `reset()`) records nothing. Returns
        (B,) bool: which envs got a new attempt.
        """
        self._start_buffers(env.shape[0])
        a = self.config.action_dim
        points, outcome = env[:, 0], env[:, 1]
        new_attempt = torch.zeros(env.shape[0], dtype=torch.bool)
        rows = []
        for b in range(env.shape[0]):
            if state[b, a] == 0:
                self._attempts[b].clear()
            elif self._previous_scene[b] is not None:
                rows.append(b)
        if rows:
            records = self._encode_attempts([self._previous_scene[b] for b in rows], state[rows, :a], outcome[rows])
            for record, b in zip(records, rows):
                self._attempts[b].append(record)
                new_attempt[b] = True
        for b in range(env.shape[0]):
            self._previous_scene[b] = self._scene_row(scene, points, b)
        return new_attempt

    def padded_history(self, rows: list[int] | None = None) -> tuple[list[Tensor], Tensor]:
        """The buffers of `rows` (default all) as padded tensors, one per record field, (R, T, ...), and the mask
        (R, T); T is the longest buffer (0 when all are empty, then the fields are empty lists)."""
        rows = list(range(len(self._attempts))) if rows is None else rows
        buffers = [self._attempts[b] for b in rows]
        longest = max((len(buffer) for buffer in buffers), default=0)
        mask = torch.zeros(len(rows), longest, dtype=torch.bool)
        if longest == 0:
            return [], mask
        example = next(buffer[0] for buffer in buffers if buffer)
        fields = [part.new_zeros(len(rows), longest, *part.shape) for part in example]
        for i, buffer in enumerate(buffers):
            for t, record in enumerate(buffer):
                for field, part in zip(fields, record):
                    field[i, t] = part
            mask[i, : len(buffer)] = True
        return fields, mask.to(example[0].device)

    def _encode_scene(self, points: Tensor) -> Any:
        """The current clouds (B, N, 3) -> what `_act` needs (default: the shared head's scene tokens)."""
        return self.model.encode_scene(points)

    def _scene_row(self, scene: Any, points: Tensor, b: int) -> Any:
        """What to keep of env b's current scene for pairing with its next action and outcome (default: points)."""
        return points[b]

    def _encode_attempts(self, previous: list[Any], actions: Tensor, outcomes: Tensor) -> list[tuple[Tensor, ...]]:
        raise NotImplementedError

    def _act(self, scene: Any, new_attempt: Tensor) -> Tensor:
        raise NotImplementedError

    def _select(self, mixture: Any) -> Tensor:
        """The configured action selection on a `GaussianMixture` (refused if any component is not finite)."""
        for name, value in (("mixture weights", mixture.log_weights), ("mixture means", mixture.means)):
            if not torch.isfinite(value).all():
                self._raise_non_finite(f"{(~torch.isfinite(value)).sum().item()} non-finite {name}")
        return mixture.mode() if self.config.action_selection == "argmax" else mixture.sample_component_mean()

    # -- checkpoints ------------------------------------------------------------------------------------
    @classmethod
    def from_pretrained(
        cls: builtins.type[T],
        pretrained_name_or_path: str | Path,
        *,
        config: PreTrainedConfig | None = None,
        force_download: bool = False,
        resume_download: bool | None = None,
        proxies: dict | None = None,
        token: str | bool | None = None,
        cache_dir: str | Path | None = None,
        local_files_only: bool = False,
        revision: str | None = None,
        strict: bool = True,
        **kwargs: Any,
    ) -> T:
        """LeRobot's loader, made safe: processor files checked first, weights loaded strictly (`strict=False`
        turns only the weight check off, for deliberate partial loads)."""
        hub_kwargs = dict(revision=revision, cache_dir=cache_dir, force_download=force_download, proxies=proxies,
                          token=token, local_files_only=local_files_only)
        check_processor_files(pretrained_name_or_path, **hub_kwargs)
        return super().from_pretrained(pretrained_name_or_path, config=config, strict=strict,
                                       resume_download=resume_download, **hub_kwargs, **kwargs)

    @classmethod
    def _load_as_safetensor(cls, model: T, model_file: str, map_location: str, strict: bool) -> T:
        if strict:
            check_weights_match(model, model_file)
        else:
            logging.warning("%s: loading %s without checking that the weights match the config", cls.__name__,
                            model_file)
        return super()._load_as_safetensor(model, model_file, map_location, strict)
