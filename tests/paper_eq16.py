"""The paper's eq. (16) as printed, and the misprints found in it.

Each equation is a list of printed terms in Python syntax. Names: generalized
coordinates x, y, z, psi, th, phi; velocities d<name>; accelerations dd<name>;
c and s stand for cos(beta) and sin(beta); Jx, Jy, Jz for J_x1, J_y1, J_z1.
The right-hand sides (Q_x, Q_y, Q_z, 0, 0, 0) are not part of the lists.
"""

EQ16 = {
    "x": [
        "M*ddx",
        "bx5*dx",
        "4*dx*(bx*c**2 + by*s**2)",
        "4*dy*(bx - by)*c*s",
        "bx5*dth*z5",
        "-bx5*dphi*y5",
        "4*x*(kx*c**2 + ky*s**2)",
        "kx5*x",
        "4*y*(kx - ky)*c*s",
        "kx5*th*z5",
        "-kx5*phi*y5",
    ],
    "y": [
        "M*ddy",
        "4*dx*(bx - by)*c*s",
        "4*dy*(bx*s**2 + by*c**2)",
        "by5*dy",
        "-by5*dpsi*z5",
        "by5*dphi*x5",
        "4*x*(kx - ky)*c*s",
        "4*y*(ky*c**2 + kx*s**2)",
        "ky5*y",
        "-ky5*psi*z5",
        "ky5*phi*x5",
    ],
    "z": [
        "M*ddz",
        "(4*bz + bz5)*dz",
        "bz5*dpsi*y5",
        "-bz5*dth*x5",
        "(4*kz + kz5)*z",
        "kz5*psi*y5",
        "-kz5*th*x5",
    ],
    "psi": [
        "(Jx + Jy*phi**2 + Jz*th**2)*ddpsi",
        "(Jx - Jy)*ddth*phi",
        "Jz*ddphi*th",
        "2*Jy*dpsi*dphi*phi",
        "(Jx - Jy + Jz)*dth*phi",
        "2*Jz*dpsi*dth*th",
        "4*bz*dpsi*y1**2",
        "bz5*dpsi*y5**2",
        "by5*dpsi*z5**2",
        "-by5*dy*z5",
        "bz5*dz*y5",
        "4*dpsi*z1**2*(bx*s**2 + by*c**2)",
        "4*dth*z1**2*(-bx + by)*c*s",
        "-bz5*dth*x5*y5",
        "-by5*dphi*x5*z5",
        "-ky5*y*z5",
        "kz5*z*y5",
        "4*psi*z1**2*(kx*s**2 + ky*c**2)",
        "4*kz*psi*y1**2",
        "ky5*psi*z5**2",
        "kz5*psi*y5**2",
        "4*th*z1**2*(-kx + ky)*c*s",
        "-kz5*th*x5*y5",
        "-ky5*phi*x5*z5",
    ],
    "theta": [
        "Jy*ddth",
        "Jx*ddphi*th**2",
        "(Jx - Jy)*ddpsi*phi",
        "(Jx - Jy - Jz)*dpsi*phi",
        "-Jz*dpsi**2*th",
        "2*Jx*dth*dphi*phi",
        "bx5*dx*z5",
        "-bz5*dz*x5",
        "4*dpsi*z1**2*(-bx + by)*c*s",
        "-bz5*dpsi*x5*y5",
        "4*dth*z1**2*(bx*c**2 + by*s**2)",
        "bx5*dth*z5**2",
        "-bx5*dphi*y5*z5",
        "bz5*dth*x5**2",
        "kx5*x*z5",
        "-kz5*z*x5",
        "4*psi*z1**2*(-kx + ky)*c*s",
        "-kz5*psi*x5*y5",
        "4*th*z1**2*(kx*c**2 + ky*s**2)",
        "kx5*th*z5**2",
        "kz5*th*x5**2",
        "-kx5*phi*y5*z5",
    ],
    "phi": [
        "Jz*ddphi",
        "Jz*dpsi*th",
        "(-Jx + Jy + Jz)*dpsi*dth",
        "-Jy*dpsi**2*phi",
        "-Jx*dth**2*phi",
        "4*dphi*y1**2*(bx*c**2 + by*s**2)",
        "-bx5*dx*y5",
        "by5*dy*x5**2",
        "-by5*dpsi*x5*z5",
        "-bx5*dth*y5*z5",
        "bx5*dphi*y5**2",
        "by5*dphi*x5**2",
        "-kx5*x*y5",
        "ky5*y*x5",
        "-ky5*psi*x5*z5",
        "-kx5*th*y5*z5",
        "4*phi*y1**2*(kx*c**2 + ky*s**2)",
        "kx5*phi*y5**2",
        "ky5*phi*x5**2",
    ],
}


class Misprint:
    """A printed term of eq. (16) and what Lagrange's equations give instead."""

    def __init__(self, equation: str, printed: str, corrected: str, kind: str):
        self.equation, self.printed, self.corrected, self.kind = equation, printed, corrected, kind

    def __repr__(self):
        return f"{self.equation}: {self.printed} -> {self.corrected} ({self.kind})"


#: Every term of eq. (16) that differs from the derivation (README, "eq. (16) audit").
MISPRINTS = [
    Misprint("psi", "(Jx - Jy + Jz)*dth*phi", "(Jx - Jy + Jz)*dth*dphi", "coordinate phi printed for its velocity"),
    Misprint("theta", "(Jx - Jy - Jz)*dpsi*phi", "(Jx - Jy - Jz)*dpsi*dphi", "coordinate phi printed for its velocity"),
    Misprint("theta", "Jx*ddphi*th**2", "Jx*ddth*phi**2", "phi and theta swapped in the inertia term"),
    Misprint("phi", "Jz*dpsi*th", "Jz*ddpsi*th", "velocity printed for an acceleration"),
    Misprint("phi", "by5*dy*x5**2", "by5*dy*x5", "squared length printed for a plain one"),
]
