"""Where cells run: this process (`--jobs 1`), local worker processes (`--jobs N`), or SLURM through submitit.

Cells are independent and write their own files, so every launcher gives the same `DIR/cells`. A task's dataset is
generated before its learned cells are dispatched (`harness.ensure_dataset`), so parallel cells never race on it.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from lerobot_scout.benchmark.harness import Sizes, run_cell

LAUNCHERS = ("local", "slurm", "submitit-local")


def _run_cell_quiet(out: str, task: str, method: str, sizes: Sizes, checkpoint: str | None = None) -> dict[str, Any]:
    """Worker entry point (no nested progress bars: several workers share the terminal)."""
    return run_cell(out, task, method, sizes, progress=False, checkpoint=checkpoint)


def run_cells(cells: list[tuple[str, str]], out: Path, sizes: Sizes, launcher: str = "local", jobs: int = 1,
              slurm_options: dict[str, Any] | None = None,
              on_start: Callable[[str, str], None] | None = None,
              checkpoints: dict[tuple[str, str], str] | None = None) -> Iterator[dict[str, Any]]:
    """Run the (task, method) cells and yield each finished cell as it completes; `checkpoints` maps a cell to an
    existing checkpoint to evaluate instead of training one."""
    checkpoints = checkpoints or {}
    if launcher not in LAUNCHERS:
        raise ValueError(f"launcher must be one of {LAUNCHERS}, got {launcher!r}")
    if launcher == "local" and jobs <= 1:
        for task, method in cells:
            if on_start:
                on_start(task, method)
            yield run_cell(out, task, method, sizes, progress=True, checkpoint=checkpoints.get((task, method)))
        return
    if launcher == "local":
        # spawn: the parent may hold OpenGL contexts and torch threads that a forked child must not inherit.
        with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as executor:
            futures = {executor.submit(_run_cell_quiet, str(out), t, m, sizes, checkpoints.get((t, m))): (t, m)
                       for t, m in cells}
            try:
                for future in as_completed(futures):
                    yield future.result()
            except BaseException:
                for future in futures:
                    future.cancel()
                for process in list((executor._processes or {}).values()):  # Python 3.11: no terminate_workers
                    process.terminate()
                raise
        return
    import submitit

    folder = Path(out) / "submitit"
    if launcher == "slurm":
        executor = submitit.AutoExecutor(folder=folder, cluster="slurm")
    else:
        executor = submitit.LocalExecutor(folder=folder)
    executor.update_parameters(**{"timeout_min": 24 * 60, **(slurm_options or {})})
    jobs_list = [executor.submit(_run_cell_quiet, str(out), t, m, sizes, checkpoints.get((t, m))) for t, m in cells]
    try:
        for job in jobs_list:
            yield job.result()
    except BaseException:
        for job in jobs_list:
            job.cancel(check=False)
        raise
