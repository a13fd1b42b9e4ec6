"""SCOUT (`--policy.type=scout`): the thin LeRobot adapter over `lerobot_scout.core.ScoutModel`."""
