"""LeRobot adapter for SCOUT: batches in the interaction contract -> the pure-torch core, and back.

`forward` turns the frames t-H..t of a training sample into attempt triples and the query (see
docs/interaction_contract.md); `select_action` keeps one attempt buffer per env and adapts the belief from q0
over it on every call, so nothing adapted outlives `reset()`.
"""

from __future__ import annotations

from collections import deque

import torch
from huggingface_hub import ModelCard
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from torch import Tensor

from lerobot_scout.policies.scout.configuration_scout import ScoutConfig
from lerobot_scout.core import AttemptHistory, ScoutModel, SceneTokens


def _check_finite(name: str, value: Tensor) -> None:
    if not torch.isfinite(value).all():
        bad = (~torch.isfinite(value)).sum().item()
        raise ValueError(f"'{name}' contains {bad} NaN or inf values")


class ScoutPolicy(PreTrainedPolicy):
    config_class = ScoutConfig
    name = "scout"

    def __init__(self, config: ScoutConfig, **kwargs):
        if not isinstance(config, ScoutConfig):
            kind = getattr(config, "type", type(config).__name__)
            raise TypeError(f"ScoutPolicy needs a 'scout' config, got a '{kind}' config ({type(config).__name__}); "
                            "is this a checkpoint of another policy type?")
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.model = ScoutModel(config, action_dim=config.action_dim)
        self.reset()

    # -- LeRobot hooks ----------------------------------------------------------------------------------
    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
        """Empty every attempt buffer: the next episode adapts from q0 again."""
        self._num_envs: int | None = None
        self._attempts: list[deque[tuple[Tensor, Tensor]]] = []
        self._previous_scene: list[tuple[Tensor, Tensor, Tensor] | None] = []

    def _cloud_shape(self) -> tuple[int, int, int]:
        return (2, self.config.num_points, 3)

    def _check_env_state(self, value: Tensor, leading: str) -> None:
        if value.shape[-3:] != self._cloud_shape():
            raise ValueError(f"'{OBS_ENV_STATE}' must have shape ({leading}, {', '.join(map(str, self._cloud_shape()))}) "
                             f"(scene and outcome, num_points={self.config.num_points}, xyz); got {tuple(value.shape)}")
        _check_finite(OBS_ENV_STATE, value)

    def _check_state(self, value: Tensor, leading: str) -> None:
        expected = self.config.action_dim + 1
        if value.shape[-1] != expected:
            raise ValueError(f"'{OBS_STATE}' must have shape ({leading}, {expected}) (previous action + outcome flag); "
                             f"got {tuple(value.shape)}")
        _check_finite(OBS_STATE, value)

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Meta-training loss: inner loop over the sample's history, GMM NLL of the expert action at frame t."""
        env, state, action = batch[OBS_ENV_STATE], batch[OBS_STATE], batch[ACTION]
        frames = self.config.history_length + 1
        if env.ndim != 5:
            raise ValueError(f"'{OBS_ENV_STATE}' in a training batch must have shape (B, T<={frames}, 2, "
                             f"{self.config.num_points}, 3) from observation_delta_indices; got {tuple(env.shape)}")
        if env.shape[1] > frames:
            raise ValueError(f"history of {env.shape[1] - 1} attempts is longer than the configured "
                             f"history_length={self.config.history_length}")
        self._check_env_state(env, "B, T")
        self._check_state(state, "B, T")
        if action.ndim == 3:  # a one-step action window
            action = action[:, -1]
        _check_finite(ACTION, action)
        a = self.config.action_dim
        pad = torch.zeros(env.shape[:2], dtype=torch.bool, device=env.device)
        for key in (f"{OBS_ENV_STATE}_is_pad", f"{OBS_STATE}_is_pad"):
            if key in batch:
                pad = pad | batch[key].bool()
        has_outcome = state[:, 1:, a] > 0.5
        mask = has_outcome & ~pad[:, 1:] & ~pad[:, :-1]
        scenes = env[:, :, 0]
        out = self.model.meta_loss(
            scenes=scenes[:, :-1], actions=state[:, 1:, :a], outcomes=env[:, 1:, 1], mask=mask,
            query_scene=scenes[:, -1], query_action=action, inner_steps=self.config.inner_steps,
            first_order=self.config.first_order,
        )
        loss = out.pop("loss")
        logs = {k: v.item() for k, v in out.items()}
        logs["history_attempts"] = mask.float().sum(-1).mean().item()
        return loss, logs

    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """(B, 1, A): SCOUT acts one attempt at a time; this records the attempt like `select_action`."""
        return self.select_action(batch)[:, None]

    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """One action per env (B, A) from the belief adapted over that env's attempts so far.

        Works inside `torch.inference_mode()` / `torch.no_grad()` (as `lerobot-eval` calls it): the inner
        loop runs with inference mode off and gradients on, on copies of the inputs, for q only.
        """
        env, state = batch[OBS_ENV_STATE], batch[OBS_STATE]
        if env.ndim == 3:  # one robot, unbatched
            env, state = env[None], state.reshape(1, -1)
        if env.ndim != 4:
            raise ValueError(f"'{OBS_ENV_STATE}' must have shape (B, 2, {self.config.num_points}, 3) at inference; "
                             f"got {tuple(env.shape)}")
        self._check_env_state(env, "B")
        self._check_state(state, "B")
        with torch.inference_mode(False), torch.enable_grad():
            env, state = env.clone(), state.clone()
            self._start_buffers(env.shape[0])
            with torch.no_grad():
                scene = self._record_attempts(env, state)
            belief = self._adapted_belief() if self.config.adapt_belief else None
            with torch.no_grad():
                if belief is None:
                    belief = self.model.initial_beliefs(env.shape[0])
                mixture = self.model.policy(belief, scene)
                if self.config.action_selection == "argmax":
                    return mixture.mode()
                return mixture.sample_component_mean()

    # -- the attempt buffers ----------------------------------------------------------------------------
    def _start_buffers(self, num_envs: int) -> None:
        if self._num_envs is None:
            self._num_envs = num_envs
            self._attempts = [deque(maxlen=self.config.inference_history_length) for _ in range(num_envs)]
            self._previous_scene = [None] * num_envs
        elif num_envs != self._num_envs:
            raise ValueError(f"batch of {num_envs} envs, but this episode started with {self._num_envs}; "
                             "call reset() between episodes")

    def _record_attempts(self, env: Tensor, state: Tensor) -> SceneTokens:
        """Pair each env's cached previous scene with the action and outcome just observed; cache this scene.

        An outcome flag of 0 means the env (re)started an episode (vector envs auto-reset), so its buffer is
        emptied.
        """
        a = self.config.action_dim
        points, outcome = env[:, 0], env[:, 1]
        has_outcome = state[:, a] > 0.5
        scene = self.model.encode_scene(points)
        rows = []
        for b in range(env.shape[0]):
            if not has_outcome[b]:
                self._attempts[b].clear()
            elif self._previous_scene[b] is not None:
                rows.append(b)
        if rows:
            prev_points, prev_centers, prev_tokens = (torch.stack(t) for t in zip(*(self._previous_scene[b] for b in rows)))
            prepared = self.model.dynamics.prepare(SceneTokens(prev_centers, prev_tokens), state[rows, :a])
            target = self.model.encode_outcome(prev_points, outcome[rows])
            for i, b in enumerate(rows):
                self._attempts[b].append((prepared[i], target[i]))
        for b in range(env.shape[0]):
            self._previous_scene[b] = (points[b], scene.centers[b], scene.tokens[b])
        return scene

    def _adapted_belief(self) -> Tensor | None:
        """q_k per env from its buffer (None when no env has an attempt yet: q0 for all)."""
        lengths = [len(buffer) for buffer in self._attempts]
        longest = max(lengths)
        if longest == 0 or self.config.eval_inner_steps == 0:
            return None
        some = next(buffer[0] for buffer in self._attempts if buffer)
        prepared = some[0].new_zeros(len(lengths), longest, *some[0].shape)
        target = some[1].new_zeros(len(lengths), longest, *some[1].shape)
        mask = torch.zeros(len(lengths), longest, dtype=torch.bool, device=prepared.device)
        for b, buffer in enumerate(self._attempts):
            for t, (p, z) in enumerate(buffer):
                prepared[b, t], target[b, t] = p, z
            mask[b, : len(buffer)] = True
        belief, _ = self.model.adapt(AttemptHistory(prepared, target, mask), self.config.eval_inner_steps,
                                     create_graph=False)
        return belief.detach()

    def generate_model_card(self, dataset_repo_id: str, model_type: str, license: str | None,
                            tags: list[str] | None) -> ModelCard:
        card = super().generate_model_card(dataset_repo_id, model_type, license,
                                           list(set(tags or []) | {"scout", "test-time-adaptation", "point-cloud"}))
        card.text += (
            "\n\n## SCOUT\n\nA GMM point-cloud policy and a forward dynamics model that share a belief latent q. "
            "After each attempt a few gradient steps on q reduce the error between predicted and observed action "
            "outcomes; all weights stay frozen. Load with `pip install lerobot_policy_scout` and "
            "`ScoutPolicy.from_pretrained(...)`; inputs follow the lerobot-scout interaction contract.\n"
        )
        return card
