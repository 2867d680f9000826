"""The separator with the shaft angle as a state: start-up, run-down and motor drives.

State x = [q (6); dq (6); phi_s; Omega] (14): the frame coordinates, the shaft angle and speed.
The two counter-rotating unbalances (total m_d at radius e) sit at e sin(phi_s) along the
excitation direction n = (sin beta, cos beta, 0) (their components across n cancel), so the
force they put on the frame at O1 is

    P = -m_d d^2/dt^2 (e sin phi_s) n = m_d e (Omega^2 sin phi_s - Omega' cos phi_s) n,

turned with the frame as in eq. (15): Q_xyz = R(q) P. At a constant speed phi_s = omega t this is
eq. (14) exactly, so the frame's equations are today's. The shaft (rotor and shafts referred to one
shaft line, inertia J plus the unbalance's own m_d e^2) obeys

    (J + m_d e^2) Omega' = L(Omega) - H(Omega) - m_d e cos(phi_s) s'',   s'' = (R(q) n) . r''_O1,

with L the motor torque, H the bearing friction and the last term the vibration's reaction torque
(the unbalance carried by the accelerating frame; across n the two shafts' reactions cancel through
the gears). Its mean over a steady orbit is S = -m_d e Omega^2 Re(n . X) / 2, the power the frame's
dampers take, divided by Omega. For a prescribed speed profile the shaft equation is Omega' = a(t).
The frame and shaft accelerations are one linear system, solved symbolically.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .energies import par
from .kinematics import get_kinematics
from .parameters import N_PARAMETERS, PARAMETER_INDEX
from .separator import NQ, SeparatorModel

NXT = 2 * NQ + 2  # frame state, shaft angle, shaft speed
I_ANGLE, I_SPEED = 2 * NQ, 2 * NQ + 1

#: Parameters of a motor drive, in the order of the symbolic column ``d``.
DRIVE_PARAMETERS: tuple[str, ...] = (
    "stall_torque",  # DC: L0, N m
    "idle_speed",  # DC: Omega_idle, rad/s
    "breakdown_torque",  # induction (Kloss): L_k, N m
    "synchronous_speed",  # induction: Omega_s, rad/s
    "breakdown_slip",  # induction: s_k
    "inertia",  # J of rotor and shafts, kg m^2
    "friction_torque",  # Coulomb part of H, N m
    "viscous_friction",  # viscous part of H, N m s
    "friction_smoothing",  # speed below which the Coulomb part fades (tanh), rad/s
)
N_DRIVE = len(DRIVE_PARAMETERS)
MOTORS = ("dc", "induction", "none")
EXCITATIONS = ("unbalance", "constant")


def dpar(d, name: str):
    return d[DRIVE_PARAMETERS.index(name)]


def motor_torque(kind: str, Omega, d):
    """L(Omega): DC L0 (1 - Omega/Omega_idle); Kloss 2 L_k s s_k / (s^2 + s_k^2), s = 1 - Omega/Omega_s; none 0."""
    if kind == "dc":
        return dpar(d, "stall_torque") * (1 - Omega / dpar(d, "idle_speed"))
    if kind == "induction":
        s = 1 - Omega / dpar(d, "synchronous_speed")
        sk = dpar(d, "breakdown_slip")
        return 2 * dpar(d, "breakdown_torque") * s * sk / (s**2 + sk**2)
    if kind == "none":
        return 0 * Omega
    raise ValueError(f"unknown motor {kind!r}; expected one of {MOTORS}")


def friction_torque(Omega, d):
    """H(Omega) = H0 tanh(Omega / Omega_eps) + c Omega (Coulomb, smoothed through rest, plus viscous)."""
    return (
        dpar(d, "friction_torque") * ca.tanh(Omega / dpar(d, "friction_smoothing"))
        + dpar(d, "viscous_friction") * Omega
    )


@dataclass(frozen=True)
class SpeedProfile:
    """A prescribed piecewise-linear shaft speed through knots (t_k, Omega_k), held after the last one."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]

    def __post_init__(self):
        if len(self.times) != len(self.speeds) or len(self.times) < 2:
            raise ValueError("a speed profile needs at least two knots, as many times as speeds")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"profile times must increase, got {self.times}")

    def speed(self, t):
        """Omega(t) (CasADi or float), linear between knots, constant outside."""
        out = self.speeds[0]
        for (t0, w0), (t1, w1) in zip(zip(self.times, self.speeds), zip(self.times[1:], self.speeds[1:])):
            out += (w1 - w0) / (t1 - t0) * (ca.fmin(ca.fmax(t, t0), t1) - t0)
        return out

    def acceleration(self, t):
        """Omega'(t), piecewise constant."""
        out = 0
        for (t0, w0), (t1, w1) in zip(zip(self.times, self.speeds), zip(self.times[1:], self.speeds[1:])):
            out += ca.if_else(ca.logic_and(t >= t0, t < t1), (w1 - w0) / (t1 - t0), 0)
        return out


def transient_ode(model: SeparatorModel, drive, excitation: str = "unbalance"):
    """``transient_ode(x, t, p, d) -> dx`` for a :class:`SpeedProfile` or a motor kind (str).

    ``excitation = "constant"`` replaces the unbalance by a force of constant amplitude
    m_d e omega^2 (omega the parameter) along n at the shaft angle, F sin(phi_s): a shaker sweep,
    the setting of Lewis' (1932) passage-through-resonance result.
    """
    if excitation not in EXCITATIONS:
        raise ValueError(f"unknown excitation {excitation!r}; expected one of {EXCITATIONS}")
    kin = get_kinematics(model.variant.kinematics)
    x = ca.SX.sym("x", NXT)
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", N_PARAMETERS)
    d = ca.SX.sym("d", N_DRIVE)
    ddq = ca.SX.sym("ddq", NQ)
    dW = ca.SX.sym("dOmega")
    q, dq, phi, W = x[:NQ], x[NQ : 2 * NQ], x[I_ANGLE], x[I_SPEED]

    # the frame's residual without the drive (e = 0), then the shaft's force
    e_index = PARAMETER_INDEX["e"]
    p_free = ca.vertcat(p[:e_index], 0, p[e_index + 1 :])
    free = model.residual(q, dq, ddq, t, p_free)
    beta, md, ecc = par(p, "beta"), par(p, "m_d"), par(p, "e")
    n = ca.vertcat(ca.sin(beta), ca.cos(beta), 0)
    Rn = kin.rotation(q[3], q[4], q[5]) @ n
    if excitation == "unbalance":
        F = md * ecc * (W**2 * ca.sin(phi) - dW * ca.cos(phi))
    else:
        F = md * ecc * par(p, "omega") ** 2 * ca.sin(phi)
    frame = free - ca.vertcat(Rn * F, ca.SX.zeros(3))
    if isinstance(drive, SpeedProfile):
        # Omega' is known: the frame's accelerations alone are unknown (M(q) ddq = ..., as in the steady model)
        a = drive.acceleration(t)
        E = ca.substitute(frame, dW, a)
        sol = -ca.solve(ca.jacobian(E, ddq), ca.substitute(E, ddq, ca.SX.zeros(NQ)))
        dx = ca.vertcat(dq, sol, W, a)
    else:
        J = dpar(d, "inertia") + md * ecc**2
        reaction = md * ecc * ca.cos(phi) * ca.dot(Rn, ddq[:3])
        shaft = J * dW - motor_torque(drive, W, d) + friction_torque(W, d) + reaction
        E = ca.vertcat(frame, shaft)
        acc = ca.vertcat(ddq, dW)
        sol = -ca.solve(ca.jacobian(E, acc), ca.substitute(E, acc, ca.SX.zeros(NQ + 1)))
        dx = ca.vertcat(dq, sol[:NQ], W, sol[NQ])
    return ca.Function("transient_ode", [x, t, p, d], [dx], ["x", "t", "p", "d"], ["dx"])
