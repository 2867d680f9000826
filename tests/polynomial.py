"""Monomial coefficients of a CasADi polynomial expression (degree <= 3), for the eq. 16 audit."""

from __future__ import annotations

import itertools
from collections import Counter
from math import factorial

import casadi as ca
import numpy as np


def monomial_coefficients(expr: ca.SX, variables: ca.SX, names: list[str], tol: float = 1e-12) -> dict:
    """Map each monomial (sorted tuple of variable names) to its coefficient.

    Coefficients are Taylor coefficients at zero up to third order, exact for a
    polynomial of degree <= 3 (which Lagrange's equations of the small-angle model are).
    """
    n = variables.numel()
    grad = ca.gradient(expr, variables)
    hess = ca.jacobian(grad, variables)
    third = ca.jacobian(ca.reshape(hess, n * n, 1), variables)
    f = ca.Function("taylor", [variables], [expr, grad, hess, third])
    e0, g, h, t3 = (np.array(v) for v in f(np.zeros(n)))
    t3 = t3.reshape(n, n, n, order="F")
    out: dict[tuple[str, ...], float] = {}
    if abs(e0.item()) > tol:
        out[()] = e0.item()
    for order, tensor in ((1, g.ravel()), (2, h), (3, t3)):
        for idx in itertools.combinations_with_replacement(range(n), order):
            val = float(tensor[idx])
            if abs(val) > tol:
                mult = np.prod([factorial(c) for c in Counter(idx).values()])
                out[tuple(names[i] for i in idx)] = val / mult
    return out
