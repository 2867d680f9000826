# How the best reachable rectilinearity and amplitude depend on the separator's position:
# configs/optimize_amplitude.yaml optimized with beta fixed at 0, 10, ..., 90 deg, the other
# design variables (ky, kz, ky5, kz5, z5) free.
name: beta_sweep
base: ../optimize_amplitude.yaml
overrides:
  optimize.variables.beta: null       # beta is no longer a design variable ...
grid:
  parameters.beta: [0 deg, 10 deg, 20 deg, 30 deg, 40 deg, 50 deg, 60 deg, 70 deg, 80 deg, 90 deg]   # ... but swept
