"""The statuses inside frozen results, as Enums whose values are the strings of the JSON.

``slidecert.jsonout.to_data`` renders an Enum as its value, so the JSON documents read as
before; in the code a status is a type, not a string compared by spelling (STYLE.md:
"statuses are Enums, not strings").
"""

from __future__ import annotations

import enum

__all__ = ["BoundMethod", "LmiStatus", "MuSource", "Origin", "ReachingMode", "SetKind", "SetMethod"]


class LmiStatus(enum.Enum):
    """Status of the vertex LMIs of one box (``BoxLmi``) or its reaching certificate
    (``ReachingResult``): the solver's status, the exact re-check's, or why no SDP was posed.

    Only ``OPTIMAL`` after the exact re-check is a certificate; ``OPTIMAL_INACCURATE`` and
    ``USER_LIMIT`` are not results (STYLE.md, cvxpy issues 595, 2506).
    """

    # cvxpy's statuses (cvxpy.settings), with cvxpy's spelling
    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    INFEASIBLE_INACCURATE = "infeasible_inaccurate"
    UNBOUNDED = "unbounded"
    UNBOUNDED_INACCURATE = "unbounded_inaccurate"
    INFEASIBLE_OR_UNBOUNDED = "infeasible_or_unbounded"
    USER_LIMIT = "user_limit"
    SOLVER_ERROR = "solver_error"
    # the float solution did not survive the rational re-check
    RECHECK_FAILED = "exact re-check failed"
    # refused before an SDP is posed
    UNSTABLE_VERTEX = "a vertex loop has spectral radius >= 1"
    NO_LEFT_EIGENVECTOR = "no left eigenvector at 1"
    NOT_EIGENVECTOR = "x_1 is not an eigenvector of the outside loop"
    OFFSET_UNSEEN = "D_1(1) = 0: s does not see the offset"
    NO_PULL = "K sgn s does not pull the offset back (c_b sgn D_1(1) <= 0)"
    UNSTABLE_OUTSIDE = "the outside loop (minus the offset) has spectral radius >= 1"
    COUPLING = "the coupling g^T ρ can outweigh the pull K c_b"
    DISTURBANCE_SUM = ("the running sum of C_t w is not bounded (W > 0, an integrator): "
                       "the reaching certificate does not apply")
    # stopped by the wall-time budget (analysis/lmi/budget.py)
    TIME_LIMIT = "time limit"

    @classmethod
    def of_solver(cls, status: object) -> LmiStatus:
        """cvxpy's ``Problem.status`` (a string) as an LmiStatus; an unknown one is an error
        of the solver (it is never a result)."""
        try:
            return cls(str(status))
        except ValueError:
            return cls.SOLVER_ERROR


class ReachingMode(enum.Enum):
    """Which variant of the reaching certificate a box used."""

    INTEGRATOR = "integrator"  # x_1 split off (A_t(1) = 0 for every member)
    STABLE = "stable"  # A_o Schur, the whole state


class SetKind(enum.Enum):
    """What a plant set of the LMI certificate is."""

    PLANT = "plant"  # an explicit true plant
    FAMILY = "family"  # an interval family of continuous coefficients


class SetMethod(enum.Enum):
    """Which certificate proved a box of the LMI method."""

    ELLIPSOID = "ellipsoid"  # the invariant ellipsoid of the whole loop (lmi/box.py)
    REACHING = "reaching"  # (28)'s reaching certificate (lmi/reaching.py)
    DRIVE = "drive"  # the known-drive bound (lmi/drive.py): centre loop + small gain


class BoundMethod(enum.Enum):
    """Which bound |h(k)| <= K_p σ_p^k of a filter of Proposition 3 a frontier point chose."""

    LMI = "lmi"  # the LMI tail (search/lmi_exponential.py)
    EXPONENTIAL = "exponential"  # the exact modal bound (chain/exponential.py)
    NONE = "none"  # neither certified


class Origin(enum.Enum):
    """Where a boundary-layer design (K, Φ) comes from."""

    SEARCH = "search"  # chosen by ``slidecert search``
    SPEC = "spec"  # the user's, from the spec's [design]


class MuSource(enum.Enum):
    """Where the μ of assumption A2 used by a chain certificate or a search comes from."""

    SPEC = "spec"
    HALF_MU0 = "half of mu0 (uncertainty.mu not given)"
    HALF_BEST_MU0 = "half of the best mu0 (uncertainty.mu not given)"
