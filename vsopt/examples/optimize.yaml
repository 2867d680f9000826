# The design problem an engineer would accept (issue 12, section 5): tune beta, the leaf springs'
# y and z stiffnesses, the coupling's y and z stiffnesses and its height z5 for the straightest,
# most uniform sieve motion the machine's life allows: no worse than the paper's design on the
# force on the foundation, the isolation ratio and the passage through resonance, at no less than
# its along amplitude. configs/optimize_amplitude.yaml is the pure-amplitude problem.
# Numbers are SI; strings may carry units ("235 mm", "30 deg", "1000 rpm").
name: optimize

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
  beta: 0 deg                 # the paper's range is 0 to 90 deg; its results are at 0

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
  grid: [5, 5]                # over the rectangle of the leaf-spring attachment points

transient:                    # the run-down that verifies the passage limits (and is reported)
  duration: 10 s
  profile:
    kind: ramp_down             # from the steady orbit at drive.omega to rest
    ramp: 10 s

frequency_response:
  f_min: 0.5 Hz
  f_max: 80 Hz
  points: 1600

optimize:
  variables:                  # 0.25x to 4x the paper's stiffnesses; its z5 and beta
    ky:  {lower: 1200.25 N/m, upper: 19204.0 N/m}
    kz:  {lower: 47365.075 N/m, upper: 757841.2 N/m}
    ky5: {lower: 2499.175 N/m, upper: 39986.8 N/m}
    kz5: {lower: 13674.975 N/m, upper: 218799.6 N/m}
    z5:  {lower: -400 mm, upper: -250 mm}
    beta: {lower: 0 deg, upper: 90 deg}
  objective:                  # minimize -along_mean / along_reference (+ optional weighted terms)
    along_reference: 1 m        # the amplitude only breaks ties: it is held by limits.along_mean
    transverse_weight: 1        # mean squared transverse ratio ...
    ellipticity_weight: 0
    spread_weight: 1            # ... plus the squared spread: rectilinear and uniform
  limits:
    transverse_ratio: 0.106   # at every sieve point; caps at the paper design's 0.106 and 0.206 (the objective
    ellipticity: 0.05         # then lowers them: 0.05 and 0.10 cannot be met together with the limits below)
    along_spread: 0.206       # (max - min) / mean over the surface
    frequency_margin: 0.20    # every natural frequency >= 20 % away from the drive
    max_angle: 5 deg          # |psi|, |theta|, |phi|: small-angle assumption
    # the paper's design (configs/baseline.yaml) as the bar, each figure from vsopt's analysis of it:
    along_mean: 1.3036 mm     # mean along amplitude (harmonic)
    foundation_force: 61.86 N # peak resultant force on the foundation at the drive (harmonic)
    isolation_ratio: 5.04     # f_drive / f_n for every mode below the drive (eigen-analysis: 5.0405)
    passage_force: 141.4 N    # steady force on the foundation at any speed below the drive (fine sweep: 141.41 N)
    passage_amplitude: 4.707 mm  # steady amplitude of O1 along the excitation below the drive (fine sweep: 4.7069 mm)
  path: harmonic+periodic     # or harmonic, or periodic
  periodic:
    transcription: collocation   # or shooting
    intervals: 24               # Legendre 24 x 3 agrees with Radau 40 x 3 to 6e-8 in the objective
    degree: 3
    scheme: legendre
  solver:
    max_iter: 500
    tol: 1.0e-8
    multistart: 4             # extra starts sampled in the bounds
    seed: 1
