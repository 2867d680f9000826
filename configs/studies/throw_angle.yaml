# The best transport of the material and its uniformity against the force angle beta and the deck's
# inclination (issue 13, section 3): configs/optimize_throw.yaml (maximize the mean transport velocity
# by the throw solution (a), the throw index held in the band [2, 3.29] at every sieve point) with beta
# and the inclination fixed per case, e and the spring stiffnesses free. Each optimum is verified by
# the particle simulation (b); where no design reaches the Kv band (a low beta: too little normal
# motion) the case is infeasible.
name: throw_angle
base: ../optimize_throw.yaml
overrides:
  optimize.variables.beta: null          # beta and the inclination are no longer design variables ...
  optimize.variables.inclination: null
  optimize.solver.confirm_infeasible: 6  # starts, all infeasible, before a case is reported infeasible
grid:                                    # ... but swept
  parameters.beta: [0 deg, 30 deg, 45 deg, 60 deg, 75 deg, 90 deg]
  process.inclination: [0 deg, 8 deg]
