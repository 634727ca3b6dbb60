"""``slidecert design``: exit 0 certified, 1 none found or time limit, 2 bad input; -o files."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pytest

from slidecert.analysis.search import design as design_module
from slidecert.cli import main
from slidecert.spec import loads

EXAMPLE = (Path(__file__).resolve().parent.parent / "examples" / "cho_noncircular.toml").read_text()
HEAD = EXAMPLE.split("[[plants]]")[0].replace("revolutions = 10", "revolutions = 4")
SMALL = HEAD + '''[[plants]]
name = "nominal"
[[plants]]
name = "parameter (63)"
continuous = { num = [150.0], den = [0.005, 1.0, 0.0] }

[design_space]
D1_roots = "real"
D1_radius = [0.0, 0.5]
Phi = [3.0, 8.0]
lambda = [0.6, 0.95]
'''


@pytest.fixture
def small(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The small spec, and the search's budgets cut down (the command takes the defaults)."""
    monkeypatch.setattr(design_module, "design_search",
                        functools.partial(design_module.design_search, evaluations=40, candidates=1,
                                          refine_steps=0, frontier=0))
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_certified_design_exits_0_and_writes_json_and_toml(small: Path, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """A certified design: exit 0; --json on stdout equals DIR/design.json; DIR/design.toml
    is the best design's [design] table, which reads back as that design."""
    out = tmp_path / "out"
    assert main(["--quiet", "design", str(small), "--json", "-o", str(out), "--no-cache"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "certified"
    assert json.loads((out / "design.json").read_text()) == data
    snippet = (out / "design.toml").read_text()
    assert snippet == data["best"]["toml"]
    before, after = SMALL.split("[design]")
    spec2 = loads(before + snippet + "\n" + after[after.index("[uncertainty]"):])
    assert [float(c) for c in spec2.design.D1] == pytest.approx(data["best"]["D1"])


def test_text_output_says_the_status_and_the_snippet(small: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """The table for people ends with the status; the [design] snippet is in it."""
    assert main(["--quiet", "design", str(small), "--no-cache"]) == 0
    text = capsys.readouterr().out
    assert "spec design" in text
    assert "best design" in text
    assert "[design]" in text
    assert text.rstrip().endswith("status: certified")


def test_time_limit_exits_1(small: Path, capsys: pytest.CaptureFixture[str],
                            monkeypatch: pytest.MonkeyPatch) -> None:
    """--time-limit too small for the search (10^6 screen evaluations): 'time limit', exit 1."""
    monkeypatch.setattr(design_module, "design_search",
                        functools.partial(design_module.design_search, evaluations=10**6))
    assert main(["--quiet", "design", str(small), "--json", "--time-limit", "0.5", "--no-cache"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "time limit"


@pytest.mark.parametrize("argv", [
    ["--time-limit", "0"], ["--time-limit", "inf"], ["--controller", "sliding"],
    ["--scheduler", "nowhere:x"],
])
def test_bad_options_exit_2(small: Path, argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """Bad options: exit 2, one line on stderr, nothing on stdout."""
    assert main(["design", str(small), *argv]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert cap.err.count("\n") == 1


def test_bad_design_space_exits_2_and_writes_nothing(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown [design_space] key: exit 2 naming it; -o leaves no directory behind."""
    p = tmp_path / "bad.toml"
    p.write_text(SMALL.replace('D1_roots = "real"', 'D1_roots = "real"\nPhi_max = 3'))
    out = tmp_path / "never"
    assert main(["design", str(p), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "design_space.Phi_max" in err
    assert err.count("\n") == 1
    assert not out.exists()
