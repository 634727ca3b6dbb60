"""Shared pytest configuration: hypothesis settings profiles.

``ci`` (the default) keeps the whole suite fast on two cores; ``dev`` explores more.
Pick one with ``HYPOTHESIS_PROFILE=dev pytest``.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from collections.abc import Iterator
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

# The result cache (slidecert.cache) of a test run lives in fresh directories, so tests
# never read a user's cache nor write to it (not even with SLIDECERT_CACHE_DIR set: it is
# replaced).  Each test gets an empty one (:func:`_result_cache`): a component a test
# replaces by monkeypatching must not be answered by an entry an earlier test stored.  The
# audit's verdicts and the audit (deterministic, ~10 s each, never patched under a command)
# are pooled for the session here, as before, and copied into each test's directory.
CACHE_POOL = Path(tempfile.mkdtemp(prefix="slidecert-test-cache-"))
os.environ["SLIDECERT_CACHE_DIR"] = str(CACHE_POOL)
atexit.register(shutil.rmtree, CACHE_POOL, ignore_errors=True)
POOLED_KINDS = ("verdicts-", "audit-")


def _share(src: Path, dest: Path) -> None:
    for p in src.glob("*.entry"):
        if p.name.startswith(POOLED_KINDS) and not (dest / p.name).exists():
            try:
                os.link(p, dest / p.name)
            except OSError:
                shutil.copy2(p, dest / p.name)


@pytest.fixture(autouse=True)
def _result_cache(tmp_path_factory: pytest.TempPathFactory,
                  monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """An empty result cache for each test (with the pooled audit entries)."""
    directory = tmp_path_factory.mktemp("slidecert-cache")
    _share(CACHE_POOL, directory)
    monkeypatch.setenv("SLIDECERT_CACHE_DIR", str(directory))
    yield directory
    _share(directory, CACHE_POOL)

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
