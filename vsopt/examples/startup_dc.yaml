# A DC motor starts the paper's machine from rest (issue 12): L = L0 (1 - Omega/Omega_idle), rotor and
# shafts' inertia, bearing friction and the vibration's reaction torque; the speed is solved for. The
# motor is sized so that its steady speed is near the paper's 104.72 rad/s (16.67 Hz).
name: startup_dc
parameters:
  M: 67.1 kg
  Jx1: 2.97 kg*m^2
  Jy1: 1.77 kg*m^2
  Jz1: 2.89 kg*m^2
  kx: 882143.2 N/m
  ky: 4801.0 N/m
  kz: 189460.3 N/m
  bx: 273.5 N*s/m
  by: 63.5 N*s/m
  bz: 77.0 N*s/m
  kx5: 9996.7 N/m
  ky5: 9996.7 N/m
  kz5: 54699.9 N/m
  bx5: 126.4 N*s/m
  by5: 126.4 N*s/m
  bz5: 87.4 N*s/m
  y1: 235 mm
  z1: 290 mm
  r_c: 50 mm
  z5: -320 mm
  beta: 0 deg
drive:
  m_d: 9.14 kg
  e: 9.2 mm
  omega: 104.72 rad/s
transient:
  duration: 10 s
  motor:
    kind: dc
    stall_torque: 6.0 N*m
    idle_speed: 108 rad/s
    inertia: 0.05 kg*m^2       # motor rotor, coupling and the two shafts, referred to the shaft line
    friction_torque: 0.05 N*m
    viscous_friction: 0.001 N*m*s
    start: rest
