"""Point-cloud building blocks shared by the policy head, the dynamics model and the outcome encoder.

Pure torch (no LeRobot import). Attention goes through `scaled_dot_product_attention`; callers that need
second-order gradients (meta-training) run inside `double_backward_attention()`, because the fused CPU
flash kernel has no double backward.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.nn.attention import SDPBackend, sdpa_kernel


@contextlib.contextmanager
def double_backward_attention() -> Iterator[None]:
    """Route attention through the math kernel, which supports gradients of gradients."""
    with sdpa_kernel([SDPBackend.MATH]):
        yield


class PointGroups(NamedTuple):
    """Which points make up each token: reused when a second feature (flow) is grouped like the positions."""

    centers: Tensor  # (B, G, 3)
    neighbour_index: Tensor | None  # (B, G, k) indices into the N points; None for one token per point


def farthest_point_sample(points: Tensor, num_samples: int) -> Tensor:
    """Indices (B, num_samples) of a deterministic farthest-point subset, starting at point 0."""
    batch, num_points, _ = points.shape
    index = torch.zeros(batch, num_samples, dtype=torch.long, device=points.device)
    min_dist = torch.full((batch, num_points), float("inf"), device=points.device, dtype=points.dtype)
    last = torch.zeros(batch, dtype=torch.long, device=points.device)
    rows = torch.arange(batch, device=points.device)
    for i in range(1, num_samples):
        dist = (points - points[rows, last][:, None]).square().sum(-1)
        min_dist = torch.minimum(min_dist, dist)
        last = min_dist.argmax(-1)
        index[:, i] = last
    return index


def group_points(points: Tensor, num_groups: int, group_size: int) -> PointGroups:
    """Farthest-point centres with their k nearest neighbours; `num_groups=0` keeps one token per point."""
    if num_groups == 0:
        return PointGroups(points, None)
    with torch.no_grad():
        center_index = farthest_point_sample(points.detach(), num_groups)
        rows = torch.arange(points.shape[0], device=points.device)[:, None]
        centers = points.detach()[rows, center_index]
        dist = torch.cdist(centers, points.detach())
        neighbour_index = dist.topk(group_size, dim=-1, largest=False).indices
    return PointGroups(points[rows, center_index], neighbour_index)


def gather_groups(values: Tensor, groups: PointGroups) -> Tensor:
    """(B, N, C) per-point values -> (B, G, k, C) values of each token's points."""
    batch, groups_count, k = groups.neighbour_index.shape
    flat = groups.neighbour_index.reshape(batch, groups_count * k)
    picked = torch.gather(values, 1, flat[..., None].expand(-1, -1, values.shape[-1]))
    return picked.reshape(batch, groups_count, k, values.shape[-1])


class PointTokenizer(nn.Module):
    """Embeds a point cloud (plus optional per-point features) into tokens.

    With `num_groups > 0` (the CPU preset) points are grouped around farthest-point centres and each group is
    summarised by a small PointNet (shared MLP + max-pool) on coordinates relative to its centre, which cuts
    attention cost from N^2 to G^2. With `num_groups = 0` (the paper preset) every point is a token embedded by
    a linear projection, as in the paper.
    """

    def __init__(self, d_model: int, feature_dim: int = 3, num_groups: int = 0, group_size: int = 32,
                 coordinate_scale_per_m: float = 10.0, embed_positions: bool = True):
        """`embed_positions=False`: tokens carry the features alone, no embedding of where the points (or group
        centres) are; the door's flow tokens, which must be flow-only values (Appendix A.3)."""
        super().__init__()
        self.scale = coordinate_scale_per_m
        self.num_groups = num_groups
        self.group_size = group_size
        if num_groups == 0:
            self.point_embed = nn.Linear(feature_dim, d_model)
        else:
            self.point_embed = nn.Sequential(
                nn.Linear(feature_dim, d_model), nn.GELU(), nn.Linear(d_model, d_model)
            )
        self.center_embed = nn.Linear(3, d_model) if embed_positions else None

    def group(self, points: Tensor) -> PointGroups:
        return group_points(points, self.num_groups, self.group_size)

    def forward(self, points: Tensor, features: Tensor | None = None, groups: PointGroups | None = None) -> tuple[Tensor, PointGroups]:
        """points (B, N, 3) in metres, features (B, N, C) in metres or None (then the coordinates are the
        features). Metres are scaled to O(1) network units, so that the scene, not the biases, drives the
        embeddings."""
        groups = groups if groups is not None else self.group(points)
        if groups.neighbour_index is None:
            per_point = points if features is None else features
            tokens, centers = self.point_embed(per_point * self.scale), points
        else:
            if features is None:
                local = gather_groups(points, groups) - groups.centers[:, :, None]
            else:
                local = gather_groups(features, groups)
            tokens, centers = self.point_embed(local * self.scale).amax(dim=2), groups.centers
        if self.center_embed is not None:
            tokens = tokens + self.center_embed(centers * self.scale)
        return tokens, groups


class TransformerBlock(nn.Module):
    """Pre-norm self-attention block; with `cond_dim`, FiLM on the feed-forward output (scale, shift from q)."""

    def __init__(self, d_model: int, num_heads: int, ff_mult: int = 2, cond_dim: int | None = None):
        super().__init__()
        if d_model % num_heads:
            raise ValueError(f"d_model={d_model} must be divisible by num_heads={num_heads}")
        self.num_heads = num_heads
        self.norm_attn = nn.LayerNorm(d_model)
        self.qk = nn.Linear(d_model, 2 * d_model)
        self.v = nn.Linear(d_model, d_model)
        self.out = nn.Linear(d_model, d_model)
        self.norm_ff = nn.LayerNorm(d_model)
        self.ff = nn.Sequential(nn.Linear(d_model, ff_mult * d_model), nn.GELU(), nn.Linear(ff_mult * d_model, d_model))
        self.film = nn.Linear(cond_dim, 2 * d_model) if cond_dim else None

    def _heads(self, x: Tensor) -> Tensor:
        *lead, tokens, width = x.shape
        return x.reshape(*lead, tokens, self.num_heads, width // self.num_heads).transpose(-2, -3)

    def forward(self, x: Tensor, cond: Tensor | None = None, value_source: Tensor | None = None,
                key_mask: Tensor | None = None) -> Tensor:
        """x (..., T, d); cond (..., cond_dim) broadcast over tokens; value_source replaces x for the values;
        key_mask (..., T) bool, True where a token may be attended to (each row needs at least one)."""
        h = self.norm_attn(x)
        query, key = self.qk(h).chunk(2, dim=-1)
        value = self.v(h if value_source is None else self.norm_attn(value_source))
        attn_mask = None if key_mask is None else key_mask[..., None, None, :]
        attended = F.scaled_dot_product_attention(self._heads(query), self._heads(key), self._heads(value),
                                                  attn_mask=attn_mask)
        x = x + self.out(attended.transpose(-2, -3).flatten(-2))
        h = self.ff(self.norm_ff(x))
        if self.film is not None:
            scale, shift = self.film(cond).unsqueeze(-2).chunk(2, dim=-1)
            h = h * (1 + scale) + shift
        return x + h


def mlp(in_dim: int, hidden_dim: int, out_dim: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(in_dim, hidden_dim), nn.GELU(), nn.Linear(hidden_dim, out_dim))
