"""Shared test configuration."""

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

# Property-based tests draw the same examples on every machine and every run, so CI
# results are reproducible; individual tests still set max_examples and deadline.
settings.register_profile("lagproof", derandomize=True, database=None)
settings.load_profile("lagproof")
