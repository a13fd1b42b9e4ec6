"""SCOUT's networks and its two loops, in pure torch (Section 4 and Appendix A of the paper).

- `OutcomeEncoder` E: action outcome -> z in R^{d_z}, ending in LayerNorm.
- `ForwardDynamics` f(q, a_t, o_t) -> predicted z, conditioned on the belief q by FiLM.
- `GMMPolicyHead`: per-token Gaussian mixture over actions, conditioned on a context vector (SCOUT's q, the
  baselines' history context or PEARL latent, or none for the raw GMM) by FiLM blocks and by zero-initialised
  residual projections context -> (dw, dmu).
- `PointCloudGMM`: the scene tokeniser and the GMM head, the part that SCOUT and every baseline share.
- `ScoutModel.adapt`: the inner loop, k steps of q <- q - alpha * grad_q L_inner with every weight frozen.
- `ScoutModel.meta_loss`: the outer GMM NLL of the expert action at the query, differentiated through the
  inner loop (second order unless `first_order`), plus the optional flow reconstruction loss (door).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Protocol

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from lerobot_scout.core.gmm import GaussianMixture
from lerobot_scout.core.layers import PointTokenizer, TransformerBlock, double_backward_attention, mlp

POSITION_DIMS = 3
# What an attempt's outcome is: the post-action point cloud, or the per-point flow of the previous scene (door).
OUTCOME_TYPES = ("cloud", "flow")


class ScoutHyperparams(Protocol):
    """The sizes the core reads; `ScoutConfig` satisfies it, and so does any plain namespace in tests."""

    d_model: int
    num_heads: int
    ff_mult: int
    num_groups: int
    group_size: int
    policy_layers: int
    dynamics_layers: int
    encoder_layers: int
    belief_dim: int
    outcome_dim: int
    num_components: int
    gmm_position_std_m: float
    gmm_direction_std: float
    inner_lr: float
    learn_inner_lr: bool
    outcome_type: str
    reconstruction_weight: float
    decoder_hidden_dim: int
    coordinate_scale_per_m: float
    dynamics_loss_weight: float


@dataclass
class SceneTokens:
    """A tokenised scene: token centres (B, G, 3) in the world frame and features (B, G, d)."""

    centers: Tensor
    tokens: Tensor


def transformer_stack(hp: ScoutHyperparams, count: int, cond_dim: int | None = None) -> nn.ModuleList:
    return nn.ModuleList(TransformerBlock(hp.d_model, hp.num_heads, hp.ff_mult, cond_dim) for _ in range(count))


class OutcomeEncoder(nn.Module):
    """E(o_{t+1}): post-action cloud (or, for the door, post-action cloud + flow) -> z (B, d_z)."""

    def __init__(self, hp: ScoutHyperparams):
        super().__init__()
        self.uses_flow = hp.outcome_type == "flow"
        self.position_tokenizer = PointTokenizer(hp.d_model, 3, hp.num_groups, hp.group_size, hp.coordinate_scale_per_m)
        # Door: flow is embedded apart from the positions (no position embedding in its tokens); the first block
        # attends with position+flow as queries/keys and flow alone as values (Appendix A.3).
        self.flow_tokenizer = PointTokenizer(hp.d_model, 3, hp.num_groups, hp.group_size, hp.coordinate_scale_per_m,
                                             embed_positions=False) if self.uses_flow else None
        self.blocks = transformer_stack(hp, hp.encoder_layers)
        self.norm = nn.LayerNorm(hp.d_model)
        self.project = nn.Linear(2 * hp.d_model, hp.outcome_dim)
        self.out_norm = nn.LayerNorm(hp.outcome_dim)

    def forward(self, post_points: Tensor, flow: Tensor | None = None) -> Tensor:
        x, groups = self.position_tokenizer(post_points)
        value_source = None
        if self.uses_flow:
            flow_tokens, _ = self.flow_tokenizer(post_points, features=flow, groups=groups)
            x, value_source = x + flow_tokens, flow_tokens
        for i, block in enumerate(self.blocks):
            x = block(x, value_source=value_source if i == 0 else None)
        # Mean and max pooling: the max keeps shape extremes (how far a bar tilted) that a random-init mean
        # blurs into the scene's pose, so the latent carries the outcome from the start of meta-training.
        x = self.norm(x)
        return self.out_norm(self.project(torch.cat([x.mean(dim=-2), x.amax(dim=-2)], dim=-1)))


def action_conditioned_tokens(scene: SceneTokens, action: Tensor, embed: nn.Module, scale: float) -> Tensor:
    """Scene tokens (B, G, d) plus an embedding of where the action (B, A) lands relative to each token centre.

    Used by f (SCOUT) and by the baselines' before-branch, so both see an attempt the same way.
    """
    scaled = torch.cat([action[:, :POSITION_DIMS] * scale, action[:, POSITION_DIMS:]], dim=-1)
    offset = (action[:, None, :POSITION_DIMS] - scene.centers) * scale
    per_token_action = torch.cat([offset, scaled[:, None, :].expand(-1, offset.shape[1], -1)], dim=-1)
    return scene.tokens + embed(per_token_action)


class ForwardDynamics(nn.Module):
    """f(q, a_t, o_t) -> predicted outcome latent. Scene/action work is done once by `prepare`, so each
    inner step only reruns the FiLM blocks."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__()
        self.scale = hp.coordinate_scale_per_m
        self.action_embed = mlp(3 + action_dim, hp.d_model, hp.d_model)
        self.blocks = transformer_stack(hp, hp.dynamics_layers, cond_dim=hp.belief_dim)
        self.norm = nn.LayerNorm(hp.d_model)
        self.head = mlp(hp.d_model, hp.d_model, hp.outcome_dim)

    def prepare(self, scene: SceneTokens, action: Tensor) -> Tensor:
        """Action-conditioned tokens (B, G, d): each token sees where the action lands relative to it."""
        return action_conditioned_tokens(scene, action, self.action_embed, self.scale)

    def forward(self, belief: Tensor, prepared: Tensor) -> Tensor:
        """belief (B, d_q), prepared (B, T, G, d) -> z_pred (B, T, d_z)."""
        cond = belief[:, None, :]
        x = prepared
        for block in self.blocks:
            x = block(x, cond)
        return self.head(self.norm(x).mean(dim=-2))


class GMMPolicyHead(nn.Module):
    """pi(c, o_query): K components per token; means = token centre + offset (+ unit direction).

    `context_dim` is the size of the conditioning vector c: SCOUT's belief q, a baseline's history context or
    PEARL latent; 0 gives the unconditioned head of the raw GMM (no FiLM, no context projections), the same
    network otherwise.
    """

    def __init__(self, hp: ScoutHyperparams, action_dim: int, context_dim: int):
        super().__init__()
        if context_dim < 0:
            raise ValueError(f"context_dim must be >= 0, got {context_dim}")
        self.action_dim = action_dim
        self.context_dim = context_dim
        self.num_components = hp.num_components
        self.scale = hp.coordinate_scale_per_m
        # FiLM and the context part of the heads' input layers start at PyTorch's default init, so the output
        # depends on c from the first step and the outer loss reaches the encoders (and q0) through it; only the
        # residual projections c -> (dw, dmu) start at zero (Appendix A.2). With every c path zeroed, the
        # gradient to E, f and q0 is exactly 0 at initialisation (issue 13, point 2).
        self.blocks = transformer_stack(hp, hp.policy_layers, cond_dim=context_dim or None)
        self.norm = nn.LayerNorm(hp.d_model)
        k, a = hp.num_components, action_dim
        # Two MLP heads on [token feature, c] (the input layer split in a token part and a c part).
        self.weight_in = nn.Linear(hp.d_model, hp.d_model)
        if context_dim:
            self.weight_in_belief = nn.Linear(context_dim, hp.d_model, bias=False)
        self.weight_out = nn.Linear(hp.d_model, k)
        self.mean_in = nn.Linear(hp.d_model, hp.d_model)
        if context_dim:
            self.mean_in_belief = nn.Linear(context_dim, hp.d_model, bias=False)
        self.mean_out = nn.Linear(hp.d_model, k * a)
        if context_dim:
            # Zero-initialised residual projections c -> dw, dmu (Appendix A.2).
            self.delta_weight = nn.Linear(context_dim, k)
            self.delta_mean = nn.Linear(context_dim, k * a)
            for layer in (self.delta_weight, self.delta_mean):
                nn.init.zeros_(layer.weight)
                if layer.bias is not None:
                    nn.init.zeros_(layer.bias)
        std = [hp.gmm_position_std_m] * POSITION_DIMS + [hp.gmm_direction_std] * (action_dim - POSITION_DIMS)
        self.register_buffer("std", torch.tensor(std), persistent=False)

    def forward(self, context: Tensor | None, scene: SceneTokens) -> GaussianMixture:
        """context (B, context_dim), or None for a head built with context_dim=0."""
        if (context is None) != (self.context_dim == 0):
            got = None if context is None else tuple(context.shape)
            raise ValueError(f"this GMM head takes a context of size {self.context_dim or None}, got {got}")
        x = scene.tokens
        for block in self.blocks:
            x = block(x, context)
        h = self.norm(x)
        batch, tokens, _ = h.shape
        k, a = self.num_components, self.action_dim
        weight_hidden, mean_hidden = self.weight_in(h), self.mean_in(h)
        if context is not None:
            weight_hidden = weight_hidden + self.weight_in_belief(context)[:, None]
            mean_hidden = mean_hidden + self.mean_in_belief(context)[:, None]
        logits = self.weight_out(F.gelu(weight_hidden))
        raw = self.mean_out(F.gelu(mean_hidden)).reshape(batch, tokens, k, a)
        if context is not None:
            logits = logits + self.delta_weight(context)[:, None]
            raw = raw + self.delta_mean(context).reshape(batch, 1, k, a)
        position = scene.centers[:, :, None] + raw[..., :POSITION_DIMS] / self.scale
        parts = [position]
        if a > POSITION_DIMS:
            parts.append(F.normalize(raw[..., POSITION_DIMS:], dim=-1))
        means = torch.cat(parts, dim=-1).reshape(batch, tokens * k, a)
        return GaussianMixture(torch.log_softmax(logits.reshape(batch, tokens * k), dim=-1), means, self.std)


class FlowDecoder(nn.Module):
    """Dec(p_i, z) -> flow_i: keeps z informative where the policy alone would let E collapse (A.4)."""

    def __init__(self, hp: ScoutHyperparams):
        super().__init__()
        self.scale = hp.coordinate_scale_per_m
        self.net = nn.Sequential(
            nn.Linear(3 + hp.outcome_dim, hp.decoder_hidden_dim), nn.GELU(),
            nn.Linear(hp.decoder_hidden_dim, hp.decoder_hidden_dim), nn.GELU(),
            nn.Linear(hp.decoder_hidden_dim, 3),
        )

    def forward(self, post_points: Tensor, latent: Tensor) -> Tensor:
        """Predicted flow in metres."""
        expanded = latent[..., None, :].expand(*post_points.shape[:-1], latent.shape[-1])
        return self.net(torch.cat([post_points * self.scale, expanded], dim=-1)) / self.scale


@dataclass
class AttemptHistory:
    """Per-attempt inputs of the inner loop, already encoded: (B, T, G, d), (B, T, d_z), mask (B, T)."""

    prepared: Tensor
    target: Tensor
    mask: Tensor


class PointCloudGMM(nn.Module):
    """The scene tokeniser and the GMM head: what SCOUT and every baseline share (one implementation)."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int, context_dim: int):
        super().__init__()
        if action_dim not in (POSITION_DIMS, 2 * POSITION_DIMS):
            raise ValueError(f"action_dim must be 3 (a point) or 6 (a point and a direction), got {action_dim}")
        if hp.outcome_type not in OUTCOME_TYPES:
            raise ValueError(f"outcome_type must be 'cloud' or 'flow', got {hp.outcome_type!r}")
        self.hp = hp
        self.action_dim = action_dim
        self.scene_tokenizer = PointTokenizer(hp.d_model, 3, hp.num_groups, hp.group_size, hp.coordinate_scale_per_m)
        self.policy = GMMPolicyHead(hp, action_dim, context_dim)

    def encode_scene(self, points: Tensor) -> SceneTokens:
        tokens, groups = self.scene_tokenizer(points)
        return SceneTokens(groups.centers, tokens)

    def post_action_points(self, scene_points: Tensor, outcome: Tensor) -> Tensor:
        """The post-action cloud: the outcome itself, or for the door the previous scene moved by its flow."""
        return scene_points + outcome if self.hp.outcome_type == "flow" else outcome


class ScoutModel(PointCloudGMM):
    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__(hp, action_dim, context_dim=hp.belief_dim)
        self.dynamics = ForwardDynamics(hp, action_dim)
        self.outcome_encoder = OutcomeEncoder(hp)
        use_decoder = hp.outcome_type == "flow" and hp.reconstruction_weight > 0
        self.flow_decoder = FlowDecoder(hp) if use_decoder else None
        self.initial_belief = nn.Parameter(torch.zeros(hp.belief_dim))  # q0
        # Meta-SGD: one learned inner step size per belief dim (log scale, starting at inner_lr); None: inner_lr.
        self.log_inner_lr = (nn.Parameter(torch.full((hp.belief_dim,), math.log(hp.inner_lr)))
                             if hp.learn_inner_lr else None)

    # -- encoders ---------------------------------------------------------------------------------------
    def encode_outcome(self, scene_points: Tensor, outcome: Tensor) -> Tensor:
        post = self.post_action_points(scene_points, outcome)
        return self.outcome_encoder(post, outcome if self.hp.outcome_type == "flow" else None)

    # -- inner loop -------------------------------------------------------------------------------------
    def initial_beliefs(self, batch_size: int) -> Tensor:
        return self.initial_belief.expand(batch_size, -1)

    def inner_loss(self, belief: Tensor, history: AttemptHistory) -> Tensor:
        """Per-row L_inner (B,): mean over valid attempts of ||f(q, a_t, o_t) - E(o_t+1)||^2; 0 where a row has none.

        The squared norm is summed over the latent dims, as in the paper's L_inner: a mean over the d_z dims
        divides the inner gradient by d_z, and with alpha = 1 q then barely moved (the adapted and q0 NLL stayed
        equal through training; issue 13)."""
        predicted = self.dynamics(belief, history.prepared)
        error = (predicted - history.target).square().sum(-1)
        mask = history.mask.to(error.dtype)
        return (error * mask).sum(-1) / mask.sum(-1).clamp(min=1.0)

    def inner_step_size(self) -> Tensor | float:
        """alpha: the fixed `inner_lr`, or (with `learn_inner_lr`) a learned step size per belief dim (d_q,)."""
        return self.hp.inner_lr if self.log_inner_lr is None else self.log_inner_lr.exp()

    def adapt(self, history: AttemptHistory, steps: int, create_graph: bool) -> tuple[Tensor, list[Tensor]]:
        """k gradient steps on q from q0; returns q_k (B, d_q) and L_inner before each step and after the last.

        Rows are independent: each row's loss depends only on its own q, so one backward of the summed loss
        gives every row its own gradient.
        """
        belief = self.initial_beliefs(history.prepared.shape[0])
        if not belief.requires_grad:  # frozen weights (e.g. requires_grad_(False)): q still needs a gradient
            belief = belief.detach().requires_grad_(True)
        losses = []
        for _ in range(steps):
            loss = self.inner_loss(belief, history)
            losses.append(loss.detach())
            (grad,) = torch.autograd.grad(loss.sum(), belief, create_graph=create_graph)
            belief = belief - self.inner_step_size() * grad
        with torch.no_grad():
            losses.append(self.inner_loss(belief, history))
        return belief, losses

    def encode_history(self, scenes: Tensor, actions: Tensor, outcomes: Tensor, mask: Tensor,
                       scene_tokens: SceneTokens | None = None) -> AttemptHistory:
        """scenes/outcomes (B, T, N, 3), actions (B, T, A), mask (B, T) -> encoded history."""
        batch, steps = scenes.shape[:2]
        flat = lambda t: t.reshape(batch * steps, *t.shape[2:])  # noqa: E731
        tokens = scene_tokens if scene_tokens is not None else self.encode_scene(flat(scenes))
        prepared = self.dynamics.prepare(tokens, flat(actions))
        target = self.encode_outcome(flat(scenes), flat(outcomes))
        return AttemptHistory(
            prepared.reshape(batch, steps, *prepared.shape[1:]), target.reshape(batch, steps, -1), mask
        )

    # -- outer loop -------------------------------------------------------------------------------------
    def meta_loss(self, scenes: Tensor, actions: Tensor, outcomes: Tensor, mask: Tensor, query_scene: Tensor,
                  query_action: Tensor, inner_steps: int, first_order: bool = False) -> dict[str, Tensor]:
        """Outer loss for a batch of (history, query) pairs.

        scenes/outcomes (B, H, N, 3), actions (B, H, A), mask (B, H) bool, query_scene (B, N, 3),
        query_action (B, A) the expert label. Returns "loss" plus detached diagnostics.
        """
        batch, steps = scenes.shape[:2]
        context = contextlib.nullcontext() if first_order else double_backward_attention()
        with context:
            all_tokens = self.encode_scene(torch.cat([scenes.reshape(batch * steps, *scenes.shape[2:]), query_scene]))
            history_tokens = SceneTokens(all_tokens.centers[: batch * steps], all_tokens.tokens[: batch * steps])
            query_tokens = SceneTokens(all_tokens.centers[batch * steps:], all_tokens.tokens[batch * steps:])
            history = self.encode_history(scenes, actions, outcomes, mask, scene_tokens=history_tokens)
            belief, inner_losses = self.adapt(history, inner_steps, create_graph=not first_order)
            nll = self.policy(belief, query_tokens).nll(query_action)
            loss = nll.mean()
            out = {"nll": nll.detach().mean(), "inner_loss_start": inner_losses[0].mean(),
                   "inner_loss_end": inner_losses[-1].mean()}
            if self.hp.dynamics_loss_weight > 0:
                # f learns to predict the outcome latents at the adapted belief. The targets are detached, so
                # this cannot pull E towards a constant; E still learns only through the inner loop.
                detached = AttemptHistory(history.prepared, history.target.detach(), history.mask)
                dynamics = self.inner_loss(belief.detach(), detached).mean()
                loss = loss + self.hp.dynamics_loss_weight * dynamics
                out["dynamics"] = dynamics.detach()
            if self.flow_decoder is not None:
                post = self.post_action_points(scenes, outcomes)
                error_m = self.flow_decoder(post, history.target) - outcomes
                reconstruction = (error_m * self.hp.coordinate_scale_per_m).square().sum(-1).mean(-1)
                weight = mask.to(reconstruction.dtype)
                recon = (reconstruction * weight).sum() / weight.sum().clamp(min=1.0)
                loss = loss + self.hp.reconstruction_weight * recon
                out["reconstruction"] = recon.detach()
        with torch.no_grad():
            out["nll_initial_belief"] = self.policy(self.initial_beliefs(batch), query_tokens).nll(query_action).mean()
        out["loss"] = loss
        return out
