"""The machine as drawn: body points, their rest positions and their motion over one period.

Numbers only (no plotting): the interactive report and the mode-shape figure draw from
this. Every displacement comes from the model's own ``displacement`` Function (eq. 9)
evaluated at the states q(t) of the motion, so the picture moves exactly as the model does.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..analysis.pipeline import AnalysisResult, model_variant
from ..analysis.sieve import SieveMetrics, evaluate_metrics, excitation_direction
from ..analysis.spectrum import hermite_resample
from ..model.energies import coupling_point, spring_frame_rotation, spring_points
from ..model.parameters import COORDINATES
from ..model.separator import NQ, SeparatorModel

#: Frames drawn over one period of a motion.
FRAMES = 48

#: A mode is drawn with its largest coordinate at this amplitude (m for a translation,
#: rad for a rotation): a millimetre, as the steady motion.
MODE_AMPLITUDE = 1e-3

#: Drawn half-thickness of the frame box along x, as a fraction of min(y1, z1): the model's
#: frame is a rigid body whose attachment rectangle lies in x = 0; the box needs some depth to read as a body.
BOX_DEPTH = 0.1

#: Drawn length of the leaf springs and the coupling towards the foundation, as a fraction of
#: min(y1, z1), when the config gives no leaf length (the model holds only the attachment points).
ANCHOR_LENGTH = 0.6

#: The frame box's 12 edges as pairs of corner indices (corners ordered by the bits of x, y, z).
BOX_EDGES = ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7))


@dataclass(frozen=True)
class Motion:
    """One periodic motion of the body points: displacements d (frames, points, 3), m."""

    key: str
    label: str
    info: str  # what the motion is and which method produced it
    phase: np.ndarray  # (frames,) fraction of the period, 0 <= phase < 1
    displacement: np.ndarray
    q: np.ndarray  # (frames, 6) the states that produced it, m and rad
    metrics: SieveMetrics  # the sieve points' first-harmonic metrics of this motion


@dataclass(frozen=True)
class Scene:
    """Rest geometry (body frame at equilibrium = fixed frame) and the motions of its points.

    ``points`` stacks the 8 box corners, the 4 leaf-spring attachment points, the coupling
    point and the sieve points, in that order; ``anchors`` are the 5 fixed foundation ends
    of the 4 leaves and the coupling.
    """

    points: np.ndarray  # (P, 3)
    anchors: np.ndarray  # (5, 3)
    n_sieve: int
    motions: tuple[Motion, ...]
    excitation: np.ndarray  # (3,) unit force direction
    anchor_note: str

    @property
    def box(self) -> slice:
        return slice(0, 8)

    @property
    def attachments(self) -> slice:
        return slice(8, 13)  # 4 leaves, then the coupling

    @property
    def sieve(self) -> slice:
        return slice(13, 13 + self.n_sieve)

    def motion(self, key: str) -> Motion:
        return next(m for m in self.motions if m.key == key)


def box_corners(y1: float, z1: float, depth: float) -> np.ndarray:
    """Corners (8, 3) of the box x in [-depth, depth], |y| <= y1, |z| <= z1; corner i has bits (x, y, z)."""
    s = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)]) * 2 - 1
    return s * np.array([depth, y1, z1])


def rest_geometry(result: AnalysisResult, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """Body points (P, 3), foundation anchors (5, 3) and a note on what is drawn to scale."""
    params = result.params
    p = ca.DM(params.vector())
    springs = np.array([np.array(r).ravel() for r in spring_points(p)])
    coupling = np.array(coupling_point(p)).ravel()
    box = box_corners(params.y1, params.z1, BOX_DEPTH * min(params.y1, params.z1))
    # A leaf's longitudinal axis is the spring frame's x axis (eq. 10): its first row in fixed coordinates.
    axis = np.array(spring_frame_rotation(p, result.loaded.config.model.spring_frame))[0]
    leaf = result.loaded.config.springs
    length = leaf.length if leaf is not None else ANCHOR_LENGTH * min(params.y1, params.z1)
    anchors = np.vstack([springs - length * axis, coupling - length * np.array([1.0, 0.0, 0.0])])
    note = (
        f"leaf springs drawn {length * 1e3:.0f} mm long along the spring frame's x axis"
        + (" (the config's leaf length)" if leaf is not None else " (display length; the config gives none)")
        + f", the coupling {length * 1e3:.0f} mm along -x; the box is "
        f"{2e3 * BOX_DEPTH * min(params.y1, params.z1):.0f} mm "
        "deep for visibility (the model's attachment rectangle lies in x = 0)"
    )
    return np.vstack([box, springs, coupling[None, :], points]), anchors, note


def steady_states(result: AnalysisResult, frames: int = FRAMES) -> tuple[np.ndarray, np.ndarray, str]:
    """q (frames, 6) of the reported steady motion over one drive period, its phases and its method.

    The simulated motion's last whole period, resampled by quintic Hermite interpolation of
    (q, dq, ddq); without a forced simulation, the harmonic solution.
    """
    omega = result.params.omega
    period = 2 * np.pi / omega
    phase = np.arange(frames) / frames
    if result.steady_method == "simulated":
        ts = result.forced
        t = ts.t[-1] - period + phase * period
        q = hermite_resample(ts.t, ts.q, ts.dq, ts.ddq, t)
        how = f"time simulation of the nonlinear model, its last drive period ({t[0]:.3f}-{ts.t[-1]:.3f} s)"
    else:
        t = phase * period
        q = result.harmonic.states(t)[:, :NQ]
        how = "harmonic solution of the linearized model"
    return q, phase, how


def first_harmonic(d: np.ndarray, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cos and sin coefficients (P, 3) of displacements sampled at equally spaced phases of a period."""
    c, s = np.cos(2 * np.pi * phase), np.sin(2 * np.pi * phase)
    n = len(phase)
    return 2 / n * np.tensordot(c, d, axes=(0, 0)), 2 / n * np.tensordot(s, d, axes=(0, 0))


def build_scene(result: AnalysisResult, model: SeparatorModel | None = None, frames: int = FRAMES) -> Scene:
    """The steady motion and every mode of ``result`` as displacements of the drawn body points."""
    if model is None:
        model = SeparatorModel.build(model_variant(result.loaded))
    params = result.params
    sieve_pts = result.steady()[1].points
    points, anchors, note = rest_geometry(result, sieve_pts)
    sl = slice(13, 13 + len(sieve_pts))
    motions = []
    q, phase, how = steady_states(result, frames)
    d = model.displacement(q, params, points)
    motions.append(
        Motion(
            "steady",
            f"steady motion at the drive ({params.omega / (2 * np.pi):.2f} Hz)",
            how,
            phase,
            d,
            q,
            result.steady()[1],
        )
    )
    cos = np.cos(2 * np.pi * phase)
    for j, mode in enumerate(result.modal.modes):
        qm = MODE_AMPLITUDE * np.outer(cos, mode.shape)
        dm = model.displacement(qm, params, points)
        a, b = first_harmonic(dm[:, sl], phase)
        info = (
            f"undamped mode shape of the linearized model (modal analysis), drawn with its largest coordinate at "
            f"{MODE_AMPLITUDE * 1e3:g} mm or mrad; shape "
            + ", ".join(f"{c} {v:+.3f}" for c, v in zip(COORDINATES, mode.shape))
        )
        motions.append(
            Motion(
                f"mode{j + 1}",
                f"mode {j + 1}: {mode.frequency_hz:.3f} Hz",
                info,
                phase,
                dm,
                qm,
                evaluate_metrics(sieve_pts, a, b, params.beta),
            )
        )
    return Scene(
        points=points,
        anchors=anchors,
        n_sieve=len(sieve_pts),
        motions=tuple(motions),
        excitation=excitation_direction(params.beta),
        anchor_note=note,
    )
