"""Hypothesis runs derandomized: the suite passes or fails the same way on every run (CI
included). To fuzz, run with HYPOTHESIS_PROFILE=fuzz: random examples, and more of them where a
test does not set its own number."""

import os

from hypothesis import settings

settings.register_profile("suite", derandomize=True)
settings.register_profile("fuzz", derandomize=False, max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "suite"))
