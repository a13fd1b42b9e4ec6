"""What every `scout_franka` backend provides: episodes (instances) and whole attempts, clouds in the task frame."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lerobot_scout.robots.scout_franka.primitives import Step


class NotConnectedError(RuntimeError):
    """The robot was used before `connect()` (nothing moves without it)."""


@dataclass
class AttemptResult:
    executed_action: np.ndarray  # (A,) what was executed (replay: the recorded attempt's action)
    outcome: np.ndarray  # (M, 3) outcome array of the contract (cloud, or flow of the previous scene's points)
    scene: np.ndarray  # (M', 3) the scene after the attempt: the next attempt's scene
    is_success: bool
    hidden_param: float  # the recorded/known hidden value (NaN where unknown)
    details: dict[str, Any] = field(default_factory=dict)


class AttemptBackend(abc.ABC):
    """One instance per episode; `attempt` runs (or serves) one whole attempt."""

    # A backend whose clouds keep their point order within an episode (replay, sim): the robot then draws one
    # subset of points per episode, so a flow outcome stays aligned with the previous scene's points.
    fixed_point_order: bool = False
    # Where the camera is (task frame), when known: the side of a surface the cloud shows.
    viewpoint_m: np.ndarray | None = None

    @property
    @abc.abstractmethod
    def is_connected(self) -> bool: ...

    @abc.abstractmethod
    def connect(self) -> None: ...

    @abc.abstractmethod
    def disconnect(self) -> None: ...

    @property
    def num_episodes(self) -> int | None:
        """Recorded episodes to choose from (None: live instances)."""
        return None

    @property
    def attempts_left(self) -> int | None:
        """Attempts the current episode can still serve (None: unlimited)."""
        return None

    @abc.abstractmethod
    def start_episode(self, episode_index: int | None, hidden_param: float | None) -> tuple[np.ndarray, float]:
        """Begin an instance; returns its scene cloud and its hidden value (NaN if unknown)."""

    @abc.abstractmethod
    def attempt(self, action: np.ndarray, plan: list[Step]) -> AttemptResult:
        """Execute (or serve) one attempt; `plan` has already passed the safety checks."""

    def require_connected(self) -> None:
        if not self.is_connected:
            raise NotConnectedError(f"{type(self).__name__} is not connected; call robot.connect() first")
