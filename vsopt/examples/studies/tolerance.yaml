# How robust is the optimum? The optimized design (configs/optimized.yaml) analysed under
# +-10 % manufacturing deviations of every spring stiffness and damping coefficient
# (100 Latin-hypercube samples, plus the nominal design).
name: tolerance
base: ../optimized.yaml
mode: analysis
samples:
  method: lhs
  count: 100
  seed: 1
  relative:
    parameters.kx: 0.10
    parameters.ky: 0.10
    parameters.kz: 0.10
    parameters.bx: 0.10
    parameters.by: 0.10
    parameters.bz: 0.10
    parameters.kx5: 0.10
    parameters.ky5: 0.10
    parameters.kz5: 0.10
    parameters.bx5: 0.10
    parameters.by5: 0.10
    parameters.bz5: 0.10
