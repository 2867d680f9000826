"""Batch studies: cases from a study file, a store, executors (issue 4)."""
