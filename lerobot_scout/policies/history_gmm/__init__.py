"""The history-conditioned GMM baseline (`--policy.type=scout_history_gmm`; paper, Appendix "History-conditioned GMM")."""
