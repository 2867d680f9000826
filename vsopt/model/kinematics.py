"""Rigid-body kinematics of the frame: rotation matrix and angular velocity.

Two variants behind one interface (the paper's x-y-z Euler angles psi, theta, phi
about the moving axes, section 3):

* ``small_angle``: eq. (6) for R and eq. (7) for omega, the paper's default;
* ``exact``: eq. (5) for R and eq. (3) for omega, full trigonometry, used to
  check the small-angle assumption.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import MappingProxyType

import casadi as ca


@dataclass(frozen=True)
class Kinematics:
    """Base class: maps Euler angles (and rates) to R and body-frame omega."""

    name: str = "base"

    def rotation(self, psi, theta, phi) -> ca.SX:  # pragma: no cover - interface
        raise NotImplementedError

    def angular_velocity(self, psi, theta, phi, dpsi, dtheta, dphi) -> ca.SX:  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True)
class SmallAngle(Kinematics):
    """First-order Taylor forms, eq. (6) and (7) of the paper."""

    name: str = "small_angle"

    def rotation(self, psi, theta, phi):
        return ca.vertcat(
            ca.horzcat(1, -phi, theta),
            ca.horzcat(phi, 1, -psi),
            ca.horzcat(-theta, psi, 1),
        )

    def angular_velocity(self, psi, theta, phi, dpsi, dtheta, dphi):
        return ca.vertcat(dpsi + dtheta * phi, dtheta - dpsi * phi, dphi + dpsi * theta)


@dataclass(frozen=True)
class Exact(Kinematics):
    """Full trigonometric forms, eq. (3)-(5) of the paper."""

    name: str = "exact"

    def rotation(self, psi, theta, phi):
        r1 = ca.vertcat(
            ca.horzcat(1, 0, 0),
            ca.horzcat(0, ca.cos(psi), -ca.sin(psi)),
            ca.horzcat(0, ca.sin(psi), ca.cos(psi)),
        )
        r2 = ca.vertcat(
            ca.horzcat(ca.cos(theta), 0, ca.sin(theta)),
            ca.horzcat(0, 1, 0),
            ca.horzcat(-ca.sin(theta), 0, ca.cos(theta)),
        )
        r3 = ca.vertcat(
            ca.horzcat(ca.cos(phi), -ca.sin(phi), 0),
            ca.horzcat(ca.sin(phi), ca.cos(phi), 0),
            ca.horzcat(0, 0, 1),
        )
        return r1 @ r2 @ r3

    def angular_velocity(self, psi, theta, phi, dpsi, dtheta, dphi):
        ct, st, cf, sf = ca.cos(theta), ca.sin(theta), ca.cos(phi), ca.sin(phi)
        return ca.vertcat(dpsi * ct * cf + dtheta * sf, dtheta * cf - dpsi * ct * sf, dphi + dpsi * st)


KINEMATICS = MappingProxyType({k.name: k for k in (SmallAngle(), Exact())})


def get_kinematics(name: str) -> Kinematics:
    """The kinematic variant called ``name`` ("small_angle" or "exact")."""
    try:
        return KINEMATICS[name]
    except KeyError:
        raise ValueError(f"unknown kinematics {name!r}; expected one of {sorted(KINEMATICS)}") from None


@functools.lru_cache(maxsize=4)
def rotation_function(name: str) -> ca.Function:
    """``rotation(angles) -> R``: the rotation matrix of variant ``name`` for angles (psi, theta, phi).

    A point's displacement is affine in its body coordinates (eq. 9: r_O1 + (R - I) r), so many points
    at many instants need R once an instant: evaluated by this Function (mapped over the instants),
    the points then in numpy. Memoized: a pure builder of an immutable Function.
    """
    angles = ca.SX.sym("angles", 3)
    R = get_kinematics(name).rotation(angles[0], angles[1], angles[2])
    return ca.Function("rotation", [angles], [R], ["angles"], ["R"])
