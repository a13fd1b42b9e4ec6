"""The paper's learned baselines in pure torch (Appendix "Baseline and Ablation Details").

Each one is SCOUT's `PointCloudGMM` (the same scene tokeniser and GMM head) with another conditioning signal:
- `RawGMMModel` ("Raw GMM"): no conditioning at all (a head with `context_dim=0`).
- `HistoryGMMModel` ("History-conditioned GMM"): a feed-forward history context. Each attempt is a token from
  `AttemptEncoder` (before branch: the pre-action cloud with action-conditioned point features; after branch:
  the post-action cloud; self-attention trunks, mean pooling, an MLP fusion); a cross-attempt self-attention
  mixes the tokens, a masked mean pools them and a projection gives the context; a learned null context
  stands in for an empty history.
- `PearlModel` ("PEARL-Style"): each attempt token gives a Gaussian factor (mu_i, v_i); the factors combine by
  the product of Gaussians; an empty history is the prior N(0, I); training samples z with the
  reparameterisation trick, adds `kl_weight` * KL(q(z|c) || N(0, I)) and drops the history (z = 0) on
  `history_dropout` of the samples. The encoder sees scene, action and post-action cloud: no reward, no
  success flag.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from lerobot_scout.core.layers import PointTokenizer, mlp
from lerobot_scout.core.model import (
    PointCloudGMM,
    SceneTokens,
    ScoutHyperparams,
    action_conditioned_tokens,
    transformer_stack,
)

MIN_FACTOR_VARIANCE = 1e-4  # floor on each PEARL factor's variance, so a single attempt cannot give v = 0


@dataclass
class AttemptWindow:
    """A training sample's history and query: scenes/outcomes (B, H, N, 3), actions (B, H, A), mask (B, H) bool
    (True where attempt h is real), query_scene (B, N, 3), query_action (B, A) the expert label."""

    scenes: Tensor
    actions: Tensor
    outcomes: Tensor
    mask: Tensor
    query_scene: Tensor
    query_action: Tensor


class AttemptEncoder(nn.Module):
    """(P_before, a, P_after) -> one attempt token (R, d_model).

    Before branch: the pre-action cloud's tokens plus where the action lands relative to each token (the same
    action conditioning as SCOUT's f), then self-attention. After branch: the post-action cloud, then
    self-attention. Both are normalised, mean pooled and fused by an MLP.
    """

    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__()
        self.scale = hp.coordinate_scale_per_m
        self.before_tokenizer = PointTokenizer(hp.d_model, 3, hp.num_groups, hp.group_size, hp.coordinate_scale_per_m)
        self.action_embed = mlp(3 + action_dim, hp.d_model, hp.d_model)
        self.before_blocks = transformer_stack(hp, hp.encoder_layers)
        self.before_norm = nn.LayerNorm(hp.d_model)
        self.after_tokenizer = PointTokenizer(hp.d_model, 3, hp.num_groups, hp.group_size, hp.coordinate_scale_per_m)
        self.after_blocks = transformer_stack(hp, hp.encoder_layers)
        self.after_norm = nn.LayerNorm(hp.d_model)
        self.fuse = mlp(2 * hp.d_model, hp.d_model, hp.d_model)

    def forward(self, before_points: Tensor, action: Tensor, after_points: Tensor) -> Tensor:
        tokens, groups = self.before_tokenizer(before_points)
        x = action_conditioned_tokens(SceneTokens(groups.centers, tokens), action, self.action_embed, self.scale)
        for block in self.before_blocks:
            x = block(x)
        y, _ = self.after_tokenizer(after_points)
        for block in self.after_blocks:
            y = block(y)
        return self.fuse(torch.cat([self.before_norm(x).mean(-2), self.after_norm(y).mean(-2)], dim=-1))


class RawGMMModel(PointCloudGMM):
    """The GMM head alone: no belief, no dynamics, no outcome encoder; imitation of the expert action."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__(hp, action_dim, context_dim=0)

    def loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        """GMM NLL of the expert action at the query scene; the history in `window` is ignored."""
        nll = self.policy(None, self.encode_scene(window.query_scene)).nll(window.query_action)
        return {"loss": nll.mean(), "nll": nll.detach().mean()}


class AttemptContextGMM(PointCloudGMM):
    """A GMM head conditioned on a context computed from attempt tokens (history GMM and PEARL)."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int, context_dim: int):
        super().__init__(hp, action_dim, context_dim)
        self.attempt_encoder = AttemptEncoder(hp, action_dim)

    def encode_attempts(self, scenes: Tensor, actions: Tensor, outcomes: Tensor) -> Tensor:
        """scenes/outcomes (R, N, 3), actions (R, A) -> attempt tokens (R, d)."""
        return self.attempt_encoder(scenes, actions, self.post_action_points(scenes, outcomes))

    def encode_window(self, window: AttemptWindow) -> Tensor:
        """Every attempt of the window at once -> (B, H, d)."""
        batch, steps = window.scenes.shape[:2]
        flat = lambda t: t.reshape(batch * steps, *t.shape[2:])  # noqa: E731
        tokens = self.encode_attempts(flat(window.scenes), flat(window.actions), flat(window.outcomes))
        return tokens.reshape(batch, steps, -1)


class HistoryGMMModel(AttemptContextGMM):
    """Appendix "History-conditioned GMM": the head conditioned on a feed-forward history context in R^{d_z}."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__(hp, action_dim, context_dim=hp.outcome_dim)
        self.cross_attempt = transformer_stack(hp, hp.encoder_layers)
        self.context_norm = nn.LayerNorm(hp.d_model)
        self.context_out = nn.Linear(hp.d_model, hp.outcome_dim)
        self.null_context = nn.Parameter(torch.zeros(hp.outcome_dim))

    def context(self, tokens: Tensor, mask: Tensor) -> Tensor:
        """Attempt tokens (B, T, d) with mask (B, T) -> context (B, d_z); the learned null context where a row has
        no attempt (including T = 0)."""
        batch = tokens.shape[0]
        null = self.null_context.expand(batch, -1)
        if tokens.shape[1] == 0:
            return null
        has_history = mask.any(-1)
        # A row without attempts attends to its padding (never to nothing, which is NaN) and is then replaced.
        key_mask = mask | ~has_history[:, None]
        x = tokens
        for block in self.cross_attempt:
            x = block(x, key_mask=key_mask)
        weight = mask.to(x.dtype)[..., None]
        pooled = (self.context_norm(x) * weight).sum(1) / weight.sum(1).clamp(min=1.0)
        return torch.where(has_history[:, None], self.context_out(pooled), null)

    def loss(self, window: AttemptWindow) -> dict[str, Tensor]:
        context = self.context(self.encode_window(window), window.mask)
        nll = self.policy(context, self.encode_scene(window.query_scene)).nll(window.query_action)
        return {"loss": nll.mean(), "nll": nll.detach().mean()}


def product_of_gaussians(mean: Tensor, variance: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
    """PEARL's permutation-invariant combination of diagonal Gaussian factors (paper, Appendix "PEARL-Style"):
    1/v = sum_i 1/v_i and mu = v * sum_i mu_i / v_i over the valid factors.

    mean/variance (B, T, L), mask (B, T) -> (mean, variance) (B, L); a row without factors gets N(0, I).
    """
    weight = mask.to(mean.dtype)[..., None]
    empty = ~mask.any(-1)[:, None]
    # Padded slots may hold anything (zeros, when envs of one batch have histories of different lengths): 0 / 0
    # there would be NaN however small its weight, so they get variance 1 before the division.
    variance = torch.where(weight > 0, variance, torch.ones_like(variance))
    precision = (weight / variance).sum(1)
    # Division only where there is a factor: 1/0 would poison the gradient even on the branch not taken.
    safe_precision = torch.where(empty, torch.ones_like(precision), precision)
    posterior_variance = torch.where(empty, torch.ones_like(precision), 1.0 / safe_precision)
    posterior_mean = torch.where(empty, torch.zeros_like(precision),
                                 (weight * mean / variance).sum(1) / safe_precision)
    return posterior_mean, posterior_variance


def kl_to_standard_normal(mean: Tensor, variance: Tensor) -> Tensor:
    """KL(N(mean, diag variance) || N(0, I)) per row (B,)."""
    return 0.5 * (variance + mean.square() - 1.0 - variance.log()).sum(-1)


class PearlModel(AttemptContextGMM):
    """Appendix "PEARL-Style": per-attempt Gaussian factors over z in R^{latent_dim}, product of Gaussians,
    N(0, I) prior, KL bottleneck, posterior sampling."""

    def __init__(self, hp: ScoutHyperparams, action_dim: int):
        super().__init__(hp, action_dim, context_dim=hp.latent_dim)
        self.factor_head = nn.Linear(hp.d_model, 2 * hp.latent_dim)

    def factors(self, tokens: Tensor) -> tuple[Tensor, Tensor]:
        """Attempt tokens (..., d) -> factor mean and variance (..., L)."""
        mean, raw = self.factor_head(tokens).chunk(2, dim=-1)
        return mean, F.softplus(raw) + MIN_FACTOR_VARIANCE

    def loss(self, window: AttemptWindow, generator: torch.Generator | None = None) -> dict[str, Tensor]:
        mean_i, variance_i = self.factors(self.encode_window(window))
        mean, variance = product_of_gaussians(mean_i, variance_i, window.mask)
        noise = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        latent = mean + variance.sqrt() * noise
        drop = torch.rand(mean.shape[0], generator=generator, device=mean.device) < self.hp.history_dropout
        latent = torch.where(drop[:, None], torch.zeros_like(latent), latent)
        kl = torch.where(drop, torch.zeros_like(mean[:, 0]), kl_to_standard_normal(mean, variance))
        nll = self.policy(latent, self.encode_scene(window.query_scene)).nll(window.query_action)
        loss = nll.mean() + self.hp.kl_weight * kl.mean()
        return {"loss": loss, "nll": nll.detach().mean(), "kl": kl.detach().mean(),
                "history_dropped": drop.float().mean()}
