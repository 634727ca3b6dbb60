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
from slidecert.analysis.model.plant import Plant
from slidecert.analysis.model.reference import Reference

__all__ = ["Family", "SimulationSettings", "Spec", "TruePlant", "family_assumption",
           "register_builders"]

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
    """Continuous plants whose coefficients lie in intervals (lo, hi) (lo == hi: fixed)."""

    name: str
    samples: int
    num: tuple[tuple[Fraction, Fraction], ...]
    den: tuple[tuple[Fraction, Fraction], ...]
    expect_diverge: bool = False  # diverged Monte-Carlo members do not make simulate exit 1

    def centre(self) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        """The point the family's uncertainty is scaled about (:meth:`scaled`): here the
        box's centre; a family written with named parameters uses their nominals."""
        return (tuple((lo + hi) / 2 for lo, hi in self.num),
                tuple((lo + hi) / 2 for lo, hi in self.den))

    def scaled(self, r: Fraction) -> Family:
        """The family with its uncertainty scaled by ``r >= 0`` about :meth:`centre`: each
        interval [lo, hi] with centre c becomes [c - r (c - lo), c + r (hi - c)] (r = 1: the
        family itself, r = 0: the centre alone).  The result is not validated: a caller
        (the margin's bisection) checks that its members keep the family's assumptions
        (:func:`family_assumption`)."""
        r = Fraction(r)
        if r < 0:
            raise ValueError(f"scaling r={r} must be >= 0")
        cn, cd = self.centre()

        def scale(box: tuple[tuple[Fraction, Fraction], ...], c: tuple[Fraction, ...]
                  ) -> tuple[tuple[Fraction, Fraction], ...]:
            return tuple((ci - r * (ci - lo), ci + r * (hi - ci))
                         for (lo, hi), ci in zip(box, c, strict=True))

        return replace(self, num=scale(self.num, cn), den=scale(self.den, cd))

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "name", "samples", "num", "den", "expect_diverge")


def family_assumption(family: Family) -> str | None:
    """Why ``family``'s box breaks an assumption the certificate needs, or None: den[0]'s
    interval must not contain 0 (the degree is kept) and some numerator coefficient's
    interval must exclude 0 (an input path)."""
    lo, hi = family.den[0]
    if lo <= 0 <= hi:
        return f"den[0] interval [{float(lo):g}, {float(hi):g}] contains 0 (the degree drops)"
    if all(lo <= 0 <= hi for lo, hi in family.num):
        return "every numerator interval contains 0 (a member with no input path)"
    return None


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationSettings:
    divergence_bound: Fraction = Fraction(10**9)
    steady_revs: int = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class Spec:
    """A parsed, validated spec file (or mapping, :meth:`build`, :meth:`from_dict`)."""

    # the validated constructors come first: the fields follow them
    @classmethod
    def build(cls, *, plant: Any, design: Any, uncertainty: Any, reference: Any,
              plants: Any = None, families: Any = None, simulation: Any = None,
              title: str | None = None, notes: str | None = None) -> Spec:
        """A spec validated as the TOML reader validates a file (:func:`slidecert.spec_builder.build`).

        Each section is a mapping in the spec file's format (``plant`` may also be a
        python-control system); a bad value raises the reader's SpecError, with the same
        field and message as the same value in a TOML file.
        """
        spec: Spec = _BUILDERS["build"](plant=plant, design=design, uncertainty=uncertainty,
                                        reference=reference, plants=plants, families=families,
                                        simulation=simulation, title=title, notes=notes)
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
    reference: Reference
    plants: tuple[TruePlant, ...]
    families: tuple[Family, ...] = ()
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    eta0: Fraction | None = None
    design_space: DesignSpace | None = None  # [design_space] of ``slidecert design`` (None: defaults)
    notes: str = ""
    sha256: str = ""
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __repr__(self) -> str:
        from slidecert.display import short_repr

        return short_repr(self, "title", "plant", "design", "uncertainty", "reference",
                          ("plants", tuple(tp.name for tp in self.plants)),
                          ("families", tuple(f.name for f in self.families)))

    def _repr_html_(self) -> str:
        """A table of the spec for Jupyter (every name HTML-escaped)."""
        from slidecert.display import spec_html

        return spec_html(self)
