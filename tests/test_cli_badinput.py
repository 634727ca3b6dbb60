"""Bad input on the command line: exit 2, one stderr line naming the field, no traceback,
nothing on stdout (also with --json), and no file or directory left behind."""

from __future__ import annotations

from pathlib import Path

import pytest

from slidecert import cli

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
