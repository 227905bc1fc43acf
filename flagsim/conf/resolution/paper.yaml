# @package _global_
# The paper's physics (Table II): ds = 0.03 um (303 points), eps = 3.5 ds = 0.105 um, and the
# step of the default implicit integrator, 5e-6 s (50x the explicit 1e-7 s), with single-
# precision flow sums (the same tips and flux to four digits; docs/accuracy.md).
# The paper's forward Euler at 1e-7 s in double precision: add solver=euler.
discretization:
  ds: 0.03
  eps_over_ds: 3.5
  eps: null
solver:
  dt: 5.0e-6
  precision: float32
