# Optimized design from configs/optimize_amplitude.yaml (config hash b0bd00780ab5d0c5); written by vsopt: the design variables to 6 significant digits,
# everything else as the source has it.
# The pure-amplitude design problem (issue 3; configs/optimize.yaml before issue 12): tune beta, the leaf springs' y and z
# stiffnesses, the coupling's y and z stiffnesses and its height z5 for straight, equal
# sieve motion along the excitation direction, clear of resonance.
# Numbers are SI; strings may carry units ("235 mm", "30 deg", "1000 rpm").
name: optimize_amplitude_optimized

model:
  kinematics: small_angle     # eq. 6-8; "exact" uses eq. 3-5
  spring_frame: corrected     # leaf-spring frame at -beta (README, point 2); "paper" = eq. 10

parameters:                   # section 5 table
  M: 67.1 kg
  Jx1: 2.97 kg*m^2
  Jy1: 1.77 kg*m^2
  Jz1: 2.89 kg*m^2
  kx: 882143.2 N/m
  ky: 19.204 kN/m  # optimized; the source had 4801.0 N/m
  kz: 757.831 kN/m  # optimized; the source had 189460.3 N/m
  bx: 273.5 N*s/m
  by: 63.5 N*s/m
  bz: 77.0 N*s/m
  kx5: 9996.7 N/m
  ky5: 39.9868 kN/m  # optimized; the source had 9996.7 N/m
  kz5: 116.34 kN/m  # optimized; the source had 54699.9 N/m
  bx5: 126.4 N*s/m
  by5: 126.4 N*s/m
  bz5: 87.4 N*s/m
  y1: 235 mm
  z1: 290 mm
  r_c: 50 mm                  # coupling at (-r_c cos beta, r_c sin beta, z5) (README, point 1)
  z5: -250.002 mm  # optimized; the source had -320 mm
  beta: 0.0228585 deg                 # optimized; the source had 0 deg; the source's comment: the paper's range is 0 to 90 deg; its results are at 0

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

frequency_response:
  f_min: 0.5 Hz
  f_max: 80 Hz
  points: 1600
