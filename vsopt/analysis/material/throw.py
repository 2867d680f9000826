"""Method (a): the steady throw solution, as CasADi expressions of a point's harmonic motion.

With the normal motion u_n = A_n sin(tau), tau = omega t + phi_n, and Kv = A_n omega^2 / g_n
(g_n = g cos alpha), a particle resting on the deck lifts off where the deck's normal acceleration
reaches -g_n: sin(tau_0) = 1 / Kv, tau_0 in (0, pi/2). It flies under gravity and lands where it
meets the deck again, after the flight angle theta (phase; flight time theta / omega). The
particle's height over the deck divided by A_n is

    h(theta) = cos(tau_0) p(theta) - sin(tau_0) q(theta),  p = theta - sin theta,  q = theta^2/2 - 1 + cos theta,

which has a triple root at theta = 0 (lift-off with zero relative velocity and acceleration). Its
first positive root solves the smooth equation

    G(theta) = [kappa p(theta) - q(theta)] / theta^3 = 0,   kappa = cot(tau_0) = sqrt(Kv^2 - 1),

(G(0) = kappa / 6 > 0), found by CasADi's Newton rootfinder, so theta and everything built on it
are differentiable in Kv inside the throw regime. At Kv = sqrt(1 + pi^2): kappa = pi, theta = 2 pi
(G(2 pi) = (2 pi^2 - 2 pi^2) / (2 pi)^3 = 0), a flight of exactly one period.

Transport: with plastic impact (restitution 0) and the particle carried by the deck while in
contact (no slip: the classical throw theory, exact where friction is ample and at
Kv = sqrt(1 + pi^2), where the contact lasts no time), the particle leaves with the deck's velocity
and the period's transport is its advance over the deck during the flight:

    Delta = u_t(tau_0) + u_t'(tau_0) theta + g_t theta^2 / (2 omega^2) - u_t(tau_0 + theta),   v = Delta omega / (2 pi),

u_t the deck's tangential displacement as a function of tau. On a horizontal deck with a straight
path at beta from the deck, v = A cos(beta) omega theta^2 / (4 pi Kv), and at theta = 2 pi
v = pi g cot(beta) / omega. Method (b) (:mod:`.particle`) drops the no-slip assumption.

The expressions take the point's first-harmonic coefficients a, b (3,), omega and the gravity vector
(frame coordinates) as symbols, so that they can become NLP constraints.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from .deck import KV_ONE_PERIOD, Deck, PointMotion

#: Below this flight angle G uses its Taylor series (exact to rounding there; avoids the
#: cancellation in theta - sin theta).
_SERIES_BELOW = 0.1

#: The normal amplitude's floor, as a throw index (see throw_expressions).
_KV_FLOOR = 1e-12

#: Gauss-Legendre nodes of the first-harmonic integral over a flight (the integrand is entire).
_GL_NODES = 24


def _p_over_cube(th):
    t2 = th**2
    series = 1 / 6 - t2 / 120 + t2**2 / 5040 - t2**3 / 362880 + t2**4 / 39916800
    return ca.if_else(th < _SERIES_BELOW, series, (th - ca.sin(th)) / th**3)


def _q_over_cube(th):
    t2 = th**2
    series = th * (1 / 24 - t2 / 720 + t2**2 / 40320 - t2**3 / 3628800 + t2**4 / 479001600)
    return ca.if_else(th < _SERIES_BELOW, series, (t2 / 2 - 1 + ca.cos(th)) / th**3)


def landing_residual(theta, kappa):
    """G(theta; kappa) = [kappa p(theta) - q(theta)] / theta^3 (smooth, G(0) = kappa / 6)."""
    return kappa * _p_over_cube(theta) - _q_over_cube(theta)


def flight_angle_guess(kappa):
    """A start for Newton: 4 kappa for short flights, 2 pi at kappa = pi (within 6 % between)."""
    return 4 * kappa / ca.sqrt(1 + 3 * kappa**2 / np.pi**2)


@functools.lru_cache(maxsize=1)
def flight_angle_function() -> ca.Function:
    """``flight_angle(kappa) -> theta``: the flight angle as a CasADi rootfinder (differentiable)."""
    th = ca.SX.sym("theta")
    kappa = ca.SX.sym("kappa")
    G = ca.Function("landing_residual", [th, kappa], [landing_residual(th, kappa)])
    solver = ca.rootfinder("flight_angle_newton", "newton", G, {"abstol": 1e-15, "max_iter": 60, "error_on_fail": True})
    k = ca.MX.sym("kappa")
    return ca.Function("flight_angle", [k], [solver(flight_angle_guess(k), k)], ["kappa"], ["theta"])


def throw_expressions(a, b, omega, gravity, kappa=None, theta=None):
    """Method (a) for symbolic a, b (3 x 1, m), omega (rad/s) and gravity (3 x 1, m/s^2, frame).

    Returns a dict of expressions: ``kv``, ``lift_off_phase`` tau_0 (rad, of the normal motion),
    ``flight_angle`` theta (rad), ``flight_fraction`` theta / (2 pi), ``transport`` (2 x 1, m/s, along
    the deck's y and z), ``speed`` and ``relative_velocity(tau)`` (the particle's velocity over the
    deck's during the flight, 3 x 1, for :func:`throw_force_harmonic`). Valid for
    1 < Kv <= sqrt(1 + pi^2) with plastic impact.

    ``kappa`` and ``theta`` may be given instead (an NLP's unknowns, tied to the motion by
    kappa^2 = Kv^2 - 1 and G(theta; kappa) = 0 as its constraints: :mod:`vsopt.optimize.transport`);
    then Kv = sqrt(1 + kappa^2), smooth for every kappa, and no rootfinder is called.
    """
    g_n = -gravity[0]
    g_t = gravity[1:3]
    # floored at the amplitude of Kv = 1e-12: smooth (and no 0 / 0 in the phase below) where a design has no normal
    # motion at all (beta = 0), which an optimizer may visit; 1e-24 relative in the throw regime
    A_n = ca.sqrt(a[0] ** 2 + b[0] ** 2 + (_KV_FLOOR * g_n / omega**2) ** 2)
    if kappa is None:
        kv = A_n * omega**2 / g_n
        kappa = ca.sqrt(kv**2 - 1)
    else:
        kv = ca.sqrt(1 + kappa**2)
    c0 = kappa / kv
    if theta is None:
        theta = flight_angle_function()(kappa)
    tau0 = ca.atan2(1, kappa)  # asin(1 / Kv), smooth in kappa
    # tangential motion as a function of tau: u_t = c_t cos(tau) + s_t sin(tau) (omega t = tau - phi_n)
    cphi, sphi = b[0] / A_n, a[0] / A_n
    c_t = a[1:3] * cphi - b[1:3] * sphi
    s_t = a[1:3] * sphi + b[1:3] * cphi

    def u_t(tau):
        return c_t * ca.cos(tau) + s_t * ca.sin(tau)

    def du_t(tau):
        return -c_t * ca.sin(tau) + s_t * ca.cos(tau)

    delta = u_t(tau0) + du_t(tau0) * theta + g_t * theta**2 / (2 * omega**2) - u_t(tau0 + theta)
    transport = delta * omega / (2 * np.pi)

    def relative_velocity(tau):
        s = tau - tau0
        normal = omega * A_n * (c0 - s / kv - ca.cos(tau))
        tangential = omega * (du_t(tau0) - du_t(tau)) + g_t * s / omega
        return ca.vertcat(normal, tangential)

    return {
        "kv": kv,
        "lift_off_phase": tau0,
        "flight_angle": theta,
        "flight_fraction": theta / (2 * np.pi),
        "transport": transport,
        "speed": ca.norm_2(transport),
        "phase_shift": ca.atan2(a[0], b[0]),
        "relative_velocity": relative_velocity,
    }


def throw_force_harmonic(expr: dict, omega):
    """First-harmonic coefficient W (complex, as (Re, Im) 3 x 1 each) of the relative velocity.

    W = (2 / T) * integral over the flight of w(t) exp(-i omega t) dt, by Gauss-Legendre quadrature
    in tau. The bed's first-harmonic force on the deck per unit mass is then -i omega (i omega U + W),
    U = a - i b the deck's complex displacement (see :mod:`.bed`).
    """
    xi, wts = np.polynomial.legendre.leggauss(_GL_NODES)
    tau0, theta, shift = expr["lift_off_phase"], expr["flight_angle"], expr["phase_shift"]
    re = 0
    im = 0
    for x, wt in zip(xi, wts):
        tau = tau0 + theta * (1 + x) / 2
        w = expr["relative_velocity"](tau)
        phase = tau - shift  # omega t
        re = re + wt * w * ca.cos(phase)
        im = im - wt * w * ca.sin(phase)
    scale = theta / 2 / np.pi  # (2 / T) dt = dtau / pi, and dtau = theta / 2 dxi
    return re * scale, im * scale


@functools.lru_cache(maxsize=1)
def throw_function() -> ca.Function:
    """``throw(a, b, omega, gravity)`` -> kv, lift_off_phase, flight_fraction, transport, W_re, W_im."""
    a = ca.MX.sym("a", 3)
    b = ca.MX.sym("b", 3)
    w = ca.MX.sym("omega")
    g = ca.MX.sym("gravity", 3)
    e = throw_expressions(a, b, w, g)
    W_re, W_im = throw_force_harmonic(e, w)
    names = ["kv", "lift_off_phase", "flight_fraction", "transport", "W_re", "W_im"]
    outs = [e["kv"], e["lift_off_phase"], e["flight_fraction"], e["transport"], W_re, W_im]
    return ca.Function("throw", [a, b, w, g], outs, ["a", "b", "omega", "gravity"], names)


def throw_solution(motion: PointMotion, deck: Deck) -> dict | None:
    """Numeric method (a) at one point; None outside 1 < Kv <= sqrt(1 + pi^2) or with restitution > 0."""
    kv = motion.normal_amplitude * motion.omega**2 / deck.g_normal
    if deck.restitution > 0 or not 1.0 < kv <= KV_ONE_PERIOD * (1 + 1e-12):
        return None
    out = throw_function()(motion.a, motion.b, motion.omega, np.asarray(deck.gravity))
    res = dict(zip(throw_function().name_out(), (np.array(o, dtype=float).ravel() for o in out)))
    transport = res["transport"]
    return {
        "kv": float(res["kv"][0]),
        "lift_off_phase": float(res["lift_off_phase"][0]),
        "flight_fraction": float(res["flight_fraction"][0]),
        "transport": transport,
        "relative_velocity_harmonic": res["W_re"] + 1j * res["W_im"],
    }
