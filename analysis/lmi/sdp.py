"""LMI problems assembled straight into Clarabel: the structure once, the numbers per solve.

An :class:`Sdp` holds decision variables (symmetric matrices, general matrices, scalars),
named numeric parameters, and constraints that are affine in the variables:

* block LMIs ``F(x) ⪰ margin I`` (or ``⪯ -margin I``), each block a sum of terms
  ``c · p · L X R`` (X a variable, L and R constant or parameter matrices, c a float and p
  an optional scalar parameter) and constants; the block at (j, i) of an off-diagonal term
  at (i, j) is its transpose, a diagonal block is symmetrized;
* scalar inequalities ``Σ w_k(x) + c >= 0`` (w a quadratic form c^T Q c of a symmetric
  variable, or a weight times a scalar variable);
* a linear objective of the same terms, minimized.

:meth:`Sdp.solve` fills Clarabel's standard form

.. math::

    \\min_x q^T x \\quad \\text{s.t.} \\quad A x + s = b, \\; s \\in
    \\mathbb{R}_+^{m_0} \\times \\mathcal{S}_+^{n_1} \\times \\dots

with each PSD cone in Clarabel's scaled-svec convention (the upper triangle stacked by
columns, off-diagonal entries times √2), from the parameters' values with numpy; no
modelling layer is involved, so re-solving a box at a new α or with new vertex data costs
the fill (a few ms) and Clarabel's own solve.  Clarabel's statuses map to
:class:`~slidecert.vocabulary.statuses.LmiStatus` as cvxpy maps them.  A deadline gives the
solver the time left (its ``time_limit``), as :func:`slidecert.analysis.lmi.budget.solver_options`.

References
----------
P. J. Goulart, Y. Chen, "Clarabel: An interior-point solver for conic programs with
quadratic objectives", 2024 (the standard form and the PSD triangle cone).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from slidecert.analysis.lmi import budget
from slidecert.analysis.lmi.budget import Deadline
from slidecert.vocabulary.statuses import LmiStatus

__all__ = ["STATUS", "Lmi", "Param", "Sdp", "SdpSolution", "Var"]

STATUS: dict[str, LmiStatus] = {
    "Solved": LmiStatus.OPTIMAL,
    "AlmostSolved": LmiStatus.OPTIMAL_INACCURATE,
    "PrimalInfeasible": LmiStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": LmiStatus.INFEASIBLE_INACCURATE,
    "DualInfeasible": LmiStatus.UNBOUNDED,
    "AlmostDualInfeasible": LmiStatus.UNBOUNDED_INACCURATE,
    "MaxIterations": LmiStatus.USER_LIMIT,
    "MaxTime": LmiStatus.USER_LIMIT,
    "NumericalError": LmiStatus.SOLVER_ERROR,
    "InsufficientProgress": LmiStatus.SOLVER_ERROR,
}
"""Clarabel's ``SolverStatus`` (by name) as an LmiStatus: cvxpy's CLARABEL.STATUS_MAP."""


@dataclass(frozen=True, slots=True)
class Var:
    """A decision variable: ``kind`` "sym" (n×n symmetric, its upper triangle the unknowns),
    "mat" (rows×cols) or "scalar"; ``offset`` is its first column in Clarabel's x."""

    name: str
    kind: str
    rows: int
    cols: int
    offset: int

    @property
    def size(self) -> int:
        """Number of scalar unknowns."""
        if self.kind == "sym":
            return self.rows * (self.rows + 1) // 2
        return self.rows * self.cols


@dataclass(frozen=True, slots=True)
class Param:
    """A named numeric parameter of shape ``shape`` (``()`` for a scalar), set per solve."""

    name: str
    shape: tuple[int, ...]


_CACHE = 16
"""Basis tensors kept per LMI (one per term and value of its matrices)."""

Coef = np.ndarray | Param | None
"""A term's L or R: a constant matrix, a parameter, or None (the identity)."""


def _resolve(c: Coef, values: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if isinstance(c, Param):
        return np.asarray(values[c.name], dtype=float).reshape(c.shape)
    return c


def _scale(scale: float, times: Param | None, values: Mapping[str, np.ndarray]) -> float:
    return scale if times is None else scale * float(values[times.name])


@dataclass(frozen=True, slots=True)
class _Term:
    i: int
    j: int
    var: Var | None  # None: a constant block (then ``left`` is the matrix)
    left: Coef
    right: Coef
    scale: float
    times: Param | None


def _basis_tensor(var: Var, L: np.ndarray | None, R: np.ndarray | None, p: int, q: int) -> np.ndarray:
    """The coefficients of ``L X R`` (p×q) in ``var``'s unknowns: shape (var.size, p, q)."""
    if var.kind == "scalar":
        M = L if L is not None else (R if R is not None else np.ones((1, 1)))
        return np.asarray(M, dtype=float).reshape(1, p, q)
    n, m = var.rows, var.cols
    Lm = np.eye(n) if L is None else np.asarray(L, dtype=float).reshape(p, n)
    Rm = np.eye(m) if R is None else np.asarray(R, dtype=float).reshape(m, q)
    C = np.einsum("ik,lj->klij", Lm, Rm)  # C[k, l] = L e_k e_l^T R
    if var.kind == "mat":
        return C.reshape(n * m, p, q)
    iu, ju = np.triu_indices(n)
    out = C[iu, ju] + C[ju, iu]
    out[iu == ju] /= 2
    return out


@dataclass(slots=True)
class Lmi:
    """One block LMI of an :class:`Sdp` (build it with :meth:`Sdp.lmi`, fill it with
    :meth:`add` and :meth:`const`).  ``sense`` ">>" means F ⪰ margin I, "<<" F ⪯ -margin I."""

    sizes: tuple[int, ...]
    sense: str
    margin: float | Param
    terms: list[_Term] = field(default_factory=list)
    _cache: dict[tuple, np.ndarray] = field(default_factory=dict, repr=False)  # type: ignore[type-arg]

    @property
    def order(self) -> int:
        return sum(self.sizes)

    def _check_block(self, i: int, j: int) -> None:
        if not (0 <= i < len(self.sizes) and 0 <= j < len(self.sizes)):
            raise IndexError(f"block ({i}, {j}) outside {len(self.sizes)}x{len(self.sizes)} blocks")

    def add(self, i: int, j: int, var: Var, *, left: Coef = None, right: Coef = None,
            scale: float = 1.0, times: Param | None = None) -> Lmi:
        """Add ``scale · times · left @ var @ right`` to block (i, j) (and its transpose to
        (j, i)); for a scalar variable, ``left`` is the block's matrix."""
        self._check_block(i, j)
        self.terms.append(_Term(i, j, var, left, right, scale, times))
        return self

    def const(self, i: int, j: int, M: np.ndarray | Param, *, scale: float = 1.0,
              times: Param | None = None) -> Lmi:
        """Add the constant ``scale · times · M`` to block (i, j) (and its transpose to (j, i))."""
        self._check_block(i, j)
        self.terms.append(_Term(i, j, None, M, None, scale, times))
        return self

    def _basis(self, k: int, t: _Term, values: Mapping[str, np.ndarray], p: int, q: int) -> np.ndarray:
        """:func:`_basis_tensor` of term ``k``, kept while its L and R keep their values (a
        re-solve at a new α refills only the scales); at most :data:`_CACHE` entries."""
        assert t.var is not None
        key = (k, *(values[c.name].tobytes() for c in (t.left, t.right) if isinstance(c, Param)))
        hit = self._cache.get(key)
        if hit is None:
            if len(self._cache) >= _CACHE:
                self._cache.clear()
            hit = _basis_tensor(t.var, _resolve(t.left, values), _resolve(t.right, values), p, q)
            self._cache[key] = hit
        return hit

    def _fill(self, nvar: int, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """F as a tensor (1 + nvar, order, order): the constant, then one matrix per unknown."""
        m = self.order
        starts = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        F = np.zeros((1 + nvar, m, m))
        for k, t in enumerate(self.terms):
            p, q = self.sizes[t.i], self.sizes[t.j]
            c = _scale(t.scale, t.times, values)
            if c == 0:
                continue
            r0, c0 = starts[t.i], starts[t.j]
            if t.var is None:
                M = _resolve(t.left, values)
                block = c * np.asarray(M, dtype=float).reshape(1, p, q)
                cols = slice(0, 1)
            else:
                block = c * self._basis(k, t, values, p, q)
                cols = slice(1 + t.var.offset, 1 + t.var.offset + t.var.size)
            if t.i == t.j:
                F[cols, r0:r0 + p, c0:c0 + q] += (block + block.transpose(0, 2, 1)) / 2
            else:
                F[cols, r0:r0 + p, c0:c0 + q] += block
                F[cols, c0:c0 + q, r0:r0 + p] += block.transpose(0, 2, 1)
        sign = 1.0 if self.sense == ">>" else -1.0
        F *= sign
        margin = (float(values[self.margin.name]) if isinstance(self.margin, Param)
                  else float(self.margin))
        F[0] -= margin * np.eye(m)
        return F


@dataclass(frozen=True, slots=True)
class _LinTerm:
    var: Var
    weight: Coef | float  # sym: vector c (c^T Q c); scalar: a float or a scalar parameter
    scale: float
    times: Param | None


@dataclass(slots=True)
class _Linear:
    terms: list[_LinTerm]
    const: float
    const_times: list[tuple[float, Param]]


@dataclass(frozen=True, slots=True, kw_only=True)
class SdpSolution:
    """One solve: the status (an :class:`LmiStatus`), the variables' values (None unless the
    solver returned a point), the objective, Clarabel's iterations and solve time."""

    status: LmiStatus
    values: Mapping[str, np.ndarray] | None
    objective: float | None
    iterations: int
    solve_time: float

    def __getitem__(self, name: str) -> np.ndarray:
        if self.values is None:
            raise KeyError(f"{name}: the solve returned no point (status {self.status.value})")
        return self.values[name]


class Sdp:
    """An LMI problem: variables, parameters, LMIs, scalar inequalities, a linear objective.

    Build the structure once (:meth:`symmetric`, :meth:`matrix`, :meth:`scalar`,
    :meth:`parameter`, :meth:`lmi`, :meth:`nonneg`, :meth:`minimize`), then call
    :meth:`solve` with the parameters' values as often as needed.
    """

    def __init__(self) -> None:
        self.vars: dict[str, Var] = {}
        self.params: dict[str, Param] = {}
        self.lmis: list[Lmi] = []
        self.linears: list[_Linear] = []
        self.objective: list[_LinTerm] = []
        self._nvar = 0

    # -- structure --------------------------------------------------------------------------
    def _var(self, name: str, kind: str, rows: int, cols: int) -> Var:
        if name in self.vars:
            raise ValueError(f"variable {name!r} defined twice")
        v = Var(name, kind, rows, cols, self._nvar)
        self.vars[name] = v
        self._nvar += v.size
        return v

    def symmetric(self, name: str, n: int) -> Var:
        """An n×n symmetric matrix variable."""
        return self._var(name, "sym", n, n)

    def matrix(self, name: str, rows: int, cols: int) -> Var:
        """A rows×cols matrix variable."""
        return self._var(name, "mat", rows, cols)

    def scalar(self, name: str) -> Var:
        """A scalar variable."""
        return self._var(name, "scalar", 1, 1)

    def parameter(self, name: str, shape: tuple[int, ...] = ()) -> Param:
        """A numeric parameter, given a value at every :meth:`solve`."""
        if name in self.params:
            raise ValueError(f"parameter {name!r} defined twice")
        p = Param(name, tuple(shape))
        self.params[name] = p
        return p

    def lmi(self, sizes: Sequence[int], sense: str = ">>", margin: float | Param = 0.0) -> Lmi:
        """A new block LMI with blocks of ``sizes``: F ⪰ margin I (">>") or F ⪯ -margin I ("<<")."""
        if sense not in (">>", "<<"):
            raise ValueError(f"sense={sense!r} is not '>>' or '<<'")
        L = Lmi(tuple(int(s) for s in sizes), sense, margin)
        self.lmis.append(L)
        return L

    def _lin_terms(self, terms: Sequence[tuple]) -> list[_LinTerm]:  # type: ignore[type-arg]
        out = []
        for t in terms:
            var, weight, *rest = t
            scale = float(rest[0]) if rest else 1.0
            times = rest[1] if len(rest) > 1 else None
            out.append(_LinTerm(var, weight, scale, times))
        return out

    def nonneg(self, terms: Sequence[tuple], const: float = 0.0,  # type: ignore[type-arg]
               const_times: Sequence[tuple[float, Param]] = ()) -> None:
        """Σ terms + const + Σ c·p >= 0.  A term is ``(var, weight[, scale[, times]])``: for a
        symmetric variable Q the weight is a vector c (the term is c^T Q c), for a scalar s
        a float or scalar parameter (the term is weight · s)."""
        self.linears.append(_Linear(self._lin_terms(terms), float(const), list(const_times)))

    def minimize(self, terms: Sequence[tuple]) -> None:  # type: ignore[type-arg]
        """The objective: minimize Σ terms (as in :meth:`nonneg`)."""
        self.objective = self._lin_terms(terms)

    # -- numbers ----------------------------------------------------------------------------
    def _lin_row(self, terms: Sequence[_LinTerm], values: Mapping[str, np.ndarray]) -> np.ndarray:
        row = np.zeros(self._nvar)
        for t in terms:
            c = _scale(t.scale, t.times, values)
            v = t.var
            w = _resolve(t.weight, values) if isinstance(t.weight, Param | np.ndarray) else t.weight
            if v.kind == "sym":
                cv = np.asarray(w, dtype=float).reshape(v.rows)
                iu, ju = np.triu_indices(v.rows)
                coef = cv[iu] * cv[ju] * np.where(iu == ju, 1.0, 2.0)
                row[v.offset:v.offset + v.size] += c * coef
            elif v.kind == "scalar":
                row[v.offset] += c * float(np.asarray(w, dtype=float))
            else:
                row[v.offset:v.offset + v.size] += c * np.asarray(w, dtype=float).reshape(v.size)
        return row

    def data(self, values: Mapping[str, np.ndarray | float]) -> tuple:  # type: ignore[type-arg]
        """Clarabel's (P, q, A, b, cones) for the parameters' ``values``."""
        import clarabel
        from scipy import sparse

        missing = [n for n in self.params if n not in values]
        if missing:
            raise KeyError(f"no value for parameter(s) {missing}")
        vals = {k: np.asarray(v, dtype=float) for k, v in values.items()}
        rows_A: list[np.ndarray] = []
        rows_b: list[np.ndarray] = []
        cones: list = []  # type: ignore[type-arg]
        if self.linears:
            A0 = np.array([-self._lin_row(li.terms, vals) for li in self.linears])
            b0 = np.array([li.const + sum(c * float(vals[p.name]) for c, p in li.const_times)
                           for li in self.linears])
            rows_A.append(A0)
            rows_b.append(b0)
            cones.append(clarabel.NonnegativeConeT(len(self.linears)))
        for L in self.lmis:
            F = L._fill(self._nvar, vals)
            m = L.order
            r, c = np.tril_indices(m)  # lower by rows = upper by columns (F is symmetric)
            w = np.where(r == c, 1.0, math.sqrt(2.0))
            S = F[:, r, c] * w  # (1 + nvar, m(m+1)/2)
            rows_b.append(S[0])
            rows_A.append(-S[1:].T)
            cones.append(clarabel.PSDTriangleConeT(m))
        A = sparse.csc_matrix(np.vstack(rows_A)) if rows_A else sparse.csc_matrix((0, self._nvar))
        b = np.concatenate(rows_b) if rows_b else np.zeros(0)
        q = self._lin_row(self.objective, vals)
        P = sparse.csc_matrix((self._nvar, self._nvar))
        return P, q, A, b, cones

    def solve(self, values: Mapping[str, np.ndarray | float], *, deadline: Deadline | None = None,
              settings: Mapping[str, object] | None = None) -> SdpSolution:
        """Fill the data from ``values`` and solve with Clarabel (time limit from ``deadline``).
        A point is returned for every status that has one; the caller judges the status."""
        import clarabel

        P, q, A, b, cones = self.data(values)
        if budget.expired(deadline):  # no time left: not started (as Clarabel's MaxTime)
            return SdpSolution(status=LmiStatus.USER_LIMIT, values=None, objective=None,
                               iterations=0, solve_time=0.0)
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, v in {**budget.solver_options(deadline), **(settings or {})}.items():
            setattr(st, k, v)
        try:
            solver = clarabel.DefaultSolver(P, q, A, b, cones, st)
            sol = solver.solve()
        except BaseException as exc:  # a Rust panic surfaces as pyo3's PanicException
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            return SdpSolution(status=LmiStatus.SOLVER_ERROR, values=None, objective=None,
                               iterations=0, solve_time=0.0)
        status = STATUS.get(str(sol.status).split(".")[-1], LmiStatus.SOLVER_ERROR)
        x = np.asarray(sol.x, dtype=float)
        out: dict[str, np.ndarray] | None = None
        if x.size == self._nvar and np.all(np.isfinite(x)):
            out = {name: self.value(v, x) for name, v in self.vars.items()}
        obj = float(sol.obj_val) if math.isfinite(sol.obj_val) else None
        return SdpSolution(status=status, values=out, objective=obj,
                           iterations=int(sol.iterations), solve_time=float(sol.solve_time))

    @staticmethod
    def value(v: Var, x: np.ndarray) -> np.ndarray:
        """``v``'s value in Clarabel's solution vector ``x`` (a symmetric matrix, a matrix, or
        a 0-d array)."""
        seg = x[v.offset:v.offset + v.size]
        if v.kind == "sym":
            M = np.zeros((v.rows, v.rows))
            iu, ju = np.triu_indices(v.rows)
            M[iu, ju] = seg
            M[ju, iu] = seg
            return M
        if v.kind == "mat":
            return seg.reshape(v.rows, v.cols).copy()
        return np.array(seg[0])
