"""The prior over each task's hidden value, given the visible instance: what the oracle may know.

Continuous tasks say their own (`env.hidden_param_range()`, which their reset draws from): Pick Bar / Push Bar the
CoM offset uniformly in +-`com_offset_limit_m(bar length)` (the bar length is visible); Slide Brick the friction
uniformly in `FRICTION_RANGE`. Discrete tasks (Open Box,
Turn Faucet, the door) draw a mode index uniformly.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def hidden_range(env: Any) -> tuple[float, float] | np.ndarray:
    """(low, high) of a continuous hidden value for this instance, or the array of discrete mode values.

    `env` is the unwrapped task after `reset()` (the bar's length is part of the visible instance)."""
    if hasattr(env, "hidden_param_range"):  # the continuous tasks say their own prior
        return env.hidden_param_range()
    modes = getattr(env, "mode_names", None)
    if modes is None:
        from lerobot_scout.envs import ambiguous_door

        if isinstance(env, ambiguous_door.AmbiguousDoorEnv):
            modes = ambiguous_door.MODES
    if modes:
        return np.arange(len(modes), dtype=float)
    raise TypeError(f"no prior known for the hidden value of {type(env).__name__}")


def hidden_candidates(env: Any, grid_size: int) -> np.ndarray:
    """The oracle's candidates: every mode, or `grid_size` evenly spaced values over the continuous range."""
    prior = hidden_range(env)
    if isinstance(prior, np.ndarray):
        return prior
    if grid_size < 2:
        raise ValueError(f"grid_size must be >= 2, got {grid_size}")
    return np.linspace(prior[0], prior[1], grid_size)
