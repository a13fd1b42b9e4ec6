"""The wheel installs only namespaced packages, and LeRobot's plugin scan finds the distribution."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_contains_only_namespaced_packages(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(tmp_path), str(REPO)], check=True, timeout=300, capture_output=True)
    (wheel,) = tmp_path.glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top_level = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top_level == {"lerobot_scout", "lerobot_policy_scout"}, top_level
    for required in ("lerobot_scout/envs/__init__.py", "lerobot_scout/converters/lerobot_writer.py",
                     "lerobot_scout/policies/scout/configuration_scout.py", "lerobot_scout/policies/scout/modeling_scout.py",
                     "lerobot_scout/policies/scout/processor_scout.py", "lerobot_policy_scout/__init__.py"):
        assert required in names, required
    assert any(n.startswith("lerobot_scout/envs/assets/") and n.endswith(".xml") for n in names)


def test_distribution_name_matches_lerobot_plugin_prefix() -> None:
    """LeRobot 0.4.4 imports distributions whose metadata Name starts with `lerobot_policy_` (underscores)."""
    names = [d.metadata["Name"] for d in importlib.metadata.distributions()]
    assert "lerobot_policy_scout" in names


def test_package_exports_load_lazily() -> None:
    """`import lerobot_scout` registers the types but leaves the model code unloaded until an export is used."""
    code = ("import sys, lerobot_scout\n"
            "heavy = 'lerobot_scout.policies.scout.modeling_scout'\n"
            "assert heavy not in sys.modules, 'modeling imported eagerly'\n"
            "from lerobot_scout import ScoutPolicy, ScoutConfig, make_scout_pre_post_processors\n"
            "assert heavy in sys.modules and ScoutPolicy.__name__ == 'ScoutPolicy'\n"
            "assert callable(make_scout_pre_post_processors) and ScoutConfig().type == 'scout'\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)
