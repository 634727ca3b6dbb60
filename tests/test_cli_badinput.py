"""Bad input on the command line: exit 2, one stderr line naming the field, no traceback,
nothing on stdout (also with --json), and no file or directory left behind."""

from __future__ import annotations

from pathlib import Path

import pytest

from slidecert import cli
from slidecert.errors import SpecError
from slidecert.spec import loads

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
