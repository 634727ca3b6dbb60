"""The disk cache of audit verdicts returns exactly what the audit computes, keyed by source."""

from __future__ import annotations

from slidecert import audit_cache


def test_cache_round_trip_and_invalidation(tmp_path, monkeypatch):
    """A second call is served from disk; a changed source digest recomputes."""
    monkeypatch.setenv("SLIDECERT_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SLIDECERT_NO_CACHE", raising=False)
    calls = []

    def compute(refs, norm):
        calls.append(refs)
        return {r: f"v{i}-{norm}" for i, r in enumerate(reversed(refs))}

    first = audit_cache.cached_verdicts(["(2)", "(22)"], 2, compute)
    second = audit_cache.cached_verdicts(["(2)", "(22)"], 2, compute)
    assert first == second == {"(2)": "v1-2", "(22)": "v0-2"}
    assert list(first) == list(second) == ["(2)", "(22)"]
    assert len(calls) == 1
    audit_cache.cached_verdicts(["(2)", "(22)"], "inf", compute)  # another norm: recomputed
    assert len(calls) == 2
    monkeypatch.setattr(audit_cache, "_source_digest", lambda: "edited checkers")
    audit_cache.cached_verdicts(["(2)", "(22)"], 2, compute)
    assert len(calls) == 3


def test_unwritable_cache_is_ignored(tmp_path, monkeypatch):
    """A cache directory that cannot be created never turns into an error."""
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("SLIDECERT_CACHE_DIR", str(blocker / "sub"))
    monkeypatch.delenv("SLIDECERT_NO_CACHE", raising=False)
    out = audit_cache.cached_verdicts(["(2)"], 2, lambda refs, norm: {"(2)": "holds"})
    assert out == {"(2)": "holds"}
