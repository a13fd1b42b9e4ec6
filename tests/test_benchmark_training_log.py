"""Training diagnostics from an offline wandb run (what `lerobot-train --wandb.mode=offline` writes), read back
with wandb's own record reader into the main job's CSV and PNG."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from lerobot_scout.benchmark import training_log


def test_offline_wandb_history_becomes_csv_and_png(tmp_path: Path, monkeypatch) -> None:
    wandb = pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    # lerobot-train logs `train/<key>` with `train/steps`, under <output_dir>/wandb (WandBLogger's layout).
    run = wandb.init(project="scout_test", dir=str(tmp_path), mode="offline")
    for step in (2, 4, 6):
        run.log({"train/steps": step, "train/loss": -step, "train/nll": -step - 0.5,
                 "train/nll_initial_belief": -step + 0.5, "train/inner_loss_start": 1.0 / step,
                 "train/inner_loss_end": 0.5 / step}, step=step)
    run.finish()

    files = training_log.offline_run_files(tmp_path)
    assert len(files) == 1
    rows = training_log.wait_for_history(files[0], expected_rows=3)
    assert [row["steps"] for row in rows] == [2, 4, 6]
    assert [row["nll_initial_belief"] - row["nll"] for row in rows] == pytest.approx([1.0, 1.0, 1.0])
    training_log.write_csv(rows, tmp_path / "diagnostics.csv")
    with (tmp_path / "diagnostics.csv").open() as handle:
        table = list(csv.DictReader(handle))
    assert list(table[0])[0] == "steps" and float(table[2]["inner_loss_end"]) == pytest.approx(0.5 / 6)
    training_log.plot_diagnostics(rows, tmp_path / "diagnostics.png")
    assert (tmp_path / "diagnostics.png").stat().st_size > 1000
