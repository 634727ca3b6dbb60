"""Shared pytest configuration: hypothesis settings profiles.

``ci`` (the default) keeps the whole suite fast on two cores; ``dev`` explores more.
Pick one with ``HYPOTHESIS_PROFILE=dev pytest``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from slidecert.spec import Spec, load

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

# Tools the suite needs are never skipped: `make test` installs TeX Live and poppler
# (Makefile target `tex`) before it runs pytest, so a missing tool in CI is a broken
# environment and must fail the run, not hide the report tests behind a skip.
TEX_TOOLS = ("pdflatex", "pdftotext")


@pytest.fixture(scope="session")
def tex_tools() -> None:
    """Fail (not skip) when pdflatex or pdftotext is missing (`make tex` installs them)."""
    missing = [t for t in TEX_TOOLS if shutil.which(t) is None]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found on PATH: `make tex` installs TeX Live and "
                    "poppler; the report tests are not optional", pytrace=False)


EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml"


@pytest.fixture(scope="session")
def example_spec() -> Spec:
    """The paper's Section 4 example, loaded once per session (a frozen Spec, safe to share)."""
    return load(EXAMPLE)
