"""Benchmarks run by ``hhamr bench NAME``."""
