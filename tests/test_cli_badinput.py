"""Bad input on the command line: exit 2, one stderr line naming the field, no traceback,
nothing on stdout (also with --json), and no file or directory left behind."""

from __future__ import annotations

import os
from pathlib import Path
from types import SimpleNamespace

import pytest

from slidecert import cli
from slidecert.errors import SpecError
from slidecert.spec import load, loads

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")
NO_FAMILIES = TEXT.split("[[families]]")[0]
DISCRETE = TEXT.split("[plant]")[0] + """[plant]
A = [1.0, -1.81873, 0.81873]
B = [0.00599, 0.00554]
d = 1
Ts = 0.0004
""" + "[design]" + TEXT.split("[design]")[1]


def _sub(old: str, new: str, text: str = TEXT) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def _bad(argv: list[str], field: str, capsys: pytest.CaptureFixture[str]) -> str:
    status, out, err = _cli(argv, capsys)
    assert status == 2, (status, err)
    assert out == ""
    assert err.count("\n") == 1, err
    assert err.endswith("\n"), err
    assert "Traceback" not in err
    assert field in err, err
    return err


def _leftovers(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


# --- spec files that are not specs, for every subcommand that reads one ------------------

SPEC_COMMANDS = [["certify"], ["search"], ["simulate"], ["report", "-o", "OUT"]]


def _spec_case(tmp_path: Path, kind: str) -> tuple[Path, str]:
    p = tmp_path / "spec.toml"
    if kind == "missing":
        return tmp_path / "missing.toml", "cannot read spec file"
    if kind == "directory":
        (tmp_path / "adir").mkdir()
        return tmp_path / "adir", "Is a directory"
    if kind == "non-utf8":
        p.write_bytes(TEXT.encode().replace(b"Noncircular", b"Non\xff\xfecircular"))
        return p, "not UTF-8"
    text, field = {
        "typo": (_sub("Phi = 5.0", "Phii = 5.0"), "design.Phii"),
        "invalid-toml": (_sub("Phi = 5.0", "Phi = = 5.0"), "not valid TOML"),
        "nan": (_sub("Phi = 5.0", "Phi = nan"), "design.Phi"),
        "inf": (_sub("sigma = 0.9", "sigma = inf"), "uncertainty.sigma"),
    }[kind]
    p.write_text(text, encoding="utf-8")
    return p, field


@pytest.mark.parametrize("json", [False, True], ids=["text", "json"])
@pytest.mark.parametrize("kind", ["missing", "directory", "non-utf8", "typo", "invalid-toml",
                                  "nan", "inf"])
@pytest.mark.parametrize("command", SPEC_COMMANDS, ids=lambda c: c[0])
def test_unreadable_or_invalid_spec(command: list[str], kind: str, json: bool, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    spec, field = _spec_case(tmp_path, kind)
    out = tmp_path / "out"
    argv = [command[0], str(spec)] + [str(out) if a == "OUT" else a for a in command[1:]]
    _bad(argv + (["--json"] if json else []), field, capsys)
    assert not out.exists()


# --- plants and designs that break an assumption of the paper ---------------------------

ASSUMPTIONS = {
    "non-minimum-phase B": (_sub("B = [0.00599, 0.00554]", "B = [0.00554, 0.00599]", DISCRETE),
                            "plant.B", "minimum-phase"),
    "common pole/zero": (_sub("A = [1.0, -1.81873, 0.81873]\nB = [0.00599, 0.00554]",
                              "A = [1.0, -1.5, 0.5]\nB = [1.0, -0.5]", DISCRETE),
                         "plant.B", "A1"),
    "unstable D1": (_sub("D1 = [1.0, -0.4, 0.04]", "D1 = [1.0, -2.5, 1.0]"), "design.D1",
                    "strictly stable"),
    "deg D1 too high": (_sub("D1 = [1.0, -0.4, 0.04]", "D1 = [1.0, -0.4, 0.04, 0.0, 0.001]"),
                        "design.D1", "n+d-1"),
    "b0 = 0": (_sub("B = [0.00599, 0.00554]", "B = [0.0, 0.00554]", DISCRETE), "plant.B",
               "b0"),
    "d = 0": (_sub("d = 1", "d = 0", DISCRETE), "plant.d", "d=0"),
    "improper continuous plant": (_sub("num = [160.0]", "num = [1.0, 2.0, 160.0, 3.0]"),
                                  "plant.continuous.num", "strictly proper"),
    "Ts = 0": (_sub("Ts = 0.0004", "Ts = 0.0"), "plant.Ts", "> 0"),
    "Ts < 0": (_sub("Ts = 0.0004", "Ts = -0.0004"), "plant.Ts", "> 0"),
    "sigma = 1": (_sub("sigma = 0.9", "sigma = 1.0"), "uncertainty.sigma", "(0, 1)"),
    "sigma = 0": (_sub("sigma = 0.9", "sigma = 0"), "uncertainty.sigma", "(0, 1)"),
    "Phi = 0": (_sub("Phi = 5.0", "Phi = 0.0"), "design.Phi", "> 0"),
    "K < 0": (_sub("K = 0.5 ", "K = -0.5 "), "design.K", "> 0"),
    "lambda != 1-K/Phi": (_sub("lambda = 0.9", "lambda = 0.5"), "design.lambda", "(51)"),
    # regression: a leading zero of den was stripped, and the error blamed design.D1
    "den leading zero": (_sub("den = [0.002, 1.0, 0.0] }", "den = [0.0, 1.0, 0.0] }"),
                         "plant.continuous.den[0]", "leading coefficient is 0"),
    # regression: a family whose leading den coefficient may vanish was accepted
    "family den[0] interval contains 0": (
        _sub("den = [[0.002, 0.005], 1.0, 0.0]", "den = [[-0.002, 0.005], 1.0, 0.0]"),
        "families[0].continuous.den[0]", "contains 0"),
}


@pytest.mark.parametrize("case", list(ASSUMPTIONS))
def test_broken_assumption_names_field(case: str, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    text, field, why = ASSUMPTIONS[case]
    p = tmp_path / "bad.toml"
    p.write_text(text, encoding="utf-8")
    err = _bad(["certify", str(p), "--json"], field, capsys)
    assert why in err


def test_micro_sign_unit_suggests_um() -> None:
    """Regression: unit = "µm" suggested 'm'; the ASCII spelling is 'um'."""
    with pytest.raises(SpecError, match="did you mean 'um'"):
        loads(_sub('unit = "um"', 'unit = "\u00b5m"'))


# --- usage -------------------------------------------------------------------------------

def test_no_arguments_is_one_usage_line(capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: `slidecert` alone printed the whole help (14 lines) on stderr."""
    err = _bad([], "SUBCOMMAND", capsys)
    assert "certify" in err
    assert "report" in err


@pytest.mark.parametrize("command", [[], ["certify"], ["search"], ["audit"], ["simulate"],
                                     ["report"]], ids=lambda c: c[0] if c else "top")
def test_help_exits_0(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = _cli(command + ["--help"], capsys)
    assert status == 0
    assert out.startswith("usage: slidecert")
    assert err == ""
    if command:
        assert "--json" in out


@pytest.mark.parametrize(("argv", "field"), [
    (["bogus"], "invalid choice"),
    (["certify"], "required: spec"),
    (["certify", str(EXAMPLE), "--sigma-p", "junk"], "--sigma-p"),
    (["certify", str(EXAMPLE), "--sigma-p", "nan"], "--sigma-p"),
    (["certify", str(EXAMPLE), "--sigma-p", "1.5"], "--sigma-p"),
    (["certify", str(EXAMPLE), "--sigma-p", "1/0"], "--sigma-p"),
    (["audit", "--only", "(999)"], "--only"),
    (["audit", "--norm", "3"], "--norm"),
    (["simulate", str(EXAMPLE), "--plant", "nosuch"], "--plant: no true plant named 'nosuch'"),
    (["simulate", str(EXAMPLE), "--seed", "1.5"], "--seed"),
    (["simulate", str(EXAMPLE), "--monte-carlo", "x"], "--monte-carlo"),
    (["simulate", str(EXAMPLE), "--mu", "junk"], "--mu"),
    (["report", str(EXAMPLE), "--timeout", "0"], "--timeout"),
    # regressions: N = 0 was taken as "no sweep"; a negative seed was a numpy traceback;
    # --mu without --eta was silently ignored; --timeout inf was accepted
    (["simulate", str(EXAMPLE), "--monte-carlo", "0"], "--monte-carlo"),
    (["simulate", str(EXAMPLE), "--monte-carlo", "-3"], "--monte-carlo"),
    (["simulate", str(EXAMPLE), "--monte-carlo", str(10**7 + 1)], "--monte-carlo"),
    (["simulate", str(EXAMPLE), "--monte-carlo", "3", "--seed", "-1"], "--seed"),
    (["simulate", str(EXAMPLE), "--mu", "1e-9"], "--mu"),
    (["report", str(EXAMPLE), "--timeout", "inf"], "--timeout"),
])
@pytest.mark.parametrize("json", [False, True], ids=["text", "json"])
def test_bad_option(argv: list[str], field: str, json: bool, tmp_path: Path,
                    capsys: pytest.CaptureFixture[str]) -> None:
    extra = ["-o", str(tmp_path / "out")] if argv[0] == "report" else []
    _bad(argv + extra + (["--json"] if json else []), field, capsys)
    assert not (tmp_path / "out").exists()


def test_monte_carlo_without_families(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "nofam.toml"
    p.write_text(NO_FAMILIES, encoding="utf-8")
    _bad(["simulate", str(p), "--monte-carlo", "5", "--json"], "families", capsys)


def test_api_refuses_negative_seed() -> None:
    """Regression: simulate(seed=-1) raised numpy's ValueError from inside the draw."""
    from slidecert.sim import simulate

    spec = load(EXAMPLE)
    with pytest.raises(SpecError, match="seed"):
        simulate(spec, monte_carlo=3, seed=-1)
    with pytest.raises(SpecError, match="monte_carlo"):
        simulate(spec, monte_carlo=-3)


# --- output locations: an existing file, an impossible place, nothing left behind -------

OUTPUT_OPTIONS = [(["simulate", str(EXAMPLE), "--trace-dir"], "--trace-dir"),
                  (["simulate", str(EXAMPLE), "--figures"], "--figures"),
                  (["report", str(EXAMPLE), "-o"], "-o")]


@pytest.mark.parametrize("json", [False, True], ids=["text", "json"])
@pytest.mark.parametrize(("argv", "option"), OUTPUT_OPTIONS, ids=[o for _, o in OUTPUT_OPTIONS])
def test_output_is_an_existing_file(argv: list[str], option: str, json: bool, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: a traceback (FileExistsError), after the whole computation had run."""
    f = tmp_path / "afile"
    f.write_text("keep me")
    err = _bad(argv + [str(f)] + (["--json"] if json else []), option, capsys)
    assert "not a directory" in err
    assert f.read_text() == "keep me"
    assert _leftovers(tmp_path) == ["afile"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(("argv", "option"), OUTPUT_OPTIONS, ids=[o for _, o in OUTPUT_OPTIONS])
def test_output_cannot_be_created(argv: list[str], option: str,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: a traceback (FileNotFoundError) under /proc."""
    where = f"/proc/slidecert-test-{os.getpid()}/out"
    err = _bad(argv + [where], option, capsys)
    assert "cannot write into directory" in err


@pytest.mark.parametrize(("argv", "option"), OUTPUT_OPTIONS[:2], ids=["--trace-dir", "--figures"])
def test_empty_output_name(argv: list[str], option: str,
                           capsys: pytest.CaptureFixture[str]) -> None:
    _bad(argv + [""], option, capsys)


def test_failed_simulate_leaves_no_directory(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """Output directories are created before the runs and removed again on an error."""
    out = tmp_path / "new" / "traces"
    _bad(["simulate", str(EXAMPLE), "--plant", "nosuch", "--trace-dir", str(out),
          "--figures", str(tmp_path / "new" / "figs")], "plant", capsys)
    assert _leftovers(tmp_path) == []


def test_failed_report_leaves_no_directory(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(_sub("K = 0.5 ", "K = 0.0 "), encoding="utf-8")
    _bad(["report", str(bad), "-o", str(tmp_path / "new" / "out")], "design.K", capsys)
    assert _leftovers(tmp_path) == ["bad.toml"]


def test_trace_write_failure_leaves_no_partial_file(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str],
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """A write that fails half-way (a full disk) is exit 2 naming --trace-dir, and none of
    the CSVs of the run appears: they are staged and moved into place together."""
    from slidecert.sim.run import Trace

    real = Trace.to_csv
    calls = {"n": 0}

    def flaky(self: Trace, path: object) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        real(self, path)

    monkeypatch.setattr(Trace, "to_csv", flaky)
    out = tmp_path / "traces"
    out.mkdir()
    (out / "old.csv").write_text("earlier run")
    err = _bad(["simulate", str(EXAMPLE), "--plant", "nominal", "--no-crosscheck",
                "--trace-dir", str(out)], "--trace-dir", capsys)
    assert "No space left" in err
    assert _leftovers(out) == ["old.csv"]


def test_trace_names_are_distinct(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: plants 'a-b' and 'a b' both wrote a_b_ptc.csv, the second overwriting the
    first; each run now has its own file with the documented columns."""
    text = NO_FAMILIES.split("[[plants]]")[0] + """
[[plants]]
name = "a-b"
[[plants]]
name = "a b"
[[plants]]
name = "(( ))"
"""
    spec = tmp_path / "names.toml"
    spec.write_text(text, encoding="utf-8")
    out = tmp_path / "traces"
    status, _, err = _cli(["simulate", str(spec), "--controller", "ptc", "--no-crosscheck",
                           "--trace-dir", str(out)], capsys)
    assert status == 0, err
    assert _leftovers(out) == ["a_b_2_ptc.csv", "a_b_ptc.csv", "plant_ptc.csv"]
    for f in out.iterdir():
        lines = f.read_text().splitlines()
        assert lines[0] == "k,y_m,y,u,s,e,m,eta_2"
        assert len(lines) == 1 + 2500


def test_trace_names_unit() -> None:
    from slidecert.commands.simulate import _trace_names

    runs = [SimpleNamespace(plant=p, controller=SimpleNamespace(value=c))
            for p, c in [("A b", "ptc"), ("a-b", "ptc"), ("a-b", "robust"), ("x" * 300, "ptc")]]
    names = _trace_names(runs)
    assert names[:3] == ["A_b_ptc.csv", "a_b_2_ptc.csv", "a_b_robust.csv"]
    assert len(names[3]) < 120


@pytest.mark.parametrize(("old", "new", "message"), [
    ("points_per_rev = 250", "points_per_rev = 250.5",
     "reference.points_per_rev: expected an integer, got float 250.5"),
    ("Phi = 5.0", 'Phi = "5"', "design.Phi: expected a number, got string '5'"),
    ("K = 0.5 ", "K = true ", "design.K: expected a number, got boolean true"),
    ("D1 = [1.0, -0.4, 0.04]", "D1 = 1.0", "design.D1: expected a list of numbers, got float 1.0"),
    ("revolutions = 10", "revolutions = 1979-05-27",
     "reference.revolutions: expected an integer, got date"),
])
def test_wrong_type_is_named_in_toml_terms(old: str, new: str, message: str) -> None:
    """Regression: 'expected an integer, got Decimal Decimal('250.5')' spoke Python."""
    with pytest.raises(SpecError) as info:
        loads(_sub(old, new))
    assert str(info.value) == message


@pytest.mark.parametrize(("argv", "option"), [
    (["--controller", "ptc"], "--controller"),
    (["--max-boxes", "3"], "--max-boxes"),
    (["--method", "lmi", "--sigma-p", "0.97"], "--sigma-p"),
    (["--method", "lmi", "--nu2-form", "printed"], "--nu2-form"),
    (["--method", "lmi", "--no-audit"], "--no-audit"),
])
def test_certify_option_of_the_other_method(argv: list[str], option: str,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: an option the chosen --method does not use was silently ignored."""
    err = _bad(["certify", str(EXAMPLE), *argv], option, capsys)
    assert "applies to --method" in err


def test_sigma_p_below_the_poles_names_the_option(capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: `--sigma-p 0.5` was blamed on uncertainty.sigma_p, a key the spec lacks."""
    err = _bad(["certify", str(EXAMPLE), "--sigma-p", "0.5", "--no-audit"], "--sigma-p", capsys)
    assert "uncertainty.sigma_p" not in err
    assert "pole modulus" in err


def test_figure_format_without_figures(capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: --figure-format png without --figures drew nothing and said nothing."""
    _bad(["simulate", str(EXAMPLE), "--figure-format", "png"], "--figure-format", capsys)


def test_interrupt_is_one_line(monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C during a long run (an LMI search, a Monte-Carlo sweep): exit 130 and one line,
    not a traceback from wherever the computation was."""
    from slidecert.commands import audit

    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(audit, "run", interrupted)
    status, out, err = _cli(["audit"], capsys)
    assert status == 130
    assert err == "slidecert: interrupted\n"
    assert out == ""


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    import slidecert

    status, out, _ = _cli(["--version"], capsys)
    assert status == 0
    assert out == f"slidecert {slidecert.__version__}\n"


class _DeadStdout:
    """A stdout whose every write fails like ``> /dev/full`` or a closed pipe."""

    def __init__(self, error: OSError) -> None:
        self.error = error

    def write(self, text: str) -> int:
        raise self.error

    def flush(self) -> None:
        raise self.error


def test_full_disk_on_stdout_is_one_line(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: `slidecert audit --json > /dev/full` was a traceback (OSError ENOSPC)."""
    import sys

    monkeypatch.setattr(sys, "stdout", _DeadStdout(OSError(28, "No space left on device")))
    status = cli.main(["audit", "--only", "(22)", "--json"])
    err = capsys.readouterr().err
    assert status == 2
    assert err == "slidecert: error: stdout: cannot write the result: No space left on device\n"


def test_closed_pipe_on_stdout_is_silent(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """`slidecert audit | head -1`: the reader stopped reading; exit 0, nothing on stderr."""
    import sys

    monkeypatch.setattr(sys, "stdout", _DeadStdout(BrokenPipeError(32, "Broken pipe")))
    assert cli.main(["audit", "--only", "(22)"]) == 0
    assert capsys.readouterr().err == ""


def test_bad_input_does_not_add_warning_lines(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """A plant whose zero nearly cancels a pole warns; with a later error in the same spec the
    error is still the one stderr line (the warning was printed after it)."""
    text = _sub("A = [1.0, -1.81873, 0.81873]\nB = [0.00599, 0.00554]",
                "A = [1.0, -1.5, 0.5]\nB = [1.0, -0.5000001]", DISCRETE)
    p = tmp_path / "near.toml"
    p.write_text(_sub("sigma = 0.9", "sigma = 1.5", text), encoding="utf-8")
    _bad(["certify", str(p)], "uncertainty.sigma", capsys)
    p.write_text(text, encoding="utf-8")
    status, _, err = _cli(["certify", str(p), "--no-audit"], capsys)
    assert status in (0, 1)
    assert "slidecert: warning: plant: a zero of B lies" in err


def test_semi_axes_beyond_double_range(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: semi_axes = [1e300, 1e-300] made y_m NaN and certify a traceback
    (ValueError: cannot convert NaN to integer ratio)."""
    p = tmp_path / "axes.toml"
    p.write_text(_sub("semi_axes = [20.05, 19.95]", "semi_axes = [1e300, 1e-300]"),
                 encoding="utf-8")
    for command in ("certify", "simulate", "search"):
        _bad([command, str(p), "--json"], "reference.semi_axes", capsys)
    loads(_sub("semi_axes = [20.05, 19.95]", "semi_axes = [1e9, 1e-9]"))  # the range's ends


def test_json_is_standard_beyond_the_double_range() -> None:
    """Regression: a bound beyond the double range (a float inf in a result's ``__json__``, a
    Fraction of 10^400) made `--json` a traceback (ValueError: Out of range float values)."""
    import json
    from dataclasses import dataclass
    from fractions import Fraction

    from slidecert.jsonout import dumps

    @dataclass(frozen=True)
    class WithToData:
        def __json__(self) -> dict[str, object]:
            return {"m_bar": float("inf"), "eta0": -float("inf"), "x": [float("nan"), 1.5]}

    def refuse(token: str) -> None:
        raise AssertionError(f"non-standard JSON token {token}")

    text = dumps({"a": WithToData(), "big": Fraction(10**400), "small": -Fraction(10**400),
                  "z": complex(float("inf"), 0.0)})
    assert json.loads(text, parse_constant=refuse) == {
        "a": {"m_bar": "inf", "eta0": "-inf", "x": [None, 1.5]}, "big": "inf",
        "small": "-inf", "z": {"re": "inf", "im": 0.0}}


@pytest.mark.parametrize("name", ["report.pdf", "report.tex"])
def test_report_target_is_a_directory(name: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: a directory named report.pdf in -o DIR was an IsADirectoryError traceback
    after report.tex and figures/ had been published (a partial report)."""
    out = tmp_path / "out"
    (out / name).mkdir(parents=True)
    _bad(["report", str(EXAMPLE), "-o", str(out), "--no-simulation", "--no-search",
          "--no-audit"], "-o", capsys)
    assert _leftovers(out) == [name]


def test_ascii_stdout_is_not_a_traceback(monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """Regression: with an ASCII stdout (PYTHONIOENCODING=ascii) the audit's 'ν2' was a
    UnicodeEncodeError traceback; non-ASCII characters are now backslash-escaped."""
    import io
    import sys

    buf = io.BytesIO()
    ascii_out = io.TextIOWrapper(buf, encoding="ascii", errors="strict")
    monkeypatch.setattr(sys, "stdout", ascii_out)
    assert cli.main(["audit", "--only", "(22)"]) == 0
    ascii_out.flush()
    assert "\\u03bd2 of (22)" in buf.getvalue().decode("ascii")
    assert capsys.readouterr().err == ""


@pytest.mark.usefixtures("tex_tools")
def test_failed_tex_keeps_this_runs_figures(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """A TeX failure (here: the timeout) keeps report.tex and removes report.pdf; the
    figures/ beside it are this run's, not a previous report's (they were left stale)."""
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "stale.pdf").write_text("old")
    (out / "report.pdf").write_text("old")
    status, _, err = _cli(["report", str(EXAMPLE), "-o", str(out), "--timeout", "0.001",
                           "--no-simulation", "--no-search", "--no-audit", "--no-lmi"], capsys)
    assert status == 1
    assert err.count("\n") == 1
    assert "timed out" in err
    assert (out / "report.tex").is_file()
    assert not (out / "report.pdf").exists()
    assert not (out / "figures" / "stale.pdf").exists()
