"""The reference kinds beyond the ellipse: step, ramp, sine, multisine, samples.

Their samples against the formulas written independently here; the spec keys (Hz and
unit/s through Ts, a file relative to the spec's directory), the errors naming the field
(CLI exit 2), the warnings (zero reference, y_m before the delay, unbounded u°); the proved
V̄ of reference_bound against the exact sup of v for each kind; and ``certify_lmi`` of each
kind on the paper's plants and the DC motor, with the simulated |y - y_m| and |s| of every
certified true plant and of Monte-Carlo members never above the certified bounds."""

from __future__ import annotations

import itertools
import math
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slidecert.analysis.lmi.certificate import certify_lmi
from slidecert.analysis.lmi.reference_bound import reference_enclosure, v_sup
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import (
    MultisineReference,
    SineReference,
    StepReference,
    reference_signal,
)
from slidecert.cli import main
from slidecert.errors import SpecError
from slidecert.sim.batch import run_batch
from slidecert.sim.controller import controller_coefficients
from slidecert.sim.families import draw_members
from slidecert.sim.run import run
from slidecert.spec import (
    ReferenceBeforeDelay,
    Spec,
    UnboundedIdealInput,
    UnfollowableReference,
    ZeroReference,
    load,
    loads,
)
from slidecert.vocabulary import Law, Verdict

F = Fraction
ROOT = Path(__file__).resolve().parent.parent
PAPER = (ROOT / "examples" / "cho_noncircular.toml").read_text()
MOTOR = (ROOT / "examples" / "dc_motor.toml").read_text()
EXAMPLE_STEP = ROOT / "examples" / "dc_motor_step.toml"
MOTOR_PLANTS = ('[[plants]]\nname = "nominal"\n[[plants]]\nname = "heavy load"\n'
                "continuous = { num = [1100.0], den = [0.045, 1.0, 0.0] }\n")
PAPER_FAMILY = ('[[families]]\nname = "K2 T2 small"\nsamples = 12\n'
                "continuous = { num = [[159.0, 160.0]], den = [[0.002, 0.00205], 1.0, 0.0] }\n")
MOTOR_FAMILY = MOTOR[MOTOR.index("[[families]]"):]

REFERENCES = {  # short runs (600 steps) that every nominal plant here can follow (d = 1)
    "step": 'kind = "step"\namplitude = 10.0\nsteps = 600\ndelay = 1\nrise = 50\n',
    "ramp": 'kind = "ramp"\nrate = 500.0\nsteps = 600\nrise = 50\nunit = "um"\n',
    "sine": 'kind = "sine"\namplitude = 20.0\nperiod = 200\nsteps = 600\nrise = 100\n',
    "multisine": ('kind = "multisine"\namplitudes = [10.0, 4.0]\nperiods = [300, 75]\n'
                  "phases = [0.0, 90.0]\nsteps = 600\nrise = 100\n"),
    "samples": 'kind = "samples"\nfile = "ref.csv"\n',
}


def _head(base: str) -> str:
    return base.split("[reference]")[0]


def _spec_text(base: str, reference: str, rest: str) -> str:
    return _head(base) + "[reference]\n" + reference + "\n" + rest


def _paper_rest() -> str:
    plants = PAPER[PAPER.index("[[plants]]"):PAPER.index("[[families]]")]
    return plants + PAPER_FAMILY


def _samples_csv(path: Path) -> None:
    """A profile a user could have measured: a smoothed 8 um move and a 3 um wobble."""
    k = np.arange(600)
    w = np.clip((k - 1) / 150, 0, 1)
    y = 8.0 * (3 * w**2 - 2 * w**3) + 3.0 * np.sin(2 * np.pi * k / 120) * w
    path.write_text("# y_m(k) in um\n" + "\n".join(repr(float(x)) for x in y) + "\n")


def _spec(base: str, kind: str, tmp_path: Path, rest: str) -> Spec:
    text = _spec_text(base, REFERENCES[kind], rest)
    if kind == "samples":
        _samples_csv(tmp_path / "ref.csv")
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return load(path)


# --- the samples ------------------------------------------------------------------------

def test_step_ramp_sine_multisine_follow_their_formulas() -> None:
    """Each kind's y_m(k) against the formula written out here with math.sin/cos."""
    def w(k: int, delay: int, rise: int) -> float:
        j = k - delay
        return 0.0 if j < 0 else 1.0 if j >= rise else 0.5 - 0.5 * math.cos(math.pi * j / rise)

    base = _head(MOTOR)
    step = loads(base + '[reference]\nkind = "step"\namplitude = 3.5\nsteps = 80\ndelay = 4\n'
                 "rise = 10\n").reference
    ramp = loads(base + '[reference]\nkind = "ramp"\nrate = 250.0\nsteps = 80\nduration = 30\n'
                 "delay = 2\n").reference
    sine = loads(base + '[reference]\nkind = "sine"\namplitude = 2.0\nfrequency = 25.0\n'
                 "phase = 30.0\nsteps = 80\ndelay = 3\n").reference
    multi = loads(base + '[reference]\nkind = "multisine"\namplitudes = [1.0, 0.5]\n'
                  "frequencies = [5.0, 50.0]\nsteps = 80\nrise = 8\n").reference
    Ts = 0.002
    for k, (ys, yr, yn, ymu) in enumerate(zip(reference_signal(step, 100), reference_signal(ramp, 100),
                                              reference_signal(sine, 100), reference_signal(multi, 100),
                                              strict=True)):
        assert ys == pytest.approx(3.5 * w(k, 4, 10), abs=1e-13)
        assert yr == pytest.approx(250.0 * Ts * min(max(k - 2, 0), 30), abs=1e-12)
        expect = 0.0 if k < 3 else 2.0 * math.sin(2 * math.pi * 25.0 * (k - 3) * Ts + math.radians(30))
        assert yn == pytest.approx(expect, abs=1e-12)
        expect = w(k, 0, 8) * (math.sin(2 * math.pi * 5.0 * k * Ts)
                               + 0.5 * math.sin(2 * math.pi * 50.0 * k * Ts))
        assert ymu == pytest.approx(expect, abs=1e-12)
    assert sine.period == F(20)  # 1/(25 Hz x 2 ms), exact
    assert ramp.slope == F(1, 2)  # 250 um/s x 2 ms


def test_unbounded_ramp_keeps_rising_and_samples_hold_past_the_run(tmp_path: Path) -> None:
    """Past the run (law (24)'s preview) a ramp without duration goes on, a file holds its
    last value; a truncated run takes the file's next samples."""
    ramp = loads(_head(MOTOR) + '[reference]\nkind = "ramp"\nslope = 0.5\nsteps = 10\n').reference
    np.testing.assert_array_equal(reference_signal(ramp, 13), 0.5 * np.arange(13))
    (tmp_path / "r.csv").write_text("\ufeff0\r\n1,\r\n\r\n2.5 # last\r\n")  # BOM, CRLF, a trailing comma
    (tmp_path / "s.toml").write_text(_head(MOTOR) + '[reference]\nkind = "samples"\nfile = "r.csv"\n'
                                     "[simulation]\nsteady_steps = 1\n")
    ref = load(tmp_path / "s.toml").reference
    assert ref.steps == 3
    np.testing.assert_array_equal(reference_signal(ref, 6), [0, 1, 2.5, 2.5, 2.5, 2.5])


def test_samples_path_relative_to_the_spec_file_or_the_working_directory(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """load(path) reads a relative file beside the spec; loads(text) from the cwd; an .npy
    gives the same reference as the CSV, and a changed file changes its digest."""
    sub = tmp_path / "specs"
    sub.mkdir()
    values = np.array([0.0, 0.0, 1.0, 2.0, 2.0])
    (sub / "r.csv").write_text("\n".join(repr(float(x)) for x in values))
    np.save(sub / "r.npy", values)
    text = _head(MOTOR) + '[reference]\nkind = "samples"\nfile = "r.csv"\n[simulation]\nsteady_steps = 2\n'
    (sub / "spec.toml").write_text(text)
    from_file = load(sub / "spec.toml").reference
    with pytest.raises(SpecError) as exc:
        loads(text)  # the cwd has no r.csv
    assert exc.value.field == "reference.file"
    monkeypatch.chdir(sub)
    assert loads(text).reference == from_file
    npy = loads(text.replace("r.csv", "r.npy")).reference
    np.testing.assert_array_equal(npy.values, from_file.values)
    assert npy.sha256 == from_file.sha256
    (sub / "r.csv").write_text("0\n0\n1\n2\n3\n")
    assert loads(text).reference.sha256 != from_file.sha256


# --- errors -------------------------------------------------------------------------------

BAD = [
    ('kind = "step"\namplitude = -1.0\nsteps = 100\n', "reference.amplitude", ">= 0"),
    ('kind = "step"\namplitude = 1.0\nsteps = -5\n', "reference.steps", "outside"),
    ('kind = "step"\namplitude = 1.0\nsteps = 100\nsemi_axes = [1, 2]\n', "reference.semi_axes",
     "unknown key"),
    ('kind = "step"\namplitude = 1.0\nstep = 100\n', "reference.step", "did you mean 'steps'"),
    ('kind = "step"\nsteps = 100\n', "reference.amplitude", "missing"),
    ('kind = "step"\namplitude = 1.0\nsteps = 100\ndelay = 100\n', "reference.delay", "after the run"),
    ('kind = "stp"\namplitude = 1.0\nsteps = 100\n', "reference.kind", "did you mean 'step'"),
    ('kind = "ramp"\nslope = -0.1\nsteps = 100\n', "reference.slope", ">= 0"),
    ('kind = "ramp"\nslope = 0.1\nrate = 1.0\nsteps = 100\n', "reference.slope", "exactly one"),
    ('kind = "ramp"\nslope = 0.1\nsteps = 100\nduration = 0\n', "reference.duration", "outside"),
    ('kind = "sine"\namplitude = 1.0\nfrequency = 250.0\nsteps = 100\n', "reference.frequency",
     "Nyquist"),
    ('kind = "sine"\namplitude = 1.0\nperiod = 2\nsteps = 100\n', "reference.period", "> 2"),
    ('kind = "sine"\namplitude = 1.0\nperiod = 20\nphase = 6.28e3\nsteps = 100\n',
     "reference.phase", "degrees"),
    ('kind = "sine"\namplitude = nan\nperiod = 20\nsteps = 100\n', "reference.amplitude", "finite"),
    ('kind = "multisine"\namplitudes = [1.0, 2.0]\nperiods = [20]\nsteps = 100\n',
     "reference.periods", "one each"),
    ('kind = "multisine"\namplitudes = [1.0, -2.0]\nperiods = [20, 30]\nsteps = 100\n',
     "reference.amplitudes[1]", ">= 0"),
    ('kind = "step"\namplitude = 1e20\nsteps = 100\n', "reference.amplitude", "REFERENCE_PEAK"),
    ('kind = "samples"\nfile = "missing.csv"\n', "reference.file", "no such file"),
    ('kind = "samples"\nfile = "nan.csv"\n', "reference.file", "line 3"),
    ('kind = "samples"\nfile = "wide.csv"\n', "reference.file", "1-D"),
    ('kind = "samples"\nfile = "table.npy"\n', "reference.file", "shape (4, 2)"),
    ('kind = "samples"\nfile = "short.csv"\n', "reference.file", "1 values"),
    ('kind = "samples"\nfile = "ref.txt"\n', "reference.file", ".csv"),
]


def _bad_files(d: Path) -> None:
    (d / "nan.csv").write_text("0.0\n1.0\nnan\n2.0\n")
    (d / "wide.csv").write_text("0.0, 1.0\n1.0, 2.0\n")
    (d / "short.csv").write_text("1.0\n")
    (d / "ref.txt").write_text("1.0\n2.0\n")
    np.save(d / "table.npy", np.zeros((4, 2)))


@pytest.mark.parametrize(("reference", "field", "words"), BAD)
def test_bad_reference_is_a_spec_error_naming_the_field_and_cli_exit_2(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], reference: str, field: str,
        words: str) -> None:
    """Each bad parameter or file is a SpecError on its field; the CLI exits 2 with it."""
    _bad_files(tmp_path)
    path = tmp_path / "spec.toml"
    path.write_text(_head(MOTOR) + "[reference]\n" + reference)
    with pytest.raises(SpecError) as exc:
        load(path)
    assert exc.value.field == field
    assert words in str(exc.value)
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err
    assert field in err
    assert "Traceback" not in err


def test_steady_window_of_a_reference_without_revolutions() -> None:
    """steady_revs is an ellipse's: with a step it is an error; steady_steps sets the window,
    and by default it is the run's last quarter."""
    ref = '[reference]\nkind = "step"\namplitude = 1.0\nsteps = 100\ndelay = 1\n'
    with pytest.raises(SpecError) as exc:
        loads(_head(MOTOR) + ref + "[simulation]\nsteady_revs = 1\n")
    assert exc.value.field == "simulation.steady_revs"
    with pytest.raises(SpecError) as exc:
        loads(_head(MOTOR) + ref + "[simulation]\nsteady_steps = 100\n")
    assert exc.value.field == "simulation.steady_steps"
    assert loads(_head(MOTOR) + ref + "[simulation]\nsteady_steps = 30\n").steady_steps == 30
    assert loads(_head(MOTOR) + ref).steady_steps == 25
    paper = loads(PAPER)
    assert paper.steady_steps == 2 * 250  # the ellipse's steady_revs, as before


# --- warnings -----------------------------------------------------------------------------

def test_zero_reference_warns_for_every_kind(tmp_path: Path) -> None:
    """A zero amplitude, slope or file warns ZeroReference naming the field."""
    (tmp_path / "z.csv").write_text("0\n0\n0\n0\n")
    for reference, field in (('kind = "step"\namplitude = 0.0\nsteps = 50\n', "reference.amplitude"),
                             ('kind = "ramp"\nslope = 0\nsteps = 50\n', "reference.slope"),
                             ('kind = "multisine"\namplitudes = [0, 0]\nperiods = [10, 20]\n'
                              "steps = 50\n", "reference.amplitudes"),
                             ('kind = "samples"\nfile = "z.csv"\n', "reference.file")):
        (tmp_path / "s.toml").write_text(_head(MOTOR) + "[reference]\n" + reference)
        with pytest.warns(ZeroReference, match=field):
            load(tmp_path / "s.toml")


def test_a_step_before_the_delay_warns_and_its_bound_contains_the_step() -> None:
    """A sharp step at k = 0 through d = 1 warns ReferenceBeforeDelay on reference.delay
    (|e(0)| = 10 um under every law); delay >= d does not warn.  The certificate of the
    sharp step still holds and is at least the unavoidable 10 um."""
    text = _head(MOTOR) + '[reference]\nkind = "step"\namplitude = 10.0\nsteps = 200\n'
    with pytest.warns(ReferenceBeforeDelay, match="reference.delay") as rec:
        spec = loads(text)
    assert issubclass(rec[0].category, UnfollowableReference)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loads(text + "delay = 1\n")
    cert = certify_lmi(spec, controller="ptc", include_families=False, executor="serial")
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED
    assert res.tracking_error is not None
    trace = run(spec, "nominal", "ptc")
    assert abs(trace.e[0]) == pytest.approx(10.0)
    assert float(np.max(np.abs(trace.e))) <= float(res.tracking_error)


def test_ramp_into_a_type_0_plant_warns_unbounded_ideal_input() -> None:
    """A ramp without duration into a plant without an integrator warns UnboundedIdealInput
    (u° grows like k); into the motor (an integrator) or with a duration it does not."""
    type0 = ("[plant]\nA = [1.0, -0.5]\nB = [0.1]\nd = 1\nTs = 0.001\n[design]\nD1 = [1.0]\n"
             "Phi = 1.0\nK = 0.3\n[uncertainty]\nsigma = 0.9\n")
    ramp = '[reference]\nkind = "ramp"\nslope = 0.01\nsteps = 200\n'
    with pytest.warns(UnboundedIdealInput, match="reference.duration"):
        loads(type0 + ramp)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loads(type0 + ramp + "duration = 100\n")
        loads(_head(MOTOR) + ramp)
    # u° of the type-0 plant does grow: u°(k) = (y_m(k+1) - 0.5 y_m(k))/0.1 = 0.05 k + 0.1
    spec = loads(type0 + ramp + "duration = 100\n")
    enc = reference_enclosure(spec.plant, reference_signal(spec.reference, 201))
    np.testing.assert_allclose(enc.u_mid[:99], 0.05 * np.arange(99) + 0.1, rtol=1e-12)


def test_cli_prints_the_warnings_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`slidecert simulate` on a sharp step says `slidecert: warning: reference.delay: ...`."""
    path = tmp_path / "s.toml"
    path.write_text(_head(MOTOR) + '[reference]\nkind = "step"\namplitude = 10.0\nsteps = 200\n')
    assert main(["simulate", str(path), "--no-crosscheck"]) == 0
    err = capsys.readouterr().err
    assert "slidecert: warning: reference.delay" in err
    assert "cannot follow" in err


# --- the proved V̄ for each kind -------------------------------------------------------------

def _exact_v_sup(p: Plant, y_m: np.ndarray, box: list[tuple[Fraction, Fraction]], na: int) -> Fraction:
    """max_k max over the box's vertices of |v(k; θ)|, exactly (v is affine in θ)."""
    ys = [F(float(x)) for x in y_m]
    N = len(ys) - p.d
    u: list[Fraction] = []
    for k in range(N):
        acc = sum((p.A[i] * ys[k + p.d - i] for i in range(len(p.A)) if k + p.d - i >= 0), F(0))
        acc -= sum((p.B[j] * u[k - j] for j in range(1, len(p.B)) if k - j >= 0), F(0))
        u.append(acc / p.B[0])
    best = F(0)
    for theta in itertools.product(*[sorted({lo, hi}) for lo, hi in box]):
        a, c = theta[:na], theta[na:]
        for k in range(N):
            v = ys[k] + sum((a[i - 1] * ys[k - i] for i in range(1, na + 1) if k - i >= 0), F(0))
            v -= sum((c[j - 1] * u[k - j] for j in range(1, len(c) + 1) if k - j >= 0), F(0))
            best = max(best, abs(v))
    return best


@pytest.mark.parametrize("kind", list(REFERENCES))
@pytest.mark.parametrize("base", ["paper", "motor"])
def test_v_bar_is_sound_and_tight_for_every_kind(tmp_path: Path, kind: str, base: str) -> None:
    """reference_bound's V̄ over a box around the nominal (a_i, c_j +- 1 %) is >= the exact
    vertex sup of |v| and within 1e-8 relative of it, for each kind (120 steps)."""
    spec = _spec(PAPER if base == "paper" else MOTOR, kind, tmp_path,
                 _paper_rest() if base == "paper" else MOTOR_PLANTS)
    p = spec.plant
    y_m = reference_signal(spec.reference, 120 + p.d)
    na = p.n
    theta = list(p.A[1:]) + [F(0)] * (p.d - 1) + list(p.B)
    box = [(t - abs(t) / 100, t + abs(t) / 100) for t in theta]
    V = v_sup(reference_enclosure(p, y_m), box, na)
    exact = _exact_v_sup(p, y_m, box, na)
    assert exact > 0
    assert exact <= V <= exact * (1 + F(1, 10**8))


# --- certified, and simulation within the bounds ---------------------------------------------

@pytest.mark.slow  # 20 certificates of true plants (one box each) and their runs
@pytest.mark.parametrize("kind", list(REFERENCES))
@pytest.mark.parametrize("base", ["paper", "motor"])
def test_true_plants_certified_and_their_runs_within_the_bounds(tmp_path: Path, kind: str,
                                                                base: str) -> None:
    """Under (24) and (28), every true plant of the paper's spec ((63), (64) for (28)) and of
    the motor (nominal, heavy load) is certified for each kind, and its simulated |y - y_m|
    and |s| over the run never exceed the certified bounds; (64) under (24) stays refuted."""
    spec = _spec(PAPER if base == "paper" else MOTOR, kind, tmp_path,
                 _paper_rest() if base == "paper" else MOTOR_PLANTS)
    for law in ("ptc", "robust"):
        cert = certify_lmi(spec, controller=law, include_families=False, executor="serial")
        for s in cert.sets:
            if base == "paper" and law == "ptc" and s.name == "order (64)":
                assert s.verdict is Verdict.REFUTED
                continue
            assert s.verdict is Verdict.CERTIFIED, (s.name, s.notes)
            assert s.tracking_error is not None
            assert s.s_ultimate is not None
            trace = run(spec, s.name, law)
            assert not trace.diverged
            assert float(np.max(np.abs(trace.e))) <= float(s.tracking_error), (s.name, law)
            assert float(np.max(np.abs(trace.s))) <= float(s.s_ultimate), (s.name, law)


FAMILY_LAW = {"step": "ptc", "ramp": "robust", "sine": "robust", "multisine": "ptc",
              "samples": "robust"}
"""One law per kind for the family certificates (each law on several kinds): a family's
branch and bound costs seconds."""


@pytest.mark.slow  # a branch and bound per (kind, plant) and 40 Monte-Carlo members each
@pytest.mark.parametrize("kind", list(REFERENCES))
@pytest.mark.parametrize("base", ["paper", "motor"])
def test_family_certified_and_monte_carlo_within_the_bounds(tmp_path: Path, kind: str,
                                                            base: str) -> None:
    """The paper's small (K2, T2) box and the motor's gain x time-constant family are
    certified for each kind; 40 random members (and the box's corners) never exceed the
    certified |y - y_m| and |s| over the run."""
    rest = ('[[plants]]\nname = "nominal"\n' + (PAPER_FAMILY if base == "paper" else MOTOR_FAMILY))
    spec = _spec(PAPER if base == "paper" else MOTOR, kind, tmp_path, rest)
    law = FAMILY_LAW[kind]
    cert = certify_lmi(spec, controller=law, include_plants=False, refine=0, max_boxes=8,
                       time_limit=300, executor="serial")  # the result does not depend on it
    (res,) = cert.sets
    assert res.verdict is Verdict.CERTIFIED, res.notes
    assert res.tracking_error is not None
    assert res.s_ultimate is not None
    assert spec.plant.Ts is not None
    draw = draw_members(spec.families, 40, float(spec.plant.Ts), seed=11)
    ctrl = controller_coefficients(spec.plant, spec.design)
    T = spec.reference.steps
    y_m = reference_signal(spec.reference, T + ctrl.d)
    batch = run_batch(ctrl, draw.a, draw.c, Law(law), y_m, sigma=float(spec.uncertainty.sigma),
                      y_bound=1e9, steady_start=0, record=True)
    assert np.all(batch.diverged_at < 0)
    assert float(np.max(np.abs(batch.rec[0] - y_m[None, :T]))) <= float(res.tracking_error)
    assert float(np.max(np.abs(batch.rec[2]))) <= float(res.s_ultimate)


# --- the example ------------------------------------------------------------------------------

def test_example_step_spec_reads_without_warnings() -> None:
    """examples/dc_motor_step.toml: a smoothed step after the delay, no warning, the report's
    Fig. 5 (the ellipse's shape) left out and Fig. 6 drawn."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spec = load(EXAMPLE_STEP)
    assert spec.reference.kind == "step"
    assert spec.steady_steps == 500


@settings(max_examples=25)
@given(amplitude=st.integers(0, 10**4), delay=st.integers(0, 40), rise=st.integers(0, 40),
       period=st.integers(3, 500), phase=st.integers(-360, 360))
def test_formula_kinds_are_zero_before_the_delay_and_bounded_by_their_amplitude(
        amplitude: int, delay: int, rise: int, period: int, phase: int) -> None:
    """y_m(k) = 0 for k < delay; |step| <= A and = A from delay + rise on; |sine| <= A;
    the multisine of one component is the sine."""
    A = F(amplitude, 100)
    step = StepReference(amplitude=A, steps=100, delay=delay, rise=rise)
    sine = SineReference(amplitude=A, period=F(period), phase=F(phase), steps=100, delay=delay,
                         rise=rise)
    multi = MultisineReference(amplitudes=(A,), periods=(F(period),), phases=(F(phase),),
                               steps=100, delay=delay, rise=rise)
    ys, yn, ym = (reference_signal(r, 120) for r in (step, sine, multi))
    for y in (ys, yn):
        assert np.all(y[:delay] == 0)
        assert np.all(np.abs(y) <= float(A) * (1 + 1e-15))
    np.testing.assert_array_equal(ys[delay + rise:], float(A))
    np.testing.assert_array_equal(ym, yn)


def test_figures_spec_card_and_report_context_of_a_step(tmp_path: Path) -> None:
    """Fig. 5 (the ellipse's shape) is refused for a step and left out of make_figures;
    Fig. 6, 7, 8 are drawn; the spec card and the report's spec table describe the step."""
    from slidecert.display import spec_html
    from slidecert.reports.context import spec_context
    from slidecert.sim.figures import fig5, make_figures

    spec = _spec(MOTOR, "step", tmp_path, MOTOR_PLANTS)
    with pytest.raises(SpecError) as exc:
        fig5(spec)
    assert exc.value.field == "reference.kind"
    paths = make_figures(spec, tmp_path / "figs", fmt="png")
    assert set(paths) == {"fig6", "fig7", "fig8"}
    assert all(p.stat().st_size > 0 for p in paths.values())
    text = "step of 10 um from k=1, rise 50 steps, 600 steps"
    assert text in spec_html(spec)
    assert spec_context(spec)["reference"] == {"kind": "step", "text": text, "unit": "um"}


@pytest.mark.slow  # the LMI certificate, a Monte-Carlo sweep and a compiled report (~60 s)
def test_cli_certify_simulate_report_on_the_step_example(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """`slidecert certify --method lmi`, `simulate --monte-carlo` and `report` run on
    examples/dc_motor_step.toml (exit 0, no warning); the PDF's spec table describes the step
    and its figures leave out the ellipse's Fig. 5."""
    import subprocess

    monkeypatch.setenv("SLIDECERT_SCHEDULER", "serial")  # no worker processes in a test worker

    assert main(["certify", str(EXAMPLE_STEP), "--method", "lmi"]) == 0
    assert main(["simulate", str(EXAMPLE_STEP), "--monte-carlo", "50"]) == 0
    assert main(["report", str(EXAMPLE_STEP), "-o", str(tmp_path / "out")]) == 0
    assert "warning" not in capsys.readouterr().err
    text = subprocess.run(["pdftotext", "-layout", str(tmp_path / "out" / "report.pdf"), "-"],
                          check=True, capture_output=True, text=True).stdout
    assert "step of 10 um from k=50, rise 25 steps, 1500 steps" in text
    assert "Desired noncircular shape" not in text
    assert "Fig. 6" in text
    assert not (tmp_path / "out" / "figures" / "fig5_desired_shape.pdf").exists()
