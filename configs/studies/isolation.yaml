# What the machine's isolation costs in sieve motion: configs/optimize.yaml (the machine-life problem)
# with its bars on the foundation force and the passage through resonance swept, from the paper
# design's values (61.86 N at the drive, 141.4 N below it) to about 2x and 3x them. The along
# amplitude is set free (its limit dropped, its weight raised: -along / 1 mm against the transverse
# ratio and the spread, weights 1), the isolation ratio held at the practice of 3 rather than the
# paper's 5.04, so that the force limits, not the isolation, decide how much amplitude a design may
# buy. Harmonic path, one start, the run-down of optimize.yaml verifying each passage limit: 9 cases,
# 65 s of CPU in all (measured; 165 s wall on the shared 2-core machine at load 4). The report marks
# the cases no other case beats in every one of along amplitude (more), transverse ratio (less),
# foundation force (less) and passage peak (less).
name: isolation
base: ../optimize.yaml
overrides:
  optimize.path: harmonic
  optimize.solver.multistart: 0
  optimize.limits.along_mean: null
  optimize.limits.passage_amplitude: null
  optimize.limits.isolation_ratio: 3
  optimize.objective.along_reference: 1 mm
grid:
  optimize.limits.foundation_force: [61.86 N, 90 N, 130 N]
  optimize.limits.passage_force: [141.4 N, 250 N, 400 N]
pareto:
  along_mean: max
  transverse_ratio_max: min
  foundation_force_N: min
  passage_force_N: min
