"""The analysis of slidecert: exact models, the paper's chain, its search, the sound certificate.

Subpackages, bottom to top (a module imports only from the layers below its own; the
contract is ``[tool.importlinter]`` in ``pyproject.toml``, checked by ``make lint``):

``model`` — the data every product shares, exact
    :mod:`~slidecert.analysis.model.plant` (the plant (1) and assumptions A1, b0 != 0,
    minimum phase), :mod:`~slidecert.analysis.model.design` (D1, Φ, K, λ; σ, μ, ρ1, ρ2),
    :mod:`~slidecert.analysis.model.reference` (y_m(k)),
    :mod:`~slidecert.analysis.model.diophantine` ((6)-(11)),
    :mod:`~slidecert.analysis.model.zoh` (the high-precision ZOH),
    :mod:`~slidecert.analysis.model.paper_values` (Section 4's printed numbers).
``exact`` — exact and rigorous arithmetic
    :mod:`~slidecert.analysis.exact.poly` (z^-1 polynomials, Jury test),
    :mod:`~slidecert.analysis.exact.linalg` (LDL^T, solves, quadratic forms),
    :mod:`~slidecert.analysis.exact.interval` (proved signs of closed-form margins).
``plant_sets`` — sets of true plants (the seam for new uncertainty descriptions)
    :mod:`~slidecert.analysis.plant_sets.interval_zoh` (a sound box / first-order polytope of
    the discrete coefficients of a box of continuous plants),
    :mod:`~slidecert.analysis.plant_sets.arb_zoh` (the same in Arb ball arithmetic),
    :mod:`~slidecert.analysis.plant_sets.cover` (a union of polytopes that keeps the
    family's structure: the numerator at its corners, w = 1/den[0], sub-boxes).
``chain`` — ``certify --method paper``
    :mod:`~slidecert.analysis.chain.bounds` (ν1, ν2, K_m1),
    :mod:`~slidecert.analysis.chain.exponential` (Proposition 3's K_p, σ_p),
    :mod:`~slidecert.analysis.chain.conditions` ((40)-(58)),
    :mod:`~slidecert.analysis.chain.certificate` (:func:`certify`, :class:`Certificate`).
``lmi`` — ``certify --method lmi``, the sound certificate for sets of true plants
    :mod:`~slidecert.analysis.lmi.lure` (the deviation loop as a Lur'e system),
    :mod:`~slidecert.analysis.lmi.reference_bound` (proved bounds of the reference's drive),
    :mod:`~slidecert.analysis.lmi.box` (vertex LMIs of one box, exact re-check),
    :mod:`~slidecert.analysis.lmi.reaching` ((28) outside its boundary layer),
    :mod:`~slidecert.analysis.lmi.certificate` (branch and bound: :func:`certify_lmi`).
``search`` — ``slidecert search``, the design search of the paper's chain
    :mod:`~slidecert.analysis.search.lmi_exponential` (K_p by an LMI, the σ_p frontier),
    :mod:`~slidecert.analysis.search.mu0_search` (best μ0),
    :mod:`~slidecert.analysis.search.boundary_layer` (K, Φ, λ, η0 of (47)-(53)),
    :mod:`~slidecert.analysis.search.coverage` (the μ a true plant needs),
    :mod:`~slidecert.analysis.search.chain_search` (:func:`search`).

Nothing is imported here: ``import slidecert.analysis`` is free, and each entry point
loads its own heavy dependencies (sympy, cvxpy).
"""
