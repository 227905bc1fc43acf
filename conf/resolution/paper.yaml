# @package _global_
# The paper's resolution (Table II): ds = 0.03 um (303 points), eps = 3.5 ds, dt = 1e-7 s
# (the paper's 1.25e-7 s sits at forward Euler's stability edge; see docs/modelling.md).
discretization:
  ds: 0.03
solver:
  dt: 1.0e-7
