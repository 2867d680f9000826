# The paper's machine (configs/baseline.yaml) run down linearly from the operating speed to rest in
# 10 s (issue 12): peaks of every coordinate, the sieve travel, the spring deflections and the force on
# the foundation as they pass the natural frequencies below the drive, each against its steady value.
name: rundown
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
  profile:
    kind: ramp_down           # from the steady orbit at drive.omega to rest
    ramp: 10 s
springs:                      # a leaf geometry whose beam stiffnesses match ky and kz (issue 12, section 3)
  length: 163 mm
  width: 12.6 mm              # along z_sp: E h b^3 / L^3 = kz
  thickness: 2 mm             # along y_sp, the soft direction: E b h^3 / L^3 = ky
  youngs_modulus: 206 GPa     # spring steel
  ends: fixed-guided          # k = 12 E I / L^3
  ultimate_strength: 1500 MPa
  endurance_limit: 500 MPa    # fully reversed bending, after surface and size factors
