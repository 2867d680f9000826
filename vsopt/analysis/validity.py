"""Where a run leaves the ground its model stands on: warnings a report and the CLI carry.

Nothing here stops a run; each check returns sentences that say what was found, where,
and what would hold instead.
"""

from __future__ import annotations

import numpy as np

from ..model.parameters import COORDINATES
from ..reference import SMALL_ANGLE_LIMIT
from .modal import ModalResult

ANGLES = COORDINATES[3:]

#: A modal force below this fraction of the largest is rounding of an exact zero (a symmetry).
NOT_EXCITED = 1e-9


def small_angle_warnings(kinematics: str, motions: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[str]:
    """The small-angle model (eq. 6-8) beyond the paper's +-5 deg.

    ``motions``: what -> (t (n,), angles (n, 3)) of each motion the run reports (a time
    series, or a steady amplitude as one row at t = nan).
    """
    if kinematics != "small_angle":
        return []
    out = []
    for what, (t, angles) in motions.items():
        a = np.abs(np.atleast_2d(angles))
        k, j = np.unravel_index(int(np.argmax(a)), a.shape)
        if a[k, j] > SMALL_ANGLE_LIMIT:
            when = "" if np.isnan(t[k]) else f" at t = {t[k]:.4g} s"
            out.append(
                f"{what}: {ANGLES[j]} reaches {np.degrees(a[k, j]):.3g} deg{when}, beyond the "
                f"+-{np.degrees(SMALL_ANGLE_LIMIT):.0f} deg for which the small-angle model (eq. 6-8) holds "
                "(paper, section 3); model.kinematics: exact holds at any angle"
            )
    return out


def resonance_warnings(modal: ModalResult, omega: float, force: np.ndarray, margin: float) -> list[str]:
    """Natural frequencies within ``margin`` (relative) of the drive, with the drive's modal force on each."""
    fe = omega / (2 * np.pi)
    modal_force = np.abs(modal.vectors.T @ force)
    share = modal_force / modal_force.max() if modal_force.max() > 0 else modal_force
    out = []
    for i, mode in enumerate(modal.modes):
        rel = abs(mode.frequency_hz - fe) / fe
        if rel < margin:
            out.append(
                f"the drive ({fe:.4g} Hz) lies {100 * rel:.1f} % from natural frequency {i + 1} "
                f"({mode.frequency_hz:.4g} Hz, {', '.join(mode.dominant)}), within the resonance margin of {100 * margin:.0f} %; "
                + (
                    "the drive does not excite this mode (its modal force vanishes)"
                    if share[i] < NOT_EXCITED
                    else f"the drive's modal force on this mode is {share[i]:.2g} of the largest"
                )
            )
    return out
