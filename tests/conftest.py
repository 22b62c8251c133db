"""Test-wide settings: hypothesis runs the same examples on every machine (reproducible)."""

from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, print_blob=True)
settings.load_profile("deterministic")
