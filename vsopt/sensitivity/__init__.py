"""Sensitivity reports: local, global and optimum sensitivities (issue 5)."""
