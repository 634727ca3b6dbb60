"""The plant model (1): y(k) = z^-d B(z^-1)/A(z^-1) u(k) + η(k), and its assumptions.

A :class:`Plant` holds exact rational coefficients.  From discrete data they are the
spec's decimals exactly; from a continuous transfer function they are the 60-digit ZOH
values (:mod:`slidecert.analysis.model.zoh`), with ``coefficient_error`` their relative error
bound.  :func:`check_nominal` refuses a nominal model that breaks an assumption of the
paper, naming the field and the assumption.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from slidecert.analysis.exact.poly import (
    Poly,
    as_fraction,
    fmt_g,
    poly,
    poly_gcd,
    roots_z,
    schur_stable,
    trim,
)
from slidecert.analysis.model.zoh import ZOH_ERROR, ZohRefused, check_pole_ts, zoh
from slidecert.errors import SpecError
from slidecert.limits import B_FLOOR, MAX_CONTINUOUS_ORDER

__all__ = ["Plant", "SlidecertWarning", "check_nominal", "plant_from_continuous",
           "plant_from_discrete", "plant_from_transfer_function"]

COPRIME_WARN_DISTANCE = 1e-6
"""A zero of B this close to a pole (in z) draws a warning: A1 holds, but barely."""


class SlidecertWarning(UserWarning):
    """An assumption holds, but by a margin small enough to distrust the numbers."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Plant:
    """Discrete plant z^-d B(z^-1)/A(z^-1), A monic, coefficients ascending in z^-1."""

    A: Poly
    B: Poly
    d: int
    Ts: Fraction | None = None
    continuous_num: Poly | None = None  # descending powers of s, as given
    continuous_den: Poly | None = None
    coefficient_error: Fraction = Fraction(0)  # relative bound; 0 = exact data
    notes: tuple[str, ...] = field(default=())

    @property
    def n(self) -> int:
        return len(self.A) - 1

    @property
    def m(self) -> int:
        return len(self.B) - 1

    @property
    def theta_1(self) -> Poly:
        """θ1 of A3: [a_1, ..., a_n, b_0, ..., b_m]."""
        return tuple(self.A[1:]) + tuple(self.B)

    def poles(self) -> np.ndarray:
        """Poles in z (roots of z^n A(z^-1))."""
        return roots_z(self.A)

    def zeros(self) -> np.ndarray:
        """Zeros in z of B (roots of z^m B(z^-1))."""
        return roots_z(self.B)

    def A_float(self) -> np.ndarray:
        return np.array([float(c) for c in self.A])

    def B_float(self) -> np.ndarray:
        return np.array([float(c) for c in self.B])


def plant_from_discrete(A: Sequence[object], B: Sequence[object], d: int, *,
                        Ts: object | None = None, field_prefix: str = "plant") -> Plant:
    """Plant from discrete coefficients (ascending powers of z^-1); A normalised to monic."""
    if isinstance(d, bool) or not isinstance(d, int):
        raise SpecError(f"{field_prefix}.d", f"d={d!r} must be an integer delay (the paper: d >= 1)")
    if d < 1:
        raise SpecError(f"{field_prefix}.d", f"d={d} < 1: the model (1) has a delay of at least one step")
    Ap = poly(A)
    Bp = poly(B)
    if len(Ap) < 2:
        raise SpecError(f"{field_prefix}.A", f"A={list(A)} has degree < 1: the paper needs n >= 1")
    if not Bp:
        raise SpecError(f"{field_prefix}.B", "B is the zero polynomial (b0 != 0 is assumed)")
    notes: list[str] = []
    if Ap[0] == 0:
        raise SpecError(f"{field_prefix}.A", "a0 = 0: A must have a nonzero constant term (A monic)")
    if Ap[0] != 1:
        a0 = Ap[0]
        notes.append(f"A normalised to monic: A and B divided by a0={fmt_g(a0)}")
        Ap = tuple(c / a0 for c in Ap)
        Bp = tuple(c / a0 for c in Bp)
    Bp = trim(Bp)
    _check_range(Ap, f"{field_prefix}.A")
    _check_range(Bp, f"{field_prefix}.B")
    ts = as_fraction(Ts) if Ts is not None else None
    return Plant(A=Ap, B=Bp, d=d, Ts=ts, notes=tuple(notes))


def plant_from_continuous(num: Sequence[object], den: Sequence[object], Ts: object, *,
                          field_prefix: str = "plant") -> Plant:
    """Plant from num(s)/den(s) (descending powers of s) by zero-order hold at Ts."""
    ts = as_fraction(Ts)
    if ts <= 0:
        raise SpecError(f"{field_prefix}.Ts", f"Ts={fmt_g(ts)} must be > 0 (sampling period)")
    nump = [as_fraction(c) for c in num]
    denp = [as_fraction(c) for c in den]
    while nump and nump[0] == 0:
        nump.pop(0)
    while denp and denp[0] == 0:
        denp.pop(0)
    if not nump:
        raise SpecError(f"{field_prefix}.continuous.num", "num is zero: the plant has no input path")
    if len(denp) < 2:
        raise SpecError(f"{field_prefix}.continuous.den",
                        f"den=[{', '.join(fmt_g(c) for c in denp)}] has order < 1: the paper needs n >= 1")
    if len(nump) >= len(denp):
        raise SpecError(f"{field_prefix}.continuous.num",
                        f"deg num={len(nump) - 1} >= deg den={len(denp) - 1}: the plant must be "
                        "strictly proper so that its ZOH equivalent has a delay d >= 1")
    if len(denp) - 1 > MAX_CONTINUOUS_ORDER:
        raise SpecError(f"{field_prefix}.continuous.den", f"a continuous plant of order "
                        f"{len(denp) - 1}: at most {MAX_CONTINUOUS_ORDER} are accepted "
                        "(slidecert.limits.MAX_CONTINUOUS_ORDER: its high-precision ZOH takes "
                        "minutes beyond); give a discrete model A, B, d")
    try:
        check_pole_ts(denp, ts)
        tf = zoh(nump, denp, ts)
    except ZohRefused as exc:
        if exc.about == "Ts":
            raise SpecError("plant.Ts", str(exc)) from None
        raise SpecError(f"{field_prefix}.continuous.den", str(exc)) from None
    except ValueError as exc:  # too stiff for Ts, or ill-conditioned beyond MAX_DPS digits
        raise SpecError(f"{field_prefix}.continuous.den", str(exc)) from None
    _check_range(tf.A, f"{field_prefix}.continuous.den", "the ZOH model's A")
    _check_range(tf.B, f"{field_prefix}.continuous.num", "the ZOH model's B")
    return Plant(A=tf.A, B=tf.B, d=tf.d, Ts=ts, continuous_num=tuple(nump),
                 continuous_den=tuple(denp), coefficient_error=ZOH_ERROR,
                 notes=(f"ZOH of the continuous plant at Ts={fmt_g(ts)} s (high-precision "
                        "evaluation, relative error <= 1e-45)",))


def plant_from_transfer_function(tf: object, Ts: object | None = None) -> Plant:
    """Plant from a ``control.TransferFunction``: continuous (with ``Ts``) or discrete.

    The coefficients are taken exactly (floats as stored) and the nominal plant's
    assumptions are checked (:func:`check_nominal`): a non-minimum-phase model is refused
    here, naming ``plant.B`` and the zero outside the unit circle, not later through σ_p.
    :func:`slidecert.plant_from_control` also takes a ``control.StateSpace`` and runs every
    check of the spec reader (its limits included).

    Parameters
    ----------
    tf : control.TransferFunction
        SISO; continuous (zero-order hold at ``Ts``) or discrete (``dt`` or ``True``).
    Ts : number, optional
        Sampling period: required for a continuous system.

    Returns
    -------
    Plant
        The nominal model (1), its assumptions checked.
    """
    import control

    if not isinstance(tf, control.TransferFunction):
        raise SpecError("plant", f"expected a control.TransferFunction, got {type(tf).__name__}")
    if tf.ninputs != 1 or tf.noutputs != 1:
        raise SpecError("plant", "the paper's plant is SISO")
    num = [float(c) for c in np.atleast_1d(tf.num[0][0])]
    den = [float(c) for c in np.atleast_1d(tf.den[0][0])]
    if tf.isctime():
        if Ts is None:
            raise SpecError("plant.Ts", "a continuous transfer function needs Ts for the ZOH")
        plant = plant_from_continuous(num, den, Ts)
    else:  # discrete: num(z)/den(z), descending powers of z
        while num and num[0] == 0:
            num.pop(0)
        d = len(den) - len(num)
        dt = tf.dt if tf.dt not in (None, True) else None
        plant = plant_from_discrete(den, num, d, Ts=Ts if Ts is not None else dt)
    check_nominal(plant, "plant")  # (24) cancels B: a zero outside is refused here
    return plant


COEFFICIENT_LIMIT = Fraction(10**300)
"""Largest coefficient magnitude of a model: beyond it, the double-precision views
(A_float, simulation) would overflow."""


def _check_range(p: Poly, field: str, what: str = "") -> None:
    for i, c in enumerate(p):
        if abs(c) > COEFFICIENT_LIMIT:
            name = what or field.rsplit(".", 1)[-1]
            raise SpecError(field, f"{name}[{i}]={fmt_g(c)} exceeds 1e300 in magnitude: the "
                            "model leaves the double-precision range (rescale the units)")


def check_nominal(plant: Plant, field_prefix: str = "plant") -> None:
    """Refuse a nominal model that breaks an assumption of the paper (SpecError).

    Checks: b0 != 0, d >= 1, A1 (A and B coprime, decided exactly by Euclid's
    algorithm over the rationals; a warning when a zero of B lies within
    ``COPRIME_WARN_DISTANCE`` of a pole), and B minimum phase (decided exactly by the
    Jury test): the perfect-tracking law (24) cancels B.
    """
    if plant.d < 1:
        raise SpecError(f"{field_prefix}.d", f"d={plant.d} < 1: the model (1) has d >= 1")
    if not plant.B or plant.B[0] == 0:
        raise SpecError(f"{field_prefix}.B", "b0 = 0: the paper assumes b0 != 0 (model (1))")
    gain = max(abs(c) for c in plant.B)
    if gain < Fraction(B_FLOOR):
        where = (f"{field_prefix}.continuous.num" if plant.continuous_num is not None
                 else f"{field_prefix}.B")
        raise SpecError(where, f"max |b_i| = {fmt_g(gain)} of the discrete model (A monic) is "
                        f"below {B_FLOOR:g} (slidecert.limits.B_FLOOR): K_p of A/(D1 B) grows "
                        "like 1/|b_0| and leaves double precision; rescale the units of u or y")
    if len(plant.B) > 1:
        g = poly_gcd(plant.A, plant.B)
        if len(g) > 1:
            common = roots_z(g)
            raise SpecError(f"{field_prefix}.B",
                            f"A and B share the root(s) z={_fmt_roots(common)}: "
                            "assumption A1 (A and B coprime) is broken")
        poles, zeros = plant.poles(), plant.zeros()
        if poles.size and zeros.size:
            dist = float(np.min(np.abs(poles[:, None] - zeros[None, :])))
            if dist < COPRIME_WARN_DISTANCE:
                warnings.warn(f"{field_prefix}: a zero of B lies {dist:.2e} from a pole; A1 holds "
                              "exactly but the cancellation is numerically fragile",
                              SlidecertWarning, stacklevel=2)
        if not schur_stable(plant.B):
            z = plant.zeros()
            bad = z[np.abs(z) >= 1 - 1e-12]
            _sampling_zero(plant, bad if bad.size else z, field_prefix)
            raise SpecError(f"{field_prefix}.B",
                            f"B has a zero at z={_fmt_roots(bad if bad.size else z)} on or outside "
                            "the unit circle: (24) cancels it (the paper assumes a minimum-phase plant)")


def _sampling_zero(plant: Plant, bad: np.ndarray, field_prefix: str) -> None:
    """Refuse a continuous plant whose ZOH model is non-minimum-phase only through the
    sampling zeros of the ZOH: the user wrote num/den, not B.

    A continuous plant of relative degree r has r - 1 sampling zeros; as Ts -> 0 they
    tend to the roots of the Euler-Frobenius polynomial, and for r >= 3 one of them lies
    outside the unit circle (-3.73 for r = 3).  The continuous zeros map to e^(z Ts), so
    when num has no zero in Re s >= 0 the zero outside is a sampling zero.
    """
    if plant.continuous_num is None or plant.continuous_den is None or plant.Ts is None:
        return
    r = (len(plant.continuous_den) - 1) - (len(plant.continuous_num) - 1)
    cz = np.roots([float(c) for c in plant.continuous_num]) if len(plant.continuous_num) > 1 \
        else np.array([])
    if r < 3 or (cz.size and np.any(cz.real >= 0)):
        return
    raise SpecError(f"{field_prefix}.continuous",
                    f"the ZOH model at Ts={fmt_g(plant.Ts)} s has a zero at z={_fmt_roots(bad)} "
                    f"outside the unit circle: a sampling zero of the ZOH (relative degree "
                    f"r={r} of num/den gives r-1={r - 1} sampling zeros; for r >= 3 one of them "
                    "lies outside, near -3.73 for r=3, as Ts -> 0); (24) cancels B, and the "
                    "paper assumes a minimum-phase model: use a nominal model of relative "
                    "degree <= 2 (e.g. drop a fast pole) or a longer Ts")


def _fmt_roots(r: np.ndarray) -> str:
    out = []
    for z in r:
        out.append(f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z.real:.6g}{z.imag:+.6g}j")
    return ", ".join(out)
