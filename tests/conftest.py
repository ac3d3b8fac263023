"""Test-wide settings: property tests are derandomized, so every run (and CI) draws the same
examples and a red run can be reproduced; no example database is kept between runs."""
from hypothesis import settings

settings.register_profile("rsplan", derandomize=True, database=None, print_blob=True)
settings.load_profile("rsplan")
