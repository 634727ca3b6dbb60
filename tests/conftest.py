"""Shared pytest configuration: hypothesis settings profiles.

``ci`` (the default) keeps the whole suite fast on two cores; ``dev`` explores more.
Pick one with ``HYPOTHESIS_PROFILE=dev pytest``.
"""

from __future__ import annotations

import os
import tempfile

from hypothesis import HealthCheck, settings

# deadline=None: exact rational arithmetic has a long-tailed run time per example, which
# is not a bug; too_slow: generating exact plants is slower than hypothesis expects.
settings.register_profile("ci", deadline=None, max_examples=25, derandomize=False,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=200,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# The audit-verdict cache (slidecert.audit_cache) of a test run lives in a fresh directory,
# so tests never read a user's cache nor leave one behind in $HOME.
os.environ.setdefault("SLIDECERT_CACHE_DIR", tempfile.mkdtemp(prefix="slidecert-test-cache-"))
