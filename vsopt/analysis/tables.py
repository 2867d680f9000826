"""Results as pandas DataFrames (the optional extra vsopt[dataframe]): named columns with units,
``"y [m]"``, ``"dpsi [rad/s]"``; the values are the result's own arrays (SI), not copies rounded."""

from __future__ import annotations

import numpy as np

from ..extras import require_extra
from ..model.parameters import COORDINATE_UNITS, COORDINATES

__all__ = ["modes_frame", "sieve_frame", "timeseries_columns", "timeseries_frame"]


def _frame(columns: dict, index_name: str | None = None, index=None):
    require_extra("dataframe")
    import pandas as pd

    frame = pd.DataFrame(columns, index=index)
    if index_name is not None:
        frame.index.name = index_name
    return frame


def timeseries_columns() -> list[str]:
    """Names with units of a time series' columns after ``t [s]``: q, dq, ddq of the six coordinates
    (``y [m]``, ``dpsi [rad/s]``, ``ddz [m/s^2]``)."""
    return [
        f"{prefix}{c} [{u}{per}]"
        for prefix, per in (("", ""), ("d", "/s"), ("dd", "/s^2"))
        for c, u in zip(COORDINATES, COORDINATE_UNITS)
    ]


def timeseries_frame(ts) -> pd.DataFrame:  # noqa: F821
    """One row per sample, indexed by ``t [s]``: q, dq, ddq of the six coordinates."""
    data = np.hstack([ts.q, ts.dq, ts.ddq])
    cols = {name: data[:, k] for k, name in enumerate(timeseries_columns())}
    return _frame(cols, "t [s]", np.asarray(ts.t))


def sieve_frame(metrics) -> pd.DataFrame:  # noqa: F821
    """One row per sieve point: its position, first-harmonic coefficients a, b and the metrics."""
    cols = {f"point_{k} [m]": metrics.points[:, i] for i, k in enumerate("xyz")}
    cols.update({f"a_{k} [m]": metrics.a[:, i] for i, k in enumerate("xyz")})
    cols.update({f"b_{k} [m]": metrics.b[:, i] for i, k in enumerate("xyz")})
    cols.update(
        {
            "along [m]": metrics.along,
            "transverse_ratio [1]": metrics.transverse_ratio,
            "ellipticity [1]": metrics.ellipticity,
            "direction_error [rad]": metrics.direction_error,
        }
    )
    return _frame(cols, "point")


def modes_frame(modal) -> pd.DataFrame:  # noqa: F821
    """One row per mode (1 = lowest): frequencies, damping ratio, dominant coordinates, mass-normalized
    shape and kinetic-energy share per coordinate."""
    modes = modal.modes
    cols = {
        "frequency [Hz]": [m.frequency_hz for m in modes],
        "damped_frequency [Hz]": [m.damped_frequency_hz for m in modes],
        "damping_ratio [1]": [m.damping_ratio for m in modes],
        "dominant": [", ".join(m.dominant) for m in modes],
    }
    for i, c in enumerate(COORDINATES):
        cols[f"shape_{c}"] = [m.shape[i] for m in modes]
    for i, c in enumerate(COORDINATES):
        cols[f"energy_share_{c} [1]"] = [m.energy_share[i] for m in modes]
    return _frame(cols, "mode", np.arange(1, len(modes) + 1))
