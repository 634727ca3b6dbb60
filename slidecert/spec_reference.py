"""``[reference]`` of the kinds beyond the ellipse, and the warnings on any kind.

The reader of :mod:`slidecert.spec` reads ``kind`` and the ellipse; this module reads
``step``, ``ramp``, ``sine``, ``multisine`` and ``samples``
(:mod:`slidecert.analysis.model.reference_kinds`), with the spec reader's field readers
(the two modules are one layer and import each other), and warns, for every kind, of a
reference that is zero or that the nominal plant cannot follow:

- :class:`ZeroReference`: y_m(k) = 0 at every step of the run (and of the preview);
- :class:`ReferenceBeforeDelay`: |y_m(k)| > ``HEAD_FRACTION`` max |y_m| for some k < d: the
  plant's delay makes y(k) = 0 there whatever u (model (1) from rest), so |y - y_m| >=
  |y_m(k)| under every law (a step at k = 0, a sine with a phase, an ellipse without ramp);
- :class:`UnboundedIdealInput`: a reference growing like k^p (a ramp without ``duration``:
  p = 1) into a nominal plant with fewer than p poles at z = 1 (a type-0 plant for a ramp):
  the ideal input u° = A y_m(k+d) / B grows like k^(p - type) without bound, and the
  certified bounds grow with the run.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from slidecert import spec as fields  # the field readers: slidecert.spec imports this module
from slidecert.analysis.exact.poly import fmt_g
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import AnyReference, Reference, reference_signal
from slidecert.analysis.model.reference_kinds import (
    MultisineReference,
    RampReference,
    SampledReference,
    SineReference,
    StepReference,
)
from slidecert.errors import SpecError
from slidecert.limits import (
    REFERENCE_FILE_BYTES,
    REFERENCE_PEAK,
    REFERENCE_SINES,
    REFERENCE_STEPS,
)

__all__ = ["HEAD_FRACTION", "REFERENCE_REQUIRED", "REFERENCE_SCHEMA", "ReferenceBeforeDelay",
           "UnboundedIdealInput", "UnfollowableReference", "ZeroReference",
           "read_reference_kind", "warn_reference"]

_START = {"delay", "rise"}
REFERENCE_SCHEMA: dict[str, set[str]] = {
    "reference.step": {"kind", "unit", "steps", "amplitude"} | _START,
    "reference.ramp": {"kind", "unit", "steps", "slope", "rate", "duration"} | _START,
    "reference.sine": {"kind", "unit", "steps", "amplitude", "frequency", "period", "phase"} | _START,
    "reference.multisine": {"kind", "unit", "steps", "amplitudes", "frequencies", "periods",
                            "phases"} | _START,
    "reference.samples": {"kind", "unit", "steps", "file"},
}
"""Valid keys of ``[reference]`` per kind (the reader's ``_SCHEMA`` entries)."""
REFERENCE_REQUIRED: dict[str, list[str]] = {
    "reference.step": ["amplitude", "steps"], "reference.ramp": ["steps"],
    "reference.sine": ["amplitude", "steps"], "reference.multisine": ["amplitudes", "steps"],
    "reference.samples": ["file"]}
"""Required keys per kind."""
HEAD_FRACTION = 0.01
"""A reference warns (:class:`ReferenceBeforeDelay`) when some |y_m(k)|, k < d, exceeds this
fraction of max |y_m|: the error there is unavoidable (1 % of the peak or more)."""
PHASE_RANGE = 360
"""|phase| <= this many degrees."""


class ZeroReference(UserWarning):
    """The spec's reference is zero at every step (an ellipse with equal semi-axes, a zero
    amplitude, a file of zeros): nothing is tracked."""


class UnfollowableReference(UserWarning):
    """The nominal plant cannot follow the spec's reference (the base of the two below)."""


class ReferenceBeforeDelay(UnfollowableReference):
    """y_m(k) != 0 for some k < d: y(k) = 0 there whatever u (model (1) from rest)."""


class UnboundedIdealInput(UnfollowableReference):
    """The ideal input u° = A y_m(k+d)/B grows without bound (a ramp into a type-0 plant)."""


# --- reading ---------------------------------------------------------------------------

def _nonneg(t: Mapping[str, Any], key: str, what: str) -> Fraction:
    x = fields._number(t[key], f"reference.{key}")
    if x < 0:
        raise SpecError(f"reference.{key}", f"{key}={fmt_g(x)} must be >= 0 ({what}; the bounds "
                        "of -y_m are those of y_m: the laws and the certificate are odd in y_m)")
    return x


def _steps(t: Mapping[str, Any], default: int | None = None) -> int:
    if "steps" not in t and default is not None:
        return default
    return fields._int(t["steps"], "reference.steps", lo=2, hi=REFERENCE_STEPS)


def _start(t: Mapping[str, Any], steps: int) -> tuple[int, int]:
    delay = fields._int(t.get("delay", 0), "reference.delay", lo=0, hi=REFERENCE_STEPS)
    if delay >= steps:
        raise SpecError("reference.delay", f"delay={delay} >= steps={steps}: the reference "
                        "would start after the run ends")
    rise = fields._int(t.get("rise", 0), "reference.rise", lo=0, hi=REFERENCE_STEPS)
    return delay, rise


def _period(t: Mapping[str, Any], f_key: str, p_key: str, value_f: Any, value_p: Any,
            Ts: Fraction | None, where: str) -> tuple[Fraction, Fraction | None]:
    """(period in steps, the frequency in Hz given or None) of one sine."""
    if value_f is not None:
        f = fields._number(value_f, f"reference.{f_key}{where}")
        if Ts is None:
            raise SpecError(f"reference.{f_key}{where}", "a frequency in Hz needs the plant's Ts; "
                            f"give {p_key} in steps instead")
        if f <= 0:
            raise SpecError(f"reference.{f_key}{where}", f"{f_key}={fmt_g(f)} Hz must be > 0")
        P = 1 / (f * Ts)
        if P <= 2:
            raise SpecError(f"reference.{f_key}{where}", f"{f_key}={fmt_g(f)} Hz is at or above "
                            f"the Nyquist frequency 1/(2 Ts) = {fmt_g(1 / (2 * Ts))} Hz: the "
                            "samples would alias")
        return P, f
    P = fields._number(value_p, f"reference.{p_key}{where}")
    if P <= 2:
        raise SpecError(f"reference.{p_key}{where}", f"{p_key}={fmt_g(P)} steps must be > 2 "
                        "(a period of 2 steps or less is at or above the Nyquist frequency)")
    return P, None


def _phase(value: Any, path: str) -> Fraction:
    phi = fields._number(value, path)
    if abs(phi) > PHASE_RANGE:
        raise SpecError(path, f"phase={fmt_g(phi)} degrees: give it in [-{PHASE_RANGE}, "
                        f"{PHASE_RANGE}] (degrees, not radians)")
    return phi


def _one_of(t: Mapping[str, Any], a: str, b: str) -> None:
    if (a in t) == (b in t):
        raise SpecError(f"reference.{a}", f"give exactly one of {a!r} and {b!r}")


def _read_sine(t: Mapping[str, Any], Ts: Fraction | None, unit: str) -> SineReference:
    _one_of(t, "frequency", "period")
    steps = _steps(t)
    delay, rise = _start(t, steps)
    P, f = _period(t, "frequency", "period", t.get("frequency"), t.get("period"), Ts, "")
    return SineReference(amplitude=_nonneg(t, "amplitude", "the sine's amplitude"), period=P,
                         frequency=f, phase=_phase(t.get("phase", 0), "reference.phase"),
                         steps=steps, delay=delay, rise=rise, unit=unit)


def _list(t: Mapping[str, Any], key: str, n: int | None) -> list[Any]:
    value = t[key]
    if not isinstance(value, list | tuple) or not value:
        raise SpecError(f"reference.{key}", f"expected a non-empty list, got {fields._shown(value)}")
    if len(value) > REFERENCE_SINES:
        raise SpecError(f"reference.{key}", f"{len(value)} sines: at most {REFERENCE_SINES} are "
                        "accepted (slidecert.limits.REFERENCE_SINES)")
    if n is not None and len(value) != n:
        raise SpecError(f"reference.{key}", f"{len(value)} values for {n} amplitudes: one each")
    return list(value)


def _read_multisine(t: Mapping[str, Any], Ts: Fraction | None, unit: str) -> MultisineReference:
    _one_of(t, "frequencies", "periods")
    steps = _steps(t)
    delay, rise = _start(t, steps)
    amps = []
    for i, a in enumerate(_list(t, "amplitudes", None)):
        x = fields._number(a, f"reference.amplitudes[{i}]")
        if x < 0:
            raise SpecError(f"reference.amplitudes[{i}]", f"amplitude {fmt_g(x)} must be >= 0 "
                            "(a negative one is a phase of 180 degrees)")
        amps.append(x)
    key = "frequencies" if "frequencies" in t else "periods"
    pf = [_period(t, "frequencies", "periods", v if key == "frequencies" else None,
                  v if key == "periods" else None, Ts, f"[{i}]")
          for i, v in enumerate(_list(t, key, len(amps)))]
    phases = (tuple(_phase(v, f"reference.phases[{i}]")
                    for i, v in enumerate(_list(t, "phases", len(amps))))
              if "phases" in t else ())
    freqs = tuple(f for _, f in pf) if key == "frequencies" else None
    return MultisineReference(amplitudes=tuple(amps), periods=tuple(P for P, _ in pf),
                              frequencies=freqs,  # type: ignore[arg-type]
                              phases=phases, steps=steps, delay=delay, rise=rise, unit=unit)


def _read_ramp(t: Mapping[str, Any], Ts: Fraction | None, unit: str) -> RampReference:
    _one_of(t, "slope", "rate")
    steps = _steps(t)
    delay, rise = _start(t, steps)
    rate = None
    if "rate" in t:
        rate = _nonneg(t, "rate", f"the ramp's rate in {unit}/s")
        if Ts is None:
            raise SpecError("reference.rate", "a rate per second needs the plant's Ts; give "
                            "slope (per step) instead")
        slope = rate * Ts
    else:
        slope = _nonneg(t, "slope", f"the ramp's slope in {unit} per step")
    duration = (fields._int(t["duration"], "reference.duration", lo=1, hi=REFERENCE_STEPS)
                if "duration" in t else None)
    return RampReference(slope=slope, rate=rate, duration=duration, steps=steps, delay=delay,
                         rise=rise, unit=unit)


def _resolve(file: str, base_dir: Path | None) -> Path:
    p = Path(file).expanduser()
    return p if p.is_absolute() else (base_dir if base_dir is not None else Path.cwd()) / p


def _read_csv(path: Path) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is skipped
    except UnicodeDecodeError:
        raise SpecError("reference.file", f"{str(path)!r} is not UTF-8 text (a CSV of "
                        "y_m(k), one value a line)") from None
    values: list[float] = []
    for no, line in enumerate(text.splitlines(), start=1):
        item = line.split("#", 1)[0].strip()
        if not item:
            continue
        cells = item.replace(";", ",").split(",")
        while len(cells) > 1 and not cells[-1].strip():  # "1.5," : a trailing separator
            cells.pop()
        if len(cells) != 1:
            raise SpecError("reference.file", f"{path.name} line {no} has {len(cells)} values: "
                            "a reference is 1-D, one value y_m(k) a line")
        try:
            x = float(cells[0])
        except ValueError:
            raise SpecError("reference.file", f"{path.name} line {no}: {cells[0][:40]!r} is "
                            "not a number (one value y_m(k) a line, no header)") from None
        if not math.isfinite(x):
            raise SpecError("reference.file", f"{path.name} line {no}: {cells[0]!r} is not a "
                            "finite number")
        values.append(x)
    return np.array(values, dtype=float)


def _read_npy(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise SpecError("reference.file", f"{str(path)!r} is not a readable .npy array "
                        f"({exc})") from None
    if not isinstance(arr, np.ndarray):
        raise SpecError("reference.file", f"{str(path)!r} holds no single array")
    if arr.ndim != 1:
        raise SpecError("reference.file", f"{path.name} has shape {arr.shape}: a reference is "
                        "a 1-D array of y_m(k)")
    if arr.dtype.kind not in "iuf":
        raise SpecError("reference.file", f"{path.name} has dtype {arr.dtype}: expected real "
                        "numbers (float or integer)")
    values = arr.astype(float)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise SpecError("reference.file", f"{path.name}[{int(bad[0])}] = {values[bad[0]]}: not a "
                        "finite number")
    return values


def _read_samples(t: Mapping[str, Any], base_dir: Path | None, unit: str) -> SampledReference:
    file = fields._string(t["file"], "reference.file")
    path = _resolve(file, base_dir)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npy"):
        raise SpecError("reference.file", f"file={file!r}: expected a .csv (one value a line) "
                        "or a .npy (1-D array) file")
    if not path.is_file():
        where = "the spec file's directory" if base_dir is not None else "the working directory"
        raise SpecError("reference.file", f"file={file!r}: no such file {str(path)!r} (a "
                        f"relative path is taken from {where})")
    size = path.stat().st_size
    if size > REFERENCE_FILE_BYTES:
        raise SpecError("reference.file", f"{str(path)!r} is {size} bytes: at most "
                        f"{REFERENCE_FILE_BYTES} are read (slidecert.limits.REFERENCE_FILE_BYTES)")
    values = _read_csv(path) if suffix == ".csv" else _read_npy(path)
    if not 2 <= len(values) <= REFERENCE_STEPS:
        raise SpecError("reference.file", f"{path.name} holds {len(values)} values: a reference "
                        f"has 2 to {REFERENCE_STEPS:.0e} (slidecert.limits.REFERENCE_STEPS)")
    digest = hashlib.sha256(values.astype("<f8").tobytes()).hexdigest()
    return SampledReference(file=file, values=values, sha256=digest,
                            steps=_steps(t, len(values)), unit=unit)


def read_reference_kind(kind: str, t: Mapping[str, Any], Ts: Fraction | None,
                        base_dir: Path | None, unit: str) -> AnyReference:
    """The reference of ``kind`` (not the ellipse) from ``[reference]`` ``t`` (keys already
    checked); ``Ts`` converts Hz and unit/s to steps; ``base_dir`` is where a relative
    ``file`` lies (None: the working directory)."""
    ref: AnyReference
    if kind == "step":
        steps = _steps(t)
        delay, rise = _start(t, steps)
        ref = StepReference(amplitude=_nonneg(t, "amplitude", "the step's height"), steps=steps,
                            delay=delay, rise=rise, unit=unit)
    elif kind == "ramp":
        ref = _read_ramp(t, Ts, unit)
    elif kind == "sine":
        ref = _read_sine(t, Ts, unit)
    elif kind == "multisine":
        ref = _read_multisine(t, Ts, unit)
    else:
        ref = _read_samples(t, base_dir, unit)
    return ref


# --- warnings on any kind -----------------------------------------------------------------

def _type(plant: Plant) -> int:
    """The number of poles of the nominal plant at z = 1 (exact: A(1) = 0, deflated)."""
    A = [Fraction(a) for a in plant.A]
    count = 0
    while len(A) > 1 and sum(A) == 0:  # A(1) = 0: divide A(z^-1) by (1 - z^-1)
        A = [sum(A[:i + 1], Fraction(0)) for i in range(len(A) - 1)]
        count += 1
    return count


def _value_field(ref: AnyReference) -> str:
    return {"ellipse": "reference.semi_axes", "step": "reference.amplitude",
            "ramp": "reference.slope" if getattr(ref, "rate", None) is None else "reference.rate",
            "sine": "reference.amplitude", "multisine": "reference.amplitudes",
            "samples": "reference.file"}[ref.kind]


def warn_reference(ref: AnyReference, plant: Plant) -> None:
    """Check y_m over the run and law (24)'s preview (``steps + d`` samples): finite and
    within ``REFERENCE_PEAK`` (else SpecError; an ellipse has its semi-axes' range); warn
    of a zero reference, of y_m(k) != 0 before the plant's delay, and of an unbounded
    ideal input (module docstring)."""
    d = plant.d
    y = reference_signal(ref, ref.steps + d)
    peak = float(np.max(np.abs(y))) if np.all(np.isfinite(y)) else math.inf
    if peak > REFERENCE_PEAK and not isinstance(ref, Reference):  # the ellipse: SEMI_AXES_RANGE
        raise SpecError(_value_field(ref), f"max |y_m| = {peak:.3g} {ref.unit} over the run: at "
                        f"most {REFERENCE_PEAK:.0e} are accepted (slidecert.limits.REFERENCE_PEAK; "
                        "y_m and the ideal input are computed in double precision)")
    if peak == 0:
        if not (isinstance(ref, Reference) and ref.semi_axes[0] == ref.semi_axes[1]):
            warnings.warn(f"{_value_field(ref)}: y_m(k) = 0 at every step of the "
                          f"{ref.kind} reference: a zero reference, nothing is tracked",
                          ZeroReference, stacklevel=4)
        return
    head = np.abs(y[:d])
    if head.size and float(np.max(head)) > HEAD_FRACTION * peak:
        k = int(np.argmax(head))
        where = {"ellipse": "reference.ramp_revs", "samples": "reference.file"}.get(
            ref.kind, "reference.delay")
        fix = {"ellipse": "ramp_revs >= 1", "samples": f"samples that start with {d} zeros"}.get(
            ref.kind, f"delay >= {d}, or a rise")
        warnings.warn(f"{where}: y_m({k}) = {float(y[k]):.4g} {ref.unit}, but the plant's delay "
                      f"d={d} makes y(k) = 0 for k < {d} whatever u (model (1) from rest): "
                      f"|y - y_m| >= {float(head[k]):.4g} {ref.unit} there under every law, and "
                      f"the certified |y - y_m| bound is at least that; the plant cannot follow "
                      f"this reference at its start (use {fix})", ReferenceBeforeDelay,
                      stacklevel=4)
    kind_type = _type(plant)
    if ref.growth > kind_type:
        warnings.warn(f"reference.duration: a {ref.kind} without duration grows like k^{ref.growth} "
                      f"into a nominal plant with {kind_type} pole(s) at z = 1 (A(1) "
                      f"{'!= 0' if kind_type == 0 else '= 0'}): the ideal input u° = A y_m(k+d)/B "
                      f"grows like k^{ref.growth - kind_type} without bound, so the certified "
                      "bounds grow with the run and no actuator follows it for long (give the "
                      "ramp a duration, then it is held)", UnboundedIdealInput, stacklevel=4)
