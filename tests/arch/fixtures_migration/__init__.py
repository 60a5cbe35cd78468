"""Importable modules with replacement behaviours for the behaviour-migration tests."""
