"""After a short CPU meta-training on the synthetic tilting-bar task, adaptation must clearly pay off.

The hidden centre of mass shows only in the outcomes (tilt after a lift), so a policy acting on q0 can only
spread its mixture along the bar, while the adapted belief can point at the centre of mass. Both NLLs are
computed by the same trained weights on the same held-out queries; only the inner loop differs. We require
the adapted NLL to be lower by >= 1 nat on average (a factor e in likelihood) and a one-sided Wilcoxon
signed-rank test over 100 held-out episodes at p < 1e-3: with identical weights, chance cannot produce that.
"""

from __future__ import annotations

import torch
from scipy.stats import wilcoxon

from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy

from conftest import small_config, synthetic_batch

NUM_POINTS = 128
HISTORY = 4


def test_adapted_belief_beats_initial_belief_on_held_out_episodes() -> None:
    torch.manual_seed(0)
    config = small_config(num_points=NUM_POINTS, history_length=HISTORY, num_groups=16, group_size=16, d_model=64,
                          num_heads=4, policy_layers=2, dynamics_layers=2, belief_dim=32, outcome_dim=32,
                          inner_steps=3, inner_lr=1.0)
    policy = ScoutPolicy(config)
    train = synthetic_batch(400, HISTORY, NUM_POINTS, seed=0)
    held_out = synthetic_batch(100, HISTORY, NUM_POINTS, seed=1)
    optimizer = torch.optim.AdamW(policy.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    for _ in range(400):
        index = torch.randint(0, 400, (16,), generator=generator)
        loss, _ = policy.forward({k: v[index] for k, v in train.items()})
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 10.0)
        optimizer.step()

    policy.eval()
    model = policy.model
    env, state = held_out["observation.environment_state"], held_out["observation.state"]
    mask = state[:, 1:, 3] > 0.5
    history = model.encode_history(env[:, :-1, 0], state[:, 1:, :3], env[:, 1:, 1], mask)
    adapted, inner = model.adapt(history, steps=config.inner_steps, create_graph=False)
    with torch.no_grad():
        query = model.encode_scene(env[:, -1, 0])
        nll_adapted = model.policy(adapted.detach(), query).nll(held_out["action"])
        nll_initial = model.policy(model.initial_beliefs(100), query).nll(held_out["action"])
    gain = (nll_initial - nll_adapted).mean().item()
    p_value = wilcoxon(nll_initial.numpy(), nll_adapted.numpy(), alternative="greater").pvalue
    print(f"held-out NLL adapted {nll_adapted.mean():.2f}, q0 {nll_initial.mean():.2f}, gain {gain:.2f} nats, "
          f"Wilcoxon p = {p_value:.2g}")
    assert (inner[-1] < inner[0]).float().mean() > 0.9  # the inner loop fits the outcomes it saw
    assert gain >= 1.0, f"adaptation gained only {gain:.2f} nats"
    assert p_value < 1e-3, p_value
