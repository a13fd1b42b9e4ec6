"""lerobot-scout: the SCOUT policy as a LeRobot plugin, with MuJoCo tasks and dataset tools.

Importing this package registers `--policy.type=scout` and the task envs (gymnasium ids
`lerobot_scout/<Task>-v0`, LeRobot `--env.type=scout_<task>`). The modeling and processor modules load
lazily through LeRobot's naming convention (`configuration_` -> `modeling_` / `processor_`).
"""

from lerobot_scout import envs  # noqa: F401  (registers the gymnasium ids and LeRobot env types)
from lerobot_scout.configuration_scout import ScoutConfig

__all__ = ["ScoutConfig"]
__version__ = "0.1.0"
