"""The limits of slidecert, stated in one place and checked before the expensive work.

Every limit below is enforced up front: an input beyond it is refused with a
:class:`~slidecert.errors.SpecError` naming the field (or option) and the limit, before
any exact arithmetic, high-precision ZOH or simulation starts.  This module imports
nothing heavy, so the CLI and the spec reader may use it freely.

==========================  ==============================  =================================
limit                       value                           why
==========================  ==============================  =================================
``SPEC_FILE_BYTES``         1 MB                            the spec is read with this cap
``NESTING_DEPTH``           16 arrays/tables                the deepest a valid spec needs is 6
``NUMBER_DIGITS``           100 significant digits          exact rationals stay small
``NUMBER_EXPONENT``         10^-300 .. 10^300               checked on the literal (1e999999999)
``MAX_ORDER``               40 (discrete A, B)              exact arithmetic on the model
``MAX_CONTINUOUS_ORDER``    12 (continuous den)             the high-precision ZOH (see below)
``MAX_DELAY``               64 steps                        the Diophantine equation (6)
``B_FLOOR``                 max |b_i| >= 10^-100            K_p ~ 1/|b_0| stays a double
``ZOH_TIME``                20 s per continuous model       the ZOH's precision schedule
``MIN_POLE_TS``             |p| Ts >= 10^-13, fastest pole  poles told apart from z = 1
``REFERENCE_STEPS``         10^7 steps                      one run's length
``REFERENCE_FILE_BYTES``    100 MB                          a ``samples`` file (10^7 float64 in .npy)
``REFERENCE_PEAK``          max |y_m| <= 10^15 (its unit)   y_m and u° stay double-precision
``REFERENCE_SINES``         100 sines                       a ``multisine``'s components
``MEMORY_BYTES``            1 GiB                           estimated before a simulation
``TRACE_BYTES_PER_STEP``    160 bytes per step and run      the recorded signals of a run
``SEARCH_BYTES_PER_STEP``   400 bytes per step and plant    the search's coverage runs
``EXACT_IMPULSE_BITS``      2^16 bits                       the exact K_p horizon (Prop. 3)
==========================  ==============================  =================================

``--time-limit SECONDS`` bounds the wall time of ``search`` (default
``SEARCH_TIME_LIMIT``) and ``simulate --monte-carlo`` (default ``MONTE_CARLO_TIME_LIMIT``).
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from slidecert.errors import SlidecertError, SpecError

__all__ = ["B_FLOOR", "EXACT_IMPULSE_BITS", "MAX_CONTINUOUS_ORDER", "MAX_DELAY", "MAX_ORDER",
           "MEMORY_BYTES", "MIN_POLE_TS", "MONTE_CARLO_TIME_LIMIT", "NESTING_DEPTH",
           "NUMBER_DIGITS", "NUMBER_EXPONENT", "REFERENCE_FILE_BYTES", "REFERENCE_PEAK",
           "REFERENCE_SINES", "REFERENCE_STEPS", "SEARCH_BYTES_PER_STEP",
           "SEARCH_TIME_LIMIT", "SPEC_FILE_BYTES", "TRACE_BYTES_PER_STEP",
           "ZOH_TIME", "Deadline", "TimeLimitReached", "check_memory", "check_nesting",
           "check_time_limit", "fmt_bytes", "parse_time_limit"]

SPEC_FILE_BYTES = 1_000_000
"""Largest spec file read (bytes); ``/dev/zero`` is refused after reading this much."""
NESTING_DEPTH = 16
"""Deepest nesting of arrays and tables in a spec (a valid spec needs 6: families[0].continuous.den[0][1])."""
NUMBER_DIGITS = 100
"""Most significant digits of a number literal (exact rationals stay affordable)."""
NUMBER_EXPONENT = 300
"""Decimal exponent range of a nonzero number: 10^-300 <= |x| <= 10^300."""
MAX_ORDER = 40
"""Largest order of a discrete model (length of A and B minus one)."""
MAX_CONTINUOUS_ORDER = 12
"""Largest order of a continuous model: its high-precision ZOH (60-600 digits, O(n^4)
per precision) takes about 3 s at order 10 and over a minute at order 20."""
MAX_DELAY = 64
"""Largest delay d of a discrete model (steps)."""
B_FLOOR = 10**-100
"""Smallest max |b_i| of a nominal model (A monic): the bounds of Proposition 3 grow like
1/|b_0| and their squares must stay inside double precision."""
ZOH_TIME = 20.0
"""Wall time (s) one high-precision ZOH may take before it is refused."""
MIN_POLE_TS = 10**-13
"""Smallest |p| Ts of the plant's fastest nonzero pole: below it every discrete pole
e^(p Ts) lies within 1e-13 of z = 1, which double precision (the simulation, the float
choice of sigma_p) resolves to three digits at most; far below (Ts = 1e-200) even the
ZOH's 60 digits cannot tell the plant from a chain of integrators."""
REFERENCE_STEPS = 10**7
"""Longest reference (points_per_rev x revolutions, or ``steps``)."""
REFERENCE_FILE_BYTES = 100_000_000
"""Largest ``reference.file`` read (bytes): a .npy of 10^7 float64 is 80 MB."""
REFERENCE_PEAK = 10**15
"""Largest max |y_m(k)| of a reference, in its unit (the ellipse's semi-axes range allows
~10^12 um): y_m, u° and the LMI data stay well inside double precision."""
REFERENCE_SINES = 100
"""Most components of a ``multisine`` reference."""
MEMORY_BYTES = 2**30
"""Memory a simulation or search may plan to hold (estimated before allocating)."""
TRACE_BYTES_PER_STEP = 160
"""Bytes one recorded run holds per step: 6 recorded signals in the kernel and 9
read-only arrays of the Trace (8 bytes each), with room for the cross-check's temporaries."""
SEARCH_BYTES_PER_STEP = 400
"""Bytes the search holds per step and true plant (the run, eta along it, the coverage
LP's basis); 210 measured on the example at 250,000 steps."""
MONTE_CARLO_BYTES_PER_MEMBER_VALUE = 16
"""Bytes per stored value of a Monte-Carlo member (the draw and its ZOH temporaries)."""
EXACT_IMPULSE_BITS = 2**16
"""Largest bit length of the exact integers of h(k) in the K_p horizon of Proposition 3:
the horizon stops doubling there and K_p is the sound max(M_N, T_N) (not minimal)."""
SEARCH_TIME_LIMIT = 600.0
"""Default ``--time-limit`` (s) of ``search``."""
MONTE_CARLO_TIME_LIMIT = 600.0
"""Default ``--time-limit`` (s) of ``simulate --monte-carlo``."""


class TimeLimitReached(SlidecertError):
    """A command ran out of its ``--time-limit``: nothing is decided beyond ``done``."""

    def __init__(self, option: str, limit: float, done: str) -> None:
        self.limit = limit
        self.done = done
        super().__init__(f"time limit: {option} {limit:g} s reached; {done}")


@dataclass(frozen=True, slots=True, kw_only=True)
class Deadline:
    """A wall-time budget of ``seconds`` (None: none) that runs out at ``at``
    (``time.monotonic()``, system-wide on Linux, so a forked worker reads the same clock).

    The LMI branch and bound asks :meth:`remaining` / :meth:`expired` and stops itself;
    ``search`` and the Monte-Carlo sweep call :meth:`check`, which raises
    :class:`TimeLimitReached`."""

    seconds: float | None
    at: float
    option: str = "--time-limit"

    @classmethod
    def after(cls, seconds: float | None, option: str = "--time-limit") -> Deadline:
        return cls(seconds=seconds, option=option,
                   at=math.inf if seconds is None else time.monotonic() + seconds)

    def remaining(self) -> float:
        return self.at - time.monotonic()

    def expired(self) -> bool:
        return self.remaining() <= 0

    def check(self, done: str) -> None:
        if self.expired():
            assert self.seconds is not None
            raise TimeLimitReached(self.option, self.seconds, done)


def check_time_limit(value: object, field: str = "time_limit") -> float:
    """A wall-time budget in seconds, a finite real > 0; else a SpecError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SpecError(field, f"{field}={value!r} is not a number of seconds")
    seconds = float(value)
    if not math.isfinite(seconds) or seconds <= 0:
        raise SpecError(field, f"{field}={value!r} must be a finite number of seconds > 0 "
                        "(a wall-time budget)")
    return seconds


def parse_time_limit(text: str) -> float:
    """argparse ``type`` of ``--time-limit``: :func:`check_time_limit` of the number."""
    import argparse

    try:
        return check_time_limit(float(text), "--time-limit")
    except ValueError as exc:  # float() of a non-number, or the SpecError (a ValueError)
        message = exc.message if isinstance(exc, SpecError) else f"{text!r} is not a number of seconds"
        raise argparse.ArgumentTypeError(message) from None


def fmt_bytes(n: float) -> str:
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def check_memory(field: str, need: float, what: str, way_out: str) -> None:
    """Refuse (SpecError on ``field``) a plan that needs more than ``MEMORY_BYTES``."""
    if need > MEMORY_BYTES:
        raise SpecError(field, f"{what} need about {fmt_bytes(need)}, over the memory limit "
                        f"{fmt_bytes(MEMORY_BYTES)} (slidecert.limits.MEMORY_BYTES); {way_out}")


def check_nesting(data: Mapping[str, Any]) -> None:
    """Refuse arrays or tables nested deeper than ``NESTING_DEPTH`` (iteratively)."""
    stack: list[tuple[Any, str, int]] = [(data, "", 0)]
    while stack:
        value, path, depth = stack.pop()
        if depth > NESTING_DEPTH:
            raise SpecError(path, f"arrays/tables nested {depth} deep: at most {NESTING_DEPTH} "
                            "levels are accepted (slidecert.limits.NESTING_DEPTH)")
        if isinstance(value, Mapping):
            stack.extend((v, f"{path}.{k}" if path else str(k), depth + 1) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, f"{path}[{i}]", depth + 1) for i, v in enumerate(value))
