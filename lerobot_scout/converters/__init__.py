"""Simulator rollouts and recordings to LeRobotDataset episodes (docs/interaction_contract.md)."""
