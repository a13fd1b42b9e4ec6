"""The PEARL-style baseline (`--policy.type=scout_pearl`; paper, Appendix "PEARL-Style Probabilistic Context Baseline")."""
