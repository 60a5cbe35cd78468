"""A module that fails at import time (for the migration tests)."""

raise RuntimeError("simulated import failure")
