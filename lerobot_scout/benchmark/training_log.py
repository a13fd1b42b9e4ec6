"""Training diagnostics without a wandb account: read the history of a `lerobot-train --wandb.mode=offline` run.

`lerobot-train` sends a policy's extra `forward()` outputs (SCOUT: `nll`, `nll_initial_belief`, `inner_loss_start`,
`inner_loss_end`, ...) only to wandb; its console log shows `loss`. With `--wandb.enable=true --wandb.mode=offline`
wandb writes every logged step to `<output_dir>/wandb/offline-run-*/run-*.wandb` on disk, with no network and no
login. `read_offline_history` scans that file with wandb's own record reader (the one `wandb sync` uses to upload it
later), so the same run can be kept as CSV/PNG here and still be synced to wandb.ai (`wandb sync DIR`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

# The adaptation diagnostics plotted by `plot_diagnostics` (those a policy logs; others are skipped).
NLL_KEYS = ("nll", "nll_initial_belief")
INNER_KEYS = ("inner_loss_start", "inner_loss_end")


def offline_run_files(output_dir: Path) -> list[Path]:
    """The `.wandb` files of the offline runs under a `lerobot-train` output dir, oldest first."""
    return sorted(Path(output_dir).glob("wandb/offline-run-*/run-*.wandb"))


def read_offline_history(run_file: Path) -> list[dict[str, Any]]:
    """Every history row (one per logged training step) of an offline wandb run, keys without the `train/`
    prefix; a run still being written yields the rows complete so far."""
    from wandb.proto import wandb_internal_pb2
    from wandb.sdk.internal import datastore

    store = datastore.DataStore()
    store.open_for_scan(str(run_file))
    rows = []
    while True:
        try:
            data = store.scan_data()
        except (AssertionError, ValueError, OSError):  # the record being written right now
            break
        if data is None:
            break
        record = wandb_internal_pb2.Record()
        record.ParseFromString(data)
        if record.WhichOneof("record_type") != "history":
            continue
        row = {}
        for item in record.history.item:
            key = item.key or "/".join(item.nested_key)
            row[key.removeprefix("train/")] = json.loads(item.value_json)
        if "steps" in row:
            rows.append(row)
    return rows


def wait_for_history(run_file: Path, expected_rows: int, timeout_s: float = 30.0) -> list[dict[str, Any]]:
    """`read_offline_history` once it holds `expected_rows` rows (or after `timeout_s`): wandb's service process
    may still be flushing the file when the run (or the `lerobot-train` process) has returned."""
    import time

    deadline = time.monotonic() + timeout_s
    rows = read_offline_history(run_file)
    while len(rows) < expected_rows and time.monotonic() < deadline:
        time.sleep(0.5)
        rows = read_offline_history(run_file)
    return rows


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    keys = sorted({k for row in rows for k in row if not k.startswith("_")}, key=lambda k: (k != "steps", k))
    with Path(path).open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def plot_diagnostics(rows: list[dict[str, Any]], path: Path) -> None:
    """Two panels over training steps: adapted vs q0 NLL of the expert action, inner loss before vs after."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    steps = [row["steps"] for row in rows]
    labels = {"nll": "adapted q", "nll_initial_belief": "q0", "inner_loss_start": "before adaptation",
              "inner_loss_end": "after adaptation"}
    for axis, keys, title in ((axes[0], NLL_KEYS, "GMM NLL of the expert action"),
                              (axes[1], INNER_KEYS, "inner (dynamics) loss")):
        for key in keys:
            if any(key in row for row in rows):
                axis.plot(steps, [row.get(key, float("nan")) for row in rows], label=labels[key])
        axis.set_title(title)
        axis.set_xlabel("training step")
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
