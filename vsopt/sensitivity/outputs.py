"""The key outputs as functions of the parameter column, for local and global sensitivities.

Steady outputs (the sieve metrics of the harmonic steady state, and the objective of
an optimize: section) are one CasADi Function of p, differentiated by AD and mapped
over samples. Natural frequencies come from the eigenproblem K v = w^2 M v: their
derivatives from the eigenvalue perturbation formula with M, K differentiated by AD,
d(lambda_i)/dp = v_i^T (dK/dp - lambda_i dM/dp) v_i (v_i mass-normalized; distinct
frequencies), and batched numpy eigen-solves over samples.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..analysis.metrics import METRICS
from ..analysis.modal import undamped_modes
from ..analysis.sieve import excitation_direction, harmonic_sieve, point_metrics, surface_metrics
from ..cache import batched, cached_function, compiled_batch
from ..model.parameters import N_PARAMETERS, PARAMETER_INDEX
from ..model.separator import NQ, SeparatorModel
from ..optimize.problem import objective as objective_expression

STEADY = ("along_mean", "along_spread", "transverse_ratio_max", "ellipticity_max")
FREQUENCIES = tuple(f"f{i + 1}" for i in range(NQ))
#: SI unit of each output, from the metric table (the frequencies in Hz).
UNITS = {**{k: METRICS[k].unit for k in (*STEADY, "objective")}, **{f: "Hz" for f in FREQUENCIES}}


class OutputModel:
    """Outputs y(p): steady sieve metrics [, objective], then the six natural frequencies."""

    def __init__(self, model: SeparatorModel, points: np.ndarray, objective_settings=None):
        p = ca.SX.sym("p", N_PARAMETERS)
        _Xr, _Xi, a, b = harmonic_sieve(model, p, points)
        per = point_metrics(a, b, excitation_direction(p[PARAMETER_INDEX["beta"]]))
        agg = surface_metrics(per)
        outs = [agg[k] for k in STEADY]
        names = list(STEADY)
        if objective_settings is not None:
            outs.append(objective_expression(per, agg["along_mean"], agg["along_spread"], objective_settings))
            names.append("objective")
        y = ca.vertcat(*outs)
        self.steady_names = tuple(names)
        self.names = self.steady_names + FREQUENCIES
        M, _C, K, _f = model.linear(p)
        self.steady_jacobian = ca.Function("steady_jacobian", [p], [y, ca.jacobian(y, p)])
        self.mass_stiffness = ca.Function("mk", [p], [ca.vec(M), ca.vec(K)])
        self.mass_stiffness_jacobian = ca.Function(
            "mk_jac", [p], [ca.jacobian(ca.vec(M), p), ca.jacobian(ca.vec(K), p)]
        )
        #: everything a sample needs, as one Function: steady outputs, then vec(M), vec(K)
        self.raw = ca.Function("sample_outputs", [p], [ca.densify(ca.cse(ca.vertcat(y, ca.vec(M), ca.vec(K))))])
        self._compiled = None
        self._batch = None
        self.compiled_with = None

    def batch_function(self) -> ca.Function:
        """:attr:`raw`, compiled to C (once, then from the cache, :mod:`vsopt.cache`) where a compiler works,
        else interpreted; :attr:`compiled_with` says which."""
        if self._compiled is None:
            mapped = batched(self.raw)  # in the same library: evaluated from numpy in one C loop per chunk
            self._compiled, lookup = cached_function(self.raw, extra=(mapped,))
            self.compiled_with = lookup.method()
            self._batch = compiled_batch(lookup, mapped)
            if self._batch is not None:
                self.compiled_with += "; batches: one C loop per chunk, from numpy"
        return self._compiled

    # -- many samples ------------------------------------------------------
    def evaluate(self, P: np.ndarray, chunk: int = 8192) -> np.ndarray:
        """Outputs (n, n_out) for parameter rows P (n, 26): compiled (or mapped CasADi) calls and batched eigen-solves."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        f = self.batch_function()
        if self._batch is not None:
            return self._finish(self._batch(P))
        parts = []
        for s in range(0, P.shape[0], chunk):
            Q = P[s : s + chunk]
            parts.append(self._finish(np.array(f.map(Q.shape[0])(Q.T)).T))
        return np.vstack(parts)

    def evaluate_loop(self, P: np.ndarray, function: ca.Function | None = None) -> np.ndarray:
        """The same, one sample at a time: the per-sample Python loop (benchmark, tests)."""
        f = function if function is not None else self.raw
        return np.vstack([self._finish(np.array(f(p)).T) for p in np.atleast_2d(P)])

    def _finish(self, raw: np.ndarray) -> np.ndarray:
        """Rows [steady, vec M, vec K] -> [steady, natural frequencies]."""
        n, k = raw.shape[0], len(self.steady_names)
        M = raw[:, k : k + NQ * NQ].reshape(n, NQ, NQ, order="F")
        K = raw[:, k + NQ * NQ :].reshape(n, NQ, NQ, order="F")
        return np.hstack([raw[:, :k], batched_frequencies(M, K)])

    # -- one point, exact derivatives ---------------------------------------
    def values_and_jacobian(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """y (n_out,) and dy/dp (n_out, 26) at ``p``."""
        y, J = (np.array(v) for v in self.steady_jacobian(p))
        Mv, Kv = (np.array(v).reshape(NQ, NQ, order="F") for v in self.mass_stiffness(p))
        dM, dK = (np.array(v) for v in self.mass_stiffness_jacobian(p))  # (36, 26)
        lam, V = undamped_modes(Mv, Kv)
        f = np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)
        df = np.zeros((NQ, N_PARAMETERS))
        for k in range(N_PARAMETERS):
            dMk = dM[:, k].reshape(NQ, NQ, order="F")
            dKk = dK[:, k].reshape(NQ, NQ, order="F")
            dlam = np.einsum("ji,jk,ki->i", V, dKk, V) - lam * np.einsum("ji,jk,ki->i", V, dMk, V)
            df[:, k] = dlam / (8 * np.pi**2 * np.maximum(f, 1e-300))  # df = dlam / (2 (2 pi)^2 f)
        return np.concatenate([y.ravel(), f]), np.vstack([J, df])


def batched_frequencies(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Undamped natural frequencies (n, 6), Hz, for stacks of M and K (n, 6, 6)."""
    L = np.linalg.cholesky(0.5 * (M + np.swapaxes(M, 1, 2)))
    Li = np.linalg.inv(L)
    A = Li @ K @ np.swapaxes(Li, 1, 2)
    lam = np.linalg.eigvalsh(0.5 * (A + np.swapaxes(A, 1, 2)))
    return np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)
