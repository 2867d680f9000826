"""Figures for a notebook: each ``plot_*`` returns a :class:`matplotlib.figure.Figure` (Jupyter shows it).

These are the report's own figures (:mod:`vsopt.report.figures`, :mod:`vsopt.report.optimization`),
drawn and returned instead of saved: ``fig.savefig("x.png")`` saves one, and the report writers
(``vsopt.report.write_analysis``) save them all. matplotlib is imported by the first call, not by
``import vsopt``.

Examples
--------
>>> result = vsopt.analyse("configs/baseline.yaml")  # doctest: +SKIP
>>> vsopt.plot_response(result)                       # doctest: +SKIP
<Figure size 1100x450 with 2 Axes>
"""

from __future__ import annotations

__all__ = [
    "plot_convergence",
    "plot_frequencies",
    "plot_modes",
    "plot_response",
    "plot_sieve",
    "plot_spectrum",
    "plot_time",
    "plot_transient",
]

#: The time records an analysis may hold: result attribute -> (its spectrum, the config section that asks for it,
#: the figure's title as the report writes it).
RECORDS = {
    "forced": (
        "forced_spectrum",
        "forced",
        "forced vibration (paper fig. 10)",
        "forced vibration spectrum of the steady motion (paper fig. 11)",
    ),
    "free": ("free_spectrum", "free", "free vibration (paper fig. 8)", "free vibration spectrum (paper fig. 9)"),
}


def _analysis(result, what: str):
    """``result`` as an AnalysisResult, or a TypeError naming what the plot takes."""
    from .analysis.pipeline import AnalysisResult

    if not isinstance(result, AnalysisResult):
        raise TypeError(
            f"{what} takes an AnalysisResult (vsopt.analyse(case)); got {type(result).__name__}"
            + (": pass result.baseline or result.optimized" if hasattr(result, "optimized") else "")
        )
    return result


def _optimization(result, what: str):
    from .optimize.run import OptimizationResult

    if not isinstance(result, OptimizationResult):
        raise TypeError(f"{what} takes an OptimizationResult (vsopt.optimize(case)); got {type(result).__name__}")
    return result


def _record(result, which: str, what: str):
    if which not in RECORDS:
        raise ValueError(f"{what}: unknown record {which!r}; expected one of {', '.join(RECORDS)}")
    r = _analysis(result, what)
    if getattr(r, which) is None:
        raise ValueError(
            f"{what}: {r.loaded.name} has no {which} vibration (its config has no {RECORDS[which][1]}: section)"
        )
    return r


def plot_time(result, which: str = "forced"):
    """The simulated motion of the six coordinates against time (the report's ``forced_time.png``).

    Parameters
    ----------
    result
        An :class:`~vsopt.analysis.pipeline.AnalysisResult`.
    which
        ``"forced"`` (the config's ``forced:`` section) or ``"free"`` (``free:``).

    Returns
    -------
    matplotlib.figure.Figure
        Six axes, translations (mm) left and rotations (mrad) right, one line each: ``result.<which>.q`` scaled.

    Raises
    ------
    ValueError
        When the result has no such record (the config has no such section).
    """
    from .report.figures import time_history_figure

    r = _record(result, which, "plot_time")
    return time_history_figure(getattr(r, which), RECORDS[which][2])


def plot_spectrum(result, which: str = "forced", f_max: float = 80.0):
    """The amplitude spectra of a simulated record, natural frequencies and peaks marked (``forced_spectrum.png``).

    ``which`` as for :func:`plot_time`; the forced spectrum is of the steady window (whole drive periods).
    """
    from .report.figures import spectrum_figure

    r = _record(result, which, "plot_spectrum")
    spec_name, _, _, title = RECORDS[which]
    return spectrum_figure(getattr(r, spec_name), r.modal.natural_frequencies_hz, title, f_max)


def plot_response(result):
    """The frequency response (harmonic solution), natural frequencies and the drive marked
    (``frequency_response.png``): two axes, translations in mm and rotations in mrad, log scale."""
    from .report.figures import frequency_response_figure

    return frequency_response_figure(_analysis(result, "plot_response"))


def plot_modes(result, model=None):
    """The undamped mode shapes: the frame displaced (top and front views) and the signed modal coordinates
    (``mode_shapes.png``). ``model`` (a SeparatorModel of the result's variant) saves rebuilding it."""
    from .report.figures import mode_shape_figure

    return mode_shape_figure(_analysis(result, "plot_modes"), model)


def plot_sieve(result, label: str | None = None):
    """The sieve points' paths over one period of the reported steady state (``sieve_trajectories.png``).

    For an optimization, ``plot_sieve(best.baseline)`` and ``plot_sieve(best.optimized)`` compare the two.
    """
    from .report.figures import sieve_figure

    r = _analysis(result, "plot_sieve")
    return sieve_figure(r, label if label is not None else f"sieve ({r.steady_method})")


def plot_transient(result):
    """The transient (run-up, run-down, ...): coordinates, force on the foundation and shaft speed
    against time, the natural frequencies and the times the speed crosses them marked (``transient.png``)."""
    from .report.figures import transient_figure

    r = _analysis(result, "plot_transient")
    if r.transient is None:
        raise ValueError(f"plot_transient: {r.loaded.name} has no transient (its config has no transient: section)")
    return transient_figure(r)


def plot_frequencies(result):
    """An optimization's natural frequencies before and after against the drive and its margin band
    (``natural_frequencies.png``)."""
    from .report.optimization import frequencies_figure

    return frequencies_figure(_optimization(result, "plot_frequencies"))


def plot_convergence(result):
    """IPOPT's objective and infeasibilities per iteration on each path (``convergence.png``)."""
    from .report.optimization import convergence_figure

    return convergence_figure(_optimization(result, "plot_convergence"))
