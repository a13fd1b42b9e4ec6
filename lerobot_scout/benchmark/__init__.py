"""The benchmark harness behind `scout-benchmark` (docs/benchmark.md): exact attempt counting (`counting`),
reference agents and checkpoint loading (`agents`, `priors`), cells and their files (`harness`), the paper's
statistics (`statistics`), the report and plots (`report`), and where cells run (`launchers`).

Nothing heavy is imported here, so `import lerobot_scout.benchmark` stays light.
"""
