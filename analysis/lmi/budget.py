"""The wall-time budget of ``certify --method lmi``: one deadline on the monotonic clock.

The branch and bound of :mod:`slidecert.analysis.lmi.certificate` checks the deadline
before each box and each level, and the box solvers (:mod:`slidecert.analysis.lmi.box`,
:mod:`slidecert.analysis.lmi.reaching`) check it before each SDP solve and each exact
re-check and hand the time left to Clarabel (its ``time_limit`` setting), so one slow box
overruns the budget by at most one cvxpy canonicalisation and one exact re-check.  Worker
processes still running at the deadline are stopped (the :mod:`slidecert.executor` session).  A box
stopped this way is undecided, never certified; its status is :data:`STATUS`.
"""

from __future__ import annotations

from slidecert.limits import Deadline, check_time_limit
from slidecert.vocabulary.statuses import LmiStatus

__all__ = ["STATUS", "TIME_LIMIT", "Deadline", "check_time_limit", "note"]
# Deadline and check_time_limit are slidecert.limits' (one budget for every command).

TIME_LIMIT = 1200.0
"""Default budget in seconds of ``certify --method lmi`` (the whole spec, one law).  The
example spec takes 51 s (24) and 101 s (28) wall with two workers on a quiet 2-core
machine, and 231 s and 540 s on the same machine shared with five other jobs (load 6-9):
1200 s lets it finish with twice that margin, and still ends a run on a family that
needs far more (a 3rd-order family with 4 free coefficients took 1028 s on a quiet
machine and ended inconclusive) in twenty minutes.  The example's times in the README
(34 s and 81 s on a quiet machine) are those after python-flint."""

STATUS = LmiStatus.TIME_LIMIT
"""Status of a box (and reason of a set) stopped by the budget."""

_MIN_SOLVER_SECONDS = 0.01
"""Time handed to the solver when the deadline is (almost) reached: it stops at once."""


def note(deadline: Deadline) -> str:
    """The note of a set (and of the certificate) the budget stopped."""
    return (f"{STATUS.value} of {deadline.seconds:g} s reached: the branch and bound stopped, "
            "the boxes it had not decided are inconclusive")


def expired(deadline: Deadline | None) -> bool:
    """True when there is a deadline and it has passed."""
    return deadline is not None and deadline.expired()


def solver_options(deadline: Deadline | None) -> dict[str, float]:
    """Clarabel's ``time_limit`` for the time left (no option without a deadline)."""
    if deadline is None:
        return {}
    return {"time_limit": max(deadline.remaining(), _MIN_SOLVER_SECONDS)}
