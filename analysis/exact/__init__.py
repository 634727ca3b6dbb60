"""Exact and rigorous arithmetic: z^-1 polynomials, rational linear algebra, interval signs."""
