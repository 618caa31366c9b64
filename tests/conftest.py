"""Test-suite settings.

Property-based tests (hypothesis) run derandomized by default, so the suite is repeatable
(same inputs, same outputs, as everything else here); ``HYPOTHESIS_PROFILE=explore`` draws
fresh examples each run, for a deliberate search.
"""

import os

from hypothesis import settings

settings.register_profile("repeatable", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
