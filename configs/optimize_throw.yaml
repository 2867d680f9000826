# The fastest transport of the material (issue 13, section 3): the paper's machine with the force
# angle beta, the eccentricity e, the deck's inclination and the spring stiffnesses free, the throw index held in a band
# [2, 3.29] at every sieve point (a firm throw, a flight shorter than one period: the throw regime,
# where the NLP's throw solution (a) holds). The optimum is verified by the particle simulation (b).
# Numbers are SI; strings may carry units ("235 mm", "30 deg", "1000 rpm").
name: optimize_throw

model:
  kinematics: small_angle     # eq. 6-8; "exact" uses eq. 3-5
  spring_frame: corrected     # leaf-spring frame at -beta (README, point 2); "paper" = eq. 10

parameters:                   # section 5 table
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
  r_c: 50 mm                  # coupling at (-r_c cos beta, r_c sin beta, z5) (README, point 1)
  z5: -320 mm
  beta: 60 deg                # start; a design variable below

drive:                        # section 6.2 (the table gives m_d = 9.1375 kg and e = 0 to 30 mm)
  m_d: 9.14 kg
  e: 9.2 mm
  omega: 104.72 rad/s

forced:                       # section 6.2: from rest under the drive
  duration: 10 s
  settle: 6 s                 # transient discarded before the steady-state analysis

simulation:
  integrator: cvodes          # idas, rk, collocation also available
  multistep: adams            # cvodes: adams (non-stiff, default) or bdf
  abstol: 1.0e-10
  reltol: 1.0e-8
  output_step: 1 ms
  max_num_steps: 100000

sieve:
  grid: [3, 3]                # over the rectangle of the leaf-spring attachment points (corners, edges, centre)

frequency_response:
  f_min: 0.5 Hz
  f_max: 80 Hz
  points: 1600

process:                      # what the material does (issue 13)
  inclination: 5 deg          # the deck turned about z; +y (the throw's direction) runs down the slope
  gravity: 9.81 m/s^2
  friction: 0.5               # Coulomb coefficient material/deck
  restitution: 0              # plastic impact (the throw solution (a) in the NLP assumes it)

optimize:
  variables:
    beta: {lower: 10 deg, upper: 90 deg}      # the force's angle from the deck
    e: {lower: 5 mm, upper: 30 mm}            # the paper's eccentricity range (0 to 30 mm)
    inclination: {lower: 0 deg, upper: 8 deg} # the deck's slope (+y, the throw's direction, runs down it)
    ky:  {lower: 1200.25 N/m, upper: 19204.0 N/m}    # 0.25x to 4x the paper's stiffnesses (as optimize.yaml):
    kz:  {lower: 47365.075 N/m, upper: 757841.2 N/m} # the modes must keep 20 % from the drive at every beta
    ky5: {lower: 2499.175 N/m, upper: 39986.8 N/m}
    kz5: {lower: 13674.975 N/m, upper: 218799.6 N/m}
  objective:
    kind: max_transport       # maximize the mean transport velocity over the sieve points, by (a)
    transport_reference: 0.1 m/s
  limits:
    throw_index: [2.0, 3.29]  # Kv at every point: a firm throw, flights under one period (the throw regime)
    transverse_ratio: null    # the sieve-motion limits of the default problem are not this problem's
    ellipticity: null
    along_spread: null
    frequency_margin: 0.20    # every natural frequency >= 20 % away from the drive
    max_angle: 5 deg          # |psi|, |theta|, |phi|: small-angle assumption
  path: harmonic
  solver:
    multistart: 2
    seed: 1
  verification:
    transport_rtol: 0.05      # (b) vs (a): (a) neglects slip in contact (docs/process.md)
