"""The `scout_franka` robot (`ScoutFrankaConfig` -> `ScoutFranka`, LeRobot's naming convention) and its env type."""

from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.scout_franka import ScoutFranka

__all__ = ["ScoutFranka", "ScoutFrankaConfig"]
