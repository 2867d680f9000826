"""The leaf springs' bending stress as NLP limits: ``spring_stress`` and ``goodman_safety`` (issue 12, section 4).

At every corner of every leaf the stress amplitude at the operating point is
sigma = kappa E (h delta_y +- b delta_z) / L^2 (:func:`vsopt.analysis.springs.corner_stress_sq`, the
same lines the analysis reports with), delta the complex amplitudes of the leaves' deflections along
y_sp and z_sp in the spring frame: the linearized support deflections
(:func:`vsopt.analysis.foundation.support_phasors`) of the path's coordinate amplitudes, the harmonic
solution on the harmonic path, the orbit's first harmonics on the periodic path. The geometry is the
config's ``springs:`` section, fixed while the optimizer moves ky and kz: the stress is that of the
configured leaves carrying the design's deflections (the analysis' stiffness check of the optimum says
how far its ky, kz have moved from the beam's).

Both limits become one upper bound on the squared stress amplitude at the eight corner pairs:
``spring_stress`` directly, ``goodman_safety`` n through Goodman's line, sigma_a <= sigma_e (1/n -
sigma_m / sigma_u) (:func:`vsopt.analysis.springs.goodman_allowed_amplitude`); the smaller governs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..analysis.foundation import support_phasors
from ..analysis.springs import corner_stress_sq, goodman_allowed_amplitude
from ..model.separator import SeparatorModel
from ..model.supports import LEAF_SPRINGS
from .nlp import NLPBuilder

LIMITS = ("spring_stress", "goodman_safety")

METHOD_NLP = (
    "beam closed forms (Roark table 8.1) on the leaves' deflection amplitudes of the NLP's steady motion "
    "(harmonic solution, or the periodic orbit's first harmonic)"
)


def needs_springs(limits) -> list[str]:
    """The spring limits that are set (they need a ``springs:`` section)."""
    return [k for k in LIMITS if getattr(limits, k, None) is not None]


def allowed_amplitude(limits, springs) -> float:
    """The stress amplitude the set limits allow, Pa (the smaller of the two); raises when none is positive."""
    allowed = []
    if limits.spring_stress is not None:
        allowed.append(float(limits.spring_stress))
    if limits.goodman_safety is not None:
        a = goodman_allowed_amplitude(
            limits.goodman_safety, springs.mean_stress, springs.endurance_limit, springs.ultimate_strength
        )
        if a <= 0:
            raise ValueError(
                f"optimize.limits.goodman_safety {limits.goodman_safety:g} cannot be met by any design: the mean stress "
                f"alone ({springs.mean_stress:.4g} Pa) leaves a Goodman factor of "
                f"{springs.ultimate_strength / springs.mean_stress:.4g}; lower the limit or springs.mean_stress"
            )
        allowed.append(a)
    return min(allowed)


def stress_expression(model: SeparatorModel, p, Xr, Xi, springs):
    """Squared corner stress amplitudes (8,) of the four leaves for coordinate amplitudes Xr + i Xi (CasADi)."""
    d = support_phasors(model, p, Xr, Xi)["deflection"]
    sq = []
    for j in range(len(LEAF_SPRINGS)):
        sq += corner_stress_sq(
            d[0][1, j],
            d[1][1, j],
            d[0][2, j],
            d[1][2, j],
            springs.thickness,
            springs.width,
            springs.youngs_modulus,
            springs.length,
            springs.ends,
        )
    return ca.vertcat(*sq)


def add_spring_stress(nlp: NLPBuilder, model: SeparatorModel, p, phasors, limits, springs):
    """The ``spring_stress`` constraint block; returns the largest corner stress amplitude (Pa) as an expression."""
    sq = stress_expression(model, p, *phasors, springs)
    allowed = allowed_amplitude(limits, springs)
    nlp.add_constraints("spring_stress", sq / allowed**2, -np.inf, 1.0)
    return ca.sqrt(ca.mmax(sq))
