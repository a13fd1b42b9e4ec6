"""Does meta-training start to adapt? A short in-process run that prints the adapted vs q0 NLL gap.

    python benchmarks/adaptation_probe.py --root DATASET --steps 300 --overrides '{"history_length": 4}'

Trains a fresh SCOUT (CPU preset, the dataset's point count) on a LeRobotDataset with LeRobot's own dataset and
delta-timestamp windows, AdamW at the config's preset, and prints every 50 steps the mean adapted NLL, the NLL
at q0 and their gap (q0 minus adapted: > 0 once the belief helps), and the inner loss before/after the inner
steps. Minutes instead of a full `lerobot-train` run: the figure used to compare fixes of issue 13 early.
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
from lerobot.policies.factory import make_policy

import lerobot_scout  # noqa: F401  (registers the policy types)
from lerobot_scout.policies.scout.configuration_scout import ScoutConfig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", required=True, help="a LeRobotDataset folder (e.g. from scout-generate)")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--overrides", default="{}", help="ScoutConfig fields as JSON")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    meta = LeRobotDatasetMetadata("local/probe", root=args.root)
    config = ScoutConfig(device="cpu", num_points=meta.features["observation.environment_state"]["shape"][1],
                         **json.loads(args.overrides))
    dataset = LeRobotDataset("local/probe", root=args.root, delta_timestamps=resolve_delta_timestamps(config, meta))
    policy = make_policy(config, ds_meta=meta)  # as lerobot-train builds it: features and dataset defaults
    optimizer = torch.optim.AdamW(policy.parameters(), lr=config.optimizer_lr,
                                  weight_decay=config.optimizer_weight_decay)
    loader = torch.utils.data.DataLoader(dataset, batch_size=args.batch_size, shuffle=True, num_workers=1,
                                         drop_last=True, persistent_workers=True,
                                         generator=torch.Generator().manual_seed(args.seed))
    step, start, window = 0, time.perf_counter(), {}
    while step < args.steps:
        for batch in loader:
            loss, logs = policy.forward(batch)
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), config.optimizer_grad_clip_norm)
            optimizer.step()
            step += 1
            for key, value in logs.items():
                window.setdefault(key, []).append(value)
            if step % 50 == 0:
                mean = {key: sum(values) / len(values) for key, values in window.items()}
                window = {}
                print(f"step {step} ({time.perf_counter() - start:.0f} s): nll {mean['nll']:.3f}, q0 "
                      f"{mean['nll_initial_belief']:.3f}, gap {mean['nll_initial_belief'] - mean['nll']:.3f}; inner "
                      f"loss {mean['inner_loss_start']:.4f} -> {mean['inner_loss_end']:.4f}", flush=True)
            if step >= args.steps:
                break


if __name__ == "__main__":
    main()
