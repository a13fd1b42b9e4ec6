"""The raw GMM baseline (`--policy.type=scout_raw_gmm`; paper, Appendix "Raw GMM")."""
