"""Results reused across commands: served from the cache, byte-identical, invalidated by the
spec's values and the code, bypassed by --no-cache, emptied by ``slidecert cache clear``."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import slidecert.analysis.chain.certificate as cmod
import slidecert.analysis.search.chain_search as smod
import slidecert.proofs
import slidecert.sim
import slidecert.vocabulary
from slidecert import cache, cached
from slidecert.cli import _build_parser, main
from slidecert.jsonout import dumps
from slidecert.reports.inputs import gather
from slidecert.spec import load

ROOT = Path(__file__).resolve().parents[1]
TEXT = (ROOT / "examples" / "cho_noncircular.toml").read_text(encoding="utf-8")
# 2 revolutions (500 steps): each command in a second or so once compiled
SHORT = (TEXT.replace("revolutions = 10", "revolutions = 2", 1)
         + "\n[simulation]\nsteady_revs = 1\n")


@pytest.fixture(autouse=True)
def _enabled(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("SLIDECERT_NO_CACHE", raising=False)


def _spec(tmp_path: Path, text: str = SHORT, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().out


def _boom(*args: object, **kwargs: object) -> Any:
    raise AssertionError("computed again although the cache holds the result")


def _counting(monkeypatch: pytest.MonkeyPatch, owner: object, name: str) -> list[int]:
    calls: list[int] = []
    real: Callable[..., Any] = getattr(owner, name)

    def counted(*args: object, **kwargs: object) -> Any:
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, counted)
    return calls


@pytest.mark.slow  # the audit's verdicts, ~25 s when no earlier test of the session decided them
def test_second_certify_is_served_byte_identical(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """certify run twice: the second run computes neither the chain nor the audit, same JSON."""
    spec = str(_spec(tmp_path))
    first = _run(["certify", spec, "--json"], capsys)
    monkeypatch.setattr(cmod, "certify", _boom)
    monkeypatch.setattr(slidecert.proofs, "verdicts_for", _boom)
    assert _run(["certify", spec, "--json"], capsys) == first
    assert json.loads(first[1])["rests_on"]  # the audit's verdicts were part of it


def test_spec_values_decide_the_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A comment keeps the entry; one coefficient of the plant changes the result computed."""
    calls = _counting(monkeypatch, cmod, "certify")
    _run(["certify", str(_spec(tmp_path)), "--no-audit"], capsys)
    commented = SHORT.replace("[design]", "[design]   # reviewed", 1)
    _run(["certify", str(_spec(tmp_path, commented, "c.toml")), "--no-audit"], capsys)
    assert len(calls) == 1
    changed = SHORT.replace("num = [160.0], den = [0.002", "num = [160.5], den = [0.002", 1)
    assert changed != SHORT
    _, out = _run(["certify", str(_spec(tmp_path, changed, "k.toml")), "--no-audit", "--json"],
                  capsys)
    assert len(calls) == 2
    assert json.loads(out) == json.loads(dumps(cmod.certify(load(tmp_path / "k.toml"))))


def test_one_edited_source_file_invalidates(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """The chain's entry is keyed by its code: one edited file of (a copy of) analysis/ recomputes."""
    copy = tmp_path / "analysis"
    shutil.copytree(ROOT / "analysis", copy, ignore=shutil.ignore_patterns("__pycache__"))
    real = cache._package_files

    def redirected(name: str) -> list[tuple[str, Path]]:  # the digest reads the copy
        if name != "slidecert.analysis":
            return real(name)
        return [(f"{name}/{p.relative_to(copy).as_posix()}", p) for p in sorted(copy.rglob("*.py"))]

    monkeypatch.setattr(cache, "_package_files", redirected)
    cache.source_digest.cache_clear()
    calls = _counting(monkeypatch, cmod, "certify")
    spec = str(_spec(tmp_path))
    for _ in range(2):
        _run(["certify", spec, "--no-audit"], capsys)
    assert len(calls) == 1
    edited = copy / "chain" / "conditions.py"
    edited.write_text(edited.read_text(encoding="utf-8") + "\n# one edit\n", encoding="utf-8")
    cache.source_digest.cache_clear()
    _run(["certify", spec, "--no-audit"], capsys)
    assert len(calls) == 2
    cache.source_digest.cache_clear()


def test_no_cache_bypasses(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                           capsys: pytest.CaptureFixture[str]) -> None:
    """--no-cache computes afresh and writes nothing; the same JSON as from the cache."""
    spec = str(_spec(tmp_path))
    calls = _counting(monkeypatch, cmod, "certify")
    before = cache.info().entries  # the session's pooled audit entries (conftest)
    fresh = _run(["certify", spec, "--no-audit", "--json", "--no-cache"], capsys)
    assert cache.info().entries == before
    served = [_run(["certify", spec, "--no-audit", "--json"], capsys) for _ in range(2)]
    again = _run(["certify", spec, "--no-audit", "--json", "--no-cache"], capsys)
    assert fresh == served[0] == served[1] == again
    assert len(calls) == 3


@pytest.mark.slow  # certify, simulate, search and the report's figures: ~25 s
def test_commands_share_results_with_the_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """After certify, simulate and search, the report computes none of them again, and shows
    the very results the commands printed."""
    spec = str(_spec(tmp_path))
    _run(["certify", spec, "--json"], capsys)
    sim_first = _run(["simulate", spec, "--json"], capsys)
    search_first = _run(["search", spec, "--json"], capsys)
    for owner, name in ((cmod, "certify"), (slidecert.sim, "simulate"), (smod, "search"),
                        (slidecert.proofs, "verdicts_for")):
        monkeypatch.setattr(owner, name, _boom)
    assert _run(["simulate", spec, "--json"], capsys) == sim_first
    assert _run(["search", spec, "--json"], capsys) == search_first
    inputs = gather(load(spec), tmp_path / "figures", with_audit=False, with_lmi=False)
    assert dumps(inputs.simulation.result) + "\n" == sim_first[1]
    assert dumps(inputs.search.result) + "\n" == search_first[1]


def test_cache_info_and_clear(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """cache info names the place, the entries and their size; cache clear empties it."""
    cache.clear()  # the session's pooled audit entries (conftest) out of the way
    _run(["certify", str(_spec(tmp_path)), "--no-audit"], capsys)
    status, out = _run(["cache", "info", "--json"], capsys)
    got = json.loads(out)
    assert status == 0
    assert got["directory"] == str(cache.cache_dir())
    assert got["entries"] == 1
    assert got["by_kind"] == {"chain": 1}
    assert got["bytes"] > 0
    status, out = _run(["cache", "info"], capsys)
    assert f"directory: {cache.cache_dir()}" in out
    assert "chain 1" in out
    assert _run(["cache", "clear"], capsys) == (0, f"removed 1 entry from {cache.cache_dir()}\n")
    assert cache.info().entries == 0


def test_cache_place_not_a_directory_is_exit_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """cache clear on a SLIDECERT_CACHE_DIR that is a file: one line naming it, exit 2; the
    commands themselves still run (the cache is never their error)."""
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("SLIDECERT_CACHE_DIR", str(blocker))
    assert main(["cache", "clear"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slidecert: error: SLIDECERT_CACHE_DIR")
    assert err.count("\n") == 1
    assert blocker.read_text() == "not a directory"
    assert main(["certify", str(_spec(tmp_path)), "--no-audit"]) in (0, 1)


def test_every_caching_command_takes_no_cache() -> None:
    """certify, simulate, search and report accept --no-cache (and cache/audit do not need it)."""
    parser, modules = _build_parser()
    for command in ("certify", "simulate", "search", "report"):
        assert parser.parse_args([command, "s.toml", "--no-cache"]).no_cache is True
    assert "cache" in modules


def test_lmi_key_spells_defaults_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """The report's default budget and certify's explicit one are the same LMI entry."""
    seen: list[dict[str, Any]] = []
    monkeypatch.setattr(cache, "memo", lambda kind, compute, **kw: seen.append(kw["options"]))
    spec = load(_spec(Path(cache.cache_dir())))
    cached.lmi(spec, controller="robust")
    cached.lmi(spec, controller=slidecert.vocabulary.Law.ROBUST, max_boxes=64, time_limit=1200.0)
    assert seen[0] == seen[1]
