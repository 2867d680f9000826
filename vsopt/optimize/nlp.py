"""A small NLP builder: named blocks of decision variables and constraints with bounds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

#: (initial values of the blocks added before, the case's DesignSpace) -> this block's initial values
Guess = Callable[[dict, object], np.ndarray]
#: this block's initial values -> the (lb, ub) to try for that solve, in order (bounds that depend on the start)
StartBounds = Callable[[np.ndarray], list[tuple[np.ndarray, np.ndarray]]]


@dataclass
class VariableBlock:
    name: str
    sym: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    guess: Guess
    start_bounds: StartBounds | None = None


@dataclass
class ConstraintBlock:
    name: str
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray


@dataclass
class NLPBuilder:
    """Collects variable and constraint blocks over NLP parameters ``parameters``
    (numeric per solve: the fixed model parameters and the bounds, see
    :meth:`vsopt.optimize.design.DesignSpace.nlp_parameters`)."""

    parameters: ca.SX
    variables: list[VariableBlock] = field(default_factory=list)
    constraints: list[ConstraintBlock] = field(default_factory=list)

    def add_variables(self, name: str, sym, lb, ub, guess: Guess, bounds: StartBounds | None = None) -> None:
        """A block of unknowns; ``bounds`` (optional) replaces lb, ub per solve from the block's start values
        (a list of choices, the first the default; see :meth:`bound_choices`)."""
        n = sym.numel()
        self.variables.append(VariableBlock(name, ca.vec(sym), _full(lb, n), _full(ub, n), guess, bounds))

    def add_constraints(self, name: str, expr, lb, ub) -> None:
        expr = ca.vec(expr)
        n = expr.numel()
        if n:
            self.constraints.append(ConstraintBlock(name, expr, _full(lb, n), _full(ub, n)))

    @property
    def x(self):
        return ca.vertcat(*(b.sym for b in self.variables))

    @property
    def g(self):
        return ca.vertcat(*(b.expr for b in self.constraints))

    def bounds(self, x0: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """lbx, ubx, lbg, ubg; with the start ``x0``, the blocks' default start-dependent bounds applied."""
        return self.bound_choices(x0)[0] if x0 is not None else self._static_bounds()

    def bound_choices(self, x0: np.ndarray) -> list[dict[str, np.ndarray]]:
        """The bounds to try from the start ``x0``, default first: one entry per choice of the (at most one)
        block with start-dependent bounds."""
        base = self._static_bounds()
        out = [base]
        for b, sl in zip(self.variables, self.slices(self.variables).values()):
            if b.start_bounds is not None:
                out = []
                for lb, ub in b.start_bounds(np.asarray(x0, dtype=float)[sl]):
                    d = {k: v.copy() for k, v in base.items()}
                    d["lbx"][sl], d["ubx"][sl] = lb, ub
                    out.append(d)
                break
        return out

    def _static_bounds(self) -> dict[str, np.ndarray]:
        cat = lambda blocks, key: np.concatenate([getattr(b, key) for b in blocks]) if blocks else np.zeros(0)
        return {
            "lbx": cat(self.variables, "lb"),
            "ubx": cat(self.variables, "ub"),
            "lbg": cat(self.constraints, "lb"),
            "ubg": cat(self.constraints, "ub"),
        }

    def guess(self, case, **given: np.ndarray) -> np.ndarray:
        """Initial iterate for ``case`` (a DesignSpace): blocks named in ``given`` as given, the others from their guess."""
        values: dict[str, np.ndarray] = {}
        for b in self.variables:
            v = given[b.name] if b.name in given else b.guess(values, case)
            values[b.name] = np.asarray(v, dtype=float).ravel()
        return np.concatenate(list(values.values()))

    def evaluator(self, expr) -> Callable[[dict, object], np.ndarray]:
        """Numeric ``expr`` from the values of the blocks added so far and the case (for guesses)."""
        blocks = list(self.variables)
        f = ca.Function("guess_eval", [b.sym for b in blocks] + [self.parameters], [expr])
        return lambda values, design: np.array(f(*(values[b.name] for b in blocks), design.nlp_parameters()))

    def slices(self, blocks) -> dict[str, slice]:
        out, k = {}, 0
        for b in blocks:
            n = len(b.lb)
            out[b.name] = slice(k, k + n)
            k += n
        return out


def _full(v, n: int) -> np.ndarray:
    a = np.asarray(v, dtype=float).ravel()
    return np.full(n, float(a[0])) if a.size == 1 else a
