# The optimized design of configs/optimize_amplitude.yaml (from results/optimize_amplitude/optimized.yaml; the tests
# check that it is still the optimizer's result). Base of configs/studies/tolerance.yaml.
name: optimized
model:
  kinematics: small_angle
  spring_frame: corrected
parameters:
  M: 67.1 kg
  Jx1: 2.97 kg*m^2
  Jy1: 1.77 kg*m^2
  Jz1: 2.89 kg*m^2
  kx: 882143.2 N/m
  ky: 19203.997800406803 N/m
  kz: 757831.0582729324 N/m
  bx: 273.5 N*s/m
  by: 63.5 N*s/m
  bz: 77.0 N*s/m
  kx5: 9996.7 N/m
  ky5: 39986.790503733864 N/m
  kz5: 116328.67828667109 N/m
  bx5: 126.4 N*s/m
  by5: 126.4 N*s/m
  bz5: 87.4 N*s/m
  y1: 235 mm
  z1: 290 mm
  r_c: 50 mm
  z5: -0.25000200960033125 m
  beta: 0.00039894230268331245 rad
drive:
  m_d: 9.14 kg
  e: 9.2 mm
  omega: 104.72 rad/s
forced:
  duration: 10 s
  settle: 6 s
simulation:
  integrator: cvodes
  multistep: adams
  abstol: 1.0e-10
  reltol: 1.0e-08
  output_step: 1 ms
  max_num_steps: 100000
sieve:
  grid:
  - 5
  - 5
frequency_response:
  f_min: 0.5 Hz
  f_max: 80 Hz
  points: 1600
