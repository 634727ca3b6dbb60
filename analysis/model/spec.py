"""The spec's data types: the nominal plant, design, uncertainty, reference, true plants.

A :class:`Spec` is what ``slidecert.load`` returns; it lives here, below every analysis,
so the chain, the LMI certificate, the search and the simulator take a typed ``Spec``.
The TOML reader and its validation are :mod:`slidecert.spec` (above ``analysis``), which
re-exports these types (``slidecert.spec.Spec`` is this class).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

from slidecert.analysis.model.design import Design, Uncertainty
from slidecert.analysis.model.design_space import DesignSpace
from slidecert.analysis.model.expression import Expr
from slidecert.analysis.model.parameters import (
    Parameter,
    box_is_image,
    coefficient_box,
    nominal_values,
)
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import AnyReference, Reference

__all__ = ["DiscreteFamily", "Disturbance", "Family", "PlantFamily", "SimulationSettings", "Spec",
           "TruePlant",
           "family_assumption", "register_builders"]

_BUILDERS: dict[str, Callable[..., Any]] = {}
"""The reader's validated constructors, registered by :mod:`slidecert.spec` when it is
imported (it lies a layer above this module, and ``import slidecert`` imports it), so that
``Spec.build`` and ``Spec.from_dict`` share the TOML reader's validation."""


def register_builders(*, build: Callable[..., Any], from_dict: Callable[..., Any]) -> None:
    """Install the validated constructors behind :meth:`Spec.build` and :meth:`Spec.from_dict`."""
    _BUILDERS.update(build=build, from_dict=from_dict)


@dataclass(frozen=True, slots=True, kw_only=True)
class TruePlant:
    """A true plant for simulation and cross-checks (the nominal one if no model given)."""

    name: str
    plant: Plant
    is_nominal: bool = False
    expect_diverge: bool = False  # a divergence is expected: simulate does not exit 1 for it

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "plant", "is_nominal", "expect_diverge")


@dataclass(frozen=True, slots=True, kw_only=True)
class Family:
    """Continuous plants whose coefficients lie in intervals (lo, hi) (lo == hi: fixed).

    ``num`` and ``den`` are the coefficient box (descending powers of s): what the
    certificate, the ZOH enclosure and the margin take.  A family written with named
    parameters (``[[parameters]]``) also has ``parameters`` and the coefficients'
    expressions ``num_expr`` / ``den_expr`` (:mod:`.expression`); its members are the
    plants at the points of the parameters' box, and ``num`` / ``den`` are then the
    interval enclosures of the expressions over that box (:meth:`of_parameters`), which
    hold every member's coefficients.  Without parameters the two expression tuples are
    empty and every point of the box is a member."""

    name: str
    samples: int
    num: tuple[tuple[Fraction, Fraction], ...]
    den: tuple[tuple[Fraction, Fraction], ...]
    expect_diverge: bool = False  # diverged Monte-Carlo members do not make simulate exit 1
    parameters: tuple[Parameter, ...] = ()
    num_expr: tuple[Expr, ...] = ()
    den_expr: tuple[Expr, ...] = ()
    lag: str | None = None  # the parameter of the unmodelled lag (tau s + 1) den carries

    @classmethod
    def of_parameters(cls, *, name: str, samples: int, parameters: tuple[Parameter, ...],
                      num_expr: tuple[Expr, ...], den_expr: tuple[Expr, ...],
                      expect_diverge: bool = False, lag: str | None = None) -> Family:
        """The family of the expressions over the parameters' box, its coefficient box
        their interval enclosure (:func:`.parameters.coefficient_box`)."""
        return cls(name=name, samples=samples, num=coefficient_box(num_expr, parameters),
                   den=coefficient_box(den_expr, parameters), expect_diverge=expect_diverge,
                   parameters=parameters, num_expr=num_expr, den_expr=den_expr, lag=lag)

    @property
    def box_is_members(self) -> bool:
        """Whether every point of the coefficient box is a member (always without
        parameters; with them, when each free parameter occurs once in all the
        coefficients: :func:`.parameters.box_is_image`)."""
        return not self.parameters or box_is_image(self.num_expr + self.den_expr,
                                                   self.parameters)

    def centre(self) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        """The point the family's uncertainty is scaled about (:meth:`scaled`): the box's
        centre; for a family written with named parameters, the coefficients at their
        nominals."""
        if self.parameters:
            values = nominal_values(self.parameters)
            return (tuple(e.evaluate(values) for e in self.num_expr),
                    tuple(e.evaluate(values) for e in self.den_expr))
        return (tuple((lo + hi) / 2 for lo, hi in self.num),
                tuple((lo + hi) / 2 for lo, hi in self.den))

    def scaled(self, r: Fraction) -> Family:
        """The family with its uncertainty scaled by ``r >= 0`` about :meth:`centre`: each
        interval [lo, hi] with centre c becomes [c - r (c - lo), c + r (hi - c)] (r = 1: the
        family itself, r = 0: the centre alone).  For a family written with parameters the
        parameters' intervals are scaled about their nominals and the box is recomputed.
        The result is not validated: a caller (the margin's bisection) checks that its
        members keep the family's assumptions (:func:`family_assumption`)."""
        r = Fraction(r)
        if r < 0:
            raise ValueError(f"scaling r={r} must be >= 0")
        if self.parameters:
            params = tuple(p.scaled(r) for p in self.parameters)
            return replace(self, parameters=params,
                           num=coefficient_box(self.num_expr, params),
                           den=coefficient_box(self.den_expr, params))
        cn, cd = self.centre()

        def scale(box: tuple[tuple[Fraction, Fraction], ...], c: tuple[Fraction, ...]
                  ) -> tuple[tuple[Fraction, Fraction], ...]:
            return tuple((ci - r * (ci - lo), ci + r * (hi - ci))
                         for (lo, hi), ci in zip(box, c, strict=True))

        return replace(self, num=scale(self.num, cn), den=scale(self.den, cd))

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        if self.parameters:
            return short_repr(self, "name", "samples", "parameters", "num_expr", "den_expr",
                              "num", "den", "expect_diverge")
        return short_repr(self, "name", "samples", "num", "den", "expect_diverge")


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteFamily:
    """Discrete plants z^-d B(z^-1)/A(z^-1) of (1) whose coefficients lie in intervals
    (lo, hi) (lo == hi: fixed), ascending powers of z^-1 as in ``[[plants]]``' ``A``, ``B``,
    ``d``; A is monic (``A[0] == (1, 1)``), every member has the delay ``d``.

    A sibling of :class:`Family` with the same ``name``, ``samples``, ``expect_diverge``,
    :meth:`centre` and :meth:`scaled`: the members are the box itself, no ZOH (the
    certificate's θ box is :func:`slidecert.analysis.plant_sets.theta_box.theta_box`).
    """

    name: str
    samples: int
    A: tuple[tuple[Fraction, Fraction], ...]
    B: tuple[tuple[Fraction, Fraction], ...]
    d: int
    expect_diverge: bool = False  # diverged Monte-Carlo members do not make simulate exit 1

    @property
    def n(self) -> int:
        return len(self.A) - 1

    @property
    def m(self) -> int:
        return len(self.B) - 1

    def centre(self) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        """The point the family's uncertainty is scaled about (:meth:`scaled`): the box's
        centre, (A, B) (A[0] = 1 is fixed, so the centre is monic)."""
        return (tuple((lo + hi) / 2 for lo, hi in self.A),
                tuple((lo + hi) / 2 for lo, hi in self.B))

    def scaled(self, r: Fraction) -> DiscreteFamily:
        """The family with its uncertainty scaled by ``r >= 0`` about :meth:`centre`, as
        :meth:`Family.scaled` (fixed coefficients, A[0] = 1 among them, stay fixed).  Not
        validated: the margin's bisection checks :func:`family_assumption`."""
        r = Fraction(r)
        if r < 0:
            raise ValueError(f"scaling r={r} must be >= 0")
        cA, cB = self.centre()
        return replace(self, A=_scaled_intervals(self.A, cA, r), B=_scaled_intervals(self.B, cB, r))

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "samples", "A", "B", "d", "expect_diverge")


def _scaled_intervals(box: tuple[tuple[Fraction, Fraction], ...], c: tuple[Fraction, ...],
                      r: Fraction) -> tuple[tuple[Fraction, Fraction], ...]:
    return tuple((ci - r * (ci - lo), ci + r * (hi - ci))
                 for (lo, hi), ci in zip(box, c, strict=True))


PlantFamily = Family | DiscreteFamily
"""An entry of ``Spec.families``: a box of continuous coefficients (ZOH members) or of the
discrete coefficients of (1)."""


def family_assumption(family: PlantFamily) -> str | None:
    """Why ``family``'s box breaks an assumption the certificate needs, or None.  Continuous:
    den[0]'s interval must not contain 0 (the degree is kept) and some numerator
    coefficient's interval must exclude 0 (an input path).  Discrete: b0's interval must
    exclude 0 (b0 != 0, model (1)) and A stays monic."""
    if isinstance(family, DiscreteFamily):
        lo, hi = family.B[0]
        if lo <= 0 <= hi:
            return (f"B[0] interval [{float(lo):g}, {float(hi):g}] contains 0 (b0 != 0, "
                    "model (1))")
        if family.A[0] != (1, 1):
            return "A[0] is not 1 (A monic, model (1))"
        return None
    lo, hi = family.den[0]
    if lo <= 0 <= hi:
        return f"den[0] interval [{float(lo):g}, {float(hi):g}] contains 0 (the degree drops)"
    if all(lo <= 0 <= hi for lo, hi in family.num):
        return "every numerator interval contains 0 (a member with no input path)"
    return None


@dataclass(frozen=True, slots=True, kw_only=True)
class Disturbance:
    """The spec's ``[disturbance]``: |w(k)| <= W added to the plant input (in the plant
    input's unit) and |n(k)| <= N added to the output the controller measures (in the
    reference unit), at every step k >= 0 of the run (zero before it).  Both 0 (the
    default, and no table): the loop of the paper, bounds exactly as without the table."""

    W: Fraction = Fraction(0)
    N: Fraction = Fraction(0)

    @property
    def active(self) -> bool:
        """Some exogenous input is nonzero."""
        return self.W != 0 or self.N != 0


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationSettings:
    """``[simulation]``: the divergence threshold and the steady window of the statistics
    (``steady_steps`` steps, else ``steady_revs`` revolutions of an ellipse, else the last
    quarter of the run: :attr:`Spec.steady_steps`)."""

    divergence_bound: Fraction = Fraction(10**9)
    steady_revs: int = 2
    steady_steps: int | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Spec:
    """A parsed, validated spec file (or mapping, :meth:`build`, :meth:`from_dict`)."""

    # the validated constructors come first: the fields follow them
    @classmethod
    def build(cls, *, plant: Any, design: Any, uncertainty: Any, reference: Any,
              plants: Any = None, families: Any = None, simulation: Any = None,
              title: str | None = None, notes: str | None = None,
              disturbance: Any = None, parameters: Any = None) -> Spec:
        """A spec validated as the TOML reader validates a file (:func:`slidecert.spec_builder.build`).

        Each section is a mapping in the spec file's format (``plant`` may also be a
        python-control system); a bad value raises the reader's SpecError, with the same
        field and message as the same value in a TOML file.
        """
        spec: Spec = _BUILDERS["build"](plant=plant, design=design, uncertainty=uncertainty,
                                        reference=reference, plants=plants, families=families,
                                        simulation=simulation, title=title, notes=notes,
                                        disturbance=disturbance, parameters=parameters)
        return spec

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Spec:
        """A spec from a mapping in the spec file's format (:func:`slidecert.spec_builder.from_dict`)."""
        spec: Spec = _BUILDERS["from_dict"](data)
        return spec

    title: str
    plant: Plant
    design: Design
    uncertainty: Uncertainty
    reference: AnyReference
    plants: tuple[TruePlant, ...]
    families: tuple[PlantFamily, ...] = ()
    parameters: tuple[Parameter, ...] = ()  # the spec's [[parameters]], as declared
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    eta0: Fraction | None = None
    disturbance: Disturbance = field(default_factory=Disturbance)
    design_space: DesignSpace | None = None  # [design_space] of ``slidecert design`` (None: defaults)
    notes: str = ""
    sha256: str = ""
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def steady_steps(self) -> int:
        """Length of the simulator's steady window (the last steps of the run): the spec's
        ``simulation.steady_steps``; else ``steady_revs`` revolutions of an ellipse; else the
        last quarter of the run (at least one step)."""
        ref, sim = self.reference, self.simulation
        if sim.steady_steps is not None:
            window = sim.steady_steps
        elif isinstance(ref, Reference):
            window = sim.steady_revs * ref.points_per_rev
        else:
            window = max(1, ref.steps // 4)
        return min(ref.steps, window)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "title", "plant", "design", "uncertainty", "reference",
                          ("plants", tuple(tp.name for tp in self.plants)),
                          ("families", tuple(f.name for f in self.families)))

    def _repr_html_(self) -> str:
        """A table of the spec for Jupyter (every name HTML-escaped)."""
        from slidecert.display import spec_html

        return spec_html(self)
