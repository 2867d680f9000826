"""Reference values for the paper's separator, as given in issue #2, kept as printed.

At beta = 0 with the paper's parameters (section 5) and the drive of section 6.2.
The tests check vsopt against these to the digits given; the report shows them only
beside a run of the paper's machine (:func:`reference_applies`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

#: Undamped natural frequencies, Hz, ascending.
NATURAL_FREQUENCIES_HZ = ("3.307", "17.51", "19.48", "36.55", "41.33", "65.30")

#: Steady amplitudes (first harmonic) in display units: coordinate -> (value, unit).
STEADY_AMPLITUDE = {"y": ("1.30", "mm"), "psi": ("0.53", "mrad")}

#: The paper's machine (section 5 table), SI, at beta = 0 where its results are given.
#: The coupling point is the effective one, (x5 - r_c cos beta, y5 + r_c sin beta, z5)
#: with r_c = 50 mm, so that a config giving x5, y5 directly describes the same machine.
PAPER_MACHINE = {
    "M": 67.1,
    "Jx1": 2.97,
    "Jy1": 1.77,
    "Jz1": 2.89,
    "kx": 882143.2,
    "ky": 4801.0,
    "kz": 189460.3,
    "bx": 273.5,
    "by": 63.5,
    "bz": 77.0,
    "kx5": 9996.7,
    "ky5": 9996.7,
    "kz5": 54699.9,
    "bx5": 126.4,
    "by5": 126.4,
    "bz5": 87.4,
    "y1": 0.235,
    "z1": 0.290,
    "coupling_x": -0.050,
    "coupling_y": 0.0,
    "coupling_z": -0.320,
    "beta": 0.0,
}

#: The drive of section 6.2 (m_d = 9.14 kg, e = 9.2 mm, omega = 104.72 rad/s), SI.
PAPER_DRIVE = {"m_d": 9.14, "e": 0.0092, "omega": 104.72}

#: The paper's small-angle assumption: the Euler angles stay within +-5 deg (section 3, before eq. 6), rad.
SMALL_ANGLE_LIMIT = math.radians(5.0)

#: Relative agreement that counts as the same value: the printed digits are exact
#: decimals, so only unit conversion and rounding (~1e-16) may separate them.
SAME_VALUE_RTOL = 1e-9


def _same(value: float, paper: float) -> bool:
    """Equal to rounding; a zero is matched to SAME_VALUE_RTOL in SI (1e-9 m, 1e-9 rad)."""
    return abs(value - paper) <= SAME_VALUE_RTOL * max(abs(paper), 1.0)


def machine_values(params: Mapping[str, float]) -> dict[str, float]:
    """The values of ``params`` (a parameter name -> SI mapping) that :data:`PAPER_MACHINE` names."""
    beta = params["beta"]
    point = {
        "coupling_x": params["x5"] - params["r_c"] * math.cos(beta),
        "coupling_y": params["y5"] + params["r_c"] * math.sin(beta),
        "coupling_z": params["z5"],
    }
    return {k: point[k] if k in point else params[k] for k in PAPER_MACHINE}


def reference_applies(params: Mapping[str, float]) -> dict[str, bool]:
    """Which reference values hold for ``params``: ``frequencies`` (the paper's machine at beta = 0)
    and ``amplitudes`` (the machine and the drive of section 6.2)."""
    machine = all(_same(v, PAPER_MACHINE[k]) for k, v in machine_values(params).items())
    drive = all(_same(params[k], v) for k, v in PAPER_DRIVE.items())
    return {"frequencies": machine, "amplitudes": machine and drive}
