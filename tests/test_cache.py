"""The result store (slidecert.cache): keys, safe and atomic entries, corruption, size, writers."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from slidecert import cache, cached
from slidecert.errors import SpecError
from slidecert.spec import loads

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")


@pytest.fixture(autouse=True)
def _enabled(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """The cache on, in a directory of its own (without conftest's pooled audit entries)."""
    monkeypatch.setenv("SLIDECERT_CACHE_DIR", str(tmp_path_factory.mktemp("store") / "cache"))
    monkeypatch.delenv("SLIDECERT_NO_CACHE", raising=False)
    monkeypatch.delenv("SLIDECERT_CACHE_MAX_BYTES", raising=False)


def _key(name: str) -> str:
    return cache.key("test", code="code", options={"name": name})


def _path(kind: str, k: str) -> Path:
    return cache.cache_dir() / f"{kind}-{k[:40]}{cache.SUFFIX}"


def test_spec_key_is_its_values_not_its_bytes() -> None:
    """A comment or the layout of the file keeps the spec's key; one coefficient changes it."""
    base = cache.spec_digest(loads(TEXT))
    commented = TEXT.replace("Phi = 5.0 ", "# a comment\nPhi   =   5.00 ", 1)
    assert commented != TEXT
    assert cache.spec_digest(loads(commented)) == base
    changed = TEXT.replace("num = [160.0], den = [0.002", "num = [161.0], den = [0.002", 1)
    assert changed != TEXT
    assert cache.spec_digest(loads(changed)) != base


def test_canonical_is_exact() -> None:
    """Values that differ anywhere have different canonical forms (huge rationals too)."""
    big = Fraction(3**9000, 7**4000)
    assert cache.canonical(big) != cache.canonical(big + Fraction(1, 10**5000))
    assert cache.canonical(1) != cache.canonical(1.0) != cache.canonical(Fraction(1))
    assert cache.canonical((1, "a")) == cache.canonical([1, "a"])
    assert cache.canonical({"b": 1, "a": 2}) == cache.canonical({"a": 2, "b": 1})
    with pytest.raises(TypeError):
        cache.canonical(object())


def test_source_digest_follows_one_edited_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Editing one source file of a copied package changes its digest; touching it does not."""
    pkg = tmp_path / "copied_analysis"
    shutil.copytree(Path(__file__).resolve().parents[1] / "analysis", pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.syspath_prepend(str(tmp_path))
    cache.source_digest.cache_clear()
    before = cache.source_digest(("copied_analysis",))
    target = pkg / "lmi" / "box.py"
    os.utime(target)
    cache.source_digest.cache_clear()
    assert cache.source_digest(("copied_analysis",)) == before
    target.write_text(target.read_text() + "\n# edited\n")
    cache.source_digest.cache_clear()
    assert cache.source_digest(("copied_analysis",)) != before
    cache.source_digest.cache_clear()


def test_round_trip_keeps_values_and_read_only_arrays() -> None:
    """A stored value loads back equal, its read-only arrays still read-only."""
    arr = np.arange(6.0).reshape(2, 3)
    arr.setflags(write=False)
    k = _key("rt")
    assert cache.store("test", k, {"a": arr, "q": Fraction(1, 3)})
    back = cache.load("test", k, dict)
    assert back is not None
    assert back["q"] == Fraction(1, 3)
    np.testing.assert_array_equal(back["a"], arr)
    assert not back["a"].flags.writeable
    assert cache.load("test", k, list) is None  # another type than stored: a miss


def test_corrupt_entry_is_a_miss_and_rewritten() -> None:
    """A truncated or garbled entry is ignored; the next store rewrites it whole."""
    calls = []

    def compute() -> dict[str, int]:
        calls.append(1)
        return {"x": 1}

    assert cache.memo("test", compute, expect=dict, code=("slidecert.cache",)) == {"x": 1}
    (entry,) = cache.cache_dir().glob("test-*.entry")
    data = entry.read_bytes()
    for bad in (data[:-3], data[:10], b"garbage\n" + data, data.replace(b'"format": 1', b'"format": 9')):
        entry.write_bytes(bad)
        assert cache.memo("test", compute, expect=dict, code=("slidecert.cache",)) == {"x": 1}
        assert entry.read_bytes() == data  # rewritten
    assert len(calls) == 5
    assert cache.memo("test", compute, expect=dict, code=("slidecert.cache",)) == {"x": 1}
    assert len(calls) == 5


def test_entry_naming_other_code_is_never_unpickled(tmp_path: Path) -> None:
    """An entry (valid header and digest) whose pickle names os.system is refused, not run."""
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self) -> tuple[object, tuple[str]]:
            return os.system, (f"touch {marker}",)

    payload = pickle.dumps(Evil(), protocol=5)
    k = _key("evil")
    header = json.dumps({"format": cache.FORMAT, "kind": "test", "key": k, "type": "builtins.dict",
                         "size": len(payload), "sha256": hashlib.sha256(payload).hexdigest()})
    path = _path("test", k)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode() + b"\n" + payload)
    path.chmod(0o600)
    assert cache.load("test", k, dict) is None
    assert not marker.exists()
    assert not cache.store("test", k, Evil())  # nor stored: it would not load back


def test_entry_others_may_write_is_ignored() -> None:
    """A group- or world-writable entry is not read (someone else could have written it)."""
    k = _key("perm")
    assert cache.store("test", k, {"v": 1})
    path = _path("test", k)
    assert path.stat().st_mode & 0o077 == 0  # written private
    path.chmod(0o666)
    assert cache.load("test", k, dict) is None
    path.chmod(0o600)
    assert cache.load("test", k, dict) == {"v": 1}


def test_failed_write_leaves_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """A write that fails at the rename leaves neither an entry nor a temporary file."""
    def refuse(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cache.os, "replace", refuse)
    assert not cache.store("test", _key("full"), {"v": 1})
    assert list(cache.cache_dir().iterdir()) == []


def test_size_is_bounded_least_recently_used_first(monkeypatch: pytest.MonkeyPatch) -> None:
    """Past SLIDECERT_CACHE_MAX_BYTES the least recently used entries go; a hit refreshes one."""
    value = {"pad": b"x" * 10_000}
    keys = [_key(f"e{i}") for i in range(6)]
    for i, k in enumerate(keys[:3]):
        assert cache.store("test", k, value)
        os.utime(_path("test", k), (1000 + i, 1000 + i))
    size = _path("test", keys[0]).stat().st_size
    monkeypatch.setenv("SLIDECERT_CACHE_MAX_BYTES", str(3 * size + size // 2))
    assert cache.load("test", keys[0], dict) is not None  # now the most recently used
    assert cache.store("test", keys[3], value)
    assert cache.info().bytes <= 3 * size + size // 2
    assert cache.load("test", keys[1], dict) is None  # the oldest went
    assert cache.load("test", keys[0], dict) is not None
    monkeypatch.setenv("SLIDECERT_CACHE_MAX_BYTES", "100")
    assert not cache.store("test", keys[4], value)  # larger than the bound: not stored
    assert cache.load("test", keys[0], dict) is None  # nor read
    monkeypatch.setenv("SLIDECERT_CACHE_MAX_BYTES", "lots")
    with pytest.raises(SpecError, match="SLIDECERT_CACHE_MAX_BYTES"):
        cache.memo("test", _never, expect=dict, code=("slidecert.cache",))  # before the work


def _never() -> dict[str, int]:
    raise AssertionError("computed although the cache's setting is bad")


def test_disabled_reads_and_writes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Under disabled() (--no-cache) or SLIDECERT_NO_CACHE, memo computes and stores nothing."""
    calls = []

    def compute() -> dict[str, int]:
        calls.append(1)
        return {"x": 1}

    cache.memo("test", compute, expect=dict, code=("slidecert.cache",))
    with cache.disabled():
        cache.memo("test", compute, expect=dict, code=("slidecert.cache",))
    monkeypatch.setenv("SLIDECERT_NO_CACHE", "1")
    cache.memo("test", compute, expect=dict, code=("slidecert.cache",), options={"other": 1})
    assert len(calls) == 3
    assert cache.info().entries == 1


def test_result_that_is_not_final_is_not_stored() -> None:
    """A result ``final`` rejects (an LMI certificate its time limit stopped) is recomputed."""
    calls = []

    def compute() -> dict[str, bool]:
        calls.append(1)
        return {"time_limit_reached": True}

    for _ in range(2):
        cache.memo("test", compute, expect=dict, code=("slidecert.cache",),
                   final=lambda r: not r["time_limit_reached"])
    assert len(calls) == 2
    assert cache.info().entries == 0


def test_lmi_stopped_by_its_time_limit_is_not_final(monkeypatch: pytest.MonkeyPatch) -> None:
    """cached.lmi stores a certificate only when its time limit did not stop it."""
    seen = {}

    def memo(kind, compute, **kw):  # type: ignore[no-untyped-def]
        seen.update(kw)
        return None

    monkeypatch.setattr(cache, "memo", memo)
    cached.lmi(loads(TEXT), controller="ptc")
    assert seen["options"]["time_limit"] == 1200.0
    assert seen["options"]["max_boxes"] == 64
    assert seen["final"](SimpleNamespace(time_limit_reached=False))
    assert not seen["final"](SimpleNamespace(time_limit_reached=True))


WRITER = """
import sys
from slidecert import cache
k = cache.key("test", code="code", options={"name": "shared"})
value = {"pad": bytes([int(sys.argv[1])]) * 300_000}
for i in range(40):
    assert cache.store("test", k, value)
    other = cache.key("test", code="code", options={"name": sys.argv[1] + str(i)})
    assert cache.store("test", other, value)
    got = cache.load("test", k, dict)
    assert got is not None and len(got["pad"]) == 300_000, "a torn entry"
"""


def test_two_concurrent_writers_are_safe() -> None:
    """Two processes storing (and evicting, and reading) the same keys leave whole entries only."""
    os.environ["SLIDECERT_CACHE_MAX_BYTES"] = str(12 * 300_500)
    try:
        procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(n)], env=dict(os.environ),
                                  stderr=subprocess.PIPE) for n in (1, 2)]
        errors = [p.communicate(timeout=120)[1] for p in procs]
    finally:
        del os.environ["SLIDECERT_CACHE_MAX_BYTES"]
    assert [p.returncode for p in procs] == [0, 0], errors
    got = cache.load("test", _key("shared"), dict)
    assert got is not None
    assert got["pad"] in (b"\x01" * 300_000, b"\x02" * 300_000)
    names = [p.name for p in cache.cache_dir().iterdir()]
    assert not [n for n in names if n.startswith(cache.TEMP_PREFIX)]
    assert cache.info().bytes <= 12 * 300_500 + 300_500  # the bound, give or take a racing write


def test_clear_and_info(tmp_path: Path) -> None:
    """info counts the entries per kind; clear removes them all (and the former verdict files)."""
    cache.store("test", _key("a"), {"v": 1})
    cache.store("other", _key("b"), {"v": 2})
    (cache.cache_dir() / "verdicts-0123.json").write_text("{}")
    got = cache.info()
    assert (got.entries, dict(got.by_kind)) == (2, {"other": 1, "test": 1})
    assert got.directory == cache.cache_dir()
    assert got.bytes > 0
    assert cache.clear() == 3
    assert cache.info().entries == 0
    assert list(cache.cache_dir().iterdir()) == []
