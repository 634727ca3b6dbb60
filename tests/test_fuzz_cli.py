"""Fuzz test of the command line: mutated specs never end in a traceback or a bad exit.

A hypothesis strategy starts from valid specs (Section 4 with a short reference, and
small variants: a discrete nominal, no families, ``D1_roots``, the nominal plant alone)
and mutates them: a value of another TOML type, a magnitude scaled by 10^k, a
coefficient added or removed (the order), an interval reversed, a key deleted, an
unknown or duplicated key, unicode and huge strings, and TOML oddities on the text
(a duplicated or deleted line, an unclosed bracket, a BOM, CRLF, NUL, truncation).
Each spec is run through :func:`slidecert.cli.main` in-process (``certify --no-audit``,
``simulate --trace-dir``) and must give

- an exit status in {0, 1, 2} (3 is a bug; so is anything else),
- no traceback text on stdout or stderr,
- exactly one stderr line when the status is 2, and nothing on stdout,
- no partial output: with status 2 the trace directory does not exist; otherwise it
  holds one complete CSV per run and no staging directory,
- a run time under ``TIME_BOUND`` seconds per command.

Profiles: ``make test`` runs ``SHORT_EXAMPLES`` derandomized examples (reproducible in
CI); ``SLIDECERT_FUZZ_EXAMPLES=2000`` (``make bench``, bench/bench_fuzz.py) runs a long,
randomized one.

What the strategy still avoids is named where it does (search for ``KNOWN LIMIT``).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import signal
import time
import tomllib
from collections.abc import Iterator
from decimal import Decimal
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slidecert.cli import main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")

SHORT_EXAMPLES = 80
"""Examples of the profile in ``make test`` (about 30-60 s on one core)."""
EXAMPLES = int(os.environ.get("SLIDECERT_FUZZ_EXAMPLES", SHORT_EXAMPLES))
TIME_BOUND = 30.0
"""Seconds one command may take on a fuzzed spec (issue 12: an answer within 30 s)."""
MAX_STEPS = 2000
"""KNOWN LIMIT (reference length, memory, limits item 1): a mutated reference is kept at
most this long; a 10^7-step reference grows simulate past 3 GB."""
MAX_EXPONENT = 200
"""Magnitudes are scaled by 10^k, |k| <= this (beyond 1e300 the spec reader refuses the
literal, slidecert.limits.NUMBER_EXPONENT, which the text oddities also exercise)."""

# The number classes slidecert.limits refuses up front -- integer literals over 4,300 digits,
# exponents such as 1e999999999, deeply nested arrays -- are generated as text oddities
# (long-int, huge-exponent, deep); slower sampling against Ts (the sampling zero near -1,
# limits item 2) is generated too. KNOWN LIMIT left: a mutated reference stays short
# (MAX_STEPS), so a run's trace CSVs stay quick to write.

STATS: dict[str, int] = {"examples": 0}
"""Examples run and their exit statuses (bench/bench_fuzz.py prints them)."""


def _short(text: str) -> str:
    """The spec with a cheap reference: 3 revolutions of 40 points, a 1-revolution window."""
    text = (text.replace("revolutions = 10", "revolutions = 3", 1)
            .replace("points_per_rev = 250", "points_per_rev = 40", 1))
    return text + "\n[simulation]\nsteady_revs = 1\n"


_BASE = tomllib.loads(_short(TEXT))
_NO_FAMILIES = {k: v for k, v in _BASE.items() if k != "families"}
_DISCRETE = {**_NO_FAMILIES, "plant": {"A": [1.0, -1.81873, 0.81873], "B": [0.00599, 0.00554],
                                       "d": 1, "Ts": 0.0004},
             "plants": [{"name": "nominal"},
                        {"name": "slower", "A": [1.0, -1.8, 0.8], "B": [0.006, 0.0055], "d": 1}]}
_ROOTS = {**_BASE, "design": {k: v for k, v in _BASE["design"].items() if k != "D1"}
          | {"D1_roots": [0.2, 0.2]}}
_NOMINAL_ONLY = {**_NO_FAMILIES, "plants": [{"name": "nominal"}]}
BASES = (_BASE, _NO_FAMILIES, _DISCRETE, _ROOTS, _NOMINAL_ONLY)


# --- a small TOML writer (inline tables keep every structure one line) ---------------

def _toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(k: str) -> str:
    bare = k and all(c.isascii() and (c.isalnum() or c in "-_") for c in k)
    return k if bare else _toml_string(k)


def to_toml(value: Any) -> str:
    """A TOML value: inline tables and arrays (valid TOML 1.0 at any depth)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(to_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {to_toml(v)}" for k, v in value.items()) + " }"
    raise TypeError(type(value).__name__)


def to_document(data: dict[str, Any]) -> str:
    return "".join(f"{_toml_key(k)} = {to_toml(v)}\n" for k, v in data.items())


# --- mutations -----------------------------------------------------------------------

def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every path to a value inside the document (tables, arrays and leaves)."""
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*prefix, i))


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def _copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


_TEXTS = st.one_of(
    st.text(st.characters(codec="utf-8"), max_size=12),
    st.sampled_from(["", " ", "ellipse", "circle", "um", "mm", "nominal", "ptc", "inf", "nan",
                     "1e999", "ν₂ σ_p 🦀", "\u202e\u200b", "a" * 10_000]),
)
_NUMBERS = st.one_of(
    st.integers(-3, 3), st.sampled_from([0, 1, -1, 2, 250, 10**9, 10**18, -(10**18)]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 1e-320, 0.5, 0.999999, 1.000001, -1e-9]),
)
# KNOWN LIMIT (deep nesting, limits item 1: RecursionError in tomllib): at most 3 levels
_VALUES = st.recursive(st.one_of(_NUMBERS, _TEXTS, st.booleans()),
                       lambda inner: st.one_of(st.lists(inner, max_size=4),
                                               st.dictionaries(_TEXTS, inner, max_size=3)),
                       max_leaves=6)


def _numeric(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_reference_size(path: tuple[Any, ...]) -> bool:
    return path[:1] == ("reference",) and path[-1:] in (("points_per_rev",), ("revolutions",))


@st.composite
def mutated_specs(draw: st.DrawFn) -> tuple[str, list[str]]:
    """A spec text and the mutations applied to it (for the failure message)."""
    doc = _copy(draw(st.sampled_from(BASES)))
    done: list[str] = []
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent, key = _get(doc, path[:-1]), path[-1]
        old = parent[key]
        kind = draw(st.sampled_from(["type", "magnitude", "order", "reverse", "delete",
                                     "unknown", "sign"]))
        if kind == "type":
            new = draw(_VALUES)
            if _is_reference_size(path) and _numeric(new) and abs(new) > MAX_STEPS:
                new = MAX_STEPS  # KNOWN LIMIT: the reference length (see MAX_STEPS)
            parent[key] = new
        elif kind == "magnitude" and _numeric(old) and not _is_reference_size(path):
            k = draw(st.integers(-MAX_EXPONENT, MAX_EXPONENT))
            exact_int = isinstance(old, int) and k >= 0  # an integer stays an integer
            parent[key] = old * 10**k if exact_int else float(Decimal(repr(float(old))).scaleb(k))
        elif kind == "order" and isinstance(old, list):
            if old and draw(st.booleans()):
                del old[draw(st.integers(0, len(old) - 1))]
            else:
                old.insert(draw(st.integers(0, len(old))), draw(_NUMBERS))
        elif kind == "reverse" and isinstance(old, list):
            old.reverse()
        elif kind == "delete" and isinstance(parent, dict):
            del parent[key]
        elif kind == "unknown" and isinstance(old, dict):
            old[draw(st.sampled_from(["expect_diverge", "nme", "Phi ", "ts", "ν", "kind"]))] = \
                draw(_VALUES)
        elif kind == "sign" and _numeric(old):
            parent[key] = -old
        else:
            continue
        done.append(f"{kind} at {'.'.join(map(str, path))}")
    text = to_document(doc)
    oddity = draw(st.sampled_from(["none"] * 4 + ["dup-line", "del-line", "unclosed", "bom",
                                                  "crlf", "nul", "truncate", "header", "huge",
                                                  "long-int", "huge-exponent", "deep"]))
    lines = text.splitlines(keepends=True)
    i = draw(st.integers(0, max(len(lines) - 1, 0)))
    if oddity == "dup-line" and lines:
        lines.insert(i, lines[i])
    elif oddity == "del-line" and lines:
        del lines[i]
    elif oddity == "unclosed" and lines:
        lines[i] = lines[i].rstrip("\n").rstrip("}]") + "\n"
    elif oddity == "bom":
        lines.insert(0, "\ufeff")
    elif oddity == "crlf":
        lines = [ln.replace("\n", "\r\n") for ln in lines]
    elif oddity == "nul" and lines:
        lines[i] = "\x00" + lines[i]
    elif oddity == "truncate":
        lines = ["".join(lines)[: draw(st.integers(0, len(text)))]]
    elif oddity == "header":
        lines.append(draw(st.sampled_from(["[plant]\n", "[[plants]]\nname = 'x'\n",
                                           "[design.extra]\n", "[[reference]]\n"])))
    elif oddity == "huge":
        lines.append(f"notes = {_toml_string('x' * 1_000_000)}\n")  # a 1 MB string
    elif oddity in ("long-int", "huge-exponent", "deep") and lines:
        # the number classes slidecert.limits refuses up front (NUMBER_DIGITS, NUMBER_EXPONENT,
        # NESTING_DEPTH): a 5,000-digit integer, 1e999999999, an array nested 40 deep
        literal = {"long-int": "7" * 5000, "huge-exponent": draw(st.sampled_from(
            ["1e999999999", "-1e-999999999", "1e400"])), "deep": "[" * 40 + "1" + "]" * 40}[oddity]
        numbers = list(re.finditer(r"(?<![\w.])-?\d+(\.\d+)?(e-?\d+)?(?![\w.])", lines[i]))
        if numbers:
            m = draw(st.sampled_from(numbers))
            lines[i] = lines[i][:m.start()] + literal + lines[i][m.end():]
        else:
            lines.append(f"x = {literal}\n")
    if oddity != "none":
        done.append(f"toml: {oddity}")
    return "".join(lines), done


# --- running a command ---------------------------------------------------------------

class _Overrun(BaseException):
    """A command ran past TIME_BOUND (a BaseException: cli.main must not catch it)."""


def _alarm(signum: int, frame: object) -> None:
    raise _Overrun


def _run(argv: list[str]) -> tuple[int, str, str, float]:
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, TIME_BOUND)
    start = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(argv)
    except _Overrun:
        status = -1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return status, out.getvalue(), err.getvalue(), time.perf_counter() - start


def _check(argv: list[str], why: str) -> int:
    status, out, err, seconds = _run(argv)
    STATS[f"{argv[0]} exit {status}"] = STATS.get(f"{argv[0]} exit {status}", 0) + 1
    assert status != -1, f"{argv[0]} ran past {TIME_BOUND} s on: {why}"
    assert status in (0, 1, 2), f"{argv[0]} exit {status} on: {why}\n{err[-2000:]}"
    assert "Traceback" not in out + err, f"{argv[0]} traceback on: {why}\n{err[-2000:]}"
    if status == 2:
        assert err.count("\n") == 1, f"{argv[0]} stderr on: {why}\n{err}"
        assert err.endswith("\n"), f"{argv[0]} stderr on: {why}\n{err}"
        assert out == "", f"{argv[0]} wrote stdout with status 2 on: {why}"
    assert seconds < TIME_BOUND
    return status


@settings(max_examples=EXAMPLES, deadline=None, derandomize="SLIDECERT_FUZZ_EXAMPLES" not in
          os.environ, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.large_base_example])
@given(case=mutated_specs())
def test_fuzz_cli(case: tuple[str, list[str]]) -> None:
    """Mutated specs: exit status in {0, 1, 2}, no traceback, one stderr line for bad input,
    no partial trace directory, every command within its time bound."""
    import tempfile

    text, mutations = case
    why = "; ".join(mutations) or "no mutation"
    STATS["examples"] += 1
    with tempfile.TemporaryDirectory(prefix="slidecert-fuzz-") as tmp:
        spec = Path(tmp) / "spec.toml"
        spec.write_text(text, encoding="utf-8")
        _check(["certify", str(spec), "--no-audit"], why)
        traces = Path(tmp) / "traces"
        status = _check(["simulate", str(spec), "--trace-dir", str(traces)], why)
        if status == 2:
            assert not traces.exists(), f"partial trace directory on: {why}"
        else:
            files = sorted(traces.iterdir())
            assert files, f"no trace written on: {why}"
            assert all(f.suffix == ".csv" for f in files), (why, files)  # no staging left
            lengths = {len(f.read_text().splitlines()) for f in files}
            assert len(lengths) == 1, f"traces of different lengths on: {why}"
            assert lengths.pop() > 1, f"an empty trace on: {why}"
