"""lerobot-scout: the SCOUT policy as a LeRobot plugin, with MuJoCo tasks and dataset tools.

Importing this package registers the gymnasium ids `lerobot_scout/<Task>-v*` and, when LeRobot is installed,
`--policy.type=scout` (and the baseline types) and the LeRobot env types `--env.type=scout_<task>`. The envs
need no LeRobot: without it only the gymnasium ids are registered.

`ScoutPolicy`, `ScoutConfig` and `make_scout_pre_post_processors` are exported lazily, so `import lerobot_scout`
stays light (torch and the model code load on first use).
"""

from __future__ import annotations

import importlib
from typing import Any

from lerobot_scout import envs  # noqa: F401  (registers the gymnasium ids, and the LeRobot env types if it can)

__version__ = "0.1.0"

# Name -> module for the lazy exports (PEP 562).
_LAZY_EXPORTS = {
    "ScoutConfig": "lerobot_scout.policies.scout.configuration_scout",
    "ScoutPolicy": "lerobot_scout.policies.scout.modeling_scout",
    "make_scout_pre_post_processors": "lerobot_scout.policies.scout.processor_scout",
}
__all__ = sorted(_LAZY_EXPORTS)

try:
    import lerobot  # noqa: F401
except ImportError:  # envs-only use: nothing to register with LeRobot
    pass
else:
    # Registration is a side effect of importing each configuration module (LeRobot's choice registry).
    from lerobot_scout.policies.history_gmm import configuration_history_gmm  # noqa: F401
    from lerobot_scout.policies.pearl import configuration_pearl  # noqa: F401
    from lerobot_scout.policies.raw_gmm import configuration_raw_gmm  # noqa: F401
    from lerobot_scout.policies.scout import configuration_scout  # noqa: F401
    from lerobot_scout.robots.scout_franka import config_scout_franka, env_scout_franka  # noqa: F401


def __getattr__(name: str) -> Any:
    if name in _LAZY_EXPORTS:
        return getattr(importlib.import_module(_LAZY_EXPORTS[name]), name)
    raise AttributeError(f"module 'lerobot_scout' has no attribute {name!r}")
