"""Discovery shim: LeRobot 0.4.4 imports this module by the distribution's name; it registers SCOUT."""

import lerobot_scout  # noqa: F401
