"""The pure-torch core: shapes, what starts at zero, the GMM likelihood, and gradients through the inner loop."""

from __future__ import annotations

import math

import pytest
import torch
from torch import nn

from lerobot_scout.core import AttemptHistory, GaussianMixture, ScoutModel
from lerobot_scout.core.layers import TransformerBlock, double_backward_attention

from conftest import SMALL_POINTS, small_config


def make_model(seed: int = 0, **overrides) -> ScoutModel:
    torch.manual_seed(seed)
    cfg = small_config(**overrides)
    cfg.resolve_dataset_defaults(None)  # what the policy does with no dataset: K = 4, cloud unless given
    return ScoutModel(cfg, action_dim=cfg.action_dim)


def random_history(model: ScoutModel, batch: int = 3, steps: int = 4, seed: int = 1) -> AttemptHistory:
    g = torch.Generator().manual_seed(seed)
    scenes = torch.rand(batch, steps, SMALL_POINTS, 3, generator=g) * 0.3
    outcomes = scenes + 0.05 * torch.randn(scenes.shape, generator=g)
    actions = torch.rand(batch, steps, model.action_dim, generator=g) * 0.3
    return model.encode_history(scenes, actions, outcomes, torch.ones(batch, steps, dtype=torch.bool))


def randomise_zero_init(model: ScoutModel) -> None:
    """Give the zero-initialised q paths of the policy non-zero weights, as after some training."""
    g = torch.Generator().manual_seed(7)
    with torch.no_grad():
        for p in model.policy.parameters():
            if torch.count_nonzero(p) == 0:
                p.copy_(0.1 * torch.randn(p.shape, generator=g))
        model.initial_belief.copy_(0.1 * torch.randn(model.initial_belief.shape, generator=g))


@pytest.mark.parametrize("action_dim,outcome_type", [(3, "cloud"), (6, "flow")])
@pytest.mark.parametrize("num_groups", [0, 12])
def test_shapes(action_dim: int, outcome_type: str, num_groups: int) -> None:
    model = make_model(action_dim=action_dim, outcome_type=outcome_type, num_groups=num_groups,
                       reconstruction_weight=1.0)
    cfg = model.hp
    points = torch.rand(2, SMALL_POINTS, 3)
    scene = model.encode_scene(points)
    tokens = num_groups or SMALL_POINTS
    assert scene.centers.shape == (2, tokens, 3) and scene.tokens.shape == (2, tokens, cfg.d_model)
    mixture = model.policy(model.initial_beliefs(2), scene)
    assert mixture.log_weights.shape == (2, tokens * cfg.num_components)
    assert mixture.means.shape == (2, tokens * cfg.num_components, action_dim)
    assert torch.allclose(mixture.log_weights.exp().sum(-1), torch.ones(2))
    if action_dim == 6:  # directions are unit vectors
        assert torch.allclose(mixture.means[..., 3:].norm(dim=-1), torch.ones(1), atol=1e-5)
    z = model.encode_outcome(points, 0.01 * torch.randn(2, SMALL_POINTS, 3))
    assert z.shape == (2, cfg.outcome_dim)
    # E ends in LayerNorm: zero mean, unit variance over the latent dims.
    assert torch.allclose(z.mean(-1), torch.zeros(2), atol=1e-5)
    assert torch.allclose(z.var(-1, unbiased=False), torch.ones(2), atol=1e-3)
    history = random_history(model)
    assert history.prepared.shape == (3, 4, tokens, cfg.d_model)
    assert model.dynamics(model.initial_beliefs(3), history.prepared).shape == (3, 4, cfg.outcome_dim)
    assert (model.flow_decoder is not None) == (outcome_type == "flow")


def test_policy_sees_the_belief_at_initialisation() -> None:
    """Only the residual projections q -> (dw, dmu) start at zero (Appendix A.2): FiLM and the q part of the
    heads do not, so the GMM depends on q from the first step. With every q path zeroed the outer loss gave
    exactly zero gradient to E, f and q0 and the belief never started to matter (issue 13, point 2)."""
    model = make_model()
    for layer in (model.policy.delta_weight, model.policy.delta_mean):
        assert torch.count_nonzero(layer.weight) == 0 and torch.count_nonzero(layer.bias) == 0
    scene = model.encode_scene(torch.rand(2, SMALL_POINTS, 3))
    a = model.policy(torch.zeros(2, model.hp.belief_dim), scene)
    b = model.policy(torch.randn(2, model.hp.belief_dim) * 5.0, scene)
    assert not torch.allclose(a.log_weights, b.log_weights)
    assert not torch.allclose(a.means, b.means)
    history = random_history(model)
    za = model.dynamics(torch.zeros(3, model.hp.belief_dim), history.prepared)
    zb = model.dynamics(torch.ones(3, model.hp.belief_dim), history.prepared)
    assert not torch.allclose(za, zb)


def test_outer_loss_reaches_encoder_dynamics_and_q0_at_initialisation() -> None:
    """At init, without the auxiliary dynamics term, the meta-gradient is non-zero for E, f and q0."""
    model = make_model(dynamics_loss_weight=0.0)
    grads = meta_gradients(model, first_order=False)
    for prefix in ("outcome_encoder.", "dynamics.", "initial_belief"):
        norm = sum(float(g.norm()) for n, g in grads.items() if n.startswith(prefix) and g is not None)
        assert norm > 0, f"no outer gradient reaches {prefix} at initialisation"


def test_gmm_nll_matches_closed_form_reference() -> None:
    g = torch.Generator().manual_seed(0)
    batch, components, dims = 4, 5, 6
    log_weights = torch.log_softmax(torch.randn(batch, components, generator=g), -1)
    means = torch.randn(batch, components, dims, generator=g)
    std = torch.tensor([0.02, 0.02, 0.02, 0.25, 0.25, 0.25])
    action = means[:, 0] + 0.03 * torch.randn(batch, dims, generator=g)
    nll = GaussianMixture(log_weights, means, std).nll(action)
    reference = torch.distributions.MixtureSameFamily(
        torch.distributions.Categorical(logits=log_weights),
        torch.distributions.Independent(torch.distributions.Normal(means, std.expand(batch, components, dims)), 1),
    )
    assert torch.allclose(nll, -reference.log_prob(action), rtol=1e-5, atol=1e-4)
    # One component, hand-written density.
    single = GaussianMixture(torch.zeros(1, 1), torch.zeros(1, 1, 3), torch.full((3,), 0.5))
    x = torch.tensor([[0.5, 0.0, 0.0]])
    expected = 0.5 * 1.0 + 3 * math.log(0.5) + 1.5 * math.log(2 * math.pi)
    assert single.nll(x).item() == pytest.approx(expected, rel=1e-6)


def test_inner_loop_lowers_inner_loss_and_moves_only_q() -> None:
    model = make_model(inner_lr=0.5)
    history = random_history(model)
    before = {n: p.detach().clone() for n, p in model.named_parameters()}
    belief, losses = model.adapt(history, steps=5, create_graph=False)
    assert (losses[-1] < losses[0]).all(), losses
    assert all(torch.all(b <= a + 1e-6) for a, b in zip(losses, losses[1:]))
    assert not torch.allclose(belief, model.initial_beliefs(3))
    for n, p in model.named_parameters():  # all weights frozen at test time
        assert torch.equal(p, before[n]), n


def test_rows_of_the_inner_loop_are_independent() -> None:
    model = make_model(inner_lr=0.5)
    history = random_history(model, batch=3)
    together, _ = model.adapt(history, steps=3, create_graph=False)
    alone, _ = model.adapt(AttemptHistory(history.prepared[1:2], history.target[1:2], history.mask[1:2]), 3, False)
    assert torch.allclose(together[1:2], alone, atol=1e-6)
    empty = AttemptHistory(history.prepared, history.target, torch.zeros_like(history.mask))
    unchanged, _ = model.adapt(empty, steps=3, create_graph=False)
    assert torch.equal(unchanged, model.initial_beliefs(3))


def test_learned_inner_step_sizes_scale_each_belief_dim_and_are_meta_trained() -> None:
    model = make_model(inner_lr=0.5, learn_inner_lr=True)
    history = random_history(model)
    assert torch.allclose(model.log_inner_lr.exp(), torch.full((model.hp.belief_dim,), 0.5))
    at_start, _ = model.adapt(history, steps=1, create_graph=False)
    fixed, _ = make_model(inner_lr=0.5).adapt(history, steps=1, create_graph=False)
    assert torch.allclose(at_start, fixed, atol=1e-6)  # starts as the fixed alpha
    with torch.no_grad():
        model.log_inner_lr[0] += math.log(2.0)  # dim 0 steps twice as far, the others as before
    scaled, _ = model.adapt(history, steps=1, create_graph=False)
    q0 = model.initial_beliefs(3)
    assert torch.allclose(scaled[:, 0] - q0[:, 0], 2 * (at_start[:, 0] - q0[:, 0]), atol=1e-6)
    assert torch.allclose(scaled[:, 1:], at_start[:, 1:], atol=1e-6)
    grads = meta_gradients(model, first_order=False)
    assert grads["log_inner_lr"] is not None and grads["log_inner_lr"].abs().sum() > 0


def meta_gradients(model: ScoutModel, first_order: bool) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(3)
    scenes = torch.rand(2, 3, SMALL_POINTS, 3, generator=g) * 0.3
    outcomes = scenes + 0.05 * torch.randn(scenes.shape, generator=g)
    actions = torch.rand(2, 3, model.action_dim, generator=g) * 0.3
    if model.action_dim == 6:
        actions[..., 3:] = nn.functional.normalize(actions[..., 3:], dim=-1)
    model.zero_grad()
    out = model.meta_loss(scenes, actions, outcomes, torch.ones(2, 3, dtype=torch.bool), scenes[:, 0], actions[:, 0],
                          inner_steps=2, first_order=first_order)
    out["loss"].backward()
    return {n: p.grad for n, p in model.named_parameters()}


@pytest.mark.parametrize("outcome_type,action_dim,dynamics_layers", [("cloud", 3, 1), ("flow", 6, 1), ("cloud", 3, 2)])
def test_second_order_gradients_reach_q0_and_every_weight(outcome_type: str, action_dim: int,
                                                          dynamics_layers: int) -> None:
    """With 2 dynamics blocks the meta-gradient also passes attention whose inputs depend on q."""
    model = make_model(outcome_type=outcome_type, action_dim=action_dim, reconstruction_weight=0.0,
                       dynamics_layers=dynamics_layers)
    randomise_zero_init(model)
    grads = meta_gradients(model, first_order=False)
    missing = [n for n, g in grads.items() if g is None or torch.count_nonzero(g) == 0]
    assert not missing, f"no gradient through the inner loop for {missing}"


def test_first_order_drops_the_encoder_and_dynamics_gradients() -> None:
    model = make_model(dynamics_loss_weight=0.0)  # the auxiliary term would train f directly
    randomise_zero_init(model)
    grads = meta_gradients(model, first_order=True)
    assert torch.count_nonzero(grads["initial_belief"]) > 0
    for name, grad in grads.items():
        if name.startswith(("outcome_encoder.", "dynamics.")):
            assert grad is None or torch.count_nonzero(grad) == 0, name


def second_derivative_through_attention(blocks: nn.ModuleList, tokens: torch.Tensor, belief: torch.Tensor) -> None:
    """d/dq of a loss, then backward of that gradient: what meta-training does to the inner loop."""
    x = tokens
    for block in blocks:
        x = block(x, belief)
    (grad,) = torch.autograd.grad(x.square().mean(), belief, create_graph=True)
    grad.square().sum().backward()


def test_double_backward_attention_gives_fused_attention_a_second_derivative() -> None:
    """Why meta_loss runs inside `double_backward_attention()`: on (B, heads, G, d) float32 CPU inputs torch
    picks the fused flash kernel, which has no double backward. Two FiLM blocks, so the second block's attention
    sees q (today's dynamics inputs are (B, T, G, d), which torch routes to the math kernel anyway)."""
    torch.manual_seed(0)
    blocks = nn.ModuleList(TransformerBlock(32, 2, cond_dim=8) for _ in range(2))
    tokens = torch.randn(3, 12, 32)
    belief = torch.randn(3, 8, requires_grad=True)
    with pytest.raises(RuntimeError, match="flash_attention.*not implemented"):
        second_derivative_through_attention(blocks, tokens, belief)
    blocks.zero_grad()
    with double_backward_attention():
        second_derivative_through_attention(blocks, tokens, belief)
    missing = [n for n, p in blocks.named_parameters() if p.grad is None or torch.count_nonzero(p.grad) == 0]
    assert not missing, missing


def test_door_flow_tokens_carry_the_flow_alone() -> None:
    """The first encoder block's values are the flow embedding alone (Appendix A.3): moving the points while
    keeping the same groups and flows leaves the flow tokens unchanged; the position tokens do change."""
    model = make_model(action_dim=6, outcome_type="flow", reconstruction_weight=1.0)
    encoder = model.outcome_encoder
    points = torch.rand(1, SMALL_POINTS, 3)
    flow = 0.01 * torch.randn(1, SMALL_POINTS, 3)
    _, groups = encoder.position_tokenizer(points)
    shifted = points + torch.tensor([0.2, -0.1, 0.05])
    shifted_groups = type(groups)(groups.centers + torch.tensor([0.2, -0.1, 0.05]), groups.neighbour_index)
    flow_tokens, _ = encoder.flow_tokenizer(points, features=flow, groups=groups)
    moved_tokens, _ = encoder.flow_tokenizer(shifted, features=flow, groups=shifted_groups)
    assert torch.allclose(flow_tokens, moved_tokens, atol=1e-6)
    position_tokens, _ = encoder.position_tokenizer(points, groups=groups)
    moved_position_tokens, _ = encoder.position_tokenizer(shifted, groups=shifted_groups)
    assert not torch.allclose(position_tokens, moved_position_tokens)


def test_inner_loss_is_the_papers_squared_norm() -> None:
    """L_inner(q) = 1/T sum_t ||f(q, a_t, o_t) - E(o_t+1)||^2 over a row's valid attempts: summed over the latent
    dims (a mean would divide the inner step by d_z; with it q barely moved in meta-training)."""
    model = make_model()
    history = random_history(model, batch=2, steps=4)
    history.mask[1, 2:] = False  # row 1 has two valid attempts
    belief = model.initial_beliefs(2)
    predicted = model.dynamics(belief, history.prepared)
    squared_norm = (predicted - history.target).square().sum(-1)
    expected = torch.stack([squared_norm[0].mean(), squared_norm[1, :2].mean()])
    assert torch.allclose(model.inner_loss(belief, history), expected, atol=1e-6)
