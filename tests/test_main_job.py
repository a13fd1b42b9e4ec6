"""The main job resumes an interrupted folder without redoing finished stages, and refuses other settings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--episodes", "3", "--attempts", "3", "--steps", "2", "--log-freq", "1", "--eval-episodes", "2",
        "--eval-batch-size", "2", "--num-points", "64", "--workers", "1"]


def main_job(workdir: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "examples" / "main_job.py"), "--workdir", str(workdir), *TINY,
                           *extra], capture_output=True, text=True, timeout=600)


def test_main_job_resumes_and_refuses_other_settings(tmp_path: Path) -> None:
    workdir = tmp_path / "job"
    first = main_job(workdir)
    assert first.returncode == 0, first.stderr[-2000:]
    results = json.loads((workdir / "results.json").read_text())
    assert set(results["variants"]) == {"SCOUT (adapted q)", "same checkpoint, q = q0"}
    assert all(len(v["attempts"]) == 2 for v in results["variants"].values())
    # An interrupted evaluation: its file is gone, the rest is kept and only it runs again.
    (workdir / "eval" / "q0.json").unlink()
    weights = workdir / "train" / "checkpoints" / "last" / "pretrained_model" / "model.safetensors"
    trained_at = weights.stat().st_mtime_ns
    second = main_job(workdir)
    assert second.returncode == 0, second.stderr[-2000:]
    assert "kept the complete dataset" in second.stdout and "kept the finished checkpoint" in second.stdout
    assert "eval SCOUT (adapted q): kept" in second.stdout and "eval same checkpoint, q = q0: 2 episodes" in second.stdout
    assert weights.stat().st_mtime_ns == trained_at
    rerun = json.loads((workdir / "results.json").read_text())["variants"]
    for name, variant in results["variants"].items():  # the same seeds give the same episodes (seeded sampling)
        for key in ("seeds", "attempts", "successes"):
            assert rerun[name][key] == variant[key], (name, key)
    refused = main_job(workdir, "--seed", "1")
    assert refused.returncode == 2 and "other settings (seed: 0 -> 1)" in refused.stderr
