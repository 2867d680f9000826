"""Global sensitivities with SALib: Sobol' first and total order (bootstrap intervals), Morris screening.

Every model evaluation of an analysis is one vectorized call (:meth:`OutputModel.evaluate`).

The Sobol' indices and their bootstrap intervals are SALib's estimators (``SALib.analyze.sobol``,
first and total order: Saltelli et al. 2010), computed by :func:`sobol_first_total`, which resamples
each output once instead of once per parameter and index (5x faster; the same numbers, a test
compares them with SALib's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.parameters import PARAMETER_INDEX, PARAMETER_NAMES, Parameters
from .outputs import OutputModel


@dataclass(frozen=True)
class Ranges:
    names: tuple[str, ...]
    bounds: np.ndarray  # (d, 2), SI

    def problem(self) -> dict:
        return {"num_vars": len(self.names), "names": list(self.names), "bounds": self.bounds.tolist()}

    def full(self, X: np.ndarray, params: Parameters) -> np.ndarray:
        """Sample rows over the varied parameters -> full parameter rows (others nominal)."""
        P = np.repeat(params.vector()[None, :], X.shape[0], axis=0)
        for j, n in enumerate(self.names):
            P[:, PARAMETER_INDEX[n]] = X[:, j]
        return P


def _seed(settings) -> int:
    """SALib treats seed 0 as "no seed" (``if seed:``) and then draws from numpy's global
    generator; shift by one so that every configured seed, 0 included, is reproducible."""
    return settings.seed + 1


def parameter_ranges(settings, params: Parameters, source: str = "sensitivity") -> Ranges:
    """Explicit ranges, else nominal x (1 +- relative); default set: every non-zero parameter."""
    names = settings.parameters or [n for n in PARAMETER_NAMES if getattr(params, n) != 0 or n in settings.ranges]
    bounds = []
    for n in names:
        if n in settings.ranges:
            bounds.append(settings.ranges[n])
            continue
        v = getattr(params, n)
        if v == 0:
            raise ConfigError(
                source,
                [
                    f"sensitivity.parameters: {n} is 0, so +-{settings.relative:g} of it is no range; "
                    f"give sensitivity.ranges.{n}: [low, high]"
                ],
            )
        lo, hi = sorted((v * (1 - settings.relative), v * (1 + settings.relative)))
        bounds.append((lo, hi))
    return Ranges(tuple(names), np.asarray(bounds, dtype=float))


def _constant_outputs(outputs, Y):
    """Outputs that are constant over the samples (no variance: indices undefined)."""
    return np.ptp(Y, axis=0) <= 1e-12 * np.maximum(np.abs(Y).max(axis=0), 1e-300)


def sobol_first_total(Y: np.ndarray, d: int, resamples: int, confidence: float, seed: int) -> dict:
    """First and total order Sobol' indices of one output and their bootstrap intervals, as
    ``SALib.analyze.sobol.analyze(problem, Y, calc_second_order=False, num_resamples=resamples,
    conf_level=confidence, seed=seed)`` computes them (the same estimators, the same resamples; tests/
    test_sensitivity.py compares both to rounding).

    ``Y`` holds the outputs at SALib's Sobol' sample (N blocks of A, AB_1..AB_d, B). A bootstrap resample
    is a multiset of the N rows, so every mean over it is a count-weighted sum: with C (N x resamples) the
    times each row is drawn, the resampled estimators of all d parameters are one product C^T E / N of
    the per-row terms E (N x d), where SALib gathers N x resamples values for each parameter and estimator.
    """
    from statistics import NormalDist  # the normal quantile without scipy.stats (its import costs 1 s)

    step = d + 2
    if Y.size % step or not seed:
        raise ValueError(f"expected a Sobol' sample of blocks of {step} outputs and a non-zero seed")
    n = Y.size // step
    Y = (Y - Y.mean()) / Y.std()
    A, B = Y[0::step], Y[step - 1 :: step]
    AB = np.column_stack([Y[j + 1 :: step] for j in range(d)]) if d else np.zeros((n, 0))
    r = np.random.default_rng(seed).integers(n, size=(n, resamples))
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    eps = np.finfo(float).eps
    # counts[i, k]: the times row i is drawn in resample k
    counts = np.bincount((r + n * np.arange(resamples)).ravel(order="F"), minlength=n * resamples)
    counts = counts.reshape(resamples, n).T.astype(float)

    def scaled(num, var):
        """num / var where the variance exceeds eps, else 0 (SALib's rule)."""
        var = np.broadcast_to(var, np.shape(num))
        return np.divide(num, var, out=np.zeros(np.shape(num)), where=var > eps)

    y = np.r_[A, B]
    first_terms, total_terms = B[:, None] * (AB - A[:, None]), 0.5 * (A[:, None] - AB) ** 2
    out = {"S1": np.zeros(d), "S1_conf": np.zeros(d), "ST": np.zeros(d), "ST_conf": np.zeros(d)}
    if np.ptp(y) > eps:  # a constant y gives 0 (SALib's rule)
        out["S1"] = scaled(first_terms.mean(axis=0), np.var(y))
        out["ST"] = scaled(total_terms.mean(axis=0), np.var(y))
    drawn = counts.sum(axis=1) > 0
    if d and np.ptp(np.r_[A[drawn], B[drawn]]) > eps:
        # each resample's y is its A rows and its B rows: its variance from count-weighted moments
        mean_r = counts.T @ (A + B) / (2 * n)
        var_r = (counts.T @ (A**2 + B**2) / (2 * n) - mean_r**2)[:, None]
        out["S1_conf"] = z * scaled(counts.T @ first_terms / n, var_r).std(axis=0, ddof=1)
        out["ST_conf"] = z * scaled(counts.T @ total_terms / n, var_r).std(axis=0, ddof=1)
    return out


def sobol_indices(outputs: OutputModel, params: Parameters, ranges: Ranges, settings) -> dict:
    from SALib.sample import sobol as sobol_sample

    problem = ranges.problem()
    X = sobol_sample.sample(problem, settings.samples, calc_second_order=False, seed=_seed(settings))
    Y = outputs.evaluate(ranges.full(X, params))
    constant = _constant_outputs(outputs, Y)
    out = {"samples": int(X.shape[0]), "base_samples": settings.samples, "indices": {}}
    for j, name in enumerate(outputs.names):
        if constant[j]:
            continue
        Si = sobol_first_total(Y[:, j], len(ranges.names), settings.bootstrap, settings.confidence, _seed(settings))
        out["indices"][name] = {
            k: dict(zip(ranges.names, map(float, Si[k]))) for k in ("S1", "S1_conf", "ST", "ST_conf")
        }
    return out


def morris_screening(outputs: OutputModel, params: Parameters, ranges: Ranges, settings) -> dict:
    from SALib.analyze import morris
    from SALib.sample import morris as morris_sample

    problem = ranges.problem()
    X = morris_sample.sample(
        problem, settings.morris_trajectories, num_levels=settings.morris_levels, seed=_seed(settings)
    )
    Y = outputs.evaluate(ranges.full(X, params))
    constant = _constant_outputs(outputs, Y)
    out = {"samples": int(X.shape[0]), "trajectories": settings.morris_trajectories, "indices": {}}
    for j, name in enumerate(outputs.names):
        if constant[j]:
            continue
        Si = morris.analyze(
            problem,
            X,
            Y[:, j],
            num_resamples=settings.bootstrap,
            conf_level=settings.confidence,
            num_levels=settings.morris_levels,
            seed=_seed(settings),
        )
        out["indices"][name] = {
            k: dict(zip(ranges.names, map(float, Si[k]))) for k in ("mu", "mu_star", "mu_star_conf", "sigma")
        }
    return out


def tornado(outputs: OutputModel, params: Parameters, ranges: Ranges) -> dict:
    """Each output at each parameter's low and high end, the others nominal (one vectorized call)."""
    d = len(ranges.names)
    X = np.repeat(np.array([[getattr(params, n) for n in ranges.names]]), 2 * d + 1, axis=0)
    for j in range(d):
        X[1 + 2 * j, j], X[2 + 2 * j, j] = ranges.bounds[j]
    Y = outputs.evaluate(ranges.full(X, params))
    return {
        name: {
            "nominal": float(Y[0, i]),
            "low": dict(zip(ranges.names, map(float, Y[1::2, i]))),
            "high": dict(zip(ranges.names, map(float, Y[2::2, i]))),
        }
        for i, name in enumerate(outputs.names)
    }
