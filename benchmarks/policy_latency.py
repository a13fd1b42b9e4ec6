"""Prints SCOUT's `select_action` latency (k inner steps x attempts of history) and meta-training step time.

    python benchmarks/policy_latency.py [--presets cpu paper] [--repeats 10]

Latency is the median wall time of one `select_action` call for one env under `torch.inference_mode()` that
adapts over the given number of attempts: the buffer holds one fewer (the first frame of an episode has no
outcome), and the timed call records the last outcome, then adapts over all of them. The meta-training
step is forward + backward + AdamW on a batch drawn from the synthetic task.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from lerobot.configs.types import FeatureType, PolicyFeature

from lerobot_scout.policies.scout.configuration_scout import ScoutConfig
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy
from lerobot_scout.synthetic import generate_episodes


def make_policy(preset: str, num_points: int, **overrides) -> ScoutPolicy:
    features = dict(
        input_features={"observation.environment_state": PolicyFeature(FeatureType.ENV, (2, num_points, 3)),
                        "observation.state": PolicyFeature(FeatureType.STATE, (4,))},
        output_features={"action": PolicyFeature(FeatureType.ACTION, (3,))},
    )
    return ScoutPolicy(ScoutConfig(preset=preset, num_points=num_points, device="cpu", **features, **overrides))


def frames(num_points: int, attempts: int, seed: int = 0) -> list[dict]:
    episode = generate_episodes(1, seed, num_points, attempts)[0]
    return [{"observation.environment_state": torch.from_numpy(episode.environment_state[t])[None],
             "observation.state": torch.from_numpy(episode.state[t])[None]} for t in range(attempts)]


def select_action_ms(policy: ScoutPolicy, history: int, repeats: int, num_points: int) -> float:
    episode = frames(num_points, history + 2)
    times = []
    for _ in range(repeats):
        policy.reset()
        with torch.inference_mode():
            policy.config.adapt_belief = False  # filling the buffer records the same attempts, only faster
            for frame in episode[:history]:
                policy.select_action(frame)
            policy.config.adapt_belief = True
            start = time.perf_counter()
            policy.select_action(episode[history])  # adapts over `history` attempts
            times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def meta_step_s(policy: ScoutPolicy, batch_size: int, repeats: int, num_points: int) -> float:
    history = policy.config.history_length
    episodes = generate_episodes(batch_size, 0, num_points, history + 1)
    batch = {"observation.environment_state": torch.stack([torch.from_numpy(e.environment_state) for e in episodes]),
             "observation.state": torch.stack([torch.from_numpy(e.state) for e in episodes]),
             "action": torch.stack([torch.from_numpy(e.action[-1]) for e in episodes])}
    optimizer = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    policy.train()
    times = []
    for _ in range(repeats + 1):
        start = time.perf_counter()
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        times.append(time.perf_counter() - start)
    return statistics.median(times[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--presets", nargs="+", default=["cpu", "paper"])
    parser.add_argument("--num-points", type=int, default=1200)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--batch-size", type=int, default=16, help="meta-training batch (cpu preset)")
    parser.add_argument("--paper-batch-size", type=int, default=2, help="meta-training batch (paper preset)")
    parser.add_argument("--ks", type=int, nargs="+", default=[1, 5], help="inner steps to time")
    args = parser.parse_args()
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, N={args.num_points} points")
    print(f"{'preset':<7} {'k':>2} {'attempts':>8} {'select_action ms':>17}")
    for preset in args.presets:
        repeats = args.repeats if preset == "cpu" else max(2, args.repeats // 3)
        for k in args.ks:
            policy = make_policy(preset, args.num_points, eval_inner_steps=k).eval()
            for history in (1, 5, 20):
                ms = select_action_ms(policy, history, repeats, args.num_points)
                print(f"{preset:<7} {k:>2} {history:>8} {ms:>17.1f}", flush=True)
    for preset in args.presets:
        batch = args.batch_size if preset == "cpu" else args.paper_batch_size
        policy = make_policy(preset, args.num_points)
        seconds = meta_step_s(policy, batch, 3, args.num_points)
        c = policy.config
        print(f"meta-training step, {preset} preset: {seconds:.2f} s (batch {batch}, {c.history_length} attempts of "
              f"history, {c.inner_steps} inner steps, second order={not c.first_order})", flush=True)


if __name__ == "__main__":
    main()
