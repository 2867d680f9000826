"""The design optimizer: design space, evaluation paths, NLP, IPOPT, verification (issue 3)."""
