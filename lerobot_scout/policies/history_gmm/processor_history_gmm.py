"""Pre/post-processing pipelines for `scout_history_gmm`: the plugin's shared contract pipelines (`policies/processors.py`),
under the name LeRobot's factory derives from the registered type."""

from __future__ import annotations

from lerobot_scout.policies.processors import make_contract_pre_post_processors

make_scout_history_gmm_pre_post_processors = make_contract_pre_post_processors
