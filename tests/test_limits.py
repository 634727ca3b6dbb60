"""The limits of slidecert.limits: each case of issue 12 ends within 30 s and 1 GiB in a
clear refusal (exit 2, one line naming the field and the limit) or an answer."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import pytest

from slidecert import cli, limits
from slidecert.analysis.chain.exponential import exponential_bound, impulse_response
from slidecert.analysis.exact.poly import poly_mul
from slidecert.analysis.model import zoh as zoh_module
from slidecert.analysis.model.plant import plant_from_continuous
from slidecert.errors import SpecError
from slidecert.sim import run
from slidecert.spec import load, loads
from slidecert.vocabulary.laws import Law

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "cho_noncircular.toml"
TEXT = EXAMPLE.read_text(encoding="utf-8")
NOMINAL = "continuous = { num = [160.0], den = [0.002, 1.0, 0.0] }"
WALL = 30.0
"""Seconds a case may take (issue 12: 30 s and 1 GiB)."""
MEMORY = 2**30


def _sub(old: str, new: str, text: str = TEXT) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str, float]:
    t0 = time.monotonic()
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err, time.monotonic() - t0


def _refused(argv: list[str], field: str, capsys: pytest.CaptureFixture[str],
             *words: str) -> str:
    status, out, err, seconds = _cli(argv, capsys)
    assert status == 2, (status, err)
    assert out == ""
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    assert f"error: {field}" in err, err
    for w in words:
        assert w in err, (w, err)
    assert seconds < WALL, seconds
    return err


def _subprocess(argv: list[str], timeout: float = WALL) -> subprocess.CompletedProcess[str]:
    """``slidecert ARGV`` in a child; fails past ``timeout`` s or ``MEMORY`` bytes of RSS."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    res = subprocess.run([sys.executable, "-m", "slidecert.cli", *argv], capture_output=True,
                         text=True, timeout=timeout, check=False)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024  # KiB on Linux
    assert peak < MEMORY or peak <= before * 1024, peak
    assert "Traceback" not in res.stderr, res.stderr
    return res


# --- item 1: the exact K_p tail, floats, orders, poles, references, files ----------------

@pytest.mark.parametrize("T1", ["0.05", "0.02"])
def test_t1_near_minus_one_certify_answers(tmp_path: Path, T1: str) -> None:
    """T1 = 0.05 s (a sampling zero near -1) ran past 65 s: certify now answers in time."""
    spec = _write(tmp_path, _sub("den = [0.002, 1.0, 0.0] }   # K1",
                                 f"den = [{T1}, 1.0, 0.0] }}   # K1"))
    res = _subprocess(["certify", str(spec), "--no-audit", "--json"])
    assert res.returncode in (0, 1), res.stderr
    assert json.loads(res.stdout)["verdict"] in ("certified", "refuted", "inconclusive")


def test_capped_horizon_is_sound() -> None:
    """The capped K_p of A/(D1 B) at T1 = 0.05 bounds |h(k)| sigma_p^-k exactly, also past
    the horizon (the tail), and says it is not minimal."""
    spec = loads(_sub("den = [0.002, 1.0, 0.0] }   # K1", "den = [0.05, 1.0, 0.0] }   # K1"))
    A, B, D1 = spec.plant.A, spec.plant.B, spec.design.D1
    den = poly_mul(D1, B)
    sigma_p = Fraction(9975, 10000)
    t0 = time.monotonic()
    eb = exponential_bound(A, den, sigma_p)
    assert time.monotonic() - t0 < WALL
    assert not eb.minimal  # the cap was reached: K_p is max(M_N, T_N), said so
    h = impulse_response(A, den, 2 * eb.horizon)
    assert all(abs(x) <= eb.K_p * sigma_p**k for k, x in enumerate(h))


FLOAT_FIELDS = [("Ts = 0.0004 ", "Ts = 1e999999999 ", "plant.Ts"),
                ("Phi = 5.0 ", "Phi = 1e999999999 ", "design.Phi"),
                ("K = 0.5 ", "K = -1e999999999 ", "design.K"),
                ("sigma = 0.9 ", "sigma = 1e-999999999 ", "uncertainty.sigma"),
                ("lambda = 0.9 ", "lambda = 1e999999999 ", "design.lambda"),
                ("semi_axes = [20.05,", "semi_axes = [1e999999999,", "reference.semi_axes[0]"),
                ("num = [160.0]", "num = [1e999999999]", "plant.continuous.num[0]"),
                ("num = [[150.0, 160.0]]", "num = [[150.0, 1e999999999]]",
                 "families[0].continuous.num[0][1]")]


@pytest.mark.parametrize(("old", "new", "field"), FLOAT_FIELDS)
def test_huge_exponent_refused_in_every_float_field(old: str, new: str, field: str) -> None:
    """1e999999999 hung (Fraction of 10^999999999); it is refused on the literal."""
    t0 = time.monotonic()
    with pytest.raises(SpecError, match=r"outside the range") as exc:
        loads(_sub(old, new))
    assert time.monotonic() - t0 < 5
    assert exc.value.field == field


def test_huge_exponent_refused_in_sigma_p(capsys: pytest.CaptureFixture[str]) -> None:
    """--sigma-p 1e999999999 hung; it is refused naming the option."""
    _refused(["certify", str(EXAMPLE), "--sigma-p", "1e999999999"], "--sigma-p", capsys,
             "outside the range")


def test_many_digits_refused() -> None:
    """A literal of more significant digits than NUMBER_DIGITS is refused, naming it."""
    with pytest.raises(SpecError, match="NUMBER_DIGITS") as exc:
        loads(_sub("K = 0.5 ", "K = 0." + "5" * (limits.NUMBER_DIGITS + 1) + " "))
    assert exc.value.field == "design.K"


@pytest.mark.parametrize("order", [13, 30, 40])
def test_high_continuous_order_refused_up_front(order: int) -> None:
    """A continuous nominal of order 30-40 ran past 60 s in the ZOH: refused at once."""
    den = ", ".join(["1.0"] * (order + 1))
    t0 = time.monotonic()
    with pytest.raises(SpecError, match="MAX_CONTINUOUS_ORDER") as exc:
        loads(_sub(NOMINAL, f"continuous = {{ num = [1.0], den = [{den}] }}"))
    assert time.monotonic() - t0 < 5
    assert exc.value.field == "plant.continuous.den"


def test_repeated_pole_40th_order_refused_by_the_api() -> None:
    """The 40th-order repeated-pole ZOH took 4 minutes before its refusal."""
    import numpy as np

    den = [Fraction(int(c)) for c in np.poly([-1.0] * 40)]
    t0 = time.monotonic()
    with pytest.raises(SpecError, match="order 40"):
        plant_from_continuous([Fraction(1)], den, Fraction(4, 10000))
    assert time.monotonic() - t0 < 5


def test_zoh_schedule_ends_in_a_time_refusal(monkeypatch: pytest.MonkeyPatch) -> None:
    """The precision schedule does not start a precision that would end past ZOH_TIME:
    with a budget of a microsecond even a second-order plant is refused, naming it."""
    num, den = [Fraction(1)], [Fraction(1), Fraction(3), Fraction(2)]
    zoh_module._zoh(num, den, Fraction(1, 1000), zoh_module.DPS)  # the default budget passes
    monkeypatch.setattr(zoh_module, "ZOH_TIME", 1e-6)
    with pytest.raises(zoh_module.ZohRefused, match="ZOH_TIME"):
        zoh_module._zoh(num, den, Fraction(1, 1000), zoh_module.DPS)


@pytest.mark.parametrize("case", ["slow pole", "exact cancel", "near cancel", "Ts 1e-6",
                                  "Ts 1e-12"])
def test_ordinary_plants_answer_in_time(tmp_path: Path, case: str) -> None:
    """Plants that ran past 60-120 s (or 500 MB) get an answer within 30 s and 1 GiB."""
    text = {
        "slow pole": _sub("den = [0.002, 1.0, 0.0] }   # K1", "den = [16.0, 1.0, 0.0] }   # K1"),
        "exact cancel": _sub(NOMINAL, "continuous = { num = [160.0, 160.0], "
                             "den = [0.002, 1.002, 1.0, 0.0] }"),
        "near cancel": _sub(NOMINAL, "continuous = { num = [160.0, 160.0001], "
                            "den = [0.002, 1.002, 1.0, 0.0] }"),
        "Ts 1e-6": _sub("Ts = 0.0004 ", "Ts = 1e-6 "),
        "Ts 1e-12": _sub("Ts = 0.0004 ", "Ts = 1e-12 "),
    }[case]
    res = _subprocess(["certify", str(_write(tmp_path, text)), "--no-audit"])
    assert res.returncode in (0, 1), res.stderr
    assert "verdict:" in res.stdout


@pytest.mark.parametrize("Ts", ["1e-20", "1e-200"])
def test_ts_too_small_for_the_poles(Ts: str) -> None:
    """Ts = 1e-200 was refused for a zero at z = -1; the cause is said: Ts is too small."""
    with pytest.raises(SpecError, match="too small for the plant's poles") as exc:
        loads(_sub("Ts = 0.0004 ", f"Ts = {Ts} "))
    assert exc.value.field == "plant.Ts"
    assert "MIN_POLE_TS" in str(exc.value)


LONG = _sub("revolutions = 10\n", "revolutions = 10000\n",
            _sub("points_per_rev = 250 ", "points_per_rev = 1000 "))


@pytest.mark.parametrize("command", [["simulate"], ["search"],
                                     ["simulate", "--plant", "nominal", "--controller", "ptc",
                                      "--trace-dir", "TRACES"]])
def test_long_reference_refused_before_allocating(tmp_path: Path, command: list[str],
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A 10^7-step reference grew past 3 GB: the memory is estimated and refused first."""
    spec = _write(tmp_path, LONG)
    argv = [c.replace("TRACES", str(tmp_path / "traces")) for c in command]
    _refused([argv[0], str(spec), *argv[1:]], "reference.revolutions", capsys, "MEMORY_BYTES")
    assert not (tmp_path / "traces").exists()


def test_monte_carlo_members_refused_before_drawing(capsys: pytest.CaptureFixture[str]) -> None:
    """simulate --monte-carlo 10^7 passed 5 GB: refused naming the option and the limit."""
    _refused(["simulate", str(EXAMPLE), "--monte-carlo", "10000000"], "--monte-carlo", capsys,
             "MEMORY_BYTES")


def test_trace_csv_in_chunks_equals_whole(tmp_path: Path) -> None:
    """The CSV written in chunks is byte for byte the one written at once."""
    spec = load(EXAMPLE)
    tr = run(spec, None, Law.ROBUST)
    tr.to_csv(tmp_path / "a.csv", chunk=7)
    tr.to_csv(tmp_path / "b.csv", chunk=10**9)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert (tmp_path / "a.csv").read_text().count("\n") == len(tr.k) + 1


def test_dev_zero_is_read_with_a_size_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """/dev/zero as the spec was read without limit."""
    _refused(["certify", "/dev/zero"], "", capsys, "SPEC_FILE_BYTES")


# --- item 2: tracebacks turned into refusals ----------------------------------------------

@pytest.mark.parametrize("depth", [17, 3000])
def test_deep_nesting_refused(tmp_path: Path, depth: int,
                              capsys: pytest.CaptureFixture[str]) -> None:
    """Deeply nested arrays were a RecursionError."""
    spec = _write(tmp_path, _sub("title = ", "x = " + "[" * depth + "]" * depth + "\ntitle = "))
    _refused(["certify", str(spec)], "", capsys, "NESTING_DEPTH")


def test_deep_tables_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Deeply nested inline tables were a RecursionError."""
    spec = _write(tmp_path, _sub("title = ", "x = " + "{a=" * 2000 + "1" + "}" * 2000 + "\ntitle = "))
    _refused(["certify", str(spec)], "", capsys, "NESTING_DEPTH")


def test_long_integer_literal_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An integer literal over 4,300 digits was a ValueError traceback."""
    spec = _write(tmp_path, _sub("Phi = 5.0 ", "Phi = " + "1" * 5000 + " "))
    _refused(["certify", str(spec)], "line 9", capsys, "NUMBER_DIGITS")


def test_tiny_gain_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A nominal gain <= 1e-150 was an OverflowError traceback."""
    spec = _write(tmp_path, _sub("num = [160.0], den = [0.002", "num = [1e-151], den = [0.002"))
    _refused(["certify", str(spec), "--no-audit"], "plant.continuous.num", capsys, "B_FLOOR")


def test_long_trace_dir_name_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A 300-character --trace-dir name was an OSError traceback."""
    _refused(["simulate", str(EXAMPLE), "--trace-dir", str(tmp_path / ("x" * 300))],
             "--trace-dir", capsys, "File name too long")


def test_report_figures_file_is_left_alone(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """report -o DIR with DIR/figures a file moved the user's file to .figures.old."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "figures").write_text("mine")
    _refused(["report", str(EXAMPLE), "-o", str(out)], "-o", capsys, "not a directory")
    assert (out / "figures").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["figures"]


def test_family_with_zero_numerator_refused(capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    """A family with num = [0] simulated with exit 0."""
    spec = _write(tmp_path, _sub("num = [[150.0, 160.0]]", "num = [0]"))
    _refused(["simulate", str(spec), "--monte-carlo", "10"], "families[0].continuous.num",
             capsys, "b0 != 0")


def test_stiff_family_member_under_lmi_is_a_spec_error() -> None:
    """--method lmi on a family with a very stiff member raised ValueError."""
    from slidecert.analysis.lmi.certificate import certify_lmi

    text = _sub("den = [[0.002, 0.005], 1.0, 0.0]", "den = [[1e-12, 0.005], 1.0, 0.0]")
    spec = loads(text.split("[[plants]]")[0] + "[[families]]" + text.split("[[families]]")[1])
    os.environ["SLIDECERT_SCHEDULER"] = "serial"
    try:
        with pytest.raises(SpecError, match="too stiff") as exc:
            certify_lmi(spec, controller="ptc")
    finally:
        del os.environ["SLIDECERT_SCHEDULER"]
    assert exc.value.field == "families[0].continuous.den"


def test_sigterm_removes_the_staging_directory(tmp_path: Path) -> None:
    """SIGTERM left .slidecert-* staging directories; now it unwinds and exits 143."""
    spec = _write(tmp_path, _sub("revolutions = 10\n", "revolutions = 1000\n"))
    out = tmp_path / "traces"
    proc = subprocess.Popen([sys.executable, "-m", "slidecert.cli", "simulate", str(spec),
                             "--trace-dir", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + WALL
    while not (out.exists() and any(out.iterdir())) and time.monotonic() < deadline:
        assert proc.poll() is None  # still computing: the staging directory exists
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=WALL) == 128 + signal.SIGTERM
    assert not out.exists()  # created by the command, removed with its staging directory


# --- item 4: messages that name the user's field ------------------------------------------

def test_sampling_zero_explained() -> None:
    """A third-order plant at 1 ms was refused with 'plant.B has a zero at z = -3.7'."""
    text = _sub("Ts = 0.0004 ", "Ts = 0.001 ",
                _sub(NOMINAL, "continuous = { num = [160.0], den = [0.000006, 0.005, 1.0, 0.0] }"))
    with pytest.raises(SpecError, match="sampling zero of the ZOH") as exc:
        loads(text)
    assert exc.value.field == "plant.continuous"
    for words in ("relative degree", "r=3", "z=-3.0", "longer Ts", "relative degree <= 2"):
        assert words in str(exc.value), words


def test_circle_reference_warns(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An ellipse with equal semi-axes is a zero reference: the CLI says so."""
    spec = _write(tmp_path, _sub("semi_axes = [20.05, 19.95]", "semi_axes = [20.0, 20.0]"))
    status, _, err, _ = _cli(["simulate", str(spec), "--no-crosscheck"], capsys)
    assert status == 0
    assert "slidecert: warning: reference.semi_axes" in err
    assert "zero reference" in err


def test_seed_without_randomness_warns(capsys: pytest.CaptureFixture[str]) -> None:
    """--seed was silently ignored when nothing is random."""
    status, _, err, _ = _cli(["simulate", str(EXAMPLE), "--seed", "4", "--no-crosscheck"], capsys)
    assert status == 0
    assert "slidecert: warning: --seed 4 is ignored" in err


# --- --time-limit ------------------------------------------------------------------------

@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "abc"])
@pytest.mark.parametrize("command", [["search"], ["simulate", "--monte-carlo", "5"]])
def test_time_limit_must_be_positive_finite(value: str, command: list[str],
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """--time-limit takes a positive finite number of seconds, else a usage error."""
    status, out, err, _ = _cli([command[0], str(EXAMPLE), *command[1:], "--time-limit", value],
                               capsys)
    assert status == 2
    assert out == ""
    assert "usage error" in err
    assert "--time-limit" in err


def test_search_time_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """search past its --time-limit ends in a 'time limit' result, not a run on."""
    status, out, err, seconds = _cli(["search", str(EXAMPLE), "--time-limit", "0.001"], capsys)
    assert status == 1
    assert out == ""
    assert "time limit: --time-limit 0.001 s reached; search:" in err, err
    assert seconds < WALL


def test_monte_carlo_time_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """simulate --monte-carlo past its --time-limit says how far it got."""
    status, out, err, seconds = _cli(["simulate", str(EXAMPLE), "--monte-carlo", "100000",
                                      "--no-crosscheck", "--time-limit", "0.001"], capsys)
    assert status == 1
    assert out == ""
    assert "time limit: --time-limit 0.001 s reached; Monte-Carlo:" in err, err
    assert seconds < WALL


def test_time_limit_needs_monte_carlo(capsys: pytest.CaptureFixture[str]) -> None:
    """--time-limit on simulate without --monte-carlo would be ignored: refused."""
    _refused(["simulate", str(EXAMPLE), "--time-limit", "5"], "--time-limit", capsys,
             "--monte-carlo")


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "10", True])
def test_api_time_limits_are_checked_as_one_budget(example_spec, bad: object) -> None:
    """search, simulate --monte-carlo and certify --method lmi refuse the same bad budgets
    with a SpecError naming time_limit (one check, slidecert.limits.check_time_limit)."""
    from slidecert import api
    from slidecert.sim import simulate

    calls = [lambda: api.search(example_spec, runs=[], time_limit=bad),
             lambda: simulate(example_spec, monte_carlo=3, crosscheck=False, time_limit=bad),
             lambda: api.certify(example_spec, method="lmi", time_limit=bad)]
    for call in calls:
        with pytest.raises(SpecError, match="time_limit"):
            call()


def test_one_deadline_serves_every_command() -> None:
    """The Deadline of the LMI budget is the one of slidecert.limits; check() raises past it."""
    from slidecert.analysis.lmi import budget

    assert budget.Deadline is limits.Deadline
    past = limits.Deadline.after(1e-9)
    time.sleep(0.01)
    assert past.expired()
    with pytest.raises(limits.TimeLimitReached, match="--time-limit"):
        past.check("nothing")
    assert not limits.Deadline.after(None).expired()
